"""LB-SOINN speed and accuracy (issue 3). Prints its figures; the last line is JSON.

* learning throughput (samples/s) at d = 1280 once the network holds about 2000 nodes,
  on synthetic CNN-like features (non-negative; 700 classes, each a 6-d manifold of views
  plus noise; with denoising on, its class guard then holds ~2000 nodes: the defaults, without
  denoising, keep nearly every sample of this stream and would measure N of about 13,000 instead),
  as wall-clock rate and as rate per CPU-second (the machine is shared: both are printed);
* latency of classifying one 30-view object against that network (unchanged, as when
  the robot looks at objects in turn), and the robot's cycle: teaching an object's 30
  views, then classifying the next object with the changed network;
* accuracy on scikit-learn's digits (online, one pass, 70/30 stratified held-out split),
  with the defaults (no denoising, an image labelled by eq. (1)), with images labelled by
  their nearest node (``decision="nearest"``), with denoising, and without load balancing,
  beside scikit-learn's 1-nearest-neighbour on the same split
  and the published ESOINN figure (94.3% on optdigits, Shen et al. 2007).

Run: .venv/bin/python benchmarks/soinn.py
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from vision.soinn import LBSOINN  # noqa: E402

D, CLASSES, MANIFOLD, SPREAD = 1280, 700, 6, 0.15


def synthetic_stream(rng: np.random.Generator, centres: np.ndarray, axes: np.ndarray, n: int):
    y = rng.integers(0, CLASSES, n)
    z = rng.normal(0, 1, (n, MANIFOLD)).astype(np.float32)
    X = centres[y] + np.einsum("nk,nkd->nd", z, axes[y]) + rng.normal(0, 0.02, (n, D)).astype(np.float32)
    return np.maximum(X, 0), y


def speed() -> dict[str, float]:
    rng = np.random.default_rng(0)
    centres = rng.gamma(2.0, 0.25, (CLASSES, D)).astype(np.float32)
    axes = (rng.normal(0, 1, (CLASSES, MANIFOLD, D)) * SPREAD).astype(np.float32)
    net = LBSOINN(denoise=True)  # holds N near 2000 (see the docstring)
    for _ in range(5):  # grow to about 2000 nodes first
        net.partial_fit(*synthetic_stream(rng, centres, axes, 2000))
    X, y = synthetic_stream(rng, centres, axes, 10_000)
    nodes_before = net.n_nodes_
    start, cpu = time.perf_counter(), time.process_time()
    net.partial_fit(X, y)
    learn_s, learn_cpu = time.perf_counter() - start, time.process_time() - cpu
    nodes_after = net.n_nodes_
    obj, _ = synthetic_stream(rng, centres, axes, 30)
    net.classify_object(obj)  # warm caches
    times = []
    for _ in range(200):
        t = time.perf_counter()
        net.classify_object(obj)
        times.append(time.perf_counter() - t)
    # the robot's cycle: teach an object's 30 views, then classify the next object (the
    # first query of a changed network: no packed nodes yet, and nodes cold in the cache)
    teach, after = [], []
    for _ in range(50):
        views, labels = synthetic_stream(rng, centres, axes, 30)
        t = time.perf_counter()
        net.partial_fit(views, np.full(30, labels[0]))
        teach.append(time.perf_counter() - t)
        t = time.perf_counter()
        net.classify_object(obj)
        after.append(time.perf_counter() - t)
    return {
        "learn_samples_per_s": len(X) / learn_s,
        "learn_samples_per_cpu_s": len(X) / learn_cpu,
        "nodes_during_learning": (nodes_before + nodes_after) / 2,
        "nodes_after": nodes_after,
        "classify_30_views_ms_median": 1e3 * float(np.median(times)),
        "classify_30_views_ms_p90": 1e3 * float(np.percentile(times, 90)),
        "classify_30_views_ms_min": 1e3 * float(np.min(times)),
        "teach_30_views_ms_median": 1e3 * float(np.median(teach)),
        "classify_after_teaching_ms_median": 1e3 * float(np.median(after)),
    }


def digits() -> dict[str, float]:
    from sklearn.datasets import load_digits
    from sklearn.model_selection import train_test_split
    from sklearn.neighbors import KNeighborsClassifier

    X, y = load_digits(return_X_y=True)
    Xtr, Xte, ytr, yte = train_test_split(X.astype(np.float32), y, test_size=0.3, random_state=0, stratify=y)
    out = {"digits_1nn": KNeighborsClassifier(1).fit(Xtr, ytr).score(Xte, yte), "esoinn_published_optdigits": 0.943}
    variants = (("digits_lbsoinn_default", {}), ("digits_lbsoinn_nearest_decision", {"decision": "nearest"}),
                ("digits_lbsoinn_with_denoise", {"denoise": True}),
                ("digits_lbsoinn_no_balance", {"load_balance": False}))
    for name, kw in variants:
        net = LBSOINN(**kw).partial_fit(Xtr, ytr)
        out[name] = float((net.predict(Xte) == yte).mean())
        out[name + "_nodes"] = net.n_nodes_
    return out


def main() -> None:
    figures = {**speed(), **digits()}
    for key, value in figures.items():
        print(f"{key:34s} {value:.4g}" if isinstance(value, float) else f"{key:34s} {value}")
    print(json.dumps({k: round(v, 4) if isinstance(v, float) else v for k, v in figures.items()}))


if __name__ == "__main__":
    main()
