"""The simulated tutor's coherence rules: a small table (``corpora/coherence/tutor.yml``) and the state it reads.

The n-gram tutor proposes its next turn as a token whose values are marked ``+`` (the
object's) or ``-`` (anything else): ``reject(); inform(obj=+)``. This module tracks, over
the dialogue's marked turns, what the rules read (the learner's standing guess, whether
the label is settled, whether the learner closed the dialogue, whether the tutor has
spoken) and says whether a proposed turn keeps the dialogue coherent. The simulator gives
incoherent turns probability 0 and renormalises over the rest; it never rewrites a turn.

A *marked act* is ``(name, ((slot, mark), ...))``: for value acts the mark is ``+`` or
``-``, for ``ask``/``dont_know``/``repeat`` the slot is ``attr`` and the mark the attribute.

>>> rules = load_tutor_rules()
>>> tracker = rules.tracker("obj")
>>> tracker.learner([("polar", (("obj", "-"),))])
>>> rules.allows(tracker, [("ack", ())]), rules.allows(tracker, [("reject", ()), ("inform", (("obj", "+"),))])
(False, True)
>>> tracker.tutor([("reject", ())]); tracker.learner([("listen", ())])
>>> rules.broken(tracker, [("ack", ())])
['confirm-only-a-right-guess']
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

from pydantic import Field, field_validator, model_validator

from dialogue.acts import ACT_SLOT_RULES, ACT_TYPES
from robotio.yamlfile import StrictModel, load_yaml_model

__all__ = ["MarkedAct", "TutorRules", "TutorState", "load_tutor_rules", "rules_path"]

MarkedAct = tuple[str, tuple[tuple[str, str], ...]]
Guess = Literal["none", "right", "wrong"]

#: Where the table lives, relative to the corpus folder.
RULES_FILE = Path("coherence") / "tutor.yml"


# ----------------------------------------------------------------------------- the table's schema


class Condition(StrictModel):
    guess: tuple[Guess, ...] | None = Field(None, min_length=1)
    settled: bool | None = None
    closed: bool | None = None
    tutor_spoke: bool | None = None


class Rule(StrictModel):
    id: str
    acts: tuple[str, ...] = Field(min_length=1)
    values: tuple[Guess, ...] | None = Field(None, min_length=1, description="none | right | wrong; default all")
    only_when: Condition | None = None
    never: bool = False
    why: str = ""

    @field_validator("acts")
    @classmethod
    def _known(cls, value: tuple[str, ...]) -> tuple[str, ...]:
        for name in value:
            if name not in ACT_TYPES or name == "listen":
                known = ", ".join(sorted(ACT_TYPES - {"listen"}))
                raise ValueError(f"unknown tutor act {name!r}; tutor acts: {known}")
        return value

    @model_validator(mode="after")
    def _one_verdict(self) -> Rule:
        if self.never == (self.only_when is not None):
            raise ValueError("a rule needs exactly one of 'never: true' or 'only_when: {...}'")
        if self.values is not None:
            valued = [a for a in self.acts if ACT_SLOT_RULES[a] in ("values", "values+")]
            if len(valued) != len(self.acts):
                raise ValueError(f"values: only acts with values can be right or wrong, not "
                                 f"{', '.join(a for a in self.acts if a not in valued)}")
        return self

    def matches(self, name: str, value_class: Guess) -> bool:
        return name in self.acts and (self.values is None or value_class in self.values)


class RulesFile(StrictModel):
    version: Literal[1]
    rules: tuple[Rule, ...] = Field(min_length=1)

    @model_validator(mode="after")
    def _unique_ids(self) -> RulesFile:
        ids = [r.id for r in self.rules]
        twice = sorted({i for i in ids if ids.count(i) > 1})
        if twice:
            raise ValueError(f"rule ids must be unique; used twice: {', '.join(twice)}")
        return self


# ----------------------------------------------------------------------------- what the rules read


@dataclass
class TutorState:
    """What the rules read, kept up to date turn by turn (``learner`` / ``tutor``)."""

    default_attribute: str = "obj"
    guesses: dict[str, str] = field(default_factory=dict)  # attribute -> "+" or "-" (a standing guess)
    settled: set[str] = field(default_factory=set)
    quizzed: dict[str, str] = field(default_factory=dict)  # the tutor's last "is this an X?": attribute -> mark
    closed: set[str] = field(default_factory=set)  # attributes whose settled label the learner acknowledged
    tutor_spoke: bool = False

    def copy(self) -> TutorState:
        return TutorState(self.default_attribute, dict(self.guesses), set(self.settled), dict(self.quizzed),
                          set(self.closed), self.tutor_spoke)

    def key(self) -> tuple:
        """A hashable summary (the simulator caches its choices per state)."""
        return (tuple(sorted(self.guesses.items())), tuple(sorted(self.settled)), tuple(sorted(self.quizzed.items())),
                tuple(sorted(self.closed)), self.tutor_spoke)

    # -- reading, for one act

    def about(self, act: MarkedAct) -> list[str]:
        """The attributes an act is about: its value slots, its ``attr=``, else none named (all).

        A "yes" answers the learner's whole turn, so ``ack`` is about every attribute, whatever
        value it names ("is this a tomato?" "yes, and it's red").
        """
        name, slots = act
        if name == "ack":
            return []
        if ACT_SLOT_RULES[name] == "attr":
            return [mark for _, mark in slots] or [self.default_attribute]
        return [key for key, _ in slots]

    def guess(self, attributes: Sequence[str]) -> Guess:
        marks = [self.guesses[a] for a in (attributes or self.guesses) if a in self.guesses]
        return "wrong" if "-" in marks else "right" if marks else "none"

    def is_settled(self, attributes: Sequence[str]) -> bool:
        return all(a in self.settled for a in attributes) if attributes else bool(self.settled)

    def is_closed(self, attributes: Sequence[str]) -> bool:
        return all(a in self.closed for a in attributes) if attributes else bool(self.closed)

    # -- updating

    def learner(self, acts: Iterable[MarkedAct]) -> None:
        for name, slots in acts:
            if name in ("polar", "inform", "ack") and slots:
                for key, mark in slots:
                    self.guesses[key] = mark
                    if name == "ack" and mark == "+" and key in self.settled:
                        self.closed.add(key)
            elif name == "ack":  # a bare "yes": to the tutor's quiz, else acknowledging what is settled
                if self.quizzed:
                    self.guesses.update(self.quizzed)
                else:
                    self.guesses.update({k: "+" for k in self.settled})
                    self.closed.update(self.settled)
            elif name == "reject":  # "no, it is not": denying a value is right when the value is wrong
                denied = dict(slots) or self.quizzed
                self.guesses.update({k: "+" if mark == "-" else "-" for k, mark in denied.items()})
            elif name in ("ask", "dont_know"):
                for attribute in self.about((name, slots)):
                    self.guesses.pop(attribute, None)
        self.quizzed = {}

    def tutor(self, acts: Iterable[MarkedAct]) -> None:
        acts = list(acts)
        self.quizzed = {}
        for act in acts:
            self._tutor_act(act)
        self.tutor_spoke = self.tutor_spoke or bool(acts)

    def _tutor_act(self, act: MarkedAct) -> None:
        name, slots = act
        if name == "ack":
            right = [k for k, m in slots if m == "+"] if slots else [k for k, m in self.guesses.items() if m == "+"]
            self.settled.update(right)
        elif name == "reject":
            for attribute in [k for k, _ in slots] or list(self.guesses):
                self.guesses.pop(attribute, None)
        elif name == "inform":
            for key, mark in slots:
                if mark == "+":
                    self.settled.add(key)
                    self.guesses.pop(key, None)
        elif name == "polar":
            self.quizzed.update(slots)


def value_class(act: MarkedAct) -> Guess:
    """``none`` for an act without values, ``wrong`` if any value is not the object's, else ``right``."""
    name, slots = act
    if ACT_SLOT_RULES[name] == "attr" or not slots:
        return "none"
    return "wrong" if any(mark == "-" for _, mark in slots) else "right"


# ----------------------------------------------------------------------------- the rules


class TutorRules:
    """The table, applied: which rules a proposed tutor turn would break."""

    def __init__(self, rules: RulesFile, source: str = ""):
        self.rules = rules.rules
        self.source = source

    def tracker(self, default_attribute: str = "obj") -> TutorState:
        return TutorState(default_attribute)

    def broken(self, state: TutorState, turn: Sequence[MarkedAct]) -> list[str]:
        """Ids of the rules the tutor turn ``turn`` breaks after the dialogue ``state`` (acts read in order)."""
        probe = state.copy()
        out: list[str] = []
        for act in turn:
            about = probe.about(act)
            values = value_class(act)
            for rule in self.rules:
                if rule.matches(act[0], values) and not self._holds(rule, probe, about):
                    out.append(rule.id)
            probe._tutor_act(act)
        return out

    def allows(self, state: TutorState, turn: Sequence[MarkedAct]) -> bool:
        return not self.broken(state, turn)

    @staticmethod
    def _holds(rule: Rule, state: TutorState, about: Sequence[str]) -> bool:
        if rule.never:
            return False
        c = rule.only_when
        return ((c.guess is None or state.guess(about) in c.guess)
                and (c.settled is None or state.is_settled(about) == c.settled)
                and (c.closed is None or state.is_closed(about) == c.closed)
                and (c.tutor_spoke is None or state.tutor_spoke == c.tutor_spoke))


def rules_path(corpora: str | Path) -> Path:
    """The table beside a corpus folder (or beside a corpus file)."""
    folder = Path(corpora)
    return (folder if folder.is_dir() else folder.parent) / RULES_FILE


def load_tutor_rules(path: str | Path | None = None) -> TutorRules:
    """Read the table (default: the project's ``corpora/coherence/tutor.yml``); errors name file and line."""
    if path is None:
        from dialogue.config import PROJECT_ROOT

        path = rules_path(PROJECT_ROOT / "corpora")
    return TutorRules(load_yaml_model(path, RulesFile, empty_ok=False), str(path))
