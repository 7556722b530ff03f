"""RGB-D views to features, end to end, on every CNN runtime side by side: the paper's real-time claim (3.1).

Measures, with the configured backbone, threads and batch size, interleaved so that every
runtime sees the same background load:
* the bare CNN forward pass on 60 images (one object's 30 views x 2 channels) on each
  runtime this machine has: torch in float32 and in bfloat16, ONNX Runtime and OpenVINO
  (the same weights, exported once; see ``FeatureConfig.runtime``);
* one object's 30 views from decoded arrays (camera frames) to features on each runtime:
  both channels preprocessed (depth -> normals -> colours) plus the CNN;
* what ``runtime: auto`` / ``precision: auto`` chose here, and the timings it chose by;
* for the fastest runtime: the 30 views from PNG files on disk, and sustained views/s over
  several objects.

Target: one object's 30 views within 1.15x of the fastest runtime's bare forward on 60
images, both measured in this run. Uses the embedded world's views when it exists, else a
small generated one. The last line printed is a JSON object with the figures.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np  # noqa: E402

from vision.autotune import installed_runtimes, probe_cpu  # noqa: E402
from vision.config import FeatureConfig  # noqa: E402
from vision.datasets import DEFAULT_DATA, RGBDDataset, WorldSpec, generate_world  # noqa: E402
from vision.datasets.synthetic import world_matches  # noqa: E402
from vision.features import FeatureExtractor  # noqa: E402

TARGET_RATIO = 1.15


def timed_together(fns: dict, repeats: int) -> tuple[dict, dict]:
    """Median and minimum wall time of each function; the runs are interleaved so that every
    one of them sees the same background load (this machine's cores are shared)."""
    for fn in fns.values():
        fn()  # warm-up
    times: dict = {name: [] for name in fns}
    for _ in range(repeats):
        for name, fn in fns.items():
            start = time.perf_counter()
            fn()
            times[name].append(time.perf_counter() - start)
    return ({name: statistics.median(t) for name, t in times.items()},
            {name: min(t) for name, t in times.items()})


def benchmark_views() -> tuple[RGBDDataset, list]:
    world = DEFAULT_DATA / "world-seed0"
    if world_matches(world, WorldSpec()):
        dataset = RGBDDataset(world)
    else:
        tmp = Path(tempfile.mkdtemp(prefix="bench-world-"))
        spec = WorldSpec(categories=("coffee_mug", "cereal_box", "apple", "soda_can"), instances=1, frames=10)
        dataset = RGBDDataset(generate_world(tmp / "world", spec, workers=1))
    return dataset, [dataset.views(i) for i in dataset.instances]


def runtimes_here(base: FeatureConfig) -> dict[str, FeatureConfig]:
    """One configuration per runtime/precision this machine can run, named "runtime/precision"."""
    configs = {f"torch/{p}": base.model_copy(update={"runtime": "torch", "precision": p})
               for p in ("float32", "bfloat16")}
    for runtime in installed_runtimes():
        configs[f"{runtime}/float32"] = base.model_copy(update={"runtime": runtime, "precision": "float32"})
    return configs


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--objects", type=int, default=4, help="objects for the sustained views/s figure")
    parser.add_argument("--batch-size", type=int, default=FeatureConfig().batch_size)
    parser.add_argument("--threads", type=int, default=FeatureConfig().threads)
    parser.add_argument("--only", nargs="*", help="runtime/precision names to compare (default: all here)")
    args = parser.parse_args()

    base = FeatureConfig(batch_size=args.batch_size, threads=args.threads)
    configs = {name: c for name, c in runtimes_here(base).items() if not args.only or name in args.only}
    extractors = {name: FeatureExtractor(config) for name, config in configs.items()}
    auto = FeatureExtractor(base)
    dataset, per_object = benchmark_views()
    rng = np.random.default_rng(0)
    chosen = [per_object[i] for i in rng.choice(len(per_object), size=min(args.objects, len(per_object)),
                                                 replace=False)]
    # One typical object (a mug, about 100 px like Washington's crops) for the 30-view figures.
    names = list(dataset.instances)
    mug = per_object[names.index("coffee_mug_1")] if "coffee_mug_1" in names else per_object[0]
    object_files = list(rng.choice(np.array(mug, dtype=object), size=30, replace=len(mug) < 30))
    object_views = [f.read() for f in object_files]
    inputs, _ = auto.prepare(object_views)

    fns = {}
    for name, extractor in extractors.items():
        fns[f"bare {name}"] = lambda e=extractor: e.embed(inputs)
        fns[f"views {name}"] = lambda e=extractor: e.features(object_views)
    fns["prepare"] = lambda: auto.prepare(object_views)
    medians, minima = timed_together(fns, args.repeats)
    bare = {name: medians[f"bare {name}"] for name in extractors}
    views = {name: medians[f"views {name}"] for name in extractors}
    fastest = min(bare, key=bare.__getitem__)
    best = extractors[fastest]

    files_median, _ = timed_together({"files": lambda: best.features([f.read() for f in object_files])}, args.repeats)
    sustained_files = [f for views_ in chosen for f in views_[:30]]
    start = time.perf_counter()
    best.features([f.read() for f in sustained_files])
    sustained = len(sustained_files) / (time.perf_counter() - start)

    cpu = probe_cpu()
    ratio = views[fastest] / bare[fastest]
    crop = np.mean([v.rgb.shape[0] * v.rgb.shape[1] for v in object_views]) ** 0.5
    print(f"CPU {cpu.signature}, native bfloat16: {cpu.bfloat16_native}; {args.threads} threads, "
          f"batch {args.batch_size}, views ~{crop:.0f}px square, from {dataset.root}")
    print(f"medians of {args.repeats} interleaved runs (cores shared: rerun, compare like with like)")
    print(f"{'runtime':22s} {'bare CNN, 60 images':>20s} {'30 views, e2e':>15s} {'ratio':>6s} "
          f"{'fastest bare / e2e':>19s}")
    for name in extractors:
        print(f"{name:22s} {bare[name]:17.3f} s {views[name]:12.3f} s {views[name] / bare[name]:6.2f} "
              f"{minima[f'bare {name}']:9.3f} / {minima[f'views {name}']:.3f}")
    print(f"preprocessing alone, 30 views x 2, one thread: {medians['prepare']:.3f} s")
    print(f"fastest: {fastest}, 30 views in {views[fastest]:.3f} s = {ratio:.2f}x its bare forward "
          f"(target {TARGET_RATIO}x); from PNG files {files_median['files']:.3f} s; "
          f"sustained {sustained:.1f} views/s ({len(sustained_files)} views from files)")
    print(f"auto chose {auto.runtime}/{auto.precision}"
          + (f" by {auto.timings}" if auto.timings else " (nothing to choose)"))
    print(json.dumps({
        "bare_cnn_60_images_s": {name: round(t, 3) for name, t in bare.items()},
        "object_30_views_s": {name: round(t, 3) for name, t in views.items()},
        "fastest": fastest,
        "fastest_bare_cnn_60_images_s": round(bare[fastest], 3),
        "fastest_object_30_views_s": round(views[fastest], 3),
        "ratio_to_bare_cnn": round(ratio, 3),
        "target_ratio": TARGET_RATIO,
        "meets_target": bool(ratio <= TARGET_RATIO),
        "speedup_over_torch_float32": round(bare["torch/float32"] / bare[fastest], 2) if "torch/float32" in bare else None,
        "object_30_views_from_files_s": round(files_median["files"], 3),
        "preprocess_30_views_one_thread_s": round(medians["prepare"], 3),
        "views_per_s": round(sustained, 2),
        "auto": f"{auto.runtime}/{auto.precision}",
        "auto_is_fastest": f"{auto.runtime}/{auto.precision}" == fastest,
        "cpu": cpu.signature,
        "bfloat16_native": cpu.bfloat16_native,
        "threads": args.threads,
        "batch_size": args.batch_size,
    }))
    return 0


if __name__ == "__main__":
    sys.exit(main())
