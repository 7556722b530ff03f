"""``python -m vision classify``: name an object from its images with a saved memory."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from vision.commands._checks import MEMORY_FILE, check_memory, check_source
from vision.commands._common import add_feature_options, feature_config, report_skipped

HELP = "classify an object (image, folder of views or camera) with a saved LB-SOINN memory"


def add_source_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("source", help="an image file, a folder of views, a video file, or camera:N")
    parser.add_argument("--depth", type=Path, help="16-bit depth PNG (mm) for a single image")
    parser.add_argument("--mask", type=Path, help="object mask for a single image")
    parser.add_argument("--limit", type=int, default=30, help="at most this many views (default 30)")
    parser.add_argument("--cache", type=Path, help="feature cache folder: images seen before skip the CNN")
    parser.add_argument("--strict", action="store_true",
                        help="fail on an unreadable view of a folder (default: skip it with a warning)")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--memory", type=Path, required=True, help="memory file saved by the robot (.npz)")
    add_source_arguments(parser)
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    add_feature_options(parser)


def source(args: argparse.Namespace) -> Any:
    """The views named on the command line, in a form :class:`vision.eyes.Eyes` takes."""
    if args.depth is not None or args.mask is not None:
        from vision.sources import ImageSource

        return ImageSource(args.source, args.depth, args.mask)
    return args.source


def eye_options(args: argparse.Namespace) -> dict[str, Any]:
    return {"view_limit": args.limit, "cache": args.cache, "strict": args.strict}


def open_eyes(args: argparse.Namespace, create: bool = False):
    """The saved memory as :class:`vision.eyes.Eyes` (a new one if ``create`` and absent)."""
    from vision.eyes import Eyes

    saved = args.memory / MEMORY_FILE if args.memory.is_dir() else args.memory
    if saved.is_file():
        return Eyes.load(args.memory, feature_config(args), **eye_options(args))
    if not create:
        raise ValueError(f"{args.memory}: no such memory file")
    return Eyes(features=feature_config(args), **eye_options(args))


def run(args: argparse.Namespace) -> int:
    check_memory(args.memory)  # all three before torch loads
    check_source(args)
    feature_config(args)
    eyes = open_eyes(args)
    seen = eyes.see(source(args))
    report_skipped(args, eyes.skipped)
    prediction = eyes.classify(seen)
    shares = {str(k): round(float(v), 4) for k, v in sorted(prediction.shares.items(), key=lambda kv: -kv[1])}
    if args.json:
        print(json.dumps({"label": prediction.label, "confidence": round(float(prediction.confidence), 4),
                          "views": len(seen), "shares": shares, "identity": seen.identity}))
    elif prediction.label is None and not eyes.classes_:
        print(f"I don't know anything yet ({len(seen)} views seen, the memory is empty)")
    elif prediction.label is None:  # nothing seen, or nothing near what was taught (soinn.unknown_beyond)
        print(f"I don't know what this is ({len(seen)} views seen, none like anything I know)")
    else:
        print(f"{prediction.label} ({prediction.confidence:.2f} of {len(seen)} views)")
        for label, share in shares.items():
            print(f"  {label:20s} {share:.2f}")
    return 0
