"""Natural language understanding: tutor utterance -> dialogue acts.

Interface (stable; the pattern matcher behind it lands with the NLU issue):

* ``load_nlu(grammars_dir=None) -> NLU``
* ``NLU.parse(text, context=()) -> tuple[Act, ...]``: ``context`` is the
  learner's previous acts, which disambiguate bare values ("orange" after
  ``ask(attr=color)`` is a colour). Unparseable input gives ``()``.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from dialogue.acts import Act

__all__ = ["NLU", "load_nlu"]


class NLU:
    """Placeholder until the grammar-driven matcher lands: understands nothing."""

    def parse(self, text: str, context: Sequence[Act] = ()) -> tuple[Act, ...]:
        if not isinstance(text, str):
            raise TypeError(f"an utterance must be a str, got {type(text).__name__}")
        return ()


def load_nlu(grammars_dir: str | Path | None = None) -> NLU:
    return NLU()
