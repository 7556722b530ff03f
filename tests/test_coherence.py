"""Issue 18: the coherent simulated tutor (rules as data, renormalised), and the independent referee."""

from __future__ import annotations

import numpy as np
import pytest

from dialogue.acts import parse_acts
from dialogue.coherence import check_dialogue, check_dialogues
from dialogue.config import Config
from dialogue.corpus import load_corpus
from dialogue.manager import DialogueManager
from dialogue.perception import Perception
from dialogue.policies.control import ACTIONS, action_mask
from dialogue.policies.rules import load_rules
from dialogue.robot import Robot, converse
from dialogue.simulator import END, NgramTutor, TutorSimulator, delexicalise
from dialogue.state import HistoryTurn, start_object
from dialogue.tutor_rules import load_tutor_rules
from robotio.yamlfile import YamlError

CONFIG = Config()
CORPUS = load_corpus()
VALUES = sorted(CORPUS.values("obj"))
RULES = load_rules(CONFIG.paths.resolve("policies") / "rules.yaml")


def turns(*pairs):
    return [(speaker, parse_acts(acts)) for speaker, acts in pairs]


def history(*pairs):
    return [HistoryTurn(speaker, parse_acts(acts)) for speaker, acts in pairs]


# ----------------------------------------------------------------------------- the referee


@pytest.mark.parametrize(("dialogue", "truth", "expected"), [
    # "nope" then "good job" to a learner that only listened: nothing stands to praise
    (turns(("L", "polar(obj=lemon)"), ("T", "reject()"), ("L", "listen()"), ("T", "ack()")), "lime",
     [(3, "confirm-wrong")]),
    (turns(("L", "polar(obj=lemon)"), ("T", "ack()")), "lime", [(1, "confirm-wrong")]),
    (turns(("L", "polar(obj=lime)"), ("T", "ack()")), "lime", []),
    (turns(("L", "polar(obj=lime)"), ("T", "reject()")), "lime", [(1, "reject-right")]),
    # a correction after the learner acknowledged the right label: correcting what it confirmed
    (turns(("L", "polar(obj=lemon)"), ("T", "reject(); inform(obj=lime)"), ("L", "ack(obj=lime)"),
           ("T", "reject()")), "lime", [(3, "reject-right")]),
    (turns(("L", "ask()"), ("T", "inform(obj=lemon)")), "lime", [(1, "teach-wrong")]),
    (turns(("L", "ask()"), ("T", "inform(obj=lime)"), ("L", "ack(obj=lime)"), ("T", "ask()")), "lime",
     [(3, "question-after-close")]),
    (turns(("L", "ask()"), ("T", "inform(obj=lime)"), ("L", "ack(obj=lime)"), ("T", "ack(); bye()")), "lime", []),
    # the learner's side
    (turns(("L", "ack()"), ("T", ""), ("L", "ack()")), "lime", [(2, "ack-twice")]),
    (turns(("L", "listen()"), ("T", ""), ("L", "listen()"), ("T", ""), ("L", "listen()")), "lime",
     [(4, "listen-thrice")]),
    (turns(("L", "ask()"), ("T", "inform(obj=lime)"), ("L", "ack(obj=lime)"), ("T", "ack()"), ("L", "ask()")),
     "lime", [(4, "after-close")]),
])
def test_the_referee_names_each_incoherent_turn(dialogue, truth, expected):
    found = check_dialogue(dialogue, {"obj": truth})
    assert sorted(found.tutor + found.learner) == expected


def test_the_referee_reads_what_the_learner_understood_for_its_side():
    # The tutor meant "good job"; the learner heard a label and acknowledged it: no closing yet
    # by what it heard, and the tutor's correction lets it speak again.
    dialogue = [("L", parse_acts("ask()")), ("T", parse_acts("inform(obj=lime)"), parse_acts("inform(obj=lemon)")),
                ("L", parse_acts("ack(obj=lemon)")), ("T", parse_acts("reject(); inform(obj=lime)")),
                ("L", parse_acts("ack(obj=lime)"))]
    found = check_dialogue(dialogue, {"obj": "lime"})
    assert found.tutor == [] and found.learner == []


def test_the_corpus_is_coherent_by_the_referee():
    found = check_dialogues((d.turns, d.truth) for d in CORPUS.dialogues)
    assert found.tutor_turns > 500 and found.tutor == []


# ----------------------------------------------------------------------------- the rule table


def test_the_shipped_table_holds_the_issue_s_rules():
    assert {r.id for r in load_tutor_rules().rules} >= {"confirm-only-a-right-guess", "reject-only-a-wrong-guess"}


@pytest.mark.parametrize(("rule", "message"), [
    ("acts: [shout]\n    never: true", r"tutor.yml:4: rules.0.acts: .*unknown tutor act 'shout'"),
    ("acts: [ack]\n    never: true\n    only_when: {closed: true}", "exactly one of"),
    ("acts: [ask]\n    values: [right]\n    never: true", "only acts with values"),
])
def test_a_broken_table_is_refused_with_its_line(tmp_path, rule, message):
    bad = tmp_path / "tutor.yml"
    bad.write_text(f"version: 1\nrules:\n  - id: a\n    {rule}\n")
    with pytest.raises(YamlError, match=message):
        load_tutor_rules(bad)


def test_choices_are_the_model_s_renormalised_over_coherent_turns():
    model = NgramTutor.fit(CORPUS.dialogues, 3, ["obj"])
    tokens = delexicalise(history(("L", "polar(obj=lemon)"), ("T", "reject()"), ("L", "listen()")), {"obj": "lime"})
    raw = model.distribution(tokens)
    words, p = model._choices(tokens)
    assert "T:ack()" not in words and "T:reject()" not in words  # nothing stands to confirm or reject
    assert END in words and "T:inform(obj=+)" in words  # silence and teaching are always coherent
    assert set(words) == model.allowed_tokens(tokens) & set(raw)
    ratio = p / np.array([raw[w] for w in words])
    assert np.allclose(ratio, ratio[0])  # the model's own proportions, not rewritten


def test_a_table_that_forbids_teaching_makes_the_tutor_stop_teaching(tmp_path):
    """The table, not code, decides: forbid inform and the tutor never informs."""
    text = (CONFIG.paths.resolve("corpora") / "coherence" / "tutor.yml").read_text()
    table = tmp_path / "tutor.yml"
    table.write_text(text + "  - id: no-teaching\n    acts: [inform]\n    never: true\n")
    model = NgramTutor.fit(CORPUS.dialogues, 3, ["obj"], rules=load_tutor_rules(table))
    rng = np.random.default_rng(0)
    asked = history(("L", "ask()"))
    assert all(a.name != "inform" for _ in range(200) for a in model.respond(asked, {"obj": "lime"}, rng))


class RandomLearner:
    """Any possible action: a learner that walks the tutor into every corner."""

    def __init__(self, seed):
        self.rng = np.random.default_rng(seed)

    def choose(self, state):
        legal = [a for a, ok in zip(ACTIONS, action_mask(state), strict=True) if ok]
        return legal[int(self.rng.integers(len(legal)))]


def simulate(tutor, policy, n, seed=0):
    robot = Robot(DialogueManager(policy, CONFIG), None, None, CONFIG, seed=seed)
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        truth = VALUES[int(rng.integers(len(VALUES)))]
        confidence = float(rng.random())
        predicted = truth if rng.random() < confidence else VALUES[int(rng.integers(len(VALUES)))]
        talk = converse(robot, tutor, {"obj": truth}, rng, perception=Perception(predicted, confidence),
                        object_id=f"o{i}")
        out.append((talk.exchanges, {"obj": truth}))
    return out


def test_the_coherent_tutor_passes_the_referee_where_the_plain_n_gram_does_not():
    coherent = TutorSimulator(NgramTutor.fit(CORPUS.dialogues, 3, ["obj"]))
    plain = TutorSimulator(NgramTutor.fit(CORPUS.dialogues, 3, ["obj"], coherent=False))
    assert check_dialogues(simulate(coherent, RandomLearner(1), 300)).tutor == []
    assert len(check_dialogues(simulate(plain, RandomLearner(1), 300)).tutor) > 10


def test_the_learner_is_coherent_by_the_referee():
    coherent = TutorSimulator(NgramTutor.fit(CORPUS.dialogues, 3, ["obj"]))
    for policy in (RULES, RandomLearner(2)):
        found = check_dialogues(simulate(coherent, policy, 300, seed=3))
        assert found.learner == [], found.counts()


# ----------------------------------------------------------------------------- after the closing acknowledgement


def test_after_its_closing_acknowledgement_only_a_no_or_a_question_makes_the_learner_speak():
    manager = DialogueManager(RULES, CONFIG)
    opened = manager.open(start_object("o", Perception("lemon", 0.7), 0.95)).state
    done = manager.turn(opened, parse_acts("reject(); inform(obj=lime)")).state
    assert done.finished and done.learner_acts == parse_acts("ack(obj=lime)")
    # "good job" misheard as "good jar": a label without a "no" leaves the settled label alone
    for heard in ("inform(obj=food_jar)", "ack(); inform(obj=food_jar)", "ack(obj=food_jar)"):
        after = manager.turn(done, parse_acts(heard))
        assert after.acts == () and after.state.finished and after.state.taught == "lime", heard
    corrected = manager.turn(done, parse_acts("reject(); inform(obj=lemon)"))
    assert corrected.state.taught == "lemon" and corrected.acts == parse_acts("ack(obj=lemon)")
    assert manager.turn(done, parse_acts("ask()")).acts == parse_acts("inform(obj=lime)")


class MishearingTutor:
    """Names the object once, and the learner hears another label; then it says nothing."""

    def respond(self, history, truth, rng):
        if len(history) > 1:
            return (), "", ()
        return parse_acts(f"inform(obj={truth['obj']})"), "", parse_acts("inform(obj=lemon)")


def test_a_misheard_label_acknowledged_earns_no_success_reward():
    from dialogue.envs import DialogueEnv

    env = DialogueEnv(MishearingTutor(), CONFIG)
    env.reset(options={"state": start_object("o", Perception(None, 0.0), 1.0), "truth": {"obj": "lime"}})
    _, r1, *_ = env.step("wh")
    _, r2, terminated, _, _ = env.step("ack")
    assert terminated and env.state.final_label == "lemon"
    assert r1 + r2 == -5.0  # the tutor's inform, and no 10: the tutor never taught a lemon
