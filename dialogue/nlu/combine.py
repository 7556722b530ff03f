"""How the acts found in one turn combine into the turn's acts.

Sentence by sentence the matcher finds acts in order; a turn then reads as a
listener would take it. Walking the acts left to right, each act either joins
the act before it or starts a new one:

* the same act twice is one act ("yes, yes");
* a bare act and the same act with slots are one act with the slots ("no. it's
  not a shampoo" is ``reject(obj=shampoo)``);
* two acts of one kind about different attributes are one act ("it is white.
  and round" is ``inform(color=white, shape=round)``);
* the grammar's ``combine`` pairs fuse, where the other speaker's last turn
  allows it: ``{first: ack, then: inform, into: ack, after: [polar, ...]}`` makes
  "yes, it's an apple" after a guess ``ack(obj=apple)``.

Then slots are put in the vocabulary's attribute order, and a question about
the default attribute loses its slot: ``ask(attr=obj)`` is ``ask()``.

>>> from dialogue.acts import parse_acts, format_acts
>>> c = Combiner((("ack", "inform", "ack", None),), {"obj": 0, "color": 1}, "obj")
>>> format_acts(c.combine(parse_acts("reject(); reject(obj=shampoo); inform(obj=stapler)")))
'reject(obj=shampoo); inform(obj=stapler)'
>>> format_acts(c.combine(parse_acts("ack(); inform(color=red); inform(obj=apple); ask(attr=obj)")))
'ack(obj=apple, color=red); ask()'
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

from dialogue.acts import ACT_SLOT_RULES, Act

__all__ = ["Combiner"]


class Combiner:
    def __init__(self, fuse: Iterable[tuple[str, str, str, frozenset[str] | None]], order: Mapping[str, int],
                 default_attribute: str):
        self._fuse = {(a, b): (into, after) for a, b, into, after in fuse}
        self._order = dict(order)
        self._default = default_attribute

    def combine(self, acts: Iterable[Act], context: Iterable[Act] = ()) -> tuple[Act, ...]:
        """The turn's acts; ``context`` is the other speaker's previous acts."""
        context_names = frozenset(a.name for a in context)
        out: list[Act] = []
        for act in (self.canonical(a) for a in acts):
            if out:
                joined = self._join(out[-1], act, context_names)
                if joined is not None:
                    out[-1] = joined
                    continue
            out.append(act)
        return tuple(out)

    def canonical(self, act: Act) -> Act:
        """Slots in attribute order; ``attr=<default attribute>`` dropped."""
        if ACT_SLOT_RULES[act.name] == "attr":
            if act.slots and act.slots[0][1] == self._default:
                return Act(act.name)
            return act
        if len(act.slots) > 1:
            ordered = tuple(sorted(act.slots, key=lambda kv: self._order.get(kv[0], len(self._order))))
            if ordered != act.slots:
                return Act(act.name, ordered)
        return act

    def _join(self, prev: Act, act: Act, context_names: frozenset[str]) -> Act | None:
        if prev == act:
            return prev
        prev_keys = {k for k, _ in prev.slots}
        keys = {k for k, _ in act.slots}
        if prev.name == act.name:
            if not act.slots:
                return prev
            if not prev.slots:
                return act
            if ACT_SLOT_RULES[act.name] != "attr" and not prev_keys & keys:
                return self.canonical(Act(act.name, prev.slots + act.slots))
            return None
        fuse = self._fuse.get((prev.name, act.name))
        if fuse is not None and not prev_keys & keys:
            into, after = fuse
            if after is None or after & context_names:
                return self.canonical(Act(into, prev.slots + act.slots))
        return None
