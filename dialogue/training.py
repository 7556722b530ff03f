"""Training both policies together against the simulated tutor (paper section 5).

One training episode is one pass of the adaptive-threshold MDP over the world
(every object met ``repeats`` times, reshuffled, from an empty classifier);
inside it every object's dialogue is an episode of the dialogue-control MDP.
Both Q-tables learn with SARSA at once, as the two sub-MDPs of one
multi-objective MDP: the threshold learner once per bin, the dialogue learner
once per turn. The classifier is the real one and learns only when the tutor
gives the label, so each episode re-runs perception from scratch.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from dialogue.config import Config
from dialogue.envs import DialogueEnv, ThresholdEnv, WorldObject
from dialogue.manager import DialogueManager
from dialogue.perception import Perceiver
from dialogue.policies.control import ACTIONS
from dialogue.policies.sarsa import QTable, Sarsa
from dialogue.policies.threshold import THRESHOLD_ACTIONS
from robotio.progress import progress

__all__ = ["EpisodeSummary", "TrainingResult", "fresh_eyes", "sarsa_episode", "train_dialogue_policy",
           "train_policies"]

#: What :meth:`TrainingResult.state` holds, and :func:`train_policies` resumes from.
STATE_VERSION = 1


def fresh_eyes(config: Config, seed: int):
    """The robot's eyes with an empty memory, for one episode over cached features.

    Lessons are not kept (an episode never forgets one) and rows are learned as float32,
    exactly the cached features.
    """
    from vision.eyes import Eyes

    return Eyes(config.soinn, config.features, seed=seed, keep_lessons=False, lesson_dtype="float32")


def sarsa_episode(env, learner: Sarsa, options: Mapping[str, Any] | None = None, masked: bool = True) -> float:
    """One SARSA episode: a loop over ``env.reset`` / ``env.step``, updating ``learner`` on every step.

    The state is ``info["key"]`` (the Q-table's string key); with ``masked`` the
    learner picks among ``info["action_mask"]``. Returns the episode's return.
    """
    _, info = env.reset(options=options)

    def pick(info: Mapping[str, Any]) -> int:
        return learner.select(info["key"], info.get("action_mask") if masked else None)

    key, action = info["key"], pick(info)
    total = 0.0
    while True:
        _, reward, terminated, truncated, info = env.step(action)
        total += reward
        if terminated or truncated:
            learner.update(key, action, reward, None, None)
            break
        next_action = pick(info)
        learner.update(key, action, reward, info["key"], next_action)
        key, action = info["key"], next_action
    learner.end_episode()
    return total


@dataclass(frozen=True)
class EpisodeSummary:
    episode: int
    cost: float  # cumulative tutoring cost of the pass
    accuracy: float  # mean Acc_loc over its bins
    final_threshold: float
    trusted: int

    def as_dict(self) -> dict:
        return {"episode": self.episode, "cost": round(self.cost, 3), "mean_acc_loc": round(self.accuracy, 4),
                "final_threshold": round(self.final_threshold, 2), "trusted": self.trusted}


@dataclass
class TrainingResult:
    dialogue: QTable
    threshold: QTable
    episodes: list[EpisodeSummary] = field(default_factory=list)
    #: everything a resumed run needs (tables, learners, random streams, curve), as JSON
    state: Callable[[], dict] | None = None


def _learner_state(learner: Sarsa) -> dict:
    return {"rng": learner.rng.bit_generator.state, "episodes": learner.episodes, "epsilon": learner.epsilon}


def _restore_learner(learner: Sarsa, state: Mapping[str, Any]) -> None:
    learner.rng.bit_generator.state = state["rng"]
    learner.episodes = int(state["episodes"])
    learner.epsilon = float(state["epsilon"])


def _generator_state(rng: np.random.Generator) -> dict:
    return rng.bit_generator.state


def train_policies(objects: Sequence[WorldObject], make_perceiver: Callable[[int], Perceiver], tutor,
                   config: Config, episodes: int, seed: int = 0,
                   on_episode: Callable[[EpisodeSummary, TrainingResult], None] | None = None,
                   show_progress: bool | None = False, resume: Mapping[str, Any] | None = None) -> TrainingResult:
    """Learn the dialogue and threshold Q-tables together; reproducible for a given seed.

    The threshold learner is a SARSA loop over the :class:`ThresholdEnv`; inside each
    of its steps, every object's dialogue is a SARSA episode of the dialogue learner
    over the :class:`DialogueEnv` on the same robot. ``on_episode(summary, result)``
    is called after every episode with the tables so far (the ``train`` verb writes
    checkpoints from it); ``result.state()`` is then the whole training state as JSON
    (both tables, both learners' random streams, decays and episode counts, the world's
    stream, the curve so far). ``resume`` (such a state) continues that run: the episodes
    after it are exactly those of an uninterrupted run with the same seed.
    """
    if episodes < 1:
        raise ValueError(f"need at least one training episode, got {episodes}")
    seeds = np.random.SeedSequence(seed).spawn(3)
    dialogue_table = QTable(ACTIONS, config.sarsa.initial_q)
    threshold_table = QTable(THRESHOLD_ACTIONS, config.sarsa.initial_q)
    dialogue_learner = Sarsa(dialogue_table, config.sarsa, np.random.default_rng(seeds[0]))
    # the threshold MDP has its own decay: a few noisy steps per episode, where the dialogue
    # MDP sees about a hundred dialogues per episode
    threshold_sarsa = config.sarsa.model_copy(update={"learning_rate_decay": config.threshold.learning_rate_decay})
    threshold_learner = Sarsa(threshold_table, threshold_sarsa, np.random.default_rng(seeds[1]))
    world = ThresholdEnv(objects, make_perceiver, tutor, DialogueManager(None, config), config,
                         play_dialogue=lambda env: sarsa_episode(env, dialogue_learner, {"current": True}),
                         seed=int(seeds[2].generate_state(1)[0]))
    result = TrainingResult(dialogue_table, threshold_table)
    first = 0
    if resume is not None:
        if resume.get("version") != STATE_VERSION:
            raise ValueError(f"training state version {resume.get('version')!r} is not supported ({STATE_VERSION})")
        result.dialogue = dialogue_learner.table = dialogue_table = QTable.from_json(resume["dialogue"], "dialogue table")
        result.threshold = threshold_learner.table = threshold_table = QTable.from_json(resume["threshold"],
                                                                                         "threshold table")
        _restore_learner(dialogue_learner, resume["learners"]["dialogue"])
        _restore_learner(threshold_learner, resume["learners"]["threshold"])
        world.np_random.bit_generator.state = resume["world_rng"]
        result.episodes = [EpisodeSummary(int(e[0]), float(e[1]), float(e[2]), float(e[3]), int(e[4]))
                           for e in resume["curve"]]
        first = len(result.episodes)
        if first > episodes:
            raise ValueError(f"the saved run has {first} episodes already, more than the {episodes} asked for")

    def state() -> dict:
        return {"version": STATE_VERSION, "episodes": len(result.episodes),
                "dialogue": result.dialogue.to_json(), "threshold": result.threshold.to_json(),
                "learners": {"dialogue": _learner_state(dialogue_learner),
                             "threshold": _learner_state(threshold_learner)},
                "world_rng": _generator_state(world.np_random),
                "curve": [[e.episode, e.cost, e.accuracy, e.final_threshold, e.trusted] for e in result.episodes]}

    result.state = state
    for episode in progress(range(first, episodes), total=episodes - first, desc="training", unit="episode",
                            enabled=show_progress):
        sarsa_episode(world, threshold_learner, {"threshold": config.threshold.initial}, masked=False)
        bins = world.bins
        summary = EpisodeSummary(episode, bins[-1].cumulative_cost, float(np.mean([b.accuracy for b in bins])),
                                 bins[-1].threshold, sum(b.trusted for b in bins))
        result.episodes.append(summary)
        if on_episode is not None:
            on_episode(summary, result)
    return result


def train_dialogue_policy(env: DialogueEnv, dialogues: int, config: Config, seed: int = 0, *,
                          tutors: Sequence | None = None, returns: list[float] | None = None,
                          show_progress: bool | None = False, visit_decay: float = 0.0) -> QTable:
    """Learn the dialogue Q-table alone, on objects drawn by ``env``'s own source.

    With ``tutors``, each dialogue is played against one of them drawn at random (the
    simulated tutor at several ASR word error rates, say), so one table learns to talk to
    all of them. ``visit_decay``: :class:`dialogue.policies.sarsa.Sarsa`'s per-pair step
    decay. ``returns``, when given, receives every dialogue's return (R_glob). The
    learner (``config.sarsa``) and the tutor draw from streams of ``seed``: a run repeats.
    """
    if env.objects is None:
        raise ValueError("train_dialogue_policy needs a DialogueEnv with an objects source")
    if dialogues < 1:
        raise ValueError(f"need at least one training dialogue, got {dialogues}")
    learner_seed, tutor_seed = np.random.SeedSequence(seed).spawn(2)
    table = QTable(ACTIONS, config.sarsa.initial_q)
    learner = Sarsa(table, config.sarsa, np.random.default_rng(learner_seed), visit_decay=visit_decay)
    pick = np.random.default_rng(tutor_seed)
    for _ in progress(range(dialogues), total=dialogues, desc="training", unit="dialogue", enabled=show_progress):
        if tutors:
            env.tutor = tutors[int(pick.integers(len(tutors)))]
        total = sarsa_episode(env, learner)
        if returns is not None:
            returns.append(total)
    return table
