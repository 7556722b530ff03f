"""The dialogue-control MDP (paper section 3.3.2): its state key, actions, penalties.

State: ``cStatus | preDAts | preContext | taught``, e.g. ``1|reject(); inform(obj)|C|taught``.
preDAts are the tutor's acts of the previous turn with their values removed (the
policy must not depend on which class it is), ``none`` before the tutor has spoken
and ``silent`` after a turn in which the tutor said nothing understandable.
``taught`` (``taught`` or ``-``) says whether the tutor has given or confirmed the
label in this dialogue: the paper's three features leave it to preDAts, which
forgets it as soon as a tutor turn is misheard (issue 18: under simulated ASR noise
the hand-written rules, which read it, beat a table that could not).

Actions: the paper's five, WH-question, POLAR-question, DoNotKnow,
ACKNOWLEDGEMENT and LISTENING, plus INFORM: answering a tutor's "what is
this?" with the predicted label, or with the taught one once the tutor has
given it (DESIGN.md lists ``inform`` among the learner's acts). POLAR and
INFORM need a label, so they are masked out while the classifier's memory is
empty and nothing was taught.

The learner stays coherent by mask (issue 18): it never says the same
acknowledgement twice in a row ("okay, got it." "okay, got it."), never
listens a third time in a row, answers a question it heard (no bare "okay" to "what is
this?", no silence and no question back to any question) and does not offer again the guess the
tutor has just rejected (``policies/coherence.yaml``, data: :func:`load_coherence`). (It says nothing after its own closing
acknowledgement: that ends the dialogue, :func:`dialogue.state.observe_learner`.)

Penalties (the *Penal* of R_glob = 10 - Cost - Penal), sizes in
:class:`dialogue.config.DialogueConfig`:

* unanswered: the tutor asked and the learner listened or asked back (or just
  said "okay" to a WH-question);
* incoherent: acknowledging when nothing was taught, saying "I don't know" or
  informing when nobody asked, or asking or not knowing once the label was
  taught. Answering a question with the taught label is fine, and so is checking
  it ("a lime, right?", POLAR with the taught label): after a misheard turn that is
  what a careful learner does, and after a clear one the tutor's "yes" is its cost;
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
'0|ask()|U|-'
>>> [a for a, ok in zip(ACTIONS, action_mask(start_object("x", Perception(None, 0.0), 1.0))) if ok]
['wh', 'dont_know', 'ack', 'listen']
"""

from __future__ import annotations

from functools import lru_cache
from itertools import groupby
from operator import itemgetter
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import Field, field_validator

from dialogue.acts import Act
from dialogue.config import DialogueConfig
from dialogue.corpus import act_signature
from dialogue.state import InformationState
from robotio.yamlfile import StrictModel, load_yaml_model

__all__ = [
    "ACTIONS", "BACKOFF_LEVELS", "KNOWN_BACKOFFS", "MDP_NAME", "STATE_FEATURES", "CoherenceFile", "LearnedDialoguePolicy",
    "action_mask", "backoff_choice", "coherence_path", "load_coherence",
    "backoff_keys", "dialogue_state_keys",
    "load_dialogue_policy",
    "penalty", "question_kind", "realise_action", "state_key",
]

MDP_NAME = "dialogue-control"
STATE_FEATURES = ("cStatus", "preDAts", "preContext", "taught")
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
    return [f"{status}|{name}|{context}|{taught}" for status in (0, 1, 2) for name in names
            for context in ("U", "C") for taught in ("-", "taught")]


def state_key(state: InformationState) -> str:
    """The MDP state of ``state``: ``cStatus|preDAts|preContext|taught``."""
    taught = "-" if state.taught is None else "taught"
    return f"{state.c_status}|{tutor_signature(state.tutor_acts)}|{state.pre_context}|{taught}"


#: The rows a backed-off table has for a state, finest first (:func:`backoff_keys`); a table names
#: the levels it was trained with (its ``acting`` section), one of :data:`KNOWN_BACKOFFS`.
BACKOFF_LEVELS = ("state", "acts", "each act", "question", "bare")
#: The level lists a table may have been written with: today's, and issue 18's second pass
#: (without ``question``), so that such a table still loads and acts exactly as it did.
KNOWN_BACKOFFS = (BACKOFF_LEVELS, ("state", "acts", "each act", "bare"))


def question_kind(acts) -> str:
    """What the tutor's turn asks of the learner: ``polar`` (a yes/no question in it), ``wh`` (a
    WH-question and no polar one: "okay" does not answer it) or ``none``."""
    names = {a.name for a in acts or ()}
    return "polar" if "polar" in names else "wh" if "ask" in names else "none"


def backoff_keys(state: InformationState, levels: tuple[str, ...] = BACKOFF_LEVELS) -> tuple[tuple[str, str], ...]:
    """``(level, key)`` pairs: the state's key, then coarser keys for a state too rare to have its own evidence.

    Under ASR noise the learner hears act combinations no tutor said ("inform(obj); reject(obj);
    inform(obj)"), each too rare for its own row. The first coarsening (``acts``) keeps the
    names of the tutor's acts as a set (``1|inform+reject|C|taught``), as the hand-written rules
    read them; the second (``each act``) is one row per act name, each pooling every turn that
    holds it (``1|has:inform|C|taught``, ``1|has:reject|C|taught``); the third (``question``)
    keeps only what the turn asks of the learner (:func:`question_kind`: ``1|q:wh|C|taught``),
    which is what every rare turn holding a question has in common (measured, issue 18: after
    being taught, "what shape is it? it's a lime" misheard fell to the bare row and was
    acknowledged instead of answered); the last (``bare``) keeps nothing of the tutor's turn
    (``1|*|C|taught``). A turn with nothing to coarsen (``none``, ``silent``) has no act or
    question level, and one act without slots no ``acts`` level. ``levels`` picks the levels
    (a table trained without ``question`` reads its rows without it).
    """
    full = state_key(state)
    status, signature, context, taught = full.split("|")
    keys = [("state", full)]
    if state.tutor_acts:
        names = sorted({a.name for a in state.tutor_acts})
        joined = "+".join(names)
        if f"{joined}()" != signature:
            keys.append(("acts", f"{status}|{joined}|{context}|{taught}"))
        # one row per act name heard, pooling every turn that holds it: a rare combination is
        # judged by each of its acts (backoff_choice takes the worst of them per action)
        keys.extend(("each act", f"{status}|has:{name}|{context}|{taught}") for name in names)
        keys.append(("question", f"{status}|q:{question_kind(state.tutor_acts)}|{context}|{taught}"))
    keys.append(("bare", f"{status}|*|{context}|{taught}"))
    return tuple((level, key) for level, key in keys if level in levels)


#: The most listens in a row (the learner lets the tutor speak, but not forever).
MAX_LISTENS = 2


class CoherenceFile(StrictModel):
    """``policies/coherence.yaml``: the learner's coherence rules stated as data."""

    version: Literal[1]
    not_an_answer: dict[Literal["wh", "polar"], tuple[str, ...]] = Field(
        default_factory=dict, description="question kind (question_kind) -> actions that do not answer it")
    repeat_rejected_guess: bool = Field(
        True, description="may the learner offer again (polar, inform) the label the tutor's last turn rejected?")

    @field_validator("not_an_answer")
    @classmethod
    def _known_actions(cls, value: dict[str, tuple[str, ...]]) -> dict[str, tuple[str, ...]]:
        for kind, names in value.items():
            unknown = sorted(set(names) - set(ACTIONS))
            if unknown:
                raise ValueError(f"{kind}: unknown dialogue actions {unknown}; actions: {', '.join(ACTIONS)}")
            if {"dont_know", "inform"} <= set(names) or {"dont_know", "polar"} <= set(names):
                raise ValueError(f"{kind}: the learner must keep a way to answer (dont_know, or a label)")
        return value


def coherence_path() -> Path:
    """The learner's coherence rules of the default configuration's ``policies`` folder."""
    from dialogue.config import Config

    return Config().paths.resolve("policies") / "coherence.yaml"


@lru_cache(maxsize=4)
def load_coherence(path: str | Path | None = None) -> CoherenceFile:
    """Read (once) the learner's coherence rules (errors name the file, the line and the key)."""
    return load_yaml_model(Path(path) if path is not None else coherence_path(), CoherenceFile, empty_ok=False)


def action_mask(state: InformationState) -> np.ndarray:
    """Which actions are possible and coherent now.

    A guess or an answer needs a label (predicted or taught); an acknowledgement is not said
    twice in a row in the same words; a third listen in a row is not an option; and what does
    not answer the tutor's question (``policies/coherence.yaml``: "okay" to "what is this?",
    silence or a question back to any question) is not said to it, nor (by the same file) a
    guess the tutor's last turn rejected.
    """
    no_label = state.label is None and state.taught is None
    rules = load_coherence()
    asked = question_kind(state.tutor_acts)
    unanswering = rules.not_an_answer.get(asked, ())
    if not rules.repeat_rejected_guess and asked == "none" and _rejected_guess_again(state):
        unanswering = (*unanswering, *_NEEDS_LABEL)
    learner_turns = [t.acts for t in state.history if t.speaker == "L"]
    listened_out = len(learner_turns) >= MAX_LISTENS and all(
        acts == (Act("listen"),) for acts in learner_turns[-MAX_LISTENS:])
    same_ack = bool(learner_turns) and learner_turns[-1] == realise_action(state, "ack")
    return np.array([not ((a in _NEEDS_LABEL and no_label) or (a == "listen" and listened_out)
                          or (a == "ack" and same_ack) or a in unanswering) for a in ACTIONS], dtype=bool)


def _rejected_guess_again(state: InformationState) -> bool:
    """Would a guess now (polar, inform: the prediction, nothing being taught) offer the label the
    tutor's last turn rejected ("no", or "it's not a lemon" about the learner's own guess)? (Masked
    only where that turn asks nothing: a question is answered, :data:`CoherenceFile.not_an_answer`.)"""
    if state.taught is not None or state.label is None:
        return False
    offered = {a.get(state.attribute) for a in state.learner_acts if a.name in ("polar", "inform", "ack")}
    return any(a.name == "reject" and a.get(state.attribute) in (None, state.label) for a in state.tutor_acts or ()) \
        and state.label in offered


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
        # Once taught, the learner says what it was told ("what is this?" "a lime"), not what it saw.
        label = state.taught if state.taught is not None else state.label
        if label is None:
            raise ValueError(f"{action} needs a label, and the classifier has none and nothing was taught")
        return (Act.of(action, **{attr: label}),)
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
        # asking or not knowing what was just taught; informing it is fine as an answer, and
        # POLAR checks it ("a lime, right?")
        if action in ("wh", "dont_know") or (action == "inform" and not asked):
            total += config.penalty_incoherent
    elif action == "ack" and "polar" not in names:
        total += config.penalty_incoherent
    elif action == "dont_know" and not asked:
        total += config.penalty_incoherent  # "I don't know" answers a question; unasked it asks nothing
    elif action == "inform" and not asked:
        total += config.penalty_incoherent  # the learner informs only to answer (DESIGN.md)
    if state.taught is None and state.c_status == 0 and (
            action in _NEEDS_LABEL or (action == "ack" and _polar_value(state))):
        total += config.penalty_wild_guess  # also "yes" to "is this a lime?" when it cannot tell
    return total


def _polar_value(state: InformationState) -> str | None:
    """The value the tutor's last turn asked about with a polar question, if any."""
    for act in state.tutor_acts or ():
        if act.name == "polar" and act.get(state.attribute):
            return act.get(state.attribute)
    return None


def backoff_choice(table, levels, mask: np.ndarray, min_samples: int) -> tuple[int, str]:
    """``(action, level)``: greedy on the finest of ``levels`` (``(level, key)`` pairs, finest first,
    :func:`backoff_keys`) whose row has evidence.

    A row decides once training has tried every possible action there at least ``min_samples``
    times (the ``each act`` rows together, an action valued at its worst among them); until then
    a coarser row decides (the bare row, which pools every sample of its
    cStatus, context and taught, decides whatever it has). Among the possible actions only
    those tried in the deciding row compete. ``level`` is ``untrained`` where no row tried any
    (the first possible action is taken).

    A table's decisions are remembered until it changes (:attr:`QTable.decisions`): acting
    meets the same few hundred states over and over, and each decision reads up to a dozen rows.
    """
    memo = getattr(table, "decisions", None)
    if memo is None:
        return _backoff_choice(table, levels, mask, min_samples)
    key = (tuple(levels), mask.tobytes(), min_samples)
    decided = memo.get(key)
    if decided is None:
        if len(memo) >= MAX_REMEMBERED:
            memo.clear()
        decided = memo[key] = _backoff_choice(table, levels, mask, min_samples)
    return decided


#: decisions a table remembers (:func:`backoff_choice`) before it forgets them all
MAX_REMEMBERED = 65536


def _backoff_choice(table, levels, mask: np.ndarray, min_samples: int) -> tuple[int, str]:
    groups = [(level, [key for _, key in pairs]) for level, pairs in groupby(levels, key=itemgetter(0))]
    for i, (level, keys) in enumerate(groups):
        counts = np.array([table.visit_counts(key) for key in keys])
        tried = mask & np.all(counts > 0, axis=0)
        if tried.any() and (i == len(groups) - 1 or np.all(counts[:, mask] >= min_samples)):
            if len(keys) == 1:
                return table.greedy(keys[0], tried), level
            worst = np.min([table.row(key) for key in keys], axis=0)  # an action is as good as its worst row
            return int(np.argmax(np.where(tried, worst, -np.inf))), level
    return int(np.flatnonzero(mask)[0]), "untrained"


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

    With ``backoff`` (a table with coarser rows, :func:`backoff_keys`, as Monte-Carlo
    training writes it), a state is decided by its finest row in which training tried every
    possible action at least ``backoff`` times (:func:`backoff_choice`); its coarsest rows pool
    every sample, so the fallback (if any) decides only where training saw nothing at all, and
    ``min_visits`` and ``min_advantage`` do not apply: such a table is the policy on its own.
    """

    name = "learned"

    def __init__(self, table, fallback=None, min_visits: int = 10, min_advantage: float = 0.5,
                 backoff: int | None = None, levels: tuple[str, ...] | None = None):
        if tuple(table.actions) != ACTIONS:
            raise ValueError(f"a dialogue Q-table must have the actions {list(ACTIONS)}, got {list(table.actions)}")
        if backoff is not None and backoff < 1:
            raise ValueError(f"backoff (the samples a row needs per action) must be at least 1, got {backoff}")
        self.table = table
        self.fallback = fallback
        self.min_visits = min_visits
        self.min_advantage = min_advantage
        self.backoff = backoff
        if backoff is not None and levels is not None and tuple(levels) not in KNOWN_BACKOFFS:
            raise ValueError(f"backoff levels must be one of {[list(k) for k in KNOWN_BACKOFFS]}, got {list(levels)}")
        #: the backoff levels its rows were trained with (None: no backoff)
        self.levels = None if backoff is None else tuple(levels or BACKOFF_LEVELS)

    def choose(self, state: InformationState) -> str:
        return self.decide(state)[0]

    def decide(self, state: InformationState) -> tuple[str, str]:
        """``(action, who decided)``: ``learned`` (the Q-table), ``rules`` (the fallback) or
        ``untrained`` (no fallback, and training never tried a legal action here)."""
        key = state_key(state)
        mask = action_mask(state)
        if self.backoff is not None:
            action, level = backoff_choice(self.table, backoff_keys(state, self.levels), mask, self.backoff)
            if level != "untrained":
                return ACTIONS[action], "learned"
            return (self.fallback.choose(state), "rules") if self.fallback is not None else (ACTIONS[action], level)
        tried = mask & (self.table.visit_counts(key) > 0)
        if self.fallback is None:
            return ACTIONS[self.table.greedy(key, tried if tried.any() else mask)], \
                "learned" if tried.any() else "untrained"
        if self.table.visits(key) < self.min_visits or not tried.any():
            return self.fallback.choose(state), "rules"
        best = self.table.greedy(key, tried)
        ruled = ACTIONS.index(self.fallback.choose(state))
        if tried[ruled] and self.table.value(key, best) - self.table.value(key, ruled) < self.min_advantage:
            return ACTIONS[ruled], "rules" if ruled != best else "learned"
        return ACTIONS[best], "learned"


def load_dialogue_policy(path, fallback=None, min_visits: int = 10,
                         min_advantage: float = 0.5) -> LearnedDialoguePolicy:
    """Load a trained dialogue Q-table file (see ``policies/README.md``).

    A version 2 file's ``acting`` section says how its rows are read: ``{"backoff":
    ["state", "acts", "each act", "question", "bare"], "min_samples": k}`` (:func:`backoff_choice`;
    the levels are one of :data:`KNOWN_BACKOFFS`).
    """
    from dialogue.policies.sarsa import load_q_table
    from robotio.atomic import FormatError

    table, meta = load_q_table(path, MDP_NAME)
    features = list(meta.get("state_features") or ())
    if features != list(STATE_FEATURES):
        raise FormatError(f"{path}: a dialogue Q-table trained on the state {features}, but this code's dialogue "
                          f"state is {list(STATE_FEATURES)}; retrain it (python -m dialogue train-dialogue)")
    backoff = levels = None
    acting = meta.get("acting")
    if acting is not None:
        samples = acting.get("min_samples")
        levels = acting.get("backoff")
        if (not isinstance(levels, list) or tuple(levels) not in KNOWN_BACKOFFS or not isinstance(samples, int)
                or samples < 1):
            raise FormatError(f"{path}: 'acting' must be {{\"backoff\": one of "
                              f"{' or '.join(str(list(k)) for k in KNOWN_BACKOFFS)}, \"min_samples\": "
                              f"a whole number >= 1}}, got {acting!r}")
        backoff, levels = samples, tuple(levels)
    return LearnedDialoguePolicy(table, fallback, min_visits, min_advantage, backoff, levels)
