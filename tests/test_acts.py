"""Dialogue acts: construction rules, exact text/JSON round trips, clear errors."""

from __future__ import annotations

import json

import pytest
from hypothesis import given
from hypothesis import strategies as st

from dialogue.acts import (
    ACT_SLOT_RULES,
    Act,
    ActError,
    ActSyntaxError,
    act_from_json,
    act_to_json,
    acts_from_json,
    acts_to_json,
    format_act,
    format_acts,
    parse_act,
    parse_acts,
)

slot_names = st.from_regex(r"[a-z][a-z0-9_]{0,8}", fullmatch=True).filter(lambda s: s != "attr")
values = st.text(min_size=1, max_size=20)  # any unicode, quoted when needed


@st.composite
def acts(draw) -> Act:
    name = draw(st.sampled_from(sorted(ACT_SLOT_RULES)))
    rule = ACT_SLOT_RULES[name]
    if rule == "none":
        return Act(name)
    if rule == "attr":
        return Act(name, (("attr", draw(values)),)) if draw(st.booleans()) else Act(name)
    keys = draw(st.lists(slot_names, min_size=1 if rule == "values+" else 0, max_size=3, unique=True))
    return Act(name, tuple((k, draw(values)) for k in keys))


@given(acts())
def test_text_round_trip(act):
    text = format_act(act)
    assert parse_act(text) == act
    assert format_act(parse_act(text)) == text  # canonical text is a fixed point


@given(st.lists(acts(), max_size=4))
def test_turn_round_trip(turn):
    assert parse_acts(format_acts(turn)) == tuple(turn)


@given(acts())
def test_json_round_trip(act):
    data = json.loads(json.dumps(act_to_json(act)))
    assert act_from_json(data) == act


@given(acts(), acts())
def test_equal_acts_hash_equal(a, b):
    assert (a == b) == (format_act(a) == format_act(b))
    if a == b:
        assert hash(a) == hash(b)


def test_act_is_immutable():
    act = Act.of("inform", obj="apple")
    with pytest.raises(AttributeError):
        act.name = "reject"  # type: ignore[misc]
    assert {act, Act.of("inform", obj="apple")} == {act}


@pytest.mark.parametrize(
    ("text", "canonical"),
    [
        ("inform(obj=apple)", "inform(obj=apple)"),
        ("reject", "reject()"),
        ("  reject ( )  ", "reject()"),
        ("ask(attr=color)", "ask(attr=color)"),
        ("inform( color = red , shape = round )", "inform(color=red, shape=round)"),
        ('inform(obj="coffee mug")', 'inform(obj="coffee mug")'),
        ('inform(obj="say \\"hi\\"")', 'inform(obj="say \\"hi\\"")'),
        ("ack(obj=dry_battery)", "ack(obj=dry_battery)"),
    ],
)
def test_parse_known_forms(text, canonical):
    assert format_act(parse_act(text)) == canonical


def test_turn_with_correction():
    turn = parse_acts("reject(); inform(obj=lime)")
    assert [a.name for a in turn] == ["reject", "inform"]
    assert turn[1]["obj"] == "lime"
    assert parse_acts("") == () and parse_acts("   ") == ()


def test_json_form_matches_design():
    assert act_to_json(parse_act("inform(obj=apple)")) == {"act": "inform", "slots": {"obj": "apple"}}
    assert acts_to_json(parse_acts("reject(); inform(obj=lime)")) == [
        {"act": "reject", "slots": {}},
        {"act": "inform", "slots": {"obj": "lime"}},
    ]
    assert acts_from_json([{"act": "ack"}]) == (Act("ack"),)


@pytest.mark.parametrize(
    ("text", "message", "column"),
    [
        ("inform(obj=apple", "expected ')'", 17),
        ("inform(obj apple)", "expected '='", 12),
        ("inform(=apple)", "expected a slot name", 8),
        ("informm(obj=apple)", "unknown dialogue act 'informm'", 1),
        ("inform()", "needs at least one", 1),
        ("greet(obj=x)", "takes no slots", 1),
        ("ask(obj=apple)", "attr=<attribute>", 1),
        ("inform(obj=a, obj=b)", "appears twice", 15),
        ('inform(obj="abc)', "unterminated quoted value", 12),
        ("inform(obj=apple) x", "unexpected 'x'", 19),
        ("", "expected an act name", 1),
        ("Inform(obj=apple)", "bad act name 'Inform'", 1),
        ("inform(obj=)", "expected a value", 12),
    ],
)
def test_malformed_act_says_what_and_where(text, message, column):
    with pytest.raises(ActSyntaxError) as info:
        parse_act(text)
    assert message in str(info.value)
    assert info.value.position + 1 == column
    assert f"column {column}" in str(info.value)


def test_malformed_turn():
    with pytest.raises(ActSyntaxError, match="expected ';'"):
        parse_acts("reject() inform(obj=lime)")
    with pytest.raises(ActSyntaxError, match="after ';'"):
        parse_acts("reject();")


def test_unknown_attribute_is_named():
    with pytest.raises(ActError, match="unknown attribute 'size'"):
        parse_act("inform(size=big)", attributes={"obj", "color", "shape"})
    with pytest.raises(ActError, match="unknown attribute 'weight'"):
        parse_act("ask(attr=weight)", attributes={"obj"})
    assert parse_act("inform(size=big)")["size"] == "big"  # attributes are open without a schema


@pytest.mark.parametrize(
    "data",
    [
        "inform",
        {"slots": {}},
        {"act": "inform", "slots": ["obj", "apple"]},
        {"act": "inform", "slots": {"obj": 3}},
        {"act": "inform", "slots": {"obj": "apple"}, "extra": 1},
        {"act": "nope"},
    ],
)
def test_bad_json_acts(data):
    with pytest.raises(ActError):
        act_from_json(data)


def test_non_string_input_is_a_type_error():
    with pytest.raises(TypeError):
        parse_act(b"inform(obj=apple)")  # type: ignore[arg-type]
