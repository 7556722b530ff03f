"""Pattern lines (``intents.yml``) compiled to regular expressions over cleaned sentences.

Syntax, in the spirit of OpenDial's templates and JSGF::

    word         the word itself
    (a|b c)      one of the alternatives (each a sequence; may be empty: "(a|)")
    [a b]        optional
    {value}      a value phrase of any attribute; {obj}, {color}, ... of that attribute
    {attr}       the name of an attribute ("colour", "shape")
    {any}        a few words that are matched and ignored ("what colour is [the] {any}")
    ,            a comma (a value phrase never starts with one: "which is it [,] {value} or {any}")

A cleaned sentence is ``" w1 w2 ..."``: every word is preceded by a space, so a
compiled pattern is a sequence of ``" word"`` pieces and optional pieces nest
cleanly. A value phrase is one to ``max_value_words`` words, none of them a stop
word or a comma, so "it is white and round" captures "white"; a comma may come
before any fixed word of a pattern.

>>> from types import SimpleNamespace
>>> c = PatternCompiler(frozenset({"and", "is"}), {"color": ("colour", "color")}, ("obj", "color"), 4)
>>> p = c.compile("(this|it) is [a] {value}")
>>> m = p.regex.match(" it is red and round")
>>> m.group(0), p.slot_text(m)
(' it is red', {'value': 'red'})
>>> sorted(p.first_words)
['it', 'this']
"""

from __future__ import annotations

import re
from dataclasses import dataclass

__all__ = ["CompiledPattern", "PatternCompiler", "PatternError"]

_TOKEN = re.compile(r"\(|\)|\[|\]|\||\{[^{}]*\}|[^\s()\[\]|{}]+")
_WORD = re.compile(r"[a-z0-9]+(?:['-][a-z0-9]+)*\Z")

#: first-word marker for patterns that may start with a value phrase (tried everywhere)
ANY_WORD = "*"


class PatternError(ValueError):
    """A pattern line that cannot be read; the message says what and where."""


@dataclass(frozen=True)
class CompiledPattern:
    text: str
    regex: re.Pattern[str]
    groups: dict[str, str]  # regex group name -> slot name ("g0" -> "value")
    first_words: frozenset[str]  # words a match can start with (ANY_WORD: any)
    literal_words: int  # how many fixed words the pattern has at least (a tie-breaker)

    def slot_text(self, match: re.Match[str]) -> dict[str, str]:
        """The text each named slot captured (without the leading space)."""
        out = {}
        for group, slot in self.groups.items():
            text = match.group(group)
            if text is not None:
                out[slot] = text.strip()
        return out


class PatternCompiler:
    """Compiles pattern lines for one grammar (its stop words and attribute names)."""

    def __init__(self, stop_words: frozenset[str], attribute_names: dict[str, tuple[str, ...]],
                 attributes: tuple[str, ...], max_value_words: int):
        stops = "|".join(re.escape(w) for w in sorted(stop_words | {","}, key=len, reverse=True))
        not_stop = f"(?!(?:{stops})(?: |$))" if stops else ""
        self._value_word = f" {not_stop}[^ ]+"
        self._max_value_words = max_value_words
        names = sorted({n for forms in attribute_names.values() for n in forms}, key=len, reverse=True)
        self._attr_alternation = "|".join(re.escape(n) for n in names) or "(?!)"
        self._attributes = attributes

    def compile(self, text: str) -> CompiledPattern:
        tokens = _TOKEN.findall(text)
        if "".join(tokens) != "".join(text.split()):
            raise PatternError(f"pattern {text!r}: unexpected character")
        state = _State(tokens, text)
        body, first, nullable, literals = self._sequence(state, closers=())
        if state.pos != len(tokens):
            raise PatternError(f"pattern {text!r}: unexpected {tokens[state.pos]!r}")
        if nullable:
            raise PatternError(f"pattern {text!r} can match nothing")
        regex = re.compile(f"(?:{body})(?= |$)")
        return CompiledPattern(text, regex, state.groups, frozenset(first), literals)

    # Each parser step returns (regex, first words, can be empty, minimum literal words).

    def _sequence(self, state: _State, closers: tuple[str, ...]):
        parts, first, nullable, literals = [], set(), True, 0
        while state.pos < len(state.tokens) and state.tokens[state.pos] not in closers + ("|",):
            regex, item_first, item_nullable, item_literals = self._item(state)
            parts.append(regex)
            if nullable:
                first |= item_first
            nullable = nullable and item_nullable
            literals += item_literals
        return "".join(parts), first, nullable, literals

    def _alternatives(self, state: _State, closer: str):
        options, first, nullable, literals = [], set(), False, None
        while True:
            regex, seq_first, seq_nullable, seq_literals = self._sequence(state, (closer,))
            options.append((seq_literals, regex))
            first |= seq_first
            nullable = nullable or seq_nullable
            literals = seq_literals if literals is None else min(literals, seq_literals)
            if state.pos >= len(state.tokens):
                raise PatternError(f"pattern {state.text!r}: missing {closer!r}")
            token = state.tokens[state.pos]
            state.pos += 1
            if token == closer:
                # A regex takes the first alternative that lets the rest match, not the
                # longest; trying longer alternatives first makes "is not right" beat "is not".
                ordered = [regex for _, regex in sorted(options, key=lambda o: -o[0])]
                return "(?:" + "|".join(ordered) + ")", first, nullable, literals or 0

    def _item(self, state: _State):
        token = state.tokens[state.pos]
        state.pos += 1
        if token == "(":
            return self._alternatives(state, ")")
        if token == "[":
            regex, first, _, _ = self._alternatives(state, "]")
            return regex + "?", first, True, 0
        if token in (")", "]"):
            raise PatternError(f"pattern {state.text!r}: unmatched {token!r}")
        if token.startswith("{"):
            return self._slot(state, token[1:-1])
        if token == ",":
            return " ,", {","}, False, 0
        if not _WORD.match(token):
            raise PatternError(f"pattern {state.text!r}: {token!r} is not a lower-case word")
        # A comma may come before any fixed word: "this is a shampoo, right".
        return "(?: ,)? " + re.escape(token), {token}, False, 1

    def _slot(self, state: _State, name: str):
        if name == "attr":
            group = f"g{len(state.groups)}"
            state.groups[group] = "attr"
            return f"(?: ,)?(?P<{group}> (?:{self._attr_alternation}))", {ANY_WORD}, False, 0
        if name == "any":
            return f"(?:{self._value_word}){{1,4}}", {ANY_WORD}, False, 0
        if name != "value" and name not in self._attributes:
            known = ", ".join(["{value}", "{attr}", "{any}", *(f"{{{a}}}" for a in self._attributes)])
            raise PatternError(f"pattern {state.text!r}: unknown slot {{{name}}}; known slots: {known}")
        if name in state.groups.values():
            raise PatternError(f"pattern {state.text!r}: slot {{{name}}} appears twice")
        group = f"g{len(state.groups)}"
        state.groups[group] = name
        return f"(?P<{group}>(?:{self._value_word}){{1,{self._max_value_words}}})", {ANY_WORD}, False, 0


class _State:
    def __init__(self, tokens: list[str], text: str):
        self.tokens = tokens
        self.text = text
        self.pos = 0
        self.groups: dict[str, str] = {}
