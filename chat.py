"""Terminal chat: you are the tutor.

For now the learner only shows what it understood of each tutor line (the NLU's
dialogue acts); the front-end work wires in the learner (dialogue.manager.Learner). Type a line and press enter; ``/stop``
or end of input ends the session. With standard input not a terminal, lines are
read from the pipe; with no input at all, a short scripted demo runs.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Iterable, Sequence

DEMO_LINES = ("hello", "this is a coffee mug", "no, it's a lime", "what colour is it?", "good job", "bye")


def _session(lines: Iterable[str], interactive: bool) -> int:
    from dialogue.acts import format_acts
    from dialogue.config import load_config
    from dialogue.nlu import load_nlu

    config = load_config()
    nlu = load_nlu(config.paths.resolve("grammars"))
    turns = 0
    for line in lines:
        text = line.strip()
        if text in ("/stop", "/quit"):
            break
        if not interactive:
            print(f"T: {text}")
        acts = nlu.parse(text)
        print(f"L: [understood: {format_acts(acts) or 'nothing'}]", flush=True)
        turns += 1
    print(f"[session over: {turns} tutor turn(s)]")
    return 0


def _interactive_lines() -> Iterable[str]:
    while True:
        try:
            yield input("T: ")
        except EOFError:
            print()
            return


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--demo", action="store_true", help="run the scripted demo")
    args = parser.parse_args(argv)
    if args.demo:
        return _session(DEMO_LINES, interactive=False)
    if sys.stdin is None or sys.stdin.closed:
        return _session(DEMO_LINES, interactive=False)
    if sys.stdin.isatty():
        print("You are the tutor. Show the robot an object and talk to it; /stop ends.")
        return _session(_interactive_lines(), interactive=True)
    lines = [line for line in sys.stdin]
    return _session(lines if any(line.strip() for line in lines) else DEMO_LINES, interactive=False)


if __name__ == "__main__":
    sys.exit(main())
