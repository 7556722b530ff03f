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

Before that, :meth:`Combiner.settle` reads the turn against the other speaker's
guess (the values of its ``guess_acts``, e.g. ``polar(color=red, shape=square)``):

* a rejection of a value the turn also teaches, in other words, is a choice of
  words, not a rejection: "that's a mug, not a cup" (cup is a form of
  ``coffee_mug``) is ``inform(obj=coffee_mug)``;
* when the turn gives a verdict on a guessed attribute ("the colour is right" is
  ``ack(color=red)``, "wrong shape" ``reject(shape=square)``), a bare ``reject``
  ("nearly", "no") is that partial rejection, already said per attribute, and
  goes; and teaching a guessed attribute another value rejects the guess first:
  "almost. right shape; the colour is green" is
  ``ack(shape=square); reject(color=red); inform(color=green)``.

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
    def __init__(self, fuse: Iterable[tuple], order: Mapping[str, int], default_attribute: str):
        # (first, then) -> [(into, after, echo)]: echo rules fuse only values the other speaker said.
        self._fuse: dict[tuple[str, str], list] = {}
        for a, b, into, after, *rest in fuse:
            self._fuse.setdefault((a, b), []).append((into, after, bool(rest and rest[0])))
        self._order = dict(order)
        self._default = default_attribute

    def settle(self, acts: list[Act], guess: Mapping[str, str], verdicts: frozenset | set = frozenset(),
               words: Mapping | None = None) -> list[Act]:
        """The turn's acts read against the guess (see the module docstring).

        ``words`` maps ``(act name, attribute, value)`` to the phrases that said it: a
        rejection is a choice of words only when it shares no word with the taught phrase.
        """
        words = words or {}
        informed = {pair for act in acts if act.name == "inform" for pair in act.slots}

        def reworded(pair) -> bool:  # "a mug, not a cup"; not "not scissors, a pair of scissors"
            said = {w for phrase in words.get(("reject", *pair), ()) for w in phrase.split()}
            taught = {w for phrase in words.get(("inform", *pair), ()) for w in phrase.split()}
            return bool(said and taught and not said & taught)

        if informed and any(act.name == "reject" and act.slots for act in acts):
            kept = []
            for act in acts:
                if act.name == "reject" and act.slots:
                    slots = tuple(pair for pair in act.slots if not (pair in informed and reworded(pair)))
                    if not slots:
                        continue
                    if slots != act.slots:
                        act = Act(act.name, slots)
                kept.append(act)
            acts = kept
        if not guess:
            return acts
        if not verdicts:
            return acts
        rejected = {k for act in acts if act.name == "reject" for k, _ in act.slots}
        out: list[Act] = []
        for act in acts:
            if act.name == "reject" and not act.slots:
                continue
            if act.name == "inform":
                wrong = tuple((k, guess[k]) for k, v in act.slots if k in guess and guess[k] != v and k not in rejected)
                if wrong:
                    out.append(Act("reject", wrong))
                    rejected.update(k for k, _ in wrong)
            out.append(act)
        return out

    def combine(self, acts: Iterable[Act], context: Iterable[Act] = ()) -> tuple[Act, ...]:
        """The turn's acts; ``context`` is the other speaker's previous acts."""
        context = tuple(context)
        context_names = frozenset(a.name for a in context)
        said = frozenset(pair for a in context for pair in a.slots)
        out: list[Act] = []
        for act in (self.canonical(a) for a in acts):
            if out:
                joined = self._join(out[-1], act, context_names, said)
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

    def _join(self, prev: Act, act: Act, context_names: frozenset[str], said: frozenset = frozenset()) -> Act | None:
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
        if prev_keys & keys:
            return None
        for into, after, echo in self._fuse.get((prev.name, act.name), ()):
            if (after is None or after & context_names) and (not echo or set(act.slots) <= said):
                return self.canonical(Act(into, prev.slots + act.slots))
        return None
