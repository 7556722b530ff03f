"""Monte-Carlo policy iteration for the dialogue-control MDP (issue 18).

Why not SARSA alone: under simulated ASR noise the learner's state (what it heard) stands
for several situations at once, and a one-step bootstrap learns the value of a state from
whatever followed it under an ever-changing, exploring policy. Measured on the shipped
SARSA table at WER 0.2: asking "what is this?" first is worth 2.61 when the learner then acts
well, but the table rated it 1.02, because it had rarely taken it since its early, poor
episodes. Monte-Carlo evaluation has neither bias: it averages whole returns.

One iteration plays ``dialogues`` dialogues with the current policy pi_k; a share
``deviate`` of them has one exploring action: at a turn drawn uniformly from the first
``within`` (so that later turns' states are explored too, not only the opening), the learner
takes the possible action with the fewest returns so far in that state, then follows pi_k to
the end. With ``explore_rare``, a state whose own row still lacks ``min_samples`` returns for a
possible action is explored the same way with that probability (count-based exploring: noise
makes hundreds of rarely heard states). The return from the last exploring action (and from
every turn after it, and from every turn of a dialogue without one) is a sample of
Q^{pi_k}(state, action), added to the state's row and to its coarser rows
(:func:`dialogue.policies.control.backoff_keys`). A turn before it is not counted: its return
is not pi_k's. Each round's returns are weighed with the previous rounds' times ``memory``
(0: every round starts afresh, so no value is older than the policy it describes).

pi_k acts greedily (:func:`dialogue.policies.control.backoff_choice`) on the previous round's
cautious values: the mean return less ``caution`` standard errors (the state's pooled spread
over the action's count), so that an action tried a handful of times is not preferred on the
luck of those few (measured: without it, "listen" at 8.25 from 6 returns beat "ack" at 8.12
from 154); where it has no evidence at all (the first round) it acts at random.

The result is a :class:`dialogue.policies.sarsa.QTable` of the last round's cautious values
(its visits are the return counts), or with ``select`` the round whose greedy policy did best in
held-out dialogues of its own seeds (:func:`held_out_score`): the same readable file, acted on by
:class:`dialogue.policies.control.LearnedDialoguePolicy` with ``backoff``, with no rules
anywhere in training (the learner's coherence masks, ``policies/coherence.yaml``, are rules of
the dialogue, not a policy). Measured over several training seeds: ``policies/README.md``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from dialogue.policies.control import ACTIONS, backoff_choice, backoff_keys
from dialogue.policies.sarsa import QTable

__all__ = ["ReturnStats", "dialogue_levels", "greedy_return", "held_out_score", "monte_carlo_episode",
           "monte_carlo_policy_iteration", "round_sizes"]


@dataclass
class ReturnStats:
    """Per state and action: how many returns, their sum and sum of squares."""

    actions: tuple[str, ...]
    n: dict[str, np.ndarray] = field(default_factory=dict)
    total: dict[str, np.ndarray] = field(default_factory=dict)
    squares: dict[str, np.ndarray] = field(default_factory=dict)

    def add(self, key: str, action: int, value: float) -> None:
        if key not in self.n:
            size = len(self.actions)
            self.n[key], self.total[key], self.squares[key] = np.zeros(size), np.zeros(size), np.zeros(size)
        self.n[key][action] += 1
        self.total[key][action] += value
        self.squares[key][action] += value * value

    def scaled(self, factor: float) -> ReturnStats:
        """These statistics with every return weighted by ``factor`` (0: none kept)."""
        if factor == 0.0:
            return ReturnStats(self.actions)
        return ReturnStats(self.actions, {k: v * factor for k, v in self.n.items()},
                           {k: v * factor for k, v in self.total.items()},
                           {k: v * factor for k, v in self.squares.items()})

    def mean(self, key: str) -> np.ndarray:
        """Mean return per action (NaN where there is none)."""
        n = self.n[key]
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(n > 0, self.total[key] / n, np.nan)

    def variance_of_mean(self, key: str) -> np.ndarray:
        """The squared standard error of each mean: the state's pooled within-action variance over
        the action's count (inf for an untried action; a state of one return counts a variance of 1)."""
        n = self.n[key]
        tried = n > 0
        with np.errstate(invalid="ignore", divide="ignore"):
            within = np.where(tried, self.squares[key] - self.total[key] ** 2 / np.where(tried, n, 1), 0.0)
            dof = n[tried].sum() - tried.sum()
            pooled = max(float(within.sum()), 0.0) / dof if dof > 0 else 1.0
            return np.where(tried, pooled / np.where(tried, n, 1), np.inf)

    def cautious(self, key: str, caution: float) -> np.ndarray:
        """Mean return less ``caution`` standard errors (-inf for an untried action)."""
        mean = self.mean(key)
        tried = ~np.isnan(mean)
        error = np.sqrt(np.where(tried, self.variance_of_mean(key), 0.0))
        return np.where(tried, mean - caution * error, -np.inf)

    def table(self, caution: float, initial: float = 0.0) -> QTable:
        """The cautious values as a Q-table (untried actions read ``initial`` and have no visits)."""
        table = QTable(self.actions, initial)
        table.set_rows({key: (np.where(self.n[key] > 0, self.cautious(key, caution), initial),
                              np.rint(self.n[key]).astype(np.int64)) for key in sorted(self.n)})
        return table


def dialogue_levels(info: Mapping) -> tuple[tuple[str, str], ...]:
    """The dialogue MDP's rows for a step's ``info``: :func:`dialogue.policies.control.backoff_keys`."""
    return backoff_keys(info["state"])


def monte_carlo_episode(env, table: QTable | None, min_samples: int, stats: ReturnStats, rng: np.random.Generator,
                        deviate_at: int | None, discount: float = 1.0,
                        levels: Callable[[Mapping], Sequence[tuple[str, str]]] = dialogue_levels,
                        explore_rare: float = 0.0) -> float:
    """One episode of the policy greedy on ``table`` (:func:`dialogue.policies.control.backoff_choice`
    over ``levels(info)``; random where it has no evidence, or with no table), with the least tried
    action at turn ``deviate_at`` (None: none) and, with probability ``explore_rare``, in a state
    whose own row has fewer than ``min_samples`` returns for a possible action; adds its samples
    from the last such exploring action on to ``stats`` at every level, and returns the episode's
    return."""
    _, info = env.reset()
    steps: list[tuple[tuple[str, ...], int, float]] = []
    first = 0
    while True:
        mask = np.asarray(info["action_mask"], dtype=bool)
        rows = tuple(levels(info))
        own = rows[0][1]
        rare = explore_rare > 0 and (own not in stats.n or bool(np.any(stats.n[own][mask] < min_samples)))
        if len(steps) == deviate_at or (rare and rng.random() < explore_rare):
            action, first = _least_tried(stats, own, mask, rng), len(steps)
        else:
            action, level = backoff_choice(table, rows, mask, min_samples) if table is not None else (0, "untrained")
            if level == "untrained":
                action = int(rng.choice(np.flatnonzero(mask)))  # pi acting at random where it knows nothing
        _, reward, terminated, truncated, info = env.step(action)
        steps.append((tuple(key for _, key in rows), action, float(reward)))
        if terminated or truncated:
            break
    value = 0.0
    for t in range(len(steps) - 1, -1, -1):
        keys, action, reward = steps[t]
        value = reward + discount * value
        if t >= first:
            for key in keys:
                stats.add(key, action, value)
    return value


def greedy_return(env, table: QTable, min_samples: int, seed: int,
                  levels: Callable[[Mapping], Sequence[tuple[str, str]]] = dialogue_levels) -> float:
    """The return of one dialogue played greedily on ``table`` (no exploring) from ``env.reset(seed=seed)``."""
    _, info = env.reset(seed=seed)
    total = 0.0
    while True:
        action, _ = backoff_choice(table, tuple(levels(info)), np.asarray(info["action_mask"], dtype=bool), min_samples)
        _, reward, terminated, truncated, info = env.step(action)
        total += float(reward)
        if terminated or truncated:
            return total


def held_out_score(env, table: QTable, min_samples: int, seeds: Sequence[int], tutors: Sequence | None = None,
                   levels: Callable[[Mapping], Sequence[tuple[str, str]]] = dialogue_levels) -> float:
    """Mean greedy return over the dialogues ``env.reset(seed=s)`` for ``s`` in ``seeds`` (the i-th with
    ``tutors[i % len(tutors)]``); the same dialogues for every table, so tables compare paired.
    ``env``'s random stream is left as it was."""
    saved, tutor = env.np_random, env.tutor
    try:
        total = 0.0
        for i, s in enumerate(seeds):
            if tutors:
                env.tutor = tutors[i % len(tutors)]
            total += greedy_return(env, table, min_samples, int(s), levels)
        return total / len(seeds)
    finally:
        env.np_random, env.tutor = saved, tutor


def _least_tried(stats: ReturnStats, key: str, mask: np.ndarray, rng: np.random.Generator) -> int:
    """The deviation: the possible action with the fewest returns so far in this state (ties at random).

    A uniform draw would leave a rarely reached state's rarely chosen actions with a handful of
    returns each (measured: "what is this?" after a rejection 17 times against 189 for the incumbent),
    and the cautious values then keep the incumbent whatever it is worth.
    """
    legal = np.flatnonzero(mask)
    counts = stats.n[key][legal] if key in stats.n else np.zeros(len(legal))
    fewest = legal[counts == counts.min()]
    return int(fewest[0] if len(fewest) == 1 else rng.choice(fewest))


def round_sizes(total: int, iterations: int, growth: float = 1.0) -> list[int]:
    """``total`` dialogues split over ``iterations`` rounds, each ``growth`` times the one before (whole
    numbers summing to ``total``; growth 1: equal rounds). A later round's policy is better and its
    table is the one kept, so it is where more dialogues buy precision.

    >>> round_sizes(150_000, 6), round_sizes(1000, 3, 2.0)
    ([25000, 25000, 25000, 25000, 25000, 25000], [142, 285, 573])
    """
    if iterations < 1 or total < iterations or growth <= 0:
        raise ValueError(f"need 1 <= iterations <= total and growth > 0, got {iterations}, {total}, {growth}")
    weights = np.asarray([growth ** k for k in range(iterations)], dtype=float)
    sizes = np.maximum(1, np.floor(total * weights / weights.sum())).astype(int)
    sizes[-1] += total - int(sizes.sum())
    return [int(n) for n in sizes]


def monte_carlo_policy_iteration(env, iterations: int, dialogues: int | Sequence[int], *, seed: int = 0, deviate: float = 0.8,
                                 within: int = 4, caution: float = 2.0, min_samples: int = 5, discount: float = 1.0,
                                 memory: float = 0.0, explore_rare: float = 0.0, tutors: Sequence | None = None,
                                 levels: Callable[[Mapping], Sequence[tuple[str, str]]] = dialogue_levels,
                                 actions: Sequence[str] = ACTIONS, select: int = 0, acting_samples: int | None = None,
                                 on_iteration: Callable[[int, ReturnStats, float], None] | None = None,
                                 on_held_out: Callable[[int, float], None] | None = None) -> QTable:
    """``iterations`` rounds of evaluation (``dialogues`` each, or ``dialogues[i]`` in round i:
    :func:`round_sizes`) and improvement, from a random policy.

    With ``tutors``, each dialogue's tutor is drawn from them (the simulated tutor at several
    ASR word error rates), so one policy learns to talk to all of them. ``levels(info)`` names a
    step's rows, finest first (default: the dialogue MDP's backoff; any environment whose
    ``info`` has ``action_mask`` will do). ``on_iteration(i, stats, mean_return)`` is told each
    round's statistics and its dialogues' mean return (with exploring actions).

    With ``select`` > 0 every round's table is also played greedily (acting on rows with
    ``acting_samples`` returns per action, default ``min_samples``) in the same ``select``
    held-out dialogues (:func:`held_out_score`: their own seeds, drawn from ``seed`` apart from
    training's, each tutor in turn), told to ``on_held_out(i, score)``, and the round of the best
    mean return is the result (a later round on a tie): policy iteration under sampling noise
    does not improve every round, and the last round is one draw of it.
    """
    sizes = [int(dialogues)] * iterations if np.ndim(dialogues) == 0 else [int(n) for n in dialogues]
    if iterations < 1 or len(sizes) != iterations or min(sizes) < 1:
        raise ValueError(f"need at least one iteration of at least one dialogue, got {iterations} x {dialogues}")
    if not 0.0 <= deviate <= 1.0 or within < 1:
        raise ValueError(f"the deviating share must lie in [0, 1] and within be at least 1, got {deviate}, {within}")
    training, held = np.random.SeedSequence(seed).spawn(2)
    rng = np.random.default_rng(training)
    if not 0.0 <= memory < 1.0:
        raise ValueError(f"memory (the weight of the previous round's returns) must lie in [0, 1), got {memory}")
    if select < 0:
        raise ValueError(f"select (held-out dialogues per round) must be at least 0, got {select}")
    held_out = np.random.default_rng(held).integers(2**63, size=select)
    acting = min_samples if acting_samples is None else acting_samples
    best: tuple[float, QTable] | None = None
    table: QTable | None = None
    stats = ReturnStats(tuple(actions))
    for iteration in range(iterations):
        stats = stats.scaled(memory)
        total = 0.0
        for _ in range(sizes[iteration]):
            if tutors:
                env.tutor = tutors[int(rng.integers(len(tutors)))]
            at = int(rng.integers(within)) if rng.random() < deviate else None
            total += monte_carlo_episode(env, table, min_samples, stats, rng, at, discount, levels, explore_rare)
        if on_iteration is not None:
            on_iteration(iteration, stats, total / sizes[iteration])
        table = stats.table(caution)
        if select:
            score = held_out_score(env, table, acting, held_out, tutors, levels)
            if on_held_out is not None:
                on_held_out(iteration, score)
            if best is None or score >= best[0]:
                best = (score, table)
    return table if best is None else best[1]
