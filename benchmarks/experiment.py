"""Wall time of each phase of ``python -m dialogue evaluate``: features, training, test folds, dialogue policies.

Runs the quick preset by default (``--full``: the paper's protocol, 5000 episodes and 10
folds) into a fresh temporary folder, so every phase runs; features come from the
project's cache when they are there (the targets assume cached features). Prints the
CPU model, the phase times and the totals, the CPU seconds of this process and its workers
(the work itself, which a shared machine's load does not change) and the load average
before and after, then one JSON line.

With ``--full --episodes N`` it also prints the full protocol projected to the config's episodes
(the training time per episode scaled up; the other phases as measured).

Targets (2-core machine, features cached): the full protocol under 15 minutes; the quick
preset under 5 minutes from a fresh clone.

Run: .venv/bin/python benchmarks/experiment.py [--full] [--episodes N] [--folds N] [--jobs N]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from dialogue.config import load_config  # noqa: E402
from dialogue.experiment import Plan, cpu_model, quick_config, run_experiment  # noqa: E402


def _cpu_seconds() -> float:
    own, workers = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + workers.ru_utime + workers.ru_stime


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--full", action="store_true", help="the paper's protocol instead of the quick preset")
    parser.add_argument("--episodes", type=int, help="training episodes (default: the preset's)")
    parser.add_argument("--folds", type=int, help="test folds (default: the preset's)")
    parser.add_argument("--jobs", type=int, default=2, help="folds in parallel (default 2)")
    parser.add_argument("--config", metavar="YAML")
    args = parser.parse_args()
    config = load_config(args.config)
    protocol_episodes = config.protocol.episodes  # the full protocol's, before --episodes shortens a run
    if not args.full:
        config = quick_config(config)
    updates = {k: v for k, v in (("episodes", args.episodes), ("folds", args.folds)) if v is not None}
    if updates:
        config = config.model_copy(update={"protocol": config.protocol.model_copy(update=updates)})
    plan = Plan(config, quick=not args.full, dialogues=2000 if args.full else 400)
    load_before = os.getloadavg()[0]
    started, cpu_started = time.perf_counter(), _cpu_seconds()
    with tempfile.TemporaryDirectory(prefix="experiment-") as out:
        results = run_experiment(plan, out, jobs=args.jobs, show_progress=False,
                                 log=lambda line: print(line, flush=True))
    wall = time.perf_counter() - started
    cpu = _cpu_seconds() - cpu_started  # this process and its finished workers: the work, whatever the load
    p = config.protocol
    figures = {"cpu": cpu_model(), "preset": "full" if args.full else "quick", "episodes": p.episodes,
               "folds": p.folds, "jobs": args.jobs, **results["timing"], "wall_seconds": round(wall, 1),
               "seconds_per_training_episode": round(results["timing"]["training_seconds"] / p.episodes, 4),
               "claim_met": (results["claim"] or {}).get("met"), "cpu_seconds": round(cpu, 1),
               "load_average": [round(load_before, 2), round(os.getloadavg()[0], 2)]}
    if args.full:  # a shortened training, scaled to the protocol's episodes: the 15-minute target's figure
        timing = results["timing"]
        figures["projected_full_protocol_seconds"] = round(
            timing["total_seconds"] - timing["training_seconds"]
            + figures["seconds_per_training_episode"] * protocol_episodes, 1)
    print(f"CPU {figures['cpu']}: {figures['preset']} preset, {p.episodes} episodes, {p.folds} folds: "
          f"{wall:.0f} s in all")
    if "projected_full_protocol_seconds" in figures:
        print(f"with {protocol_episodes} training episodes: about {figures['projected_full_protocol_seconds']:.0f} s "
              "(target: 900 s)")
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
