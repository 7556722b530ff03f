"""The paper's two MDPs as Gymnasium environments, thin wrappers over the robot's object sessions.

Both are :class:`gymnasium.Env` subclasses with ``Discrete`` action spaces and
``Discrete`` observation spaces: the observation is the index of the MDP's
state key in :attr:`state_keys`, and ``info["key"]`` is the key itself (the
Q-tables are indexed by keys, which read as ``1|reject(); inform(obj)|C|taught``). The
agent stays outside: SARSA is a loop over ``reset``/``step``
(:mod:`dialogue.training`). Every object session is played by the same engine as
the live robot (:class:`dialogue.robot.Robot`), so the experiment measures the
code the robot runs. A seeded ``reset`` repeats its episode exactly.

:class:`DialogueEnv` (dialogue control, section 3.3.2)
    *Episode*: one dialogue about one object. *Observation*:
    ``cStatus|preDAts|preContext|taught`` (:func:`dialogue.policies.control.state_key`).
    *Actions*: :data:`dialogue.policies.control.ACTIONS`; ``info["action_mask"]``
    says which are possible: a guess needs a label, and the learner stays coherent
    (never the same acknowledgement twice in a row, at most two listens in a row;
    :func:`dialogue.policies.control.action_mask`). *Step*: the learner acts, the simulated tutor answers.
    *Reward*: minus the tutor's turn cost minus the learner's penalty each step,
    plus ``success_reward`` (10) when the dialogue ends with the tutor's label taught and
    acknowledged, so an episode's return is R_glob = 10 - Cost - Penal (eq. 6). A label
    the learner misheard (simulated ASR noise) and acknowledged ends the dialogue too,
    but earns no 10: the tutor did not teach it (issue 18; without this a policy learned
    to settle misheard labels, which is cheap). *Terminated*: label settled.
    *Truncated*: ``max_turns`` learner turns without it (no 10 is earned).

:class:`ThresholdEnv` (adaptive threshold, section 3.3.1)
    *Episode*: one pass over the objects (each met ``repeats`` times, reshuffled),
    from an empty classifier. *Observation*: ``curThreshold|levelRel``, e.g.
    ``0.96|1``. *Actions*: ``lower`` / ``keep`` / ``raise`` by ``step`` within
    [minimum, maximum], applied at the start of the next bin. *Step*: one bin of
    ``bin_size`` object sessions; each object's dialogue, if the threshold does not
    trust it, is an episode of a :class:`DialogueEnv` on the same robot, played by
    ``play_dialogue`` (a fixed dialogue policy by default; a SARSA loop in joint
    training). *Reward*: :func:`dialogue.policies.threshold.threshold_reward`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from dialogue.config import Config
from dialogue.manager import DialogueManager
from dialogue.perception import Perceiver
from dialogue.policies.control import ACTIONS, action_mask, dialogue_state_keys, state_key
from dialogue.policies.threshold import THRESHOLD_ACTIONS, threshold_reward, threshold_state_keys
from dialogue.robot import BinRecord, ObjectOutcome, Robot
from dialogue.state import HistoryTurn, InformationState

__all__ = [
    "BinRecord", "DialogueEnv", "ObjectOutcome", "ThresholdEnv", "WorldObject", "run_dialogue",
    "run_threshold_episode",
]

#: The paper's settings; frozen, so one shared instance serves as every default.
DEFAULT_CONFIG = Config()


@dataclass(frozen=True)
class WorldObject:
    """One object instance of the world: its true label and the views the robot gets."""

    object_id: str
    label: str
    learn_views: Any  # what the classifier learns when the tutor gives the label
    test_views: Any  # what the classifier classifies when the object arrives


@lru_cache(maxsize=4)
def _corpus_signatures(folder: str | None) -> tuple[str, ...]:
    from dialogue.corpus import load_corpus
    from dialogue.policies.control import tutor_signature

    corpus = load_corpus(folder)
    return tuple(sorted({tutor_signature(turn.acts) for _, turn in corpus.turns("T")}))


class _KeyedSpace:
    """State keys <-> indices of a Discrete observation space; unknown keys share one index."""

    def __init__(self, keys: Sequence[str], other: Callable[[str], str]):
        self.keys = tuple(keys)
        self._index = {k: i for i, k in enumerate(self.keys)}
        self._other = other
        self.space = spaces.Discrete(len(self.keys))

    def index(self, key: str) -> np.int64:
        i = self._index.get(key)
        return np.int64(i if i is not None else self._index[self._other(key)])


# ----------------------------------------------------------------------------- dialogue control


class DialogueEnv(gymnasium.Env):
    """One dialogue per episode between the robot and a simulated tutor.

    ``tutor`` is anything with ``respond(history, truth, rng) -> (meant, text, heard)``
    (:class:`dialogue.simulator.TutorSimulator`). An episode's object comes from
    ``reset(options=...)``: ``{"state": InformationState, "truth": {"obj": ...}}``
    (a classified, untrusted object), ``{"current": True}`` (the object the robot
    is meeting now, as :class:`ThresholdEnv` hands it over), or, with no options,
    from ``objects``: a callable ``rng -> (state, truth)`` that draws one.
    ``robot`` defaults to a robot without eyes, made anew for every episode.
    """

    metadata = {"render_modes": []}

    def __init__(self, tutor, config: Config = DEFAULT_CONFIG,
                 objects: Callable[[np.random.Generator], tuple[InformationState, Mapping[str, str]]] | None = None,
                 seed: int | None = None, *, robot: Robot | None = None, manager: DialogueManager | None = None,
                 signatures: Sequence[str] | None = None):
        self.tutor = tutor
        self.config = config
        self.objects = objects
        self.manager = manager or (robot.manager if robot is not None else DialogueManager(None, config))
        self.shared_robot = robot
        self.robot: Robot | None = robot
        signatures = tuple(signatures) if signatures is not None else _corpus_signatures(None)
        self._keys = _KeyedSpace(dialogue_state_keys(signatures), _other_dialogue_key)
        self.observation_space = self._keys.space
        self.action_space = spaces.Discrete(len(ACTIONS))
        self.truth: dict[str, str] = {}
        self.turns = 0
        self.transcript: list[tuple[str, tuple, str]] = []
        if seed is not None:
            super().reset(seed=seed)

    @property
    def state_keys(self) -> tuple[str, ...]:
        return self._keys.keys

    @property
    def state(self) -> InformationState | None:
        return self.robot.state if self.robot is not None else None

    def reset(self, *, seed: int | None = None, options: Mapping[str, Any] | None = None) -> tuple[np.int64, dict]:
        super().reset(seed=seed)
        options = dict(options or {})
        attribute = self.config.dialogue.attributes[0]
        if options.get("current"):
            if self.robot is None or self.robot.state is None:
                raise ValueError("DialogueEnv.reset(options={'current': True}) needs a robot meeting an object")
            state = self.robot.state
            self.truth = {attribute: self.robot.current.truth}
        else:
            if "state" in options:
                state, truth = options["state"], options["truth"]
            elif self.objects is not None:
                state, truth = self.objects(self.np_random)
            else:
                raise ValueError("DialogueEnv.reset needs options={'state': ..., 'truth': ...} or an objects source")
            if state.c_status == 2 or state.finished:
                raise ValueError("a trusted (or finished) object has no dialogue; trust it instead")
            if self.shared_robot is None:
                self.robot = Robot(self.manager, None, None, self.config,
                                   seed=int(self.np_random.integers(2**63)))
            self.robot.threshold = state.threshold
            self.robot.bin_opened = True  # the state's threshold stands for this object
            self.robot.begin(state.perception, state.object_id, truth=truth.get(attribute), respond=False)
            self.truth = dict(truth)
        if self.robot.state.finished:
            raise ValueError("a trusted (or finished) object has no dialogue; trust it instead")
        self.turns = 0
        self.transcript = []
        return self._observation(), self._info()

    def _observation(self) -> np.int64:
        return self._keys.index(state_key(self.robot.state))

    def _info(self, **extra: Any) -> dict:
        state = self.robot.state
        return {"key": state_key(state), "state": state, "action_mask": action_mask(state), **extra}

    def action_mask(self) -> np.ndarray:
        return action_mask(self._current())

    def _current(self) -> InformationState:
        if self.robot is None or self.robot.state is None:
            raise RuntimeError("call reset() before step()")
        return self.robot.state

    def step(self, action: int | str) -> tuple[np.int64, float, bool, bool, dict]:
        state = self._current()
        if state.finished:
            raise RuntimeError("the dialogue is over; call reset()")
        name = ACTIONS[int(action)] if isinstance(action, (int, np.integer)) else action
        if name not in ACTIONS:
            raise ValueError(f"unknown dialogue action {name!r}; actions: {', '.join(ACTIONS)}")
        if not action_mask(state)[ACTIONS.index(name)]:
            raise ValueError(f"action {name!r} is not possible now (see dialogue.policies.control.action_mask: "
                             "no label to offer, the same acknowledgement again, or a third listen in a row)")
        robot = self.robot
        before = robot.state
        learner = robot.act(name)
        self.turns += 1
        self.transcript.append(("L", learner.acts, learner.text))
        # the tutor follows the dialogue as it was said (its own turns as meant, not as the learner heard them)
        said = [HistoryTurn(speaker, tuple(acts)) for speaker, acts, _ in self.transcript]
        meant, text, heard = self.tutor.respond(said, self.truth, self.np_random)
        use_text = bool(text) and robot.manager.nlu is not None
        robot.hear(text if use_text else heard, spoken=meant, respond=False)
        self.transcript.append(("T", tuple(meant), text))
        after = robot.state
        turn_cost = after.cost - before.cost
        pen = after.penalty - before.penalty
        reward = -pen - turn_cost
        terminated = after.finished
        if terminated and _taught_right(after, self.truth):
            reward += self.config.dialogue.success_reward
        truncated = not terminated and self.turns >= self.config.dialogue.max_turns
        info = self._info(learner_acts=learner.acts, tutor_acts=tuple(meant), tutor_text=text, heard=tuple(heard),
                          cost=turn_cost, penalty=pen)
        return self._observation(), float(reward), bool(terminated), bool(truncated), info


def _taught_right(state: InformationState, truth: Mapping[str, str]) -> bool:
    """The dialogue settled the tutor's label (a trusted or unsettled one is no success)."""
    value = truth.get(state.attribute)
    return state.finished and not state.trusted and (value is None or state.final_label == value)


def _other_dialogue_key(key: str) -> str:
    """The key of a tutor turn outside the known signatures: ``cStatus|other|preContext|taught``."""
    status, _, context, taught = key.split("|")
    return f"{status}|other|{context}|{taught}"


def run_dialogue(env: DialogueEnv, options: Mapping[str, Any] | None, choose: Callable[[InformationState], str]
                 ) -> InformationState:
    """Play one dialogue to its end with a fixed dialogue policy ``choose(state) -> action``."""
    _, info = env.reset(options=options)
    while True:
        _, _, terminated, truncated, info = env.step(choose(info["state"]))
        if terminated or truncated:
            return info["state"]


# ----------------------------------------------------------------------------- adaptive threshold


def _other_threshold_key(key: str) -> str:
    raise ValueError(f"threshold state {key!r} lies outside the configured thresholds")


class ThresholdEnv(gymnasium.Env):
    """One pass over the world per episode, one bin of object sessions per step.

    ``make_perceiver(seed)`` gives a fresh, empty classifier at each reset. The
    robot's dialogues are played by ``play_dialogue(dialogue_env)`` on a
    :class:`DialogueEnv` over the same robot (reset with ``{"current": True}``);
    by default the robot's own dialogue policy (``manager.policy``) plays them.
    ``reset(options={"threshold": t})`` starts at ``t`` instead of the configured
    initial threshold (the FT baseline starts, and stays, at ``fixed``).
    """

    metadata = {"render_modes": []}

    def __init__(self, objects: Sequence[Any], make_perceiver: Callable[[int], Perceiver], tutor,
                 manager: DialogueManager, config: Config = DEFAULT_CONFIG, bin_size: int | None = None,
                 repeats: int | None = None, play_dialogue: Callable[[DialogueEnv], Any] | None = None,
                 seed: int | None = None, signatures: Sequence[str] | None = None):
        if not objects:
            raise ValueError("the threshold MDP needs at least one object")
        self.objects = list(objects)
        self.make_perceiver = make_perceiver
        self.tutor = tutor
        self.manager = manager
        self.config = config
        self.bin_size = bin_size or config.protocol.train_bin_size
        self.repeats = repeats or config.protocol.repeats
        self.play_dialogue = play_dialogue or self._policy_dialogue
        self.signatures = signatures
        self._keys = _KeyedSpace(threshold_state_keys(config.threshold), _other_threshold_key)
        self.observation_space = self._keys.space
        self.action_space = spaces.Discrete(len(THRESHOLD_ACTIONS))
        self.order: list[Any] = []
        self.position = 0
        self.robot: Robot | None = None
        self.dialogue: DialogueEnv | None = None
        if seed is not None:
            super().reset(seed=seed)

    @property
    def state_keys(self) -> tuple[str, ...]:
        return self._keys.keys

    @property
    def n_bins(self) -> int:
        return -(-len(self.objects) * self.repeats // self.bin_size)

    @property
    def bins(self) -> list[BinRecord]:
        return self.robot.bins if self.robot is not None else []

    @property
    def perceiver(self) -> Perceiver | None:
        return self.robot.perceiver if self.robot is not None else None

    @property
    def threshold(self) -> float:
        return self.robot.threshold if self.robot is not None else self.config.threshold.initial

    def reset(self, *, seed: int | None = None, options: Mapping[str, Any] | None = None) -> tuple[np.int64, dict]:
        super().reset(seed=seed)
        options = dict(options or {})
        # Every instance is met `repeats` times; each pass is shuffled anew (section 5).
        self.order = [self.objects[i] for _ in range(self.repeats)
                      for i in self.np_random.permutation(len(self.objects))]
        self.position = 0
        robot_seed, perceiver_seed, dialogue_seed = (int(x) for x in self.np_random.integers(2**63, size=3))
        self.robot = Robot(self.manager, self.make_perceiver(perceiver_seed), None, self.config,
                           bin_size=self.bin_size, seed=robot_seed)
        self.robot.threshold = float(options.get("threshold", self.config.threshold.initial))
        self.dialogue = DialogueEnv(self.tutor, self.config, seed=dialogue_seed, robot=self.robot,
                                    signatures=self.signatures)
        key = self.robot.threshold_observation
        return self._keys.index(key), {"key": key, "threshold": self.robot.threshold, "bins": [], "accuracies": []}

    def _policy_dialogue(self, env: DialogueEnv) -> None:
        if self.manager.policy is None:
            raise ValueError("ThresholdEnv needs a dialogue policy (manager.policy) or play_dialogue")
        run_dialogue(env, {"current": True}, self.manager.policy.choose)

    def step(self, action: int | str) -> tuple[np.int64, float, bool, bool, dict]:
        if self.robot is None:
            raise RuntimeError("call reset() before step()")
        if self.position >= len(self.order):
            raise RuntimeError("the episode is over; call reset()")
        name = THRESHOLD_ACTIONS[int(action)] if isinstance(action, (int, np.integer)) else action
        if name not in THRESHOLD_ACTIONS:
            raise ValueError(f"unknown threshold action {name!r}; actions: {', '.join(THRESHOLD_ACTIONS)}")
        robot = self.robot
        robot.move_threshold(name)
        chunk = self.order[self.position:self.position + self.bin_size]
        self.position += len(chunk)
        for obj in chunk:
            robot.meet(obj.test_views, obj.object_id, truth=obj.label, learn_views=obj.learn_views,
                       respond=False)
            if not robot.state.finished:
                self.play_dialogue(self.dialogue)
            robot.close()
        record = robot.end_bin() if robot.pending else robot.bins[-1]
        reward = threshold_reward(record.accuracy, record.cost, len(record.outcomes), self.config)
        terminated = self.position >= len(self.order)
        key = robot.threshold_observation
        info = {"key": key, "threshold": robot.threshold, "bin": record, "bins": list(robot.bins),
                "accuracies": robot.accuracies}
        return self._keys.index(key), float(reward), bool(terminated), False, info


def run_threshold_episode(env: ThresholdEnv, policy, seed: int | None = None) -> list[BinRecord]:
    """Play one pass over the world with a threshold ``policy`` (FT/RT/RLT): the experiment's episode.

    The returned bins carry Acc_loc, the threshold and the (cumulative) tutoring
    cost of every learning step.
    """
    _, info = env.reset(seed=seed, options={"threshold": policy.start(env.config.threshold)})
    while True:
        action = policy.decide(info["key"], info)
        _, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            return list(env.bins)
