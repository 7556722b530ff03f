"""Dialogue acts: the vocabulary every part of the dialogue system speaks.

An act is a name plus an ordered tuple of ``slot=value`` pairs. It has three
interchangeable forms (DESIGN.md, "Dialogue acts"):

* the object, :class:`Act`: immutable, hashable, validated on construction;
* the text form, as in PyDial: ``inform(obj=apple)``, ``ask(attr=color)``, ``reject()``;
* the JSON form: ``{"act": "inform", "slots": {"obj": "apple"}}``.

A turn carries several acts; in text they are separated by ``;``, so a
correction reads ``reject(); inform(obj=lime)``.

Round trip guarantee: ``parse_act(format_act(a)) == a`` for every valid act, and
``format_act(parse_act(s)) == s`` for every string in canonical form (the form
``str(act)`` prints). Values made only of letters, digits and ``_ . - '`` are
written bare; any other value is written as a double-quoted string with
backslash escapes, so no value is unrepresentable.

>>> a = parse_act("inform(obj=coffee_mug)")
>>> a.name, a["obj"], str(a)
('inform', 'coffee_mug', 'inform(obj=coffee_mug)')
>>> format_acts(parse_acts("reject ; inform( obj = lime )"))
'reject(); inform(obj=lime)'
>>> act_to_json(a)
{'act': 'inform', 'slots': {'obj': 'coffee_mug'}}
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass
from typing import Any

__all__ = [
    "ACT_SLOT_RULES",
    "ACT_TYPES",
    "DEFAULT_ATTRIBUTES",
    "Act",
    "ActError",
    "ActSyntaxError",
    "act_from_json",
    "act_to_json",
    "acts_from_json",
    "acts_to_json",
    "format_act",
    "format_acts",
    "parse_act",
    "parse_acts",
]

#: The attributes (slot names) the shipped grammars know. ``obj`` is the object
#: category (the paper's only attribute); ``color`` and ``shape`` are the paper's
#: future work and are what the BURCHAK corpus teaches. Grammar authors may add
#: more: every check below takes the attribute set as an argument.
DEFAULT_ATTRIBUTES: frozenset[str] = frozenset({"obj", "color", "shape"})

#: How each act may use slots.
#:   "none":   no slots (``greet()``);
#:   "attr":   at most one slot, ``attr=<attribute>`` (``ask(attr=color)``, ``ask()``);
#:   "values": zero or more ``<attribute>=<value>`` slots (``reject()``, ``ack(obj=apple)``);
#:   "values+": one or more ``<attribute>=<value>`` slots (``inform(obj=apple)``).
ACT_SLOT_RULES: Mapping[str, str] = {
    "inform": "values+",  # tutor teaches / learner answers a tutor question
    "polar": "values+",  # yes/no question: "is this an apple?"
    "ack": "values",  # yes / right / good job; the learner may echo the label
    "reject": "values",  # no / it's not a shampoo
    "ask": "attr",  # WH-question: "what is this?", "what colour is it?"
    "dont_know": "attr",  # "I don't know (its colour)"
    "repeat": "attr",  # "say that again?", "try the shape again"
    "listen": "none",  # learner says nothing and lets the tutor speak
    "greet": "none",
    "bye": "none",
}
ACT_TYPES: frozenset[str] = frozenset(ACT_SLOT_RULES)

_NAME_RE = re.compile(r"[a-z][a-z0-9_]*\Z")
_BARE_VALUE_RE = re.compile(r"[A-Za-z0-9_.\-']+\Z")


class ActError(ValueError):
    """An act that is well formed as text but not valid (unknown act, bad slots)."""


class ActSyntaxError(ActError):
    """Act text that cannot be parsed; the message shows where, with a caret."""

    def __init__(self, message: str, text: str, position: int):
        self.text = text
        self.position = position
        self.reason = message
        super().__init__(
            f"{message} at column {position + 1} in {text!r}\n  {text}\n  {' ' * position}^"
        )


@dataclass(frozen=True, slots=True)
class Act:
    """One dialogue act: a name and ordered ``(slot, value)`` pairs.

    Construction validates the act name, slot names, values and the act's slot
    rule (:data:`ACT_SLOT_RULES`); an invalid act cannot exist. Slot order is kept
    (it is part of the text form) and slot names are unique.

    >>> Act("inform", (("obj", "apple"),))
    Act('inform(obj=apple)')
    >>> Act.of("ask", attr="color")["attr"]
    'color'
    """

    name: str
    slots: tuple[tuple[str, str], ...] = ()

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or self.name not in ACT_TYPES:
            raise ActError(
                f"unknown dialogue act {self.name!r}; known acts: {', '.join(sorted(ACT_TYPES))}"
            )
        if not isinstance(self.slots, tuple):
            # Accept any iterable of pairs but store a tuple so the act stays hashable.
            object.__setattr__(self, "slots", tuple(tuple(p) for p in self.slots))
        seen: set[str] = set()
        for pair in self.slots:
            if not (isinstance(pair, tuple) and len(pair) == 2):
                raise ActError(f"{self.name}: a slot must be a (name, value) pair, got {pair!r}")
            key, value = pair
            if not isinstance(key, str) or not _NAME_RE.match(key):
                raise ActError(
                    f"{self.name}: bad slot name {key!r} "
                    "(lower-case letters, digits and '_', starting with a letter)"
                )
            if key in seen:
                raise ActError(f"{self.name}: slot {key!r} appears twice")
            seen.add(key)
            if not isinstance(value, str) or value == "":
                raise ActError(f"{self.name}: slot {key!r} needs a non-empty string value")
        rule = ACT_SLOT_RULES[self.name]
        n = len(self.slots)
        if rule == "none" and n:
            raise ActError(f"{self.name} takes no slots, got {self._slot_text()}")
        if rule == "attr" and (n > 1 or (n == 1 and self.slots[0][0] != "attr")):
            raise ActError(f"{self.name} takes at most one slot, attr=<attribute>; got {self._slot_text()}")
        if rule in ("values", "values+") and "attr" in seen:
            raise ActError(f"{self.name} takes <attribute>=<value> slots, not attr=")
        if rule == "values+" and n == 0:
            raise ActError(f"{self.name} needs at least one <attribute>=<value> slot")

    @classmethod
    def of(cls, name: str, **slots: str) -> Act:
        """Build an act from keyword slots: ``Act.of("inform", obj="apple")``."""
        return cls(name, tuple(slots.items()))

    def __getitem__(self, key: str) -> str:
        for k, v in self.slots:
            if k == key:
                return v
        raise KeyError(f"{self} has no slot {key!r}")

    def get(self, key: str, default: str | None = None) -> str | None:
        for k, v in self.slots:
            if k == key:
                return v
        return default

    @property
    def slot_dict(self) -> dict[str, str]:
        return dict(self.slots)

    @property
    def attributes(self) -> tuple[str, ...]:
        """The attributes this act is about: the slot names, or the ``attr`` value."""
        if ACT_SLOT_RULES[self.name] == "attr":
            return tuple(v for _, v in self.slots)
        return tuple(k for k, _ in self.slots)

    def check_attributes(self, attributes: Iterable[str] = DEFAULT_ATTRIBUTES) -> Act:
        """Raise :class:`ActError` naming any attribute not in ``attributes``; return self."""
        known = frozenset(attributes)
        for attribute in self.attributes:
            if attribute not in known:
                raise ActError(
                    f"{self}: unknown attribute {attribute!r}; known attributes: "
                    f"{', '.join(sorted(known))}"
                )
        return self

    def _slot_text(self) -> str:
        return ", ".join(f"{k}={_format_value(v)}" for k, v in self.slots) or "none"

    def __str__(self) -> str:
        return format_act(self)

    def __repr__(self) -> str:
        return f"Act({format_act(self)!r})"


# ----------------------------------------------------------------------------- text form


def _format_value(value: str) -> str:
    if _BARE_VALUE_RE.match(value):
        return value
    escaped = value.replace("\\", "\\\\").replace('"', '\\"')
    escaped = escaped.replace("\n", "\\n").replace("\t", "\\t").replace("\r", "\\r")
    return f'"{escaped}"'


def format_act(act: Act) -> str:
    """The canonical text form: ``name(slot=value, slot=value)``."""
    inner = ", ".join(f"{k}={_format_value(v)}" for k, v in act.slots)
    return f"{act.name}({inner})"


def format_acts(acts: Iterable[Act]) -> str:
    """A turn's acts in text: canonical acts joined by ``"; "`` (empty turn: ``""``)."""
    return "; ".join(format_act(a) for a in acts)


_ESCAPES = {"\\": "\\", '"': '"', "n": "\n", "t": "\t", "r": "\r"}


class _Parser:
    """A small recursive-descent parser over one string; positions are exact."""

    def __init__(self, text: str):
        self.text = text
        self.pos = 0

    def error(self, message: str, pos: int | None = None) -> ActSyntaxError:
        return ActSyntaxError(message, self.text, self.pos if pos is None else pos)

    def skip_space(self) -> None:
        while self.pos < len(self.text) and self.text[self.pos].isspace():
            self.pos += 1

    def peek(self) -> str:
        return self.text[self.pos] if self.pos < len(self.text) else ""

    def at_end(self) -> bool:
        self.skip_space()
        return self.pos >= len(self.text)

    def name(self, what: str) -> str:
        self.skip_space()
        start = self.pos
        while self.pos < len(self.text) and (self.text[self.pos].isalnum() or self.text[self.pos] == "_"):
            self.pos += 1
        word = self.text[start : self.pos]
        if not word:
            found = repr(self.peek()) if self.peek() else "end of text"
            raise self.error(f"expected {what}, found {found}", start)
        if not _NAME_RE.match(word):
            raise self.error(
                f"bad {what.removeprefix('an ').removeprefix('a ')} {word!r} (lower-case letters, digits and '_', starting with a letter)",
                start,
            )
        return word

    def value(self) -> str:
        self.skip_space()
        start = self.pos
        if self.peek() == '"':
            self.pos += 1
            out: list[str] = []
            while True:
                if self.pos >= len(self.text):
                    raise self.error("unterminated quoted value", start)
                ch = self.text[self.pos]
                if ch == '"':
                    self.pos += 1
                    break
                if ch == "\\":
                    nxt = self.text[self.pos + 1 : self.pos + 2]
                    if nxt not in _ESCAPES:
                        raise self.error(f"unknown escape '\\{nxt}' in quoted value")
                    out.append(_ESCAPES[nxt])
                    self.pos += 2
                    continue
                out.append(ch)
                self.pos += 1
            if not out:
                raise self.error("empty value", start)
            return "".join(out)
        while self.pos < len(self.text) and _BARE_VALUE_RE.match(self.text[self.pos]):
            self.pos += 1
        word = self.text[start : self.pos]
        if not word:
            found = repr(self.peek()) if self.peek() else "end of text"
            raise self.error(f"expected a value, found {found} (quote values with spaces or symbols)", start)
        return word

    def expect(self, char: str) -> None:
        self.skip_space()
        if self.peek() != char:
            found = repr(self.peek()) if self.peek() else "end of text"
            raise self.error(f"expected {char!r}, found {found}")
        self.pos += 1

    def act(self) -> Act:
        self.skip_space()
        start = self.pos
        name = self.name("an act name")
        slots: list[tuple[str, str]] = []
        self.skip_space()
        if self.peek() == "(":
            self.pos += 1
            self.skip_space()
            if self.peek() != ")":
                while True:
                    self.skip_space()
                    key_pos = self.pos
                    key = self.name("a slot name")
                    if any(k == key for k, _ in slots):
                        raise self.error(f"slot {key!r} appears twice", key_pos)
                    self.expect("=")
                    slots.append((key, self.value()))
                    self.skip_space()
                    if self.peek() == ",":
                        self.pos += 1
                        continue
                    break
            self.expect(")")
        try:
            return Act(name, tuple(slots))
        except ActError as exc:
            raise ActSyntaxError(str(exc), self.text, start) from None


def parse_act(text: str, attributes: Iterable[str] | None = None) -> Act:
    """Parse one act; ``reject`` and ``reject()`` are the same act.

    With ``attributes`` given, an attribute outside that set is an error too.

    >>> parse_act("inform(obj=apple")
    Traceback (most recent call last):
      ...
    dialogue.acts.ActSyntaxError: expected ')', found end of text at column 17 in 'inform(obj=apple'
      inform(obj=apple
                      ^
    """
    if not isinstance(text, str):
        raise TypeError(f"act text must be a str, got {type(text).__name__}")
    parser = _Parser(text)
    act = parser.act()
    if not parser.at_end():
        raise parser.error(f"unexpected {parser.peek()!r} after the act")
    if attributes is not None:
        act.check_attributes(attributes)
    return act


def parse_acts(text: str, attributes: Iterable[str] | None = None) -> tuple[Act, ...]:
    """Parse a turn's acts separated by ``;`` (an empty or blank string is no acts)."""
    if not isinstance(text, str):
        raise TypeError(f"acts text must be a str, got {type(text).__name__}")
    parser = _Parser(text)
    acts: list[Act] = []
    if parser.at_end():
        return ()
    while True:
        acts.append(parser.act())
        if parser.at_end():
            break
        parser.expect(";")
        if parser.at_end():
            raise parser.error("expected an act after ';'")
    if attributes is not None:
        for act in acts:
            act.check_attributes(attributes)
    return tuple(acts)


# ----------------------------------------------------------------------------- JSON form


def act_to_json(act: Act) -> dict[str, Any]:
    """``{"act": name, "slots": {slot: value}}`` (slot order is kept by dict order)."""
    return {"act": act.name, "slots": dict(act.slots)}


def act_from_json(data: Any) -> Act:
    """The inverse of :func:`act_to_json`; a missing ``slots`` means no slots."""
    if not isinstance(data, Mapping):
        raise ActError(f"an act in JSON must be an object like {{\"act\": ..., \"slots\": {{...}}}}, got {data!r}")
    unknown = set(data) - {"act", "slots"}
    if unknown:
        raise ActError(f"unknown key(s) in JSON act: {', '.join(sorted(map(str, unknown)))}")
    if "act" not in data:
        raise ActError(f"JSON act has no 'act' key: {dict(data)!r}")
    slots = data.get("slots", {})
    if not isinstance(slots, Mapping):
        raise ActError(f"'slots' of a JSON act must be an object, got {slots!r}")
    return Act(data["act"], tuple(slots.items()))


def acts_to_json(acts: Iterable[Act]) -> list[dict[str, Any]]:
    return [act_to_json(a) for a in acts]


def acts_from_json(data: Any) -> tuple[Act, ...]:
    if not isinstance(data, list):
        raise ActError(f"a turn's acts in JSON must be a list, got {type(data).__name__}")
    return tuple(act_from_json(item) for item in data)


def iter_attribute_values(acts: Iterable[Act]) -> Iterator[tuple[str, str, str]]:
    """Yield ``(act name, attribute, value)`` for every valued slot in ``acts``."""
    for act in acts:
        if ACT_SLOT_RULES[act.name] in ("values", "values+"):
            for key, value in act.slots:
                yield act.name, key, value
