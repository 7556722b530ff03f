"""The robot's offline speech recogniser: pocketsphinx over a grammar made from the NLU's own files.

The recogniser only has to hear what the NLU can understand, so its grammar is
generated, never written by hand: :func:`build_jsgf` turns every pattern line of
``grammars/intents.yml`` into a JSGF expansion (the pattern syntax is JSGF's:
``(a|b)``, ``[a]``), ``{value}`` / ``{obj}`` / ``{color}`` / ``{shape}`` into rules
over the vocabulary's forms (with their determiners: "a", "my", "a kind of"), and
``{attr}`` into the attributes' names. Where the cleaned pattern says ``it is``, the
spoken contraction ``it's`` is accepted too (``language.yml``'s contractions, read
backwards), and the NLU expands it again. A turn is one or more sentences ("no. it's
a lime"). Words the acoustic model's dictionary cannot pronounce are left out (with
the forms or patterns that need them), and :attr:`GrammarReport.unpronounceable`
lists them.

:class:`Recogniser` decodes 16 kHz mono 16-bit WAV (other rates and stereo are
converted) into an n-best list ``[(transcript, confidence)]``, best first, the
form :meth:`dialogue.robot.Robot.hear` takes. The acoustic model is the stock en-us
one enrolled on the voices the recogniser is to hear (:func:`enrol`: MAP adaptation of
its means, fitted on the dev set's espeak-ng speech, shipped as
``recogniser/espeak-enrolment.txt``). Each utterance is decoded at each frequency warp of
``WARPS`` and the n-best lists pooled, transcripts that sound the same as one;
confidences are the hypotheses' posterior shares of the pooled list (the decoder's log
path scores, scaled by ``POSTERIOR_SCALE`` and softmaxed), so they sum to 1. Each utterance gets a fresh
search (the decoder's front end is rebuilt: its noise estimate, cepstral mean and
frequency warp), so a file's result never depends on what was heard before it, in
this recogniser or another of the process.

>>> report = build_jsgf()
>>> report.jsgf.startswith("#JSGF V1.0;")
True
>>> "<obj>" in report.jsgf and "coffee mug" in report.jsgf
True
"""

from __future__ import annotations

import functools
import io
import math
import re
import sys
import threading
import wave
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = ["AsrError", "GrammarReport", "Recogniser", "build_jsgf", "read_wav", "transcribe"]

RATE = 16000
#: The longest utterance decoded (seconds); longer audio is refused.
MAX_SECONDS = 30.0
#: How many hypotheses an n-best list holds at most, and how many each decoding pass gives.
NBEST = 10
NBEST_PER_PASS = 10
#: The frequency warps each utterance is decoded with (1.0: the acoustic model's own; 1.1 fits
#: higher voices), their n-best lists pooled. Before enrolment, (1.0, 1.1) raised act accuracy on the
#: dev set from 64.3% to 67.1%; enrolled, the second pass adds one utterance in 207 (two-fold
#: cross-validation on the dev set: 92.3% against 91.8%) at twice the CPU, so one pass.
WARPS = (1.0,)
#: The scale of the decoder's log path scores in the n-best posterior (module docstring): the
#: scores are scaled down by the decoder; 20 made confidence match accuracy on the dev set
#: (expected calibration error 0.04 over five bins).
POSTERIOR_SCALE = 20.0
#: The n-gram search's word insertion penalty and language weight: pocketsphinx's defaults. The
#: stock model wanted 0.1 and 8.0 (espeak speech decoded as strings of short words); enrolled, the
#: defaults do as well or better (dev set, two-fold cross-validated act accuracy: 91.8% at 0.1 / 8.0,
#: 92.8% at 0.1 / 6.5 and at 0.65 / 6.5, 92.3% at 0.1 / 5.0, 90.9% at 0.1 / 10).
WORD_INSERTION = 0.65
LANGUAGE_WEIGHT = 6.5

_TOKEN = re.compile(r"\(|\)|\[|\]|\||\{[^{}]*\}|[^\s()\[\]|{}]+")


def _spoken(pattern: str) -> str:
    """A pattern line without its commas (a pause is not a word)."""
    return re.sub(r"\[\s*,\s*\]|,", " ", pattern)


class AsrError(ValueError):
    """Audio the recogniser cannot take (not a WAV, too long, empty), or no recogniser installed."""


# ----------------------------------------------------------------------------- the grammar


@dataclass(frozen=True)
class GrammarReport:
    jsgf: str
    patterns: int  # pattern lines turned into expansions
    dropped_patterns: tuple[str, ...] = ()  # left out: a word cannot be pronounced
    unpronounceable: tuple[str, ...] = ()  # words without a pronunciation
    words: frozenset[str] = field(default_factory=frozenset)  # every word the grammar can say


def _default_grammars() -> Path:
    from dialogue.config import PROJECT_ROOT

    return PROJECT_ROOT / "grammars"


def _model_dictionary() -> Path:
    from pocketsphinx import get_model_path

    return Path(get_model_path()) / "en-us" / "cmudict-en-us.dict"


@functools.lru_cache(maxsize=4)
def _dictionary_words(path: Path) -> frozenset[str]:
    words = set()
    with open(path, encoding="utf-8", errors="replace") as fh:
        for line in fh:
            head = line.split(" ", 1)[0]
            words.add(head.split("(", 1)[0])
    return frozenset(words)


#: The en-us acoustic model's phones (its mdef, less silence): what a pronunciation may use.
ARPABET = frozenset("AA AE AH AO AW AY B CH D DH EH ER EY F G HH IH IY JH K L M N NG OW OY P R S SH T TH "
                    "UH UW V W Y Z ZH".split())


def pronunciations(grammars: str | Path | None = None) -> dict[str, str]:
    """``grammars/pronunciations.yml``: words the model's dictionary lacks, with their phones ({} if no file).

    Bad entries raise :class:`robotio.yamlfile.YamlError` naming the file, line and value.
    """
    path = Path(grammars or _default_grammars()) / "pronunciations.yml"
    if not path.exists():
        return {}
    return dict(_load_lexicon(path).words)


def _load_lexicon(path: Path):
    from typing import Literal

    from pydantic import field_validator

    from robotio.yamlfile import StrictModel, load_yaml_model

    class Lexicon(StrictModel):
        version: Literal[1]
        words: dict[str, str]

        @field_validator("words")
        @classmethod
        def _phones(cls, words: dict[str, str]) -> dict[str, str]:
            for word, phones in words.items():
                if not re.fullmatch(r"[a-z][a-z'-]*", word):
                    raise ValueError(f"{word!r}: a word is lower-case letters, ' and -")
                bad = [p for p in phones.split() if p not in ARPABET]
                if bad or not phones.split():
                    raise ValueError(f"{word}: {' '.join(bad) or 'no phones'} is not a phone of the en-us model "
                                     f"({' '.join(sorted(ARPABET))})")
            return words

    return load_yaml_model(path, Lexicon, empty_ok=False)


def _sayable(grammars: str | Path | None = None, dictionary: str | Path | None = None) -> frozenset[str]:
    """Every word the recogniser can pronounce: its dictionary's and ``pronunciations.yml``'s."""
    words = _dictionary_words(Path(dictionary) if dictionary else _model_dictionary())
    return words | frozenset(pronunciations(grammars))


def _jsgf_word(word: str) -> str:
    return word if re.fullmatch(r"[a-z0-9']+", word) else f'"{word}"'


class _Converter:
    """Pattern lines (the NLU's syntax) to JSGF expansions; None when a word cannot be said."""

    def __init__(self, can_say, contractions: dict[str, list[str]], attributes: Sequence[str]):
        self.can_say = can_say
        self.contractions = contractions  # "it is" -> ["it's"]
        self.attributes = set(attributes)
        self.missing: set[str] = set()

    def convert(self, text: str) -> str | None:
        tokens = _TOKEN.findall(_spoken(text))
        self.pos, self.tokens = 0, tokens
        out = self._sequence(())
        return out if out else None

    def _sequence(self, closers: tuple[str, ...]) -> str | None:
        parts: list[str] = []
        words: list[str] = []
        ok = True

        def flush() -> None:
            if words:
                parts.append(self._words(words))
                words.clear()

        while self.pos < len(self.tokens) and self.tokens[self.pos] not in closers + ("|",):
            token = self.tokens[self.pos]
            self.pos += 1
            if token in ("(", "["):
                flush()
                inner = self._alternatives(")" if token == "(" else "]")
                if inner is None:
                    ok = False
                    continue
                body, nullable = inner
                parts.append(f"[{body}]" if token == "[" or nullable else f"({body})")
            elif token.startswith("{"):
                flush()
                name = token[1:-1]
                parts.append("[<any>]" if name == "any" else f"<{name}>")
            else:
                if not self.can_say(token):
                    self.missing.add(token)
                    ok = False
                words.append(token)
        flush()
        return " ".join(parts) if ok else None

    def _words(self, words: list[str]) -> str:
        """A run of fixed words, with spoken contractions of any two-word phrase in it."""
        out: list[str] = []
        i = 0
        while i < len(words):
            pair = " ".join(words[i:i + 2])
            spoken = [c for c in self.contractions.get(pair, ()) if self.can_say(c)] if i + 1 < len(words) else []
            if spoken:
                out.append("(" + " | ".join([pair] + [_jsgf_word(c) for c in spoken]) + ")")
                i += 2
            else:
                out.append(_jsgf_word(words[i]))
                i += 1
        return " ".join(out)

    def _alternatives(self, closer: str) -> tuple[str, bool] | None:
        options: list[str] = []
        nullable = False
        while True:
            seq = self._sequence((closer,))
            if self.pos >= len(self.tokens):
                return None
            token = self.tokens[self.pos]
            self.pos += 1
            if seq is None:
                pass  # an alternative that cannot be said is left out
            elif seq == "":
                nullable = True
            else:
                options.append(seq)
            if token == closer:
                if not options:
                    return None
                return " | ".join(options), nullable


def build_jsgf(grammars: str | Path | None = None, dictionary: str | Path | None = None) -> GrammarReport:
    """A JSGF grammar of every tutor turn the NLU's patterns describe (module docstring)."""
    from dialogue.nlu.grammar import load_grammar

    grammar = load_grammar(grammars or _default_grammars())
    known = _sayable(grammars, dictionary)

    def can_say(word: str) -> bool:
        return word in known

    language = grammar.language
    contractions: dict[str, list[str]] = {}
    for short, long in language.contractions.items():
        if len(long.split()) == 2 and "'" in short:
            contractions.setdefault(long, []).append(short)
    conv = _Converter(can_say, contractions, list(grammar.attributes))
    rules: list[str] = []
    said: set[str] = set()

    def phrase_ok(phrase: str) -> bool:
        words = phrase.split()
        bad = [w for w in words if not can_say(w)]
        conv.missing.update(bad)
        if not bad:
            said.update(words)
        return not bad

    def alternatives(phrases) -> str:
        seen: list[str] = []
        for p in phrases:
            if p not in seen and phrase_ok(p):
                seen.append(p)
        return " | ".join(" ".join(_jsgf_word(w) for w in p.split()) for p in seen) or "<VOID>"

    determiners = [d for d in language.determiners]
    rules.append(f"<det> = {alternatives(determiners)};")
    forms_rules = []
    for name, attribute in grammar.attributes.items():
        forms = [f for forms in attribute.values.values() for f in forms]
        rules.append(f"<{name}_form> = {alternatives(forms)};")
        rules.append(f"<{name}> = [<det>] <{name}_form>;")
        forms_rules.append(f"<{name}_form>")
    names = [n for attribute in grammar.attributes.values() for n in attribute.names]
    rules.append(f"<attr> = {alternatives(names)};")
    rules.append(f"<form> = {' | '.join(forms_rules)};")
    rules.append("<value> = [<det>] [<form>] <form> [and [<det>] <form>];")
    rules.append(f"<any> = [<det>] (<{grammar.default_attribute}_form> | one | thing | object | item);")
    # A pattern "PREFIX {value} SUFFIX" joins one shared "<pre> <value> [<post>]": the value's
    # forms are copied into the search graph once, not once per pattern (pocketsphinx copies a
    # rule at every reference; per-pattern copies made the decoder take a minute to build).
    fixed: list[str] = []
    pre: list[str] = []
    post: list[str] = []
    dropped: list[str] = []
    count = 0
    for intent in grammar.intents:
        for text, _line in intent.patterns:
            tokens = _TOKEN.findall(_spoken(text))
            depth, slots = 0, []
            for i, token in enumerate(tokens):
                depth += token in ("(", "[") and 1 or token in (")", "]") and -1 or 0
                if depth == 0 and token == "{value}":
                    slots.append(i)
            if len(slots) == 1:
                i = slots[0]
                parts = [conv.convert(" ".join(tokens[:i])) if i else "",
                         conv.convert(" ".join(tokens[i + 1:])) if i + 1 < len(tokens) else ""]
                if None in parts:
                    dropped.append(text)
                    continue
                pre.append(parts[0] or "<NULL>")
                post.append(parts[1] or "<NULL>")
            else:
                converted = conv.convert(text)
                if converted is None:
                    dropped.append(text)
                    continue
                fixed.append(converted)
            said.update(t for t in tokens if re.fullmatch(r"[a-z0-9']+", t))
            count += 1
    rules.append("<pre> = " + "\n    | ".join(dict.fromkeys(pre)) + ";")
    rules.append("<post> = " + "\n    | ".join(dict.fromkeys(post)) + ";")
    body = "\n    | ".join(list(dict.fromkeys(fixed)) + ["<pre> <value> <post>"])
    rules.append(f"<sentence> = {body};")
    header = ["#JSGF V1.0;", "grammar tutor;", "public <turn> = <sentence>+;"]
    said |= {c for cs in contractions.values() for c in cs if can_say(c)}
    return GrammarReport("\n".join(header + rules) + "\n", count, tuple(dropped), tuple(sorted(conv.missing)),
                         frozenset(said))


def grammar_sentences(grammars: str | Path | None = None, per_pattern: int = 3, seed: int = 0,
                      dictionary: str | Path | None = None) -> list[str]:
    """Sentences of the same language as :func:`build_jsgf`'s grammar, drawn from the pattern lines.

    Every pattern line gives ``per_pattern`` sentences (its alternatives and optional
    parts drawn at random, seeded); every vocabulary form is said at least once in
    each pattern with a ``{value}`` of its attribute, round robin, so the model knows
    all of them; spoken contractions replace their expansions half of the time.
    """
    import random

    from dialogue.nlu.grammar import load_grammar

    grammar = load_grammar(grammars or _default_grammars())
    known = _sayable(grammars, dictionary)
    rng = random.Random(seed)
    language = grammar.language
    spoken = {long: short for short, long in language.contractions.items()
              if len(long.split()) == 2 and "'" in short and short in known}
    ok = lambda phrase: all(w in known for w in phrase.split())  # noqa: E731
    forms = {a: [f for fs in at.values.values() for f in fs if ok(f)] for a, at in grammar.attributes.items()}
    every = [f for fs in forms.values() for f in fs]
    names = [n for at in grammar.attributes.values() for n in at.names if ok(n)]
    dets = [d for d in language.determiners if ok(d)]
    turn = {"n": 0}

    def draw(pool: list[str]) -> list[str]:
        turn["n"] += 1
        phrase = pool[turn["n"] % len(pool)]
        return ([] if rng.random() < 0.4 else rng.choice(dets).split()) + phrase.split()

    def expand(tokens: list[str], pos: int, closers: tuple[str, ...]) -> tuple[list[str], int]:
        out: list[str] = []
        while pos < len(tokens) and tokens[pos] not in closers + ("|",):
            token = tokens[pos]
            pos += 1
            if token in ("(", "["):
                close = ")" if token == "(" else "]"
                options = []
                while True:
                    seq, pos = expand(tokens, pos, (close,))
                    options.append(seq)
                    end = tokens[pos]
                    pos += 1
                    if end == close:
                        break
                if token == "[":
                    options.append([])
                out += rng.choice(options)
            elif token.startswith("{"):
                name = token[1:-1]
                if name == "attr":
                    out += rng.choice(names).split()
                elif name == "any":
                    out += rng.choice(["it", "the object", "this thing", "this"]).split()
                else:
                    out += draw(every if name == "value" else forms[name])
            else:
                out.append(token)
        return out, pos

    sentences = []
    for intent in grammar.intents:
        for text, _ in intent.patterns:
            tokens = _TOKEN.findall(_spoken(text))
            for _ in range(per_pattern):
                words, _ = expand(tokens, 0, ())
                sentence = " ".join(words)
                for long, short in spoken.items():
                    if rng.random() < 0.5:
                        sentence = re.sub(rf"\b{long}\b", short, sentence)
                if ok(sentence):
                    sentences.append(sentence)
    return sentences


def spoken_words(text: str) -> list[str]:
    """``text``'s words as the decoder spells them: lower case, punctuation dropped."""
    return re.sub(r"[^a-z' ]+", " ", text.lower()).split()


def corpus_sentences(corpora: str | Path | None = None, grammars: str | Path | None = None,
                     dictionary: str | Path | None = None) -> list[str]:
    """The tutor's turns of the dialogue corpus (``corpora/``), cleaned as the decoder spells words.

    Lower case, punctuation dropped (:func:`spoken_words`); a turn with a word the dictionary cannot
    pronounce is left out. These are how tutors actually word their turns, which
    the grammar's patterns alone cannot tell (every alternative of a pattern line
    is equally likely there).
    """
    from dialogue.corpus import load_corpus
    from dialogue.nlu.grammar import load_grammar

    grammar = load_grammar(grammars or _default_grammars())
    known = _sayable(grammars, dictionary)
    corpus = load_corpus(corpora, list(grammar.attributes))
    out = []
    for _, turn in corpus.turns("T"):
        words = spoken_words(turn.text)
        if words and all(w in known for w in words):
            out.append(" ".join(words))
    return out


#: How many times the corpus's tutor turns count against the grammar's sentences in the model.
CORPUS_WEIGHT = 3
#: The share of each n-gram order's probability left for unseen continuations (ArpaBoLM's
#: discount). Small: what a tutor says is close to the sentences the model learned, and every
#: bit of mass left to unseen word orders is room for "do you got it" in "great job"
#: (measured on benchmarks/asr_dev_utterances.yml: act accuracy 58.5% at 0.5, 64.3% at 0.1).
DISCOUNT_MASS = 0.1


def _value_index(grammar, can_say) -> tuple[dict[str, list[str]], dict[str, str]]:
    """Each attribute's sayable forms, and the attribute of every form that names one attribute only."""
    forms = {a: [f for fs in at.values.values() for f in fs if all(can_say(w) for w in f.split())]
             for a, at in grammar.attributes.items()}
    owners: dict[str, set[str]] = {}
    for attribute, phrases in forms.items():
        for phrase in phrases:
            owners.setdefault(phrase, set()).add(attribute)
    return forms, {phrase: next(iter(a)) for phrase, a in owners.items() if len(a) == 1}


def delexicalise(words: Sequence[str], owner: dict[str, str], longest: int | None = None) -> tuple[str, ...]:
    """``words`` with every value phrase (longest first) replaced by its attribute's slot, ``<obj>``.

    A phrase of two attributes ("orange": the fruit and the colour) stays a word, so the
    model keeps what the sentence said about which one it was. ``longest``: the most
    words a phrase of ``owner`` has (computed when not given).
    """
    if longest is None:
        longest = max((len(p.split()) for p in owner), default=1)
    out: list[str] = []
    i = 0
    while i < len(words):
        for n in range(min(longest, len(words) - i), 0, -1):
            attribute = owner.get(" ".join(words[i:i + n]))
            if attribute is not None:
                out.append(f"<{attribute}>")
                i += n
                break
        else:
            out.append(words[i])
            i += 1
    return tuple(out)


class _WeightedCounts:
    """An ARPA trigram model from weighted sentences, through pocketsphinx's ``ArpaBoLM``.

    ``ArpaBoLM`` only counts whole sentences of text; a class model needs a sentence's
    weight spread over every value its slot can take (1/N each), so the counts are fed in
    directly. Its count tables are the documented inputs of its ``compute`` (pocketsphinx
    is pinned in pyproject.toml's asr extra).
    """

    def __init__(self, discount: float):
        from pocketsphinx.lm import ArpaBoLM

        self.lm = ArpaBoLM(discount_mass=discount)

    def add(self, words: Sequence[str], weight: float) -> None:
        lm, words = self.lm, ["<s>", *words, "</s>"]
        lm.sent_count += 1
        for j, w1 in enumerate(words):
            lm.grams_1[w1] += weight
            if j + 1 < len(words):
                lm.grams_2[w1][words[j + 1]] += weight
                if j + 2 < len(words):
                    lm.grams_3[w1][words[j + 1]][words[j + 2]] += weight

    def arpa(self) -> str:
        self.lm.compute()
        buf = io.StringIO()
        self.lm.write(buf)
        return buf.getvalue()


def build_lm(grammars: str | Path | None = None, per_pattern: int = 3, seed: int = 0,
             corpora: str | Path | None = None, corpus_weight: float = CORPUS_WEIGHT,
             discount: float = DISCOUNT_MASS) -> str:
    """An ARPA trigram class model of what a tutor says (``ArpaBoLM``'s estimates).

    Its sentences are :func:`grammar_sentences` (every pattern line: what the NLU
    understands) and, ``corpus_weight`` times over, the corpus's tutor turns
    (:func:`corpus_sentences`: which of those wordings tutors use). Each sentence is
    delexicalised (:func:`delexicalise`: "it's a <obj>") and its weight shared among
    every form of the slot's attribute, so "it's a jar of jam" is as likely as the
    "it's a lime" the corpus happened to say: the model is a class model over the
    vocabulary, written out as words because pocketsphinx's decoder takes no classes.
    Without the classes the model knew a form in the two or three contexts the corpus
    and the round robin of :func:`grammar_sentences` gave it, and heard "some garlic" in
    "a bulb" (act accuracy 53.6% -> 60.4% on benchmarks/asr_dev_utterances.yml).
    """
    from dialogue.nlu.grammar import load_grammar

    grammar = load_grammar(grammars or _default_grammars())
    known = _sayable(grammars)
    forms, owner = _value_index(grammar, known.__contains__)
    longest = max((len(p.split()) for p in owner), default=1)
    weights: dict[tuple[str, ...], float] = {}
    sources = [(grammar_sentences(grammars, per_pattern, seed), 1.0)]
    if corpus_weight:
        sources.append((corpus_sentences(corpora, grammars), float(corpus_weight)))
    for sentences, weight in sources:
        for sentence in sentences:
            key = delexicalise(sentence.split(), owner, longest)
            weights[key] = weights.get(key, 0.0) + weight
    counts = _WeightedCounts(discount)
    for sentence, weight in weights.items():
        slots = [i for i, token in enumerate(sentence) if token[1:-1] in forms and token.startswith("<")]
        if not slots:
            counts.add(sentence, weight)
            continue
        # The first slot takes every form once; later slots of the sentence step through theirs
        # at other strides, so two-slot sentences ("a red apple") still see every form.
        n = len(forms[sentence[slots[0]][1:-1]])
        for k in range(n):
            words: list[str] = []
            for i, token in enumerate(sentence):
                if i in slots:
                    pool = forms[token[1:-1]]
                    form = pool[(k * (1 + 7 * slots.index(i))) % len(pool)]
                    if words and words[-1] in ("a", "an"):  # "an apple", "a notebook": never "an notebook"
                        words[-1] = "an" if form[0] in "aeiou" else "a"
                    words += form.split()
                else:
                    words.append(token)
            counts.add(words, weight / n)
    return counts.arpa()


# ----------------------------------------------------------------------------- audio


def read_wav(source: str | Path | bytes) -> np.ndarray:
    """A WAV file (path or bytes) as 16 kHz mono int16 samples; raises :class:`AsrError` if it is not one."""
    name = "audio" if isinstance(source, (bytes, bytearray)) else str(source)
    try:
        fh = wave.open(io.BytesIO(source) if isinstance(source, (bytes, bytearray)) else str(source), "rb")
    except FileNotFoundError:
        raise AsrError(f"{name}: no such file") from None
    except (wave.Error, EOFError) as exc:
        raise AsrError(f"{name}: not a PCM WAV file ({exc})") from None
    with fh:
        channels, width, rate = fh.getnchannels(), fh.getsampwidth(), fh.getframerate()
        frames = fh.getnframes()
        if width != 2:
            raise AsrError(f"{name}: {8 * width}-bit samples; send 16-bit PCM (16 kHz mono)")
        if rate < 8000 or rate > 96000:
            raise AsrError(f"{name}: sample rate {rate} Hz; send 16 kHz mono")
        limit = int(MAX_SECONDS * rate)
        data = fh.readframes(min(frames, limit + 1))  # a streamed WAV may claim any length: read what is there
        if len(data) // (2 * channels) > limit:
            raise AsrError(f"{name}: more than {MAX_SECONDS:g} s of audio")
    samples = np.frombuffer(data[: len(data) // (2 * channels) * 2 * channels], dtype="<i2")
    if channels > 1:
        samples = samples.reshape(-1, channels).mean(axis=1)
    if rate != RATE:
        from scipy.signal import resample_poly

        g = math.gcd(RATE, rate)
        samples = resample_poly(samples.astype(np.float64), RATE // g, rate // g)
    return np.clip(np.asarray(samples), -32768, 32767).astype(np.int16)


# ----------------------------------------------------------------------------- the recogniser


class Recogniser:
    """pocketsphinx over the language of the NLU's patterns; one utterance at a time in the process (thread-safe).

    ``mode="lm"`` (default) decodes with a trigram class model of sentences drawn from
    the grammar and of the corpus's tutor turns (:func:`build_lm`): pocketsphinx's grammar
    (FSG) search does not scale to the full grammar (measured: more than 100 s for one
    utterance, with the optional parts of every pattern line), its n-gram search does
    (about a tenth of real time per pass). ``mode="jsgf"`` decodes with the JSGF
    grammar itself (:func:`build_jsgf`, or ``jsgf``), for small grammars.

    Every utterance is decoded once per frequency warp of ``warps`` (vocal tract length:
    1.0 is the acoustic model's own, 1.1 fits higher, shorter voices), and the n-best
    lists are pooled (:meth:`transcribe`).

    ``enrolment``: an enrolment file (:func:`load_enrolment`) whose adapted means replace the
    stock model's; ``"shipped"`` (default) is ``recogniser/espeak-enrolment.txt``, fitted on
    espeak-ng's voices (act accuracy on the dev set, cross-validated: 63% -> 92%); None
    decodes with the stock model, which may suit human voices better (not measured).
    """

    def __init__(self, jsgf: str | None = None, *, grammars: str | Path | None = None, nbest: int = NBEST,
                 mode: str = "lm", warps: Sequence[float] = WARPS, enrolment: str | Path | None = "shipped"):
        try:
            from pocketsphinx import Decoder
        except ImportError:  # pragma: no cover - the asr extra is part of the install
            raise AsrError("pocketsphinx is not installed: pip install 'robot-tutor[asr]'") from None
        if mode not in ("lm", "jsgf"):
            raise ValueError(f"mode must be 'lm' or 'jsgf', got {mode!r}")
        if not warps or any(not 0.5 <= w <= 2.0 for w in warps):
            raise ValueError(f"warps must be frequency warp factors in [0.5, 2], got {warps!r}")
        self.mode = "jsgf" if jsgf is not None else mode
        self.nbest = nbest
        self.warps = tuple(warps)
        search = {"wip": WORD_INSERTION, "lw": LANGUAGE_WEIGHT} if self.mode == "lm" else {}
        from dialogue.nlu.grammar import load_grammar

        vocabulary = load_grammar(grammars or _default_grammars())
        self._forms = frozenset(f for at in vocabulary.attributes.values() for fs in at.values.values() for f in fs)
        self._longest = max((len(f.split()) for f in self._forms), default=1)
        self._decoders = []
        self.enrolment = None if enrolment is None else default_enrolment() if enrolment == "shipped" else Path(enrolment)
        model: dict[str, str] = {}
        #: the enrolment's header (its voices, utterances, the command that made it; None: stock model)
        self.enrolment_header: dict[str, str] | None = None
        if self.enrolment is not None:
            enrolled = cached_enrolment(self.enrolment)
            self.enrolment_header = enrolled.header
            model["mean"] = _means_file(enrolled.means)
        lexicon = pronunciations(grammars)
        if self.mode == "jsgf":
            self.jsgf = jsgf if jsgf is not None else build_jsgf(grammars).jsgf
        else:
            arpa = build_lm(grammars)
        try:
            for warp in self.warps:
                # Named even when neutral: the C library keeps the warp in one global that every
                # decoder's front end rebuild (reinit_feat, in _decode) sets from its own config.
                warping = {"warp_type": "inverse_linear", "warp_params": f"{warp:g}"}
                decoder = Decoder(samprate=RATE, loglevel="FATAL", bestpath=True, **search, **warping, **model)
                for word, phones in lexicon.items():
                    decoder.add_word(word, phones, False)
                if self.mode == "jsgf":
                    decoder.add_jsgf_string("tutor", self.jsgf)
                else:
                    _add_lm(decoder, arpa)
                decoder.activate_search("tutor")
                self._decoders.append((decoder, decoder.get_cmn(False)))
        finally:
            if "mean" in model:
                Path(model["mean"]).unlink(missing_ok=True)

    def _decode(self, decoder, cmn, samples: np.ndarray) -> list[tuple[str, float]]:
        """One pass: up to ``NBEST_PER_PASS`` distinct transcripts with their natural-log path scores."""
        # Every utterance from the same start: the front end's noise estimate and cepstral mean
        # (and, in the C library, the frequency warp, which is global) carry over from the last
        # utterance decoded by any decoder of the process; rebuilt, a file's result never depends
        # on what was heard before it.
        decoder.reinit_feat()
        decoder.set_cmn(cmn)
        decoder.start_utt()
        decoder.process_raw(samples.tobytes(), full_utt=True)
        decoder.end_utt()
        best = decoder.hyp()
        if best is None or not best.hypstr.strip():
            return []
        out = [(" ".join(best.hypstr.split()), best.score)]
        try:
            for hyp in decoder.nbest():
                text = " ".join((getattr(hyp, "hypstr", "") or "").split())
                if text and text not in (t for t, _ in out):
                    out.append((text, hyp.score))
                if len(out) >= NBEST_PER_PASS:
                    break
        except (RuntimeError, ValueError, AttributeError):
            pass
        # The bindings give a path's score as a probability (logmath.exp of the decoder's
        # log score); its log is the log-domain score, scaled down by the decoder.
        return [(text, math.log(score) if score > 0 else -math.inf) for text, score in out]

    def _values_named(self, text: str) -> int:
        """How many vocabulary forms ``text`` says, word for word."""
        words = text.split()
        return sum(" ".join(words[i:i + n]) in self._forms for i in range(len(words))
                   for n in range(1, min(self._longest, len(words) - i) + 1))

    def _sound(self, text: str) -> tuple[str, ...]:
        """``text``'s words as phones (the decoder's dictionary; a word it lacks stays as it is)."""
        decoder = self._decoders[0][0]
        return tuple(decoder.lookup_word(word) or word for word in text.split())

    def transcribe(self, audio: str | Path | bytes | np.ndarray) -> list[tuple[str, float]]:
        """The n-best hypotheses of one utterance, ``[(transcript, confidence)]``, best first ([] for silence).

        A transcript's confidence is its posterior share among the pooled n-best lists of
        every warp: ``sum over passes of exp(POSTERIOR_SCALE * log score)``, normalised
        over the ``nbest`` kept, so the shares of a list sum to 1 and the NLU's pooling of
        hypotheses that mean the same acts (``parse_nbest``) is the posterior of those
        acts. ``POSTERIOR_SCALE`` was set so that confidence matches how often the
        understanding is right on benchmarks/asr_dev_utterances.yml.
        """
        samples = audio if isinstance(audio, np.ndarray) else read_wav(audio)
        if samples.dtype != np.int16:
            raise AsrError("samples must be 16 kHz mono int16")
        if len(samples) == 0:
            return []
        with _DECODING:
            passes = [self._decode(decoder, cmn, samples) for decoder, cmn in self._decoders]
        # Transcripts that sound the same ("i don't know", "i don't no": every word with the same
        # phones) are one hypothesis of what was said: their weights pool under one spelling, the
        # one naming the most vocabulary values ("a pear", not "a pair"), then the best scored.
        # Apart, the homophones' reject() ("no") could outweigh dont_know().
        pooled: dict[tuple[str, ...], list] = {}  # sound -> [(values named, scaled log score), spelling, pooled]
        for hyps in passes:
            for text, log_score in hyps:
                scaled = POSTERIOR_SCALE * log_score
                rank = (self._values_named(text), scaled)
                entry = pooled.get(sound := self._sound(text))
                if entry is None:
                    pooled[sound] = [rank, text, scaled]
                    continue
                if rank > entry[0]:
                    entry[0], entry[1] = rank, text
                entry[2] = float(np.logaddexp(entry[2], scaled))
        ranked = sorted(((text, total) for _, text, total in pooled.values()), key=lambda kv: -kv[1])[: self.nbest]
        if not ranked:
            return []
        logs = np.array([v for _, v in ranked])
        if not np.isfinite(logs.max()):  # every path underflowed: rank order is all that is left
            logs = -np.arange(len(ranked), dtype=np.float64)
        shares = np.exp(logs - logs.max())
        shares /= shares.sum()
        return [(text, round(float(share), 4)) for (text, _), share in zip(ranked, shares, strict=True)]


#: One decoding pass at a time in the process, whichever recogniser: the front end's frequency
#: warp is global state of the C library (see _decode).
_DECODING = threading.Lock()


def _means_file(means: np.ndarray) -> str:
    """A temporary Sphinx-3 means file of an enrolled model's ``means`` (the caller removes it)."""
    import os
    import tempfile

    fd, path = tempfile.mkstemp(suffix=".means")
    os.close(fd)
    _s3_write_means(Path(path), means)
    return path


def _add_lm(decoder, arpa: str) -> None:
    import os
    import tempfile

    fd, path = tempfile.mkstemp(suffix=".arpa")
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(arpa)
        decoder.add_lm_file("tutor", path)
    finally:
        os.unlink(path)


_shared: Recogniser | None = None
_shared_lock = threading.Lock()


def recogniser() -> Recogniser:
    """The process's recogniser over the shipped grammars (built on first use: about 4 s on a busy machine)."""
    global _shared
    with _shared_lock:
        if _shared is None:
            _shared = Recogniser()
        return _shared


def transcribe(path: str | Path | bytes) -> list[tuple[str, float]]:
    """``[(transcript, confidence)]``, best first, of one 16 kHz mono WAV (a path or its bytes).

    What the chat's ``/say FILE.wav`` and the server's ``POST /v1/audio`` call; the
    list goes straight to ``robot.hear``.
    """
    return recogniser().transcribe(path)


# ----------------------------------------------------------------------------- test speech


def speak(text: str, voice: str = "en-us", wpm: int = 150, *, pad: float = 0.3, seed: int = 0) -> np.ndarray:
    """``text`` spoken by espeak-ng (Debian's ``espeak-ng``), as 16 kHz mono int16 samples.

    Padded with ``pad`` seconds of quiet at both ends and given a faint, seeded noise
    floor (exact digital silence confuses the decoder's endpointing and makes it
    worse, not better), so the same call always gives the same samples.
    """
    import shutil
    import subprocess

    exe = shutil.which("espeak-ng")
    if exe is None:
        raise AsrError("espeak-ng is not installed (apt-get install espeak-ng; .ci/run does)")
    raw = subprocess.run([exe, "-v", voice, "-s", str(wpm), "--stdout", text], capture_output=True,
                         check=True, timeout=30).stdout
    samples = read_wav(raw).astype(np.float64)
    quiet = np.zeros(int(pad * RATE))
    samples = np.concatenate([quiet, samples, quiet])
    samples += np.random.default_rng(seed).normal(0.0, 4.0, len(samples))
    return np.clip(samples, -32768, 32767).astype(np.int16)


def write_wav(path: str | Path, samples: np.ndarray, rate: int = RATE) -> Path:
    """Write 16-bit mono ``samples`` as a WAV file."""
    path = Path(path)
    with wave.open(str(path), "wb") as fh:
        fh.setnchannels(1)
        fh.setsampwidth(2)
        fh.setframerate(rate)
        fh.writeframes(np.asarray(samples, dtype="<i2").tobytes())
    return path


# ----------------------------------------------------------------------------- enrolment

#: The voices the shipped enrolment was fitted on: espeak-ng's, at the rates benchmarks/asr.py speaks.
ENROLMENT_VOICES = (("en-us", 150), ("en-gb", 150), ("en-us+f3", 140))
#: Decimals of the mean changes written to an enrolment file (MFCC means are of order 1-10).
ENROLMENT_DECIMALS = 3
_ENROLMENT_SHAPE = (42, 3, 128, 13)  # the en-us model's codebooks, feature streams, Gaussians, cepstra
#: Debian's packages holding the tools :func:`enrol` runs (none is needed to decode).
ENROLMENT_TOOLS = {"bw": "sphinxtrain", "map_adapt": "sphinxtrain", "sphinx_fe": "sphinxbase-utils",
                   "pocketsphinx_mdef_convert": "pocketsphinx"}


def default_enrolment() -> Path:
    """The shipped enrolment file, ``recogniser/espeak-enrolment.txt``."""
    from dialogue.config import PROJECT_ROOT

    return PROJECT_ROOT / "recogniser" / "espeak-enrolment.txt"


def _model_dir() -> Path:
    from pocketsphinx import get_model_path

    return Path(get_model_path()) / "en-us" / "en-us"


def _s3_read(path: Path) -> tuple[tuple[int, ...], np.ndarray]:
    """A Sphinx-3 Gaussian parameter file (``means``): its shape and float32 values."""
    import struct

    raw = path.read_bytes()
    end = raw.index(b"endhdr\n") + 7
    if struct.unpack("<i", raw[end:end + 4])[0] != 0x11223344:
        raise AsrError(f"{path}: not a little-endian Sphinx-3 parameter file")
    p = end + 4
    n_mgau, n_feat, n_density = struct.unpack("<III", raw[p:p + 12])
    p += 12
    veclen = struct.unpack(f"<{n_feat}I", raw[p:p + 4 * n_feat])
    p += 4 * n_feat
    total = struct.unpack("<I", raw[p:p + 4])[0]
    if len(set(veclen)) != 1 or total != n_mgau * n_feat * n_density * veclen[0]:
        raise AsrError(f"{path}: unexpected layout {n_mgau}x{n_feat}x{n_density}x{veclen}")
    data = np.frombuffer(raw[p + 4:p + 4 + 4 * total], "<f4")
    return (n_mgau, n_feat, n_density, veclen[0]), data.reshape(n_mgau, n_feat, n_density, veclen[0])


def _s3_head() -> bytes:
    # No chksum0 attribute: sphinxtrain expects a checksum whenever the attribute is there, even "no".
    head = b"s3\nversion 1.0\n"
    return head + b" " * ((4 - (len(head) + 7) % 4) % 4) + b"endhdr\n" + (0x11223344).to_bytes(4, "little")


def _s3_write_means(path: Path, values: np.ndarray) -> None:
    """``values`` (codebooks x streams x Gaussians x length) as a Sphinx-3 Gaussian file."""
    import struct

    n_mgau, n_feat, n_density, veclen = values.shape
    body = struct.pack("<III", n_mgau, n_feat, n_density) + struct.pack(f"<{n_feat}I", *[veclen] * n_feat)
    body += struct.pack("<I", values.size) + np.ascontiguousarray(values, "<f4").tobytes()
    path.write_bytes(_s3_head() + body)


def _write_mixw(path: Path, weights: np.ndarray) -> None:
    """Mixture weights (senones x streams x Gaussians) as a Sphinx-3 file."""
    import struct

    body = struct.pack("<IIII", *weights.shape, weights.size) + np.ascontiguousarray(weights, "<f4").tobytes()
    path.write_bytes(_s3_head() + body)


def _sha256(path: Path) -> str:
    import hashlib

    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


@dataclass(frozen=True)
class Enrolment:
    """An enrolment file: the acoustic model's means, adapted to the voices it was fitted on."""

    path: Path
    header: dict[str, str]
    means: np.ndarray  # the adapted means, shaped like the model's


def load_enrolment(path: str | Path) -> Enrolment:
    """Read and check an enrolment file (:func:`enrol` writes them); bad ones raise :class:`AsrError`.

    The file holds a header of ``key: value`` lines (``version``, ``model``: the sha256
    of the stock means it changes, ``shape``, ``utterances``, ``voices``, ``made_by``), then
    after ``data:`` one line per changed Gaussian: codebook, stream, Gaussian, and the
    change of each of its mean's components. An error names the file and line.
    """
    path = Path(path)
    if not path.exists():
        raise AsrError(f"{path}: no such enrolment file (python -m dialogue.asr enrol makes it)")
    header: dict[str, str] = {}
    lines = path.read_text(encoding="utf-8").splitlines()
    n = 0
    for n, line in enumerate(lines, 1):
        if not line.strip() or line.startswith("#"):
            continue
        if line.strip() == "data:":
            break
        key, sep, value = line.partition(":")
        if not sep or not key.strip():
            raise AsrError(f"{path}:{n}: expected 'key: value' or 'data:', got {line!r}")
        header[key.strip()] = value.strip()
    else:
        raise AsrError(f"{path}: no 'data:' line")
    missing = [k for k in ("version", "model", "shape", "utterances", "voices", "made_by") if k not in header]
    if missing:
        raise AsrError(f"{path}: header lacks {', '.join(missing)}")
    if header["version"] != "1":
        raise AsrError(f"{path}: version {header['version']!r}; this build reads version 1")
    shape = tuple(int(x) for x in header["shape"].split() if x.isdigit())
    if shape != _ENROLMENT_SHAPE:
        raise AsrError(f"{path}: shape {header['shape']!r}; the en-us model's means are "
                       f"{' '.join(map(str, _ENROLMENT_SHAPE))}")
    stock = _model_dir() / "means"
    if header["model"] != _sha256(stock):
        raise AsrError(f"{path}: made for another acoustic model (means sha256 {header['model'][:12]}..., "
                       f"installed {_sha256(stock)[:12]}...); run python -m dialogue.asr enrol again")
    _, means = _s3_read(stock)
    means = means.copy()
    seen: set[tuple[int, int, int]] = set()
    for m, line in enumerate(lines[n:], n + 1):
        if not line.strip():
            continue
        fields = line.split()
        try:
            if len(fields) != 3 + shape[3]:
                raise ValueError(f"expected 3 indices and {shape[3]} changes, got {len(fields)} fields")
            index = tuple(int(f) for f in fields[:3])
            change = np.array([float(f) for f in fields[3:]], dtype=np.float64)
            if not all(0 <= i < s for i, s in zip(index, shape[:3], strict=True)):
                raise ValueError(f"index {index} outside {shape[:3]}")
            if not np.isfinite(change).all():
                raise ValueError("a change is not a finite number")
            if index in seen:
                raise ValueError(f"Gaussian {index} given twice")
        except ValueError as exc:
            raise AsrError(f"{path}:{m}: {exc}") from None
        seen.add(index)
        means[index] += change.astype(np.float32)
    if not seen:
        raise AsrError(f"{path}: no Gaussian is changed")
    return Enrolment(path, header, means)


def cached_enrolment(path: str | Path) -> Enrolment:
    """:func:`load_enrolment`, read once per process while the file stays as it is."""
    path = Path(path)
    if not path.exists():
        raise AsrError(f"{path}: no such enrolment file (python -m dialogue.asr enrol makes it)")
    stat = path.stat()
    return _enrolment(path.resolve(), (stat.st_mtime_ns, stat.st_size))


@functools.lru_cache(maxsize=4)
def _enrolment(path: Path, stamp: tuple[int, int]) -> Enrolment:
    return load_enrolment(path)


def _tool(name: str) -> str:
    import os
    import shutil

    found = shutil.which(name, path=os.pathsep.join([os.environ.get("PATH", ""), "/usr/lib/sphinxtrain"]))
    if found is None:
        raise AsrError(f"{name} is not installed (Debian's {ENROLMENT_TOOLS[name]} package); "
                       "enrolment needs it, decoding does not")
    return found


def _mixture_weights(sendump: Path) -> np.ndarray:
    """The model's mixture weights (senones x streams x Gaussians) from its 8-bit ``sendump``.

    pocketsphinx ships only the quantised weights; sphinxtrain's ``bw`` reads float ones. A
    byte b is the weight 1.0001 ** -(b << 10) (pocketsphinx's ptm_mgau), renormalised.
    """
    import struct

    with open(sendump, "rb") as fh:
        def text() -> bytes | None:
            size = struct.unpack("<I", fh.read(4))[0]
            return fh.read(size) if size else None

        text()
        while text() is not None:
            pass
        n_density, n_senone = struct.unpack("<II", fh.read(8))
        weights = np.empty((n_senone, 3, n_density))
        for stream in range(3):
            for k in range(n_density):
                codes = np.frombuffer(fh.read(n_senone), "B").astype(np.float64)
                weights[:, stream, k] = np.power(1.0001, -codes * 1024)
    return weights / weights.sum(axis=2, keepdims=True)


def enrol(utterances: str | Path | None = None, voices: Sequence[tuple[str, int]] = ENROLMENT_VOICES,
          out: str | Path | None = None, grammars: str | Path | None = None) -> Path:
    """Fit the acoustic model to the voices that speak ``utterances``: MAP adaptation of its means.

    Each utterance of the YAML file (``benchmarks/asr_dev_utterances.yml`` by default: the
    recogniser's DEV set, never its test set) is spoken by every voice (:func:`speak`); Debian's
    sphinxtrain aligns the audio to the text (``bw``, Baum-Welch counts under the stock model) and
    moves the means of the Gaussians it saw towards what it heard (``map_adapt``, maximum a
    posteriori, each Gaussian as far as its data outweigh the model). The changes are written to
    ``out`` (:func:`load_enrolment`), deterministic for the same inputs. This is speaker
    enrolment: the recogniser learns the voices, not the sentences.
    """
    import subprocess
    import tempfile

    import yaml

    from dialogue.config import PROJECT_ROOT

    utterances = Path(utterances or PROJECT_ROOT / "benchmarks" / "asr_dev_utterances.yml")
    out = Path(out or default_enrolment())
    tools = {name: _tool(name) for name in ENROLMENT_TOOLS}
    texts = [u["text"] for u in yaml.safe_load(utterances.read_text())["utterances"]]
    model = _model_dir()
    lexicon = pronunciations(grammars)
    known = _sayable(grammars)
    with tempfile.TemporaryDirectory(prefix="enrol-") as tmp:
        work = Path(tmp)
        (work / "wav").mkdir()
        ids, transcripts = [], []
        for voice, wpm in voices:
            for i, text in enumerate(texts):
                words = spoken_words(text)
                unknown = [w for w in words if w not in known]
                if unknown:
                    raise AsrError(f"{utterances}: {text!r}: no pronunciation for {', '.join(unknown)}")
                name = f"{re.sub(r'[^a-z0-9]+', '_', voice)}_{i:03d}"
                write_wav(work / "wav" / f"{name}.wav", speak(text, voice, wpm))
                ids.append(f"wav/{name}")
                transcripts.append(f"<s> {' '.join(words)} </s> ({name})")
        (work / "fileids").write_text("\n".join(ids) + "\n")
        (work / "transcription").write_text("\n".join(transcripts) + "\n")
        dictionary = _model_dictionary().read_text(encoding="utf-8", errors="replace")
        (work / "dict").write_text(dictionary + "".join(f"{w} {p}\n" for w, p in lexicon.items()))
        shape, stock = _s3_read(model / "means")
        _write_mixw(work / "mixture_weights", _mixture_weights(model / "sendump"))

        def run(*cmd: str) -> None:
            done = subprocess.run(cmd, cwd=work, capture_output=True, text=True)
            if done.returncode != 0:
                tail = "\n".join((done.stdout + done.stderr).splitlines()[-5:])
                raise AsrError(f"{Path(cmd[0]).name} failed (exit {done.returncode}):\n{tail}")

        run(tools["pocketsphinx_mdef_convert"], "-text", str(model / "mdef"), "mdef.txt")
        run(tools["sphinx_fe"], "-argfile", str(model / "feat.params"), "-samprate", str(RATE), "-c", "fileids",
            "-di", ".", "-do", ".", "-ei", "wav", "-eo", "mfc", "-mswav", "yes")
        (work / "acc").mkdir()
        common = ["-moddeffn", "mdef.txt", "-ts2cbfn", ".ptm.", "-meanfn", str(model / "means"),
                  "-varfn", str(model / "variances"), "-mixwfn", "mixture_weights",
                  "-tmatfn", str(model / "transition_matrices")]
        run(tools["bw"], *common, "-feat", "1s_c_d_dd", "-svspec", "0-12/13-25/26-38", "-cmn", "current",
            "-agc", "none", "-dictfn", "dict", "-fdictfn", str(model / "noisedict"), "-ctlfn", "fileids",
            "-lsnfn", "transcription", "-accumdir", "acc", "-timing", "no")
        run(tools["map_adapt"], *common, "-accumdir", "acc", "-mapmeanfn", "means.map",
            "-mapvarfn", "variances.map", "-mapmixwfn", "mixw.map", "-maptmatfn", "tmat.map")
        _, adapted = _s3_read(work / "means.map")
    change = np.round(adapted.astype(np.float64) - stock, ENROLMENT_DECIMALS)
    rows = [f"{c} {s} {g} " + " ".join(f"{x:.{ENROLMENT_DECIMALS}f}".replace("-0.000", "0.000") for x in change[c, s, g])
            for c, s, g in np.ndindex(*shape[:3]) if np.any(change[c, s, g] != 0)]
    source = str(utterances.relative_to(PROJECT_ROOT)) if utterances.is_relative_to(PROJECT_ROOT) else str(utterances)
    made_by = " ".join(["python -m dialogue.asr enrol", source] + [f"--voice {v}:{w}" for v, w in voices])
    head = ["# The recogniser's enrolment: the en-us acoustic model's means, adapted (MAP) to the voices below",
            "# speaking the utterances below. Written by dialogue.asr.enrol; read by dialogue.asr.load_enrolment.",
            "# Data lines: codebook stream Gaussian, then the change of each component of that Gaussian's mean.",
            "version: 1",
            f"model: {_sha256(model / 'means')}",
            f"shape: {' '.join(map(str, shape))}",
            f"utterances: {source} ({len(texts)}, sha256 {_sha256(utterances)})",
            f"voices: {', '.join(f'{v} {w} wpm' for v, w in voices)}",
            f"made_by: {made_by}",
            "data:"]
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(head + rows) + "\n", encoding="utf-8")
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m dialogue.asr enrol [UTTERANCES] [--voice VOICE:WPM]... [--out FILE]``."""
    import argparse

    parser = argparse.ArgumentParser(prog="python -m dialogue.asr", description="The offline recogniser's tools.")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("enrol", help="fit the acoustic model to voices (MAP adaptation; needs Debian's sphinxtrain, "
                                     "sphinxbase-utils, pocketsphinx and espeak-ng)")
    p.add_argument("utterances", nargs="?", help="YAML file of utterances (default: benchmarks/asr_dev_utterances.yml)")
    p.add_argument("--voice", action="append", metavar="VOICE:WPM",
                   help="an espeak-ng voice and its rate (repeatable; default: "
                        + ", ".join(f"{v}:{w}" for v, w in ENROLMENT_VOICES) + ")")
    p.add_argument("--out", help="the enrolment file to write (default: recogniser/espeak-enrolment.txt)")
    args = parser.parse_args(argv)
    voices = ENROLMENT_VOICES
    if args.voice:
        try:
            voices = tuple((v, int(w)) for v, w in (item.rsplit(":", 1) for item in args.voice))
        except ValueError:
            parser.error(f"--voice takes VOICE:WPM, e.g. en-us:150 (got {args.voice})")
    try:
        out = enrol(args.utterances, voices, args.out)
    except AsrError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {out} ({load_enrolment(out).header['utterances']})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
