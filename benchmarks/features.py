"""RGB-D views to features, end to end: the paper's real-time claim (section 3.1).

Measures, with the configured backbone, threads, batch size and precision (the default
"auto" runs bfloat16 where the CPU has it natively, see ``FeatureConfig.precision``):
* the bare CNN forward pass on 60 images (one object's 30 views x 2 channels);
* one object's 30 views from decoded arrays (camera frames) to features: both
  channels preprocessed (depth -> normals -> colours) plus the CNN;
* the same from PNG files on disk;
* sustained views/s end to end over several objects.

Target: 30 views in under 1 s, within 1.2x of the bare CNN time on 60 images.
Uses the embedded world's views when it exists, else a small generated one.
The last line printed is a JSON object with the figures.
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

from vision.config import FeatureConfig  # noqa: E402
from vision.datasets import DEFAULT_DATA, RGBDDataset, WorldSpec, generate_world  # noqa: E402
from vision.datasets.synthetic import world_matches  # noqa: E402
from vision.features import FeatureExtractor  # noqa: E402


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


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--objects", type=int, default=4, help="objects for the sustained views/s figure")
    parser.add_argument("--precision", choices=("auto", "float32", "bfloat16"), default=FeatureConfig().precision)
    parser.add_argument("--batch-size", type=int, default=FeatureConfig().batch_size)
    parser.add_argument("--threads", type=int, default=FeatureConfig().threads)
    args = parser.parse_args()

    config = FeatureConfig(precision=args.precision, batch_size=args.batch_size, threads=args.threads)
    extractor = FeatureExtractor(config)
    dataset, per_object = benchmark_views()
    rng = np.random.default_rng(0)
    chosen = [per_object[i] for i in rng.choice(len(per_object), size=min(args.objects, len(per_object)),
                                                 replace=False)]
    # One typical object (a mug, about 100 px like Washington's crops) for the 30-view figures.
    names = list(dataset.instances)
    mug = per_object[names.index("coffee_mug_1")] if "coffee_mug_1" in names else per_object[0]
    object_files = list(rng.choice(np.array(mug, dtype=object), size=30, replace=len(mug) < 30))
    object_views = [f.read() for f in object_files]
    inputs, _ = extractor.prepare(object_views)

    medians, minima = timed_together({
        "bare": lambda: extractor.embed(inputs),
        "arrays": lambda: extractor.features(object_views),
        "prepare": lambda: extractor.prepare(object_views),
        "files": lambda: extractor.features([f.read() for f in object_files]),
    }, args.repeats)
    bare, from_arrays, preprocess, from_files = (medians[k] for k in ("bare", "arrays", "prepare", "files"))

    sustained_files = [f for views in chosen for f in views[:30]]
    start = time.perf_counter()
    extractor.features([f.read() for f in sustained_files])
    sustained = len(sustained_files) / (time.perf_counter() - start)

    crop = np.mean([v.rgb.shape[0] * v.rgb.shape[1] for v in object_views]) ** 0.5
    print(f"backbone {extractor.key}, {extractor.precision} (precision {config.precision!r}), "
          f"{config.threads} threads, batch {config.batch_size}, views ~{crop:.0f}px square, from {dataset.root}")
    print(f"medians of {args.repeats} interleaved runs (cores shared: rerun, compare like with like)")
    print(f"bare CNN, 60 images:            {bare:.3f} s  ({60 / bare:.1f} images/s)")
    print(f"preprocessing, 30 views x 2:    {preprocess:.3f} s")
    print(f"30 views from arrays, e2e:      {from_arrays:.3f} s  ({from_arrays / bare:.2f}x the bare CNN)")
    print(f"30 views from PNG files, e2e:   {from_files:.3f} s  ({from_files / bare:.2f}x the bare CNN)")
    print(f"sustained, {len(sustained_files)} views from files:  {sustained:.1f} views/s")
    print(f"fastest runs: bare CNN {minima['bare']:.3f} s, 30 views from arrays {minima['arrays']:.3f} s "
          f"({minima['arrays'] / minima['bare']:.2f}x)")
    print(json.dumps({
        "views_per_s": round(sustained, 2),
        "object_30_views_s": round(from_arrays, 3),
        "object_30_views_from_files_s": round(from_files, 3),
        "bare_cnn_60_images_s": round(bare, 3),
        "preprocess_30_views_s": round(preprocess, 3),
        "ratio_to_bare_cnn": round(from_arrays / bare, 3),
        "bare_cnn_60_images_min_s": round(minima["bare"], 3),
        "object_30_views_min_s": round(minima["arrays"], 3),
        "target_s": 1.0,
        "target_ratio": 1.2,
        "meets_target": bool(from_arrays < 1.0 and from_arrays / bare <= 1.2),
        "precision": extractor.precision,
        "threads": config.threads,
        "batch_size": config.batch_size,
    }))
    return 0


if __name__ == "__main__":
    sys.exit(main())
