"""The pure turn function under every object session."""

from __future__ import annotations

import numpy as np
import pytest

from dialogue.acts import parse_acts
from dialogue.config import Config
from dialogue.corpus import load_corpus
from dialogue.manager import DialogueManager, load_manager
from dialogue.perception import Perception
from dialogue.policies.rules import load_rules
from dialogue.policies.threshold import FixedThreshold, RuleThreshold
from dialogue.robot import Robot, converse
from dialogue.simulator import NgramTutor, TutorSimulator
from dialogue.state import start_object

CONFIG = Config()
RULES = load_rules(CONFIG.paths.resolve("policies") / "rules.yaml")


@pytest.fixture(scope="module")
def manager():
    return load_manager(CONFIG)


def test_turn_from_text_is_pure_and_reports_events(manager):
    s = start_object("o", Perception("lemon", 0.7), 0.95)
    opening = manager.open(s)
    assert opening.acts == parse_acts("polar(obj=lemon)") and "lemon" in opening.text
    reply = manager.turn(opening.state, "no, it's a lime")
    assert reply.understood == parse_acts("reject(); inform(obj=lime)")
    assert reply.acts == parse_acts("ack(obj=lime)") and "lime" in reply.text
    assert [(e.kind, e.label, e.value) for e in reply.events] == [
        ("cost", None, 5.0), ("learned", "lime", None), ("finished", "lime", None)]
    assert reply.state.finished and reply.state.cost == 5.0
    # Pure: the input state is unchanged and the same call gives the same result.
    assert not opening.state.finished and opening.state.cost == 0
    again = manager.turn(opening.state, "no, it's a lime")
    assert again.acts == reply.acts and again.state == reply.state


def test_turn_accepts_acts_and_asr_nbest(manager):
    s = manager.open(start_object("o", Perception(None, 0.0), 1.0)).state
    from_acts = manager.turn(s, parse_acts("inform(obj=stapler)"))
    from_nbest = manager.turn(s, [("this is a stapeler", 0.6), ("this is a table", 0.3)])
    assert from_acts.state.taught == from_nbest.state.taught == "stapler"
    assert from_nbest.confidence is not None
    with pytest.raises(TypeError, match="tutor input"):
        manager.turn(s, [1, 2])


def test_a_tutor_question_is_answered(manager):
    s = start_object("o", Perception("lemon", 0.3), 1.0)
    listen = DialogueManager(RULES, CONFIG, manager.nlu, manager.nlg)
    reply = listen.turn(s, "what is this?")
    assert reply.acts == parse_acts("dont_know()") and reply.text
    assert reply.event("penalty") is None


def test_trusted_object_needs_no_question_but_can_be_corrected(manager):
    opening = manager.open(start_object("o", Perception("apple", 0.97), 0.94))
    assert opening.acts == () and opening.state.trusted and opening.event("trusted").label == "apple"
    correction = manager.turn(opening.state, "no, that's a pear")
    assert correction.state.taught == "pear" and correction.event("learned").label == "pear"
    assert not correction.state.trusted


def test_without_nlu_text_is_refused():
    dm = DialogueManager(RULES, CONFIG)
    with pytest.raises(ValueError, match="no NLU"):
        dm.turn(start_object("o", Perception(None, 0.0), 1.0), "hello")


def test_same_state_and_input_give_the_same_words(manager):
    """Pure turns: the words come from the state's seed, not from a generator the manager keeps."""
    seen = set()
    for seed in range(12):
        s = start_object("o", Perception("lemon", 0.7), 0.95, seed=seed)
        first = manager.turn(manager.open(s).state, "no, it's a lime")
        for _ in range(3):
            again = manager.turn(manager.open(s).state, "no, it's a lime")
            assert again.text == first.text and again.state == first.state
        seen.add(first.text)
    assert len(seen) > 1  # different seeds do pick different templates


def test_closing_feedback_keeps_a_dialogue_closed_but_a_correction_reopens_it(manager):
    done = manager.turn(manager.open(start_object("o", Perception("lemon", 0.7), 0.95)).state, "it's a lime").state
    assert done.finished
    praise = manager.turn(done, "good job")
    assert praise.acts == () and praise.state.finished and praise.state.cost == done.cost + 0.5
    for same in ("yes, it's a lime", "it is a lime", "hello"):
        again = manager.turn(done, same)
        assert again.acts == () and again.state.finished and again.state.taught == "lime", same
    question = manager.turn(done, "what is this?")
    assert question.acts and question.event("cost") is None  # a question reopens the dialogue: an answer
    correction = manager.turn(done, "no, it's a lemon")
    assert correction.state.taught == "lemon" and correction.event("learned").label == "lemon"


def test_a_manager_without_a_policy_takes_the_learner_s_action():
    dm = DialogueManager(None, CONFIG)
    s = start_object("o", Perception("lemon", 0.7), 0.95)
    assert dm.respond(s, "wh").acts == parse_acts("ask()")
    with pytest.raises(ValueError, match="no policy"):
        dm.open(s)


def test_simulated_conversation_goes_through_text(manager):
    corpus = load_corpus()
    tutor = TutorSimulator.from_config(CONFIG, corpus)
    rng = np.random.default_rng(4)
    robot = Robot(manager)
    talks = [converse(robot, tutor, {"obj": t}, rng, perception=Perception("lemon", c))
             for c, t in [(0.2, "lime"), (0.8, "lemon"), (0.8, "lime")] * 5]
    for talk in talks:
        assert talk.exchanges[0].speaker == "L" and talk.exchanges[0].text
        tutor_turns = [e for e in talk.exchanges if e.speaker == "T"]
        assert tutor_turns and all(e.text for e in tutor_turns if e.acts)
    settled = [t for t in talks if t.state.finished]
    assert len(settled) >= 12
    assert all(t.state.final_label == ("lime" if i % 3 != 1 else "lemon")
               for i, t in enumerate(talks) if t.state.finished)
    # the conversation's outcome is the robot's: one definition of a correct object
    assert [t.outcome.correct for t in talks] == [i % 3 == 1 for i in range(15)]


def test_act_level_simulator_without_templates():
    tutor = TutorSimulator(NgramTutor.fit(load_corpus().dialogues, 3, ["obj"]))
    talk = converse(Robot(DialogueManager(RULES, CONFIG)), tutor, {"obj": "kettle"}, np.random.default_rng(0),
                    perception=Perception(None, 0.0))
    assert talk.exchanges[0].acts == parse_acts("ask()")
    assert talk.state.final_label == "kettle" and talk.reward == 10 - talk.state.cost


def test_threshold_policies_start_where_their_setting_says():
    from dialogue.config import ThresholdConfig

    config = Config(threshold=ThresholdConfig(initial=0.96, fixed=1.0))
    assert Robot(DialogueManager(RULES), threshold_policy=FixedThreshold(1.0), config=config).threshold == 1.0
    assert Robot(DialogueManager(RULES), threshold_policy=RuleThreshold(), config=config).threshold == 0.96


def test_the_shipped_robot_loads_for_every_setting():
    from stub_perception import CentroidPerceiver

    from dialogue.config import ThresholdConfig
    from dialogue.robot import load_robot

    config = Config(threshold=ThresholdConfig(initial=0.96, fixed=1.0))  # distinct, so each branch is seen
    for setting in ("FT", "RT", "RLT"):
        robot = load_robot(CentroidPerceiver(), config, setting)
        assert robot.threshold == (1.0 if setting == "FT" else 0.96)
        assert robot.meet(np.ones((2, 3))).acts == parse_acts("ask()")  # an empty memory asks
        assert robot.hear("it's a kettle").state.taught == "kettle"
