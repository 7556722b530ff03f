"""How hard is the embedded world? LB-SOINN object accuracy and its growth with taught instances.

For each fold, one instance per category is held out. The LB-SOINN (the robot's
memory, :class:`vision.classifier.ObjectClassifier`) is taught incrementally,
one instance of every category per round, from that instance's learn views
(the paper's 50%). After each round, every held-out instance is classified by
voting over its test views (the paper's 25%): the share of held-out objects
named correctly is the accuracy on *unseen* instances after k taught instances
per category. After the last round, the taught instances' own test views give
the accuracy on *seen* instances (the paper's setting, where the robot meets
objects again). A 1-nearest-neighbour vote on the same views is the reference.

Unknown objects (``soinn.unknown_beyond``, vision.soinn Q13): per fold, half the
categories are taught, one instance of each per round; after each round every
instance not yet taught of a taught category (unseen instances of known classes)
and every instance of the other half (classes never taught) is classified by its
test views: the share flagged unknown of each, and how many objects of untaught
classes get a unanimous vote (trusted at the RLT's threshold 0.98) with and without
the rule.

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
from vision.datasets import default_world  # noqa: E402

#: The rule's setting measured here: unseen instances of taught classes are flagged at most 5%
#: of the time in every round (see the README's table of departures).
UNKNOWN_BEYOND = 0.4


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
    memory = ObjectClassifier(seed=seed + fold)
    held_out, teach_order = {}, {}
    for category in world.categories:
        instances = list(world.instances_of(category))
        held_out[category] = instances[fold % len(instances)]
        rest = [i for i in instances if i != held_out[category]]
        teach_order[category] = [rest[j] for j in rng.permutation(len(rest))][:rounds]
    taught_x, taught_y, taught = [], [], []
    unseen, unseen_nn, learn_seconds = [], [], 0.0
    for k in range(rounds):
        for category in world.categories:
            if k < len(teach_order[category]):
                instance = teach_order[category][k]
                learn = features[instance].learn
                start = time.perf_counter()
                memory.learn(learn, category)
                learn_seconds += time.perf_counter() - start
                taught_x.append(learn)
                taught_y += [category] * len(learn)
                taught.append(instance)
        tx = np.concatenate(taught_x)
        unseen.append(np.mean([memory.classify(features[i].test).label == c for c, i in held_out.items()]))
        unseen_nn.append(np.mean([nearest_neighbour_vote(tx, taught_y, features[i].test) == c
                                  for c, i in held_out.items()]))
    seen = np.mean([memory.classify(features[i].test).label == world.category_of(i) for i in taught])
    seen_nn = np.mean([nearest_neighbour_vote(tx, taught_y, features[i].test) == world.category_of(i)
                       for i in taught])
    return {"unseen": unseen, "unseen_nn": unseen_nn, "seen": seen, "seen_nn": seen_nn,
            "nodes": memory.network.n_nodes_, "views_learned": len(taught_y), "learn_seconds": learn_seconds}


def unknown_fold(world, features, fold: int, rounds: int, seed: int, beyond: float) -> dict:
    """Flag rates of :func:`main`'s unknown-objects section for one fold."""
    from vision.config import SoinnConfig

    rng = np.random.default_rng([seed, fold, 7])
    categories = [world.categories[j] for j in rng.permutation(len(world.categories))]
    taught, untaught = categories[: len(categories) // 2], categories[len(categories) // 2:]
    order = {c: [world.instances_of(c)[j] for j in rng.permutation(len(world.instances_of(c)))] for c in taught}
    memory = ObjectClassifier(SoinnConfig(unknown_beyond=beyond), seed=seed + fold)
    plain = ObjectClassifier(seed=seed + fold)
    out: dict[str, list] = {"known": [], "untaught": [], "trusted_untaught_off": [], "trusted_untaught_on": [],
                            "accuracy_off": [], "accuracy_on": [], "classify_ms": []}
    for k in range(rounds):
        for category in taught:
            memory.learn(features[order[category][k]].learn, category)
            plain.learn(features[order[category][k]].learn, category)
        unseen = [(c, i) for c in taught for i in order[c][k + 1:]]
        strangers = [i for c in untaught for i in world.instances_of(c)]
        start = time.perf_counter()
        on_unseen = [memory.classify(features[i].test) for _, i in unseen]
        on_strangers = [memory.classify(features[i].test) for i in strangers]
        out["classify_ms"].append(1000 * (time.perf_counter() - start) / (len(unseen) + len(strangers)))
        off_strangers = [plain.classify(features[i].test) for i in strangers]
        out["known"].append(np.mean([v.label is None for v in on_unseen]))
        out["untaught"].append(np.mean([v.label is None for v in on_strangers]))
        out["trusted_untaught_off"].append(np.mean([v.confidence > 0.98 for v in off_strangers]))
        out["trusted_untaught_on"].append(np.mean([v.confidence > 0.98 for v in on_strangers]))
        out["accuracy_off"].append(np.mean([plain.classify(features[i].test).label == c for c, i in unseen]))
        out["accuracy_on"].append(np.mean([v.label == c for v, (c, _) in zip(on_unseen, unseen, strict=True)]))
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--folds", type=int, default=3, help="held-out instance per category, rotated")
    parser.add_argument("--rounds", type=int, default=5, help="instances taught per category, at most")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--workers", type=int, default=2, help="processes for the generation sample")
    parser.add_argument("--unknown-beyond", type=float, default=UNKNOWN_BEYOND,
                        help=f"soinn.unknown_beyond for the unknown-objects section (default {UNKNOWN_BEYOND}; 0: skip it)")
    args = parser.parse_args()

    rate, workers = generation_rate(args.workers)

    start = time.perf_counter()
    world = default_world()
    manifest = read_versioned_json(world.root.parent / "world.json", "robot-tutor.synthetic-world", {1})
    world.compute_features()
    features = {i: world.features(i) for i in world.instances}
    load_seconds = time.perf_counter() - start
    rounds = min(args.rounds, min(len(world.instances_of(c)) for c in world.categories) - 1)

    folds = [run_fold(world, features, f, rounds, args.seed) for f in range(args.folds)]
    beyond = args.unknown_beyond
    unknown = ([unknown_fold(world, features, f, rounds, args.seed, beyond) for f in range(args.folds)]
               if beyond > 0 else [])
    unseen = np.array([f["unseen"] for f in folds])
    unseen_nn = np.array([f["unseen_nn"] for f in folds])
    chance = 1 / len(world.categories)
    total_views = manifest.get("views", 120 * len(world))
    print(f"world {world.root}: {len(world.categories)} categories, {len(world)} instances, "
          f"{total_views} views; features loaded in {load_seconds:.1f} s")
    print(f"generation: {rate:.1f} views/s with {workers} workers, so about {total_views / rate:.0f} s "
          "for the whole world")
    print(f"object accuracy on unseen instances (mean over {args.folds} folds; chance {chance:.3f})")
    print(" taught/category   LB-SOINN          1-NN")
    for k in range(rounds):
        print(f" {k + 1:>14d}   {unseen[:, k].mean():.3f} +- {unseen[:, k].std():.3f}   "
              f"{unseen_nn[:, k].mean():.3f} +- {unseen_nn[:, k].std():.3f}")
    seen = np.mean([f["seen"] for f in folds])
    seen_nn = np.mean([f["seen_nn"] for f in folds])
    print(f"seen instances (taught views' siblings): LB-SOINN {seen:.3f}, 1-NN {seen_nn:.3f}")
    print(f"LB-SOINN nodes after {folds[0]['views_learned']} views: {folds[0]['nodes']}; "
          f"learning {np.mean([f['learn_seconds'] for f in folds]):.1f} s per fold")
    report = {}
    if unknown:
        mean = {key: np.mean([f[key] for f in unknown], axis=0) for key in unknown[0]}
        print(f"unknown objects (unknown_beyond {beyond}; {len(world.categories) // 2} categories taught, "
              f"the other {len(world.categories) - len(world.categories) // 2} never; mean over {args.folds} folds)")
        print(" taught/category   flagged: unseen of taught  never taught   unanimous never-taught: off    on"
              "   unseen accuracy: off    on")
        for k in range(len(mean["known"])):
            print(f" {k + 1:>14d}   {mean['known'][k]:>24.3f}  {mean['untaught'][k]:>12.3f}   "
                  f"{mean['trusted_untaught_off'][k]:>27.3f} {mean['trusted_untaught_on'][k]:>5.3f}   "
                  f"{mean['accuracy_off'][k]:>20.3f} {mean['accuracy_on'][k]:>5.3f}")
        print(f"flagged unknown, all rounds: unseen instances of taught classes {mean['known'].mean():.3f} "
              f"(at most {max(mean['known']):.3f} in a round), classes never taught {mean['untaught'].mean():.3f}; "
              f"{mean['classify_ms'].mean():.2f} ms per 30-view object with the rule")
        report = {"unknown_beyond": beyond,
                  "unknown_flagged_known_by_taught": {str(k + 1): round(float(v), 4) for k, v in enumerate(mean["known"])},
                  "unknown_flagged_untaught_by_taught": {str(k + 1): round(float(v), 4)
                                                         for k, v in enumerate(mean["untaught"])},
                  "unknown_flagged_known": round(float(mean["known"].mean()), 4),
                  "unknown_flagged_untaught": round(float(mean["untaught"].mean()), 4),
                  "unanimous_untaught_off": round(float(mean["trusted_untaught_off"].mean()), 4),
                  "unanimous_untaught_on": round(float(mean["trusted_untaught_on"].mean()), 4)}
    print(json.dumps({
        "categories": len(world.categories), "instances": len(world),
        "generation_views_per_s": round(rate, 1), "generation_estimate_s": round(total_views / rate),
        "chance": round(chance, 4),
        "unseen_accuracy_by_taught": {str(k + 1): round(float(unseen[:, k].mean()), 4) for k in range(rounds)},
        "unseen_accuracy_1nn_by_taught": {str(k + 1): round(float(unseen_nn[:, k].mean()), 4)
                                          for k in range(rounds)},
        "seen_accuracy": round(float(seen), 4), "seen_accuracy_1nn": round(float(seen_nn), 4),
        "folds": args.folds, "nodes": folds[0]["nodes"], **report,
    }))
    return 0


if __name__ == "__main__":
    sys.exit(main())
