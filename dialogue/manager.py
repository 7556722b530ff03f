"""The dialogue manager: one ``turn`` function that every front end calls.

The terminal chat, the tablet server, simulator runs and the experiment all
drive the learner through :meth:`DialogueManager.turn`: the tutor's input (text,
an n-best list of ASR hypotheses ``[(text, confidence)]``, or acts) and the
current :class:`~dialogue.state.InformationState` go in; the learner's acts,
their words, the new state and what happened (:class:`Event`) come out. It does
no I/O and never touches the classifier: learning is an event
(``Event("learned", label=...)``) that the caller applies, as
:class:`Learner` does.

:class:`Learner` is the robot itself for live front ends: it owns the
classifier, the threshold policy and the bin accounting, and makes the object
session explicit::

    result = learner.meet(views)      # perceive -> trust or open the dialogue
    result = learner.hear("it's a pear")   # turn -> learn if labelled -> bins

>>> from dialogue.acts import parse_acts
>>> from dialogue.perception import Perception
>>> from dialogue.policies.rules import load_rules
>>> from dialogue.config import PROJECT_ROOT
>>> dm = DialogueManager(load_rules(PROJECT_ROOT / "policies" / "rules.yaml"))
>>> opening = dm.open(start_object("obj-1", Perception("lemon", 0.7), threshold=0.95))
>>> opening.acts
(Act('polar(obj=lemon)'),)
>>> reply = dm.turn(opening.state, parse_acts("reject(); inform(obj=lime)"))
>>> reply.acts, [e.kind for e in reply.events]
((Act('ack(obj=lime)'),), ['cost', 'learned', 'finished'])
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Literal

import numpy as np

from dialogue.acts import Act, format_acts
from dialogue.config import Config
from dialogue.perception import Perceiver, Perception
from dialogue.policies.control import penalty, realise_action
from dialogue.state import InformationState, observe_learner, observe_tutor, start_object, trust

__all__ = [
    "Conversation", "DialogueManager", "Event", "Exchange", "Learner", "TurnResult", "TutorInput", "converse",
    "load_learner", "load_manager", "start_object",
]

#: The paper's settings; frozen, so one shared instance serves as every default.
DEFAULT_CONFIG = Config()

#: What a front end may pass as the tutor's turn: text, ASR n-best, or acts.
TutorInput = str | Sequence[tuple[str, float | None]] | Sequence[Act]


@dataclass(frozen=True)
class Event:
    """Something a front end or the experiment may want to know about a turn.

    ``trusted``: the classifier was trusted, no question (label, value=confidence);
    ``cost``: the tutor's turn cost something (value); ``penalty``: the learner's
    act was inappropriate (value); ``learned``: the label to learn the object's
    views under; ``finished``: the object's dialogue is over (label: its label).
    """

    kind: Literal["trusted", "cost", "penalty", "learned", "finished"]
    label: str | None = None
    value: float | None = None


@dataclass(frozen=True)
class TurnResult:
    acts: tuple[Act, ...]  # the learner's acts (empty: it says nothing)
    text: str  # their words ("" for nothing, or for listening)
    state: InformationState
    events: tuple[Event, ...] = ()
    understood: tuple[Act, ...] = ()  # the tutor's acts as the NLU understood them
    confidence: float | None = None  # the NLU's confidence in ``understood`` (n-best input)

    def event(self, kind: str) -> Event | None:
        return next((e for e in self.events if e.kind == kind), None)


class DialogueManager:
    """NLU -> information state -> dialogue policy -> NLG, as pure turns.

    ``policy`` has ``choose(state) -> action`` (learned or hand-written);
    ``nlu``/``nlg`` are optional: without NLU only act input is understood,
    without NLG the text is the acts' text form.
    """

    def __init__(self, policy, config: Config = DEFAULT_CONFIG, nlu=None, nlg=None, seed: int | None = 0):
        self.policy = policy
        self.config = config
        self.nlu = nlu
        self.nlg = nlg
        self.rng = np.random.default_rng(seed)

    # -- understanding

    def understand(self, tutor_input: TutorInput, context: Sequence[Act] = ()) -> tuple[tuple[Act, ...], float | None]:
        """The tutor's acts (and a confidence for n-best input) from any input form."""
        if isinstance(tutor_input, str):
            return self._nlu().parse(tutor_input, context), None
        items = list(tutor_input)
        if all(isinstance(a, Act) for a in items):
            return tuple(items), None
        if all(isinstance(h, tuple) and len(h) == 2 and isinstance(h[0], str) for h in items):
            interpretation = self._nlu().parse_nbest(items, context)
            return tuple(interpretation.acts), interpretation.confidence
        raise TypeError("tutor input must be a text, a list of (text, confidence) ASR hypotheses, "
                        "or a list of dialogue acts")

    def _nlu(self):
        if self.nlu is None:
            raise ValueError("this dialogue manager has no NLU: pass dialogue acts, not text")
        return self.nlu

    def say(self, acts: Sequence[Act], after: Sequence[Act] = ()) -> str:
        """Words for the learner's ``acts``, right ``after`` the tutor's last acts."""
        if not acts or all(a.name == "listen" for a in acts):
            return ""
        return self.nlg.realise(acts, self.rng, after) if self.nlg is not None else format_acts(acts)

    # -- the two entry points

    def open(self, state: InformationState) -> TurnResult:
        """A new object: trust the classifier (cStatus 2) or make the first move."""
        if state.c_status == 2:
            trusted = trust(state)
            return TurnResult((), "", trusted, (Event("trusted", state.label, state.confidence),
                                                Event("finished", state.label)))
        return self._respond(state, ())

    def turn(self, state: InformationState, tutor_input: TutorInput) -> TurnResult:
        """The tutor spoke: update the state, choose and realise the learner's answer."""
        understood, confidence = self.understand(tutor_input, state.learner_acts)
        before = state
        if state.finished and understood:
            # The tutor goes on about an object the learner considered done (say, a correction
            # after it trusted itself): the dialogue reopens.
            state = replace(state, finished=False, trusted=False)
        state = observe_tutor(state, understood, self.config.costs)
        events: list[Event] = []
        if state.cost > before.cost:
            events.append(Event("cost", value=state.cost - before.cost))
        if state.finished or (before.finished and not understood):
            # Nothing left to say: e.g. the tutor's "good job" after the learner's "okay, an apple".
            return TurnResult((), "", replace(state, finished=True), tuple(events), understood, confidence)
        return self._respond(state, tuple(events), understood, confidence)

    def _respond(self, state: InformationState, events: tuple[Event, ...], understood: tuple[Act, ...] = (),
                 confidence: float | None = None) -> TurnResult:
        action = self.policy.choose(state)
        pen = penalty(state, action, self.config.dialogue)
        acts = realise_action(state, action)
        after = observe_learner(state, acts, pen)
        out = list(events)
        if pen:
            out.append(Event("penalty", value=pen))
        if after.finished and not state.finished:
            out.append(Event("learned", after.taught))
            out.append(Event("finished", after.taught))
        return TurnResult(acts, self.say(acts, state.tutor_acts or ()), after, tuple(out), understood, confidence)


def load_manager(config: Config = DEFAULT_CONFIG, policy_path: str | Path | None = None,
                 with_language: bool = True, seed: int | None = 0, rules_only: bool = False) -> DialogueManager:
    """The shipped learner: the trained dialogue policy (rules where it never trained), NLU, NLG.

    ``policy_path`` defaults to ``policies/dialogue.json``; ``rules_only`` uses the
    hand-written policy instead.
    """
    from dialogue.policies.control import load_dialogue_policy
    from dialogue.policies.rules import load_rules

    folder = config.paths.resolve("policies")
    rules = load_rules(folder / "rules.yaml")
    path = Path(policy_path) if policy_path is not None else folder / "dialogue.json"
    if rules_only:
        policy = rules
    elif policy_path is not None or path.exists():
        policy = load_dialogue_policy(path, fallback=rules, min_visits=config.dialogue.min_visits,
                                      min_advantage=config.dialogue.min_advantage)
    else:
        policy = rules  # before the first training run: the hand-written policy
    nlu = nlg = None
    if with_language:
        from dialogue.corpus import load_corpus
        from dialogue.nlg import load_nlg
        from dialogue.nlu import load_nlu

        # one NLU and the configured corpus for both (load_nlg would otherwise load the
        # default grammars and corpus a second time)
        nlu = load_nlu(config.paths.resolve("grammars"))
        corpus = load_corpus(config.paths.resolve("corpora"), nlu.attributes)
        nlg = load_nlg(config.paths.resolve("templates"), corpus, speaker="learner", nlu=nlu)
    return DialogueManager(policy, config, nlu, nlg, seed)


class Learner:
    """The robot in a live session: classifier + threshold policy + dialogue manager.

    One object at a time: :meth:`meet` perceives it and opens the dialogue,
    :meth:`hear` takes each tutor turn. When a dialogue settles a label the
    classifier learns the object's views under it (only then). Every
    ``bin_size`` objects the threshold policy moves the threshold, from the
    bin's local accuracy: an object counts as correctly predicted when its final
    label (taught, or trusted and never corrected) is the initial prediction.
    """

    def __init__(self, manager: DialogueManager, perceiver: Perceiver, threshold_policy,
                 config: Config = DEFAULT_CONFIG, bin_size: int | None = None,
                 on_learn: Callable[[str, Any], None] | None = None):
        self.manager = manager
        self.perceiver = perceiver
        self.threshold_policy = threshold_policy
        self.config = config
        self.bin_size = bin_size or config.protocol.test_bin_size
        self.threshold = threshold_policy.start(config.threshold)
        self.on_learn = on_learn
        self.state: InformationState | None = None
        self.views: Any = None
        self.learned_current = False
        self.objects = 0
        self.bin_hits: list[bool] = []
        self.accuracies: list[float] = []
        self.cost = 0.0

    def meet(self, views: Any, object_id: str | None = None) -> TurnResult:
        """A new object arrives: close the previous one, classify, trust or talk."""
        self._close()
        self.objects += 1
        self.views = views
        self.learned_current = False
        perception = Perception.of(self.perceiver.classify(views))
        cfg = self.config.dialogue
        state = start_object(object_id or f"object-{self.objects}", perception, self.threshold,
                             cfg.unconfident_below, cfg.attributes[0])
        return self._apply(self.manager.open(state))

    def hear(self, tutor_input: TutorInput) -> TurnResult:
        if self.state is None:
            raise ValueError("no object under discussion: call meet(views) first")
        return self._apply(self.manager.turn(self.state, tutor_input))

    def _apply(self, result: TurnResult) -> TurnResult:
        previous = self.state.cost if self.state is not None and self.state.object_id == result.state.object_id else 0.0
        self.cost += result.state.cost - previous
        self.state = result.state
        learned = result.event("learned")
        if learned is not None and learned.label is not None and not self.learned_current:
            self.perceiver.learn(self.views, learned.label)
            self.learned_current = True
            if self.on_learn is not None:
                self.on_learn(learned.label, self.views)
        return result

    def _close(self) -> None:
        """Bin accounting for the object just finished (or abandoned)."""
        state = self.state
        if state is None:
            return
        if state.taught is not None and not self.learned_current:
            # The tutor named it but the learner never got to acknowledge: still learn it.
            self.perceiver.learn(self.views, state.taught)
            self.learned_current = True
        final = state.final_label
        self.bin_hits.append(final is not None and final == state.label)
        if len(self.bin_hits) == self.bin_size:
            from dialogue.envs import level_rel, move_threshold, threshold_key

            accuracy = sum(self.bin_hits) / len(self.bin_hits)
            self.accuracies.append(accuracy)
            self.bin_hits = []
            observation = threshold_key(self.threshold, level_rel(accuracy))
            action = self.threshold_policy.choose(observation, {"accuracies": list(self.accuracies)})
            self.threshold = move_threshold(self.threshold, action, self.config.threshold)
        self.state = None


@dataclass(frozen=True)
class Exchange:
    """One turn of a simulated conversation, as said and as understood."""

    speaker: Literal["T", "L"]
    text: str
    acts: tuple[Act, ...]  # what the speaker meant
    understood: tuple[Act, ...] = ()  # tutor turns: what the learner's NLU made of the words


@dataclass(frozen=True)
class Conversation:
    exchanges: tuple[Exchange, ...]
    state: InformationState
    events: tuple[Event, ...]
    success_reward: float = 10.0

    @property
    def reward(self) -> float:
        """R_glob of the dialogue (eq. 6) with the configured success reward, or minus cost when unsettled."""
        bonus = self.success_reward if self.state.finished and not self.state.trusted else 0.0
        return bonus - self.state.cost - self.state.penalty


def converse(manager: DialogueManager, tutor, state: InformationState, truth: dict[str, str],
             rng: np.random.Generator, max_turns: int | None = None) -> Conversation:
    """Play one object dialogue between the learner (through ``turn``) and a simulated tutor.

    The tutor's words go through the learner's NLU when both have text, so a
    simulated run exercises the same path as a person typing in the chat.
    """
    max_turns = max_turns or manager.config.dialogue.max_turns
    exchanges: list[Exchange] = []
    result = manager.open(state)
    events = list(result.events)
    if result.acts:
        exchanges.append(Exchange("L", result.text, result.acts))
    state = result.state
    learner_turns = 1 if result.acts else 0
    def tutor_turn(state: InformationState) -> TurnResult | None:
        meant, text, heard = tutor.respond(state.history, truth, rng)
        if not meant and not text:
            return None
        result = manager.turn(state, text if (text and manager.nlu is not None) else heard)
        exchanges.append(Exchange("T", text, meant, result.understood))
        events.extend(result.events)
        return result

    while not state.trusted and learner_turns < max_turns:
        result = tutor_turn(state)
        if result is None:  # the tutor says nothing: the learner speaks again
            result = manager._respond(state, ())
            events.extend(result.events)
        state = result.state
        if result.acts:
            exchanges.append(Exchange("L", result.text, result.acts))
            learner_turns += 1
        if state.finished:
            if result.acts:  # the learner acknowledged: the tutor has a closing turn ("good job")
                closing = tutor_turn(state)
                state = closing.state if closing is not None else state
            break
    return Conversation(tuple(exchanges), state, tuple(events), manager.config.dialogue.success_reward)


def load_learner(perceiver: Perceiver, config: Config = DEFAULT_CONFIG, setting: str | None = None,
                 manager: DialogueManager | None = None) -> Learner:
    """The shipped robot around ``perceiver``: dialogue manager plus the ``setting``'s threshold policy.

    ``setting`` is FT, RT or RLT (default: ``threshold.setting``); RLT reads
    ``policies/threshold.json``.
    """
    from dialogue.policies.threshold import threshold_policy

    setting = setting or config.threshold.setting
    rlt = config.paths.resolve("policies") / "threshold.json" if setting == "RLT" else None
    return Learner(manager or load_manager(config), perceiver, threshold_policy(setting, config.threshold, rlt), config)
