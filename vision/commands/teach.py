"""``python -m vision teach``: learn an object's views under a label, into a memory file."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from vision.commands._checks import MEMORY_FILE, check_memory, check_source
from vision.commands._common import (
    add_feature_options,
    add_wait_option,
    feature_config,
    memory_lock,
    report_skipped,
)
from vision.commands.classify import add_source_arguments, open_eyes, source

HELP = "teach the memory an object: learn its views (image, folder or camera) under a label"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--memory", type=Path, required=True, help="memory file (.npz), created if absent")
    parser.add_argument("label", help="the object's name, e.g. coffee_mug")
    add_source_arguments(parser)
    add_feature_options(parser)
    add_wait_option(parser)


def run(args: argparse.Namespace) -> int:
    label = args.label.strip().lower().replace(" ", "_")
    if not label or label.startswith("-"):
        raise ValueError(f"{args.label!r} is not a label: give the object's name, e.g. coffee_mug")
    check_source(args)  # all before torch loads
    feature_config(args)
    if (args.memory / MEMORY_FILE if args.memory.is_dir() else args.memory).exists():
        check_memory(args.memory)
    with memory_lock(args.memory, args.wait):  # load, learn and save as one step: no lesson is lost
        eyes = open_eyes(args, create=True)
        seen = eyes.see(source(args))
        report_skipped(args, eyes.skipped)
        lesson = eyes.learn(seen, label)
        if lesson is None:
            raise ValueError(f"{args.source}: none of the {len(seen)} views shows anything (blank, black or "
                             "noise frames): nothing learned, the memory is unchanged")
        written = eyes.save(args.memory)
    print(json.dumps({"memory": str(written), "label": label, "lesson": lesson, "views": len(seen),
                      "identity": seen.identity, "classes": [str(c) for c in eyes.classes_]}))
    return 0
