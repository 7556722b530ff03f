"""The information state of one object dialogue, and the pure updates that move it.

The dialogue manager keeps everything it knows about the current object in one
immutable :class:`InformationState`: the object under discussion, what the
classifier said (label, object confidence, per-class shares), the threshold in
force, the tutor's acts of the previous turn, the context (was a class
mentioned?), the turn history and the tutoring cost so far. Every change is a
small pure function ``(state, acts) -> state``; nothing here does I/O, reads a
global or talks to the classifier, so the same updates serve the chat, the
tablet server, the simulator and the experiment.

>>> from dialogue.acts import parse_acts
>>> from dialogue.perception import Perception
>>> s = start_object("apple_1", Perception("apple", 0.7, {"apple": 0.7, "pear": 0.3}), threshold=0.94)
>>> s.c_status, s.pre_context
(1, 'U')
>>> s = observe_learner(s, parse_acts("polar(obj=apple)"))
>>> s = observe_tutor(s, parse_acts("reject(); inform(obj=pear)"), CostConfig())
>>> s.taught, s.cost, s.pre_context, s.finished
('pear', 5.0, 'C', False)
>>> observe_learner(s, parse_acts("ack(obj=pear)")).finished
True
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, replace
from typing import Literal

from dialogue.acts import Act, format_acts, parse_acts
from dialogue.config import CostConfig
from dialogue.cost import turn_cost
from dialogue.perception import Perception

__all__ = [
    "InformationState",
    "HistoryTurn",
    "c_status",
    "mentioned_value",
    "observe_learner",
    "observe_tutor",
    "start_object",
    "state_from_json",
    "state_to_json",
    "trust",
]

#: The acts with which a tutor asks the learner something it must answer.
QUESTION_ACTS = frozenset({"ask", "polar"})


@dataclass(frozen=True, slots=True)
class HistoryTurn:
    """One turn of an information state's history: who spoke and the acts understood.

    (A corpus turn, with its words and file line, is :class:`dialogue.corpus.CorpusTurn`.)
    """

    speaker: Literal["T", "L"]
    acts: tuple[Act, ...]


def c_status(confidence: float, threshold: float, unconfident_below: float = 0.5) -> int:
    """Eq. (5) as DESIGN.md reads it: 2 above the threshold, 0 below 0.5, else 1.

    >>> c_status(0.97, 0.94), c_status(0.94, 0.94), c_status(0.49, 0.94)
    (2, 1, 0)
    """
    if confidence > threshold:
        return 2
    if confidence >= unconfident_below:
        return 1
    return 0


@dataclass(frozen=True, slots=True)
class InformationState:
    """Everything the learner knows about the object under discussion.

    ``taught`` is the label the tutor gave or confirmed in this dialogue (None
    until then); ``context`` is the last class value anyone mentioned (None is the
    paper's *U*, unmentioned); ``finished`` is set when the dialogue reached its
    end: the label was taught and acknowledged, or the classifier was trusted.
    """

    object_id: str | None = None
    perception: Perception = Perception(None, 0.0, {})
    threshold: float = 1.0
    unconfident_below: float = 0.5
    attribute: str = "obj"
    tutor_acts: tuple[Act, ...] | None = None  # None: the tutor has not spoken yet
    learner_acts: tuple[Act, ...] = ()
    context: str | None = None
    taught: str | None = None
    trusted: bool = False
    finished: bool = False
    history: tuple[HistoryTurn, ...] = ()
    cost: float = 0.0
    penalty: float = 0.0
    seed: int = 0  # the learner's words are drawn from (seed, turn number): same state, same words

    @property
    def label(self) -> str | None:
        """The classifier's prediction for the object (None: empty memory)."""
        return self.perception.label

    @property
    def confidence(self) -> float:
        return self.perception.confidence if self.perception.label is not None else 0.0

    @property
    def c_status(self) -> int:
        return c_status(self.confidence, self.threshold, self.unconfident_below)

    @property
    def pre_context(self) -> Literal["U", "C"]:
        """The paper's preContext: was a class mentioned in the dialogue so far?"""
        return "U" if self.context is None else "C"

    @property
    def tutor_asked(self) -> bool:
        """Did the tutor's previous turn ask the learner a question?"""
        return any(a.name in QUESTION_ACTS for a in self.tutor_acts or ())

    @property
    def final_label(self) -> str | None:
        """The label the object ends up with: taught, else the trusted prediction."""
        return self.taught if self.taught is not None else (self.label if self.trusted else None)


def start_object(object_id: str | None, perception: Perception, threshold: float,
                 unconfident_below: float = 0.5, attribute: str = "obj", seed: int = 0) -> InformationState:
    """A fresh state for a newly arrived object, classified as ``perception``."""
    if not 0.0 <= threshold <= 1.0:
        raise ValueError(f"threshold must lie in [0, 1], got {threshold}")
    return InformationState(object_id=object_id, perception=perception, threshold=float(threshold),
                            unconfident_below=unconfident_below, attribute=attribute, seed=int(seed))


def trust(state: InformationState) -> InformationState:
    """The threshold trusts the classifier: the label is inferred, no dialogue."""
    if state.c_status != 2:
        raise ValueError(f"cannot trust a prediction of confidence {state.confidence:.3f} "
                         f"at threshold {state.threshold:.3f}")
    return replace(state, trusted=True, finished=True)


def mentioned_value(acts: Iterable[Act], attribute: str) -> str | None:
    """The last value of ``attribute`` named by any of ``acts`` (None if none)."""
    value = None
    for act in acts:
        v = act.get(attribute) if act.name != "ask" and act.name != "dont_know" else None
        if v is not None:
            value = v
    return value


def _learner_guess(state: InformationState) -> str | None:
    """The value the learner put forward in its last turn (polar, inform or ack)."""
    for act in reversed(state.learner_acts):
        if act.name in ("polar", "inform", "ack"):
            value = act.get(state.attribute)
            if value is not None:
                return value
    return None


def observe_tutor(state: InformationState, acts: Iterable[Act], costs: CostConfig,
                  spoken: Iterable[Act] | None = None) -> InformationState:
    """The learner understood the tutor as ``acts``: record them, charge the cost, learn what they teach.

    A label is taught by ``inform(<attr>=X)`` (also inside a correction) or by
    ``ack(<attr>=X)``; a plain ``ack`` confirms the learner's own guess. A reject
    withdraws a confirmation given in this turn's context. The cost is the
    tutor's effort, so it is charged on what the tutor said (``spoken``, when a
    recogniser may have heard something else) rather than on what was understood.
    """
    acts = tuple(acts)
    taught = state.taught
    guess = _learner_guess(state)
    for act in acts:
        value = act.get(state.attribute)
        if act.name == "inform" and value is not None:
            taught = value
        elif act.name == "ack":
            if value is not None:
                taught = value
            elif guess is not None:
                taught = guess
        elif act.name == "reject" and taught is not None and taught == (value or guess):
            taught = None
    context = mentioned_value(acts, state.attribute) or state.context
    return replace(
        state,
        tutor_acts=acts,
        taught=taught,
        context=context,
        history=(*state.history, HistoryTurn("T", acts)),
        cost=state.cost + turn_cost(acts if spoken is None else spoken, costs),
    )


def observe_learner(state: InformationState, acts: Iterable[Act], penalty: float = 0.0) -> InformationState:
    """The learner said ``acts`` (``penalty``: what the MDP charges for them).

    Acknowledging a taught label ends the dialogue: the label is settled and the
    learner said so ("okay, an apple. got it.").
    """
    acts = tuple(acts)
    finished = state.finished or (state.taught is not None and any(a.name == "ack" for a in acts))
    context = mentioned_value(acts, state.attribute) or state.context
    return replace(
        state,
        learner_acts=acts,
        context=context,
        finished=finished,
        history=(*state.history, HistoryTurn("L", acts)),
        penalty=state.penalty + penalty,
    )


# ----------------------------------------------------------------------------- saved form


def state_to_json(state: InformationState) -> dict:
    """A JSON-able form of ``state`` (acts in their text form); :func:`state_from_json` reads it back."""
    def acts(a: tuple[Act, ...] | None) -> str | None:
        return None if a is None else format_acts(a)

    p = state.perception
    return {
        "object_id": state.object_id,
        "perception": {"label": p.label, "confidence": p.confidence, "shares": dict(p.shares)},
        "threshold": state.threshold, "unconfident_below": state.unconfident_below,
        "attribute": state.attribute, "tutor_acts": acts(state.tutor_acts),
        "learner_acts": acts(state.learner_acts), "context": state.context, "taught": state.taught,
        "trusted": state.trusted, "finished": state.finished,
        "history": [[t.speaker, format_acts(t.acts)] for t in state.history],
        "cost": state.cost, "penalty": state.penalty, "seed": state.seed,
    }


def state_from_json(data: dict) -> InformationState:
    """The state :func:`state_to_json` wrote (raises ValueError naming what is malformed)."""
    try:
        p = data["perception"]
        tutor = data["tutor_acts"]
        history = []
        for speaker, text in data["history"]:
            if speaker not in ("T", "L"):
                raise ValueError(f"history speaker must be T or L, got {speaker!r}")
            history.append(HistoryTurn(speaker, parse_acts(text)))
        return InformationState(
            object_id=data["object_id"],
            perception=Perception(p["label"], float(p["confidence"]),
                                  {str(k): float(v) for k, v in p["shares"].items()}),
            threshold=float(data["threshold"]), unconfident_below=float(data["unconfident_below"]),
            attribute=str(data["attribute"]), tutor_acts=None if tutor is None else parse_acts(tutor),
            learner_acts=parse_acts(data["learner_acts"]), context=data["context"], taught=data["taught"],
            trusted=bool(data["trusted"]), finished=bool(data["finished"]), history=tuple(history),
            cost=float(data["cost"]), penalty=float(data["penalty"]), seed=int(data["seed"]),
        )
    except (KeyError, TypeError, AttributeError) as exc:
        raise ValueError(f"malformed information state ({type(exc).__name__}: {exc})") from None
