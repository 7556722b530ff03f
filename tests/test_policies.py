"""Threshold policies (FT, RT, RLT), the hand-written rules, and what the trained dialogue policy does."""

from __future__ import annotations

import numpy as np
import pytest

from dialogue.acts import parse_acts
from dialogue.config import Config, CostConfig, ThresholdConfig
from dialogue.corpus import load_corpus
from dialogue.envs import DialogueEnv, ThresholdEnv, run_dialogue, run_threshold_episode
from dialogue.manager import DialogueManager
from dialogue.perception import Perception
from dialogue.policies.control import (
    ACTIONS,
    MDP_NAME,
    STATE_FEATURES,
    LearnedDialoguePolicy,
    action_mask,
    load_dialogue_policy,
    state_key,
)
from dialogue.policies.rules import load_rules
from dialogue.policies.sarsa import QTable, load_q_table, save_q_table
from dialogue.policies.threshold import (
    THRESHOLD_ACTIONS,
    THRESHOLD_MDP,
    FixedThreshold,
    LearnedThreshold,
    RuleThreshold,
    load_threshold_policy,
    threshold_key,
    threshold_policy,
    threshold_state,
)
from dialogue.simulator import NgramTutor, TutorSimulator
from dialogue.state import observe_learner, observe_tutor, start_object
from dialogue.training import train_dialogue_policy
from robotio.yamlfile import YamlError

CONFIG = Config()
#: the paper's printed threshold state (the default adds the last bin's confidence)
PRINTED = ThresholdConfig(state=("curThreshold", "levelRel"))
POLICIES = CONFIG.paths.resolve("policies")
RULES = load_rules(POLICIES / "rules.yaml")
CORPUS = load_corpus()
VALUES = sorted(CORPUS.values("obj"))


def state(confidence, label="lemon", threshold=1.0, tutor=None, learner=None):
    s = start_object("o", Perception(label, confidence), threshold)
    if learner:
        s = observe_learner(s, parse_acts(learner))
    if tutor is not None:
        s = observe_tutor(s, parse_acts(tutor), CostConfig())
    return s


# ----------------------------------------------------------------------------- threshold policies


def decide(policy, observation, info):
    """A threshold policy's action for one bin."""
    return policy.decide(observation, info)


def test_fixed_threshold_never_moves():
    ft = FixedThreshold(1.0)
    assert ft.start(ThresholdConfig()) == 1.0
    assert {decide(ft, "1.00|1", {"accuracies": a}) for a in ([0.2, 0.9], [0.9, 0.2])} == {"keep"}


@pytest.mark.parametrize(("accuracies", "action"), [
    ([], "keep"), ([0.5], "keep"), ([0.5, 0.75], "lower"), ([0.75, 0.5], "raise"), ([0.5, 0.5], "keep"),
])
def test_rule_threshold_follows_the_change_of_local_accuracy(accuracies, action):
    assert decide(RuleThreshold(), "1.00|1", {"accuracies": accuracies}) == action


def test_learned_threshold_is_greedy_and_keeps_in_unseen_states():
    table = QTable(THRESHOLD_ACTIONS)
    table.add("0.96|1", THRESHOLD_ACTIONS.index("lower"), 1.0)
    rlt = LearnedThreshold(table)
    assert decide(rlt, "0.96|1", {}) == "lower" and decide(rlt, "0.92|-1", {}) == "keep"
    with pytest.raises(ValueError, match="needs a trained"):
        threshold_policy("RLT", ThresholdConfig())
    with pytest.raises(ValueError, match="unknown threshold setting"):
        threshold_policy("XT", ThresholdConfig())


def threshold_table(choices):
    """A threshold Q-table that prefers ``choices[state]`` in each listed state (and has seen no other)."""
    table = QTable(THRESHOLD_ACTIONS)
    for key, action in choices.items():
        for other in THRESHOLD_ACTIONS:
            table.add(key, THRESHOLD_ACTIONS.index(other), 1.0 if other == action else -1.0)
    return table


def thresholds_over_a_pass(policy, seed=0):
    """The threshold of every bin of one pass over a small stub world (12 object sessions, bins of 2),
    on the paper's printed state (the tables below are keyed by it)."""
    from stub_perception import FixedPerceiver, gaussian_world

    config = CONFIG.model_copy(update={"threshold": PRINTED})
    env = ThresholdEnv(gaussian_world(classes=3, instances=6, seed=seed), lambda seed: FixedPerceiver("class0", 0.7),
                       TutorSimulator(NgramTutor.fit(CORPUS.dialogues, 3, ["obj"])), DialogueManager(RULES, config),
                       config, bin_size=2, repeats=2, seed=seed)
    return [round(b.threshold, 4) for b in run_threshold_episode(env, policy=policy, seed=seed)]


def test_learned_threshold_steers_an_episode_by_its_table():
    """Whatever the bins' accuracy, an RLT that always lowers walks down by steps and stops at the floor."""
    lower_everywhere = {threshold_key(t, level): "lower" for t in (0.90, 0.92, 0.94, 0.96, 0.98, 1.00)
                        for level in (-1, 0, 1)}
    assert thresholds_over_a_pass(LearnedThreshold(threshold_table(lower_everywhere))) == \
        [0.98, 0.96, 0.94, 0.92, 0.90, 0.90]
    # Only the opening state was seen in training: one step down, then it keeps where it has no evidence.
    opening_only = threshold_table({threshold_key(1.0, 0): "lower"})
    assert thresholds_over_a_pass(LearnedThreshold(opening_only)) == [0.98] * 6
    assert thresholds_over_a_pass(LearnedThreshold(QTable(THRESHOLD_ACTIONS))) == [1.0] * 6  # untrained: FT


def test_shipped_tables_load_for_their_own_mdp():
    rlt = threshold_policy("RLT", ThresholdConfig(), POLICIES / "threshold.json")
    assert len(rlt.table) > 0
    _, meta = load_q_table(POLICIES / "threshold.json")
    assert meta["mdp"] == THRESHOLD_MDP and meta["state_features"] == list(ThresholdConfig().state)
    dialogue = shipped()
    assert len(dialogue.table) > 0
    _, meta = load_q_table(POLICIES / "dialogue.json")
    assert meta["mdp"] == MDP_NAME and meta["state_features"] == list(STATE_FEATURES)
    with pytest.raises(ValueError, match="expected 'dialogue-control'"):
        load_dialogue_policy(POLICIES / "threshold.json")
    with pytest.raises(ValueError, match="expected 'adaptive-threshold'"):
        load_threshold_policy(POLICIES / "dialogue.json")


def test_shipped_rlt_spares_the_tutor_with_the_real_classifier():
    """One pass of the gaussian world with the real LB-SOINN: RLT costs less than FT."""
    from stub_perception import gaussian_world

    from vision.classifier import ObjectClassifier

    tutor = TutorSimulator(NgramTutor.fit(CORPUS.dialogues, 3, ["obj"]))
    results = {}
    for setting in ("FT", "RLT"):
        policy = threshold_policy(setting, CONFIG.threshold, POLICIES / "threshold.json")
        costs, accuracies, lowest = [], [], []
        for seed in (1, 2):
            env = ThresholdEnv(gaussian_world(classes=6, instances=24, seed=seed), lambda s: ObjectClassifier(seed=s),
                               tutor, DialogueManager(shipped(), CONFIG), CONFIG, seed=seed)
            bins = run_threshold_episode(env, policy=policy, seed=seed)
            costs.append(bins[-1].cumulative_cost)
            accuracies.append(np.mean([b.accuracy for b in bins]))
            lowest.append(min(b.threshold for b in bins))
        results[setting] = (np.mean(costs), np.mean(accuracies), lowest)
    # As the classifier becomes reliable, RLT starts trusting its eyes: on every pass it leaves 1.00.
    assert all(t < 1.0 for t in results["RLT"][2]), results
    assert results["RLT"][0] < 0.9 * results["FT"][0], results
    assert results["RLT"][1] > results["FT"][1] - 0.1, results


# ----------------------------------------------------------------------------- the hand-written rules


@pytest.mark.parametrize(("s", "action"), [
    (state(0.3), "wh"),
    (state(0.7), "polar"),
    (state(0.0, label=None), "wh"),
    (state(0.3, tutor="ask()", learner="listen()"), "dont_know"),
    (state(0.7, tutor="ask()", learner="listen()"), "polar"),
    (state(0.7, tutor="reject()", learner="polar(obj=lemon)"), "wh"),
    (state(0.7, tutor="reject(); inform(obj=lime)", learner="polar(obj=lemon)"), "ack"),
    (state(0.7, tutor="ack()", learner="polar(obj=lemon)"), "ack"),
])
def test_hand_written_policy(s, action):
    assert RULES.choose(s) == action


def refused(load, path, text: str, match: str) -> None:
    """``load`` refuses the file ``path`` holding ``text``, with a YamlError matching ``match``."""
    path.write_text(text)
    with pytest.raises(YamlError, match=match):
        load(path)


def test_rule_files_are_validated_with_lines(tmp_path):
    bad = tmp_path / "rules.yaml"
    refused(load_rules, bad, "version: 1\nrules:\n  - when: {taught: true}\n    do: shout\n  - do: listen\n",
            r"rules.yaml:4: rules.0.do: .*unknown dialogue action 'shout'")
    refused(load_rules, bad, "version: 1\nrules:\n  - when: {c_status: [0]}\n    do: wh\n",
            "last rule must have no conditions")
    refused(load_rules, bad, "version: 1\nrules:\n  - when: {tutor: [shout]}\n    do: wh\n  - do: wh\n",
            "unknown tutor act 'shout'")


# ----------------------------------------------------------------------------- the learned dialogue policy


def draw_object(rng):
    truth = VALUES[int(rng.integers(len(VALUES)))]
    confidence = float(rng.random())
    label = truth if rng.random() < confidence else VALUES[int(rng.integers(len(VALUES)))]
    return start_object("o", Perception(label, confidence), 1.0), {"obj": truth}


def dialogue_env(seed=0):
    tutor = TutorSimulator(NgramTutor.fit(CORPUS.dialogues, 3, ["obj"]))
    return DialogueEnv(tutor, CONFIG, draw_object, seed=seed)


@pytest.fixture(scope="module")
def trained():
    return LearnedDialoguePolicy(train_dialogue_policy(dialogue_env(), 4000, CONFIG, seed=0), RULES)


@pytest.mark.parametrize(("listen_value", "expected"), [(3.3, "wh"), (3.6, "listen")])
def test_learned_action_overrides_the_rules_only_when_clearly_better(listen_value, expected):
    s = state(0.3)  # the rules ask "what is this?" here
    key = state_key(s)
    table = QTable(ACTIONS)
    for action, value in (("wh", 3.0), ("listen", listen_value)):
        for _ in range(20):
            table.add(key, ACTIONS.index(action), 0.0)
        table.add(key, ACTIONS.index(action), value)
    assert RULES.choose(s) == "wh"
    assert LearnedDialoguePolicy(table, RULES, min_advantage=0.5).choose(s) == expected
    assert LearnedDialoguePolicy(table, None).choose(s) == "listen"  # no rules: plain greedy


class Always:
    """A stand-in fallback that always picks ``action``."""

    def __init__(self, action):
        self.action = action

    def choose(self, s):
        return self.action


def dialogue_table(key, values, tries=10):
    """A dialogue Q-table where each action of ``values`` was tried ``tries`` times in ``key``, ending at its value."""
    table = QTable(ACTIONS)
    for action, value in values.items():
        for _ in range(tries - 1):
            table.add(key, ACTIONS.index(action), 0.0)
        table.add(key, ACTIONS.index(action), value)
    return table


def test_learned_dialogue_policy_is_greedy_among_the_actions_training_tried():
    s = state(0.7)
    # Every tried action is worse than the untried ones' initial 0: an untried value is no judgement.
    table = dialogue_table(state_key(s), {"wh": -2.0, "polar": -1.0, "listen": -3.0})
    assert LearnedDialoguePolicy(table, None).choose(s) == "polar"
    assert LearnedDialoguePolicy(table, Always("wh"), min_visits=1, min_advantage=0.5).choose(s) == "polar"
    assert LearnedDialoguePolicy(table, Always("wh"), min_visits=1, min_advantage=1.5).choose(s) == "wh"


@pytest.mark.parametrize(("min_visits", "expected"), [(1, "polar"), (20, "polar"), (21, "wh")])
def test_learned_dialogue_policy_leaves_rarely_visited_states_to_the_fallback(min_visits, expected):
    s = state(0.7)
    table = dialogue_table(state_key(s), {"wh": 0.0, "polar": 5.0})  # 20 visits in all
    policy = LearnedDialoguePolicy(table, Always("wh"), min_visits=min_visits)
    assert policy.choose(s) == expected
    unseen = state(0.7, tutor="ask()", learner="listen()")
    assert state_key(unseen) not in table and policy.choose(unseen) == "wh"


def test_learned_dialogue_policy_overrides_a_fallback_action_training_never_tried():
    s = state(0.7)
    # The fallback's "I don't know" reads the initial 0, above both tried values, but that is no judgement.
    table = dialogue_table(state_key(s), {"wh": -1.0, "polar": -0.9})
    assert LearnedDialoguePolicy(table, Always("dont_know"), min_advantage=0.5).choose(s) == "polar"


def test_learned_dialogue_policy_never_guesses_without_a_label():
    blind, unsure = state(0.0, label=None), state(0.2)
    assert state_key(blind) == state_key(unsure)  # one MDP state: the mask, not the key, tells them apart
    table = dialogue_table(state_key(blind), {"polar": 9.0, "inform": 8.0, "wh": 1.0, "listen": 2.0})
    assert LearnedDialoguePolicy(table, None).choose(unsure) == "polar"
    assert LearnedDialoguePolicy(table, None).choose(blind) == "listen"
    assert LearnedDialoguePolicy(table, Always("wh"), min_advantage=0.5).choose(blind) == "listen"
    assert LearnedDialoguePolicy(table, Always("wh"), min_advantage=1.5).choose(blind) == "wh"
    only_guesses = dialogue_table(state_key(blind), {"polar": 9.0, "inform": 8.0})
    assert LearnedDialoguePolicy(only_guesses, Always("wh")).choose(blind) == "wh"  # nothing legal tried
    assert LearnedDialoguePolicy(only_guesses, None).choose(blind) not in ("polar", "inform")


def shipped():
    return load_dialogue_policy(POLICIES / "dialogue.json", RULES, CONFIG.dialogue.min_visits, CONFIG.dialogue.min_advantage)


def never_leaves_a_question_unanswered(policy):
    for confidence in (0.2, 0.8):
        for question in ("ask()", "polar(obj=lemon)", "polar(obj=lime)"):
            s = state(confidence, tutor=question, learner="listen()")
            assert policy.choose(s) not in ("listen", "wh"), (state_key(s), policy.choose(s))
    env = dialogue_env(seed=11)
    unanswered = 0
    for _ in range(300):
        s, truth = draw_object(env.np_random)
        env.reset(options={"state": s, "truth": truth})
        done = False
        while not done:
            asked = env.state.tutor_asked
            _, _, term, trunc, info = env.step(policy.choose(env.state))
            unanswered += asked and info["penalty"] >= CONFIG.dialogue.penalty_unanswered
            done = term or trunc
    assert unanswered == 0


def test_shipped_dialogue_policy_never_leaves_a_question_unanswered():
    never_leaves_a_question_unanswered(shipped())


def test_shipped_policy_costs_less_than_always_asking():
    def mean_return(choose, seed):
        env = dialogue_env(seed)
        total = 0.0
        for _ in range(400):
            s, truth = draw_object(env.np_random)
            end = run_dialogue(env, {"state": s, "truth": truth}, choose)
            total += (CONFIG.dialogue.success_reward if end.finished else 0) - end.cost - end.penalty
        return total / 400

    always_ask = lambda s: "ack" if s.taught else ("dont_know" if s.tutor_asked else "wh")  # noqa: E731
    assert mean_return(shipped().choose, 5) > mean_return(always_ask, 5) + 0.5


def test_saved_policy_loads_and_acts_identically(trained, tmp_path):
    path = tmp_path / "dialogue.json"
    save_q_table(path, trained.table, MDP_NAME, STATE_FEATURES, {"dialogues": 4000})
    loaded = load_dialogue_policy(path, RULES)
    rng = np.random.default_rng(3)
    tutor_turns = ["", "ask()", "inform(obj=lime)", "reject()", "ack()", "reject(); inform(obj=lime)",
                   "polar(obj=lemon)", "greet()", "repeat()"]
    for _ in range(300):
        conf = float(rng.random())
        s = state(conf, label=None if conf < 0.05 else "lemon", learner="polar(obj=lemon)" if conf > 0.5 else "ask()",
                  tutor=tutor_turns[int(rng.integers(len(tutor_turns)))] or None)
        assert loaded.choose(s) == trained.choose(s)
    assert [loaded.table.row(s).tolist() for s in loaded.table.states] == \
        [trained.table.row(s).tolist() for s in trained.table.states]


def test_a_table_for_another_mdp_is_refused(tmp_path):
    path = tmp_path / "t.json"
    save_q_table(path, QTable(THRESHOLD_ACTIONS), "adaptive-threshold", ["curThreshold", "levelRel"], {})
    with pytest.raises(ValueError, match="expected 'dialogue-control'"):
        load_dialogue_policy(path)
    with pytest.raises(ValueError, match="must have the actions"):
        LearnedDialoguePolicy(QTable(["a"]))
    with pytest.raises(ValueError, match="must have the actions"):  # same names, other columns: refused too
        LearnedDialoguePolicy(QTable(list(reversed(ACTIONS))))
    with pytest.raises(ValueError, match="must have the actions"):
        LearnedThreshold(QTable(list(reversed(THRESHOLD_ACTIONS))))


# ----------------------------------------------------------------------------- the train command


def test_train_command_writes_loadable_reproducible_policies(tmp_path, monkeypatch):
    """End to end with the real LB-SOINN classifier (on small synthetic features, to stay fast)."""
    import json

    from stub_perception import gaussian_world

    from dialogue.__main__ import main
    from dialogue.commands import train

    monkeypatch.setattr(train, "load_training_objects",
                        lambda config, dataset=None, show_progress=None: (gaussian_world(classes=4, instances=8), "test-world"))
    for name in ("a", "b"):
        assert main(["train", "--episodes", "3", "--seed", "5", "--out", str(tmp_path / name), "--no-progress"]) == 0
    a, b = (json.loads((tmp_path / n / "dialogue.json").read_text()) for n in ("a", "b"))
    assert a["q"] == b["q"] and a["trained"]["episodes"] == 3 and a["trained"]["world"] == "test-world"
    ta, tb = (json.loads((tmp_path / n / "threshold.json").read_text()) for n in ("a", "b"))
    assert ta["q"] == tb["q"] and ta["visits"] == tb["visits"] and ta["mdp"] == "adaptive-threshold"
    assert (tmp_path / "a" / "training.csv").read_text().count("\n") == 4
    # The written tables load into the policies unchanged, and hold what the episodes played.
    policy = load_dialogue_policy(tmp_path / "a" / "dialogue.json", RULES)
    assert policy.table.to_json()["q"] == a["q"] and sum(map(policy.table.visits, policy.table.states)) > 0
    rlt = threshold_policy("RLT", ThresholdConfig(), tmp_path / "a" / "threshold.json")
    assert rlt.table.to_json()["q"] == ta["q"] and rlt.table.visits(threshold_state(ThresholdConfig(), 1.0, None)) >= 3  # each episode opens there
    assert main(["train", "--episodes", "0", "--out", str(tmp_path / "c")]) == 2


def test_train_command_labels_the_threshold_table_with_the_state_it_learned(tmp_path, monkeypatch):
    import json

    from stub_perception import gaussian_world

    from dialogue.__main__ import main
    from dialogue.commands import train

    monkeypatch.setattr(train, "load_training_objects",
                        lambda config, dataset=None, show_progress=None: (gaussian_world(classes=3, instances=4), "test-world"))
    (tmp_path / "c.yaml").write_text("threshold: {state: [curThreshold, levelRel, known]}\n")
    assert main(["--config", str(tmp_path / "c.yaml"), "train", "--episodes", "1", "--out", str(tmp_path / "p"),
                 "--no-progress"]) == 0
    saved = json.loads((tmp_path / "p" / "threshold.json").read_text())
    assert saved["state_features"] == ["curThreshold", "levelRel", "known"]
    assert all(key.count("|") == 2 for key in saved["q"])
    threshold_policy("RLT", ThresholdConfig(state=("curThreshold", "levelRel", "known")), tmp_path / "p" / "threshold.json")
    with pytest.raises(ValueError, match="trained on the state"):
        threshold_policy("RLT", PRINTED, tmp_path / "p" / "threshold.json")


def test_train_command_checkpoints_so_a_killed_run_keeps_its_work(tmp_path, monkeypatch):
    import json

    from stub_perception import gaussian_world

    from dialogue import training
    from dialogue.__main__ import main
    from dialogue.commands import train
    from dialogue.envs import ThresholdEnv

    monkeypatch.setattr(train, "load_training_objects",
                        lambda config, dataset=None, show_progress=None: (gaussian_world(classes=3, instances=4), "test-world"))
    real = training.sarsa_episode
    played = []

    def killed_in_episode_five(env, learner, options=None, masked=True):
        if isinstance(env, ThresholdEnv):
            if len(played) == 4:
                raise KeyboardInterrupt  # the kill
            played.append(1)
        return real(env, learner, options, masked)

    monkeypatch.setattr(training, "sarsa_episode", killed_in_episode_five)
    assert main(["train", "--episodes", "9", "--checkpoint-every", "2", "--out", str(tmp_path),
                 "--no-progress"]) == 130  # interrupted
    saved = json.loads((tmp_path / "threshold.json").read_text())
    assert saved["trained"]["episodes"] == 4 and saved["trained"]["episodes_planned"] == 9
    assert (tmp_path / "training.csv").read_text().count("\n") == 1 + 4
    load_dialogue_policy(tmp_path / "dialogue.json", RULES)
    threshold_policy("RLT", ThresholdConfig(), tmp_path / "threshold.json")


def test_reliability_signals_extend_the_threshold_state_and_a_table_must_match_them(tmp_path):
    from dialogue.policies.threshold import threshold_state_keys

    printed = PRINTED
    assert threshold_state(printed, 0.96, 0.75, known=7) == threshold_key(0.96, 1)  # the paper's state, unchanged
    richer = ThresholdConfig(state=("curThreshold", "levelRel", "known", "step", "confidence"))
    assert threshold_state(richer, 1.0, None) == "1.00|0|k0|s0|c0"
    assert threshold_state(richer, 0.94, 0.2, known=12, step=3, confidence=0.97) == "0.94|-1|k4|s1|c3"
    keys = threshold_state_keys(richer)
    assert len(keys) == len(set(keys)) == 6 * 3 * 5 * 5 * 5 and "0.94|-1|k4|s1|c3" in keys
    with pytest.raises(ValueError, match="state must be"):
        ThresholdConfig(state=("levelRel", "curThreshold"))
    path = tmp_path / "rlt.json"
    save_q_table(path, QTable(THRESHOLD_ACTIONS), THRESHOLD_MDP, printed.state, {})
    threshold_policy("RLT", printed, path)
    with pytest.raises(ValueError, match="trained on the state"):
        threshold_policy("RLT", richer, path)


# ----------------------------------------------------------------------------- the learner's coherence (issue 18)


def test_after_being_taught_the_learner_answers_what_is_this_with_the_taught_label():
    manager = DialogueManager(RULES, CONFIG)
    for label in ("lemon", None):  # also when its memory is empty: it answers with what it was told
        opened = manager.open(start_object("o", Perception(label, 0.7 if label else 0.0), 0.95)).state
        done = manager.turn(opened, parse_acts("reject(); inform(obj=lime)" if label else "inform(obj=lime)")).state
        assert done.finished and done.taught == "lime"
        quiz = manager.turn(done, parse_acts("ask()"))
        assert quiz.acts == parse_acts("inform(obj=lime)"), quiz.acts
        assert quiz.event("penalty") is None


def mask_of(s):
    return dict(zip(ACTIONS, action_mask(s), strict=True))


def test_the_learner_never_says_the_same_acknowledgement_twice_in_a_row():
    s = state(0.7, learner="polar(obj=lemon)", tutor="")
    assert mask_of(s)["ack"]
    s = observe_tutor(observe_learner(s, parse_acts("ack()")), (), CostConfig())  # "okay" to a silent tutor
    assert not mask_of(s)["ack"]  # "okay" again: no
    quizzed = observe_tutor(s, parse_acts("polar(obj=lime)"), CostConfig())
    assert mask_of(quizzed)["ack"]  # "yes, a lime" is another acknowledgement
    assert RULES.choose(s) != "ack"


def test_the_learner_never_listens_a_third_time_in_a_row():
    s = state(0.3)
    for _ in range(2):
        assert mask_of(s)["listen"]
        s = observe_tutor(observe_learner(s, parse_acts("listen()")), (), CostConfig())
    assert not mask_of(s)["listen"] and mask_of(s)["wh"]
    s = observe_tutor(observe_learner(s, parse_acts("ask()")), (), CostConfig())
    assert mask_of(s)["listen"]  # it spoke in between


def test_the_learner_does_not_answer_a_wh_question_with_a_bare_okay(tmp_path):
    """policies/coherence.yaml: "okay" answers "is this a lime?" but not "what is this?", also once taught."""
    taught = observe_tutor(state(0.7, learner="polar(obj=lemon)", tutor="reject(); inform(obj=lime)"),
                           parse_acts("ask(attr=shape); inform(obj=lime)"), CostConfig())  # a misheard turn
    assert taught.taught == "lime"
    assert not mask_of(taught)["ack"] and mask_of(taught)["inform"] and mask_of(taught)["polar"]
    assert not mask_of(state(0.3, tutor="ask()"))["ack"]
    assert mask_of(state(0.7, tutor="polar(obj=lime)"))["ack"]  # "yes" answers a polar question
    assert mask_of(state(0.7, tutor="ask(); polar(obj=lime)"))["ack"]
    assert RULES.choose(taught) == "inform"
    # the rules are data, validated: unknown actions, or leaving the learner no way to answer, are refused
    from dialogue.policies.control import load_coherence

    assert load_coherence().not_an_answer == {"wh": ("ack", "listen", "wh"), "polar": ("listen", "wh")}
    assert not load_coherence().repeat_rejected_guess
    assert not mask_of(state(0.3, tutor="polar(obj=lime)"))["listen"]  # silence answers no question
    bad = tmp_path / "coherence.yaml"
    refused(load_coherence, bad, "version: 1\nnot_an_answer:\n  wh: [ack, shrug]\n",
            "coherence.yaml:2: .*unknown dialogue actions \\['shrug'\\]")
    refused(load_coherence, bad, "version: 1\nnot_an_answer:\n  why: [ack]\n", "coherence.yaml")


def test_rules_whose_catch_all_is_masked_say_they_do_not_know(tmp_path):
    path = tmp_path / "rules.yaml"
    path.write_text("version: 1\nrules:\n  - do: wh\n")
    only_ask = load_rules(path)
    assert only_ask.choose(state(0.7)) == "wh"
    assert only_ask.choose(state(0.7, tutor="ask()")) == "dont_know"  # "what is this?" back answers nothing


def test_the_learner_does_not_offer_again_the_guess_just_rejected():
    guessed = state(0.7, learner="polar(obj=lemon)", tutor=None)
    for no in ("reject()", "reject(obj=lemon)"):
        after = observe_tutor(guessed, parse_acts(no), CostConfig())
        assert not mask_of(after)["polar"] and not mask_of(after)["inform"] and mask_of(after)["wh"]
    assert mask_of(observe_tutor(guessed, parse_acts("reject(obj=lime)"), CostConfig()))["polar"]  # not its guess
    corrected = observe_tutor(guessed, parse_acts("reject(); inform(obj=lime)"), CostConfig())
    assert mask_of(corrected)["polar"]  # checking the taught label is no re-guess
    assert RULES.choose(observe_tutor(guessed, parse_acts("reject()"), CostConfig())) == "wh"
    asked = observe_tutor(guessed, parse_acts("reject(); ask()"), CostConfig())  # "no. so what is it?"
    assert mask_of(asked)["polar"] and RULES.choose(asked) == "polar"  # answered as the rules did before


# ----------------------------------------------------------------------------- training in batches of episodes


def _batch_setup(batch: int = 4):
    from functools import partial

    from stub_perception import gaussian_world

    from dialogue.training import fresh_eyes

    config = CONFIG.model_copy(update={"protocol": CONFIG.protocol.model_copy(update={"episode_batch": batch})})
    tutor = TutorSimulator.from_config(config, CORPUS, with_text=False)
    return gaussian_world(classes=3, instances=6, seed=4), partial(fresh_eyes, config), tutor, config


def test_a_batchs_episodes_do_not_depend_on_each_other_and_replay_is_their_sarsa():
    """Each episode plays from the batch's snapshot with its own seeds: the order (and so the
    process) that plays it changes nothing; replaying its backups gives the table it learned."""
    import copy

    from dialogue.actors import Actor, EpisodeTask, LearnerState, replay
    from dialogue.policies.control import ACTIONS
    from dialogue.policies.sarsa import Sarsa

    objects, eyes, tutor, config = _batch_setup()
    start = LearnerState(0, config.sarsa.epsilon)
    tasks = [EpisodeTask(e, 7, QTable(ACTIONS), QTable(THRESHOLD_ACTIONS), start, start) for e in (0, 1)]
    forward = [Actor(objects, eyes, tutor, config).play(t) for t in tasks]
    backward = [Actor(objects, eyes, tutor, config).play(t) for t in reversed(tasks)][::-1]
    assert [p.dialogue for p in forward] == [p.dialogue for p in backward]
    assert [p.summary for p in forward] == [p.summary for p in backward]
    assert forward[0].dialogue != forward[1].dialogue  # two episodes, two draws

    own = copy.deepcopy(tasks[0].dialogue)  # the actor's own table, learned as it played
    Actor(objects, eyes, tutor, config).play(
        EpisodeTask(0, 7, own, QTable(THRESHOLD_ACTIONS), start, start), copy_tables=False)
    replayed = QTable(ACTIONS)
    replay(Sarsa(replayed, config.sarsa, 0), forward[0].dialogue)
    assert replayed.to_json() == own.to_json() and len(replayed) > 0


def test_training_resumed_in_the_middle_of_a_batch_equals_the_uninterrupted_run():
    from dialogue.training import train_policies

    objects, eyes, tutor, config = _batch_setup(batch=4)
    states = {}
    whole = train_policies(objects, eyes, tutor, config, 7, seed=3,
                           on_episode=lambda s, r: states.setdefault(s.episode + 1, r.state()))
    assert states[5]["batch"]["first"] == 4 and states[4]["batch"] is None  # mid-batch, the snapshot is kept
    resumed = train_policies(objects, eyes, tutor, config, 7, seed=3, resume=states[5])
    for name in ("dialogue", "threshold"):
        assert getattr(resumed, name).to_json() == getattr(whole, name).to_json()
    assert resumed.episodes == whole.episodes


@pytest.mark.slow  # two spawned workers import torch and load the kernels: ~20 s here
def test_training_in_worker_processes_is_the_training_in_this_one():
    from dialogue.training import train_policies

    objects, eyes, tutor, config = _batch_setup(batch=3)
    serial = train_policies(objects, eyes, tutor, config, 5, seed=1, jobs=1)
    parallel = train_policies(objects, eyes, tutor, config, 5, seed=1, jobs=2)
    for name in ("dialogue", "threshold"):
        assert getattr(parallel, name).to_json() == getattr(serial, name).to_json()
    assert parallel.episodes == serial.episodes


def test_a_tables_remembered_decisions_follow_its_changes():
    """backoff_choice remembers what it decided, and forgets it when the table learns."""
    import numpy as np

    from dialogue.policies.control import backoff_choice
    from dialogue.policies.sarsa import QTable

    table = QTable(["a", "b", "c"])
    levels = [("state", "s1"), ("bare", "s0")]
    mask = np.array([True, True, False])
    table.set_rows({"s1": (np.array([1.0, 2.0, 9.0]), np.array([5, 5, 5])),
                    "s0": (np.array([3.0, 0.0, 0.0]), np.array([5, 5, 5]))})
    assert backoff_choice(table, levels, mask, 3) == (1, "state") and table.decisions
    assert backoff_choice(table, levels, mask, 6) == (0, "bare")  # another evidence bar, another decision
    for _ in range(2):
        table.add("s1", 0, 5.0)  # "a" becomes the better action in s1
    assert not table.decisions and backoff_choice(table, levels, mask, 3) == (0, "state")
