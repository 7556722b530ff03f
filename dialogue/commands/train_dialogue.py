"""``train-dialogue``: learn the dialogue-control policy alone, with SARSA, against the coherent simulated tutor.

The threshold policy is left as it is (``train`` learns both together, on the world's
classifier). Here each episode is one dialogue about a simulated object: the truth drawn
from the corpus's labels, the confidence uniform in [0, 1), the prediction right with
probability equal to its confidence (as ``simulate --report`` and the experiment's
dialogue phase draw them), at threshold 1 so every object is talked about. With several
``--wer`` values each dialogue's tutor is heard through simulated ASR noise at one of them,
drawn at random, so one table learns to talk through all of them.

Writes one Q-table file (``policies/README.md``); an existing file is replaced only with
``--force``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

HELP = "train the dialogue policy alone with SARSA against the coherent simulated tutor (ASR noise optional)"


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
    parser.add_argument("--dialogues", type=int, default=200_000, help="training dialogues (default 200000)")
    parser.add_argument("--wer", type=parse_rates, default=(0.0, 0.1, 0.2, 0.3),
                        help="simulated ASR word error rates, one drawn per dialogue (default 0,0.1,0.2,0.3)")
    parser.add_argument("--seed", type=int, default=None, help="random seed (default: the config's)")
    parser.add_argument("--learning-rate", type=float, default=None, metavar="A",
                        help="SARSA learning rate (default: sarsa.learning_rate)")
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


def run(args: argparse.Namespace, config) -> int:
    import numpy as np

    from dialogue.corpus import load_corpus
    from dialogue.envs import DialogueEnv
    from dialogue.policies.control import MDP_NAME, STATE_FEATURES
    from dialogue.policies.sarsa import save_q_table
    from dialogue.policy_study import object_source
    from dialogue.simulator import TutorSimulator
    from dialogue.training import train_dialogue_policy

    if args.dialogues < 1:
        raise ValueError("--dialogues must be at least 1")
    out = Path(args.out) if args.out else config.paths.resolve("policies") / "dialogue.json"
    if out.is_dir() or not out.parent.is_dir():
        raise ValueError(f"--out must be a file in an existing folder, got {out}")
    if out.exists() and not args.force:
        raise ValueError(f"{out} exists; --force replaces it")
    if args.learning_rate_decay is not None and args.learning_rate_decay < 0:
        raise ValueError("--learning-rate-decay must be at least 0")
    if args.visit_decay < 0:
        raise ValueError("--visit-decay must be at least 0")
    if args.epsilon_decay is not None and not 0 < args.epsilon_decay <= 1:
        raise ValueError("--epsilon-decay must lie in (0, 1]")
    if args.learning_rate is not None and not 0 < args.learning_rate <= 1:
        raise ValueError("--learning-rate must lie in (0, 1]")
    changes = {k: v for k, v in (("learning_rate", args.learning_rate), ("learning_rate_decay", args.learning_rate_decay),
                                 ("initial_q", args.initial_q), ("epsilon_decay", args.epsilon_decay)) if v is not None}
    config = config.model_copy(update={"sarsa": config.sarsa.model_copy(update=changes)})
    seed = config.seed if args.seed is None else args.seed
    corpus = load_corpus(config.paths.resolve("corpora"))
    tutors = [TutorSimulator.from_config(config.model_copy(update={"simulator": config.simulator.model_copy(
        update={"asr_noise": wer})}), corpus, with_text=False) for wer in args.wer]
    values = sorted(corpus.values(config.dialogue.attributes[0]))
    env = DialogueEnv(tutors[0], config, object_source(values, config), seed=seed)
    returns: list[float] = []
    started = time.perf_counter()
    table = train_dialogue_policy(env, args.dialogues, config, seed, tutors=tutors, returns=returns,
                                  show_progress=args.progress, visit_decay=args.visit_decay)
    seconds = time.perf_counter() - started
    blocks = np.array_split(np.asarray(returns), min(20, len(returns)))
    trained = {
        "procedure": "train-dialogue", "dialogues": args.dialogues, "seed": seed, "wer": list(args.wer),
        "objects": "truth uniform over the corpus labels, confidence uniform in [0, 1), prediction right "
                   "with probability = confidence; threshold 1",
        "corpus_dialogues": len(corpus), "sarsa": config.sarsa.model_dump() | {"visit_decay": args.visit_decay},
        "costs": config.costs.model_dump(),
        "dialogue": config.dialogue.model_dump(mode="json"), "seconds": round(seconds, 1),
        "dialogues_per_second": round(args.dialogues / seconds, 1),
        "mean_return_per_twentieth": [round(float(b.mean()), 4) for b in blocks],
    }
    save_q_table(out, table, MDP_NAME, STATE_FEATURES, trained)
    print(f"trained {args.dialogues} dialogues in {seconds:.0f} s ({trained['dialogues_per_second']} per s), "
          f"mean return first/last twentieth {trained['mean_return_per_twentieth'][0]} / "
          f"{trained['mean_return_per_twentieth'][-1]}; wrote {out}")
    return 0
