"""Cleaning an utterance into sentences of plain lower-case words.

What the patterns see is fixed here, once: lower case; sentences split at
``. ? ! ;`` and ``:``; commas kept as a word of their own (a soft boundary
that value phrases do not cross), other marks dropped; contractions expanded
(``it's`` -> ``it is``); fillers dropped (``um``, ``uh``); a word said twice in a
row said once ("it's a a lemon"). Accents and other combining marks go after
Unicode case folding, so "LİME" is "lime" and "café" "cafe". A word glued to a
markup or symbol character ("%s", "{label}", "<unk>", an emoji) is not a word a
person said: it becomes the placeholder ``#``, which no pattern and no form
contains and no label may be, and is dropped at either end of a sentence.
Every sentence comes out as a string of words,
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
_WORD = re.compile(r"[^\W_]+(?:['\-][^\W_]+)*|,|#")
#: Text made only of these characters needs no markup check (the common case, kept fast).
_PLAIN = re.compile(r"[a-z0-9\s.,?!;:'\"()\-/&+_]*\Z")
#: Punctuation that separates words; any other punctuation or symbol marks its chunk as markup.
_SEPARATORS = frozenset(".,?!;:'\"()-/&+_\u2026\u2013\u2014\u00ab\u00bb\u201c\u201d")
JUNK = "#"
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
            out.append(word)
        while out and out[-1] in (",", JUNK):
            out.pop()
        while out and out[0] in (",", JUNK):
            out.pop(0)
        return out

    def sentences(self, text: str) -> list[str]:
        """Cleaned sentences, each ``" w1 w2 ..."``; empty sentences are left out."""
        text = unicodedata.normalize("NFKC", text).translate(_QUOTES).lower()
        if not _PLAIN.match(text):
            text = _mark_markup(_strip_marks(text))
        result = []
        for part in _SENTENCE_BREAK.split(text):
            words = self.words(part)
            if words:
                result.append(" " + " ".join(words))
        return result


def _strip_marks(text: str) -> str:
    """Combining marks removed: "li\u0307me" (from "LİME") is "lime", "café" is "cafe"."""
    if text.isascii():
        return text
    decomposed = unicodedata.normalize("NFD", text)
    return unicodedata.normalize("NFC", "".join(c for c in decomposed if not unicodedata.combining(c)))


def _is_markup(char: str) -> bool:
    if char.isalnum() or char.isspace() or char in _SEPARATORS:
        return False
    return unicodedata.category(char)[0] in "PSC"


def _mark_markup(text: str) -> str:
    """Each whitespace-separated chunk holding a markup or symbol character becomes ``#``."""
    chunks = text.split()
    return " ".join(JUNK if any(_is_markup(c) for c in chunk) else chunk for chunk in chunks)
