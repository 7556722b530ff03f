"""The pattern matcher: cleaned sentences to dialogue acts.

Left to right over a sentence's words: at each word, every pattern that can
start there is tried (an index by first word keeps that to a few); the match
that reaches furthest wins, ties going to the pattern with more fixed words,
then to the earlier one in ``intents.yml``. Its acts are emitted and matching
goes on after it; a word no pattern covers is skipped. A pattern whose value
phrase names nothing does not match, so the next candidate is tried.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

from dialogue.acts import ACT_SLOT_RULES, Act
from dialogue.nlu.grammar import Grammar, Intent, Problem
from dialogue.nlu.patterns import ANY_WORD, CompiledPattern, PatternCompiler, PatternError
from dialogue.nlu.vocabulary import Vocabulary

__all__ = ["Matcher", "TurnNotes"]


@dataclass
class TurnNotes:
    """What the matcher noticed in a turn, for :meth:`Combiner.settle`."""

    verdicts: set = field(default_factory=set)  # acts that judge a guessed value ("the colour is right")
    # (act name, attribute, value) -> the words that said it ("mug", "cup"), determiners aside
    words: dict = field(default_factory=dict)


@dataclass(frozen=True)
class _Rule:
    pattern: CompiledPattern
    intent: Intent
    order: int


class Matcher:
    """All intents of a grammar, compiled; ``problems`` lists pattern errors (file, line, msg)."""

    def __init__(self, grammar: Grammar, vocabulary: Vocabulary):
        self._grammar = grammar
        self._vocabulary = vocabulary
        self.problems: list[Problem] = []
        names = {a: attr.names for a, attr in grammar.attributes.items()}
        compiler = PatternCompiler(grammar.language.stop_words, names, tuple(grammar.attributes),
                                   grammar.language.max_value_words)
        path = str(grammar.folder / "intents.yml")
        self._by_word: dict[str, list[_Rule]] = {}
        self._anywhere: list[_Rule] = []
        self._name_to_attr = {n: a for a, attr in grammar.attributes.items() for n in attr.names}
        self._articles = frozenset(d for d in grammar.language.determiners
                                   if " " not in d and d not in grammar.language.stop_words)
        order = 0
        for intent in grammar.intents:
            for text, line in intent.patterns:
                try:
                    pattern = compiler.compile(text)
                except PatternError as exc:
                    self.problems.append((path, line, str(exc)))
                    continue
                problem = _unused_or_missing_slots(intent, pattern)
                if problem:
                    self.problems.append((path, line, f"pattern {text!r}: {problem}"))
                    continue
                rule = _Rule(pattern, intent, order)
                order += 1
                if ANY_WORD in pattern.first_words:
                    self._anywhere.append(rule)
                for word in pattern.first_words - {ANY_WORD}:
                    self._by_word.setdefault(word, []).append(rule)
        for rules in self._by_word.values():
            rules.sort(key=lambda r: r.order)

    def sentence_acts(self, sentence: str, context: Sequence[Act], context_attributes: Sequence[str],
                      labels_after_question: bool, taken: set[str] | None = None,
                      guess: dict[str, str] | None = None, trace: list | None = None,
                      alone: bool = True, notes: TurnNotes | None = None) -> list[Act]:
        """Acts of one cleaned sentence (``" w1 w2 ..."``).

        ``taken`` holds the attributes this turn has already given a value (it is
        updated): the context's question about them is answered, so it no longer
        decides what an ambiguous word means. ``guess`` is the other speaker's
        guessed values, which feedback on an attribute refers to ("the colour is
        right"). ``trace``, when given, gets one ``(intent, matched text)`` per match.
        ``alone`` says this sentence is the whole utterance (for ``alone`` intents);
        ``notes``, when given, gets the verdicts on a guess and the words of each value.
        """
        guess = guess if guess is not None else {}
        taken = taken if taken is not None else set()
        context_labels = frozenset(pair for act in context if ACT_SLOT_RULES[act.name] != "attr"
                                   for pair in act.slots)
        context_names = frozenset(act.name for act in context)
        acts: list[Act] = []
        pos = 0
        end_of_text = len(sentence)
        while pos < end_of_text:
            word_end = sentence.find(" ", pos + 1)
            if word_end < 0:
                word_end = end_of_text
            word = sentence[pos + 1 : word_end]
            candidates = self._by_word.get(word, [])
            best = None
            for rules in (candidates, self._anywhere):
                for rule in rules:
                    match = rule.pattern.regex.match(sentence, pos)
                    if match is None:
                        continue
                    if rule.intent.whole and not (pos == 0 and match.end() == end_of_text):
                        continue
                    if rule.intent.alone and not alone:
                        continue
                    if rule.intent.start and pos != 0:
                        continue
                    if rule.intent.after is not None and not rule.intent.after & context_names:
                        continue
                    key = (match.end(), rule.pattern.literal_words, -rule.order)
                    if best is None or key > best[0]:
                        open_context = [a for a in context_attributes if a not in taken]
                        acts_here = self._acts_of(rule, match, open_context, labels_after_question,
                                                  context_labels, guess)
                        if acts_here is not None:
                            best = (key, match.end(), acts_here, rule, match)
            if best is None:
                pos = word_end
                continue
            acts.extend(best[2])
            if notes is not None:
                self._note(best[3], best[4], best[2], notes)
            if trace is not None:
                trace.append((best[3].intent, best[4].group(0).strip()))
            taken.update(k for act in best[2] if act.name in ("inform", "ack") for k, _ in act.slots)
            pos = best[1]
        return acts

    def _note(self, rule: _Rule, match, acts: list[Act], notes: TurnNotes) -> None:
        if any(s.attr_from and ACT_SLOT_RULES[s.name] != "attr" for s in rule.intent.acts):
            notes.verdicts.update(a for a in acts if a.slots)
        texts = rule.pattern.slot_text(match)
        for spec, act in zip(rule.intent.acts, acts, strict=True):
            if spec.values_from:
                text = texts.get(spec.values_from) or next((t for k, t in texts.items() if k != "attr"), "")
                words = " ".join(w for w in text.split() if w not in self._articles)
                for attribute, value in act.slots:
                    notes.words.setdefault((act.name, attribute, value), set()).add(words)

    def _acts_of(self, rule: _Rule, match, context_attributes: Sequence[str],
                 labels_after_question: bool, context_labels: frozenset,
                 guess: dict[str, str]) -> list[Act] | None:
        slots = rule.pattern.slot_text(match)
        for group, slot in rule.pattern.groups.items():
            # An article the pattern spelled out ("is it (a|an) {value}") still belongs to the
            # value: "an orange" is the fruit, "orange" the colour.
            start = match.start(group)
            if slot != "attr" and start > 0:
                before = match.string.rfind(" ", 0, start)
                word = match.string[before + 1 : start]
                if word in self._articles and slot in slots:
                    slots[slot] = f"{word} {slots[slot]}"
        labels = rule.intent.labels == "always" or (rule.intent.labels == "after_question" and labels_after_question)
        values: dict[str, tuple[tuple[str, str], ...]] = {}
        named = self._name_to_attr.get(slots.get("attr", ""))
        for slot, text in slots.items():
            if slot == "attr":
                continue
            if named is not None:
                allowed: tuple[str, ...] = (named,)  # "is its colour orange": a colour
            else:
                allowed = tuple(self._vocabulary.order) if slot == "value" else (slot,)
            pairs = self._vocabulary.resolve(text, allowed, context_attributes, labels, context_labels)
            if not pairs:
                return None
            values[slot] = pairs
        acts = []
        for spec in rule.intent.acts:
            if spec.attr_from and ACT_SLOT_RULES[spec.name] != "attr":
                # A verdict on the other speaker's guess of this attribute ("right colour").
                attribute = self._name_to_attr[slots["attr"]]
                value = guess.get(attribute)
                acts.append(Act(spec.name, ((attribute, value),)) if value is not None else Act(spec.name))
            elif spec.attr_from and spec.attr_from != "attr":
                # A question about the attribute of a value ("is it red or green?": the colour).
                pairs = values.get(spec.attr_from) or next(iter(values.values()))
                acts.append(Act(spec.name, (("attr", pairs[0][0]),)))
            elif spec.attr_from:
                acts.append(Act(spec.name, (("attr", self._name_to_attr[slots["attr"]]),)))
            elif spec.values_from:
                # {value} in the acts takes whichever value slot the pattern has ({obj}, ...).
                pairs = values.get(spec.values_from) or next(iter(values.values()))
                acts.append(Act(spec.name, pairs))
            else:
                acts.append(Act(spec.name))
        return acts


def _unused_or_missing_slots(intent: Intent, pattern: CompiledPattern) -> str | None:
    have = set(pattern.groups.values())
    for spec in intent.acts:
        wanted = spec.values_from or spec.attr_from
        if wanted and wanted not in have and not (wanted == "value" and have - {"attr"}):
            return f"the acts use {{{wanted}}} but the pattern has no such slot"
    return None
