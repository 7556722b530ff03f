"""An independent check of simulated (or corpus) dialogues: incoherent tutor turns, incoherent learner turns.

This module is the referee, not the player: it shares no code with the simulated tutor's
rules (:mod:`dialogue.tutor_rules`, which work on ``+``/``-`` marked tokens) and reads the
dialogue's real values and the object's truth instead, so a wrong rule table or a bug in
the generator shows up here as a count above zero. Its rules are issue 18's, written
directly:

Tutor (on the acts the tutor meant):

* ``confirm-wrong``: "yes" / "good job" when the learner's standing claim is not right:
  nothing claimed, a wrong value, or a claim the tutor has just rejected;
* ``reject-right``: "no" when no wrong claim stands (nothing claimed, a right claim, or one
  already rejected), or "it's not an X" about the object's own label: this is also how
  a tutor would correct a label it confirmed;
* ``teach-wrong``: teaching a value that is not the object's;
* ``question-after-close``: a question or "say that again?" after the learner acknowledged
  the settled, right label;
* ``greet-late``: hello after the tutor has already spoken; ``bye-early``: goodbye before
  any label is settled.

Learner (on the learner's acts and the tutor's acts as the learner understood them):

* ``ack-twice``: two learner turns in a row that are the same acknowledgement;
* ``after-close``: a learner turn after its own closing acknowledgement (an ``ack`` of the
  label the tutor taught or confirmed), unless the tutor meant to reopen the dialogue in
  between (a "no", another label, a question, "say that again?"): under ASR noise, the
  learner answering a "good job" it misheard as a new label;
* ``listen-thrice``: a third listen in a row.

>>> from dialogue.acts import parse_acts
>>> turns = [("L", parse_acts("polar(obj=lemon)")), ("T", parse_acts("reject()")),
...          ("L", parse_acts("listen()")), ("T", parse_acts("ack()"))]
>>> check_dialogue(turns, {"obj": "lime"}).tutor
[(3, 'confirm-wrong')]
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field

from dialogue.acts import ACT_SLOT_RULES, Act

__all__ = ["Findings", "check_dialogue", "check_dialogues"]

_QUESTIONS = frozenset({"ask", "polar", "repeat"})
#: What a tutor says to make a learner that has closed speak again (besides another label).
_REOPENING = _QUESTIONS | {"reject"}


@dataclass
class Findings:
    """Incoherent turns of one dialogue or many: ``(turn index, rule)`` per finding, and counts."""

    tutor: list[tuple[int, str]] = field(default_factory=list)
    learner: list[tuple[int, str]] = field(default_factory=list)
    tutor_turns: int = 0
    learner_turns: int = 0

    def counts(self) -> dict[str, int]:
        return dict(Counter(rule for _, rule in self.tutor)) | dict(Counter(rule for _, rule in self.learner))


def _turn_parts(turn) -> tuple[str, tuple[Act, ...], tuple[Act, ...]]:
    """``(speaker, acts meant, acts understood)`` of a turn given as a tuple or an object."""
    if isinstance(turn, tuple):
        speaker, acts = turn[0], tuple(turn[1])
        understood = tuple(turn[2]) if len(turn) > 2 and turn[2] is not None else acts
    else:
        speaker, acts = turn.speaker, tuple(turn.acts)
        # a tutor turn heard as nothing was understood as nothing (an empty tuple, not "as said")
        understood = tuple(turn.understood) if speaker == "T" and hasattr(turn, "understood") else acts
    return speaker, acts, understood


def _values(act: Act) -> dict[str, str]:
    return {} if ACT_SLOT_RULES[act.name] == "attr" else dict(act.slots)


def check_dialogue(turns: Sequence, truth: Mapping[str, str], default_attribute: str = "obj") -> Findings:
    """The incoherent turns of one dialogue: ``turns`` are ``(speaker, acts[, understood])``
    tuples or objects with ``speaker``, ``acts`` (and ``understood``), in order."""
    found = Findings()
    # The tutor's side, from what it meant and what the learner said.
    claim: dict[str, str] = {}  # the learner's standing claim: attribute -> value
    settled: set[str] = set()  # attributes the tutor taught or confirmed
    closed: set[str] = set()  # attributes whose settled label the learner acknowledged
    quiz: dict[str, str] = {}  # the tutor's last "is this an X?"
    spoke = False
    # The learner's side, from what it understood.
    taught: dict[str, str] = {}
    closing: dict[str, str] | None = None  # the label of the learner's closing acknowledgement
    previous_learner: tuple[Act, ...] | None = None
    listens = 0
    for index, turn in enumerate(turns):
        speaker, acts, understood = _turn_parts(turn)
        if speaker == "T":
            found.tutor_turns += 1
            rule = _tutor_breaks(acts, truth, claim, settled, closed, spoke, default_attribute)
            if rule:
                found.tutor.append((index, rule))
            spoke = spoke or bool(acts)
            quiz = {}
            for act in acts:
                values = _values(act)
                if act.name == "ack":
                    settled.update(k for k, v in (values or claim).items() if truth.get(k) == v)
                elif act.name == "reject":
                    for key in values or list(claim):
                        claim.pop(key, None)
                elif act.name == "inform":
                    for key, value in values.items():
                        if truth.get(key) == value:
                            settled.add(key)
                            claim.pop(key, None)
                elif act.name == "polar":
                    quiz.update(values)
            if closing is not None and any(a.name in _REOPENING or (a.name == "inform" and _values(a) != closing)
                                           for a in acts):
                closing = None  # a correction, or a question: the learner may answer it
            for act in understood:
                values = _values(act)
                if act.name in ("inform", "ack"):
                    taught.update(values)
                if act.name == "ack" and not values and previous_learner:
                    for earlier in previous_learner:
                        if earlier.name in ("polar", "inform", "ack"):
                            taught.update(_values(earlier))
                if act.name == "reject":
                    for key in _values(act) or list(taught):
                        taught.pop(key, None)
            continue
        found.learner_turns += 1
        if closing is not None:
            found.learner.append((index, "after-close"))
        is_listen = acts == (Act("listen"),)
        listens = listens + 1 if is_listen else 0
        if listens >= 3:
            found.learner.append((index, "listen-thrice"))
        if acts and all(a.name == "ack" for a in acts) and acts == previous_learner:
            found.learner.append((index, "ack-twice"))
        for act in acts:
            values = _values(act)
            if act.name == "ack" and values and all(taught.get(k) == v for k, v in values.items()):
                closing = values
        previous_learner = acts
        # what the tutor tracks of the learner's claim
        for act in acts:
            values = _values(act)
            if act.name in ("polar", "inform", "ack") and values:
                claim.update(values)
                if act.name == "ack":
                    closed.update(k for k, v in values.items() if k in settled and truth.get(k) == v)
            elif act.name == "ack":
                if quiz:
                    claim.update(quiz)
                else:
                    claim.update({k: truth[k] for k in settled if k in truth})
                    closed.update(settled)
            elif act.name == "reject":
                denied = values or quiz
                # denying a wrong value is a right claim; keep it as the truth, else as the denied value
                claim.update({k: truth.get(k, v) if truth.get(k) != v else f"not {v}" for k, v in denied.items()})
            elif act.name in ("ask", "dont_know"):
                key = act.get("attr") or default_attribute
                claim.pop(key, None)
        quiz = {}
    return found


def _tutor_breaks(acts: Iterable[Act], truth: Mapping[str, str], claim: Mapping[str, str],
                  settled: set[str], closed: set[str], spoke: bool, default_attribute: str) -> str | None:
    """The first of the tutor's rules that ``acts`` break, read in order on a copy of the state."""
    claim = dict(claim)
    settled = set(settled)
    for act in acts:
        values = _values(act)
        right = [truth.get(k) == v for k, v in claim.items()]
        if act.name == "ack":
            if any(truth.get(k) != v for k, v in values.items()) or not right or not all(right):
                return "confirm-wrong"
            settled.update(claim)
        elif act.name == "reject":
            if any(truth.get(k) == v for k, v in values.items()):
                return "reject-right"
            about = {k: claim[k] for k in (values or claim) if k in claim}
            if not about or all(truth.get(k) == v for k, v in about.items()):
                return "reject-right"
            for key in values or list(claim):
                claim.pop(key, None)
        elif act.name == "inform":
            if any(truth.get(k) != v for k, v in values.items()):
                return "teach-wrong"
            settled.update(values)
            for key in values:
                claim.pop(key, None)
        elif act.name in _QUESTIONS:
            key = act.get("attr") if ACT_SLOT_RULES[act.name] == "attr" else None
            about = [key] if key else list(values) or [default_attribute]
            if all(k in closed for k in about):
                return "question-after-close"
        elif act.name == "greet" and spoke:
            return "greet-late"
        elif act.name == "bye" and not settled:
            return "bye-early"
    return None


def check_dialogues(dialogues: Iterable[tuple[Sequence, Mapping[str, str]]]) -> Findings:
    """All findings over ``(turns, truth)`` pairs (turn indices are per dialogue)."""
    total = Findings()
    for turns, truth in dialogues:
        found = check_dialogue(turns, truth)
        total.tutor.extend(found.tutor)
        total.learner.extend(found.learner)
        total.tutor_turns += found.tutor_turns
        total.learner_turns += found.learner_turns
    return total
