"""Issue 14: the NLU understands real tutors' phrasings, family by family, and learns no junk labels.

The held-out rows (tests/nlu_families.py) were written before reading grammars/.
Targets: at least 95% exact acts overall and at least 90% in every family.
"""

from __future__ import annotations

import re

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dialogue.acts import format_acts, parse_acts
from dialogue.nlu import load_nlu
from tests.nlu_families import FAMILIES, ROWS

NLU = load_nlu()


def parse(text, context=""):
    return format_acts(NLU.parse(text, parse_acts(context)))


def family_accuracy(nlu=NLU) -> dict[str, tuple[int, int, list]]:
    """family -> (right, rows, misses [(context, text, got, expected)])."""
    out = {}
    for family, rows in FAMILIES.items():
        misses = []
        for context, text, expected in rows:
            got = format_acts(nlu.parse(text, parse_acts(context)))
            if got != expected:
                misses.append((context, text, got, expected))
        out[family] = (len(rows) - len(misses), len(rows), misses)
    return out


def report(result) -> str:
    lines = [f"{family:24s} {right:3d}/{total:<3d} {right / total:6.1%}" for family, (right, total, _) in result.items()]
    for family, (_, _, misses) in result.items():
        lines += [f"  {family}: {t!r} after {c!r} -> {g!r}, want {e!r}" for c, t, g, e in misses]
    return "\n".join(lines)


def test_the_set_is_large_and_covers_every_family():
    assert len(ROWS) >= 150
    assert all(len(rows) >= 10 for rows in FAMILIES.values())
    for _, context, _, expected in ROWS:
        parse_acts(context), parse_acts(expected)  # well-formed


def test_every_family_at_least_90_percent_and_95_overall(capsys):
    result = family_accuracy()
    right = sum(r for r, _, _ in result.values())
    table = report(result) + f"\n{'all':24s} {right:3d}/{len(ROWS):<3d} {right / len(ROWS):6.1%}"
    with capsys.disabled():
        print("\nper-family accuracy (tests/nlu_families.py):\n" + table)
    assert right / len(ROWS) >= 0.95, table
    assert all(r / total >= 0.90 for r, total, _ in result.values()), table


# ------------------------------------------------------------------ mechanics, one row each


@pytest.mark.parametrize(("context", "text", "expected"), [
    # a verdict with no guess in context names no value
    ("", "the colour is right", "ack()"),
    ("ask()", "wrong shape", "reject()"),
    # "not an apple, it's an apple" says the same words twice: kept as said
    ("", "not an apple, it's an apple", "reject(obj=apple); inform(obj=apple)"),
    # other words for the same value: a choice of words, not a rejection
    ("", "it's a jug, not a pitcher", "inform(obj=pitcher)"),
    # "okay" alone confirms; opening a longer turn it is a discourse marker
    ("", "okay", "ack()"),
    ("", "okay. this is a lime", "inform(obj=lime)"),
    # "no, try again" is one rejection
    ("polar(obj=apple)", "no, try again", "reject()"),
    # after the other speaker's acknowledgement, only an echo fuses into it
    ("ack(obj=banana)", "yes, a banana", "ack(obj=banana)"),
    ("ack(obj=banana)", "yes, and it's yellow", "ack(); inform(color=yellow)"),
    # markup glued to words is no word; emoji between words do not stop the value
    ("", "this is a {obj}", ""),
    ("", "this is a ☕ mug", "inform(obj=coffee_mug)"),
    ("ask()", "LİME", "inform(obj=lime)"),
    # an either-or question about a new label is still a question
    ("", "is it a kettle or a teapot?", "ask()"),
])
def test_mechanics(context, text, expected):
    assert parse(text, context) == expected


def test_sound_alike_spellings_are_not_a_licence_for_long_words():
    for word in ("pitchfork", "keyboardist", "notepaper", "cellulose", "orangeade"):
        assert parse(f"this is a {word}") == f"inform(obj={word})"
    assert parse("this is a flashlite") == "inform(obj=flashlight)"


# ------------------------------------------------------------------ no junk labels (point 5)

FRAMES = ["this is a ", "this is an ", "this is the ", "it's ", "it's called a ", "that's my ", "this is ",
          "it is known as a ", "we call this a ", "no, it's a ", "here is a ", ""]
CONTEXTS = [(), parse_acts("ask()"), parse_acts("polar(obj=apple)"), parse_acts("dont_know()")]
LABEL = re.compile(r"[a-z]{2,}(?:_[a-z]{2,})*\Z")
NOT_LABELS = (NLU.grammar.language.stop_words | NLU.grammar.language.never_labels
              | {d for d in NLU.grammar.language.determiners if " " not in d})
KNOWN = {a: set(NLU.values(a)) for a in NLU.attributes}
# Arbitrary text, with a good share of the characters the issue names (articles, marks, symbols).
TAILS = st.one_of(
    st.text(max_size=30),
    st.lists(st.sampled_from(["a", "an", "the", "%s", "{label}", "<unk>", "🍎", "✓", "$$$", "LİME", "x", "42",
                              "known", "as", "still", "is", "...", "kettle", "-", "'", "_", "é", "ß", "ǅ"]),
             max_size=5).map(" ".join),
)


@settings(max_examples=300, deadline=None)
@given(st.sampled_from(FRAMES), TAILS, st.sampled_from(CONTEXTS))
def test_arbitrary_strings_after_a_naming_frame_never_make_a_junk_label(frame, tail, context):
    for act in NLU.parse(frame + tail, context):
        for attribute, value in act.slots:
            if attribute == "attr" or value in KNOWN[attribute]:
                continue
            assert LABEL.match(value), (frame + tail, act)
            assert not set(value.split("_")) & NOT_LABELS, (frame + tail, act)


@pytest.mark.parametrize("tail", ["a", "an 🍎", "the ✓", "a %s", "a ...", "a the", "an it", "a x", "a $$$",
                                  "a {label}", "a <unk>", "known as", "still"])
def test_the_issues_junk_gives_no_label(tail):
    assert parse("this is " + tail) == ""
