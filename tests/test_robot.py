"""The object-session engine: one robot for the live chat, the simulator and the experiment."""

from __future__ import annotations

import numpy as np
import pytest
from stub_perception import CentroidPerceiver, FixedPerceiver, gaussian_world

from dialogue.acts import parse_acts
from dialogue.config import Config
from dialogue.envs import ThresholdEnv, run_threshold_episode
from dialogue.manager import DialogueManager
from dialogue.perception import Perception
from dialogue.policies.rules import load_rules
from dialogue.policies.threshold import FixedThreshold, RuleThreshold
from dialogue.robot import Robot, converse, prediction_correct
from dialogue.state import start_object, trust

CONFIG = Config()
RULES = load_rules(CONFIG.paths.resolve("policies") / "rules.yaml")


class ScriptedTutor:
    """A truthful tutor: names the object when asked, confirms a right guess, corrects a wrong one."""

    def respond(self, history, truth, rng):
        last = history[-1].acts[0] if history else None
        if last is None or last.name in ("listen", "ask", "dont_know"):
            acts = parse_acts(f"inform(obj={truth['obj']})")
        elif last.name in ("polar", "inform"):
            acts = parse_acts("ack()") if last["obj"] == truth["obj"] else \
                parse_acts(f"reject(); inform(obj={truth['obj']})")
        else:
            acts = ()
        return acts, "", acts


def test_one_definition_of_a_correct_object():
    s = start_object("o", Perception("apple", 0.97), 0.9)
    assert prediction_correct(s, "apple") and not prediction_correct(s, "pear")
    assert not prediction_correct(s)  # live, nothing settled: not counted as right
    assert prediction_correct(trust(s))  # live: trusted and never corrected
    assert not prediction_correct(start_object("o", Perception(None, 0.0), 0.9), None)


def test_the_robot_learns_only_when_taught_and_moves_the_threshold_at_bin_starts():
    perceiver = FixedPerceiver("apple", 0.97)
    robot = Robot(DialogueManager(RULES, CONFIG), perceiver, RuleThreshold(), CONFIG, bin_size=2)
    robot.threshold = 0.94
    first = robot.meet("views-1")
    assert first.state.trusted and perceiver.learned == []
    second = robot.meet("views-2")  # closes the first
    assert second.state.trusted
    robot.hear(parse_acts("reject(); inform(obj=pear)"))  # a correction reopens a trusted object
    assert perceiver.learned == ["pear"] and not robot.state.trusted
    outcome = robot.close()
    assert outcome.trusted and not outcome.correct and outcome.learned == "pear" and outcome.truth == "pear"
    assert robot.accuracies == [0.5] and robot.cost == 5.0 and robot.current is None
    # RT keeps with one bin of history; the next bin's decision is taken when its first object arrives
    robot.meet("views-3")
    assert robot.threshold == 0.94


def test_a_taught_label_is_learned_even_if_the_object_is_closed_before_the_acknowledgement():
    perceiver = FixedPerceiver("apple", 0.3)
    robot = Robot(DialogueManager(RULES, CONFIG), perceiver)
    robot.meet("views")
    robot.hear(parse_acts("inform(obj=pear)"), respond=False)
    assert perceiver.learned == []
    assert robot.close().learned == "pear" and perceiver.learned == ["pear"]
    with pytest.raises(ValueError, match="no object"):
        robot.close()


def test_a_label_the_tutor_takes_back_replaces_the_lesson():
    class Forgetful(FixedPerceiver):
        def __init__(self):
            super().__init__("apple", 0.3)
            self.forgotten = []

        def learn(self, views, label):
            super().learn(views, label)
            return len(self.learned)

        def forget(self, lesson):
            self.forgotten.append(lesson)

    perceiver = Forgetful()
    robot = Robot(DialogueManager(RULES, CONFIG), perceiver)
    robot.meet("views")
    robot.hear(parse_acts("inform(obj=pear)"))
    assert robot.state.finished and perceiver.learned == ["pear"]
    robot.hear(parse_acts("reject(); inform(obj=lime)"))
    assert perceiver.learned == ["pear", "lime"] and perceiver.forgotten == [1]
    assert robot.close().learned == "lime"


def test_a_fixed_threshold_robot_always_asks_and_recognises_what_it_was_taught():
    perceiver = CentroidPerceiver()
    robot = Robot(DialogueManager(RULES, CONFIG), perceiver, FixedThreshold(1.0), CONFIG)
    views = np.ones((4, 3))
    assert robot.meet(views).acts == parse_acts("ask()")
    result = robot.hear(parse_acts("inform(obj=mug)"))
    assert perceiver.learned == ["mug"] and result.event("learned").label == "mug"
    result = robot.meet(views)
    assert result.state.label == "mug" and result.acts == parse_acts("polar(obj=mug)")


def play_live(robot, world, order):
    """A person at the keyboard: the robot never sees the truth, only what the tutor says."""
    tutor = ScriptedTutor()
    for obj in order:
        robot.meet(obj.test_views, obj.object_id, learn_views=obj.learn_views)
        while not robot.state.finished:
            acts, _, _ = tutor.respond(robot.state.history, {"obj": obj.label}, None)
            robot.hear(acts)
        if not robot.state.trusted:
            robot.hear(())  # the tutor's closing silence
        robot.close()
    robot.end_bin()
    return robot


def test_a_scripted_session_gives_the_same_bins_live_in_simulation_and_in_the_experiment():
    world = gaussian_world(classes=4, instances=16, seed=3, spread=0.3)
    config = Config()
    manager = DialogueManager(RULES, config)
    env = ThresholdEnv(world, lambda seed: CentroidPerceiver(), ScriptedTutor(), manager, config, bin_size=4,
                       repeats=2, seed=5)
    env.reset(seed=7)
    order = list(env.order)
    experiment = [b.as_dict() for b in run_threshold_episode(env, RuleThreshold(), seed=7)]

    live = play_live(Robot(manager, CentroidPerceiver(), RuleThreshold(), config, bin_size=4), world, order)

    simulated = Robot(manager, CentroidPerceiver(), RuleThreshold(), config, bin_size=4)
    for obj in order:
        converse(simulated, ScriptedTutor(), {"obj": obj.label}, np.random.default_rng(0), views=obj.test_views,
                 learn_views=obj.learn_views, object_id=obj.object_id)
    simulated.end_bin()

    trusted = sum(b["trusted"] for b in experiment)
    assert trusted > 0 and len({b["threshold"] for b in experiment}) > 1  # the threshold moved, it trusted
    assert [b.as_dict() for b in live.bins] == experiment
    assert [b.as_dict() for b in simulated.bins] == experiment


def test_the_robot_with_its_real_eyes_learns_what_it_is_taught():
    """CNN features + LB-SOINN (vision.eyes.Eyes) in the live robot, on objects rendered on demand."""
    from dialogue.robot import load_robot
    from vision.config import FeatureConfig
    from vision.datasets.catalogue import load_catalogue
    from vision.datasets.synthetic import instance_views
    from vision.eyes import Eyes

    catalogue, _ = load_catalogue()

    def views(category, elevation):
        return [view for video, _, view, _ in instance_views(0, category, catalogue.categories[category], 1,
                                                             frames=8, elevations=(30.0, 60.0))
                if video == elevation]

    eyes = Eyes(features=FeatureConfig(precision="float32"), seed=0)
    robot = load_robot(eyes, CONFIG, "FT")  # threshold 1: it always asks, so its questions show what it knows
    first = robot.meet(views("apple", 1), "apple_1")
    assert first.state.label is None and first.acts == parse_acts("ask()")
    robot.hear("it's an apple")
    assert eyes.classes_ == ["apple"]
    robot.meet(views("coffee_mug", 1), "coffee_mug_1")
    robot.hear("no, that is a coffee mug")
    assert sorted(eyes.classes_) == ["apple", "coffee_mug"]
    taught = [robot.close().cost]

    again = robot.meet(views("apple", 2), "apple_1")  # the apple again, seen from above: new views
    assert again.state.label == "apple" and again.state.confidence > 0.5
    assert again.acts == parse_acts("polar(obj=apple)")
    robot.hear("yes")
    mug = robot.meet(views("coffee_mug", 2), "coffee_mug_1")
    assert mug.state.label == "coffee_mug"
    robot.hear("yes, right")
    recognised = [robot.close().cost]
    assert [o.correct for o in robot.pending] == [False, False, True, True]
    assert recognised[0] < taught[0] and robot.pending[2].cost < robot.pending[0].cost
