"""How hard is the embedded world? LB-SOINN object accuracy and its growth with taught instances.

For each fold, one instance per category is held out. The LB-SOINN (the robot's
memory, :class:`vision.classifier.ObjectClassifier`) is taught incrementally,
one instance of every category per round, from that instance's learn views
(the paper's 50%). After each round, every held-out instance is classified by
voting over its test views (the paper's 25%): the share of held-out objects
named correctly is the accuracy on *unseen* instances after k taught instances
per category. After the last round, the taught instances' own test views give
the accuracy on *seen* instances (the paper's setting, where the robot meets
objects again). Two memories side by side: today's defaults and version 1's
("esoinn": ESOINN's thresholds, no denoising, eq. (1) over all of a class's nodes, which kept nearly every view), both
with the novelty rule off here (it is measured below); with their nodes per view
learned and bytes. A 1-nearest-neighbour vote over every view learned is the reference.

Unknown objects (``soinn.unknown_beyond``, vision.soinn Q13): per fold, half the
categories are taught, one instance of each per round; after each round every
instance not yet taught of a taught category (unseen instances of known classes)
and every instance of the other half (classes never taught) is classified by its
test views: the share flagged unknown of each. The confidence behaviour the
dialogue policies see, before (version 1's memory, no rule) and after (today's
defaults, the rule on; and today's memory with the rule off): the share of objects
trusted at the RLT's threshold 0.98 (a vote share above it) among unseen instances
of taught classes and among classes never taught, and the accuracy on the former.

Prints a table and, last, a JSON object. Uses the cached features of the
default world (generated and computed on first use: several minutes).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np  # noqa: E402

from robotio.atomic import read_versioned_json  # noqa: E402
from vision.classifier import ObjectClassifier  # noqa: E402
from vision.config import FeatureConfig, SoinnConfig  # noqa: E402
from vision.datasets import default_world  # noqa: E402

#: Version 1's memory, before issue 15: ESOINN's thresholds, no denoising, no novelty rule, eq. (1) over all nodes.
ESOINN = {"threshold_scale": 1.0, "denoise": False, "unknown_beyond": None, "class_nodes": None}
#: The novelty cut of today's defaults (vision.soinn Q13).
UNKNOWN_BEYOND = SoinnConfig().unknown_beyond


def nearest_neighbour_vote(train_x, train_y, views) -> str:
    from sklearn.neighbors import KNeighborsClassifier

    knn = KNeighborsClassifier(n_neighbors=1).fit(train_x, train_y)
    labels, counts = np.unique(knn.predict(views), return_counts=True)
    return str(labels[counts.argmax()])


def generation_rate(workers: int) -> tuple[float, int]:
    """Views generated per second on a sample of the catalogue (every view of 4 instances)."""
    import tempfile

    from vision.datasets import WorldSpec, generate_world

    sample = ("apple", "cereal_box", "coffee_mug", "keyboard")  # small to large objects
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        generate_world(Path(tmp) / "w", WorldSpec(categories=sample, instances=1), workers=workers)
        seconds = time.perf_counter() - start
    return 120 * len(sample) / seconds, workers


def run_fold(world, features, fold: int, rounds: int, seed: int) -> dict:
    rng = np.random.default_rng([seed, fold])
    memories = {"today": ObjectClassifier(SoinnConfig(unknown_beyond=None), seed=seed + fold),
                "esoinn": ObjectClassifier(SoinnConfig(**ESOINN), seed=seed + fold)}
    held_out, teach_order = {}, {}
    for category in world.categories:
        instances = list(world.instances_of(category))
        held_out[category] = instances[fold % len(instances)]
        rest = [i for i in instances if i != held_out[category]]
        teach_order[category] = [rest[j] for j in rng.permutation(len(rest))][:rounds]
    taught_x, taught_y, taught = [], [], []
    unseen = {name: [] for name in memories}
    unseen_nn, learn_seconds = [], dict.fromkeys(memories, 0.0)
    for k in range(rounds):
        for category in world.categories:
            if k < len(teach_order[category]):
                instance = teach_order[category][k]
                learn = features[instance].learn
                for name, memory in memories.items():
                    start = time.perf_counter()
                    memory.learn(learn, category)
                    learn_seconds[name] += time.perf_counter() - start
                taught_x.append(learn)
                taught_y += [category] * len(learn)
                taught.append(instance)
        tx = np.concatenate(taught_x)
        for name, memory in memories.items():
            unseen[name].append(np.mean([memory.classify(features[i].test).label == c for c, i in held_out.items()]))
        unseen_nn.append(np.mean([nearest_neighbour_vote(tx, taught_y, features[i].test) == c
                                  for c, i in held_out.items()]))
    out = {"unseen_nn": unseen_nn, "views_learned": len(taught_y),
           "seen_nn": np.mean([nearest_neighbour_vote(tx, taught_y, features[i].test) == world.category_of(i)
                               for i in taught])}
    for name, memory in memories.items():
        net = memory.network
        out[name] = {"unseen": unseen[name], "nodes": net.n_nodes_, "learn_seconds": learn_seconds[name],
                     "bytes": int(sum(a.nbytes for a in net.to_arrays().values())),
                     "seen": np.mean([memory.classify(features[i].test).label == world.category_of(i) for i in taught])}
    return out


def unknown_fold(world, features, fold: int, rounds: int, seed: int, beyond: float) -> dict:
    """Flag rates and confidence behaviour of :func:`main`'s unknown-objects section for one fold."""
    rng = np.random.default_rng([seed, fold, 7])
    categories = [world.categories[j] for j in rng.permutation(len(world.categories))]
    taught, untaught = categories[: len(categories) // 2], categories[len(categories) // 2:]
    order = {c: [world.instances_of(c)[j] for j in rng.permutation(len(world.instances_of(c)))] for c in taught}
    memory = ObjectClassifier(SoinnConfig(unknown_beyond=beyond), seed=seed + fold)
    before = ObjectClassifier(SoinnConfig(**ESOINN), seed=seed + fold)
    out: dict[str, list] = {"known": [], "untaught": [], "classify_ms": []}
    for k in range(rounds):
        for category in taught:
            memory.learn(features[order[category][k]].learn, category)
            before.learn(features[order[category][k]].learn, category)
        unseen = [(c, i) for c in taught for i in order[c][k + 1:]]
        strangers = [i for c in untaught for i in world.instances_of(c)]
        start = time.perf_counter()
        votes = {"on": ([memory.classify(features[i].test) for _, i in unseen],
                        [memory.classify(features[i].test) for i in strangers])}
        out["classify_ms"].append(1000 * (time.perf_counter() - start) / (len(unseen) + len(strangers)))
        rule = memory.network.unknown_beyond
        memory.network.set_params(unknown_beyond=None)
        votes["off"] = ([memory.classify(features[i].test) for _, i in unseen],
                        [memory.classify(features[i].test) for i in strangers])
        memory.network.set_params(unknown_beyond=rule)
        votes["before"] = ([before.classify(features[i].test) for _, i in unseen],
                           [before.classify(features[i].test) for i in strangers])
        out["known"].append(np.mean([v.label is None for v in votes["on"][0]]))
        out["untaught"].append(np.mean([v.label is None for v in votes["on"][1]]))
        for name, (on_unseen, on_strangers) in votes.items():
            out.setdefault(f"trusted_untaught_{name}", []).append(np.mean([v.confidence > 0.98 for v in on_strangers]))
            out.setdefault(f"trusted_known_{name}", []).append(np.mean([v.confidence > 0.98 for v in on_unseen]))
            out.setdefault(f"wrongly_trusted_known_{name}", []).append(
                np.mean([v.confidence > 0.98 and v.label != c for v, (c, _) in zip(on_unseen, unseen, strict=True)]))
            out.setdefault(f"accuracy_{name}", []).append(
                np.mean([v.label == c for v, (c, _) in zip(on_unseen, unseen, strict=True)]))
    return out


def _rounded(values) -> dict[str, float]:
    return {str(k + 1): round(float(v), 4) for k, v in enumerate(values)}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--folds", type=int, default=6,
                        help="held-out instance per category, rotated (6: each of a category's six instances once)")
    parser.add_argument("--rounds", type=int, default=5, help="instances taught per category, at most")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--workers", type=int, default=2, help="processes for the generation sample")
    parser.add_argument("--skip-generation", action="store_true", help="do not measure the world's generation speed")
    parser.add_argument("--precision", choices=("auto", "float32", "bfloat16"), default="auto",
                        help="the CNN features' precision (another precision is another feature cache: bfloat16 "
                        "reads the features an earlier default computed)")
    parser.add_argument("--unknown-beyond", type=float, default=UNKNOWN_BEYOND,
                        help=f"soinn.unknown_beyond for the unknown-objects section (default {UNKNOWN_BEYOND}, "
                        "today's; 0: skip it)")
    args = parser.parse_args()

    rate, workers = generation_rate(args.workers) if not args.skip_generation else (float("nan"), 0)

    start = time.perf_counter()
    world = default_world(features=FeatureConfig(precision=args.precision))
    manifest = read_versioned_json(world.root.parent / "world.json", "robot-tutor.synthetic-world", {1})
    world.compute_features()
    features = {i: world.features(i) for i in world.instances}
    load_seconds = time.perf_counter() - start
    rounds = min(args.rounds, min(len(world.instances_of(c)) for c in world.categories) - 1)

    folds = [run_fold(world, features, f, rounds, args.seed) for f in range(args.folds)]
    beyond = args.unknown_beyond
    unknown = ([unknown_fold(world, features, f, rounds, args.seed, beyond) for f in range(args.folds)]
               if beyond > 0 else [])
    names = ("today", "esoinn")
    unseen = {name: np.array([f[name]["unseen"] for f in folds]) for name in names}
    unseen_nn = np.array([f["unseen_nn"] for f in folds])
    chance = 1 / len(world.categories)
    total_views = manifest.get("views", 120 * len(world))
    views = folds[0]["views_learned"]
    print(f"world {world.root}: {len(world.categories)} categories, {len(world)} instances, "
          f"{total_views} views; features loaded in {load_seconds:.1f} s")
    if not args.skip_generation:
        print(f"generation: {rate:.1f} views/s with {workers} workers, so about {total_views / rate:.0f} s "
              "for the whole world")
    print(f"object accuracy on unseen instances (mean over {args.folds} folds; chance {chance:.3f}; novelty rule off)")
    print(" taught/category   LB-SOINN today    LB-SOINN esoinn   1-NN (every view)")
    for k in range(rounds):
        print(f" {k + 1:>14d}   " + "   ".join(f"{unseen[n][:, k].mean():.3f} +- {unseen[n][:, k].std():.3f}" for n in names)
              + f"   {unseen_nn[:, k].mean():.3f} +- {unseen_nn[:, k].std():.3f}")
    summary = {}
    for name in names:
        summary[name] = {key: float(np.mean([f[name][key] for f in folds])) for key in ("seen", "nodes", "bytes",
                                                                                         "learn_seconds")}
        row = summary[name]
        print(f"{name:>6s}: seen instances {row['seen']:.3f}; nodes {row['nodes']:.0f} of {views} views learned "
              f"({row['nodes'] / views:.3f} per view), {row['bytes'] / 1e6:.1f} MB; learning {row['learn_seconds']:.1f} s "
              f"per fold ({views / row['learn_seconds']:.0f} views/s)")
    seen_nn = np.mean([f["seen_nn"] for f in folds])
    print(f"1-NN (keeps every view, {views * 1280 * 4 / 1e6:.1f} MB): seen instances {seen_nn:.3f}")
    report = {}
    if unknown:
        mean = {key: np.mean([f[key] for f in unknown], axis=0) for key in unknown[0]}
        print(f"unknown objects (unknown_beyond {beyond}; {len(world.categories) // 2} categories taught, "
              f"the other {len(world.categories) - len(world.categories) // 2} never; mean over {args.folds} folds)")
        print(" taught/category   flagged: unseen of taught  never taught")
        for k in range(len(mean["known"])):
            print(f" {k + 1:>14d}   {mean['known'][k]:>24.3f}  {mean['untaught'][k]:>12.3f}")
        print(f"flagged unknown, all rounds: unseen instances of taught classes {mean['known'].mean():.3f} "
              f"(at most {max(mean['known']):.3f} in a round), classes never taught {mean['untaught'].mean():.3f}; "
              f"{mean['classify_ms'].mean():.2f} ms per 30-view object with the rule")
        print("confidence behaviour (trusted = vote share > 0.98, the RLT's threshold), before = version 1's memory,"
              " after = today's (rule on), off = today's memory without the rule")
        print(" taught/category   trusted unseen-of-taught: before  off  after   wrongly: before  off  after"
              "   trusted never-taught: before  off  after   unseen accuracy: before  off  after")
        for k in range(len(mean["known"])):
            cells = [" ".join(f"{mean[f'{key}_{n}'][k]:.3f}" for n in ("before", "off", "on"))
                     for key in ("trusted_known", "wrongly_trusted_known", "trusted_untaught", "accuracy")]
            print(f" {k + 1:>14d}   {cells[0]:>38s}   {cells[1]:>23s}   {cells[2]:>34s}   {cells[3]:>31s}")
        report = {"unknown_beyond": beyond,
                  "unknown_flagged_known_by_taught": _rounded(mean["known"]),
                  "unknown_flagged_untaught_by_taught": _rounded(mean["untaught"]),
                  "unknown_flagged_known": round(float(mean["known"].mean()), 4),
                  "unknown_flagged_known_max_round": round(float(max(mean["known"])), 4),
                  "unknown_flagged_untaught": round(float(mean["untaught"].mean()), 4)}
        for key in ("trusted_known", "wrongly_trusted_known", "trusted_untaught", "accuracy"):
            for name, label in (("before", "before"), ("off", "off"), ("on", "after")):
                report[f"{key}_{label}"] = round(float(mean[f"{key}_{name}"].mean()), 4)
    print(json.dumps({
        "categories": len(world.categories), "instances": len(world),
        **({"generation_views_per_s": round(rate, 1), "generation_estimate_s": round(total_views / rate)}
           if not args.skip_generation else {}),
        "chance": round(chance, 4),
        "unseen_accuracy_by_taught": _rounded(unseen["today"].mean(axis=0)),
        "unseen_accuracy_esoinn_by_taught": _rounded(unseen["esoinn"].mean(axis=0)),
        "unseen_accuracy_1nn_by_taught": _rounded(unseen_nn.mean(axis=0)),
        "seen_accuracy": round(summary["today"]["seen"], 4), "seen_accuracy_esoinn": round(summary["esoinn"]["seen"], 4),
        "seen_accuracy_1nn": round(float(seen_nn), 4), "folds": args.folds, "views_learned": views,
        **{f"{key}{'' if name == 'today' else '_esoinn'}": round(summary[name][key], 1)
           for name in names for key in ("nodes", "bytes")},
        "nodes_per_view": round(summary["today"]["nodes"] / views, 4),
        "nodes_per_view_esoinn": round(summary["esoinn"]["nodes"] / views, 4), **report,
    }))
    return 0


if __name__ == "__main__":
    sys.exit(main())
