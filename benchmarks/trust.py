"""What lowering the threshold would buy, in training and in test: why the RLT holds 0.98.

Two measurements (issue 13, item 5), on the embedded world's cached features:

1. *Trust by threshold*: one pass over the training instances (bins of 8) and over test
   folds (bins of 9) with FT, so every object is learned; for each quarter of the pass, the
   share of objects whose confidence exceeds each threshold, and how many of those were right.
2. *Return to go*: training passes played with the shipped RLT (epsilon-greedy, 0.1); for each
   threshold state, the bin at which it is met and the sum of the rewards still to come
   (discount 1): with no time in the state, lower thresholds, met later, are worth less.

Run: .venv/bin/python benchmarks/trust.py [--train-passes 4] [--test-folds 2]; last line JSON.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from dialogue.config import load_config  # noqa: E402
from dialogue.corpus import load_corpus  # noqa: E402
from dialogue.envs import ThresholdEnv, run_threshold_episode  # noqa: E402
from dialogue.experiment import Plan, cpu_model, open_world, world_objects  # noqa: E402
from dialogue.manager import DialogueManager  # noqa: E402
from dialogue.policies.threshold import THRESHOLD_ACTIONS, FixedThreshold  # noqa: E402
from dialogue.simulator import TutorSimulator  # noqa: E402
from dialogue.training import fresh_eyes  # noqa: E402

THRESHOLDS = (0.98, 0.96, 0.94, 0.92, 0.90)
QUARTERS = ((0.0, 0.25), (0.25, 0.5), (0.5, 0.75), (0.75, 1.01))


def trust_by_threshold(env_of, objects, bin_size: int, seeds) -> list[dict]:
    rows = []
    for seed in seeds:
        bins = run_threshold_episode(env_of(objects, bin_size), FixedThreshold(1.0), seed=seed)
        rows += [(b.index / len(bins), o.confidence, o.correct) for b in bins for o in b.outcomes]
    table = np.array(rows, dtype=float)
    out = []
    for lo, hi in QUARTERS:
        part = table[(table[:, 0] >= lo) & (table[:, 0] < hi)]
        cells = {}
        for t in THRESHOLDS:
            trusted = part[:, 1] > t
            cells[f">{t}"] = {"share": round(float(trusted.mean()), 3),
                              "right": round(float(part[trusted, 2].mean()), 3) if trusted.any() else None}
        out.append({"quarter": [lo, min(hi, 1.0)], "acc_loc": round(float(part[:, 2].mean()), 3), **cells})
    return out


def return_to_go(env_of, objects, bin_size: int, policy, passes: int) -> dict:
    rng = np.random.default_rng(0)
    met, to_go = defaultdict(list), defaultdict(list)
    for seed in range(passes):
        env = env_of(objects, bin_size)
        _, info = env.reset(seed=seed, options={"threshold": 1.0})
        steps = []
        while True:
            key = info["key"]
            action = policy.decide(key, info) if rng.random() >= 0.1 else THRESHOLD_ACTIONS[rng.integers(3)]
            _, reward, terminated, _, info = env.step(action)
            steps.append((key, reward))
            if terminated:
                break
        rewards = [r for _, r in steps]
        for i, (key, _) in enumerate(steps):
            met[key].append(i)
            to_go[key].append(sum(rewards[i:]))
    return {key: {"visits": len(met[key]), "mean_bin": round(float(np.mean(met[key])), 1),
                  "return_to_go": round(float(np.mean(to_go[key])), 2)} for key in sorted(met)}


def _share(value: float | None) -> str:
    return "-" if value is None else f"{value:.2f}"


def main() -> None:
    from dialogue.experiment import _policies

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--train-passes", type=int, default=4)
    parser.add_argument("--test-folds", type=int, default=2)
    parser.add_argument("--config", metavar="YAML")
    args = parser.parse_args()
    config = load_config(args.config)
    world, train, tests = open_world(Plan(config), False)
    tests = tests[: args.test_folds]
    world.compute_features(sorted(set(train).union(*tests)), show_progress=False)
    tutor = TutorSimulator.from_config(config, load_corpus(config.paths.resolve("corpora")), with_text=False)
    dialogue, _, settings = _policies(config, config.paths.resolve("policies"))

    def env_of(objects, bin_size):
        return ThresholdEnv(objects, lambda seed: fresh_eyes(config, seed), tutor, DialogueManager(dialogue, config),
                            config, bin_size=bin_size)

    p = config.protocol
    known: dict = {}
    figures = {"cpu": cpu_model(),
               "train": trust_by_threshold(env_of, world_objects(world, train, known), p.train_bin_size,
                                           range(1, args.train_passes + 1)),
               "test": [trust_by_threshold(env_of, world_objects(world, t, known), p.test_bin_size, [fold + 1])
                        for fold, t in enumerate(tests)],
               "return_to_go": return_to_go(env_of, world_objects(world, train, known), p.train_bin_size,
                                            settings["RLT"], args.train_passes * 2)}
    for name, parts in [("train", figures["train"])] + [(f"test fold {i}", t) for i, t in enumerate(figures["test"])]:
        print(f"{name}:")
        for part in parts:
            cells = "  ".join(f"{k} {v['share']:.2f} ({_share(v['right'])} right)"
                              for k, v in part.items() if k.startswith(">"))
            print(f"  quarter {part['quarter'][0]:.2f}-{part['quarter'][1]:.2f}: Acc_loc {part['acc_loc']:.2f} | {cells}")
    print("return to go (shipped RLT, epsilon 0.1, training passes):")
    for key, v in figures["return_to_go"].items():
        print(f"  {key}: met {v['visits']} times, mean bin {v['mean_bin']}, return to go {v['return_to_go']}")
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
