"""Cleaning an utterance into sentences of plain lower-case words.

What the patterns see is fixed here, once: lower case; sentences split at
``. ? ! ;`` and ``:``; commas kept as a word of their own (a soft boundary
that value phrases do not cross), other marks dropped; contractions expanded
(``it's`` -> ``it is``); fillers dropped (``um``, ``uh``); a word said twice in a
row said once ("it's a a lemon"). Every sentence comes out as a string of words,
each preceded by one space (``" it is a lemon"``), the form the compiled
patterns match at word starts.

Work is linear in the length of the text, so any input takes bounded time.
"""

from __future__ import annotations

import re
import unicodedata

from dialogue.nlu.grammar import Language

__all__ = ["Cleaner"]

_SENTENCE_BREAK = re.compile(r"[.?!;:\n\r]+")
# A word: letters/digits, with inner apostrophes or hyphens ("it's", "ball-shaped"); or a
# comma, kept as a soft boundary: a value phrase never runs across one ("not a bowl, a
# plate"), while patterns step over it ("this is a shampoo, right?").
_WORD = re.compile(r"[^\W_]+(?:['\-][^\W_]+)*|,")
_QUOTES = str.maketrans({"\u2019": "'", "\u2018": "'", "\u02bc": "'", "`": "'", "\u2010": "-", "\u2011": "-"})


class Cleaner:
    """Turns raw text into cleaned sentences, per a grammar's :class:`Language`."""

    def __init__(self, language: Language):
        self._contractions = language.contractions
        fillers = [f for f in language.fillers if f]
        self._single_fillers = frozenset(f for f in fillers if " " not in f)
        multi = [f for f in fillers if " " in f]
        # Multi-word fillers ("you know") are removed after single words are mapped.
        self._multi_fillers = (
            re.compile("(?<= )(?:" + "|".join(re.escape(f) for f in multi) + ")(?= |$)") if multi else None
        )

    def words(self, sentence: str) -> list[str]:
        """The cleaned words of one sentence (no sentence breaks inside)."""
        mapped: list[str] = []
        for raw in _WORD.findall(sentence):
            expanded = self._contractions.get(raw)
            if expanded is None and "'" in raw:
                # Unknown contraction: drop a possessive/clitic ending ("mom's" -> "mom").
                expanded = self._contractions.get(raw.replace("'", ""), raw.split("'")[0])
            if expanded is None:
                mapped.append(raw)
            else:
                mapped.extend(expanded.split())
        if self._multi_fillers is not None and len(mapped) > 1:
            # Multi-word fillers first: "okay so" goes before "so" alone would.
            joined = self._multi_fillers.sub("", " " + " ".join(mapped))
            mapped = joined.split()
        out: list[str] = []
        for word in mapped:
            if word in self._single_fillers:
                continue
            if out and out[-1] == word:
                continue  # stutter: "a a lemon"
            if word == "," and not out:
                continue
            out.append(word)
        if out and out[-1] == ",":
            out.pop()
        return out

    def sentences(self, text: str) -> list[str]:
        """Cleaned sentences, each ``" w1 w2 ..."``; empty sentences are left out."""
        text = unicodedata.normalize("NFKC", text).translate(_QUOTES).lower()
        result = []
        for part in _SENTENCE_BREAK.split(text):
            words = self.words(part)
            if words:
                result.append(" " + " ".join(words))
        return result
