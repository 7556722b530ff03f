"""Tabular SARSA: finds the optimum of small MDPs, is reproducible, saves readable tables."""

from __future__ import annotations

import json

import numpy as np
import pytest

from dialogue.config import SarsaConfig
from dialogue.policies.sarsa import QTable, Sarsa, load_q_table, save_q_table
from robotio.atomic import FormatError


class Corridor:
    """States 0..n; 'right' moves on, 'left' moves back (not below 0); -1 per step; n is the goal."""

    actions = ("left", "right")

    def __init__(self, n: int = 5):
        self.n = n

    def step(self, s: int, a: int) -> tuple[int, float, bool]:
        s2 = min(self.n, s + 1) if a == 1 else max(0, s - 1)
        return s2, -1.0, s2 == self.n


def run_episode(mdp: Corridor, learner: Sarsa, limit: int = 200) -> float:
    s = 0
    a = learner.select(str(s))
    total = 0.0
    for _ in range(limit):
        s2, r, done = mdp.step(s, a)
        total += r
        if done:
            learner.update(str(s), a, r, None, None)
            break
        a2 = learner.select(str(s2))
        learner.update(str(s), a, r, str(s2), a2)
        s, a = s2, a2
    learner.end_episode()
    return total


def train_corridor(seed: int, episodes: int = 300) -> QTable:
    mdp = Corridor()
    table = QTable(Corridor.actions)
    learner = Sarsa(table, SarsaConfig(learning_rate=0.5), seed=seed)
    for _ in range(episodes):
        run_episode(mdp, learner)
    return table


def test_sarsa_finds_the_shortest_path_of_a_corridor():
    table = train_corridor(seed=1)
    assert [Corridor.actions[table.greedy(str(s))] for s in range(5)] == ["right"] * 5
    # Acting greedily reaches the goal in the optimal 5 steps (return -5).
    s, steps = 0, 0
    while s != 5 and steps < 50:
        s, _, _ = Corridor().step(s, table.greedy(str(s)))
        steps += 1
    assert steps == 5
    # With discount 1, Q(s, right) approaches minus the remaining steps under 10% exploration.
    assert table.value("4", "right") == pytest.approx(-1.0, abs=0.05)
    assert table.value("0", "right") == pytest.approx(-5.0, abs=1.0)


def test_sarsa_prefers_a_sure_reward_to_a_worse_gamble():
    """A: 'safe' pays 1 and ends; 'risky' goes to B, where 'go' pays +3 or -2 (mean 0.5)."""
    rng = np.random.default_rng(5)
    table = QTable(["safe", "risky"])
    learner = Sarsa(table, SarsaConfig(learning_rate=0.2, learning_rate_decay=0.01), seed=0)
    for _ in range(3000):
        a = learner.select("A")
        if a == 0:
            learner.update("A", 0, 1.0, None, None)
        else:
            b = learner.select("B", np.array([True, False]))
            learner.update("A", 1, 0.0, "B", b)
            learner.update("B", b, 3.0 if rng.random() < 0.5 else -2.0, None, None)
        learner.end_episode()
    assert table.greedy("A") == 0
    assert table.value("A", "safe") == pytest.approx(1.0, abs=0.01)
    assert table.value("B", "safe") == pytest.approx(0.5, abs=0.35)


def test_training_is_reproducible_for_a_seed():
    a, b = train_corridor(seed=3, episodes=50), train_corridor(seed=3, episodes=50)
    assert a.to_json() == b.to_json()
    assert train_corridor(seed=4, episodes=50).to_json() != a.to_json()


def test_masked_actions_are_never_chosen():
    learner = Sarsa(QTable(["a", "b", "c"]), SarsaConfig(epsilon=1.0), seed=0)
    picks = {learner.select("s", np.array([False, True, False])) for _ in range(50)}
    assert picks == {1}
    with pytest.raises(ValueError, match="at least one legal"):
        learner.select("s", np.array([False, False, False]))


def test_learning_rate_and_exploration_decay():
    learner = Sarsa(QTable(["a"]), SarsaConfig(learning_rate=0.5, learning_rate_decay=1.0, epsilon_decay=0.5))
    learner.end_episode()
    assert learner.alpha == 0.25 and learner.epsilon == 0.05


def test_saved_table_loads_identically_and_is_readable(tmp_path):
    table = train_corridor(seed=2, episodes=40)
    path = tmp_path / "q.json"
    save_q_table(path, table, "corridor", ["position"], {"episodes": 40, "seed": 2})
    document = json.loads(path.read_text())
    assert document["format"] == "robot-tutor/q-table" and document["version"] == 1
    assert set(document["q"]["0"]) == {"left", "right"}  # {state: {action: value}}
    loaded, meta = load_q_table(path, "corridor")
    assert meta["trained"] == {"episodes": 40, "seed": 2}
    for s in table.states:
        assert np.array_equal(loaded.row(s), table.row(s))
        assert loaded.greedy(s) == table.greedy(s) and loaded.visits(s) == table.visits(s)


def test_bad_table_files_are_refused(tmp_path):
    table = train_corridor(seed=2, episodes=5)
    path = tmp_path / "q.json"
    save_q_table(path, table, "corridor", ["position"], {})
    with pytest.raises(FormatError, match="expected 'dialogue-control'"):
        load_q_table(path, "dialogue-control")
    document = json.loads(path.read_text())
    document["q"]["0"] = {"left": 1.0}
    path.write_text(json.dumps(document))
    with pytest.raises(FormatError, match="has actions"):
        load_q_table(path)
    path.write_text(json.dumps({**document, "version": 9}))
    with pytest.raises(FormatError, match="version 9 is not supported"):
        load_q_table(path)
    path.write_text('{"format": "robot-tutor/q-table", "version": 1, "q": {}')
    with pytest.raises(FormatError, match="corrupt JSON"):
        load_q_table(path)


def test_visit_decay_makes_each_pair_average_its_returns():
    table = QTable(["a", "b"])
    learner = Sarsa(table, SarsaConfig(learning_rate=1.0), seed=0, visit_decay=1.0)  # alpha = 1 / (1 + n)
    for reward in (2.0, 4.0, 9.0):
        learner.update("s", 0, reward, None, None)
    assert table.value("s", "a") == pytest.approx(5.0)  # the mean, not the last return
    plain = QTable(["a", "b"])
    constant = Sarsa(plain, SarsaConfig(learning_rate=1.0), seed=0)
    for reward in (2.0, 4.0, 9.0):
        constant.update("s", 0, reward, None, None)
    assert plain.value("s", "a") == 9.0
    with pytest.raises(ValueError, match="visit_decay"):
        Sarsa(table, SarsaConfig(), visit_decay=-1.0)
