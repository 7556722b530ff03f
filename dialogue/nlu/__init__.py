"""Natural language understanding: tutor (or learner) utterance -> dialogue acts.

Grammar-driven (``grammars/``, see its README): cleaning, intent patterns,
vocabularies with synonyms and fuzzy matching; no rule lives in Python.

* ``load_nlu(grammars_dir=None) -> NLU``
* ``NLU.parse(text, context=()) -> tuple[Act, ...]``: ``context`` is the other
  speaker's previous acts (for the tutor: the learner's), which disambiguates
  bare values ("orange" after ``ask(attr=color)`` is a colour) and lets a bare
  unknown word answer a question ("kettle" after "what is this?").
  Unparseable input gives ``()``. Output is deterministic.
* ``NLU.parse_nbest([(text, confidence or None), ...], context)`` ->
  :class:`Interpretation` with ``.acts`` and ``.confidence``; an understanding less
  confident than ``NLU.min_confidence`` (the config's ``asr.min_confidence``) has no
  acts: a label half-heard must not teach the robot.
* ``NLU.attributes``, ``NLU.values(attribute)``, ``NLU.forms(attribute, value)``.

>>> nlu = load_nlu()
>>> from dialogue.acts import format_acts, parse_acts
>>> format_acts(nlu.parse("no, it's a lime"))
'reject(); inform(obj=lime)'
>>> format_acts(nlu.parse("um it's uh a stapeler"))
'inform(obj=stapler)'
>>> format_acts(nlu.parse("orange", parse_acts("ask(attr=color)")))
'inform(color=orange)'
>>> format_acts(nlu.parse("this is a kettle"))
'inform(obj=kettle)'
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from dialogue.acts import ACT_SLOT_RULES, Act
from dialogue.nlu.combine import Combiner
from dialogue.nlu.grammar import Grammar, Problem, attribute_order, read_grammar
from dialogue.nlu.matcher import Matcher, TurnNotes
from dialogue.nlu.text import Cleaner
from dialogue.nlu.vocabulary import Vocabulary

__all__ = ["NLU", "Interpretation", "NluError", "check_grammars", "load_nlu"]

#: how many distinct (text, context) pairs :meth:`NLU.parse` remembers the acts of
PARSE_CACHE = 4096


class NluError(ValueError):
    """Input the NLU refuses: not text, not UTF-8, a bad n-best list."""


@dataclass(frozen=True)
class Interpretation:
    """The understanding of an n-best list: the acts and how sure the NLU is of them."""

    acts: tuple[Act, ...]
    confidence: float  # the summed weight of the hypotheses that mean ``acts``, in [0, 1]
    hypothesis: int | None = None  # index of the best hypothesis that means ``acts``


class NLU:
    """A compiled grammar. Build it with :func:`load_nlu`."""

    def __init__(self, grammar: Grammar, min_confidence: float = 0.0):
        if not 0.0 <= min_confidence <= 1.0:
            raise ValueError(f"min_confidence must be in [0, 1], got {min_confidence!r}")
        self.grammar = grammar
        #: n-best understandings less confident than this are not understood (no acts)
        self.min_confidence = min_confidence
        self._vocabulary = Vocabulary(grammar.attributes, grammar.language)
        self._matcher = Matcher(grammar, self._vocabulary)
        self._cleaner = Cleaner(grammar.language)
        self._combiner = Combiner(grammar.language.combine, attribute_order(grammar.attributes),
                                  grammar.default_attribute)
        self.problems: list[Problem] = list(self._matcher.problems)
        # A parse is a pure function of the text and the context (the grammar and vocabulary never
        # change after loading), and tutors repeat themselves ("yes", "no", "this is a ..."): the
        # acts of the last PARSE_CACHE distinct (text, context) pairs are kept (acts are immutable).
        self._parsed: dict[tuple[str, tuple[Act, ...]], tuple[Act, ...]] = {}

    # ------------------------------------------------------------------ what it knows

    @property
    def attributes(self) -> tuple[str, ...]:
        """The attribute names, in vocabulary order (``obj``, ``color``, ``shape``)."""
        return tuple(self.grammar.attributes)

    @property
    def default_attribute(self) -> str:
        return self.grammar.default_attribute

    def values(self, attribute: str) -> tuple[str, ...]:
        """The known values of ``attribute`` (``KeyError`` naming it if unknown)."""
        if attribute not in self.grammar.attributes:
            raise KeyError(f"unknown attribute {attribute!r}; known attributes: {', '.join(self.attributes)}")
        return self._vocabulary.values_of(attribute)

    def forms(self, attribute: str, value: str) -> tuple[str, ...]:
        """The words for a value, the first being how it is said; ``()`` for a new label."""
        return self.grammar.attributes[attribute].values.get(value, ())

    def is_open(self, attribute: str) -> bool:
        """Whether values outside the vocabulary are accepted as labels."""
        return self.grammar.attributes[attribute].open

    # ------------------------------------------------------------------ understanding

    def parse(self, text: str | bytes, context: Sequence[Act] = ()) -> tuple[Act, ...]:
        """The acts of one utterance, given the other speaker's previous acts."""
        text, context = _as_text(text), tuple(context)
        key = (text, context)
        acts = self._parsed.get(key)
        if acts is None:
            acts = self._parse(text, context, None)
            if len(self._parsed) >= PARSE_CACHE:
                self._parsed.pop(next(iter(self._parsed)), None)  # the oldest entry
            self._parsed[key] = acts
        return acts

    def explain(self, text: str | bytes, context: Sequence[Act] = ()) -> tuple[tuple[Act, ...], list]:
        """The acts of one utterance and the matches that made them: ``[(intent, matched words), ...]``."""
        trace: list = []
        return self._parse(_as_text(text), tuple(context), trace), trace

    def _parse(self, text: str, context: tuple[Act, ...], trace: list | None) -> tuple[Act, ...]:
        context_attributes = self._context_attributes(context)
        language = self.grammar.language
        labels_after_question = any(a.name in language.labels_after for a in context)
        guess = {k: v for a in context if a.name in language.guess_acts for k, v in a.slots}
        acts: list[Act] = []
        taken: set[str] = set()
        notes = TurnNotes()
        sentences = self._cleaner.sentences(text)
        alone = len(sentences) == 1
        for sentence in sentences:
            acts.extend(self._matcher.sentence_acts(sentence, context, context_attributes, labels_after_question,
                                                    taken, guess, trace, alone, notes))
        return self._combiner.combine(self._combiner.settle(acts, guess, notes.verdicts, notes.words), context)

    def parse_nbest(self, hyps: Sequence[tuple[str, float | None]], context: Sequence[Act] = (),
                    min_confidence: float | None = None) -> Interpretation:
        """One interpretation of ASR hypotheses (best first), each with a confidence in [0, 1] or None.

        Hypotheses that mean the same acts pool their weight; the acts with the most
        weight win (ties: the earlier hypothesis), and an interpretation with acts
        beats "understood nothing" whenever any hypothesis has acts. Weights are the
        given confidences; when any is missing, all hypotheses get rank weights
        1, 1/2, 1/3, ... normalised to sum 1 (Android may send no scores). When the
        winner's weight is below ``min_confidence`` (default :attr:`min_confidence`)
        nothing is understood: the acts are empty, the confidence stays as it was,
        ``hypothesis`` is None.
        """
        hyps = list(hyps)
        if not hyps:
            return Interpretation((), 0.0, None)
        texts, scores = [], []
        for i, item in enumerate(hyps):
            if not (isinstance(item, (tuple, list)) and len(item) == 2):
                raise NluError(f"hypothesis {i}: expected (text, confidence), got {item!r}")
            text, score = item
            texts.append(_as_text(text))
            if score is not None:
                if isinstance(score, bool) or not isinstance(score, (int, float)) or not math.isfinite(score) \
                        or not 0.0 <= score <= 1.0:
                    raise NluError(f"hypothesis {i}: confidence must be a number in [0, 1] or None, got {score!r}")
            scores.append(score)
        if any(s is None for s in scores):
            ranks = [1.0 / (i + 1) for i in range(len(hyps))]
            total = sum(ranks)
            weights = [r / total for r in ranks]
        else:
            total = sum(scores)
            # Confidences of alternatives cannot sum past certainty.
            weights = [s / total for s in scores] if total > 1.0 else list(scores)
        pooled: dict[tuple[Act, ...], list] = {}
        for i, (text, weight) in enumerate(zip(texts, weights, strict=True)):
            acts = self.parse(text, context)
            entry = pooled.setdefault(acts, [0.0, i])
            entry[0] += weight
        ranked = sorted(pooled.items(), key=lambda kv: (not kv[0], -kv[1][0], kv[1][1]))
        acts, (weight, index) = ranked[0]
        confidence = min(1.0, max(0.0, weight))
        floor = self.min_confidence if min_confidence is None else min_confidence
        if confidence < floor:
            return Interpretation((), confidence, None)
        return Interpretation(acts, confidence, index)

    def _context_attributes(self, context: Sequence[Act]) -> tuple[str, ...]:
        """Attributes the last act about attributes in ``context`` concerns."""
        for act in reversed(context):
            if ACT_SLOT_RULES[act.name] == "attr":
                return act.attributes or (self.grammar.default_attribute,)
            if act.slots:
                return act.attributes
        return ()


def _as_text(text) -> str:
    if isinstance(text, str):
        return text
    if isinstance(text, (bytes, bytearray)):
        try:
            return bytes(text).decode("utf-8")
        except UnicodeDecodeError as exc:
            raise NluError(f"utterance is not UTF-8 text (byte 0x{text[exc.start]:02x} at {exc.start})") from None
    raise NluError(f"an utterance must be text, got {type(text).__name__}")


def _default_dir() -> Path:
    from dialogue.config import PROJECT_ROOT

    return PROJECT_ROOT / "grammars"


def check_grammars(grammars_dir: str | Path | None = None, min_confidence: float = 0.0
                   ) -> tuple[NLU | None, list[Problem]]:
    """Read, check and compile a grammar folder: ``(nlu or None, problems (file, line, msg))``."""
    grammar, problems = read_grammar(grammars_dir if grammars_dir is not None else _default_dir())
    if grammar is None:
        return None, problems
    nlu = NLU(grammar, min_confidence)
    return nlu, problems + nlu.problems


def load_nlu(grammars_dir: str | Path | None = None, min_confidence: float = 0.0) -> NLU:
    """The NLU of a grammar folder (default: the project's ``grammars/``).

    ``min_confidence``: n-best understandings below it are not understood (:meth:`NLU.parse_nbest`).
    Raises :class:`robotio.YamlError` listing every problem (file:line) of the folder.
    """
    from dialogue.nlu.grammar import _as_yaml_error

    folder = grammars_dir if grammars_dir is not None else _default_dir()
    nlu, problems = check_grammars(folder, min_confidence)
    if problems or nlu is None:
        raise _as_yaml_error(folder, problems)
    return nlu
