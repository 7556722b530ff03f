"""``parse``: print the dialogue acts the NLU finds in tutor utterances.

Contract (DESIGN.md): with ``--json``, one JSON list of acts per text argument;
with no text argument, one utterance per line from stdin and one JSON list per
line, in order, flushed line by line so the command can sit in a pipe.

``--context ACTS`` is the learner's last acts, in text form (``polar(obj=apple)``)
or JSON (``[{"act": "polar", "slots": {"obj": "apple"}}]``).

``--nbest``: each argument (or stdin line) is one JSON list of speech-recognition
hypotheses, best first: ``[["it's a lime", 0.6], ["it's a line", 0.3]]``; a
hypothesis may also be ``{"text": ..., "confidence": ...}`` or a bare string (no
score). Printed, one JSON object per input::

    {"acts": [...], "confidence": 0.6, "hypothesis": 0}

(with ``--json`` off, ``acts<TAB>confidence<TAB>hypothesis``). An input that is not
such a list prints ``{"error": "..."}`` in its place and the exit status is 1.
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
                        help="the learner's previous acts, as text ('polar(obj=apple)') or a JSON list")
    parser.add_argument("--nbest", action="store_true",
                        help="each input is a JSON list of ASR hypotheses [[text, confidence], ...], best first; "
                             "print the chosen acts, their confidence and the hypothesis index")


def read_context(text: str):
    """The learner's acts from ``--context``: text form or JSON (list or one act)."""
    from dialogue.acts import act_from_json, acts_from_json, parse_acts

    text = text.strip()
    if text.startswith(("[", "{")):
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise ValueError(f"not JSON: {exc}") from None
        return (act_from_json(data),) if isinstance(data, dict) else acts_from_json(data)
    return parse_acts(text)


def read_hypotheses(text: str) -> list[tuple[str, float | None]]:
    """``[["text", 0.6], {"text": ..., "confidence": ...}, "text", ...]`` -> ``[(text, confidence)]``."""
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"not JSON: {exc}") from None
    if not isinstance(data, list):
        raise ValueError(f"an n-best list must be a JSON list, got {type(data).__name__}")
    hyps = []
    for i, item in enumerate(data):
        if isinstance(item, str):
            hyps.append((item, None))
        elif isinstance(item, dict) and isinstance(item.get("text"), str) and set(item) <= {"text", "confidence"}:
            hyps.append((item["text"], item.get("confidence")))
        elif isinstance(item, list) and len(item) == 2 and isinstance(item[0], str):
            hyps.append((item[0], item[1]))
        else:
            raise ValueError(f"hypothesis {i}: expected [text, confidence], {{\"text\": ...}} or a string, "
                             f"got {item!r}")
    return hyps


def run(args: argparse.Namespace, config) -> int:
    from dialogue.acts import ActError, acts_to_json, format_acts
    from dialogue.nlu import NluError, load_nlu

    try:
        context = read_context(args.context)
    except (ValueError, ActError) as exc:  # one line: the message's first (its caret lines are for a terminal)
        raise ValueError(f"--context: {str(exc).splitlines()[0]}") from None
    nlu = load_nlu(config.paths.resolve("grammars"))
    status = 0

    def show(text: str) -> None:
        nonlocal status
        if args.nbest:
            try:
                result = nlu.parse_nbest(read_hypotheses(text), context)
            except (ValueError, NluError) as exc:
                status = 1
                line = json.dumps({"error": str(exc)}, ensure_ascii=False)
            else:
                if args.json:
                    line = json.dumps({"acts": acts_to_json(result.acts), "confidence": round(result.confidence, 6),
                                       "hypothesis": result.hypothesis}, ensure_ascii=False)
                else:
                    line = f"{format_acts(result.acts)}\t{result.confidence:.3f}\t{result.hypothesis}"
        else:
            acts = nlu.parse(text, context)
            line = json.dumps(acts_to_json(acts), ensure_ascii=False) if args.json else format_acts(acts)
        sys.stdout.write(line + "\n")
        sys.stdout.flush()

    if args.texts:
        for text in args.texts:
            show(text)
        return status
    for number, raw in enumerate(sys.stdin.buffer, start=1):
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError:
            # Keep one output line per input line: an undecodable line understands as nothing.
            print(f"parse: line {number} is not UTF-8; no acts", file=sys.stderr)
            text = "[]" if args.nbest else ""
        show(text.rstrip("\r\n"))
    return status
