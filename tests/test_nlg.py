"""The NLG: templates chosen by corpus frequency, articles, readable values, and it says what it means."""

from __future__ import annotations

import textwrap
from collections import Counter

import numpy as np
import pytest

from dialogue.acts import Act, parse_acts
from dialogue.corpus import load_corpus
from dialogue.nlg import NlgError, load_nlg, required_signatures, sample_acts, typical_context
from dialogue.nlu import load_nlu
from robotio import YamlError


@pytest.fixture(scope="module")
def nlu():
    return load_nlu()


@pytest.fixture(scope="module")
def learner(nlu):
    return load_nlg(speaker="learner", nlu=nlu)


@pytest.fixture(scope="module")
def tutor(nlu):
    return load_nlg(speaker="tutor", nlu=nlu)


VALUES = {
    "obj": ["apple", "coffee_mug", "scissors", "kettle", "orange", "instant_noodles", "umbrella", "soda_can"],
    # (never obj=orange with color=orange: "an orange orange" reads as a stutter)
    "color": ["red", "grey", "orange"],
    "shape": ["round", "cylindrical"],
}


@pytest.mark.parametrize("speaker", ["learner", "tutor"])
def test_every_template_parses_back_to_its_acts(nlu, speaker, learner, tutor):
    nlg = learner if speaker == "learner" else tutor
    failures = []
    for signature, templates in nlg.templates.items():
        for i in range(len(VALUES["obj"])):
            values = {a: vs[i % len(vs)] for a, vs in VALUES.items()}
            acts = sample_acts(signature, values)
            if acts == (Act("listen"),):
                continue
            expected = tuple(nlg.canonical(a) for a in acts)
            for template in templates:
                text = nlg.fill(template.text, acts)
                got = nlu.parse(text, typical_context(acts))
                if got != expected:
                    failures.append(f"{text!r} -> {got} (want {expected})")
    assert not failures, "\n".join(failures)


def test_realise_with_rng_parses_back(nlu, learner):
    rng = np.random.default_rng(7)
    for acts_text in ["polar(obj=stapler)", "ask()", "ack(obj=lime)", "dont_know()", "ask(attr=color)"]:
        acts = parse_acts(acts_text)
        for _ in range(20):
            assert nlu.parse(learner.realise(acts, rng), typical_context(acts)) == acts


def test_articles_and_readable_values(learner):
    assert learner.with_article("obj", "apple") == "an apple"
    assert learner.with_article("obj", "stapler") == "a stapler"
    assert learner.with_article("obj", "scissors") == "a pair of scissors"
    assert learner.with_article("obj", "umbrella") == "an umbrella"
    assert learner.readable("obj", "coffee_mug") == "coffee mug"
    assert learner.readable("obj", "remote_control") == "remote control"


def test_same_seed_same_words_and_frequencies_follow_the_corpus(learner):
    acts = parse_acts("polar(obj=apple)")
    first = [learner.realise(acts, np.random.default_rng(3)) for _ in range(5)]
    assert first == [learner.realise(acts, np.random.default_rng(3)) for _ in range(5)]
    rng = np.random.default_rng(0)
    drawn = Counter(learner.realise(acts, rng) for _ in range(4000))
    probabilities = learner.probabilities("polar(obj)")
    for template, p in zip(learner.templates["polar(obj)"], probabilities, strict=True):
        said = learner.fill(template.text, acts)
        assert drawn[said] / 4000 == pytest.approx(p, abs=0.03)


def test_selection_probability_is_proportional_to_corpus_counts(tmp_path, nlu):
    (tmp_path / "learner.yml").write_text(textwrap.dedent("""\
        version: 1
        speaker: learner
        templates:
          ask():
            - what is this?
            - what is this object?
            - what do you call this?
    """))
    (tmp_path / "c.yml").write_text(textwrap.dedent("""\
        version: 1
        dialogues:
          - id: a
            truth: {obj: apple}
            initiative: learner
            turns:
              - L: What is this?
                acts: ask()
              - T: an apple
                acts: inform(obj=apple)
              - L: what is this object
                acts: ask()
              - L: what is this?
                acts: ask()
              - L: what's that thing?
                acts: ask()
    """))
    nlg = load_nlg(tmp_path, load_corpus(tmp_path / "c.yml"), "learner", nlu)
    assert [t.count for t in nlg.templates["ask()"]] == [2, 1, 0]
    assert nlg.probabilities("ask()").tolist() == pytest.approx([2 / 3, 1 / 3, 0])
    assert nlg.unmatched == [("ask()", "what's that thing?")]
    assert nlg.realise(parse_acts("ask()")) == "what is this?"  # no rng: the most frequent


def test_multi_act_turns_fall_back_to_act_by_act(nlu, learner, tutor):
    text = learner.realise(parse_acts("ack(obj=apple); ask(attr=color)"))
    assert nlu.parse(text, parse_acts("inform(obj=apple)")) == parse_acts("ack(obj=apple); ask(attr=color)")
    text = tutor.realise(parse_acts("inform(obj=apple, color=red)"))
    assert nlu.parse(text) == parse_acts("inform(obj=apple, color=red)")
    # Placeholders take the acts' values in order.
    text = tutor.fill("no, it is not {obj}, it is {obj:a}.", parse_acts("reject(obj=shampoo); inform(obj=stapler)"))
    assert text == "no, it is not shampoo, it is a stapler."


def test_acts_without_template_are_named(learner):
    with pytest.raises(NlgError, match=r"no learner template for reject\(obj\)"):
        learner.realise(parse_acts("reject(obj=apple)"))


def test_learner_templates_cover_every_act_the_policy_may_choose(nlu, learner):
    for signature in required_signatures(nlu.attributes, nlu.default_attribute, "learner"):
        assert learner.can_realise(sample_acts(signature, {a: nlu.values(a)[0] for a in nlu.attributes})), signature


def test_a_template_bound_to_a_context_is_said_and_counted_only_there(tmp_path, nlu):
    (tmp_path / "learner.yml").write_text(textwrap.dedent("""\
        version: 1
        speaker: learner
        smoothing: 0.5
        templates:
          ask():
            - what is this?
            - {say: then what is it?, after: [reject]}
    """))
    (tmp_path / "c.yml").write_text(textwrap.dedent("""\
        version: 1
        dialogues:
          - id: a
            truth: {obj: apple}
            initiative: learner
            turns:
              - L: then what is it?
                acts: ask()
              - T: an apple
                acts: inform(obj=apple)
              - L: is this a lime?
                acts: polar(obj=lime)
              - T: no
                acts: reject()
              - L: then what is it?
                acts: ask()
    """))
    nlg = load_nlg(tmp_path, load_corpus(tmp_path / "c.yml"), "learner", nlu)
    assert [t.count for t in nlg.templates["ask()"]] == [0, 1]  # the opening one is not credited
    assert nlg.unmatched == [("ask()", "then what is it?"), ("polar(obj)", "is this a lime?")]
    ask, rng = parse_acts("ask()"), np.random.default_rng(0)
    assert {nlg.realise(ask, rng) for _ in range(50)} == {"what is this?"}
    after_no = {nlg.realise(ask, rng, parse_acts("reject()")) for _ in range(50)}
    assert after_no == {"what is this?", "then what is it?"}
    assert nlg.realise(ask, after=parse_acts("reject()")) == "then what is it?"  # the most frequent there


def test_the_robot_never_opens_with_then_what_is_it(learner):
    rng = np.random.default_rng(1)
    openers = Counter(learner.realise(parse_acts("ask()"), rng) for _ in range(400))
    assert "then what is it?" not in openers and "what is it then?" not in openers
    assert len(openers) >= 4


def test_a_context_that_names_an_unknown_act_is_reported(tmp_path, nlu):
    (tmp_path / "learner.yml").write_text(textwrap.dedent("""\
        version: 1
        speaker: learner
        templates:
          ask():
            - what is this?
            - {say: then what is it?, after: [refuse]}
    """))
    with pytest.raises(YamlError, match=r"learner.yml:6: .*after: unknown dialogue act 'refuse'"):
        load_nlg(tmp_path, load_corpus(), "learner", nlu)


def test_template_with_unknown_slot_is_reported_with_its_line(tmp_path, nlu):
    (tmp_path / "learner.yml").write_text(textwrap.dedent("""\
        version: 1
        speaker: learner
        templates:
          polar(obj):
            - is this {obj:a}?
            - is it {colour}?
    """))
    with pytest.raises(YamlError, match=r"learner.yml:6: .*slot \{colour\}"):
        load_nlg(tmp_path, load_corpus(), "learner", nlu)


def test_a_seeded_realisation_draws_the_template_rng_choice_would():
    """Remembering each signature's draw probabilities changes no words: the template drawn is
    the one ``rng.choice(len(templates), p=p)`` draws from the same generator."""
    nlg = load_nlg(speaker="learner")
    previous_turns = [(), parse_acts("reject()"), parse_acts("inform(obj=apple)"), parse_acts("polar(obj=lime)")]
    for signature, templates in list(nlg.templates.items())[:40]:
        for after in previous_turns:
            names = frozenset(a.name for a in after)
            fits = np.array([t.fits(names) for t in templates])
            fits = fits if fits.any() else np.ones(len(templates), bool)
            p = nlg.probabilities(signature) * fits
            p = p / p.sum() if p.sum() > 0 else fits / fits.sum()
            for seed in range(25):
                expected = int(np.random.default_rng(seed).choice(len(templates), p=p))
                _, cdf = nlg._choices(signature, names)
                assert int(cdf.searchsorted(np.random.default_rng(seed).random(), side="right")) == expected
