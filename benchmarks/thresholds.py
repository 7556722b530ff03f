"""FT vs RT vs RLT on the paper's test protocol: cumulative tutoring cost and mean Acc_loc.

25 classes / 143 instances of the embedded world (minimal overlap with the training
instances), every instance met twice, bins of 9, a fresh LB-SOINN per run; the
shipped dialogue policy talks to the n-gram tutor; every object session is the
robot's own (dialogue.robot). Each fold is another draw of test instances and
order (``protocol.folds``, 10). Totals only: the experiment with curves and
statistics is a separate verb. ``--policies DIR`` takes the dialogue and threshold
tables from another folder (a ``train --out DIR`` run), ``--config`` another
configuration. Prints a table, per-fold figures, then a JSON line.

Run: .venv/bin/python benchmarks/thresholds.py [--folds 10] [--policies DIR] [--config YAML]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np  # noqa: E402

from dialogue.config import load_config  # noqa: E402
from dialogue.corpus import load_corpus  # noqa: E402
from dialogue.envs import ThresholdEnv, WorldObject, run_threshold_episode  # noqa: E402
from dialogue.manager import DialogueManager  # noqa: E402
from dialogue.policies.control import load_dialogue_policy  # noqa: E402
from dialogue.policies.rules import load_rules  # noqa: E402
from dialogue.policies.threshold import threshold_policy  # noqa: E402
from dialogue.simulator import TutorSimulator  # noqa: E402
from dialogue.training import fresh_eyes  # noqa: E402
from vision.datasets import default_world, protocol_instances  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--folds", type=int, default=None,
                        help="folds, each a different draw of test instances and order (default: protocol.folds)")
    parser.add_argument("--policies", metavar="DIR", help="folder of dialogue.json and threshold.json "
                        "(default: the shipped policies/)")
    parser.add_argument("--config", metavar="YAML", help="configuration file (default: the defaults)")
    args = parser.parse_args()
    config = load_config(args.config)
    policies = Path(args.policies) if args.policies else config.paths.resolve("policies")
    world = default_world(config.dataset, config.features, data=config.paths.resolve("data"),
                          cache=config.paths.resolve("cache"))
    p = config.protocol
    folds = p.folds if args.folds is None else args.folds
    if folds < 1:
        parser.error("--folds must be at least 1")
    fold_objects = []
    for fold in range(folds):
        _, test = protocol_instances(world, p.train_classes, p.train_instances, p.test_classes, p.test_instances,
                                     seed=config.seed, fold=fold)
        world.compute_features(test)
        objects = []
        for instance in test:
            features = world.features(instance)
            objects.append(WorldObject(instance, world.category_of(instance), features.learn, features.test))
        fold_objects.append(objects)
    tutor = TutorSimulator.from_config(config, load_corpus(config.paths.resolve("corpora")), with_text=False)
    rules = load_rules(config.paths.resolve("policies") / "rules.yaml")
    dialogue = load_dialogue_policy(policies / "dialogue.json", rules)
    settings = {name: threshold_policy(name, config.threshold, policies / "threshold.json")
                for name in ("FT", "RT", "RLT")}
    figures = {}
    print(f"{len(fold_objects[0])} test instances of {p.test_classes} classes, x{p.repeats}, "
          f"bins of {p.test_bin_size}, {folds} fold(s)")
    for name, policy in settings.items():
        costs, accuracies, finals = [], [], []
        for fold, objects in enumerate(fold_objects):
            seed = fold + 1
            env = ThresholdEnv(objects, lambda s: fresh_eyes(config, s), tutor,
                               DialogueManager(dialogue, config), config, bin_size=p.test_bin_size, seed=seed)
            bins = run_threshold_episode(env, policy=policy, seed=seed)
            costs.append(bins[-1].cumulative_cost)
            accuracies.append(float(np.mean([b.accuracy for b in bins])))
            finals.append(bins[-1].threshold)
        figures[name] = {"cost": round(float(np.mean(costs)), 2), "mean_acc_loc": round(float(np.mean(accuracies)), 4),
                         "final_threshold": round(float(np.mean(finals)), 3),
                         "per_fold_cost": [round(c, 1) for c in costs],
                         "per_fold_acc_loc": [round(a, 4) for a in accuracies]}
        print(f"{name:9s} cumulative cost {figures[name]['cost']:8.1f}   mean Acc_loc "
              f"{figures[name]['mean_acc_loc']:.3f}   final threshold {figures[name]['final_threshold']:.2f}",
              flush=True)
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
