"""Policies of the adaptive-threshold MDP: FT, RT and RLT (paper section 5).

All three answer ``choose(observation, info) -> "lower" | "keep" | "raise"``
once per bin, where ``info["accuracies"]`` lists the local accuracy of every
bin played so far, and ``start(config) -> threshold`` at the start of an episode.

* FT, fixed threshold: always ``keep``, and the episode starts at the fixed value
  (1.0: the classifier's confidence never exceeds it, so the learner always asks);
* RT, rule-based: lower by one step when the local accuracy rose from the
  previous bin, raise it when it fell, keep it otherwise;
* RLT, learned: greedy on a SARSA Q-table over ``curThreshold|levelRel``;
  states training never reached keep the threshold.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from dialogue.config import ThresholdConfig
from dialogue.envs import THRESHOLD_ACTIONS, THRESHOLD_MDP
from dialogue.policies.sarsa import QTable, load_q_table

__all__ = ["FixedThreshold", "LearnedThreshold", "RuleThreshold", "load_threshold_policy", "threshold_policy"]


class FixedThreshold:
    """FT: the threshold never moves from ``value``."""

    name = "FT"

    def __init__(self, value: float = 1.0):
        self.value = value

    def start(self, config: ThresholdConfig) -> float:
        return self.value

    def choose(self, observation: str, info: Mapping[str, Any]) -> str:
        return "keep"


class RuleThreshold:
    """RT: follow the change of local accuracy between the last two bins."""

    name = "RT"

    def start(self, config: ThresholdConfig) -> float:
        return config.initial

    def choose(self, observation: str, info: Mapping[str, Any]) -> str:
        accuracies = info.get("accuracies") or []
        if len(accuracies) < 2:
            return "keep"
        delta = accuracies[-1] - accuracies[-2]
        return "lower" if delta > 0 else ("raise" if delta < 0 else "keep")


class LearnedThreshold:
    """RLT: greedy on a learned Q-table; unseen states keep the threshold."""

    name = "RLT"

    def __init__(self, table: QTable):
        if tuple(table.actions) != THRESHOLD_ACTIONS:
            raise ValueError(f"a threshold Q-table must have the actions {list(THRESHOLD_ACTIONS)}, "
                             f"got {list(table.actions)}")
        self.table = table

    def start(self, config: ThresholdConfig) -> float:
        return config.initial

    def choose(self, observation: str, info: Mapping[str, Any]) -> str:
        if self.table.visits(observation) == 0:
            return "keep"
        return THRESHOLD_ACTIONS[self.table.greedy(observation)]


def load_threshold_policy(path: str | Path) -> LearnedThreshold:
    table, _ = load_q_table(path, THRESHOLD_MDP)
    return LearnedThreshold(table)


def threshold_policy(setting: str, config: ThresholdConfig, rlt_path: str | Path | None = None):
    """The policy of a setting name: ``FT``, ``RT`` or ``RLT`` (RLT needs its Q-table file)."""
    if setting == "FT":
        return FixedThreshold(config.fixed)
    if setting == "RT":
        return RuleThreshold()
    if setting == "RLT":
        if rlt_path is None:
            raise ValueError("the RLT setting needs a trained threshold Q-table")
        return load_threshold_policy(rlt_path)
    raise ValueError(f"unknown threshold setting {setting!r}; settings: FT, RT, RLT")
