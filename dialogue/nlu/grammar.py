"""The grammar files (``grammars/``): schemas, loading and every check of their content.

Three files make a grammar (``grammars/README.md`` documents them):

* ``vocabulary.yml``: the attributes, their values and the words for them;
* ``language.yml``: cleaning (contractions, fillers, determiners), fuzzy matching,
  and how acts of one turn combine;
* ``intents.yml``: pattern lines and the acts they yield.

:func:`read_grammar` never stops at the first problem: it returns every problem
with its file and line, so ``python -m dialogue validate`` can list them all.
:func:`load_grammar` raises :class:`robotio.YamlError` instead.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

from pydantic import Field, ValidationError, field_validator

from dialogue.acts import ACT_SLOT_RULES, ACT_TYPES
from dialogue.nlu.yamltext import load_language_yaml
from robotio.yamlfile import StrictModel, YamlError, line_of, validation_error_lines

__all__ = [
    "GRAMMAR_FILES",
    "GRAMMAR_VERSION",
    "ActSpec",
    "Attribute",
    "Grammar",
    "Intent",
    "Language",
    "Problem",
    "load_grammar",
    "read_grammar",
]

GRAMMAR_VERSION = 1
GRAMMAR_FILES = ("vocabulary.yml", "language.yml", "intents.yml")

#: One problem in a data file: (file, line or None, message).
Problem = tuple[str, "int | None", str]

_WORD_RE = re.compile(r"[a-z0-9]+(?:['-][a-z0-9]+)*\Z")


def words_of(text: str) -> str:
    """A phrase with its whitespace normalised: the key under which forms are looked up."""
    return " ".join(text.lower().split())


# ----------------------------------------------------------------------------- schemas


class _ValueForms(StrictModel):
    forms: list[str] = Field(min_length=1)
    say: str | None = Field(None, description="the spoken phrase with its article, when a/an is wrong")


class _AttributeEntry(StrictModel):
    names: list[str] = Field(default_factory=list, description="words for the attribute itself")
    noun: bool = Field(False, description="values are nouns (take an article)")
    open: bool = Field(False, description="words outside the vocabulary are still values (labels)")
    values: dict[str, list[str] | _ValueForms]

    @field_validator("values")
    @classmethod
    def _has_values(cls, value: dict) -> dict:
        if not value:
            raise ValueError("an attribute needs at least one value")
        return value


class _VocabularyFile(StrictModel):
    version: int
    default_attribute: str
    attributes: dict[str, _AttributeEntry]


class _FuzzyEntry(StrictModel):
    min_length: int = Field(5, ge=1)
    max_edits: int = Field(1, ge=0)
    long_length: int = Field(8, ge=1)
    max_edits_long: int = Field(2, ge=0)
    sounds_like: dict[str, str] = Field(default_factory=dict, description="spellings that sound alike, rewritten "
                                        "in both the word and the forms before a second comparison ('ight': 'ite')")
    never: list[str] = Field(default_factory=list)


class _LabelsEntry(StrictModel):
    word: str = Field("[a-z]{2,}", description="regular expression every word of a new label must match")
    never: list[str] = Field(default_factory=list, description="words that are never (part of) a new label")


class _CombineEntry(StrictModel):
    first: str
    then: str
    into: str
    after: list[str] | None = Field(None, description="only when the other speaker's last turn had one of these acts")
    echo: bool = Field(False, description="only when the second act's values are ones the other speaker just said")


class _LanguageFile(StrictModel):
    version: int
    contractions: dict[str, str] = Field(default_factory=dict)
    fillers: list[str] = Field(default_factory=list)
    determiners: list[str] = Field(default_factory=list)
    empty_words: list[str] = Field(default_factory=list)
    stop_words: list[str] = Field(default_factory=list)
    fuzzy: _FuzzyEntry = _FuzzyEntry()
    labels_after: list[str] = Field(default_factory=list)
    new_labels: _LabelsEntry = _LabelsEntry()
    guess_acts: list[str] = Field(default_factory=list, description="the other speaker's acts whose values are a "
                                  "guess that feedback ('the colour is right') refers to")
    combine: list[_CombineEntry] = Field(default_factory=list)
    max_value_words: int = Field(5, ge=1, le=12, description="longest value phrase, in words")
    max_label_words: int = Field(3, ge=1, description="longest unknown label, in words")


class _IntentEntry(StrictModel):
    acts: str
    patterns: list[str] = Field(min_length=1)
    whole: bool = False
    alone: bool = Field(False, description="the pattern must be the whole utterance (one sentence, all of it)")
    start: bool = False
    after: list[str] | None = Field(None, description="only after the other speaker used one of these acts")
    labels: Literal["always", "known", "after_question"] = "always"
    family: str | None = Field(None, description="a name grouping intents, reported by validate")


class _IntentsFile(StrictModel):
    version: int
    intents: list[_IntentEntry]


# ----------------------------------------------------------------------------- the loaded grammar


@dataclass(frozen=True)
class Attribute:
    """An attribute (slot name) and its vocabulary."""

    name: str
    names: tuple[str, ...]
    noun: bool
    open: bool
    values: dict[str, tuple[str, ...]]  # value -> forms (first = how it is said)
    say: dict[str, str]  # value -> spoken phrase with article, where given


@dataclass(frozen=True)
class Language:
    contractions: dict[str, str]
    fillers: tuple[str, ...]
    determiners: tuple[str, ...]
    empty_words: frozenset[str]
    stop_words: frozenset[str]
    fuzzy: _FuzzyEntry
    labels_after: frozenset[str]
    label_word: re.Pattern[str]
    never_labels: frozenset[str]
    guess_acts: frozenset[str]
    combine: tuple[tuple[str, str, str, frozenset[str] | None, bool], ...]  # first, then, into, after, echo
    max_value_words: int
    max_label_words: int


@dataclass(frozen=True)
class ActSpec:
    """One act an intent yields: a name plus either fixed slots or a slot reference."""

    name: str
    values_from: str | None = None  # pattern slot whose value phrase fills the act ({value})
    # ask/dont_know: the pattern slot naming the attribute ({attr}), or a value slot whose
    # value's attribute is meant ("is it red or green?": ask(attr={value}));
    # ack/reject: {attr}, the attribute whose value the other speaker guessed
    # ("the colour is right": ack(attr={attr}) is ack(color=<the guessed colour>)).
    attr_from: str | None = None


@dataclass(frozen=True)
class Intent:
    acts: tuple[ActSpec, ...]
    patterns: tuple[tuple[str, int], ...]  # (pattern text, line)
    whole: bool
    start: bool
    after: frozenset[str] | None
    labels: str
    line: int
    family: str | None = None
    alone: bool = False


@dataclass
class Grammar:
    folder: Path
    default_attribute: str
    attributes: dict[str, Attribute]
    language: Language
    intents: list[Intent]
    lines: dict[tuple[str, str], int] = field(default_factory=dict)  # (attribute, value) -> line


# ----------------------------------------------------------------------------- reading


_ACT_SPEC_RE = re.compile(r"\s*([a-z_]+)\s*\(\s*(?:\{(\w+)\}|attr\s*=\s*\{(\w+)\})?\s*\)\s*\Z")


def _parse_act_specs(text: str) -> tuple[ActSpec, ...]:
    """``"reject(); inform({value})"`` -> specs; raises ValueError naming what is wrong."""
    specs = []
    for part in text.split(";"):
        match = _ACT_SPEC_RE.match(part)
        if not match:
            raise ValueError(
                f"cannot read act {part.strip()!r}: write name(), name({{slot}}) or name(attr={{attr}})"
            )
        name, values_from, attr_from = match.groups()
        if name not in ACT_TYPES:
            raise ValueError(f"unknown dialogue act {name!r}; known acts: {', '.join(sorted(ACT_TYPES))}")
        rule = ACT_SLOT_RULES[name]
        if values_from and rule not in ("values", "values+"):
            raise ValueError(f"{name} takes no attribute=value slots")
        if attr_from and rule == "values" and attr_from != "attr":
            raise ValueError(f"{name}(attr={{...}}) takes the guessed value of an attribute: write {name}(attr={{attr}})")
        if attr_from and rule not in ("attr", "values"):
            raise ValueError(f"{name} takes no attr= slot")
        if rule == "values+" and not values_from:
            raise ValueError(f"{name} needs a value slot, e.g. {name}({{value}})")
        specs.append(ActSpec(name, values_from, attr_from))
    return tuple(specs)


def _validate(model, data, node, path: str, problems: list[Problem]):
    try:
        document = model.model_validate(data if data is not None else {})
    except ValidationError as exc:
        problems.extend((path, line, msg) for line, msg in validation_error_lines(exc, node))
        return None
    if document.version != GRAMMAR_VERSION:
        problems.append((path, line_of(node, ["version"]), f"version: unsupported grammar version "
                         f"{document.version} (this code reads version {GRAMMAR_VERSION})"))
        return None
    return document


def _read(folder: Path, name: str, model, problems: list[Problem]):
    path = folder / name
    try:
        data, node = load_language_yaml(path)
    except YamlError as exc:
        problems.extend((exc.path, line, msg) for line, msg in exc.problems)
        return None, None, str(path)
    return _validate(model, data, node, str(path), problems), node, str(path)


def _check_words(phrase: str, where: str, path: str, line: int | None, problems: list[Problem]) -> bool:
    ok = True
    for word in phrase.split():
        if not _WORD_RE.match(word):
            problems.append((path, line, f"{where}: {word!r} is not a lower-case word"))
            ok = False
    return ok


def read_grammar(folder: str | Path) -> tuple[Grammar | None, list[Problem]]:
    """Read and check a grammar folder: ``(grammar or None, problems)``."""
    folder = Path(folder)
    problems: list[Problem] = []
    if not folder.is_dir():
        return None, [(str(folder), None, "grammar folder not found")]
    vocab, vnode, vpath = _read(folder, "vocabulary.yml", _VocabularyFile, problems)
    lang, lnode, lpath = _read(folder, "language.yml", _LanguageFile, problems)
    intents_file, inode, ipath = _read(folder, "intents.yml", _IntentsFile, problems)
    if vocab is None or lang is None or intents_file is None:
        return None, problems

    language = _language_from(lang, lnode, lpath, problems)
    attributes, lines = _attributes_from(vocab, vnode, vpath, language, problems)
    if vocab.default_attribute not in attributes:
        problems.append((vpath, line_of(vnode, ["default_attribute"]),
                         f"default_attribute: {vocab.default_attribute!r} is not an attribute"))
    intents = _intents_from(intents_file, inode, ipath, problems)
    grammar = Grammar(folder, vocab.default_attribute, attributes, language, intents, lines)
    return grammar, problems


def _language_from(lang: _LanguageFile, node, path: str, problems: list[Problem]) -> Language:
    contractions = {}
    for key, value in lang.contractions.items():
        line = line_of(node, ["contractions", key])
        if len(key.split()) != 1:
            problems.append((path, line, f"contractions: {key!r} must be one token"))
            continue
        contractions[key.lower()] = words_of(value)
    for act in lang.labels_after:
        if act not in ACT_TYPES:
            problems.append((path, line_of(node, ["labels_after"]), f"labels_after: unknown dialogue act {act!r}"))
    for act in lang.guess_acts:
        if act not in ACT_TYPES:
            problems.append((path, line_of(node, ["guess_acts"]), f"guess_acts: unknown dialogue act {act!r}"))
    try:
        label_word = re.compile(lang.new_labels.word)
    except re.error as exc:
        problems.append((path, line_of(node, ["new_labels", "word"]), f"new_labels.word: not a regular expression: {exc}"))
        label_word = re.compile("[a-z]{2,}")
    for index, rule in enumerate(lang.combine):
        for act in (rule.first, rule.then, rule.into, *(rule.after or ())):
            if act not in ACT_TYPES:
                problems.append((path, line_of(node, ["combine", index]), f"combine: unknown dialogue act {act!r}"))
    fillers = tuple(sorted({words_of(f) for f in lang.fillers}, key=lambda f: (-len(f.split()), f)))
    determiners = tuple(sorted({words_of(d) for d in lang.determiners}, key=lambda d: (-len(d.split()), d)))
    return Language(
        contractions=contractions,
        fillers=fillers,
        determiners=determiners,
        empty_words=frozenset(words_of(w) for w in lang.empty_words),
        stop_words=frozenset(words_of(w) for w in lang.stop_words),
        fuzzy=lang.fuzzy,
        labels_after=frozenset(lang.labels_after),
        label_word=label_word,
        never_labels=frozenset(words_of(w) for w in lang.new_labels.never),
        guess_acts=frozenset(lang.guess_acts),
        combine=tuple((r.first, r.then, r.into, frozenset(r.after) if r.after is not None else None, r.echo)
                      for r in lang.combine),
        max_value_words=lang.max_value_words,
        max_label_words=lang.max_label_words,
    )


def _attributes_from(vocab: _VocabularyFile, node, path: str, language: Language,
                     problems: list[Problem]) -> tuple[dict[str, Attribute], dict]:
    attributes: dict[str, Attribute] = {}
    lines: dict[tuple[str, str], int] = {}
    single_fillers = {f for f in language.fillers if " " not in f}
    for attr_name, entry in vocab.attributes.items():
        where = ["attributes", attr_name]
        if not re.match(r"[a-z][a-z0-9_]*\Z", attr_name) or attr_name == "attr":
            problems.append((path, line_of(node, where), f"attribute name {attr_name!r}: lower-case letters, "
                             "digits and '_' (and not 'attr')"))
            continue
        values: dict[str, tuple[str, ...]] = {}
        say: dict[str, str] = {}
        claimed: dict[str, str] = {}
        for value, forms_entry in entry.values.items():
            vline = line_of(node, [*where, "values", value])
            lines[(attr_name, value)] = vline or 0
            if not re.match(r"[a-z0-9][a-z0-9_'-]*\Z", value):
                problems.append((path, vline, f"{attr_name}.{value}: a value is lower-case, with '_' for spaces"))
                continue
            raw_forms = forms_entry.forms if isinstance(forms_entry, _ValueForms) else forms_entry
            if isinstance(forms_entry, _ValueForms) and forms_entry.say:
                say[value] = words_of(forms_entry.say)
            forms = []
            for raw in raw_forms:
                form = words_of(raw)
                if not form or not _check_words(form, f"{attr_name}.{value}", path, vline, problems):
                    continue
                tokens = form.split()
                bad = [t for t in tokens if t in language.stop_words or t in single_fillers
                       or t in language.contractions]
                if bad:
                    problems.append((path, vline, f"{attr_name}.{value}: form {form!r} can never match: "
                                     f"{bad[0]!r} is a stop word, filler or contraction"))
                    continue
                if any(form == d or form.startswith(d + " ") for d in language.determiners):
                    problems.append((path, vline, f"{attr_name}.{value}: form {form!r} starts with a "
                                     "determiner, which is stripped before lookup"))
                    continue
                owner = claimed.get(form)
                if owner is not None and owner != value:
                    problems.append((path, vline, f"{attr_name}: form {form!r} is claimed by two values, "
                                     f"{owner!r} and {value!r}"))
                    continue
                claimed[form] = value
                if form not in forms:
                    forms.append(form)
            if forms:
                values[value] = tuple(forms)
        names = tuple(words_of(n) for n in entry.names)
        attributes[attr_name] = Attribute(attr_name, names, entry.noun, entry.open, values, say)
    return attributes, lines


_SLOT_NAME_RE = re.compile(r"\{(\w*)\}")


def _intents_from(document: _IntentsFile, node, path: str, problems: list[Problem]) -> list[Intent]:
    intents = []
    for index, entry in enumerate(document.intents):
        where = ["intents", index]
        line = line_of(node, where) or 0
        try:
            specs = _parse_act_specs(entry.acts)
        except ValueError as exc:
            problems.append((path, line_of(node, [*where, "acts"]), f"intents.{index}.acts: {exc}"))
            continue
        patterns = []
        for p_index, pattern in enumerate(entry.patterns):
            pline = line_of(node, [*where, "patterns", p_index]) or line
            patterns.append((pattern, pline))
        for act in entry.after or ():
            if act not in ACT_TYPES:
                problems.append((path, line_of(node, [*where, "after"]), f"intents.{index}.after: unknown "
                                 f"dialogue act {act!r}"))
        after = frozenset(entry.after) if entry.after is not None else None
        intents.append(Intent(specs, tuple(patterns), entry.whole or entry.alone, entry.start, after, entry.labels,
                              line, entry.family, entry.alone))
    return intents


def load_grammar(folder: str | Path) -> Grammar:
    """Read a grammar folder; raise :class:`YamlError` (file:line per problem) if it has problems."""
    grammar, problems = read_grammar(folder)
    if problems or grammar is None:
        raise _as_yaml_error(folder, problems)
    return grammar


def _as_yaml_error(folder: str | Path, problems: list[Problem]) -> YamlError:
    """Several files' problems as one error whose lines each name their own file."""
    first = problems[0][0] if problems else str(folder)
    error = YamlError(first, [(line, msg) for _, line, msg in problems])
    error.args = ("\n".join(f"{p}:{line}: {msg}" if line else f"{p}: {msg}" for p, line, msg in problems),)
    return error


def attribute_order(attributes: Mapping[str, Attribute]) -> dict[str, int]:
    """Attribute name -> position in the vocabulary file (canonical slot order)."""
    return {name: i for i, name in enumerate(attributes)}
