"""``python -m vision features``: extract and cache the CNN features of a dataset's sampled views."""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from vision.commands._common import add_feature_options, feature_config

HELP = "compute and cache the features of a dataset (default: the embedded world)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("dataset", nargs="?", type=Path,
                        help="a Washington-layout folder (default: the embedded world, generated if needed)")
    parser.add_argument("--cache", type=Path, help="feature cache folder (default: .cache)")
    parser.add_argument("--instances", help="comma-separated instances (default: all)")
    add_feature_options(parser)


def run(args: argparse.Namespace) -> int:
    from vision.config import DatasetConfig
    from vision.datasets import DEFAULT_CACHE, RGBDDataset, default_world

    features = feature_config(args)
    cache = args.cache or DEFAULT_CACHE
    if args.dataset is None:
        dataset = default_world(DatasetConfig(), features, cache=cache)
    else:
        dataset = RGBDDataset(args.dataset, DatasetConfig(), features, cache)
    chosen = [i.strip() for i in args.instances.split(",") if i.strip()] if args.instances else list(dataset.instances)
    for name in chosen:
        dataset.category_of(name)  # unknown instances fail before any work
    start = time.perf_counter()
    computed = dataset.compute_features(chosen)
    seconds = time.perf_counter() - start
    learn, test = dataset.features(chosen[0])
    print(json.dumps({"root": str(dataset.root), "instances": len(chosen), "computed_views": computed,
                      "learn_views": len(learn), "test_views": len(test), "dim": int(learn.shape[1]),
                      "cache": str(dataset.cache_folder), "seconds": round(seconds, 1)}))
    return 0
