"""``train-dialogue``: learn the dialogue-control policy alone against the coherent simulated tutor.

The threshold policy is left as it is (``train`` learns both together, on the world's
classifier). Here each episode is one dialogue about a simulated object: the truth drawn
from the corpus's labels, the confidence uniform in [0, 1), the prediction right with
probability equal to its confidence (as ``simulate --report`` and the experiment's
dialogue phase draw them), at threshold 1 so every object is talked about. With several
``--wer`` values each dialogue's tutor is heard through simulated ASR noise at one of them,
drawn at random, so one table learns to talk through all of them.

Two learners (``--method``): Monte-Carlo policy iteration (the default,
:mod:`dialogue.monte_carlo`: whole returns, a table with coarser rows for rare states, acted
on alone) or the paper's SARSA (:func:`dialogue.training.train_dialogue_policy`).

Writes one Q-table file (``policies/README.md``); an existing file is replaced only with
``--force``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

#: Monte-Carlo's defaults (measured in policies/README.md).
DEFAULT_CAUTION = 2.0
DEFAULT_MIN_SAMPLES = 20
DEFAULT_TRUST_SAMPLES = 10
DEFAULT_MEMORY = 0.0
DEFAULT_EXPLORE_RARE = 0.5
DEFAULT_SELECT = 2000
DEFAULT_GROWTH = 1.0
DEFAULT_PENALTY_WEIGHT = 1.0
DEFAULT_DIALOGUES = {"monte-carlo": 150_000, "sarsa": 200_000}

HELP = "train the dialogue policy alone (Monte-Carlo policy iteration or SARSA) against the coherent simulated tutor"


def parse_rates(text: str) -> tuple[float, ...]:
    """``"0,0.1,0.2"`` -> ``(0.0, 0.1, 0.2)``; each a word error rate in [0, 1]."""
    # ArgumentTypeError: argparse shows these words (a ValueError becomes "invalid parse_rates value")
    try:
        rates = tuple(float(x) for x in text.split(",") if x.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"word error rates separated by commas, e.g. 0,0.1,0.2; got {text!r}") \
            from None
    if not rates or any(not 0.0 <= r <= 1.0 for r in rates):
        raise argparse.ArgumentTypeError(f"every word error rate must lie in [0, 1], got {text!r}")
    return rates


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--method", choices=("monte-carlo", "sarsa"), default="monte-carlo",
                        help="monte-carlo: policy iteration on whole returns (default); sarsa: the paper's TD learner")
    parser.add_argument("--dialogues", type=int, default=None,
                        help="training dialogues in all (default: monte-carlo 150000, sarsa 200000)")
    parser.add_argument("--iterations", type=int, default=6,
                        help="monte-carlo: rounds of evaluation and improvement, the dialogues split among them "
                             "(default 6)")
    parser.add_argument("--growth", type=float, default=DEFAULT_GROWTH, metavar="G",
                        help="monte-carlo: each round has G times the dialogues of the one before (1: equal rounds; "
                             f"default {DEFAULT_GROWTH})")
    parser.add_argument("--deviate", type=float, default=0.8, metavar="P",
                        help="monte-carlo: share of dialogues with one exploring action (default 0.8)")
    parser.add_argument("--within", type=int, default=4, metavar="T",
                        help="monte-carlo: the exploring action falls on one of the first T learner turns (default 4)")
    parser.add_argument("--caution", type=float, default=DEFAULT_CAUTION, metavar="Z",
                        help="monte-carlo: a value is its mean return less Z standard errors (default "
                             f"{DEFAULT_CAUTION})")
    parser.add_argument("--memory", type=float, default=DEFAULT_MEMORY, metavar="M",
                        help="monte-carlo: weight of the previous rounds' returns (0: each round afresh; default "
                             f"{DEFAULT_MEMORY})")
    parser.add_argument("--explore-rare", type=float, default=DEFAULT_EXPLORE_RARE, metavar="P",
                        help="monte-carlo: chance of an exploring action in a state whose own row lacks --min-samples "
                             f"returns for a possible action (default {DEFAULT_EXPLORE_RARE})")
    parser.add_argument("--min-samples", type=int, default=DEFAULT_MIN_SAMPLES, metavar="K",
                        help="monte-carlo, in training: a state's own row decides once every possible action has K "
                             f"returns there (until then a coarser row does), and is explored until then (default "
                             f"{DEFAULT_MIN_SAMPLES})")
    parser.add_argument("--trust-samples", type=int, default=DEFAULT_TRUST_SAMPLES, metavar="K",
                        help="monte-carlo, in the written table: the K its rows need to decide when the robot acts "
                             f"(default {DEFAULT_TRUST_SAMPLES})")
    parser.add_argument("--select", type=int, default=DEFAULT_SELECT, metavar="N",
                        help="monte-carlo: play every round's table greedily in the same N held-out dialogues (their "
                             "own seeds, not the report's) and keep the round of the best mean return; 0: the last "
                             f"round (default {DEFAULT_SELECT})")
    parser.add_argument("--penalty-weight", type=float, default=DEFAULT_PENALTY_WEIGHT, metavar="W",
                        help="train on R_glob with the penalties (dialogue.penalty_*) weighed W times: a penalised act "
                             "must then be worth W times its penalty to be chosen, since the target is R_glob with "
                             f"penalties at most the rules' (the report still pays them once; default "
                             f"{DEFAULT_PENALTY_WEIGHT})")
    parser.add_argument("--wer", type=parse_rates, default=(0.0, 0.0, 0.1, 0.2, 0.3),
                        help="simulated ASR word error rates, one drawn per dialogue; a rate named twice is drawn "
                             "twice as often (default 0,0,0.1,0.2,0.3: two dialogues in five on a clean channel, as "
                             "typed text is, so that actions tied under noise are told apart by the clean case; "
                             "policies/README.md)")
    parser.add_argument("--seed", type=int, default=None, help="random seed (default: the config's)")
    parser.add_argument("--learning-rate", type=float, default=None, metavar="A",
                        help="sarsa: learning rate (default: sarsa.learning_rate); the next four are sarsa's too")
    parser.add_argument("--learning-rate-decay", type=float, default=None, metavar="D",
                        help="SARSA alpha_t = learning_rate / (1 + D x dialogue) (default: sarsa.learning_rate_decay)")
    parser.add_argument("--visit-decay", type=float, default=0.0, metavar="K",
                        help="each pair's step also shrinks with its own updates n: alpha / (1 + K x n) (default 0)")
    parser.add_argument("--epsilon-decay", type=float, default=None, metavar="F",
                        help="exploration epsilon multiplied by F after each dialogue (default: sarsa.epsilon_decay)")
    parser.add_argument("--initial-q", type=float, default=None, metavar="Q",
                        help="the value of a state-action pair never updated (default: sarsa.initial_q)")
    parser.add_argument("--out", default=None, metavar="FILE", help="Q-table file (default: policies/dialogue.json)")
    parser.add_argument("--force", action="store_true", help="replace --out if it exists")
    parser.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                        help="progress bar (default: only on a terminal)")


def _check(args: argparse.Namespace) -> None:
    if args.dialogues < 1:
        raise ValueError("--dialogues must be at least 1")
    if args.method == "monte-carlo":
        if args.iterations < 1 or args.dialogues < args.iterations:
            raise ValueError("--iterations must be at least 1 and at most --dialogues")
        if not 0 <= args.deviate <= 1:
            raise ValueError("--deviate must lie in [0, 1]")
        if args.within < 1 or args.min_samples < 1 or args.trust_samples < 1:
            raise ValueError("--within, --min-samples and --trust-samples must be at least 1")
        if args.caution < 0:
            raise ValueError("--caution must be at least 0")
        if not 0 <= args.memory < 1 or not 0 <= args.explore_rare <= 1:
            raise ValueError("--memory must lie in [0, 1) and --explore-rare in [0, 1]")
        if args.select < 0:
            raise ValueError("--select must be at least 0")
        if args.growth <= 0:
            raise ValueError("--growth must be above 0")
    if args.penalty_weight < 0:
        raise ValueError("--penalty-weight must be at least 0")
    if args.learning_rate_decay is not None and args.learning_rate_decay < 0:
        raise ValueError("--learning-rate-decay must be at least 0")
    if args.visit_decay < 0:
        raise ValueError("--visit-decay must be at least 0")
    if args.epsilon_decay is not None and not 0 < args.epsilon_decay <= 1:
        raise ValueError("--epsilon-decay must lie in (0, 1]")
    if args.learning_rate is not None and not 0 < args.learning_rate <= 1:
        raise ValueError("--learning-rate must lie in (0, 1]")


def run(args: argparse.Namespace, config) -> int:
    import numpy as np

    from dialogue.corpus import load_corpus
    from dialogue.envs import DialogueEnv
    from dialogue.policies.control import BACKOFF_LEVELS, MDP_NAME, STATE_FEATURES
    from dialogue.policies.sarsa import save_q_table
    from dialogue.policy_study import object_source
    from dialogue.simulator import TutorSimulator

    args.dialogues = DEFAULT_DIALOGUES[args.method] if args.dialogues is None else args.dialogues
    _check(args)
    out = Path(args.out) if args.out else config.paths.resolve("policies") / "dialogue.json"
    if out.is_dir() or not out.parent.is_dir():
        raise ValueError(f"--out must be a file in an existing folder, got {out}")
    if out.exists() and not args.force:
        raise ValueError(f"{out} exists; --force replaces it")
    changes = {k: v for k, v in (("learning_rate", args.learning_rate), ("learning_rate_decay", args.learning_rate_decay),
                                 ("initial_q", args.initial_q), ("epsilon_decay", args.epsilon_decay)) if v is not None}
    config = config.model_copy(update={"sarsa": config.sarsa.model_copy(update=changes)})
    seed = config.seed if args.seed is None else args.seed
    corpus = load_corpus(config.paths.resolve("corpora"))
    tutors = [TutorSimulator.from_config(config.model_copy(update={"simulator": config.simulator.model_copy(
        update={"asr_noise": wer})}), corpus, with_text=False) for wer in args.wer]
    values = sorted(corpus.values(config.dialogue.attributes[0]))
    weighed = config
    if args.penalty_weight != 1.0:
        d = config.dialogue
        weighed = config.model_copy(update={"dialogue": d.model_copy(update={
            name: getattr(d, name) * args.penalty_weight
            for name in ("penalty_unanswered", "penalty_incoherent", "penalty_wild_guess")})})
    env = DialogueEnv(tutors[0], weighed, object_source(values, config), seed=seed)
    trained = {
        "procedure": "train-dialogue", "method": args.method, "dialogues": args.dialogues, "seed": seed,
        "wer": list(args.wer),
        "objects": "truth uniform over the corpus labels, confidence uniform in [0, 1), prediction right "
                   "with probability = confidence; threshold 1",
        "corpus_dialogues": len(corpus), "costs": config.costs.model_dump(), "penalty_weight": args.penalty_weight,
        "dialogue": config.dialogue.model_dump(mode="json"),
    }
    started = time.perf_counter()
    acting = None
    if args.method == "monte-carlo":
        from dialogue.monte_carlo import monte_carlo_policy_iteration, round_sizes

        sizes = round_sizes(args.dialogues, args.iterations, args.growth)
        means: list[float] = []
        held_out: list[float] = []
        table = monte_carlo_policy_iteration(
            env, args.iterations, sizes, seed=seed, deviate=args.deviate,
            within=args.within, caution=args.caution, min_samples=args.min_samples, memory=args.memory,
            explore_rare=args.explore_rare, select=args.select, acting_samples=args.trust_samples,
            discount=config.sarsa.discount, tutors=tutors, on_iteration=lambda i, stats, mean: means.append(mean),
            on_held_out=lambda i, score: held_out.append(score))
        trained["monte_carlo"] = {"iterations": args.iterations,
                                  "dialogues_per_iteration": sizes if args.growth != 1 else sizes[0],
                                  "deviate": args.deviate, "within": args.within, "caution": args.caution,
                                  "memory": args.memory, "explore_rare": args.explore_rare,
                                  "min_samples": args.min_samples,
                                  "discount": config.sarsa.discount,
                                  "mean_return_per_iteration": [round(m, 4) for m in means]}
        if held_out:
            chosen = max(i for i, v in enumerate(held_out) if v == max(held_out))
            trained["monte_carlo"] |= {"select": args.select, "held_out_return_per_iteration":
                                       [round(v, 4) for v in held_out], "chosen_iteration": chosen}
        acting = {"backoff": list(BACKOFF_LEVELS), "min_samples": args.trust_samples}
        curve = f"mean return (with exploring actions) first/last iteration {means[0]:.3f} / {means[-1]:.3f}"
        if held_out:
            curve += (f"; held-out greedy return per iteration {', '.join(f'{v:.3f}' for v in held_out)}, kept "
                      f"iteration {trained['monte_carlo']['chosen_iteration'] + 1}")
    else:
        from dialogue.training import train_dialogue_policy

        returns: list[float] = []
        table = train_dialogue_policy(env, args.dialogues, config, seed, tutors=tutors, returns=returns,
                                      show_progress=args.progress, visit_decay=args.visit_decay)
        blocks = np.array_split(np.asarray(returns), min(20, len(returns)))
        trained["sarsa"] = config.sarsa.model_dump() | {"visit_decay": args.visit_decay}
        trained["mean_return_per_twentieth"] = [round(float(b.mean()), 4) for b in blocks]
        curve = (f"mean return first/last twentieth {trained['mean_return_per_twentieth'][0]} / "
                 f"{trained['mean_return_per_twentieth'][-1]}")
    seconds = time.perf_counter() - started
    trained |= {"seconds": round(seconds, 1), "dialogues_per_second": round(args.dialogues / seconds, 1)}
    save_q_table(out, table, MDP_NAME, STATE_FEATURES, trained, acting)
    print(f"trained {args.dialogues} dialogues ({args.method}) in {seconds:.0f} s "
          f"({trained['dialogues_per_second']} per s), {curve}; wrote {out}")
    return 0
