"""The robot: the one object-session engine that the chat, the server, the simulator and both MDPs run.

An object session, always the same five steps::

    robot.meet(views)            # perceive -> trust (cStatus 2) or open the dialogue
    robot.hear("it's a pear")    # tutor turns; the learner answers (its policy, or ``act(action)``)
    ...                          # the views are learned as soon as the label is settled
    robot.close()                # -> ObjectOutcome; bin accounting (eq. 7), the bin's record

At the start of every bin of ``bin_size`` objects the threshold policy decides
from the previous bin (``curThreshold|levelRel``) whether to lower, keep or raise
the threshold: the paper's adaptive-threshold MDP steps once per bin, and the
experiment's environment (:class:`dialogue.envs.ThresholdEnv`) applies its
agent's action at exactly that point.

One definition of a correct object, for local accuracy (eq. 7):
:func:`prediction_correct`. The initial prediction is compared with the
object's true label: the truth where it is known (simulation, the experiment),
else, live, the tutor's final word, or the trusted label while the tutor never
corrects it.

>>> from dialogue.acts import parse_acts
>>> from dialogue.manager import DialogueManager
>>> from dialogue.perception import Perception
>>> from dialogue.policies.rules import load_rules
>>> from dialogue.config import PROJECT_ROOT
>>> robot = Robot(DialogueManager(load_rules(PROJECT_ROOT / "policies" / "rules.yaml")))
>>> robot.begin(Perception("lemon", 0.7)).acts
(Act('polar(obj=lemon)'),)
>>> robot.hear(parse_acts("reject(); inform(obj=lime)")).acts
(Act('ack(obj=lime)'),)
>>> outcome = robot.close()
>>> outcome.predicted, outcome.truth, outcome.correct, outcome.cost
('lemon', 'lime', False, 5.0)
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from dialogue.acts import Act
from dialogue.config import Config
from dialogue.manager import DialogueManager, Event, TurnResult, TutorInput
from dialogue.perception import Perceiver, Perception
from dialogue.policies.threshold import move_threshold, threshold_state
from dialogue.state import InformationState, observe_learner, start_object

__all__ = [
    "BinRecord", "Conversation", "CurrentObject", "Exchange", "ObjectOutcome", "Robot", "converse", "load_robot",
    "prediction_correct", "true_label",
]

#: The paper's settings; frozen, so one shared instance serves as every default.
DEFAULT_CONFIG = Config()


def true_label(state: InformationState, truth: str | None = None) -> str | None:
    """The object's true label: ``truth`` where known, else the tutor's final word or the trusted label."""
    return truth if truth is not None else state.final_label


def prediction_correct(state: InformationState, truth: str | None = None) -> bool:
    """Eq. (7)'s test for one object: the initial prediction equals the object's true label."""
    label = true_label(state, truth)
    return state.label is not None and label is not None and state.label == label


@dataclass(frozen=True)
class ObjectOutcome:
    """What happened to one object: the initial prediction, trust, cost, learning."""

    object_id: str
    truth: str | None  # the true label accuracy was judged against (None: never settled)
    predicted: str | None
    confidence: float
    threshold: float
    correct: bool  # the initial prediction was right (what local accuracy counts)
    trusted: bool  # the threshold trusted the classifier when the object arrived
    cost: float
    penalty: float
    learned: str | None  # the label the classifier learned, None if it learned nothing
    turns: int  # learner turns
    views_id: str | None = None
    state: InformationState = field(default=None, repr=False, compare=False)

    def as_dict(self) -> dict[str, Any]:
        return {"object": self.object_id, "truth": self.truth, "predicted": self.predicted,
                "confidence": self.confidence, "threshold": self.threshold, "correct": self.correct,
                "trusted": self.trusted, "cost": self.cost, "penalty": self.penalty, "learned": self.learned,
                "turns": self.turns, "views": self.views_id}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> ObjectOutcome:
        return cls(str(data["object"]), data["truth"], data["predicted"], float(data["confidence"]),
                   float(data["threshold"]), bool(data["correct"]), bool(data["trusted"]), float(data["cost"]),
                   float(data["penalty"]), data["learned"], int(data["turns"]), data.get("views"))


@dataclass(frozen=True)
class BinRecord:
    """One learning step: a bin of objects under one threshold."""

    index: int
    threshold: float
    accuracy: float  # Acc_loc, eq. (7)
    cost: float  # tutoring cost of the bin's dialogues
    cumulative_cost: float
    trusted: int
    learned: int
    outcomes: tuple[ObjectOutcome, ...] = field(default=(), repr=False, compare=False)
    confidence: float = 0.0  # the mean object confidence of the bin's initial predictions

    def as_dict(self) -> dict[str, float | int]:
        return {"bin": self.index, "threshold": round(self.threshold, 4), "acc_loc": self.accuracy,
                "cost": self.cost, "cumulative_cost": self.cumulative_cost,
                "trusted": self.trusted, "learned": self.learned, "confidence": round(self.confidence, 6)}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> BinRecord:
        return cls(int(data["bin"]), float(data["threshold"]), float(data["acc_loc"]), float(data["cost"]),
                   float(data["cumulative_cost"]), int(data["trusted"]), int(data["learned"]),
                   confidence=float(data.get("confidence", 0.0)))


@dataclass
class CurrentObject:
    """The object under discussion: its state and what the robot needs to learn it."""

    state: InformationState
    views: Any = None  # what was classified
    learn_views: Any = None  # what is learned when the label is settled (default: ``views``)
    views_id: str | None = None  # a stable name for the views (a saved session records it)
    truth: str | None = None  # known only in simulation
    trusted: bool = False  # the threshold trusted the classifier on arrival
    learned: str | None = None  # the label learned so far
    lesson: Any = None  # what the perceiver's learn returned (to forget a lesson the tutor took back)
    turns: int = 0  # learner turns


class Robot:
    """The learner in an object session: its eyes, its dialogue manager, its threshold policy.

    ``perceiver`` may be None for a robot without eyes (dialogue-only simulations:
    objects arrive already classified, :meth:`begin`); ``threshold_policy`` may be
    None when something outside moves the threshold (an MDP agent:
    :meth:`move_threshold`). ``seed`` drives the one random choice made here: each
    object's seed for the learner's words.
    """

    def __init__(self, manager: DialogueManager, perceiver: Perceiver | None = None, threshold_policy=None,
                 config: Config = DEFAULT_CONFIG, *, bin_size: int | None = None, seed: int | None = 0):
        self.manager = manager
        self.perceiver = perceiver
        self.threshold_policy = threshold_policy
        self.config = config
        self.bin_size = bin_size or config.protocol.test_bin_size
        if self.bin_size < 1:
            raise ValueError(f"bin_size must be at least 1, got {self.bin_size}")
        self.threshold = threshold_policy.start(config.threshold) if threshold_policy is not None \
            else config.threshold.initial
        self.rng = np.random.default_rng(seed)
        self.bins: list[BinRecord] = []
        self.pending: list[ObjectOutcome] = []  # the closed objects of the bin in progress
        self.bin_opened = False  # has the threshold decision for the bin in progress been taken?
        self.objects = 0
        self.cost = 0.0
        self.current: CurrentObject | None = None
        self.memory_version = 0  # counts the perceiver's changes (a saved session writes memory only then)

    # -- reading

    @property
    def state(self) -> InformationState | None:
        return self.current.state if self.current is not None else None

    @property
    def accuracies(self) -> list[float]:
        return [b.accuracy for b in self.bins]

    @property
    def threshold_observation(self) -> str:
        """The threshold MDP's state now: ``curThreshold|levelRel`` of the last finished bin, and the
        reliability signals ``threshold.state`` adds (:func:`dialogue.policies.threshold.threshold_state`)."""
        last = self.bins[-1] if self.bins else None
        known = len(getattr(self.perceiver, "classes_", ()) or ()) if self.perceiver is not None else 0
        return threshold_state(self.config.threshold, self.threshold, last.accuracy if last else None,
                               known=known, step=len(self.bins), confidence=last.confidence if last else None)

    # -- the object session

    def meet(self, views: Any, object_id: str | None = None, *, truth: str | None = None,
             learn_views: Any = None, views_id: str | None = None, respond: bool = True) -> TurnResult:
        """A new object arrives: close the one before, classify ``views``, trust or talk.

        ``respond=False`` leaves the learner's first move to the caller (:meth:`act`).
        """
        if self.perceiver is None:
            raise ValueError("this robot has no perceiver: give it the classification (begin)")
        if self.current is not None:
            self.close()  # first, so that what it learned counts for this object
        perception = Perception.of(self.perceiver.classify(views))
        return self.begin(perception, object_id, truth=truth, views=views, learn_views=learn_views,
                          views_id=views_id, respond=respond)

    def begin(self, perception: Perception, object_id: str | None = None, *, truth: str | None = None,
              views: Any = None, learn_views: Any = None, views_id: str | None = None,
              respond: bool = True) -> TurnResult:
        """A new object, already classified as ``perception``: trust it or open the dialogue."""
        if self.current is not None:
            self.close()
        self._open_bin()
        self.objects += 1
        cfg = self.config.dialogue
        state = start_object(object_id or f"object-{self.objects}", perception, self.threshold,
                             cfg.unconfident_below, cfg.attributes[0], seed=int(self.rng.integers(2**31)))
        self.current = CurrentObject(state, views, views if learn_views is None else learn_views, views_id,
                                     truth, trusted=state.c_status == 2)
        if state.c_status == 2 or respond:
            return self._apply(self.manager.open(state))
        return TurnResult((), "", state)

    def hear(self, tutor_input: TutorInput, *, spoken: Sequence[Act] | None = None,
             respond: bool = True) -> TurnResult:
        """The tutor's turn; the learner answers unless ``respond=False`` (then :meth:`act`)."""
        state = self._current().state
        if respond:
            return self._apply(self.manager.turn(state, tutor_input, spoken))
        return self._apply(self.manager.hear(state, tutor_input, spoken))

    def act(self, action: str | None = None) -> TurnResult:
        """The learner's turn: ``action`` (a dialogue MDP action) or its policy's choice."""
        current = self._current()
        if current.state.finished:
            raise RuntimeError("the object's dialogue is over: hear the tutor, or close() it")
        return self._apply(self.manager.respond(current.state, action))

    def close(self) -> ObjectOutcome:
        """End the current object: learn a label the tutor gave and the learner never acknowledged, count it."""
        current = self._current()
        state = current.state
        if state.taught is not None:
            self._learn(state.taught)
        outcome = ObjectOutcome(
            state.object_id, true_label(state, current.truth), state.label, state.confidence,
            state.threshold, prediction_correct(state, current.truth), current.trusted, state.cost,
            state.penalty, current.learned, current.turns, current.views_id, state)
        self.current = None
        self.pending.append(outcome)
        if len(self.pending) >= self.bin_size:
            self.end_bin()
        return outcome

    # -- bins and the threshold

    def end_bin(self) -> BinRecord | None:
        """Close the bin in progress (a full one closes itself; the last of a pass may be short)."""
        if not self.pending:
            return None
        outcomes = tuple(self.pending)
        cost = sum(o.cost for o in outcomes)
        previous = self.bins[-1].cumulative_cost if self.bins else 0.0
        record = BinRecord(len(self.bins), outcomes[0].threshold, sum(o.correct for o in outcomes) / len(outcomes),
                           cost, previous + cost, sum(o.trusted for o in outcomes),
                           sum(o.learned is not None for o in outcomes), outcomes,
                           confidence=sum(o.confidence for o in outcomes) / len(outcomes))
        self.bins.append(record)
        self.pending = []
        self.bin_opened = False
        return record

    def move_threshold(self, action: str) -> float:
        """Apply a threshold MDP action (``lower`` / ``keep`` / ``raise``) for the bin about to start."""
        self.threshold = move_threshold(self.threshold, action, self.config.threshold)
        self.bin_opened = True
        return self.threshold

    def _open_bin(self) -> None:
        if self.pending or self.bin_opened:
            return
        if self.threshold_policy is not None:
            action = self.threshold_policy.decide(self.threshold_observation, {"accuracies": self.accuracies})
            self.move_threshold(action)
        self.bin_opened = True

    # -- front-end conveniences (the chat's /undo and /state, a polite goodbye)

    def answer(self, tutor_input: TutorInput, *, spoken: Sequence[Act] | None = None) -> TurnResult:
        """The tutor's turn, as :meth:`hear`, except that a farewell ("bye", "see you") is answered
        with the learner's goodbye instead of more about the object (the result has a ``bye`` event).
        The object stays under discussion: a later session carries on with it."""
        current = self._current()
        heard = self.manager.hear(current.state, tutor_input, spoken)
        if any(a.name == "bye" for a in heard.understood):
            acts = (Act("bye"),)
            text = self.manager.say(heard.state, acts)
            state = observe_learner(heard.state, acts)
            return self._apply(TurnResult(acts, text, state, heard.events + (Event("bye"),), heard.understood,
                                          heard.confidence))
        return self._apply(self.manager.reply(heard))

    def farewell(self, tutor_input: TutorInput) -> TurnResult | None:
        """With no object under discussion: the learner's goodbye when the tutor's turn is a
        farewell ("bye"), else None (there is nothing to talk about)."""
        understood, confidence = self.manager.understand(tutor_input)
        if not any(a.name == "bye" for a in understood):
            return None
        acts = (Act("bye"),)
        nlg = self.manager.nlg
        text = nlg.realise(acts, np.random.default_rng([self.objects, len(self.bins)]), understood) \
            if nlg is not None else "bye()"
        return TurnResult(acts, text, None, (Event("bye"),), understood, confidence)

    def undo(self) -> tuple[Any, str] | None:
        """Forget the perceiver's last lesson (``(lesson id, label)``; None when there is none).

        If the lesson was the current object's, that object's label is unsettled again (its
        dialogue reopens, and closing it learns nothing) so that the tutor may teach it anew.
        Outcomes and costs already counted stay: they are what happened.
        """
        lessons = getattr(self.perceiver, "lessons", None)
        if not lessons or not hasattr(self.perceiver, "forget"):
            return None
        last = lessons[-1]
        self.perceiver.forget(last.id)
        self.memory_version += 1
        current = self.current
        if current is not None and current.lesson == last.id:
            current.lesson = None
            current.learned = None
            current.state = replace(current.state, taught=None, finished=False, trusted=False)
        return last.id, last.label

    def summary(self) -> dict[str, Any]:
        """What the robot knows and has done: threshold, labels, memory nodes, cost, objects, Acc_loc of recent bins."""
        perceiver = self.perceiver
        labels = list(getattr(perceiver, "classes_", []) or [])
        network = getattr(perceiver, "network", None)
        nodes = 0
        if network is not None and getattr(network, "__sklearn_is_fitted__", lambda: False)():
            nodes = int(network.n_nodes_)
        return {"threshold": self.threshold, "labels": labels, "nodes": nodes, "cost": self.cost,
                "objects": self.objects, "bins": len(self.bins), "in_bin": len(self.pending),
                "acc_loc": [b.accuracy for b in self.bins[-5:]],
                "lessons": len(getattr(perceiver, "lessons", ()) or ()),
                "current": self.state.object_id if self.state is not None else None}

    # -- internals

    def _current(self) -> CurrentObject:
        if self.current is None:
            raise ValueError("no object under discussion: meet(views) first")
        return self.current

    def _apply(self, result: TurnResult) -> TurnResult:
        current = self._current()
        self.cost += result.state.cost - current.state.cost
        current.state = result.state
        if result.acts:
            current.turns += 1
        learned = result.event("learned")
        if learned is not None and learned.label is not None:
            self._learn(learned.label)
        return result

    def _learn(self, label: str) -> None:
        """Learn the current object's views under ``label`` (once; a changed label replaces the lesson)."""
        current = self._current()
        if current.learned == label:
            return
        if self.perceiver is None or current.learn_views is None:  # nothing to learn with, or from
            current.learned = label
            return
        if current.learned is not None and current.lesson is not None and hasattr(self.perceiver, "forget"):
            self.perceiver.forget(current.lesson)  # the tutor took the first label back
        current.lesson = self.perceiver.learn(current.learn_views, label)
        current.learned = label
        self.memory_version += 1


# ----------------------------------------------------------------------------- conversations with a tutor


@dataclass(frozen=True)
class Exchange:
    """One turn of a conversation, as said and as understood."""

    speaker: str  # "T" or "L"
    text: str
    acts: tuple[Act, ...]  # what the speaker meant
    understood: tuple[Act, ...] = ()  # tutor turns: what the learner's NLU made of the words


@dataclass(frozen=True)
class Conversation:
    exchanges: tuple[Exchange, ...]
    outcome: ObjectOutcome
    events: tuple[Event, ...]
    success_reward: float = 10.0

    @property
    def state(self) -> InformationState:
        return self.outcome.state

    @property
    def reward(self) -> float:
        """R_glob of the dialogue (eq. 6): the success reward when it settled the tutor's label (not a
        misheard one, where the truth is known), minus cost and penalties."""
        right = self.outcome.truth is None or self.state.final_label == self.outcome.truth
        bonus = self.success_reward if self.state.finished and not self.outcome.trusted and right else 0.0
        return bonus - self.state.cost - self.state.penalty


def converse(robot: Robot, tutor, truth: Mapping[str, str], rng: np.random.Generator, *,
             views: Any = None, perception: Perception | None = None, object_id: str | None = None,
             learn_views: Any = None, max_turns: int | None = None) -> Conversation:
    """One object session between ``robot`` and a simulated ``tutor``, from arrival to close.

    The object is given as ``views`` (the robot classifies them) or as its
    ``perception``. The tutor's words go through the robot's NLU when both have
    text, so a simulated run takes the same path as a person typing in the chat;
    a silent tutor is a turn with no acts, as in the dialogue MDP.
    """
    attribute = robot.config.dialogue.attributes[0]
    max_turns = max_turns or robot.config.dialogue.max_turns
    exchanges: list[Exchange] = []
    events: list[Event] = []

    def record(result: TurnResult) -> None:
        events.extend(result.events)
        if result.acts:
            exchanges.append(Exchange("L", result.text, result.acts))

    if perception is not None:
        record(robot.begin(perception, object_id, truth=truth.get(attribute), views=views, learn_views=learn_views))
    else:
        record(robot.meet(views, object_id, truth=truth.get(attribute), learn_views=learn_views))
    while not robot.state.trusted:
        if not robot.state.finished and robot.current.turns >= max_turns:
            break  # cut off: the label was never settled
        # the tutor follows the dialogue as it was said (its own words as meant, not as the learner heard them)
        meant, text, heard = tutor.respond(exchanges, truth, rng)
        use_text = bool(text) and robot.manager.nlu is not None
        result = robot.hear(text if use_text else heard, spoken=meant)
        exchanges.append(Exchange("T", text, tuple(meant), result.understood))
        record(result)
        if robot.state.finished and not result.acts:
            break  # the tutor's closing turn ("good job") after the learner's acknowledgement
    outcome = robot.close()
    return Conversation(tuple(exchanges), outcome, tuple(events), robot.config.dialogue.success_reward)


def load_robot(perceiver: Perceiver | None, config: Config = DEFAULT_CONFIG, setting: str | None = None,
               manager: DialogueManager | None = None, seed: int | None = None) -> Robot:
    """The shipped robot around ``perceiver``: the shipped dialogue manager and the ``setting``'s threshold policy.

    ``setting`` is FT, RT or RLT (default: ``threshold.setting``); RLT reads
    ``policies/threshold.json``. Bins are the test protocol's (``protocol.test_bin_size``).
    """
    from dialogue.manager import load_manager
    from dialogue.policies.threshold import threshold_policy

    setting = setting or config.threshold.setting
    rlt = config.paths.resolve("policies") / "threshold.json" if setting == "RLT" else None
    return Robot(manager or load_manager(config), perceiver, threshold_policy(setting, config.threshold, rlt), config,
                 seed=config.seed if seed is None else seed)
