"""The NLU: utterances to acts, per the DESIGN.md contract (table-driven, held-out phrasings)."""

from __future__ import annotations

import pytest

from dialogue.acts import Act, format_acts, parse_acts
from dialogue.nlu import NluError, load_nlu
from tests.nlu_heldout import HELDOUT


@pytest.fixture(scope="module")
def nlu():
    return load_nlu()


def parse(nlu, text, context=""):
    return format_acts(nlu.parse(text, parse_acts(context)))


# Behaviours the issue names, one row each; none of these sentences is in the corpus.
@pytest.mark.parametrize(("text", "context", "expected"), [
    ("no, it's a lime", "polar(obj=lemon)", "reject(); inform(obj=lime)"),
    ("it's not a shampoo", "polar(obj=shampoo)", "reject(obj=shampoo)"),
    ("no, it is not shampoo, it is a stapler.", "polar(obj=shampoo)", "reject(obj=shampoo); inform(obj=stapler)"),
    ("yes. and the shape?", "polar(obj=banana)", "ack(); ask(attr=shape)"),
    ("um it's uh a lemon", "", "inform(obj=lemon)"),
    ("IT'S A LEMON!!!", "", "inform(obj=lemon)"),
    ("it's a a lemon", "", "inform(obj=lemon)"),
    ("this is a stapeler", "", "inform(obj=stapler)"),
    ("it's a bananna", "", "inform(obj=banana)"),
    ("this is a kettle", "", "inform(obj=kettle)"),
    ("this is a remote control", "", "inform(obj=remote_control)"),
    ("orange", "ask(attr=color)", "inform(color=orange)"),
    ("orange", "ask()", "inform(obj=orange)"),
    ("it's an orange", "", "inform(obj=orange)"),
    ("it's orange", "", "inform(color=orange)"),
    ("a mug", "ask()", "inform(obj=coffee_mug)"),
    ("that's my mobile phone", "", "inform(obj=cell_phone)"),
    ("it's a can of soda", "", "inform(obj=soda_can)"),
    ("a pair of scissors", "ask()", "inform(obj=scissors)"),
    ("what colour is it?", "", "ask(attr=color)"),
    ("what is this?", "", "ask()"),
    ("is this an apple?", "", "polar(obj=apple)"),
    ("I don't know", "ask()", "dont_know()"),
    ("say that again?", "", "repeat()"),
    ("hello", "", "greet()"),
    ("bye", "", "bye()"),
    ("good job", "ack(obj=apple)", "ack()"),
    ("yes, it's yellow", "polar(color=yellow)", "ack(color=yellow)"),
    ("it is white and round", "", "inform(color=white, shape=round)"),
])
def test_named_behaviours(nlu, text, context, expected):
    assert parse(nlu, text, context) == expected


# Ordinary words near a vocabulary word are not "corrected" into it.
@pytest.mark.parametrize("text", ["this is a union", "it's a melon", "it's a table"])
def test_no_false_fuzzy_matches(nlu, text):
    acts = nlu.parse(text)
    assert len(acts) == 1 and acts[0].name == "inform"
    assert acts[0]["obj"] not in nlu.values("obj")


def test_bare_unknown_word_is_a_label_only_after_a_question(nlu):
    assert parse(nlu, "kettle", "ask()") == "inform(obj=kettle)"
    assert parse(nlu, "kettle") == ""


@pytest.mark.parametrize("text", ["", "   ", "?!", "hmm", "the weather is nice today"])
def test_nothing_to_understand_gives_no_acts(nlu, text):
    assert nlu.parse(text) == ()


def test_heldout_phrasings_parse_well_above_95_percent(nlu):
    wrong = [(t, c, e, parse(nlu, t, c)) for c, t, e in HELDOUT if parse(nlu, t, c) != e]
    accuracy = 1 - len(wrong) / len(HELDOUT)
    assert accuracy >= 0.97, f"{accuracy:.3f}: " + "; ".join(f"{t!r} -> {g!r} (want {e!r})" for t, _, e, g in wrong)


def test_output_is_deterministic_and_hashable(nlu):
    a = nlu.parse("no, it's a lime")
    assert a == nlu.parse("no, it's a lime") and hash(a) == hash(nlu.parse("no, it's a lime"))


def test_bytes_must_be_utf8(nlu):
    assert format_acts(nlu.parse(b"it's a lime")) == "inform(obj=lime)"
    with pytest.raises(NluError, match="not UTF-8"):
        nlu.parse(b"it's a \xff lime")
    with pytest.raises(NluError, match="must be text"):
        nlu.parse(42)


def test_attributes_and_values(nlu):
    assert nlu.attributes == ("obj", "color", "shape")
    assert len(nlu.values("obj")) == 51 and "coffee_mug" in nlu.values("obj")
    assert "orange" in nlu.values("color")
    assert nlu.forms("obj", "coffee_mug")[0] == "coffee mug"
    with pytest.raises(KeyError, match="unknown attribute 'size'"):
        nlu.values("size")


def test_every_category_is_understood_by_its_first_form(nlu):
    for value in nlu.values("obj"):
        form = nlu.forms("obj", value)[0]
        assert nlu.parse(f"this is a {form}") == (Act.of("inform", obj=value),), value


# ------------------------------------------------------------------ n-best


def test_nbest_pools_hypotheses_that_agree(nlu):
    result = nlu.parse_nbest([("it's a lime", 0.5), ("it's a line", 0.3), ("it's lime", 0.2)])
    assert result.acts == (Act.of("inform", obj="lime"),)
    # "it's lime" means the same (lime is only a category); "it's a line" is a new label.
    assert result.confidence == pytest.approx(0.7)
    assert result.hypothesis == 0


def test_nbest_prefers_understood_alternatives_and_rank_weights_without_scores(nlu):
    result = nlu.parse_nbest([("hmm mm", None), ("a stapler", None)], parse_acts("ask()"))
    assert result.acts == (Act.of("inform", obj="stapler"),)
    assert result.confidence == pytest.approx((1 / 2) / (1 + 1 / 2))
    assert result.hypothesis == 1


def test_nbest_majority_beats_top_hypothesis(nlu):
    result = nlu.parse_nbest([("no", 0.4), ("yes", 0.35), ("yeah", 0.25)])
    assert result.acts == (Act("ack"),)
    assert result.confidence == pytest.approx(0.6)


def test_nbest_rejects_bad_scores(nlu):
    with pytest.raises(NluError, match="confidence"):
        nlu.parse_nbest([("yes", float("nan"))])
    with pytest.raises(NluError, match="confidence"):
        nlu.parse_nbest([("yes", 1.5)])
    assert nlu.parse_nbest([]).acts == ()


def test_parse_remembers_acts_without_changing_them(monkeypatch):
    """Repeated utterances are parsed once; the cache is bounded and keyed by the context too."""
    import dialogue.nlu as nlu_module
    from dialogue.acts import format_acts, parse_acts

    nlu = nlu_module.load_nlu()
    fresh = nlu_module.load_nlu()
    monkeypatch.setattr(nlu_module, "PARSE_CACHE", 3)
    asked = parse_acts("ask(attr=color)")
    first = nlu.parse("orange", asked)
    assert nlu.parse("orange", asked) is first  # from the cache
    assert format_acts(first) == "inform(color=orange)"
    assert nlu.parse("orange") == fresh._parse("orange", (), None)  # another context, another parse
    for text in ("yes", "no", "this is a kettle", "good job"):
        assert nlu.parse(text) == fresh._parse(text, (), None)
    assert len(nlu._parsed) <= 3
