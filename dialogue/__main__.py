"""``python -m dialogue VERB ...``: parse, validate, train, simulate, ... (see --help)."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from robotio.cli import run_cli


def _add_global(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--config", metavar="YAML", help="configuration file (default: the paper's settings)")


def _call(module, args: argparse.Namespace) -> int:
    from dialogue.config import load_config

    return module.run(args, load_config(args.config))


def main(argv: Sequence[str] | None = None) -> int:
    return run_cli(
        "python -m dialogue",
        "The robot learner's dialogue side: understand the tutor, decide, speak, learn policies.",
        "dialogue.commands", argv, _call, _add_global,
    )


if __name__ == "__main__":
    sys.exit(main())
