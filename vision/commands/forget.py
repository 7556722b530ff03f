"""``python -m vision forget``: remove a label, or undo one lesson, in a memory file."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from vision.commands._checks import check_memory
from vision.commands._common import add_wait_option, memory_lock

HELP = "forget a label (the class and its lessons) or one lesson (--lesson N, as teach printed it)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--memory", type=Path, required=True, help="memory file (.npz) saved by teach")
    what = parser.add_mutually_exclusive_group(required=True)
    what.add_argument("label", nargs="?", help="the label to forget, e.g. coffee_mug")
    what.add_argument("--lesson", type=int, help="the id of the lesson to undo exactly (the others are replayed)")
    parser.add_argument("--list", action="store_true", help="also print the lessons left")
    add_wait_option(parser)


def run(args: argparse.Namespace) -> int:
    header = check_memory(args.memory)  # the file, the label or the lesson: before torch loads
    target = args.lesson if args.lesson is not None else args.label.strip().lower().replace(" ", "_")
    if args.lesson is not None and args.lesson not in header.lessons:
        raise ValueError(f"{args.memory}: no lesson {args.lesson} (lessons: {list(header.lessons)})")
    if args.lesson is None and target not in header.labels:
        raise ValueError(f"{args.memory}: no label {target!r} ("
                         + (f"labels: {', '.join(header.labels)})" if header.labels else "the memory is empty)"))
    from vision.eyes import Eyes

    with memory_lock(args.memory, args.wait):
        eyes = Eyes.load(args.memory)
        try:
            gone = eyes.forget(target)
        except KeyError as exc:
            raise ValueError(f"{args.memory}: {exc.args[0]}") from None
        written = eyes.save(args.memory)
    out = {"memory": str(written), "forgot": target, "lessons": list(gone.lessons), "nodes_removed": gone.nodes,
           "classes": [str(c) for c in eyes.classes_]}
    if args.list:
        out["lessons_left"] = [{"id": x.id, "label": x.label, "views": x.views, "identity": x.identity}
                               for x in eyes.lessons]
    print(json.dumps(out))
    return 0
