"""``python -m vision classify``: name an object from its images with a saved memory."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from vision.commands._common import add_feature_options, feature_config

HELP = "classify an object (image, folder of views or camera) with a saved LB-SOINN memory"


def add_source_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("source", help="an image file, a folder of views, a video file, or camera:N")
    parser.add_argument("--depth", type=Path, help="16-bit depth PNG (mm) for a single image")
    parser.add_argument("--mask", type=Path, help="object mask for a single image")
    parser.add_argument("--limit", type=int, default=30, help="at most this many views (default 30)")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--memory", type=Path, required=True, help="memory file saved by the robot (.npz)")
    add_source_arguments(parser)
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    add_feature_options(parser)


def source_features(args: argparse.Namespace):
    """Features (n, D) of the views named on the command line."""
    from vision.features import FeatureExtractor
    from vision.sources import open_source

    source = open_source(args.source, args.depth, args.mask)
    views = source.views(args.limit)
    return FeatureExtractor(feature_config(args)).features(views)


def run(args: argparse.Namespace) -> int:
    from vision.classifier import ObjectClassifier

    if not args.memory.is_file():
        raise ValueError(f"{args.memory}: no such memory file")
    memory = ObjectClassifier.load(args.memory)
    features = source_features(args)
    prediction = memory.classify(features)
    shares = {str(k): round(float(v), 4) for k, v in sorted(prediction.shares.items(), key=lambda kv: -kv[1])}
    if args.json:
        print(json.dumps({"label": prediction.label, "confidence": round(float(prediction.confidence), 4),
                          "views": len(features), "shares": shares}))
    elif prediction.label is None:
        print(f"I don't know anything yet ({len(features)} views seen, the memory is empty)")
    else:
        print(f"{prediction.label} ({prediction.confidence:.2f} of {len(features)} views)")
        for label, share in shares.items():
            print(f"  {label:20s} {share:.2f}")
    return 0
