"""The turn function every front end calls, the live object session, and simulated conversations."""

from __future__ import annotations

import numpy as np
import pytest
from stub_perception import CentroidPerceiver, FixedPerceiver

from dialogue.acts import parse_acts
from dialogue.config import Config
from dialogue.corpus import load_corpus
from dialogue.manager import DialogueManager, Learner, converse, load_manager
from dialogue.perception import Perception
from dialogue.policies.rules import load_rules
from dialogue.policies.threshold import FixedThreshold, RuleThreshold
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


def test_learner_session_learns_only_when_taught_and_moves_the_threshold():
    perceiver = FixedPerceiver("apple", 0.97)
    learner = Learner(DialogueManager(RULES, CONFIG), perceiver, RuleThreshold(), CONFIG, bin_size=2)
    learner.threshold = 0.94
    first = learner.meet("views-1")
    assert first.state.trusted and perceiver.learned == []
    second = learner.meet("views-2")
    assert second.state.trusted
    learner.hear(parse_acts("reject(); inform(obj=pear)"))
    assert perceiver.learned == ["pear"]
    learner.meet("views-3")  # closes the second object: bin of two, accuracy 1/2
    assert learner.accuracies == [0.5]
    assert learner.cost == 5.0


def test_fixed_threshold_learner_always_asks():
    perceiver = CentroidPerceiver()
    learner = Learner(DialogueManager(RULES, CONFIG), perceiver, FixedThreshold(1.0), CONFIG)
    views = np.ones((4, 3))
    result = learner.meet(views)
    assert result.acts == parse_acts("ask()")
    result = learner.hear(parse_acts("inform(obj=mug)"))
    assert perceiver.learned == ["mug"] and result.event("learned").label == "mug"
    result = learner.meet(views)
    assert result.state.label == "mug" and result.acts == parse_acts("polar(obj=mug)")


def test_simulated_conversation_goes_through_text(manager):
    corpus = load_corpus()
    tutor = TutorSimulator.from_config(CONFIG, corpus)
    rng = np.random.default_rng(4)
    talks = [converse(manager, tutor, start_object(f"o{i}", Perception("lemon", c), 1.0), {"obj": t}, rng)
             for i, (c, t) in enumerate([(0.2, "lime"), (0.8, "lemon"), (0.8, "lime")] * 5)]
    for talk in talks:
        assert talk.exchanges[0].speaker == "L" and talk.exchanges[0].text
        tutor_turns = [e for e in talk.exchanges if e.speaker == "T"]
        assert tutor_turns and all(e.text for e in tutor_turns)
    settled = [t for t in talks if t.state.finished]
    assert len(settled) >= 12
    assert all(t.state.final_label == ("lime" if i % 3 != 1 else "lemon")
               for i, t in enumerate(talks) if t.state.finished)


def test_act_level_simulator_without_templates():
    tutor = TutorSimulator(NgramTutor.fit(load_corpus().dialogues, 3, ["obj"]))
    talk = converse(DialogueManager(RULES, CONFIG), tutor, start_object("o", Perception(None, 0.0), 1.0),
                    {"obj": "kettle"}, np.random.default_rng(0))
    assert talk.exchanges[0].acts == parse_acts("ask()")
    assert talk.state.final_label == "kettle" and talk.reward == 10 - talk.state.cost


def test_shipped_learner_loads_for_every_setting():
    from dialogue.manager import load_learner

    for setting in ("FT", "RT", "RLT"):
        learner = load_learner(CentroidPerceiver(), CONFIG, setting)
        assert learner.threshold == (1.0 if setting == "FT" else CONFIG.threshold.initial)
        assert learner.meet(np.ones((2, 3))).acts == parse_acts("ask()")
