"""The two MDPs as Gymnasium-style environments, and the simulated object session."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from stub_perception import CentroidPerceiver, FixedPerceiver, gaussian_world

from dialogue.acts import parse_acts
from dialogue.config import Config, DialogueConfig, ThresholdConfig
from dialogue.corpus import load_corpus
from dialogue.envs import DialogueEnv, ThresholdEnv, run_threshold_episode
from dialogue.manager import DialogueManager
from dialogue.perception import Perception
from dialogue.policies.control import ACTIONS, penalty
from dialogue.policies.rules import load_rules
from dialogue.policies.threshold import threshold_reward
from dialogue.simulator import NgramTutor, TutorSimulator
from dialogue.state import start_object


class ScriptedTutor:
    """Answers by rule: names the object after a question, confirms or corrects a guess."""

    def __init__(self, opening: str = ""):
        self.opening = opening

    def respond(self, history, truth, rng):
        last = history[-1].acts[0]
        if last.name == "listen":
            acts = parse_acts(self.opening or f"inform(obj={truth['obj']})")
        elif last.name in ("ask", "dont_know"):
            acts = parse_acts(f"inform(obj={truth['obj']})")
        elif last.name in ("polar", "inform"):
            acts = parse_acts("ack()") if last["obj"] == truth["obj"] else parse_acts(f"reject(); inform(obj={truth['obj']})")
        else:
            acts = ()
        return acts, "", acts


CORPUS_TUTOR = TutorSimulator(NgramTutor.fit(load_corpus().dialogues, 3, ["obj"]))


def options(label="lemon", confidence=0.7, truth="lime", threshold=0.95):
    return {"state": start_object("o", Perception(label, confidence), threshold), "truth": {"obj": truth}}


def test_return_is_r_glob_for_a_correction():
    env = DialogueEnv(ScriptedTutor())
    obs, info = env.reset(options=options())
    assert info["key"] == "1|none|U|-" and env.state_keys[obs] == info["key"] and info["action_mask"].all()
    obs, r1, term, trunc, info = env.step("polar")
    assert info["key"] == "1|reject(); inform(obj)|C|taught" and not term and info["cost"] == 5.0
    assert env.state_keys[obs] == info["key"]
    obs, r2, term, trunc, info = env.step("ack")
    assert term and not trunc
    assert r1 + r2 == 10 - 5.0 - 0.0  # R_glob = 10 - Cost - Penal
    assert env.state.taught == "lime" and env.state.finished


def test_a_right_guess_is_cheap():
    env = DialogueEnv(ScriptedTutor())
    env.reset(options=options(truth="lemon"))
    _, r1, *_ = env.step("polar")
    _, r2, term, *_ = env.step("ack")
    assert term and r1 + r2 == 10 - 0.5


def test_leaving_a_tutor_question_unanswered_is_penalised():
    env = DialogueEnv(ScriptedTutor(opening="ask()"))
    env.reset(options=options())
    _, _, _, _, info = env.step("listen")
    assert info["key"] == "1|ask()|U|-"
    # silence, a question back or a bare "okay" answer no question: masked (policies/coherence.yaml) ...
    assert [a for a, ok in zip(ACTIONS, env.action_mask(), strict=True) if not ok] == ["wh", "ack", "listen"]
    # ... and still penalised, for a policy that ignored the mask
    assert penalty(env.state, "listen", Config().dialogue) == Config().dialogue.penalty_unanswered
    env.reset(options=options())
    env.step("listen")
    _, _, _, _, info = env.step("dont_know")
    assert info["penalty"] == 0.0


def test_a_guess_needs_a_label():
    env = DialogueEnv(ScriptedTutor())
    env.reset(options=options(label=None, confidence=0.0))
    assert list(env.action_mask()) == [True, False, True, True, True, False]
    with pytest.raises(ValueError, match="not possible"):
        env.step("polar")


def test_dithering_is_truncated_without_the_success_reward():
    config = Config(dialogue=DialogueConfig(max_turns=2))
    env = DialogueEnv(ScriptedTutor(opening="greet()"), config)
    env.reset(options=options())
    total = 0.0
    for _ in range(2):
        _, r, term, trunc, _ = env.step("listen")
        total += r
    assert trunc and not term and total == 0.0  # no cost, but no 10 either


def test_trusted_objects_have_no_dialogue():
    with pytest.raises(ValueError, match="trusted"):
        DialogueEnv(ScriptedTutor()).reset(options=options(confidence=0.99))


def test_object_session_learns_only_what_the_tutor_labelled():
    from dialogue.robot import Robot, converse

    rules = load_rules(Config().paths.resolve("policies") / "rules.yaml")
    perceiver = FixedPerceiver("lemon", 0.97)
    robot = Robot(DialogueManager(rules), perceiver)
    robot.threshold = 0.95
    trusted = converse(robot, ScriptedTutor(), {"obj": "lime"}, np.random.default_rng(0), views="views").outcome
    assert trusted.trusted and trusted.learned is None and trusted.cost == 0 and perceiver.learned == []
    robot.threshold = 1.0
    asked = converse(robot, ScriptedTutor(), {"obj": "lime"}, np.random.default_rng(0), views="views").outcome
    assert not asked.trusted and asked.learned == "lime" and perceiver.learned == ["lime"]
    assert not asked.correct and asked.cost == 5.0


def make_threshold_env(perceiver=CentroidPerceiver, seed=0, config=None, **kw):
    # the paper's printed state (the default adds the last bin's confidence): the keys below are its
    config = config or Config(threshold=ThresholdConfig(state=("curThreshold", "levelRel")))
    rules = load_rules(config.paths.resolve("policies") / "rules.yaml")
    return ThresholdEnv(gaussian_world(), lambda seed: perceiver(), CORPUS_TUTOR, DialogueManager(rules, config),
                        config, seed=seed, **kw)


def test_threshold_episode_is_one_pass_in_bins_from_an_empty_classifier():
    env = make_threshold_env()
    obs, info = env.reset()
    assert info["key"] == "1.00|0" and env.state_keys[obs] == "1.00|0" and env.perceiver.sums == {}
    seen = [o.object_id for o in env.order]
    assert len(seen) == 96 and all(seen.count(i) == 2 for i in set(seen))  # 48 instances, met twice
    assert seen[:48] != seen[48:]  # each pass reshuffled
    steps = 0
    terminated = False
    while not terminated:
        obs, reward, terminated, truncated, info = env.step("lower")
        steps += 1
        bin_ = info["bin"]
        assert reward == pytest.approx(threshold_reward(bin_.accuracy, bin_.cost, 8, env.config))
        assert np.sign(reward) == np.sign(round(2 * bin_.accuracy - 1, 9))
        assert 0.9 <= bin_.threshold <= 1.0
        assert info["key"] == f"{bin_.threshold:.2f}|{int(np.sign(round(2 * bin_.accuracy - 1, 9)))}"
        assert env.state_keys[obs] == info["key"]
    assert steps == env.n_bins == math.ceil(96 / 8)
    assert info["threshold"] == pytest.approx(0.9)
    assert env.bins[-1].cumulative_cost == pytest.approx(sum(b.cost for b in env.bins))
    # The classifier learned exactly the objects whose dialogue taught a label.
    assert len(env.perceiver.learned) == sum(b.learned for b in env.bins)
    env.reset()
    assert env.perceiver.sums == {}


def test_fixed_threshold_one_always_asks():
    from dialogue.policies.threshold import FixedThreshold

    bins = run_threshold_episode(make_threshold_env(), FixedThreshold(1.0), seed=1)
    assert all(b.threshold == 1.0 and b.trusted == 0 for b in bins)
    assert sum(b.learned for b in bins) > 80  # nearly every object is taught and learned


def test_threshold_runs_are_reproducible():
    from dialogue.policies.threshold import RuleThreshold

    a = [b.as_dict() for b in run_threshold_episode(make_threshold_env(seed=3), RuleThreshold(), seed=3)]
    b = [b.as_dict() for b in run_threshold_episode(make_threshold_env(seed=3), RuleThreshold(), seed=3)]
    assert a == b


@pytest.mark.parametrize("weight", [0.0, 0.5, 1.0])
def test_threshold_reward_scales_rescaled_accuracy_by_the_cost_share(weight):
    config = Config(threshold=ThresholdConfig(cost_weight=weight))
    env = make_threshold_env(config=config)
    env.reset()
    _, reward, _, _, info = env.step("keep")
    bin_ = info["bin"]
    share = min(1.0, bin_.cost / (8 * 5.0))
    assert reward == pytest.approx((2 * bin_.accuracy - 1) * (1 - weight * share))


def test_threshold_reward_keeps_the_sign_of_the_accuracy_and_pays_for_sparing_the_tutor():
    config = Config()
    assert threshold_reward(0.75, 0.0, 8, config) > threshold_reward(0.75, 20.0, 8, config) > 0
    assert threshold_reward(0.25, 0.0, 8, config) < threshold_reward(0.25, 20.0, 8, config) < 0
    assert threshold_reward(0.5, 10.0, 8, config) == 0
    assert threshold_reward(1.0, 400.0, 8, config) == pytest.approx(1 - config.threshold.cost_weight)


@given(st.lists(st.integers(0, 5), min_size=1, max_size=12), st.floats(0, 0.99), st.booleans())
@settings(max_examples=60)
def test_any_dialogue_returns_r_glob(actions, confidence, right):
    """Whatever the learner does, an episode's rewards add up to 10 - Cost - Penal (0 if cut off)."""
    env = DialogueEnv(CORPUS_TUTOR, Config(), seed=1)
    env.reset(options=options(label="lime" if right else "lemon", confidence=confidence, threshold=1.0))
    total, done, term = 0.0, False, False
    for a in actions:
        mask = env.action_mask()
        legal = [i for i in range(6) if mask[i]]
        _, r, term, trunc, _ = env.step(legal[a % len(legal)])
        total += r
        if term or trunc:
            done = True
            break
    s = env.state
    assert total == pytest.approx((10.0 if term else 0.0) - s.cost - s.penalty)
    assert s.finished == term
    if done and term:
        assert s.taught == "lime"  # the simulated tutor only ever teaches the truth


# ----------------------------------------------------------------------------- Gymnasium


def draw_labelled(rng):
    """A classified, untrusted object with a label (every action is possible)."""
    conf = float(rng.uniform(0.0, 0.99))
    label, truth = ("lime", "lime") if rng.random() < 0.5 else ("lemon", "lime")
    return start_object("o", Perception(label, conf), 1.0), {"obj": truth}


def test_both_environments_pass_gymnasium_s_checker():
    import gymnasium
    from gymnasium.utils.env_checker import check_env

    dialogue = DialogueEnv(CORPUS_TUTOR, Config(), objects=draw_labelled)
    world = make_threshold_env()
    for env in (dialogue, world):
        assert isinstance(env, gymnasium.Env)
        assert isinstance(env.action_space, gymnasium.spaces.Discrete)
        assert isinstance(env.observation_space, gymnasium.spaces.Discrete)
        check_env(env, skip_render_check=True)
    assert dialogue.action_space.n == 6 and world.action_space.n == 3
    assert world.observation_space.n == 6 * 3  # thresholds 0.90 .. 1.00 by 0.02, levelRel -1/0/1


def test_a_tutor_turn_outside_the_known_signatures_has_an_observation():
    env = DialogueEnv(ScriptedTutor(opening="bye(); greet()"), Config())
    env.reset(options=options())
    obs, *_, info = env.step("listen")
    assert info["key"] == "1|bye(); greet()|U|-" and env.state_keys[obs] == "1|other|U|-"


def play(env, actions, seed):
    obs, info = env.reset(seed=seed)
    trace = [(int(obs), info["key"])]
    for a in actions:
        mask = info.get("action_mask")
        legal = [i for i in range(env.action_space.n) if mask is None or mask[i]]
        obs, reward, term, trunc, info = env.step(legal[a % len(legal)])
        trace.append((int(obs), info["key"], reward, term, trunc))
        if term or trunc:
            break
    return trace


def test_a_seeded_reset_of_one_instance_repeats_its_episode():
    dialogue = DialogueEnv(CORPUS_TUTOR, Config(), objects=draw_labelled)
    actions = [0, 3, 1, 4, 2, 3, 0, 1, 3, 3]
    first = [play(dialogue, actions, seed) for seed in range(20)]
    assert [play(dialogue, actions, seed) for seed in range(20)] == first
    assert len({str(t) for t in first}) > 5  # the seeds differ, so do the episodes

    world = make_threshold_env(seed=None)
    episode = play(world, [0, 1, 2] * 5, seed=11)
    bins = [b.as_dict() for b in world.bins]
    assert play(world, [0, 1, 2] * 5, seed=11) == episode
    assert [b.as_dict() for b in world.bins] == bins
    assert play(world, [0, 1, 2] * 5, seed=12) != episode


def test_sarsa_is_a_loop_outside_the_environments():
    """The agent lives outside: a SARSA learner over reset/step, and the env holds none."""
    from dialogue.policies.control import ACTIONS
    from dialogue.policies.sarsa import QTable, Sarsa
    from dialogue.training import sarsa_episode

    env = DialogueEnv(CORPUS_TUTOR, Config(), objects=draw_labelled, seed=0)
    table = QTable(ACTIONS)
    learner = Sarsa(table, Config().sarsa, seed=0)
    returns = [sarsa_episode(env, learner) for _ in range(300)]
    assert len(table) > 5 and learner.episodes == 300
    assert np.mean(returns[-100:]) > np.mean(returns[:100])  # it learns to spare the tutor
    assert not any(isinstance(v, Sarsa) for v in vars(env).values())
