"""Training both policies together against the simulated tutor (paper section 5).

One training episode is one pass of the adaptive-threshold MDP over the world
(every object met ``repeats`` times, reshuffled, from an empty classifier);
inside it every object's dialogue is an episode of the dialogue-control MDP.
Both Q-tables learn with SARSA at once, as the two sub-MDPs of one
multi-objective MDP: the threshold learner once per bin, the dialogue learner
once per turn. The classifier is the real one and learns only when the tutor
gives the label, so each episode re-runs perception from scratch. That is why
episodes are played in batches from one snapshot of the tables, side by side in
worker processes (:mod:`dialogue.actors`).
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from dialogue.actors import ActorPool, EpisodeTask, LearnerState, replay, threshold_sarsa_config
from dialogue.config import Config
from dialogue.envs import DialogueEnv, WorldObject
from dialogue.perception import Perceiver
from dialogue.policies.control import ACTIONS
from dialogue.policies.sarsa import QTable, Sarsa
from dialogue.policies.threshold import THRESHOLD_ACTIONS
from robotio.progress import progress

__all__ = ["EpisodeSummary", "TrainingResult", "fresh_eyes", "sarsa_episode", "train_dialogue_policy",
           "train_policies"]

#: What :meth:`TrainingResult.state` holds, and :func:`train_policies` resumes from (2: batches of episodes).
STATE_VERSION = 2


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


def _learners_json(dialogue: LearnerState, threshold: LearnerState) -> dict:
    return {"dialogue": {"episodes": dialogue.episodes, "epsilon": dialogue.epsilon},
            "threshold": {"episodes": threshold.episodes, "epsilon": threshold.epsilon}}


def _learner_from_json(state: Mapping[str, Any]) -> LearnerState:
    return LearnerState(int(state["episodes"]), float(state["epsilon"]))


@dataclass(frozen=True)
class _Snapshot:
    """Both tables and learners as a batch's episodes start from them (batch ``first``)."""

    first: int
    dialogue: QTable
    threshold: QTable
    dialogue_learner: LearnerState
    threshold_learner: LearnerState

    def to_json(self) -> dict:
        return {"first": self.first, "dialogue": self.dialogue.to_json(), "threshold": self.threshold.to_json(),
                "learners": _learners_json(self.dialogue_learner, self.threshold_learner)}

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> _Snapshot:
        return cls(int(data["first"]), QTable.from_json(data["dialogue"], "batch snapshot's dialogue table"),
                   QTable.from_json(data["threshold"], "batch snapshot's threshold table"),
                   _learner_from_json(data["learners"]["dialogue"]), _learner_from_json(data["learners"]["threshold"]))


def train_policies(objects: Sequence[WorldObject], make_perceiver: Callable[[int], Perceiver], tutor,
                   config: Config, episodes: int, seed: int = 0,
                   on_episode: Callable[[EpisodeSummary, TrainingResult], None] | None = None,
                   show_progress: bool | None = False, resume: Mapping[str, Any] | None = None,
                   jobs: int = 1) -> TrainingResult:
    """Learn the dialogue and threshold Q-tables together; reproducible for a given seed.

    The threshold learner is a SARSA loop over the :class:`ThresholdEnv`; inside each
    of its steps, every object's dialogue is a SARSA episode of the dialogue learner
    over the :class:`DialogueEnv` on the same robot. Episodes are played in batches of
    ``config.protocol.episode_batch`` from one snapshot of both tables, in ``jobs``
    processes (:mod:`dialogue.actors`; ``make_perceiver`` and ``tutor`` must pickle then),
    and their backups applied in episode order: the tables depend on the seed and the
    batch size, not on ``jobs``. ``on_episode(summary, result)`` is called after every
    episode with the tables so far (the ``train`` verb writes checkpoints from it);
    ``result.state()`` is then the whole training state as JSON (both tables and learners,
    the curve, and mid-batch the batch's snapshot). ``resume`` (such a state) continues that
    run: the episodes after it are exactly those of an uninterrupted run with the same seed.
    """
    if episodes < 1:
        raise ValueError(f"need at least one training episode, got {episodes}")
    batch = config.protocol.episode_batch
    result = TrainingResult(QTable(ACTIONS, config.sarsa.initial_q), QTable(THRESHOLD_ACTIONS, config.sarsa.initial_q))
    snapshot: _Snapshot | None = None
    if resume is not None:
        if resume.get("version") != STATE_VERSION:
            raise ValueError(f"training state version {resume.get('version')!r} is not supported ({STATE_VERSION}): "
                             "train again with --force")
        result.dialogue = QTable.from_json(resume["dialogue"], "dialogue table")
        result.threshold = QTable.from_json(resume["threshold"], "threshold table")
        result.episodes = [EpisodeSummary(int(e[0]), float(e[1]), float(e[2]), float(e[3]), int(e[4]))
                           for e in resume["curve"]]
        if resume.get("batch") is not None:
            snapshot = _Snapshot.from_json(resume["batch"])
    first = len(result.episodes)
    if first > episodes:
        raise ValueError(f"the saved run has {first} episodes already, more than the {episodes} asked for")
    # the learners' random streams are the actors', one per episode: these only apply backups
    dialogue_learner = Sarsa(result.dialogue, config.sarsa, 0)
    threshold_learner = Sarsa(result.threshold, threshold_sarsa_config(config), 0)
    if resume is not None:
        for learner, name in ((dialogue_learner, "dialogue"), (threshold_learner, "threshold")):
            saved = _learner_from_json(resume["learners"][name])
            learner.episodes, learner.epsilon = saved.episodes, saved.epsilon

    def state() -> dict:
        done = len(result.episodes)
        return {"version": STATE_VERSION, "episodes": done, "batch_size": batch,
                "dialogue": result.dialogue.to_json(), "threshold": result.threshold.to_json(),
                "learners": _learners_json(LearnerState.of(dialogue_learner), LearnerState.of(threshold_learner)),
                "batch": snapshot.to_json() if snapshot is not None and done % batch else None,
                "curve": [[e.episode, e.cost, e.accuracy, e.final_threshold, e.trusted] for e in result.episodes]}

    result.state = state

    def played():
        nonlocal snapshot
        with ActorPool(objects, make_perceiver, tutor, config, jobs) as actors:
            done = first
            while done < episodes:
                start = done - done % batch
                if snapshot is None or snapshot.first != start:
                    snapshot = _Snapshot(start, copy.deepcopy(result.dialogue), copy.deepcopy(result.threshold),
                                         LearnerState.of(dialogue_learner), LearnerState.of(threshold_learner))
                tasks = [EpisodeTask(e, seed, snapshot.dialogue, snapshot.threshold, snapshot.dialogue_learner,
                                     snapshot.threshold_learner) for e in range(done, min(start + batch, episodes))]
                for episode in actors.play(tasks):
                    replay(dialogue_learner, episode.dialogue)
                    replay(threshold_learner, episode.threshold)
                    done += 1
                    yield episode.summary

    for summary in progress(played(), total=episodes - first, desc="training", unit="episode", enabled=show_progress):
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
