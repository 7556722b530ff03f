"""``python -m vision VERB ...``: generate the world, extract features, classify (see --help)."""

from __future__ import annotations

import sys
from collections.abc import Sequence

from robotio.cli import run_cli


def main(argv: Sequence[str] | None = None) -> int:
    return run_cli(
        "python -m vision",
        "The robot learner's eyes: RGB-D preprocessing, CNN features, the LB-SOINN memory.",
        "vision.commands", argv, lambda module, args: module.run(args),
    )


if __name__ == "__main__":
    sys.exit(main())
