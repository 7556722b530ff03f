"""``parse``: print the dialogue acts the NLU finds in tutor utterances.

Contract (DESIGN.md): with ``--json``, one JSON list of acts per text argument;
with no text argument, one utterance per line from stdin and one JSON list per
line, in order, flushed line by line so the command can sit in a pipe.
"""

from __future__ import annotations

import argparse
import json
import sys

HELP = "print the dialogue acts of tutor utterances (arguments, or one per line on stdin)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("texts", nargs="*", metavar="TEXT", help="utterances; none = read stdin")
    parser.add_argument("--json", action="store_true", help="print JSON lists of acts")
    parser.add_argument("--context", default="", metavar="ACTS",
                        help="the learner's previous acts, e.g. 'ask(attr=color)'")


def run(args: argparse.Namespace, config) -> int:
    from dialogue.acts import acts_to_json, format_acts, parse_acts
    from dialogue.nlu import load_nlu

    nlu = load_nlu(config.paths.resolve("grammars"))
    context = parse_acts(args.context)

    def show(text: str) -> None:
        acts = nlu.parse(text, context)
        line = json.dumps(acts_to_json(acts), ensure_ascii=False) if args.json else format_acts(acts)
        sys.stdout.write(line + "\n")
        sys.stdout.flush()

    if args.texts:
        for text in args.texts:
            show(text)
        return 0
    for number, raw in enumerate(sys.stdin.buffer, start=1):
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError:
            # Keep one output line per input line: an undecodable line understands as nothing.
            print(f"parse: line {number} is not UTF-8; no acts", file=sys.stderr)
            text = ""
        show(text.rstrip("\r\n"))
    return 0
