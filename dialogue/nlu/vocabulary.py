"""Value phrases to attribute values: exact forms, then fuzzy forms, then new labels.

A value phrase is what a pattern's ``{value}`` captured ("a can of soda",
"my red mug", "stapeler"). Resolving it:

1. leading determiners go ("a", "my", "a kind of"), and it is noted whether one
   was there: an article marks a noun ("an orange" is the fruit);
2. left to right, the longest run of words that is a known form wins;
3. other words that are empty words ("one", "thing", "light") or attribute names
   ("red in colour") are ignored;
4. words still unmatched are compared with the forms by edit distance
   (typos and ASR errors: "stapeler" -> stapler), but only words long enough to
   be safe and not on the grammar's list of ordinary words;
5. if words are left at the end of the phrase and no category was found, they
   are a new label of an open attribute ("a red kettle" -> obj=kettle, color=red),
   when the caller allows labels and every word looks like a noun's: it matches
   ``new_labels.word`` (letters only, two or more), and is no stop word,
   determiner or ``new_labels.never`` word ("it's known as", "it is still").

A form of several attributes ("orange") is the adjective when a noun follows
("an orange ball", "an orange one"); else it takes the attribute the context is
about (unless this turn already gave it: "it's a mug. it is orange"); else a
noun attribute after an article ("an orange"), a non-noun one without.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

from rapidfuzz import process
from rapidfuzz.distance import OSA

from dialogue.nlu.grammar import Attribute, Language

__all__ = ["Vocabulary"]


class Vocabulary:
    """All attributes' forms, indexed for phrase resolution."""

    def __init__(self, attributes: dict[str, Attribute], language: Language):
        self.attributes = attributes
        self.order = tuple(attributes)
        self._language = language
        self._forms: dict[str, list[tuple[str, str]]] = {}  # form -> [(attribute, value)]
        self._fuzzy_choices: dict[str, list[str]] = {a: [] for a in attributes}  # attribute -> forms
        self._sounds = tuple(sorted(language.fuzzy.sounds_like.items(), key=lambda kv: -len(kv[0])))
        for name, attribute in attributes.items():
            for value, forms in attribute.values.items():
                for form in forms:
                    self._forms.setdefault(form, []).append((name, value))
                    self._fuzzy_choices[name].append(form)
        self._longest_form = max((len(f.split()) for f in self._forms), default=1)
        # attribute -> (forms as they sound, the form each stands for)
        self._sound_choices: dict[str, tuple[list[str], list[str]]] = {}
        for name, forms in self._fuzzy_choices.items():
            sounded = [(self._sound(f), f) for f in forms]
            self._sound_choices[name] = ([s for s, _ in sounded], [f for _, f in sounded])
        self._determiners = [tuple(d.split()) for d in language.determiners]
        self._dropped = set(language.empty_words)
        for attribute in attributes.values():
            self._dropped.update(n for n in attribute.names if " " not in n)
        self._never_fuzzy = frozenset(language.fuzzy.never) | language.stop_words
        self._open = tuple(a for a, attr in attributes.items() if attr.open)
        self._not_label = (frozenset(language.stop_words) | language.never_labels
                           | {d for d in language.determiners if " " not in d})
        self._label_word = language.label_word

    # ------------------------------------------------------------------ lookups

    def values_of(self, attribute: str) -> tuple[str, ...]:
        return tuple(self.attributes[attribute].values)

    def lookup(self, form: str) -> list[tuple[str, str]]:
        """Exact (attribute, value) pairs of a form, in attribute order."""
        return list(self._forms.get(form, ()))

    # ------------------------------------------------------------------ resolution

    def resolve(self, phrase: str, allowed: Sequence[str], context_attributes: Sequence[str] = (),
                labels: bool = True, context_labels: frozenset[tuple[str, str]] = frozenset(),
                ) -> tuple[tuple[str, str], ...]:
        """``(attribute, value)`` pairs a phrase names, in attribute order; ``()`` if none.

        ``labels`` allows new labels; ``context_labels`` are (attribute, value) pairs
        just said by the other speaker, accepted as labels even when ``labels`` is
        false ("this is a kettle" - "okay, a kettle").
        """
        words = phrase.split()
        had_article = False
        stripped = True
        while stripped and words:
            stripped = False
            for det in self._determiners:
                if tuple(words[: len(det)]) == det and len(words) > len(det):
                    words = words[len(det):]
                    had_article = True
                    stripped = True
                    break
        if not words:
            return ()
        found: dict[str, str] = {}
        unmatched: list[int] = []
        i = 0
        while i < len(words):
            hit = None
            for length in range(min(self._longest_form, len(words) - i), 0, -1):
                pairs = self._forms.get(" ".join(words[i : i + length]))
                if pairs:
                    pairs = [p for p in pairs if p[0] in allowed and p[0] not in found]
                    if pairs:
                        # "an orange ball", "an orange one": a noun still to come makes
                        # "orange" the adjective.
                        noun_follows = len(pairs) > 1 and self._noun_ahead(words[i + length:], allowed)
                        hit = (length, self._choose(pairs, context_attributes, had_article, noun_follows))
                        break
            if hit is None:
                if words[i] not in self._dropped:  # "a red *one*", "*light* green": ignored
                    unmatched.append(i)
                i += 1
                continue
            length, (attribute, value) = hit
            found[attribute] = value
            i += length
        if unmatched:
            unmatched = self._fuzzy(words, unmatched, allowed, found, context_attributes, had_article)
        if unmatched and (labels or context_labels):
            self._label(words, unmatched, allowed, found, None if labels else context_labels)
        return tuple((a, found[a]) for a in self.order if a in found)

    def _noun_ahead(self, rest: list[str], allowed: Sequence[str]) -> bool:
        if rest and rest[0] in self._language.empty_words:
            return True
        for i in range(len(rest)):
            for length in range(min(self._longest_form, len(rest) - i), 0, -1):
                for attribute, _ in self._forms.get(" ".join(rest[i : i + length]), ()):
                    if attribute in allowed and self.attributes[attribute].noun:
                        return True
        return False

    def _choose(self, pairs: list[tuple[str, str]], context_attributes: Sequence[str],
                had_article: bool, noun_follows: bool = False) -> tuple[str, str]:
        if len(pairs) == 1:
            return pairs[0]
        if noun_follows:
            adjectives = [p for p in pairs if not self.attributes[p[0]].noun]
            if adjectives:
                return adjectives[0]
        for attribute in context_attributes:
            for pair in pairs:
                if pair[0] == attribute:
                    return pair
        nouns = [p for p in pairs if self.attributes[p[0]].noun]
        others = [p for p in pairs if not self.attributes[p[0]].noun]
        preferred = nouns if had_article else others
        return (preferred or pairs)[0]

    def _max_edits(self, text: str) -> int:
        fuzzy = self._language.fuzzy
        if len(text) < fuzzy.min_length:
            return 0
        return fuzzy.max_edits_long if len(text) >= fuzzy.long_length else fuzzy.max_edits

    def _fuzzy(self, words: list[str], unmatched: list[int], allowed: Sequence[str], found: dict[str, str],
               context_attributes: Sequence[str], had_article: bool) -> list[int]:
        """Correct runs of unmatched words (longest first); return the still-unmatched indices."""
        remaining = list(unmatched)
        runs = _runs(unmatched)
        for run in runs:
            start, end = run[0], run[-1] + 1
            i = start
            while i < end:
                matched = False
                for length in range(min(3, end - i), 0, -1):
                    span = words[i : i + length]
                    if any(w in self._never_fuzzy for w in span):
                        continue
                    text = " ".join(span)
                    edits = self._max_edits(text)
                    if edits == 0:
                        continue
                    best = self._closest(text, allowed, found, edits)
                    if best is None:
                        continue
                    pairs = [p for p in self._forms[best] if p[0] in allowed and p[0] not in found]
                    attribute, value = self._choose(pairs, context_attributes, had_article)
                    found[attribute] = value
                    for k in range(i, i + length):
                        remaining.remove(k)
                    i += length
                    matched = True
                    break
                if not matched:
                    i += 1
        return remaining

    def _sound(self, text: str) -> str:
        for spelling, sound in self._sounds:
            text = text.replace(spelling, sound)
        return text

    def _closest(self, text: str, allowed: Sequence[str], found: dict[str, str], edits: int) -> str | None:
        """The nearest form within ``edits``; failing that, the nearest as spelled by sound
        ("flashlite" and "flashlight" both sound "flashlite")."""
        best, best_distance = None, edits + 1
        for attribute in allowed:
            if attribute in found:
                continue
            hit = process.extractOne(text, self._fuzzy_choices[attribute], scorer=OSA.distance,
                                     score_cutoff=edits)
            # Ties go to the earlier attribute: deterministic.
            if hit is not None and hit[1] < best_distance:
                best, best_distance = hit[0], hit[1]
        if best is not None or not self._sounds:
            return best
        sounded = self._sound(text)
        for attribute in allowed:
            if attribute in found:
                continue
            choices, forms = self._sound_choices[attribute]
            hit = process.extractOne(sounded, choices, scorer=OSA.distance, score_cutoff=edits)
            if hit is not None and hit[1] < best_distance:
                best, best_distance = forms[hit[2]], hit[1]
        return best

    def _label(self, words: list[str], unmatched: list[int], allowed: Sequence[str], found: dict[str, str],
               only: frozenset[tuple[str, str]] | None) -> None:
        """Trailing unmatched words name a new value of the first open attribute allowed."""
        open_attrs = [a for a in self._open if a in allowed and a not in found]
        if not open_attrs:
            return
        tail = _runs(unmatched)[-1]
        if tail[-1] != len(words) - 1:
            return  # the head noun is last in English; words before known ones are modifiers
        label_words = [words[i] for i in tail][-self._language.max_label_words:]
        if any(w in self._not_label or not self._label_word.fullmatch(w) for w in label_words):
            return
        label = "_".join(label_words)
        if only is not None and (open_attrs[0], label) not in only:
            return
        found[open_attrs[0]] = label


def _runs(indices: Iterable[int]) -> list[list[int]]:
    """Consecutive runs: [1, 2, 4] -> [[1, 2], [4]]."""
    runs: list[list[int]] = []
    for i in indices:
        if runs and runs[-1][-1] == i - 1:
            runs[-1].append(i)
        else:
            runs.append([i])
    return runs
