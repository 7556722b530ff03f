"""The dialogue manager: the pure turn function under every object session.

:meth:`DialogueManager.turn` takes the tutor's input (text, an n-best list of
ASR hypotheses ``[(text, confidence)]``, or acts) and the current
:class:`~dialogue.state.InformationState`, and gives the learner's acts, their
words, the new state and what happened (:class:`Event`). It does no I/O, keeps
no state and never touches the classifier: learning is an event
(``Event("learned", label=...)``) that the object-session engine
(:class:`dialogue.robot.Robot`) applies. Its two halves are public, because an
MDP agent chooses the learner's action itself: :meth:`~DialogueManager.hear`
(the tutor's turn) and :meth:`~DialogueManager.respond` (the learner's).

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

from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Literal

import numpy as np

from dialogue.acts import Act, format_acts
from dialogue.config import Config
from dialogue.policies.control import penalty, realise_action
from dialogue.state import InformationState, observe_learner, observe_tutor, start_object, trust

__all__ = ["DialogueManager", "Event", "TurnResult", "TutorInput", "load_manager", "start_object"]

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
    action: str | None = None  # the dialogue MDP's action behind ``acts`` (None: the learner did not act)

    def event(self, kind: str) -> Event | None:
        return next((e for e in self.events if e.kind == kind), None)


class DialogueManager:
    """NLU -> information state -> dialogue policy -> NLG, as pure turns.

    ``policy`` has ``choose(state) -> action`` (learned or hand-written; None for
    a manager whose every learner action is given, as an MDP agent gives it);
    ``nlu``/``nlg`` are optional: without NLU only act input is understood,
    without NLG the text is the acts' text form. Pure: the same state and input
    give the same acts, words and events; the words are drawn from the state's own
    seed and turn number, never from a generator the manager keeps.
    """

    def __init__(self, policy, config: Config = DEFAULT_CONFIG, nlu=None, nlg=None):
        self.policy = policy
        self.config = config
        self.nlu = nlu
        self.nlg = nlg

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

    def say(self, state: InformationState, acts: Sequence[Act]) -> str:
        """Words for the learner's ``acts`` in ``state`` (right after the tutor's last acts).

        The template is drawn from a generator seeded by the state's seed and its turn
        number, so the same state always gets the same words.
        """
        if not acts or all(a.name == "listen" for a in acts):
            return ""
        if self.nlg is None:
            return format_acts(acts)
        rng = np.random.default_rng([state.seed, len(state.history)])
        return self.nlg.realise(acts, rng, state.tutor_acts or ())

    # -- the entry points

    def open(self, state: InformationState, action: str | None = None) -> TurnResult:
        """A new object: trust the classifier (cStatus 2) or make the first move (``action`` or the policy's)."""
        if state.c_status == 2:
            trusted = trust(state)
            return TurnResult((), "", trusted, (Event("trusted", state.label, state.confidence),
                                                Event("finished", state.label)))
        return self.respond(state, action)

    def hear(self, state: InformationState, tutor_input: TutorInput,
             spoken: Sequence[Act] | None = None) -> TurnResult:
        """The tutor spoke: the updated state and its events, without the learner's answer.

        ``spoken`` is what the tutor meant, when a simulator knows it (the cost is the
        tutor's effort, charged on what was said, not on what the NLU made of it).
        A tutor who goes on about an object the learner considered done (a correction
        after it trusted itself, a question) reopens the dialogue; a plain "good job",
        hello or goodbye does not.
        """
        understood, confidence = self.understand(tutor_input, state.learner_acts)
        before = state
        settled = state.finished and not _reopens(state, understood)
        if state.finished and not settled:
            state = replace(state, finished=False, trusted=False)
        state = observe_tutor(state, understood, self.config.costs, spoken)
        if settled and not before.trusted:
            state = replace(state, taught=before.taught)  # what does not reopen the dialogue changes no label
        events = (Event("cost", value=state.cost - before.cost),) if state.cost > before.cost else ()
        return TurnResult((), "", state, events, understood, confidence)

    def turn(self, state: InformationState, tutor_input: TutorInput,
             spoken: Sequence[Act] | None = None) -> TurnResult:
        """The tutor spoke: update the state, choose and realise the learner's answer."""
        return self.reply(self.hear(state, tutor_input, spoken))

    def reply(self, heard: TurnResult) -> TurnResult:
        """The learner's answer to a tutor turn already heard (:meth:`hear`): none once the dialogue is over."""
        if heard.state.finished:
            # Nothing left to say: e.g. the tutor's "good job" after the learner's "okay, an apple".
            return heard
        return self.respond(heard.state, events=heard.events, understood=heard.understood,
                            confidence=heard.confidence)

    def respond(self, state: InformationState, action: str | None = None, *, events: Sequence[Event] = (),
                understood: tuple[Act, ...] = (), confidence: float | None = None) -> TurnResult:
        """The learner's turn in ``state``: ``action`` (one of the dialogue MDP's), or the policy's choice."""
        if action is None:
            if self.policy is None:
                raise ValueError("this dialogue manager has no policy: give the learner's action")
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
        return TurnResult(acts, self.say(state, acts), after, tuple(out), understood, confidence, action)


#: What a tutor may say about a finished object without reopening its dialogue.
_CLOSING_ACTS = frozenset({"ack", "greet", "bye"})


def _reopens(state: InformationState, understood: Sequence[Act]) -> bool:
    """Does the tutor's turn go on about a finished object?

    Praise, greetings and the settled label said again ("yes, a lime") do not; a
    rejection, a question, another label or a request to repeat do. Once the learner
    itself acknowledged the label ("okay, a lime. got it."), another label reopens only
    with a "no" ("no, it's a lemon"): a word misheard in a "good job" must not unsettle
    it (issue 18; under simulated ASR noise that was most of the learner's turns after
    its closing acknowledgement, and of its wrong labels).
    """
    final = state.final_label
    acknowledged = not state.trusted and not any(a.name == "reject" for a in understood)
    for act in understood:
        value = act.get(state.attribute)
        if act.name in _CLOSING_ACTS and (act.name != "ack" or value is None or value == final):
            continue
        if act.name == "inform" and ((value == final and len(act.slots) == 1) or acknowledged):
            continue
        if act.name == "ack" and acknowledged:
            continue
        return True
    return False


def load_manager(config: Config = DEFAULT_CONFIG, policy_path: str | Path | None = None,
                 with_language: bool = True, rules_only: bool = False) -> DialogueManager:
    """The shipped learner: the trained dialogue policy, NLU, NLG.

    ``policy_path`` defaults to ``policies/dialogue.json``; ``rules_only`` uses the
    hand-written policy instead. The hand-written rules are the table's fallback: a
    version 2 table with an ``acting`` section (the shipped one) decides alone on its own and
    coarser rows, and the rules decide only in a state where training saw nothing at all;
    a table without one (version 1, SARSA) leaves to the rules the states trained fewer than
    ``dialogue.min_visits`` times and the near-ties of ``dialogue.min_advantage``.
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
        nlu = load_nlu(config.paths.resolve("grammars"), min_confidence=config.asr.min_confidence)
        corpus = load_corpus(config.paths.resolve("corpora"), nlu.attributes)
        nlg = load_nlg(config.paths.resolve("templates"), corpus, speaker="learner", nlu=nlu)
    return DialogueManager(policy, config, nlu, nlg)
