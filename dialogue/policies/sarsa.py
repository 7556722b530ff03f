"""Tabular SARSA with epsilon-greedy exploration, and Q-tables saved as readable JSON.

Both of the paper's policies (section 3.3) are learned with SARSA, exploration
0.1 and discount 1. States are strings (each MDP documents its key), actions
are a fixed, named list, so a saved table reads as ``{state: {action: value}}``
and can be inspected, diffed and edited by hand. Files are versioned and
written atomically (:func:`robotio.write_versioned_json`); never pickle.

>>> table = QTable(["left", "right"])
>>> learner = Sarsa(table, SarsaConfig(epsilon=0.0), seed=0)
>>> learner.update("s", 1, 1.0, None, None)   # terminal step: Q += alpha * (r - Q)
>>> round(table.value("s", "right"), 3), table.greedy("s")
(0.1, 1)
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from dialogue.config import SarsaConfig
from robotio.atomic import FormatError, read_versioned_json, write_versioned_json

__all__ = ["QTable", "Sarsa", "load_q_table", "save_q_table"]

FORMAT = "robot-tutor/q-table"
#: A table acted on by its own state's row.
VERSION = 1
#: A table with an ``acting`` section: how its rows are read (coarser rows a rare state backs off to,
#: :func:`dialogue.policies.control.backoff_choice`). A build that knows only version 1 refuses it
#: rather than acting on part of it.
ACTING_VERSION = 2


class QTable:
    """Action values for string states over a fixed list of named actions.

    Rows are created on first update; an unseen state reads ``initial`` for every
    action and has zero visits (callers use that to fall back to a rule).
    """

    def __init__(self, actions: Sequence[str], initial: float = 0.0):
        if len(set(actions)) != len(actions) or not actions:
            raise ValueError(f"actions must be a non-empty list of distinct names, got {list(actions)}")
        self.actions: tuple[str, ...] = tuple(actions)
        self.initial = float(initial)
        self._index = {a: i for i, a in enumerate(self.actions)}
        self._q: dict[str, np.ndarray] = {}
        self._visits: dict[str, np.ndarray] = {}
        #: what acting on the table decided (:func:`dialogue.policies.control.backoff_choice`);
        #: emptied at every change of a value or a count
        self.decisions: dict = {}

    def __len__(self) -> int:
        return len(self._q)

    def __contains__(self, state: str) -> bool:
        return state in self._q

    @property
    def states(self) -> list[str]:
        return sorted(self._q)

    def index(self, action: str) -> int:
        try:
            return self._index[action]
        except KeyError:
            raise ValueError(f"unknown action {action!r}; actions: {', '.join(self.actions)}") from None

    def row(self, state: str) -> np.ndarray:
        """The action values of ``state`` (a copy for unseen states)."""
        row = self._q.get(state)
        return row if row is not None else np.full(len(self.actions), self.initial)

    def value(self, state: str, action: str | int) -> float:
        i = action if isinstance(action, int) else self.index(action)
        return float(self.row(state)[i])

    def visits(self, state: str) -> int:
        """How many updates ``state`` received in training (all actions)."""
        v = self._visits.get(state)
        return int(v.sum()) if v is not None else 0

    def visit_counts(self, state: str) -> np.ndarray:
        """Updates per action of ``state`` (zeros for an unseen state)."""
        v = self._visits.get(state)
        return v.copy() if v is not None else np.zeros(len(self.actions), dtype=np.int64)

    def add(self, state: str, action: int, delta: float) -> None:
        if state not in self._q:
            self._q[state] = np.full(len(self.actions), self.initial)
            self._visits[state] = np.zeros(len(self.actions), dtype=np.int64)
        self._q[state][action] += delta
        self._visits[state][action] += 1
        if self.decisions:
            self.decisions.clear()

    def set_rows(self, rows: Mapping[str, tuple[np.ndarray, np.ndarray]]) -> None:
        """Set whole rows: ``{state: (values, visit counts)}`` (a Monte-Carlo table's means and sample counts)."""
        for state, (values, counts) in rows.items():
            values, counts = np.asarray(values, dtype=float), np.asarray(counts, dtype=np.int64)
            if values.shape != (len(self.actions),) or counts.shape != values.shape:
                raise ValueError(f"state {state!r}: a row needs {len(self.actions)} values and visit counts")
            self._q[state], self._visits[state] = values.copy(), counts.copy()
        self.decisions.clear()

    def greedy(self, state: str, mask: np.ndarray | None = None) -> int:
        """The best legal action; ties go to the first listed, so acting is deterministic."""
        values = np.where(_mask(mask, len(self.actions)), self.row(state), -np.inf)
        return int(np.argmax(values))

    def to_json(self) -> dict[str, Any]:
        return {
            "actions": list(self.actions),
            "initial": self.initial,
            "q": {s: {a: float(v) for a, v in zip(self.actions, self._q[s], strict=True)}
                  for s in self.states},
            "visits": {s: {a: int(n) for a, n in zip(self.actions, self._visits[s], strict=True)}
                       for s in self.states},
        }

    @classmethod
    def from_json(cls, data: Mapping[str, Any], where: str = "q-table") -> QTable:
        try:
            table = cls(list(data["actions"]), float(data.get("initial", 0.0)))
            for state, values in data["q"].items():
                if set(values) != set(table.actions):
                    raise FormatError(f"{where}: state {state!r} has actions {sorted(values)}, "
                                      f"expected {sorted(table.actions)}")
                row = np.array([float(values[a]) for a in table.actions])
                if not np.all(np.isfinite(row)):
                    raise FormatError(f"{where}: state {state!r} has a non-finite value")
                table._q[str(state)] = row
                counts = data.get("visits", {}).get(state, {})
                table._visits[str(state)] = np.array([int(counts.get(a, 0)) for a in table.actions],
                                                     dtype=np.int64)
        except (KeyError, TypeError, AttributeError, ValueError) as exc:
            if isinstance(exc, FormatError):
                raise
            raise FormatError(f"{where}: malformed Q-table ({type(exc).__name__}: {exc})") from None
        return table


def _mask(mask: np.ndarray | None, n: int) -> np.ndarray:
    if mask is None:
        return np.ones(n, dtype=bool)
    mask = np.asarray(mask, dtype=bool)
    if mask.shape != (n,) or not mask.any():
        raise ValueError(f"an action mask needs {n} entries with at least one legal action")
    return mask


class Sarsa:
    """On-policy TD control: ``Q(s,a) += alpha * (r + gamma * Q(s',a') - Q(s,a))``.

    ``alpha_t = learning_rate / (1 + learning_rate_decay * t)`` and epsilon is
    multiplied by ``epsilon_decay`` after each episode ``t``. With ``visit_decay`` the
    step of a pair also shrinks with its own updates ``n``: ``alpha_t / (1 + visit_decay * n)``,
    so a pair updated thousands of times averages that many returns (near-equal actions
    are then told apart by their values, not by the last few episodes' luck), while a
    rare one still moves. Exploration draws from the learner's own seeded generator, so
    a run is reproducible.
    """

    def __init__(self, table: QTable, config: SarsaConfig, seed: int | np.random.Generator | None = 0,
                 visit_decay: float = 0.0):
        if visit_decay < 0:
            raise ValueError(f"visit_decay must be at least 0, got {visit_decay}")
        self.table = table
        self.config = config
        self.visit_decay = visit_decay
        self.rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        self.episodes = 0
        self.epsilon = config.epsilon

    @property
    def alpha(self) -> float:
        return self.config.learning_rate / (1.0 + self.config.learning_rate_decay * self.episodes)

    def select(self, state: str, mask: np.ndarray | None = None) -> int:
        """Epsilon-greedy over the legal actions; greedy ties are broken at random."""
        legal = np.flatnonzero(_mask(mask, len(self.table.actions)))
        if self.rng.random() < self.epsilon:
            return int(self.rng.choice(legal))
        row = self.table.row(state)[legal]
        best = legal[np.flatnonzero(row == row.max())]
        return int(best[0] if len(best) == 1 else self.rng.choice(best))

    def update(self, state: str, action: int, reward: float, next_state: str | None,
               next_action: int | None) -> None:
        """One SARSA backup; ``next_state=None`` marks the end of the episode."""
        target = reward
        if next_state is not None and next_action is not None:
            target += self.config.discount * self.table.value(next_state, next_action)
        alpha = self.alpha
        if self.visit_decay:
            alpha /= 1.0 + self.visit_decay * float(self.table.visit_counts(state)[action])
        self.table.add(state, action, alpha * (target - self.table.value(state, action)))

    def end_episode(self) -> None:
        self.episodes += 1
        self.epsilon *= self.config.epsilon_decay


def save_q_table(path: str | Path, table: QTable, mdp: str, state_features: Iterable[str],
                 trained: Mapping[str, Any], acting: Mapping[str, Any] | None = None) -> None:
    """Write ``table`` with what it is for: the MDP, its state key, how it was trained, and
    (``acting``, format version 2) how its rows are read."""
    document = {"mdp": mdp, "state_features": list(state_features), "trained": dict(trained)}
    if acting is not None:
        document["acting"] = dict(acting)
    write_versioned_json(path, FORMAT, VERSION if acting is None else ACTING_VERSION, document | table.to_json())


def load_q_table(path: str | Path, mdp: str | None = None) -> tuple[QTable, dict[str, Any]]:
    """Read a Q-table file; with ``mdp`` given, refuse a table trained for another MDP.

    ``meta["acting"]`` is the version 2 file's acting section (None for version 1).
    """
    document = read_versioned_json(path, FORMAT, {VERSION, ACTING_VERSION})
    if mdp is not None and document.get("mdp") != mdp:
        raise FormatError(f"{path}: a Q-table for MDP {document.get('mdp')!r}, expected {mdp!r}")
    acting = document.get("acting")
    if (document.get("version") == ACTING_VERSION) != isinstance(acting, dict):
        raise FormatError(f"{path}: a version {ACTING_VERSION} Q-table, and only it, has an 'acting' object")
    meta = {k: document.get(k) for k in ("mdp", "state_features", "trained", "acting")}
    return QTable.from_json(document, where=str(path)), meta
