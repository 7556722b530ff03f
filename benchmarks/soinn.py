"""LB-SOINN: size, speed and accuracy of the robot's memory (issues 3 and 15). Prints its
figures; the last line is JSON.

Every section runs two settings side by side, in one process:

* ``today``: the defaults (``threshold_scale`` 1.5, denoising, the novelty rule; see
  ``vision/soinn.py`` Q7, Q13, Q14);
* ``esoinn``: version 1's defaults (ESOINN's thresholds, ``threshold_scale`` 1, no
  denoising, no novelty rule, eq. (1) over all of a class's nodes), which kept nearly
  every view as a node;
* in the robot's regime also ``today_float32_search``: today's defaults with the learning
  search's products in float32 (the default takes them in bfloat16 where the CPU has it
  natively, made exact where a decision needs it: ``vision/_soinn_search.py``), the same
  network to rounding, so the two rates compare the searches.

Sections:

1. The robot's regime: objects taught one at a time, 60 correlated views each (synthetic
   turntable features at d = 1280, fitted to the embedded world's CNN features: see
   ``benchmarks/turntable.py``), 400 objects of 50 classes (24,000 views). Nodes per view
   learned, memory bytes (the saved arrays), learning rate over all and per 4,000 views
   (wall clock and per CPU second: the machine may be shared), a lesson's time, a 30-view
   classification of an unchanged memory against one bare product of 30 views with the
   nodes (medians, interleaved), the first classification after a lesson, and accuracy on
   100 unseen objects (2 per class; the novelty rule off, and the share it flags) against
   1-NN over every view learned.
2. A long life: 100,000 views (1,667 objects of 100 classes): per 10,000 views, the
   learning rate, nodes, bytes, classification time and the novelty scale, for the three
   settings of the regime. Each runs until ``--budget`` seconds of learning (``esoinn``
   slows as it grows) and reports how far it got.
3. Accuracy on scikit-learn's digits (online, one pass, 70/30 stratified split): today's
   defaults, ESOINN's, the nearest-node decision, no load balancing; 1-NN and the
   published ESOINN figure (94.3% on optdigits, Shen et al. 2007) for reference.

Run: nice -n 10 .venv/bin/python benchmarks/soinn.py [--views 24000] [--life 100000] [--budget 120]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from benchmarks.turntable import Turntable  # noqa: E402
from vision._torch import products  # noqa: E402
from vision.soinn import LBSOINN  # noqa: E402

SETTINGS = {"today": {}, "esoinn": {"threshold_scale": 1.0, "denoise": False, "unknown_beyond": None, "class_nodes": None}}
#: The regime also runs today's memory with the learning search in float32 (``vision._soinn_search``):
#: the same network, to rounding, so only its time differs from ``today``'s.
REGIME_SETTINGS = {"today": ({}, "auto"), "today_float32_search": ({}, "float32"),
                   "esoinn": (SETTINGS["esoinn"], "auto")}
VIEWS, CLASSES = 60, 50


def memory_bytes(net: LBSOINN) -> int:
    """Bytes of the memory as saved (its arrays; the file adds a few hundred)."""
    return int(sum(a.nbytes for a in net.to_arrays().values()))


class Clock:
    """Wall-clock and CPU seconds of the blocks timed with it."""

    def __init__(self) -> None:
        self.wall = self.cpu = 0.0

    def __enter__(self) -> Clock:
        self._start = (time.perf_counter(), time.process_time())
        return self

    def __exit__(self, *_: object) -> None:
        self.wall += time.perf_counter() - self._start[0]
        self.cpu += time.process_time() - self._start[1]


def classification_times(net: LBSOINN, views: np.ndarray, repeats: int = 60) -> tuple[float, float]:
    """Medians (ms) of classifying ``views`` with an unchanged memory and of one bare product
    of the views with the nodes, interleaved so that both see the same load."""
    nodes = net.nodes_
    net.classify_object(views)  # the unchanged memory's caches (packed nodes) as the robot has them
    net.classify_object(views)
    products(views, nodes)
    ours, bare = [], []
    for _ in range(repeats):
        start = time.perf_counter()
        net.classify_object(views)
        ours.append(time.perf_counter() - start)
        start = time.perf_counter()
        products(views, nodes)
        bare.append(time.perf_counter() - start)
    return 1e3 * float(np.median(ours)), 1e3 * float(np.median(bare))


def one_nn_accuracy(X: np.ndarray, y: np.ndarray, objects: list[tuple[int, np.ndarray]]) -> float:
    """Object accuracy of a 1-NN vote (Euclidean) over every view learned."""
    sq = np.einsum("ij,ij->i", X, X)
    right = 0
    for label, views in objects:
        nearest = np.argmin(sq[None, :] - 2 * products(views, X), axis=1)
        right += int(np.bincount(y[nearest]).argmax() == label)
    return right / len(objects)


def regime(views: int, seed: int) -> dict[str, float]:
    world = Turntable(CLASSES, seed)
    rng = np.random.default_rng(seed + 1)
    lessons = [(int(c), world.lesson(int(c), rng)) for c in rng.integers(0, CLASSES, views // VIEWS)]
    unseen = [(c, world.lesson(c, rng, 30)) for c in range(CLASSES) for _ in range(2)]
    probe = world.lesson(0, rng, 30)
    out: dict[str, float] = {"regime_views": len(lessons) * VIEWS, "regime_objects": len(lessons)}
    X = np.concatenate([v for _, v in lessons])
    y = np.repeat([c for c, _ in lessons], VIEWS)
    out["regime_1nn_accuracy"] = one_nn_accuracy(X, y, unseen)
    warm = LBSOINN()  # the compiled kernels load before any clock runs
    for label, lesson in lessons[:3]:
        warm.partial_fit(lesson, [label] * VIEWS).classify_object(probe)
    for name, (params, search) in REGIME_SETTINGS.items():
        net = LBSOINN(**params)
        net._search = search
        total, block, rates, lesson_ms, mark = Clock(), Clock(), [], [], 0
        for label, lesson in lessons:
            with total, block:
                start = time.perf_counter()
                net.partial_fit(lesson, [label] * VIEWS)
                lesson_ms.append(1e3 * (time.perf_counter() - start))
            if net.n_inputs_ - mark >= 4000:
                rates.append(round((net.n_inputs_ - mark) / block.wall))
                block, mark = Clock(), net.n_inputs_
        ours, bare = classification_times(net, probe)
        after = []
        for label, lesson in lessons[:20]:  # the robot's cycle: a lesson, then the next object
            net.partial_fit(lesson[:30], [label] * 30)
            start = time.perf_counter()
            net.classify_object(probe)
            after.append(1e3 * (time.perf_counter() - start))
        votes = [net.classify_object(v) for _, v in unseen]
        flagged = float(np.mean([v.label is None for v in votes]))
        rule = net.unknown_beyond
        net.set_params(unknown_beyond=None)
        accuracy = float(np.mean([net.classify_object(v).label == c for c, v in unseen]))
        net.set_params(unknown_beyond=rule)
        out.update({
            f"regime_{name}_nodes": net.n_nodes_, f"regime_{name}_nodes_per_view": net.n_nodes_ / net.n_inputs_,
            f"regime_{name}_bytes": memory_bytes(net),
            f"regime_{name}_learn_samples_per_s": len(X) / total.wall,
            f"regime_{name}_learn_samples_per_cpu_s": len(X) / total.cpu,
            f"regime_{name}_learn_samples_per_s_by_4000": rates,
            f"regime_{name}_lesson_60_views_ms_median": float(np.median(lesson_ms)),
            f"regime_{name}_classify_30_views_ms": ours, f"regime_{name}_bare_product_ms": bare,
            f"regime_{name}_classify_over_bare_product": ours / bare,
            f"regime_{name}_classify_after_lesson_ms_median": float(np.median(after)),
            f"regime_{name}_unseen_accuracy": accuracy, f"regime_{name}_unseen_flagged_unknown": flagged,
        })
    return out


def long_life(views: int, budget: float, seed: int) -> dict[str, object]:
    world = Turntable(2 * CLASSES, seed + 7)
    rng = np.random.default_rng(seed + 8)
    lessons = [(int(c), world.lesson(int(c), rng)) for c in rng.integers(0, world.classes, views // VIEWS)]
    probe = world.lesson(1, rng, 30)
    out: dict[str, object] = {"life_views": len(lessons) * VIEWS}
    for name, (params, search) in REGIME_SETTINGS.items():
        net = LBSOINN(**params)
        net._search = search
        clock, block, rows, mark = Clock(), Clock(), [], 0
        for k, (label, lesson) in enumerate(lessons, 1):
            with clock, block:
                net.partial_fit(lesson, [label] * VIEWS)
            if net.n_inputs_ - mark >= 10_000 or k == len(lessons) or clock.wall > budget:
                ours, bare = classification_times(net, probe, 20)
                rows.append({"views": net.n_inputs_, "samples_per_s": round((net.n_inputs_ - mark) / block.wall),
                             "per_cpu_s": round((net.n_inputs_ - mark) / block.cpu), "nodes": net.n_nodes_,
                             "bytes": memory_bytes(net), "classify_ms": round(ours, 2),
                             "bare_product_ms": round(bare, 2), "scale": round(net.distance_scale_, 4)})
                block, mark = Clock(), net.n_inputs_
            if clock.wall > budget:
                break
        out[f"life_{name}"] = rows
    return out


def digits() -> dict[str, float]:
    from sklearn.datasets import load_digits
    from sklearn.model_selection import train_test_split
    from sklearn.neighbors import KNeighborsClassifier

    X, y = load_digits(return_X_y=True)
    Xtr, Xte, ytr, yte = train_test_split(X.astype(np.float32), y, test_size=0.3, random_state=0, stratify=y)
    out = {"digits_1nn": KNeighborsClassifier(1).fit(Xtr, ytr).score(Xte, yte), "esoinn_published_optdigits": 0.943}
    variants = (("digits_today", {}), ("digits_esoinn", SETTINGS["esoinn"]),
                ("digits_today_nearest_decision", {"decision": "nearest"}),
                ("digits_today_no_balance", {"load_balance": False}))
    for name, kw in variants:
        net = LBSOINN(**kw).partial_fit(Xtr, ytr)
        out[name] = float((net.predict(Xte) == yte).mean())
        out[name + "_nodes"] = net.n_nodes_
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--views", type=int, default=24_000, help="views of the robot's regime (60 per object)")
    parser.add_argument("--life", type=int, default=100_000, help="views of the long life (0: skip it)")
    parser.add_argument("--budget", type=float, default=120.0, help="seconds of learning per setting in the long life")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    figures: dict[str, object] = {**regime(args.views, args.seed)}
    if args.life:
        figures.update(long_life(args.life, args.budget, args.seed))
    figures.update(digits())
    for key, value in figures.items():
        if isinstance(value, list) and value and isinstance(value[0], dict):
            print(key)
            for row in value:
                print("   " + "  ".join(f"{k} {v}" for k, v in row.items()))
        else:
            print(f"{key:48s} {value:.4g}" if isinstance(value, float) else f"{key:48s} {value}")
    print(json.dumps({k: round(v, 4) if isinstance(v, float) else v for k, v in figures.items()}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
