"""``python -m vision teach``: learn an object's views under a label, into a memory file."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from vision.commands._common import add_feature_options
from vision.commands.classify import add_source_arguments, open_eyes, source

HELP = "teach the memory an object: learn its views (image, folder or camera) under a label"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--memory", type=Path, required=True, help="memory file (.npz), created if absent")
    parser.add_argument("label", help="the object's name, e.g. coffee_mug")
    add_source_arguments(parser)
    add_feature_options(parser)


def run(args: argparse.Namespace) -> int:
    label = args.label.strip().lower().replace(" ", "_")
    eyes = open_eyes(args, create=True)
    seen = eyes.see(source(args))
    lesson = eyes.learn(seen, label)
    written = eyes.save(args.memory)
    print(json.dumps({"memory": str(written), "label": label, "lesson": lesson, "views": len(seen),
                      "identity": seen.identity, "classes": [str(c) for c in eyes.classes_]}))
    return 0
