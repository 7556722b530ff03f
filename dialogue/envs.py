"""The paper's two MDPs as environments, and the simulated object session they share.

Both follow the Gymnasium API (``reset(*, seed, options) -> (obs, info)``,
``step(action) -> (obs, reward, terminated, truncated, info)``) with string
observations, the state keys their Q-tables are indexed by.

:class:`DialogueEnv` (dialogue control, section 3.3.2)
    *Episode*: one dialogue about one object. *Observation*:
    ``cStatus|preDAts|preContext`` (:func:`dialogue.policies.control.state_key`).
    *Actions*: :data:`dialogue.policies.control.ACTIONS`; :meth:`DialogueEnv.action_mask`
    says which are possible. *Step*: the learner acts, the simulated tutor answers.
    *Reward*: minus the tutor's turn cost minus the learner's penalty each step,
    plus ``success_reward`` (10) when the dialogue ends with the label taught and
    acknowledged, so an episode's return is R_glob = 10 - Cost - Penal (eq. 6).
    *Terminated*: label settled. *Truncated*: ``max_turns`` learner turns without it
    (no 10 is earned).

:class:`ThresholdEnv` (adaptive threshold, section 3.3.1)
    *Episode*: one pass over the objects (each met ``repeats`` times, reshuffled),
    from an empty classifier. *Observation*: ``curThreshold|levelRel``, e.g.
    ``0.96|1``. *Actions*: ``lower`` / ``keep`` / ``raise`` by ``step`` within
    [minimum, maximum]. *Step*: one bin of ``bin_size`` objects, each an object
    session (:func:`play_object`). *Reward*: the bin's local accuracy rescaled to
    [-1, 1] (positive rewards, negative penalises), scaled by
    ``1 - cost_weight x cost share`` (the bin's tutoring cost over one inform per
    object, at most 1): :func:`threshold_reward`.

An object session (:func:`play_object`): classify the object's test views ->
the threshold decides trust (cStatus 2: the label is inferred, no dialogue) ->
otherwise a dialogue -> the classifier learns the learn views only if the tutor
gave or confirmed the label. The initial prediction is what local accuracy counts.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from dialogue.config import Config, ThresholdConfig
from dialogue.perception import Perceiver, Perception
from dialogue.policies.control import ACTIONS, action_mask, penalty, realise_action, state_key
from dialogue.state import InformationState, observe_learner, observe_tutor, start_object, trust

__all__ = [
    "THRESHOLD_ACTIONS",
    "BinRecord",
    "DialogueEnv",
    "ObjectOutcome",
    "ThresholdEnv",
    "WorldObject",
    "level_rel",
    "move_threshold",
    "play_object",
    "run_dialogue",
    "run_threshold_episode",
    "threshold_key",
    "threshold_reward",
]

#: The paper's settings; frozen, so one shared instance serves as every default.
DEFAULT_CONFIG = Config()


# ----------------------------------------------------------------------------- dialogue control


class DialogueEnv:
    """One dialogue per episode between the learner and a simulated tutor.

    ``tutor`` is anything with ``respond(history, truth, rng) -> (meant, text, heard)``
    (:class:`dialogue.simulator.TutorSimulator`). ``reset`` needs
    ``options={"state": InformationState, "truth": {"obj": ...}}`` (a started,
    untrusted object) unless ``objects`` is given: a callable ``rng -> (state, truth)``
    that draws one.
    """

    actions = ACTIONS

    def __init__(self, tutor, config: Config = DEFAULT_CONFIG,
                 objects: Callable[[np.random.Generator], tuple[InformationState, Mapping[str, str]]] | None = None,
                 seed: int | None = None):
        self.tutor = tutor
        self.config = config
        self.objects = objects
        self.np_random = np.random.default_rng(seed)
        self.state: InformationState | None = None
        self.truth: Mapping[str, str] = {}
        self.turns = 0
        self.transcript: list[tuple[str, tuple, str]] = []

    def reset(self, *, seed: int | None = None, options: Mapping[str, Any] | None = None) -> tuple[str, dict]:
        if seed is not None:
            self.np_random = np.random.default_rng(seed)
        options = dict(options or {})
        if "state" in options:
            state, truth = options["state"], options["truth"]
        elif self.objects is not None:
            state, truth = self.objects(self.np_random)
        else:
            raise ValueError("DialogueEnv.reset needs options={'state': ..., 'truth': ...} or an objects source")
        if state.c_status == 2 or state.finished:
            raise ValueError("a trusted (or finished) object has no dialogue; trust it instead")
        self.state, self.truth = state, dict(truth)
        self.turns = 0
        self.transcript = []
        return state_key(state), {"state": state, "action_mask": action_mask(state)}

    def action_mask(self) -> np.ndarray:
        return action_mask(self._current())

    def _current(self) -> InformationState:
        if self.state is None:
            raise RuntimeError("call reset() before step()")
        return self.state

    def step(self, action: int | str) -> tuple[str, float, bool, bool, dict]:
        state = self._current()
        if state.finished:
            raise RuntimeError("the dialogue is over; call reset()")
        name = ACTIONS[action] if isinstance(action, (int, np.integer)) else action
        if name not in ACTIONS:
            raise ValueError(f"unknown dialogue action {name!r}; actions: {', '.join(ACTIONS)}")
        if not action_mask(state)[ACTIONS.index(name)]:
            raise ValueError(f"action {name!r} is not possible now (the classifier has no label to offer)")
        cfg = self.config.dialogue
        pen = penalty(state, name, cfg)
        learner_acts = realise_action(state, name)
        state = observe_learner(state, learner_acts, pen)
        self.turns += 1
        self.transcript.append(("L", learner_acts, ""))
        cost_before = state.cost
        meant, text, heard = self.tutor.respond(state.history, self.truth, self.np_random)
        state = observe_tutor(state, heard, self.config.costs, spoken=meant)
        self.transcript.append(("T", meant, text))
        turn_cost = state.cost - cost_before
        reward = -pen - turn_cost
        terminated = state.finished
        if terminated:
            reward += cfg.success_reward
        truncated = not terminated and self.turns >= cfg.max_turns
        self.state = state
        info = {"state": state, "learner_acts": learner_acts, "tutor_acts": meant, "tutor_text": text,
                "heard": heard, "cost": turn_cost, "penalty": pen, "action_mask": action_mask(state)}
        return state_key(state), reward, terminated, truncated, info


def run_dialogue(env: DialogueEnv, options: Mapping[str, Any], choose: Callable[[InformationState], str] | None = None,
                 learner=None) -> InformationState:
    """Play one dialogue to its end: act with ``choose`` (a policy) or learn with ``learner`` (SARSA)."""
    if (choose is None) == (learner is None):
        raise ValueError("give exactly one of choose (a fixed policy) or learner (SARSA)")

    def pick(obs: str, info: Mapping[str, Any]) -> int:
        if learner is not None:
            return learner.select(obs, env.action_mask())
        return ACTIONS.index(choose(env.state))

    _play_episode(env, *env.reset(options=options), pick, learner)
    return env.state


def _play_episode(env, obs: str, info: Mapping[str, Any], pick: Callable[[str, Mapping[str, Any]], int],
                  learner) -> None:
    """The SARSA loop both MDPs share: act with ``pick``; update ``learner`` (if any) on every step."""
    action = pick(obs, info)
    while True:
        next_obs, reward, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            if learner is not None:
                learner.update(obs, action, reward, None, None)
            break
        next_action = pick(next_obs, info)
        if learner is not None:
            learner.update(obs, action, reward, next_obs, next_action)
        obs, action = next_obs, next_action
    if learner is not None:
        learner.end_episode()


# ----------------------------------------------------------------------------- object sessions


@dataclass(frozen=True)
class WorldObject:
    """One object instance of the world: its true label and the views the robot gets."""

    object_id: str
    label: str
    learn_views: Any  # what the classifier learns when the tutor gives the label
    test_views: Any  # what the classifier classifies when the object arrives


@dataclass(frozen=True)
class ObjectOutcome:
    """What happened to one object: the initial prediction, trust, cost, learning."""

    object_id: str
    truth: str
    predicted: str | None
    confidence: float
    threshold: float
    correct: bool  # the initial prediction was right (what local accuracy counts)
    trusted: bool
    cost: float
    penalty: float
    learned: str | None  # the label the classifier learned, None if it learned nothing
    turns: int
    state: InformationState = field(repr=False, compare=False)


def play_object(obj: WorldObject, perceiver: Perceiver, threshold: float, dialogue: DialogueEnv,
                choose: Callable[[InformationState], str] | None = None, learner=None,
                config: Config | None = None) -> ObjectOutcome:
    """One object session: perceive, trust or talk, learn if labelled (module docstring)."""
    config = config or dialogue.config
    attribute = config.dialogue.attributes[0]
    perception = Perception.of(perceiver.classify(obj.test_views))
    state = start_object(obj.object_id, perception, threshold, config.dialogue.unconfident_below, attribute)
    if state.c_status == 2:
        state = trust(state)
    else:
        state = run_dialogue(dialogue, {"state": state, "truth": {attribute: obj.label}}, choose, learner)
    learned = None if state.trusted else state.taught
    if learned is not None:
        perceiver.learn(obj.learn_views, learned)
    return ObjectOutcome(obj.object_id, obj.label, perception.label, perception.confidence, threshold,
                         perception.label == obj.label, state.trusted, state.cost, state.penalty, learned,
                         sum(t.speaker == "L" for t in state.history), state)


# ----------------------------------------------------------------------------- adaptive threshold

THRESHOLD_ACTIONS: tuple[str, ...] = ("lower", "keep", "raise")
THRESHOLD_FEATURES = ("curThreshold", "levelRel")
THRESHOLD_MDP = "adaptive-threshold"


def level_rel(accuracy: float) -> int:
    """Eq. (4): the sign of the local accuracy rescaled to [-1, 1].

    >>> level_rel(0.75), level_rel(0.5), level_rel(0.25)
    (1, 0, -1)
    """
    rescaled = 2.0 * accuracy - 1.0
    return 1 if rescaled > 1e-12 else (-1 if rescaled < -1e-12 else 0)


def threshold_key(threshold: float, level: int) -> str:
    """The threshold MDP's state: ``curThreshold|levelRel``."""
    return f"{threshold:.2f}|{level}"


def move_threshold(threshold: float, action: str, config: ThresholdConfig) -> float:
    """Apply ``lower`` / ``keep`` / ``raise``, staying within [minimum, maximum].

    >>> move_threshold(0.9, "lower", ThresholdConfig()), move_threshold(0.9, "raise", ThresholdConfig())
    (0.9, 0.92)
    """
    delta = {"lower": -config.step, "keep": 0.0, "raise": config.step}[action]
    return float(np.clip(round(threshold + delta, 6), config.minimum, config.maximum))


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
    outcomes: tuple[ObjectOutcome, ...] = field(repr=False, compare=False)

    def as_dict(self) -> dict[str, float | int]:
        return {"bin": self.index, "threshold": round(self.threshold, 4), "acc_loc": self.accuracy,
                "cost": self.cost, "cumulative_cost": self.cumulative_cost,
                "trusted": self.trusted, "learned": self.learned}


def threshold_reward(accuracy: float, cost: float, objects: int, config: Config) -> float:
    """R_loc of one bin: Acc_loc rescaled to [-1, 1], times ``1 - cost_weight x cost share``.

    The paper's printed reward is the rescaled accuracy alone, but the objects a
    threshold trusts are exactly the ones not learned, so with it lowering the
    threshold can only lose accuracy and SARSA learns never to lower (measured: the
    learned RLT stayed at 1.0 and was FT). The paper's MDP is multi-objective, its
    goal the trade-off between accuracy and tutoring cost, so the cost enters here,
    as a factor: the sign stays the sign of the rescaled accuracy (rewarded when
    above 0, penalised otherwise), reliable eyes earn more when the tutor was spared,
    and unreliable ones are penalised less when the learner asked.
    """
    share = min(1.0, cost / (objects * max(config.costs.inform, 1e-9)))
    return (2.0 * accuracy - 1.0) * (1.0 - config.threshold.cost_weight * share)


class ThresholdEnv:
    """One pass over the world per episode, one bin of object sessions per step.

    ``make_perceiver()`` gives a fresh, empty classifier at each reset. The
    dialogues are played in ``dialogue`` with ``choose`` (a fixed dialogue policy)
    or ``learner`` (a SARSA learner that keeps learning, as in joint training).
    ``reset(options={"threshold": t})`` starts at ``t`` instead of the configured
    initial threshold (the FT baseline starts, and stays, at ``fixed``).
    """

    actions = THRESHOLD_ACTIONS

    def __init__(self, objects: Sequence[WorldObject], make_perceiver: Callable[[], Perceiver],
                 dialogue: DialogueEnv, config: Config = DEFAULT_CONFIG, bin_size: int | None = None,
                 repeats: int | None = None, choose: Callable[[InformationState], str] | None = None,
                 learner=None, seed: int | None = None):
        if not objects:
            raise ValueError("the threshold MDP needs at least one object")
        self.objects = list(objects)
        self.make_perceiver = make_perceiver
        self.dialogue = dialogue
        self.config = config
        self.bin_size = bin_size or config.protocol.train_bin_size
        self.repeats = repeats or config.protocol.repeats
        self.choose, self.learner = choose, learner
        self.np_random = np.random.default_rng(seed)
        self.threshold = config.threshold.initial
        self.order: list[WorldObject] = []
        self.position = 0
        self.bins: list[BinRecord] = []
        self.perceiver: Perceiver | None = None

    @property
    def n_bins(self) -> int:
        return -(-len(self.objects) * self.repeats // self.bin_size)

    def reset(self, *, seed: int | None = None, options: Mapping[str, Any] | None = None) -> tuple[str, dict]:
        if seed is not None:
            self.np_random = np.random.default_rng(seed)
        options = dict(options or {})
        self.threshold = float(options.get("threshold", self.config.threshold.initial))
        # Every instance is met `repeats` times; each pass is shuffled anew (section 5).
        self.order = [self.objects[i] for _ in range(self.repeats)
                      for i in self.np_random.permutation(len(self.objects))]
        self.position = 0
        self.bins = []
        self.perceiver = self.make_perceiver()
        return threshold_key(self.threshold, 0), {"threshold": self.threshold, "bins": self.bins, "accuracies": []}


    def step(self, action: int | str) -> tuple[str, float, bool, bool, dict]:
        if self.perceiver is None:
            raise RuntimeError("call reset() before step()")
        if self.position >= len(self.order):
            raise RuntimeError("the episode is over; call reset()")
        name = THRESHOLD_ACTIONS[action] if isinstance(action, (int, np.integer)) else action
        if name not in THRESHOLD_ACTIONS:
            raise ValueError(f"unknown threshold action {name!r}; actions: {', '.join(THRESHOLD_ACTIONS)}")
        self.threshold = move_threshold(self.threshold, name, self.config.threshold)
        chunk = self.order[self.position:self.position + self.bin_size]
        self.position += len(chunk)
        outcomes = tuple(play_object(obj, self.perceiver, self.threshold, self.dialogue, self.choose,
                                     self.learner, self.config) for obj in chunk)
        accuracy = sum(o.correct for o in outcomes) / len(outcomes)
        cost = sum(o.cost for o in outcomes)
        previous = self.bins[-1].cumulative_cost if self.bins else 0.0
        record = BinRecord(len(self.bins), self.threshold, accuracy, cost, previous + cost,
                           sum(o.trusted for o in outcomes), sum(o.learned is not None for o in outcomes), outcomes)
        self.bins.append(record)
        reward = threshold_reward(accuracy, cost, len(outcomes), self.config)
        terminated = self.position >= len(self.order)
        info = {"threshold": self.threshold, "bin": record, "bins": self.bins,
                "accuracies": [b.accuracy for b in self.bins]}
        return threshold_key(self.threshold, level_rel(accuracy)), reward, terminated, False, info


def run_threshold_episode(env: ThresholdEnv, policy=None, learner=None, seed: int | None = None) -> list[BinRecord]:
    """Play one pass over the world: with a threshold ``policy`` (FT/RT/RLT) or a SARSA ``learner``.

    This is the experiment's episode runner: the returned bins carry Acc_loc,
    the threshold and the (cumulative) tutoring cost of every learning step.
    """
    if (policy is None) == (learner is None):
        raise ValueError("give exactly one of policy (FT/RT/RLT) or learner (SARSA)")
    start = policy.start(env.config.threshold) if policy is not None else env.config.threshold.initial
    obs, info = env.reset(seed=seed, options={"threshold": start})

    def pick(obs: str, info: Mapping[str, Any]) -> int:
        if learner is not None:
            return learner.select(obs)
        return THRESHOLD_ACTIONS.index(policy.choose(obs, info))

    _play_episode(env, obs, info, pick, learner)
    return list(env.bins)
