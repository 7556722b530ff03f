"""Training episodes played side by side: SARSA with actors that play from table snapshots.

One training episode (a pass of the threshold MDP over the world, with its hundred or so
dialogues) costs about a quarter of a second of CPU, nearly all of it perception (LB-SOINN
learning and classification), and plain SARSA needs episode e's tables to play episode e+1.
So episodes are played in batches (``protocol.episode_batch``): every episode of a batch is
played by an :class:`Actor` from the same snapshot of both Q-tables; the actor learns on its
own copy as it plays (within an episode SARSA is exact) and records every backup; the trainer
(:func:`dialogue.training.train_policies`) then applies each episode's backups to the real
tables in episode order (:func:`replay`). A batch of 1 is plain SARSA.

The episodes of a batch are independent, so they run in worker processes
(:class:`ActorPool`). Each episode draws from its own random streams, seeded by
``(seed, episode)``, so a run depends on the batch size, never on how many processes played it.
"""

from __future__ import annotations

import copy
import multiprocessing
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import Any

import numpy as np

from dialogue.config import Config, SarsaConfig
from dialogue.policies.sarsa import QTable, Sarsa

__all__ = ["Actor", "ActorPool", "EpisodeTask", "LearnerState", "PlayedEpisode", "RecordingSarsa", "replay",
           "threshold_sarsa_config"]

#: A SARSA backup ``(state, action, reward, next_state, next_action)``; None marks a learner's end of episode.
Backup = tuple[str, int, float, str | None, int | None] | None


def threshold_sarsa_config(config: Config) -> SarsaConfig:
    """The threshold learner's SARSA settings: its own alpha decay (a few noisy steps per episode,
    where the dialogue learner sees about a hundred dialogues per episode) and discount."""
    return config.sarsa.model_copy(update={"learning_rate_decay": config.threshold.learning_rate_decay,
                                           "discount": config.threshold.discount})


@dataclass(frozen=True)
class LearnerState:
    """What a learner's next step depends on besides its table: its episode count (alpha's
    decay) and its exploration rate."""

    episodes: int
    epsilon: float

    @classmethod
    def of(cls, learner: Sarsa) -> LearnerState:
        return cls(learner.episodes, learner.epsilon)


class RecordingSarsa(Sarsa):
    """SARSA that learns on its own table and records every backup, for :func:`replay`."""

    def __init__(self, table: QTable, config: SarsaConfig, rng: np.random.Generator, state: LearnerState):
        super().__init__(table, config, rng)
        self.episodes, self.epsilon = state.episodes, state.epsilon
        self.backups: list[Backup] = []

    def update(self, state: str, action: int, reward: float, next_state: str | None,
               next_action: int | None) -> None:
        super().update(state, action, reward, next_state, next_action)
        self.backups.append((state, int(action), float(reward), next_state,
                             None if next_action is None else int(next_action)))

    def end_episode(self) -> None:
        super().end_episode()
        self.backups.append(None)


def replay(learner: Sarsa, backups: Sequence[Backup]) -> None:
    """Apply recorded backups to ``learner`` in order: each is the same SARSA update, on its table."""
    for backup in backups:
        if backup is None:
            learner.end_episode()
        else:
            learner.update(*backup)


@dataclass(frozen=True)
class EpisodeTask:
    """One episode to play: its number, the run's seed, and the snapshot it plays from."""

    episode: int
    seed: int
    dialogue: QTable
    threshold: QTable
    dialogue_learner: LearnerState
    threshold_learner: LearnerState


@dataclass(frozen=True)
class PlayedEpisode:
    episode: int
    summary: Any  # dialogue.training.EpisodeSummary
    dialogue: list[Backup]
    threshold: list[Backup]


class Actor:
    """Plays training episodes over one world: a threshold-MDP SARSA episode whose dialogues are
    dialogue-MDP SARSA episodes on the same robot (the two sub-MDPs of section 3.3)."""

    def __init__(self, objects: Sequence[Any], make_perceiver: Callable[[int], Any], tutor, config: Config):
        from dialogue.envs import ThresholdEnv
        from dialogue.manager import DialogueManager
        from dialogue.training import sarsa_episode

        self.config = config
        self._threshold_sarsa = threshold_sarsa_config(config)
        self._dialogue: RecordingSarsa | None = None
        self.world = ThresholdEnv(objects, make_perceiver, tutor, DialogueManager(None, config), config,
                                  play_dialogue=lambda env: sarsa_episode(env, self._dialogue, {"current": True}))

    def play(self, task: EpisodeTask, copy_tables: bool = True) -> PlayedEpisode:
        """Play ``task``'s episode; the snapshot's tables are copied first unless the caller
        gives tables of its own (a worker process gets its own copy by unpickling)."""
        from dialogue.training import EpisodeSummary, sarsa_episode

        dialogue_rng, threshold_rng, world_rng = (np.random.default_rng(s) for s in
                                                  np.random.SeedSequence([task.seed, task.episode]).spawn(3))
        tables = (copy.deepcopy(task.dialogue), copy.deepcopy(task.threshold)) if copy_tables else \
            (task.dialogue, task.threshold)
        self._dialogue = RecordingSarsa(tables[0], self.config.sarsa, dialogue_rng, task.dialogue_learner)
        threshold = RecordingSarsa(tables[1], self._threshold_sarsa, threshold_rng, task.threshold_learner)
        self.world.np_random = world_rng  # the episode's order and perceiver seeds
        sarsa_episode(self.world, threshold, {"threshold": self.config.threshold.initial}, masked=False)
        bins = self.world.bins
        summary = EpisodeSummary(task.episode, bins[-1].cumulative_cost, float(np.mean([b.accuracy for b in bins])),
                                 bins[-1].threshold, sum(b.trusted for b in bins))
        return PlayedEpisode(task.episode, summary, self._dialogue.backups, threshold.backups)


# ----------------------------------------------------------------------------- worker processes

_ACTOR: Actor | None = None


def _start_worker(objects, make_perceiver, tutor, config: Config) -> None:
    """A worker: one compute thread (the workers themselves run side by side), one actor."""
    global _ACTOR
    from vision._torch import torch

    torch.set_num_threads(1)
    _ACTOR = Actor(objects, make_perceiver, tutor, config)


def _play(task: EpisodeTask) -> PlayedEpisode:
    assert _ACTOR is not None, "worker not started"
    return _ACTOR.play(task, copy_tables=False)  # the task arrived unpickled: its tables are this worker's


class ActorPool:
    """Plays batches of episodes: in this process (``jobs`` 1) or in ``jobs`` worker processes.

    Use as a context manager; :meth:`play` yields the played episodes in task order.
    ``make_perceiver`` and ``tutor`` must pickle when ``jobs`` > 1 (a lambda does not).
    """

    def __init__(self, objects: Sequence[Any], make_perceiver: Callable[[int], Any], tutor, config: Config,
                 jobs: int = 1):
        self.jobs = max(1, int(jobs))
        self._args = (list(objects), make_perceiver, tutor, config)
        self._pool: ProcessPoolExecutor | None = None
        self._actor: Actor | None = None
        self._threads: int | None = None

    def __enter__(self) -> ActorPool:
        from vision._torch import torch

        if self.jobs > 1:
            self._pool = ProcessPoolExecutor(max_workers=self.jobs, mp_context=multiprocessing.get_context("spawn"),
                                             initializer=_start_worker, initargs=self._args)
        else:
            # The products of a training episode are small (tens of views x hundreds of nodes):
            # a second thread costs more in wake-ups than it computes (measured 0.36 against 0.42 s
            # per episode on 2 shared cores).
            self._threads = torch.get_num_threads()
            torch.set_num_threads(1)
            self._actor = Actor(*self._args)
        return self

    def __exit__(self, *exc: object) -> None:
        if self._pool is not None:
            self._pool.shutdown(cancel_futures=True)
        if self._threads is not None:
            from vision._torch import torch

            torch.set_num_threads(self._threads)

    def play(self, tasks: Sequence[EpisodeTask]) -> Iterator[PlayedEpisode]:
        if self._pool is not None:
            yield from self._pool.map(_play, tasks)
        else:
            assert self._actor is not None, "use ActorPool as a context manager"
            for task in tasks:
                yield self._actor.play(task)
