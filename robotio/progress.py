"""Progress bars on stderr that vanish when stderr is not a terminal.

tqdm's ``disable=None`` turns the bar off for non-terminals, so logs and piped
output stay clean while interactive runs show progress.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from typing import TypeVar

from tqdm import tqdm

T = TypeVar("T")

__all__ = ["progress"]


def progress(items: Iterable[T], *, total: int | None = None, desc: str = "", unit: str = "it",
             enabled: bool | None = None) -> Iterator[T]:
    """Wrap ``items`` in a progress bar; ``enabled=None`` means only on a terminal."""
    disable = None if enabled is None else not enabled
    yield from tqdm(items, total=total, desc=desc, unit=unit, disable=disable, leave=False, dynamic_ncols=True)
