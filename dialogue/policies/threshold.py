"""The adaptive-threshold MDP (paper section 3.3.1) and its policies FT, RT and RLT (section 5).

The MDP's definitions live here, beside the policies that use them, and the
environments import them (:mod:`dialogue.envs`), never the reverse:
the state key ``curThreshold|levelRel`` (:func:`threshold_key`, :func:`level_rel`),
the actions (:data:`THRESHOLD_ACTIONS`, :func:`move_threshold`) and the local
reward (:func:`threshold_reward`).

All three policies answer ``decide(observation, info) -> "lower" | "keep" | "raise"``
(a dialogue policy answers ``choose(state)``: the two never stand in for each other)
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

import numpy as np

from dialogue.config import Config, ThresholdConfig
from dialogue.policies.sarsa import QTable, load_q_table

__all__ = [
    "THRESHOLD_ACTIONS", "THRESHOLD_FEATURES", "THRESHOLD_MDP", "FixedThreshold", "LearnedThreshold",
    "RuleThreshold", "SIGNALS", "level_rel", "load_threshold_policy", "move_threshold", "threshold_key",
    "threshold_levels", "threshold_policy", "threshold_reward", "threshold_state", "threshold_state_keys",
]

THRESHOLD_ACTIONS: tuple[str, ...] = ("lower", "keep", "raise")
THRESHOLD_FEATURES = ("curThreshold", "levelRel")
THRESHOLD_MDP = "adaptive-threshold"
LEVELS = (-1, 0, 1)


def level_rel(accuracy: float | None) -> int:
    """Eq. (4): the sign of the local accuracy rescaled to [-1, 1] (0 before any bin).

    >>> level_rel(0.75), level_rel(0.5), level_rel(0.25), level_rel(None)
    (1, 0, -1, 0)
    """
    if accuracy is None:
        return 0
    rescaled = 2.0 * accuracy - 1.0
    return 1 if rescaled > 1e-12 else (-1 if rescaled < -1e-12 else 0)


def threshold_key(threshold: float, level: int) -> str:
    """The threshold MDP's state: ``curThreshold|levelRel``.

    >>> threshold_key(0.96, 1)
    '0.96|1'
    """
    return f"{threshold:.2f}|{level}"


#: The optional reliability signals of the threshold state: name -> (upper bounds of the buckets, key prefix).
#: A value falls in the first bucket whose bound it does not exceed; the last bucket is open.
SIGNALS: dict[str, tuple[tuple[float, ...], str]] = {
    "known": ((0, 2, 5, 10), "k"),  # classes the eyes know: 0, 1-2, 3-5, 6-10, more
    "step": ((1, 4, 9, 19), "s"),  # bins played so far: 0-1, 2-4, 5-9, 10-19, more
    "confidence": ((0.5, 0.8, 0.95, 0.999), "c"),  # the last bin's mean object confidence
}


def _bucket(name: str, value: float) -> str:
    bounds, prefix = SIGNALS[name]
    return f"{prefix}{next((i for i, b in enumerate(bounds) if value <= b), len(bounds))}"


def threshold_state(config: ThresholdConfig, threshold: float, accuracy: float | None, *, known: int = 0,
                    step: int = 0, confidence: float | None = None) -> str:
    """The threshold MDP's state key for ``config.state``: ``curThreshold|levelRel[|signal...]``.

    With the paper's two features this is :func:`threshold_key` exactly.

    >>> cfg = ThresholdConfig(state=("curThreshold", "levelRel", "known", "confidence"))
    >>> threshold_state(cfg, 0.96, 0.75, known=4, confidence=1.0)
    '0.96|1|k2|c4'
    """
    parts = [threshold_key(threshold, level_rel(accuracy))]
    values = {"known": known, "step": step, "confidence": 0.0 if confidence is None else confidence}
    parts += [_bucket(name, values[name]) for name in config.state[2:]]
    return "|".join(parts)


def threshold_state_keys(config: ThresholdConfig) -> list[str]:
    """Every key :func:`threshold_state` can give under ``config``."""
    keys = [threshold_key(t, level) for t in threshold_levels(config) for level in LEVELS]
    for name in config.state[2:]:
        bounds, prefix = SIGNALS[name]
        keys = [f"{k}|{prefix}{i}" for k in keys for i in range(len(bounds) + 1)]
    return keys


def threshold_levels(config: ThresholdConfig) -> tuple[float, ...]:
    """Every threshold the MDP can reach from its bounds and step (and the initial and fixed values)."""
    steps = int(round((config.maximum - config.minimum) / config.step))
    values = {round(config.minimum + i * config.step, 6) for i in range(steps + 1)}
    values |= {round(config.initial, 6), round(config.fixed, 6), round(config.maximum, 6)}
    return tuple(sorted(values))


def move_threshold(threshold: float, action: str, config: ThresholdConfig) -> float:
    """Apply ``lower`` / ``keep`` / ``raise``, staying within [minimum, maximum].

    >>> move_threshold(0.9, "lower", ThresholdConfig()), move_threshold(0.9, "raise", ThresholdConfig())
    (0.9, 0.92)
    """
    if action not in THRESHOLD_ACTIONS:
        raise ValueError(f"unknown threshold action {action!r}; actions: {', '.join(THRESHOLD_ACTIONS)}")
    delta = {"lower": -config.step, "keep": 0.0, "raise": config.step}[action]
    if action == "keep":
        return float(threshold)  # the FT baseline's fixed value may lie outside [minimum, maximum]
    return float(np.clip(round(threshold + delta, 6), config.minimum, config.maximum))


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


class FixedThreshold:
    """FT: the threshold never moves from ``value``."""

    name = "FT"

    def __init__(self, value: float = 1.0):
        self.value = value

    def start(self, config: ThresholdConfig) -> float:
        return self.value

    def decide(self, observation: str, info: Mapping[str, Any]) -> str:
        return "keep"


class RuleThreshold:
    """RT: follow the change of local accuracy between the last two bins."""

    name = "RT"

    def start(self, config: ThresholdConfig) -> float:
        return config.initial

    def decide(self, observation: str, info: Mapping[str, Any]) -> str:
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

    def decide(self, observation: str, info: Mapping[str, Any]) -> str:
        if self.table.visits(observation) == 0:
            return "keep"
        return THRESHOLD_ACTIONS[self.table.greedy(observation)]


def load_threshold_policy(path: str | Path, state: tuple[str, ...] | None = None) -> LearnedThreshold:
    """A trained RLT table; with ``state``, refuse one trained on other state features."""
    table, meta = load_q_table(path, THRESHOLD_MDP)
    saved = tuple(meta.get("state_features") or THRESHOLD_FEATURES)
    if state is not None and saved != tuple(state):
        raise ValueError(f"{path}: an RLT trained on the state {list(saved)}, but threshold.state is "
                         f"{list(state)}: retrain it, or set threshold.state to match")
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
        return load_threshold_policy(rlt_path, config.state)
    raise ValueError(f"unknown threshold setting {setting!r}; settings: FT, RT, RLT")
