"""``python -m vision classify``: name an object from its images with a saved memory."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from vision.commands._common import add_feature_options, feature_config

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


IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff")  # vision.sources' (not imported: cv2)


def check_source(args: argparse.Namespace) -> None:
    """The views named on the command line exist and can be read: checked before torch loads,
    in the user's terms (a missing path, a file that is neither an image nor a video)."""
    if args.limit < 1:
        raise ValueError("--limit must be at least 1")
    spec = args.source
    for flag, path in (("--depth", args.depth), ("--mask", args.mask)):
        if path is None:
            continue
        if not path.is_file():
            raise ValueError(f"{flag} {path}: no such file")
        if Path(spec).suffix.lower() not in IMAGE_SUFFIXES:
            raise ValueError(f"{flag} goes with a single image, not with {spec}")
    if spec.startswith("camera:"):
        if not spec[len("camera:"):]:
            raise ValueError(f"{spec}: name the camera, e.g. camera:0")
        return
    path = Path(spec)
    if not path.exists():
        raise ValueError(f"{spec}: no such file or folder")
    if path.is_dir():
        if not any(p.suffix.lower() in IMAGE_SUFFIXES for p in path.rglob("*")):
            raise ValueError(f"{spec}: the folder holds no images ({', '.join(IMAGE_SUFFIXES)})")
        return
    if path.suffix.lower() in IMAGE_SUFFIXES:
        try:
            with path.open("rb"):
                pass
        except OSError as exc:
            raise ValueError(f"{spec}: cannot read the image ({exc.strerror})") from None
        return
    import cv2

    capture = cv2.VideoCapture(str(path))
    try:
        readable = capture.isOpened() and capture.read()[0]
    finally:
        capture.release()
    if not readable:
        raise ValueError(f"{spec}: neither an image ({', '.join(IMAGE_SUFFIXES)}) nor a video file OpenCV can read")


def eye_options(args: argparse.Namespace) -> dict[str, Any]:
    if args.limit < 1:
        raise ValueError("--limit must be at least 1")
    return {"view_limit": args.limit, "cache": args.cache, "strict": args.strict}


def report_skipped(skipped, prog: str = "python -m vision") -> None:
    """One warning line on stderr: how many views were skipped, and the first few."""
    import sys

    if skipped:
        first = "; ".join(str(msg) for _, msg in skipped[:3])
        print(f"{prog}: warning: skipped {len(skipped)} unreadable view(s) (--strict fails instead): {first}"
              + (" ..." if len(skipped) > 3 else ""), file=sys.stderr)


def open_eyes(args: argparse.Namespace, create: bool = False):
    """The saved memory as :class:`vision.eyes.Eyes` (a new one if ``create`` and absent)."""
    from vision.eyes import Eyes

    if args.memory.is_dir() or args.memory.is_file():
        return Eyes.load(args.memory, feature_config(args), **eye_options(args))
    if not create:
        raise ValueError(f"{args.memory}: no such memory file")
    return Eyes(features=feature_config(args), **eye_options(args))


def run(args: argparse.Namespace) -> int:
    if not (args.memory.is_dir() or args.memory.is_file()):
        raise ValueError(f"{args.memory}: no such memory file")
    check_source(args)
    eyes = open_eyes(args)
    seen = eyes.see(source(args))
    report_skipped(eyes.skipped)
    prediction = eyes.classify(seen)
    shares = {str(k): round(float(v), 4) for k, v in sorted(prediction.shares.items(), key=lambda kv: -kv[1])}
    if args.json:
        print(json.dumps({"label": prediction.label, "confidence": round(float(prediction.confidence), 4),
                          "views": len(seen), "shares": shares, "identity": seen.identity}))
    elif prediction.label is None:
        print(f"I don't know anything yet ({len(seen)} views seen, the memory is empty)")
    else:
        print(f"{prediction.label} ({prediction.confidence:.2f} of {len(seen)} views)")
        for label, share in shares.items():
            print(f"  {label:20s} {share:.2f}")
    return 0
