"""A second blind set: tutor phrasings written by another author who never read grammars/.

Every row must parse exactly (the grammar's own held-out set is tests/nlu_heldout.py).
Rows: (learner's previous acts, tutor utterance, expected acts).
"""

from __future__ import annotations

import pytest

from dialogue.acts import format_acts, parse_acts
from dialogue.nlu import load_nlu

BLIND = [
    ('', "that's a stapler", 'inform(obj=stapler)'),
    ('', 'nope, that one is a banana', 'reject(); inform(obj=banana)'),
    ('', 'it is not a lemon', 'reject(obj=lemon)'),
    ('', 'yeah', 'ack()'),
    ('', 'correct!', 'ack()'),
    ('', 'what do you think this is?', 'ask()'),
    ('', 'is it a comb?', 'polar(obj=comb)'),
    ('', 'I have no idea', 'dont_know()'),
    ('', 'hmm, this one is called a flashlight', 'inform(obj=flashlight)'),
    ('', 'sorry, can you say that again', 'repeat()'),
    ('', 'hi robot', 'greet()'),
    ('', 'goodbye', 'bye()'),
    ('', "you got it, it's a pear", 'ack(); inform(obj=pear)'),
    ('', 'wrong, it is a tomato actually', 'reject(); inform(obj=tomato)'),
    ('', 'what color is this', 'ask(attr=color)'),
    ('', "it's blue", 'inform(color=blue)'),
    ('', 'the shape is round', 'inform(shape=round)'),
    ('', "nah that's my cell phone", 'reject(); inform(obj=cell_phone)'),
    ('', 'this is a can of soda', 'inform(obj=soda_can)'),
    ('', 'this thing here is a toothbrush', 'inform(obj=toothbrush)'),
    ('polar(obj=apple)', 'okay', 'ack()'),
    ('', "it's a kettle", 'inform(obj=kettle)'),
    ('', "um it's uh a lemon", 'inform(obj=lemon)'),
    ('', "no no, it's an onion", 'reject(); inform(obj=onion)'),
    ('', 'exactly, a water bottle', 'ack(); inform(obj=water_bottle)'),
    ('', 'great job', 'ack()'),
    ('', "not quite, it's a peach", 'reject(); inform(obj=peach)'),
    ('', "that's right", 'ack()'),
    ('', 'this is my keyboard', 'inform(obj=keyboard)'),
    ('', 'stapeler', 'inform(obj=stapler)'),
    ('', 'look, a pair of scissors', 'inform(obj=scissors)'),
    ('', 'can you tell me what this is?', 'ask()'),
    ('', 'is this red?', 'polar(color=red)'),
    ('', "it's a sort of bowl", 'inform(obj=bowl)'),
    ('', 'that is a packet of instant noodles', 'inform(obj=instant_noodles)'),
    ('', 'no, this is not a plate', 'reject(obj=plate)'),
    ('', "yes it's a mug", 'ack(); inform(obj=coffee_mug)'),
    ('', "what's its shape?", 'ask(attr=shape)'),
    ('', "it's square", 'inform(shape=square)'),
    ('', 'here is a glue stick', 'inform(obj=glue_stick)'),
]


@pytest.fixture(scope="module")
def nlu():
    return load_nlu()


@pytest.mark.parametrize(("context", "text", "expected"), BLIND, ids=[row[1] for row in BLIND])
def test_blind_phrasing(nlu, context, text, expected):
    assert format_acts(nlu.parse(text, parse_acts(context))) == expected
