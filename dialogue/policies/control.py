"""The dialogue-control MDP (paper section 3.3.2): its state key, actions, penalties.

State: ``cStatus | preDAts | preContext``, e.g. ``1|reject(); inform(obj)|C``. preDAts
are the tutor's acts of the previous turn with their values removed (the policy
must not depend on which class it is), ``none`` before the tutor has spoken and
``silent`` after a turn in which the tutor said nothing understandable.

Actions: the paper's five, WH-question, POLAR-question, DoNotKnow,
ACKNOWLEDGEMENT and LISTENING, plus INFORM: answering a tutor's "what is
this?" with the predicted label (DESIGN.md lists ``inform`` among the learner's
acts). POLAR and INFORM need a prediction, so they are masked out while the
classifier's memory is empty.

Penalties (the *Penal* of R_glob = 10 - Cost - Penal), sizes in
:class:`dialogue.config.DialogueConfig`:

* unanswered: the tutor asked and the learner listened or asked back (or just
  said "okay" to a WH-question);
* incoherent: acknowledging when nothing was taught, saying "I don't know" or
  informing when nobody asked, or asking / guessing / informing again once the
  label was taught;
* wild guess: offering a label (polar, inform, or "yes" to the tutor's "is this
  an X?") with cStatus 0, i.e. confidence under 0.5. The paper's learner asks a WH-question then and guesses only
  otherwise (section 3.3.2); as in Yu et al. (2016), who price corrections high
  to penalise confident errors, a guess the learner itself does not believe
  spends the tutor's trust. Without it, with correction priced as an inform,
  a guess right one time in ten already costs less than asking.

>>> from dialogue.acts import parse_acts
>>> from dialogue.config import CostConfig
>>> from dialogue.perception import Perception
>>> from dialogue.state import observe_tutor, start_object
>>> s = start_object("x", Perception("apple", 0.3), threshold=1.0)
>>> state_key(observe_tutor(s, parse_acts("ask(attr=obj)"), CostConfig()))
'0|ask()|U'
>>> [a for a, ok in zip(ACTIONS, action_mask(start_object("x", Perception(None, 0.0), 1.0))) if ok]
['wh', 'dont_know', 'ack', 'listen']
"""

from __future__ import annotations

import numpy as np

from dialogue.acts import Act
from dialogue.config import DialogueConfig
from dialogue.corpus import act_signature
from dialogue.state import InformationState

__all__ = [
    "ACTIONS", "MDP_NAME", "STATE_FEATURES", "LearnedDialoguePolicy", "action_mask", "dialogue_state_keys",
    "load_dialogue_policy",
    "penalty", "realise_action", "state_key",
]

MDP_NAME = "dialogue-control"
STATE_FEATURES = ("cStatus", "preDAts", "preContext")
ACTIONS: tuple[str, ...] = ("wh", "polar", "dont_know", "ack", "listen", "inform")
_NEEDS_LABEL = frozenset({"polar", "inform"})


def tutor_signature(acts: tuple[Act, ...] | None) -> str:
    """preDAts: the tutor's previous acts without values (:func:`dialogue.corpus.act_signature`)."""
    if acts is None:
        return "none"
    if not acts:
        return "silent"
    # "what is it?" may come as ask() or ask(attr=obj): the object is the default topic.
    return act_signature(Act(a.name) if a.slots == (("attr", "obj"),) else a for a in acts)


def dialogue_state_keys(signatures) -> list[str]:
    """Every state key over ``signatures`` (tutor turns without values), plus ``none``, ``silent``, ``other``.

    ``other`` stands for tutor turns outside ``signatures`` (a Gymnasium observation
    space is finite; the key itself, with the real signature, is what a Q-table sees).
    """
    names = ["none", "silent", *sorted(set(signatures) - {"none", "silent", "other"}), "other"]
    return [f"{status}|{name}|{context}" for status in (0, 1, 2) for name in names for context in ("U", "C")]


def state_key(state: InformationState) -> str:
    """The MDP state of ``state``: ``cStatus|preDAts|preContext``."""
    return f"{state.c_status}|{tutor_signature(state.tutor_acts)}|{state.pre_context}"


def action_mask(state: InformationState) -> np.ndarray:
    """Which actions are possible: a guess or an answer needs a predicted label."""
    return np.array([not (a in _NEEDS_LABEL and state.label is None) for a in ACTIONS], dtype=bool)


def realise_action(state: InformationState, action: str) -> tuple[Act, ...]:
    """The learner's acts for ``action`` in ``state``."""
    attr = state.attribute
    if action == "wh":
        # "what is this?" is a bare ask() in the corpus; other attributes are named.
        return (Act.of("ask"),) if attr == "obj" else (Act.of("ask", attr=attr),)
    if action == "dont_know":
        return (Act.of("dont_know"),)
    if action == "listen":
        return (Act.of("listen"),)
    if action == "ack":
        # Echo the taught label ("okay, an apple"). Said to "is this a lime?", "yes" agrees
        # with the tutor's value, so the learner commits to it; otherwise a bare "okay".
        if state.taught:
            return (Act.of("ack", **{attr: state.taught}),)
        quizzed = _polar_value(state)
        return (Act.of("ack", **{attr: quizzed}),) if quizzed else (Act.of("ack"),)
    if action in _NEEDS_LABEL:
        if state.label is None:
            raise ValueError(f"{action} needs a predicted label, and the classifier has none")
        return (Act.of(action, **{attr: state.label}),)
    raise ValueError(f"unknown dialogue action {action!r}; actions: {', '.join(ACTIONS)}")


def penalty(state: InformationState, action: str, config: DialogueConfig) -> float:
    """Penal for taking ``action`` in ``state`` (before the learner's turn)."""
    names = {a.name for a in state.tutor_acts or ()}
    asked = "ask" in names or "polar" in names
    total = 0.0
    if asked:
        wh_only = "ask" in names and "polar" not in names
        if action in ("listen", "wh") or (action == "ack" and wh_only):
            total += config.penalty_unanswered
    if state.taught is not None:
        if action in ("wh", "polar", "inform", "dont_know"):
            total += config.penalty_incoherent
    elif action == "ack" and "polar" not in names:
        total += config.penalty_incoherent
    elif action == "dont_know" and not asked:
        total += config.penalty_incoherent  # "I don't know" answers a question; unasked it asks nothing
    elif action == "inform" and not asked:
        total += config.penalty_incoherent  # the learner informs only to answer (DESIGN.md)
    if state.c_status == 0 and (action in _NEEDS_LABEL or (action == "ack" and _polar_value(state))):
        total += config.penalty_wild_guess  # also "yes" to "is this a lime?" when it cannot tell
    return total


def _polar_value(state: InformationState) -> str | None:
    """The value the tutor's last turn asked about with a polar question, if any."""
    for act in state.tutor_acts or ():
        if act.name == "polar" and act.get(state.attribute):
            return act.get(state.attribute)
    return None


class LearnedDialoguePolicy:
    """Act greedily on a SARSA Q-table, among the actions training tried in that state.

    A state visited fewer than ``min_visits`` times in training (or never) is
    decided by ``fallback``, the hand-written policy: a handful of samples is
    not evidence, and an untried action's initial value is not a judgement. Where
    both decide, the learned action wins only if its value beats the value of the
    fallback's action by at least ``min_advantage``: between near-equal actions the
    Q-table's choice is noise (measured: a retrained table preferred listening to
    asking "what is this?" at confidence below 0.5 by 3.36 to 2.92, both leading
    the tutor to name the object at the same cost).
    """

    name = "learned"

    def __init__(self, table, fallback=None, min_visits: int = 10, min_advantage: float = 0.5):
        if tuple(table.actions) != ACTIONS:
            raise ValueError(f"a dialogue Q-table must have the actions {list(ACTIONS)}, got {list(table.actions)}")
        self.table = table
        self.fallback = fallback
        self.min_visits = min_visits
        self.min_advantage = min_advantage

    def choose(self, state: InformationState) -> str:
        key = state_key(state)
        mask = action_mask(state)
        tried = mask & (self.table.visit_counts(key) > 0)
        if self.fallback is None:
            return ACTIONS[self.table.greedy(key, tried if tried.any() else mask)]
        if self.table.visits(key) < self.min_visits or not tried.any():
            return self.fallback.choose(state)
        best = self.table.greedy(key, tried)
        ruled = ACTIONS.index(self.fallback.choose(state))
        if tried[ruled] and self.table.value(key, best) - self.table.value(key, ruled) < self.min_advantage:
            return ACTIONS[ruled]
        return ACTIONS[best]


def load_dialogue_policy(path, fallback=None, min_visits: int = 10,
                         min_advantage: float = 0.5) -> LearnedDialoguePolicy:
    """Load a trained dialogue Q-table file (see ``policies/README.md``)."""
    from dialogue.policies.sarsa import load_q_table

    table, _ = load_q_table(path, MDP_NAME)
    return LearnedDialoguePolicy(table, fallback, min_visits, min_advantage)
