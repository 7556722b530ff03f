"""``transcribe``: the offline recogniser's n-best hypotheses for WAV files (``dialogue.asr``).

Without ``--json``: each file's name, then one hypothesis per line with its
confidence. With ``--json``: one line per file, a JSON list of
``{"transcript", "confidence"}``, best first (``[]`` when nothing was heard).
``--jsgf`` prints the generated grammar instead.
"""

from __future__ import annotations

import argparse
import json
import sys

HELP = "print the offline recogniser's n-best hypotheses for 16 kHz mono WAV files"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("files", nargs="*", metavar="FILE.wav", help="WAV files (16 kHz mono 16-bit)")
    parser.add_argument("--json", action="store_true", help="one JSON list per file")
    parser.add_argument("--jsgf", action="store_true", help="print the JSGF grammar generated from grammars/")


def run(args: argparse.Namespace, config) -> int:
    from dialogue.asr import AsrError, Recogniser, build_jsgf

    grammars = config.paths.resolve("grammars")
    if args.jsgf:
        sys.stdout.write(build_jsgf(grammars).jsgf)
        return 0
    if not args.files:
        print("transcribe: give one or more WAV files (or --jsgf)", file=sys.stderr)
        return 2
    recogniser = Recogniser(grammars=grammars)
    status = 0
    for path in args.files:
        try:
            hyps = recogniser.transcribe(path)
        except AsrError as exc:
            print(f"transcribe: {exc}", file=sys.stderr)
            if args.json:
                print("[]", flush=True)
            status = 1
            continue
        if args.json:
            print(json.dumps([{"transcript": t, "confidence": c} for t, c in hyps]), flush=True)
        else:
            print(path)
            for t, c in hyps or [("(nothing heard)", 0.0)]:
                print(f"  {c:.3f}  {t}")
    return status
