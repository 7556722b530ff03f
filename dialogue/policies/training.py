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

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from dialogue.config import Config
from dialogue.envs import (
    THRESHOLD_ACTIONS,
    DialogueEnv,
    ThresholdEnv,
    WorldObject,
    run_threshold_episode,
)
from dialogue.perception import Perceiver
from dialogue.policies.control import ACTIONS
from dialogue.policies.sarsa import QTable, Sarsa
from robotio.progress import progress

__all__ = ["EpisodeSummary", "TrainingResult", "train_dialogue_policy", "train_policies"]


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


def train_policies(objects: Sequence[WorldObject], make_perceiver: Callable[[], Perceiver], tutor,
                   config: Config, episodes: int, seed: int = 0,
                   on_episode: Callable[[EpisodeSummary, TrainingResult], None] | None = None,
                   show_progress: bool | None = False) -> TrainingResult:
    """Learn the dialogue and threshold Q-tables together; reproducible for a given seed.

    ``on_episode(summary, result)`` is called after every episode with the tables so far
    (the ``train`` verb writes checkpoints from it).
    """
    if episodes < 1:
        raise ValueError(f"need at least one training episode, got {episodes}")
    seeds = np.random.SeedSequence(seed).spawn(4)
    dialogue_table = QTable(ACTIONS, config.sarsa.initial_q)
    threshold_table = QTable(THRESHOLD_ACTIONS, config.sarsa.initial_q)
    dialogue_learner = Sarsa(dialogue_table, config.sarsa, np.random.default_rng(seeds[0]))
    # the threshold MDP has its own decay: a few noisy steps per episode, where the dialogue
    # MDP sees about a hundred dialogues per episode
    threshold_sarsa = config.sarsa.model_copy(update={"learning_rate_decay": config.threshold.learning_rate_decay})
    threshold_learner = Sarsa(threshold_table, threshold_sarsa, np.random.default_rng(seeds[1]))
    dialogue_env = DialogueEnv(tutor, config, seed=int(seeds[2].generate_state(1)[0]))
    world = ThresholdEnv(objects, make_perceiver, dialogue_env, config, learner=dialogue_learner,
                         seed=int(seeds[3].generate_state(1)[0]))
    result = TrainingResult(dialogue_table, threshold_table)
    for episode in progress(range(episodes), total=episodes, desc="training", unit="episode",
                            enabled=show_progress):
        bins = run_threshold_episode(world, learner=threshold_learner)
        summary = EpisodeSummary(episode, bins[-1].cumulative_cost, float(np.mean([b.accuracy for b in bins])),
                                 bins[-1].threshold, sum(b.trusted for b in bins))
        result.episodes.append(summary)
        if on_episode is not None:
            on_episode(summary, result)
    return result


def train_dialogue_policy(env: DialogueEnv, dialogues: int, config: Config, seed: int = 0) -> QTable:
    """Learn the dialogue Q-table alone, on objects drawn by ``env``'s own source (for tests and studies)."""
    from dialogue.envs import run_dialogue

    table = QTable(ACTIONS, config.sarsa.initial_q)
    learner = Sarsa(table, config.sarsa, seed)
    for _ in range(dialogues):
        if env.objects is None:
            raise ValueError("train_dialogue_policy needs a DialogueEnv with an objects source")
        state, truth = env.objects(env.np_random)
        run_dialogue(env, {"state": state, "truth": truth}, learner=learner)
    return table
