"""``python -m vision features``: extract and cache the CNN features of a dataset's sampled views."""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from vision.commands._common import add_feature_options, feature_config, report_skipped

HELP = "compute and cache the features of a dataset (default: the embedded world)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("dataset", nargs="?", type=Path,
                        help="a Washington-layout folder (default: the embedded world, generated if needed)")
    parser.add_argument("--cache", type=Path, help="feature cache folder (default: .cache)")
    parser.add_argument("--instances", help="comma-separated instances (default: all)")
    parser.add_argument("--strict", action="store_true",
                        help="fail on an incomplete view (default: skip it, with a count at the end)")
    add_feature_options(parser)


def run(args: argparse.Namespace) -> int:
    if args.dataset is not None and not args.dataset.is_dir():
        raise ValueError(f"{args.dataset}: no such folder" if not args.dataset.exists() else
                         f"{args.dataset}: not a folder (a Washington RGB-D folder, e.g. rgbd-dataset/)")
    if args.instances is not None and not [i for i in args.instances.split(",") if i.strip()]:
        raise ValueError("--instances: name at least one instance, e.g. apple_1,apple_2")
    features = feature_config(args)  # checked before torch loads
    from vision.config import DatasetConfig
    from vision.datasets import DEFAULT_CACHE, RGBDDataset, default_world

    cache = args.cache or DEFAULT_CACHE
    if args.dataset is None:
        dataset = default_world(DatasetConfig(), features, cache=cache, strict=args.strict)
    else:
        dataset = RGBDDataset(args.dataset, DatasetConfig(), features, cache, strict=args.strict)
    chosen = [i.strip() for i in args.instances.split(",") if i.strip()] if args.instances else list(dataset.instances)
    unknown = [name for name in chosen if name not in dataset.instances]  # fail before any work
    if unknown:
        raise ValueError(f"no instance {', '.join(unknown[:5])} in {dataset.root} "
                         f"(it has {len(dataset.instances)}, e.g. {', '.join(dataset.instances[:3])})")
    start = time.perf_counter()
    computed = dataset.compute_features(chosen)
    seconds = time.perf_counter() - start
    learn, test = dataset.features(chosen[0])
    print(json.dumps({"root": str(dataset.root), "instances": len(chosen), "computed_views": computed,
                      "learn_views": len(learn), "test_views": len(test), "dim": int(learn.shape[1]),
                      "cache": str(dataset.cache_folder), "seconds": round(seconds, 1),
                      "skipped_views": len(dataset.skipped)}))
    report_skipped(args, dataset.skipped)
    return 0
