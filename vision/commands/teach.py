"""``python -m vision teach``: learn an object's views under a label, into a memory file."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from vision.commands._common import add_feature_options
from vision.commands.classify import add_source_arguments, source_features

HELP = "teach the memory an object: learn its views (image, folder or camera) under a label"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--memory", type=Path, required=True, help="memory file (.npz), created if absent")
    parser.add_argument("label", help="the object's name, e.g. coffee_mug")
    add_source_arguments(parser)
    add_feature_options(parser)


def run(args: argparse.Namespace) -> int:
    from vision.classifier import ObjectClassifier

    label = args.label.strip().lower().replace(" ", "_")
    memory = ObjectClassifier.load(args.memory) if args.memory.exists() else ObjectClassifier()
    features = source_features(args)
    memory.learn(features, label)
    memory.save(args.memory)
    print(json.dumps({"memory": str(args.memory), "label": label, "views": len(features),
                      "classes": [str(c) for c in memory.classes_]}))
    return 0
