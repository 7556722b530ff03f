"""The information state: cStatus, pure updates, cost accounting (property-tested)."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.stateful import RuleBasedStateMachine, invariant, precondition, rule

from dialogue.acts import Act, parse_acts
from dialogue.config import CostConfig
from dialogue.cost import turn_cost
from dialogue.perception import Perception
from dialogue.state import c_status, observe_learner, observe_tutor, start_object, trust

COSTS = CostConfig()
LABELS = ["apple", "lime", "lemon", "pear"]


@pytest.mark.parametrize(("conf", "threshold", "status"), [
    (0.97, 0.94, 2), (0.94, 0.94, 1), (0.5, 0.94, 1), (0.49, 0.94, 0), (1.0, 1.0, 1), (0.0, 0.9, 0),
])
def test_c_status_reads_eq5_as_design_says(conf, threshold, status):
    assert c_status(conf, threshold) == status


def test_empty_memory_is_unconfident():
    assert start_object("x", Perception(None, 0.9), threshold=0.9).c_status == 0


@pytest.mark.parametrize(("acts", "cost"), [
    ("inform(obj=apple)", 5.0),
    ("ack()", 0.5),
    ("reject()", 0.5),
    ("reject(obj=shampoo)", 0.5),
    ("reject(); inform(obj=lime)", 5.0),  # a correction is one price
    ("ack(); inform(obj=lime)", 5.5),
    ("ask()", 0.0),
    ("polar(obj=apple)", 0.0),
    ("", 0.0),
])
def test_tutor_turn_costs_follow_section_4_1(acts, cost):
    assert turn_cost(parse_acts(acts), COSTS) == cost


def test_costs_are_configurable():
    assert turn_cost(parse_acts("inform(obj=apple)"), CostConfig(inform=1.0)) == 1.0


def test_correction_teaches_and_ack_confirms_the_guess():
    s = start_object("o", Perception("lemon", 0.7), 0.95)
    s = observe_learner(s, parse_acts("polar(obj=lemon)"))
    assert observe_tutor(s, parse_acts("reject(); inform(obj=lime)"), COSTS).taught == "lime"
    assert observe_tutor(s, parse_acts("ack()"), COSTS).taught == "lemon"
    assert observe_tutor(s, parse_acts("reject()"), COSTS).taught is None


def test_the_dialogue_ends_when_the_taught_label_is_acknowledged():
    s = start_object("o", Perception(None, 0.0), 1.0)
    s = observe_learner(s, parse_acts("ask()"))
    s = observe_tutor(s, parse_acts("inform(obj=stapler)"), COSTS)
    assert not s.finished and s.pre_context == "C"
    s = observe_learner(s, parse_acts("ack(obj=stapler)"))
    assert s.finished and s.final_label == "stapler" and s.cost == 5.0


def test_trust_needs_cstatus_2():
    s = start_object("o", Perception("apple", 0.97), 0.94)
    assert trust(s).finished and trust(s).final_label == "apple"
    with pytest.raises(ValueError, match="cannot trust"):
        trust(start_object("o", Perception("apple", 0.9), 0.94))


def test_asr_cost_is_charged_on_what_the_tutor_said():
    s = start_object("o", Perception(None, 0.0), 1.0)
    heard_nothing = observe_tutor(s, (), COSTS, spoken=parse_acts("inform(obj=apple)"))
    assert heard_nothing.cost == 5.0 and heard_nothing.taught is None


def test_bad_threshold_is_refused():
    with pytest.raises(ValueError, match="threshold"):
        start_object("o", Perception("a", 0.5), 1.5)


# What each tutor turn the strategies say costs, written out from the price list (DESIGN.md "Cost"),
# not computed by turn_cost: a correction is one price, questions, greetings and silence are free.
TURN_PRICES = {
    "inform(obj=apple)": lambda c: c.inform,
    "inform(obj=lime)": lambda c: c.inform,
    "ack()": lambda c: c.ack,
    "reject()": lambda c: c.reject,
    "reject(obj=lemon)": lambda c: c.reject,
    "reject(); inform(obj=pear)": lambda c: c.correction,
    "reject(); inform(obj=lime)": lambda c: c.correction,
    "ack(); inform(obj=lime)": lambda c: c.ack + c.inform,
    "ask()": lambda c: 0.0,
    "polar(obj=lemon)": lambda c: 0.0,
    "polar(obj=pear)": lambda c: 0.0,
    "greet()": lambda c: 0.0,
    "": lambda c: 0.0,
}
# the default prices, and prices that tell every term apart (ack and reject, inform and correction)
PRICE_LISTS = [COSTS, CostConfig(inform=8.0, ack=1.0, reject=2.0, correction=4.0)]


@given(st.lists(st.sampled_from(sorted(TURN_PRICES)), max_size=8), st.sampled_from(PRICE_LISTS))
def test_cost_is_the_sum_of_tutor_turn_costs(turns, costs):
    s = start_object("o", Perception("lemon", 0.6), 0.95)
    for text in turns:
        s = observe_tutor(s, parse_acts(text), costs)
    assert s.cost == pytest.approx(sum(TURN_PRICES[t](costs) for t in turns))
    assert len(s.history) == len(turns)


class DialogueMachine(RuleBasedStateMachine):
    """Random interleavings of tutor and learner turns keep the state's invariants."""

    def __init__(self):
        super().__init__()
        self.state = start_object("o", Perception("lemon", 0.6), 0.95)
        self.cost = 0.0
        self.turns = 0
        self.was_finished = False

    @rule(acts=st.sampled_from(["inform(obj=apple)", "ack()", "reject()", "reject(); inform(obj=lime)",
                                "ask()", "polar(obj=pear)", ""]))
    def tutor(self, acts):
        before = self.state
        self.state = observe_tutor(before, parse_acts(acts), COSTS)
        self.cost += TURN_PRICES[acts](COSTS)
        self.turns += 1
        assert before.history == self.state.history[:-1]  # pure: the old state is untouched
        assert self.state.tutor_acts == parse_acts(acts)

    @rule(label=st.sampled_from(LABELS), kind=st.sampled_from(["polar", "inform", "ack", "ask", "listen"]))
    def learner(self, label, kind):
        acts = (Act.of(kind, obj=label),) if kind in ("polar", "inform", "ack") else (Act.of(kind),)
        self.state = observe_learner(self.state, acts)
        self.turns += 1

    @precondition(lambda self: self.state.taught is not None)
    @rule()
    def acknowledge(self):
        self.state = observe_learner(self.state, (Act.of("ack", obj=self.state.taught),))
        self.turns += 1
        assert self.state.finished

    @invariant()
    def accounting(self):
        assert self.state.cost == pytest.approx(self.cost)
        assert len(self.state.history) == self.turns
        assert self.state.c_status == 1  # the classifier's status does not change in a dialogue

    @invariant()
    def finished_is_permanent(self):
        if self.was_finished:
            assert self.state.finished
        self.was_finished = self.state.finished

    @invariant()
    def context_follows_mentions(self):
        mentioned = any(a.get("obj") for t in self.state.history for a in t.acts)
        assert self.state.pre_context == ("C" if mentioned else "U")


TestDialogueMachine = DialogueMachine.TestCase
