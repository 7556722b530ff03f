"""``python -m vision generate``: write the embedded synthetic world in the Washington layout."""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

HELP = "generate the embedded synthetic RGB-D world (Washington layout) into a folder"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("out", nargs="?", type=Path,
                        help="folder to write (default: data/world-seed<SEED>, reused when up to date)")
    parser.add_argument("--seed", type=int, default=0, help="world seed (default 0)")
    parser.add_argument("--categories", help="comma-separated subset of the catalogue's categories")
    parser.add_argument("--instances", type=int, help="instances per category (default: the catalogue's)")
    parser.add_argument("--frames", type=int, help="frames per turn of the turntable (default 40)")
    parser.add_argument("--workers", type=int, default=0, help="processes (default: one per CPU)")
    parser.add_argument("--force", action="store_true",
                        help="replace a world generated there before (never a folder of other files)")
    parser.add_argument("--wait", action="store_true", help="wait for another generator of the same folder")


def run(args: argparse.Namespace) -> int:
    from vision.datasets import DEFAULT_DATA, RGBDDataset
    from vision.datasets.synthetic import (
        FRAMES,
        WorldSpec,
        check_world_target,
        generate_world,
        world_folder_name,
        world_matches,
    )

    if args.instances is not None and args.instances < 1 or args.frames is not None and args.frames < 1:
        raise ValueError("--instances and --frames must be at least 1")
    if args.workers < 0:
        raise ValueError("--workers must be 0 (one per CPU) or more")
    categories = tuple(c.strip() for c in args.categories.split(",") if c.strip()) if args.categories else None
    if args.categories is not None and not categories:
        raise ValueError("--categories: name at least one category, e.g. apple,coffee_mug")
    spec = WorldSpec(seed=args.seed, categories=categories, instances=args.instances,
                     frames=args.frames or FRAMES)
    out = args.out or DEFAULT_DATA / world_folder_name(spec)
    start = time.perf_counter()
    reused = not args.force and world_matches(out, spec)
    if not reused:
        check_world_target(out, spec, replace=args.force)  # before any work: nothing of the user's is touched
        generate_world(out, spec, workers=args.workers or None, replace=args.force, wait=args.wait)
    dataset = RGBDDataset(out)
    views = sum(len(dataset.views(i)) for i in dataset.instances)
    print(json.dumps({"root": str(dataset.root), "categories": len(dataset.categories),
                      "instances": len(dataset), "views": views, "reused": reused,
                      "seconds": round(time.perf_counter() - start, 1)}))
    return 0
