"""Verb-style command lines built from a package of verb modules.

``python -m dialogue`` and ``python -m vision`` both list their verbs by
scanning a ``commands`` package, so adding a verb is adding one file.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys
from collections.abc import Callable, Sequence
from types import ModuleType

__all__ = ["build_parser", "discover_verbs", "run_cli"]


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
