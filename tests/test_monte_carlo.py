"""Monte-Carlo policy iteration (dialogue.monte_carlo) and the backed-off dialogue table it writes."""

from __future__ import annotations

import json

import numpy as np
import pytest

from dialogue.acts import parse_acts
from dialogue.config import Config, CostConfig
from dialogue.corpus import load_corpus
from dialogue.envs import DialogueEnv
from dialogue.monte_carlo import ReturnStats, monte_carlo_policy_iteration, round_sizes
from dialogue.perception import Perception
from dialogue.policies.control import (
    ACTIONS,
    BACKOFF_LEVELS,
    MDP_NAME,
    STATE_FEATURES,
    LearnedDialoguePolicy,
    backoff_choice,
    backoff_keys,
    load_dialogue_policy,
)
from dialogue.policies.rules import load_rules
from dialogue.policies.sarsa import QTable, save_q_table
from dialogue.policy_study import object_source
from dialogue.simulator import NgramTutor, TutorSimulator
from dialogue.state import observe_learner, observe_tutor, start_object
from robotio.atomic import FormatError

CONFIG = Config()
RULES = load_rules(CONFIG.paths.resolve("policies") / "rules.yaml")


class AskFirst:
    """From "S", "guess" pays 1 and ends; "ask" leads to "T", where "answer" pays 3 and three
    other actions pay -10. Under a random continuation asking looks bad (-6.75); it is worth 3
    once the learner answers well, which a value older than its policy would miss."""

    actions = ("guess", "ask", "answer", "mumble", "stall", "wander")

    def reset(self):
        return 0, {"key": "S", "action_mask": np.array([True, True, False, False, False, False])}

    def step(self, action):
        if action == 0:
            return 0, 1.0, True, False, {"key": "end", "action_mask": np.ones(6, dtype=bool)}
        if action == 1:
            return 0, 0.0, False, False, {"key": "T", "action_mask": np.array([False, False, True, True, True, True])}
        return 0, 3.0 if action == 2 else -10.0, True, False, {"key": "end", "action_mask": np.ones(6, dtype=bool)}


def only_key(info):
    return (("state", info["key"]),)


def iterate(rounds):
    return monte_carlo_policy_iteration(AskFirst(), rounds, 300, seed=1, caution=1.0, min_samples=5, levels=only_key,
                                        actions=AskFirst.actions)


def test_policy_iteration_values_each_action_under_the_policy_it_improves():
    first = iterate(1)  # the random policy's values: asking looks worse than guessing
    assert first.value("S", "ask") < first.value("S", "guess")
    table = iterate(3)
    assert table.greedy("S", np.array([True, True, False, False, False, False])) == 1
    assert table.greedy("T", np.array([False, False, True, True, True, True])) == 2
    assert table.value("S", "ask") == pytest.approx(3.0, abs=0.5)  # cautious, yet a sure 3
    assert iterate(3).to_json() == table.to_json()


def test_return_statistics_and_their_cautious_values():
    stats = ReturnStats(("x", "y"))
    for value in (2.0, 4.0, 6.0):
        stats.add("s", 0, value)
    stats.add("s", 1, 9.0)
    assert stats.mean("s")[0] == pytest.approx(4.0) and stats.mean("s")[1] == pytest.approx(9.0)
    # pooled variance 8/2 = 4: the single return of "y" has a standard error of 2, "x" one of 2/sqrt(3)
    assert stats.cautious("s", 1.0) == pytest.approx([4.0 - 2 / np.sqrt(3), 7.0])
    table = stats.table(caution=1.0)
    assert table.visit_counts("s").tolist() == [3, 1]


def state_after(tutor, confidence=0.7, learner="polar(obj=lemon)"):
    s = observe_learner(start_object("o", Perception("lemon", confidence), 1.0), parse_acts(learner))
    return observe_tutor(s, parse_acts(tutor), CostConfig())


def test_a_misheard_turn_backs_off_to_its_act_names_then_to_nothing():
    s = state_after("inform(obj=lime); reject(obj=lemon)")
    assert backoff_keys(s) == (("state", "1|inform(obj); reject(obj)|C|taught"),
                               ("acts", "1|inform+reject|C|taught"), ("each act", "1|has:inform|C|taught"),
                               ("each act", "1|has:reject|C|taught"), ("question", "1|q:none|C|taught"),
                               ("bare", "1|*|C|taught"))
    assert [level for level, _ in backoff_keys(state_after("ack()"))] == ["state", "each act", "question", "bare"]
    # a table trained without the question level reads its rows without it
    old = ("state", "acts", "each act", "bare")
    assert [level for level, _ in backoff_keys(s, old)] == ["state", "acts", "each act", "each act", "bare"]
    assert [level for level, _ in backoff_keys(start_object("o", Perception("lemon", 0.7), 1.0))] == ["state", "bare"]


def test_a_rare_state_is_decided_by_the_coarser_row_until_every_action_has_evidence():
    s = state_after("inform(obj=lime); reject(obj=lemon)")
    (_, full), (_, acts), (_, has_inform), (_, has_reject), (_, question), (_, bare) = backoff_keys(s)
    table = QTable(ACTIONS)
    # wh, polar, dont_know, ack, listen, inform: a lucky 9.0 for polar from three returns in the state's own row
    table.set_rows({full: ([1.0, 9.0, 0.0, 5.0, 1.0, 0.0], [40, 3, 40, 40, 40, 40]),
                    acts: ([1.0, 2.0, 0.0, 8.0, 1.0, 0.0], [60] * 6),
                    # each act: "ack" is fine after an inform, poor after a reject; "wh" middling after both
                    has_inform: ([4.0, 0.0, 0.0, 9.0, 0.0, 0.0], [70] * 6),
                    has_reject: ([3.0, 0.0, 0.0, 1.0, 0.0, 0.0], [75] * 6),
                    question: ([0.0, 0.0, 6.0, 0.0, 0.0, 0.0], [85] * 6),
                    bare: ([0.0, 0.0, 0.0, 0.0, 7.0, 0.0], [90] * 6)})
    levels = backoff_keys(s)
    every = np.ones(len(ACTIONS), dtype=bool)
    assert backoff_choice(table, levels, every, min_samples=20) == (ACTIONS.index("ack"), "acts")
    assert backoff_choice(table, levels, every, min_samples=3) == (ACTIONS.index("polar"), "state")
    assert backoff_choice(table, levels, every, min_samples=65) == (ACTIONS.index("wh"), "each act")
    assert backoff_choice(table, levels, every, min_samples=80) == (ACTIONS.index("dont_know"), "question")
    assert backoff_choice(table, levels, every, min_samples=88) == (ACTIONS.index("listen"), "bare")
    assert backoff_choice(QTable(ACTIONS), levels, every, 3)[1] == "untrained"
    assert LearnedDialoguePolicy(table, backoff=20).decide(s) == ("ack", "learned")
    # a backed-off table is the policy on its own: a fallback decides only where training saw nothing
    assert LearnedDialoguePolicy(table, RULES, backoff=20).decide(s) == ("ack", "learned")
    assert LearnedDialoguePolicy(QTable(ACTIONS), RULES, backoff=20).decide(s) == (RULES.choose(s), "rules")


def test_a_backed_off_table_saves_its_acting_rule_and_loads_to_act_identically(tmp_path):
    s = state_after("inform(obj=lime); reject(obj=lemon)")
    table = QTable(ACTIONS)
    table.set_rows({key: (np.arange(len(ACTIONS), dtype=float), np.full(len(ACTIONS), 30)) for _, key in backoff_keys(s)})
    assert list(BACKOFF_LEVELS) == ["state", "acts", "each act", "question", "bare"]
    path = tmp_path / "dialogue.json"
    save_q_table(path, table, MDP_NAME, STATE_FEATURES, {"method": "monte-carlo"},
                 {"backoff": list(BACKOFF_LEVELS), "min_samples": 20})
    document = json.loads(path.read_text())
    assert document["version"] == 2 and document["acting"]["min_samples"] == 20
    loaded = load_dialogue_policy(path)
    assert loaded.backoff == 20 and loaded.choose(s) == LearnedDialoguePolicy(table, backoff=20).choose(s)
    # a table of issue 18's second pass (no question level) loads and reads its rows as it was trained
    second_pass = ["state", "acts", "each act", "bare"]
    path.write_text(json.dumps(document | {"acting": {"backoff": second_pass, "min_samples": 20}}))
    old = load_dialogue_policy(path)
    assert old.levels == tuple(second_pass) and old.choose(s) == "inform"
    table.set_rows({question: (np.eye(len(ACTIONS))[ACTIONS.index("dont_know")], np.full(len(ACTIONS), 30))
                    for level, question in backoff_keys(s) if level == "question"})
    table.set_rows({key: (np.zeros(len(ACTIONS)), np.zeros(len(ACTIONS), dtype=np.int64))
                    for level, key in backoff_keys(s) if level not in ("question", "bare")})
    assert LearnedDialoguePolicy(table, backoff=20).decide(s) == ("dont_know", "learned")  # the question row
    assert LearnedDialoguePolicy(table, backoff=20, levels=tuple(second_pass)).decide(s) == ("inform", "learned")
    path.write_text(json.dumps(document | {"acting": {"backoff": ["state"], "min_samples": 20}}))
    with pytest.raises(FormatError, match="dialogue.json: 'acting' must be"):
        load_dialogue_policy(path)
    path.write_text(json.dumps({k: v for k, v in document.items() if k != "acting"}))
    with pytest.raises(FormatError, match="only it, has an 'acting' object"):
        load_dialogue_policy(path)


def test_policy_iteration_on_the_dialogue_mdp_learns_to_ask_when_unsure_and_guess_when_fairly_sure():
    """The one real-component test: the coherent n-gram tutor, the robot's own engine, three rounds."""
    corpus = load_corpus()
    tutor = TutorSimulator(NgramTutor.fit(corpus.dialogues, 3, ["obj"]))
    env = DialogueEnv(tutor, CONFIG, object_source(sorted(corpus.values("obj")), CONFIG), seed=0)
    table = monte_carlo_policy_iteration(env, 3, 500, seed=0, caution=1.0, min_samples=20)
    policy = LearnedDialoguePolicy(table, backoff=20)
    unsure, fairly_sure = (start_object("o", Perception("lemon", c), 1.0) for c in (0.2, 0.8))
    assert policy.decide(unsure) == ("wh", "learned")  # no wild guess below 0.5
    assert policy.decide(fairly_sure) == ("polar", "learned")  # a guess is cheaper than being told
    assert policy.choose(state_after("ack()")) == "ack"  # the guess was confirmed: settle it


def test_held_out_selection_keeps_the_round_of_the_best_greedy_return_and_leaves_training_as_it_was(monkeypatch):
    import dialogue.monte_carlo as mc

    corpus = load_corpus()
    tutor = TutorSimulator(NgramTutor.fit(corpus.dialogues, 3, ["obj"]))

    def train(rounds, select=0, scores=None):
        env = DialogueEnv(tutor, CONFIG, object_source(sorted(corpus.values("obj")), CONFIG), seed=0)
        return monte_carlo_policy_iteration(env, rounds, [150, 150, 300][:rounds], seed=4, caution=1.0, min_samples=5,
                                            select=select, acting_samples=3,
                                            on_held_out=None if scores is None else lambda i, v: scores.append(v))

    scores: list[float] = []
    train(3, select=60, scores=scores)  # real held-out play: one greedy mean return a round
    assert len(scores) == 3 and len(set(scores)) > 1 and all(-30 < v < 10 for v in scores)
    # the kept table is the best round's (a later one on a tie), and the held-out dialogues draw
    # from their own seeds: it is that round's table of a run without them
    for scripted, best in (([1.0, 3.0, 2.0], 1), ([2.0, 1.0, 2.0], 2), ([5.0, 1.0, 2.0], 0)):
        told = iter(scripted)
        monkeypatch.setattr(mc, "held_out_score", lambda *args, told=told, **kw: next(told))
        assert train(3, select=60).to_json() == train(best + 1).to_json()
    with pytest.raises(ValueError, match="select"):
        train(1, select=-1)


def test_round_sizes_grow_and_sum_to_the_dialogues_asked_for():
    assert round_sizes(150_000, 6) == [25_000] * 6
    sizes = round_sizes(150_000, 6, 1.5)
    assert sum(sizes) == 150_000 and all(b > a for a, b in zip(sizes, sizes[1:], strict=False))
    with pytest.raises(ValueError, match="iterations"):
        round_sizes(3, 4)
