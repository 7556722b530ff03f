"""Verb-style command lines built from a package of verb modules.

``python -m dialogue`` and ``python -m vision`` both list their verbs by
scanning a ``commands`` package, so adding a verb is adding one file.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import os
import pkgutil
import sys
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from types import ModuleType

__all__ = ["build_parser", "discover_verbs", "quiet_stderr", "run_cli", "warn_skipped"]


def discover_verbs(package: str) -> dict[str, ModuleType]:
    """Import every verb module of ``package``: ``{verb name: module}``, sorted."""
    pkg = importlib.import_module(package)
    verbs = {}
    for info in sorted(pkgutil.iter_modules(pkg.__path__), key=lambda i: i.name):
        if info.name.startswith("_"):
            continue
        module = importlib.import_module(f"{package}.{info.name}")
        verbs[info.name.replace("_", "-")] = module
    return verbs


def build_parser(prog: str, description: str, verbs: dict[str, ModuleType],
                 add_global: Callable[[argparse.ArgumentParser], None] | None = None) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog=prog, description=description)
    if add_global:
        add_global(parser)
    sub = parser.add_subparsers(dest="verb", metavar="VERB")
    for name, module in verbs.items():
        verb_parser = sub.add_parser(name, help=module.HELP, description=module.HELP)
        module.add_arguments(verb_parser)
    return parser


def run_cli(prog: str, description: str, package: str, argv: Sequence[str] | None,
            call: Callable[[ModuleType, argparse.Namespace], int],
            add_global: Callable[[argparse.ArgumentParser], None] | None = None) -> int:
    """Parse ``argv``, dispatch to the verb's ``run``; user errors exit 2 with one line."""
    verbs = discover_verbs(package)
    parser = build_parser(prog, description, verbs, add_global)
    args = parser.parse_args(argv)
    if not args.verb:
        parser.print_help()
        return 0
    try:
        return int(call(verbs[args.verb], args) or 0)
    except (ValueError, OSError) as exc:
        # Bad input files and arguments: one clear message, no traceback.
        print(f"{prog} {args.verb}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


def warn_skipped(prog: str, skipped: Sequence[tuple[Path, str]], shown: int = 3,
                 hint: str = "--strict fails instead") -> None:
    """One warning line on stderr: how many views were skipped, and why for the first few."""
    if skipped:
        first = "; ".join(str(why) for _, why in skipped[:shown])
        print(f"{prog}: warning: skipped {len(skipped)} unreadable view(s) ({hint}): {first}"
              + (" ..." if len(skipped) > shown else ""), file=sys.stderr)


@contextlib.contextmanager
def quiet_stderr() -> Iterator[None]:
    """Native libraries' own lines on file descriptor 2 (FFmpeg's, libpng's) are dropped
    inside the block: the caller reports the problem in the user's terms instead."""
    sys.stderr.flush()
    saved = os.dup(2)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 2)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)
