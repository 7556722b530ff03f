"""Property tests of the NLU: it never raises on text, stays fast on huge input, is deterministic."""

from __future__ import annotations

import time

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dialogue.acts import Act, parse_acts
from dialogue.nlu import NluError, load_nlu

NLU = load_nlu()
WORDS = ["no", "yes", "it's", "a", "an", "lime", "orange", "not", "what", "colour", "is", "this",
         "stapeler", "um", ",", ".", "?", "and", "the", "shape", "kettle", "right", "I", "don't", "know"]
CONTEXTS = [(), parse_acts("ask()"), parse_acts("ask(attr=color)"), parse_acts("polar(obj=apple)")]


@given(st.text(max_size=300), st.sampled_from(CONTEXTS))
def test_never_raises_on_any_text(text, context):
    acts = NLU.parse(text, context)
    assert isinstance(acts, tuple) and all(isinstance(a, Act) for a in acts)
    for act in acts:
        act.check_attributes(NLU.attributes)


@given(st.lists(st.sampled_from(WORDS), max_size=40), st.sampled_from(CONTEXTS))
def test_word_salad_is_deterministic(words, context):
    text = " ".join(words)
    assert NLU.parse(text, context) == NLU.parse(text, context)


@given(st.binary(max_size=200))
def test_bytes_are_understood_or_rejected_cleanly(data):
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        with pytest.raises(NluError, match="not UTF-8"):
            NLU.parse(data)
    else:
        assert NLU.parse(data) == NLU.parse(text)


# A hang guard, not a speed test (benchmarks/nlu.py measures speed): a pattern that
# backtracked exponentially would take minutes on 10,000 characters, not a second.
HANG_LIMIT_S = 10.0


@settings(max_examples=10, deadline=None)
@given(st.text(min_size=1, max_size=40), st.sampled_from(CONTEXTS))
def test_ten_thousand_characters_take_bounded_time(unit, context):
    text = (unit * (10_000 // len(unit) + 1))[:10_000]
    start = time.perf_counter()
    NLU.parse(text, context)
    assert time.perf_counter() - start < HANG_LIMIT_S


def test_ten_thousand_characters_of_real_words_are_still_understood():
    text = " ".join(WORDS * 400)[:10_000]
    start = time.perf_counter()
    acts = NLU.parse(text)
    assert time.perf_counter() - start < HANG_LIMIT_S
    assert acts  # long input is understood, not refused
