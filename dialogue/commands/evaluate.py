"""``evaluate``: the paper's experiment, FT vs RT vs RLT over test folds, with statistics and Figure 5.

Trains both policies (``protocol.episodes``, 5000) on the protocol's training
instances, then plays every test fold with the three threshold settings on the
same instances and order, compares the dialogue policies against the simulated
tutor, and writes ``results.json``, ``acc_loc.csv``, ``cumulative_cost.csv``,
``figure5.png`` and ``report.md`` to ``--out``. A killed run, started again with
the same ``--out``, continues: finished phases and folds are kept
(:mod:`dialogue.experiment`).
"""

from __future__ import annotations

import argparse
import os
import sys

HELP = "run the paper's experiment (FT vs RT vs RLT over folds): statistics, Figure 5, a report"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", default="experiment", metavar="DIR", help="output folder (default: experiment/)")
    parser.add_argument("--quick", action="store_true",
                        help="a small preset (fewer instances, views and folds) that shows the direction in a few "
                             "minutes: it evaluates the shipped policies unless --episodes asks it to train")
    parser.add_argument("--episodes", type=int, default=None, help="training episodes (default: protocol.episodes)")
    parser.add_argument("--folds", type=int, default=None, help="test folds (default: protocol.folds)")
    parser.add_argument("--seed", type=int, default=None, help="master seed (default: the config's)")
    parser.add_argument("--dataset", default=None, metavar="DIR",
                        help="a Washington RGB-D folder (default: the embedded synthetic world)")
    parser.add_argument("--policies", default=None, metavar="DIR",
                        help="evaluate these dialogue.json and threshold.json instead of training "
                             "('shipped': the policies/ folder)")
    parser.add_argument("--dialogues", type=int, default=None,
                        help="simulated dialogues per dialogue policy (default 2000; quick 400)")
    parser.add_argument("--rlt-states", default=None, metavar="SIGNALS",
                        help="extra RLTs trained and tested beside the printed one, each adding reliability signals "
                             "to the threshold state: ';'-separated lists of known, step, confidence "
                             "(e.g. 'known;confidence;known,confidence')")
    parser.add_argument("--jobs", type=int, default=None, help="folds, and the trainings of the printed state and each --rlt-states variant, in parallel processes (default: the cores)")
    parser.add_argument("--backend", choices=("local", "ray"), default="local",
                        help="run the folds here or as Ray tasks (the 'ray' extra)")
    parser.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                        help="progress bars (default: only on a terminal)")


def run(args: argparse.Namespace, config) -> int:
    from pathlib import Path

    from dialogue.experiment import QUICK, Plan, quick_config, run_experiment

    for name in ("episodes", "folds", "dialogues", "jobs"):
        value = getattr(args, name)
        if value is not None and value < 1:
            raise ValueError(f"--{name} must be at least 1, got {value}")
    if args.quick:
        config = quick_config(config)
    updates = {k: v for k, v in (("episodes", args.episodes), ("folds", args.folds)) if v is not None}
    if updates:
        config = config.model_copy(update={"protocol": config.protocol.model_copy(update=updates)})
    if args.seed is not None:
        config = config.model_copy(update={"seed": args.seed})
    policies = args.policies
    if args.quick and policies is None and args.episodes is None:
        policies = "shipped"  # 5000 training episodes do not fit in the quick preset's minutes
    if policies == "shipped":
        policies = str(config.paths.resolve("policies"))
    if policies is not None and not all((Path(policies) / f).is_file() for f in ("dialogue.json", "threshold.json")):
        raise ValueError(f"{policies}: needs dialogue.json and threshold.json")
    out = Path(args.out)
    if out.exists() and not out.is_dir():  # else mkdir's bare "[Errno 17] File exists"
        raise ValueError(f"--out {args.out}: is a file, not a folder (name a folder for results.json and the rest)")
    if args.dataset is not None and not Path(args.dataset).is_dir():
        raise ValueError(f"{args.dataset}: no such folder")
    dialogues = args.dialogues or (QUICK["dialogues"] if args.quick else 2000)
    variants = tuple(tuple(x.strip() for x in group.split(",") if x.strip())
                     for group in (args.rlt_states or "").split(";") if group.strip())
    for variant in variants:  # a clear error for an unknown signal, before any work
        try:
            type(config.threshold).model_validate({**config.threshold.model_dump(),
                                                   "state": ("curThreshold", "levelRel", *variant)})
        except ValueError:
            raise ValueError(f"--rlt-states: {','.join(variant)!r} is not a list of known, step, confidence") from None
    plan = Plan(config, quick=args.quick, dataset=args.dataset, policies=policies, dialogues=dialogues,
                variants=variants)
    p = config.protocol
    print(f"evaluate: {'training ' + str(p.episodes) + ' episodes, ' if policies is None else ''}"
          f"{p.folds} folds of {p.test_instances} instances, into {args.out}", file=sys.stderr)
    jobs = args.jobs or min(p.folds, os.cpu_count() or 1)
    results = run_experiment(plan, args.out, jobs=jobs, backend=args.backend, show_progress=args.progress,
                             log=lambda line: print(f"evaluate: {line}", file=sys.stderr))
    for name, s in results["settings"].items():
        print(f"{name:4s} cumulative cost {s['total_cost']['mean']:7.1f} ± {s['total_cost']['ci95']:5.1f}   "
              f"mean Acc_loc {s['mean_acc_loc']['mean']:.3f} ± {s['mean_acc_loc']['ci95']:.3f}")
    claim = results["claim"]
    if claim is not None:
        print(f"paper's claim (RLT cheaper than FT and RT, Acc_loc not significantly below FT): "
              f"{'met' if claim['met'] else 'not met'}")
    for name, variant in results["variants"].items():
        if variant["claim"] is not None:
            print(f"  with {name}: {'met' if variant['claim']['met'] else 'not met'}")
    print(f"wrote {args.out}/results.json, acc_loc.csv, cumulative_cost.csv, figure5.png, report.md")
    return 0
