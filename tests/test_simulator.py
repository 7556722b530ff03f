"""The n-gram simulated tutor: fit on held-out dialogues, act frequencies, truthfulness, ASR noise."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest

from dialogue.acts import parse_acts
from dialogue.corpus import load_corpus
from dialogue.simulator import NgramTutor, asr_corrupt, delexicalise, held_out_split
from dialogue.state import Turn

CORPUS = load_corpus()
OBJ_ONLY = [d for d in CORPUS.dialogues if all(set(a.attributes) <= {"obj"} for t in d.turns for a in t.acts)]

#: Stated tolerance: total variation distance between the simulated and the corpus
#: distribution of tutor act names, with the learner's side replayed from the corpus.
ACT_FREQUENCY_TOLERANCE = 0.08


def test_tokens_carry_correctness_and_initiative():
    turns = [Turn("T", parse_acts("ask()")), Turn("L", parse_acts("polar(obj=lemon)")),
             Turn("T", parse_acts("reject(obj=lemon); inform(obj=lime)"))]
    assert delexicalise(turns, {"obj": "lime"}) == [
        "L:listen()", "T:ask()", "L:polar(obj=-)", "T:reject(obj=-); inform(obj=+)"]


def test_simulated_tutor_reproduces_corpus_act_frequencies():
    model = NgramTutor.fit(OBJ_ONLY, order=3, attributes=["obj"])
    rng = np.random.default_rng(0)
    real, simulated = Counter(), Counter()
    for _ in range(40):
        for d in OBJ_ONLY:
            for i, turn in enumerate(d.turns):
                if turn.speaker != "T":
                    continue
                real.update(a.name for a in turn.acts)
                simulated.update(a.name for a in model.respond(d.turns[:i], d.truth, rng))
    names = set(real) | set(simulated)
    p = {n: real[n] / sum(real.values()) for n in names}
    q = {n: simulated[n] / sum(simulated.values()) for n in names}
    distance = 0.5 * sum(abs(p[n] - q[n]) for n in names)
    assert distance < ACT_FREQUENCY_TOLERANCE, (distance, real, simulated)


def test_fit_on_held_out_dialogues_beats_a_unigram():
    train, test = held_out_split(OBJ_ONLY, 0.3)
    assert train and test
    trigram = NgramTutor.fit(train, order=3).evaluate(test)
    unigram = NgramTutor.fit(train, order=1).evaluate(test)
    assert trigram.turns == unigram.turns > 0
    assert trigram.perplexity < unigram.perplexity
    assert trigram.turn_match > unigram.turn_match
    assert 0 < trigram.turn_match <= 1 and np.isfinite(trigram.perplexity)


def test_the_simulator_knows_the_true_label():
    model = NgramTutor.fit(OBJ_ONLY, order=3, attributes=["obj"])
    rng = np.random.default_rng(1)
    history = [Turn("L", parse_acts("polar(obj=lemon)"))]
    for _ in range(200):
        acts = model.respond(history, {"obj": "lime"}, rng)
        for act in acts:
            if act.name == "inform":
                assert act["obj"] == "lime"
            if act.name == "reject" and act.slots:
                assert act["obj"] == "lemon"  # "it's not a lemon": the learner's wrong guess
            assert act.name != "ack" or not act.slots or act["obj"] == "lime"
    assert model.most_likely(history, {"obj": "lemon"}) == parse_acts("ack()")


def test_after_a_question_the_tutor_names_the_object():
    model = NgramTutor.fit(OBJ_ONLY, order=3, attributes=["obj"])
    history = [Turn("L", parse_acts("ask()"))]
    assert model.most_likely(history, {"obj": "kettle"}) == parse_acts("inform(obj=kettle)")


def test_sampling_is_seeded():
    model = NgramTutor.fit(OBJ_ONLY, order=3)
    history = [Turn("L", parse_acts("listen()"))]
    draw = lambda seed: [model.respond(history, {"obj": "pear"}, rng) for rng in [np.random.default_rng(seed)] for _ in range(20)]  # noqa: E731
    assert draw(7) == draw(7)


def test_attribute_filter_and_empty_corpus():
    model = NgramTutor.fit(CORPUS.dialogues, order=2, attributes=["obj"])
    assert all("color" not in token and "shape" not in token for token in model.vocabulary)
    with pytest.raises(ValueError, match="no corpus dialogue"):
        NgramTutor.fit([], order=2)


def test_asr_noise_rate_is_what_was_asked():
    rng = np.random.default_rng(0)
    words = ("this is a red apple " * 400).split()
    heard = asr_corrupt(" ".join(words), 0.2, rng, ["pear"], deletion_share=0.0).split()
    assert len(heard) == len(words)
    assert sum(a != b for a, b in zip(words, heard, strict=True)) / len(words) == pytest.approx(0.2, abs=0.03)
    deleted = asr_corrupt(" ".join(words), 0.2, rng, ["pear"], deletion_share=1.0).split()
    assert len(deleted) / len(words) == pytest.approx(0.8, abs=0.03)
