"""The hand-written dialogue policy: ordered rules read from a YAML file.

The baseline the learned policy is compared with, and the fallback a learned
policy uses in states training never visited. The rules are data
(``policies/rules.yaml``), not code: the first rule whose conditions all hold
picks the action; a rule whose action is impossible (a guess with an empty
memory) is skipped. The last rule must have no conditions, so every state gets
an action.

A file looks like::

    version: 1
    rules:
      - when: {taught: true}
        do: ack
        why: the tutor taught the label; say "okay, an apple"
      - when: {tutor: [ask], c_status: [0]}
        do: dont_know
      - do: listen

Conditions (all optional): ``c_status`` (list of 0/1/2), ``tutor`` (any of these
act names in the tutor's previous turn; ``none`` = the tutor has not spoken),
``context`` (``U`` or ``C``), ``taught`` and ``has_label`` (booleans).
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

from pydantic import Field, field_validator, model_validator

from dialogue.acts import ACT_TYPES
from dialogue.policies.control import ACTIONS, action_mask
from dialogue.state import InformationState
from robotio.yamlfile import StrictModel, load_yaml_model

__all__ = ["Condition", "Rule", "RulePolicy", "RulesFile", "load_rules"]


class Condition(StrictModel):
    c_status: tuple[Literal[0, 1, 2], ...] | None = None
    tutor: tuple[str, ...] | None = None
    context: Literal["U", "C"] | None = None
    taught: bool | None = None
    has_label: bool | None = None

    @field_validator("tutor")
    @classmethod
    def _known_acts(cls, value: tuple[str, ...] | None) -> tuple[str, ...] | None:
        for name in value or ():
            if name != "none" and name not in ACT_TYPES:
                raise ValueError(f"unknown tutor act {name!r}; known: none, {', '.join(sorted(ACT_TYPES))}")
        return value

    def holds(self, state: InformationState) -> bool:
        if self.c_status is not None and state.c_status not in self.c_status:
            return False
        if self.tutor is not None:
            said = {"none"} if state.tutor_acts is None else {a.name for a in state.tutor_acts}
            if not said & set(self.tutor):
                return False
        if self.context is not None and state.pre_context != self.context:
            return False
        if self.taught is not None and (state.taught is not None) != self.taught:
            return False
        return self.has_label is None or (state.label is not None) == self.has_label


class Rule(StrictModel):
    when: Condition = Condition()
    do: str
    why: str = Field("", description="what the rule is for, for the people reading the file")

    @field_validator("do")
    @classmethod
    def _known_action(cls, value: str) -> str:
        if value not in ACTIONS:
            raise ValueError(f"unknown dialogue action {value!r}; actions: {', '.join(ACTIONS)}")
        return value


class RulesFile(StrictModel):
    version: Literal[1]
    rules: tuple[Rule, ...] = Field(min_length=1)

    @model_validator(mode="after")
    def _catch_all_last(self) -> RulesFile:
        last = self.rules[-1]
        if last.when != Condition() or last.do in ("polar", "inform"):
            raise ValueError("the last rule must have no conditions and an action that is always "
                             "possible (wh, dont_know, ack or listen), so every state gets an action")
        return self


class RulePolicy:
    """Pick the action of the first matching rule."""

    name = "rules"

    def __init__(self, rules: RulesFile):
        self.rules = rules.rules

    def choose(self, state: InformationState) -> str:
        mask = dict(zip(ACTIONS, action_mask(state), strict=True))
        for rule in self.rules:
            if rule.when.holds(state) and mask[rule.do]:
                return rule.do
        # the catch-all's action is masked here (policies/coherence.yaml: "what is this?" does not
        # answer a question): the first possible action that needs no label, "I don't know" first
        return next(a for a in ("dont_know", "wh", "ack", "listen") if mask[a])


def load_rules(path: str | Path) -> RulePolicy:
    """Read a rules file (errors name the file, the line and the key)."""
    return RulePolicy(load_yaml_model(path, RulesFile, empty_ok=False))
