"""``simulate``: dialogues between the learner and the simulated tutor, as text and acts.

Each dialogue is about one object: its true label is drawn from the corpus's
objects, the learner's prediction is right with probability ``--right`` and has
confidence ``--confidence`` (default: uniform in [0, 1)). The learner is the
shipped learner (trained dialogue policy, NLU, learner templates) driven
through the same ``turn`` function as the chat; the tutor is the n-gram
simulator speaking through the tutor templates. ``--fit`` reports the
simulator's fit on held-out corpus dialogues instead.

``--report`` compares the dialogue policies instead (issue 18,
:mod:`dialogue.policy_study`): the learned Q-table alone (no rules fallback), the
hand-written rules, and the shipped combination, each in the same ``-n`` dialogues
(default 2000) per ASR word error rate (``--wer``, default 0,0.1,0.2,0.3), with
R_glob, cost, penalties, dialogue length, wrong labels, incoherent turns by the
independent referee, paired t-tests against the rules and a breakdown by confidence
regime; and above it the simulator's fit and diversity. The prediction is right with
probability equal to its confidence unless ``--right`` is given.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

HELP = "print or write dialogues between the learner and the simulated tutor (text and acts)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("-n", "--dialogues", type=int, default=None,
                        help="how many dialogues (default 5; with --report, per policy and error rate: 2000)")
    parser.add_argument("--policy", default=None,
                        help="dialogue Q-table file, or 'rules' for the hand-written policy "
                             "(default: the shipped policies/dialogue.json)")
    parser.add_argument("--confidence", type=float, default=None,
                        help="the learner's object confidence (default: random in [0, 1))")
    parser.add_argument("--right", type=float, default=None,
                        help="chance the learner's prediction is right (default 0.5; with --report: its confidence)")
    parser.add_argument("--threshold", type=float, default=None,
                        help="confidence threshold (default: the configured initial threshold)")
    parser.add_argument("--asr-noise", type=float, default=None, help="simulated ASR word error rate")
    parser.add_argument("--acts-only", action="store_true", help="acts only: no templates, no NLU")
    parser.add_argument("--jsonl", metavar="FILE", help="also write one JSON object per dialogue here")
    parser.add_argument("--fit", action="store_true",
                        help="report the simulator's held-out turn match and perplexity, and exit")
    parser.add_argument("--report", action="store_true",
                        help="compare the learned policy alone, the rules and the shipped combination, and exit")
    from dialogue.commands.train_dialogue import parse_rates

    parser.add_argument("--wer", type=parse_rates, default=(0.0, 0.1, 0.2, 0.3), metavar="LIST",
                        help="with --report: ASR word error rates, separated by commas (default 0,0.1,0.2,0.3)")
    parser.add_argument("--json", metavar="FILE", help="with --report: also write the summary as JSON here")
    parser.add_argument("--seed", type=int, default=None, help="random seed (default: the config's)")


def _check(args: argparse.Namespace) -> None:
    if args.dialogues is None:
        args.dialogues = 2000 if args.report else 5
    if args.dialogues < 1:
        raise ValueError("--dialogues must be at least 1")
    if args.report and args.fit:
        raise ValueError("--report and --fit are two reports: ask for one")
    if args.report and args.policy == "rules":
        raise ValueError("--report compares a learned table with the rules: give --policy FILE or leave it out")
    for name in ("confidence", "right", "threshold", "asr_noise"):
        value = getattr(args, name)
        if value is not None and not 0.0 <= value <= 1.0:
            raise ValueError(f"--{name.replace('_', '-')} must lie in [0, 1], got {value}")


def _check_jsonl(path: str) -> None:
    """Refuse a --jsonl that cannot be written before any dialogue is played."""
    file = Path(path)
    if file.is_dir():
        raise ValueError(f"--jsonl {path}: is a folder (name a file, e.g. {file / 'dialogues.jsonl'})")
    if not file.parent.is_dir():
        raise ValueError(f"--jsonl {path}: folder {file.parent} does not exist")


def run(args: argparse.Namespace, config) -> int:
    if args.jsonl:
        _check_jsonl(args.jsonl)
    import numpy as np

    from dialogue.acts import acts_to_json, format_acts
    from dialogue.corpus import load_corpus
    from dialogue.manager import load_manager
    from dialogue.perception import Perception
    from dialogue.robot import Robot, converse
    from dialogue.simulator import TutorSimulator, fit_report, load_corpus_rules
    from robotio.atomic import atomic_write_text

    _check(args)
    corpus = load_corpus(config.paths.resolve("corpora"))
    if args.fit:
        rules = load_corpus_rules(config.paths.resolve("corpora"))
        print(json.dumps(fit_report(corpus.dialogues, config.simulator.order, config.dialogue.attributes,
                                    config.simulator.held_out, rules=rules)))
        return 0
    if args.report:
        from dialogue.policy_study import policy_report

        text, summary = policy_report(config, corpus, args.policy, dialogues=args.dialogues, wers=args.wer,
                                      seed=config.seed if args.seed is None else args.seed, right=args.right,
                                      threshold=args.threshold)
        print(text)
        if args.json:
            atomic_write_text(args.json, json.dumps(summary, indent=1) + "\n")
            print(f"wrote the summary to {args.json}", file=sys.stderr)
        return 0
    if args.asr_noise is not None:
        config = config.model_copy(update={"simulator": config.simulator.model_copy(update={"asr_noise": args.asr_noise})})
    seed = config.seed if args.seed is None else args.seed
    rng = np.random.default_rng(seed)
    with_text = not args.acts_only
    tutor = TutorSimulator.from_config(config, corpus, with_text=with_text)
    policy_path = None if args.policy in (None, "rules") else args.policy
    manager = load_manager(config, policy_path, with_language=with_text, rules_only=args.policy == "rules")
    attribute = config.dialogue.attributes[0]
    values = sorted(corpus.values(attribute))
    threshold = config.threshold.initial if args.threshold is None else args.threshold
    # A robot without eyes: each object arrives already classified, at a threshold that stays put.
    robot = Robot(manager, None, None, config, seed=seed)
    robot.threshold = threshold
    records = []
    for number in range(1, args.dialogues + 1):
        truth = values[int(rng.integers(len(values)))]
        others = [v for v in values if v != truth]
        right = 0.5 if args.right is None else args.right
        predicted = truth if rng.random() < right or not others else others[int(rng.integers(len(others)))]
        confidence = float(rng.random()) if args.confidence is None else args.confidence
        talk = converse(robot, tutor, {attribute: truth}, rng, perception=Perception(predicted, confidence),
                        object_id=f"sim-{number}")
        print(f"== dialogue {number}: {truth}, seen as {predicted} ({confidence:.2f}), threshold {threshold:.2f}")
        if talk.state.trusted:
            print(f"   classified {predicted} ({confidence:.2f} > {threshold:.2f}): trusted, no question")
        for ex in talk.exchanges:
            words = ex.text if ex.text or args.acts_only else "(says nothing)"
            shown = f"{ex.speaker}: {words}".ljust(46) if with_text else f"{ex.speaker}:"
            heard = f"   [heard: {format_acts(ex.understood)}]" if ex.speaker == "T" and ex.understood != ex.acts else ""
            print(f"{shown} {format_acts(ex.acts)}{heard}")
        print(f"-- cost {talk.state.cost:g}, penalty {talk.state.penalty:g}, R_glob {talk.reward:g}, "
              f"label {talk.state.final_label or '(none)'}")
        records.append({
            "dialogue": number, "truth": truth, "predicted": predicted, "confidence": confidence,
            "threshold": threshold, "trusted": talk.state.trusted, "cost": talk.state.cost,
            "penalty": talk.state.penalty, "reward": talk.reward, "label": talk.state.final_label,
            "turns": [{"speaker": ex.speaker, "text": ex.text, "acts": acts_to_json(ex.acts),
                       "understood": acts_to_json(ex.understood)} for ex in talk.exchanges],
        })
    if args.jsonl:
        atomic_write_text(args.jsonl, "".join(json.dumps(r, ensure_ascii=False) + "\n" for r in records))
        print(f"wrote {len(records)} dialogues to {args.jsonl}", file=sys.stderr)
    return 0
