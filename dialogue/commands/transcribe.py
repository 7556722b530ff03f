"""``transcribe``: the offline recogniser's n-best hypotheses for WAV files (``dialogue.asr``).

Without ``--json``: each file's name, then one hypothesis per line with its
confidence. With ``--json``: one line per file, a JSON list of
``{"transcript", "confidence"}``, best first (``[]`` when nothing was heard).
``--jsgf`` prints the generated grammar instead. Every file is read before the
recogniser loads: a missing one, or one that is not 16-bit PCM WAV, is named at once
(exit 2) and nothing is decoded.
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
    from dialogue.asr import AsrError, Recogniser, build_jsgf, read_wav

    grammars = config.paths.resolve("grammars")
    if args.jsgf:
        sys.stdout.write(build_jsgf(grammars).jsgf)
        return 0
    if not args.files:
        raise ValueError("give one or more WAV files (or --jsgf)")
    audio = []
    for path in args.files:  # every file read before the recogniser loads (seconds)
        try:
            audio.append(read_wav(path))
        except AsrError as exc:
            raise ValueError(str(exc)) from None
    recogniser = Recogniser(grammars=grammars)
    for path, samples in zip(args.files, audio, strict=True):
        hyps = recogniser.transcribe(samples)
        if args.json:
            print(json.dumps([{"transcript": t, "confidence": c} for t, c in hyps]), flush=True)
        else:
            print(path)
            for t, c in hyps or [("(nothing heard)", 0.0)]:
                print(f"  {c:.3f}  {t}")
    return 0
