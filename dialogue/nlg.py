"""Template NLG, statistical: acts -> words, choosing among templates by corpus frequency.

The paper's NLG "chooses a suitable learner utterance for a specific dialogue act,
according to the statistical distribution of utterance templates from synthetic
dialogue examples" (section 3.1). Here each act signature (``polar(obj)``,
``reject(); inform(obj)``; see :func:`dialogue.corpus.act_signature`) has a list
of templates in ``templates/<speaker>.yml``; every corpus turn of that speaker
and signature is credited to the most specific template it matches, and a
template is drawn with probability proportional to its count (plus the file's
``smoothing``). The simulated tutor speaks through the same code with
``speaker="tutor"``.

Placeholders: ``{obj}`` is the value's readable form (``coffee_mug`` ->
"coffee mug", the first form in the vocabulary); ``{obj:a}`` adds the right
article ("an apple", "a stapler", or the vocabulary's ``say``: "a pair of
scissors").

>>> nlg = load_nlg()
>>> nlg.with_article("obj", "apple"), nlg.with_article("obj", "scissors"), nlg.readable("obj", "coffee_mug")
('an apple', 'a pair of scissors', 'coffee mug')
>>> from dialogue.acts import parse_acts
>>> acts = parse_acts("polar(obj=apple)")
>>> text = nlg.realise(acts, np.random.default_rng(0))
>>> load_nlu().parse(text) == acts
True
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import Field, ValidationError

from dialogue.acts import ACT_SLOT_RULES, ACT_TYPES, Act
from dialogue.corpus import Corpus, act_signature, load_corpus
from dialogue.nlu import NLU, load_nlu
from dialogue.nlu.grammar import Problem
from dialogue.nlu.yamltext import load_language_yaml
from robotio.yamlfile import StrictModel, YamlError, line_of, validation_error_lines

__all__ = [
    "NLG",
    "NlgError",
    "Template",
    "check_templates",
    "load_nlg",
    "required_signatures",
    "sample_acts",
    "typical_context",
]

TEMPLATES_VERSION = 1
SPEAKER_CODES = {"learner": "L", "tutor": "T"}

_PLACEHOLDER = re.compile(r"\{([^{}:]*)(?::([^{}]*))?\}")
_SIGNATURE_PART = re.compile(r"\s*([a-z_]+)\s*\(\s*([^()]*)\)\s*\Z")
_NORMALISE = re.compile(r"[^\w' -]+")


class NlgError(ValueError):
    """Acts the NLG cannot say (no template), or a template file that is broken."""


class _InContext(StrictModel):
    """A template said only right after the other speaker used one of the ``after`` acts."""

    say: str
    after: list[str] = Field(min_length=1, description="act names of the other speaker's previous turn")


class _TemplatesFile(StrictModel):
    version: int
    speaker: Literal["learner", "tutor"]
    smoothing: float = Field(0.0, ge=0, description="added to every template's corpus count")
    templates: dict[str, list[str | _InContext]]


@dataclass
class Template:
    """One template of a signature, with its corpus count."""

    text: str
    line: int
    count: int = 0
    after: tuple[str, ...] = ()  # said only after the other speaker used one of these acts

    def fits(self, previous: frozenset[str]) -> bool:
        """Whether the template may follow a turn of the other speaker with these act names."""
        return not self.after or not previous.isdisjoint(self.after)

    @property
    def slots(self) -> list[tuple[str, str | None]]:
        return [(m.group(1), m.group(2)) for m in _PLACEHOLDER.finditer(self.text)]


def _normalise(text: str) -> str:
    return " ".join(_NORMALISE.sub(" ", text.lower()).split())


def signature_slots(signature: str) -> list[tuple[str, tuple[str, ...]]]:
    """``"reject(); inform(obj)"`` -> ``[("reject", ()), ("inform", ("obj",))]``; ValueError if malformed."""
    parts = []
    for part in signature.split(";"):
        match = _SIGNATURE_PART.match(part)
        if not match:
            raise ValueError(f"cannot read act signature {part.strip()!r}: write name() or name(attribute, ...)")
        name, inner = match.groups()
        if name not in ACT_TYPES:
            raise ValueError(f"unknown dialogue act {name!r}; known acts: {', '.join(sorted(ACT_TYPES))}")
        slots = tuple(s.strip() for s in inner.split(",") if s.strip())
        parts.append((name, slots))
    return parts


def required_signatures(attributes: Sequence[str], default_attribute: str, speaker: str) -> list[str]:
    """The signatures a speaker's templates must cover so every act its policy may choose can be said."""
    others = [a for a in attributes if a != default_attribute]
    if speaker == "learner":
        sigs = ["ask()", "dont_know()", "ack()", "listen()", "greet()", "bye()", "repeat()"]
        sigs += [f"ask(attr={a})" for a in others] + [f"dont_know(attr={a})" for a in others]
        for verb in ("polar", "ack", "inform"):
            sigs += [f"{verb}({a})" for a in attributes]
        return sigs
    sigs = ["ask()", "ack()", "reject()", "greet()", "bye()", "repeat()", "dont_know()"]
    sigs += [f"ask(attr={a})" for a in others]
    for verb in ("inform", "polar", "reject", "ack"):
        sigs += [f"{verb}({a})" for a in attributes]
    sigs += [f"reject(); inform({a})" for a in attributes]
    return sigs


class NLG:
    """Templates of one speaker with their corpus counts. Build it with :func:`load_nlg`."""

    def __init__(self, speaker: str, templates: dict[str, list[Template]], nlu: NLU, smoothing: float = 0.0,
                 source: str = ""):
        self.speaker = speaker
        self.templates = templates
        self.smoothing = smoothing
        self.source = source
        self._nlu = nlu
        self.unmatched: list[tuple[str, str]] = []  # (signature, corpus text) credited to no template
        self._regexes = {sig: [self._template_regex(t.text) for t in ts] for sig, ts in templates.items()}
        self._drawn: dict[tuple[str, frozenset[str]], tuple[int, np.ndarray]] = {}  # :meth:`_choices`

    # ------------------------------------------------------------------ statistics

    def count_corpus(self, corpus: Corpus) -> None:
        """Credit each corpus turn of this speaker to the most specific template it matches."""
        for ts in self.templates.values():
            for t in ts:
                t.count = 0
        self.unmatched = []
        self._drawn.clear()  # the draw probabilities follow the counts
        code = SPEAKER_CODES[self.speaker]
        for dialogue in corpus.dialogues:
            previous: frozenset[str] = frozenset()
            for turn in dialogue.turns:
                if turn.speaker == code:
                    self._credit(turn, previous)
                else:
                    previous = frozenset(a.name for a in turn.acts)

    def _credit(self, turn, previous: frozenset[str]) -> None:
        sig = act_signature(turn.acts)
        templates = self.templates.get(sig)
        if not templates:
            self.unmatched.append((sig, turn.text))
            return
        text = _normalise(turn.text)
        best = None
        for index, regex in enumerate(self._regexes[sig]):
            if templates[index].fits(previous) and regex.fullmatch(text):
                literal = len(_PLACEHOLDER.sub("", templates[index].text))
                if best is None or literal > best[0]:
                    best = (literal, index)
        if best is None:
            self.unmatched.append((sig, turn.text))
        else:
            templates[best[1]].count += 1

    def probabilities(self, signature: str) -> np.ndarray:
        """The selection probability of each template of ``signature``."""
        counts = np.array([t.count for t in self.templates[signature]], dtype=float) + self.smoothing
        total = counts.sum()
        if total <= 0:
            return np.full(len(counts), 1.0 / len(counts))
        return counts / total

    # ------------------------------------------------------------------ realisation

    def can_realise(self, acts: Sequence[Act]) -> bool:
        try:
            self._plan(tuple(acts))
        except NlgError:
            return False
        return True

    def realise(self, acts: Sequence[Act], rng: np.random.Generator | None = None,
                after: Sequence[Act] = ()) -> str:
        """Words for ``acts``; with ``rng`` a template is drawn by corpus frequency, else the most frequent.

        ``after`` is the other speaker's previous turn: templates bound to a context
        ("then what is it?" after a reject) are said only there.
        """
        previous = frozenset(a.name for a in after)
        pieces = []
        for signature, part in self._plan(tuple(acts)):
            likeliest, cdf = self._choices(signature, previous)
            # rng.choice(len, p=p) draws exactly this (numpy: the cdf of p, one uniform, searchsorted)
            index = likeliest if rng is None else int(cdf.searchsorted(rng.random(), side="right"))
            pieces.append(self.fill(self.templates[signature][index].text, part))
        return " ".join(p for p in pieces if p)

    def _choices(self, signature: str, previous: frozenset[str]) -> tuple[int, np.ndarray]:
        """The most frequent template of ``signature`` that fits after ``previous``, and the
        cumulative draw probabilities of them all (remembered: the robot says them every turn)."""
        key = (signature, previous)
        known = self._drawn.get(key)
        if known is None:
            templates = self.templates[signature]
            fits = np.array([t.fits(previous) for t in templates])
            if not fits.any():  # every template is bound to other contexts: say one anyway
                fits[:] = True
            counts = [t.count if ok else -1 for t, ok in zip(templates, fits, strict=True)]
            p = self.probabilities(signature) * fits
            p = p / p.sum() if p.sum() > 0 else fits / fits.sum()
            cdf = p.cumsum()
            cdf /= cdf[-1]
            known = self._drawn[key] = (counts.index(max(counts)), cdf)
        return known

    def _plan(self, acts: tuple[Act, ...]) -> list[tuple[str, tuple[Act, ...]]]:
        """Split acts into pieces that have templates: the whole turn, else act by act, else slot by slot."""
        canonical = tuple(self.canonical(a) for a in acts)
        signature = act_signature(canonical)
        if signature in self.templates or not canonical:
            if not canonical:
                raise NlgError("no acts to say")
            return [(signature, canonical)]
        plan = []
        for act in canonical:
            sig = act_signature((act,))
            if sig in self.templates:
                plan.append((sig, (act,)))
            elif len(act.slots) > 1 and ACT_SLOT_RULES[act.name] != "attr":
                for slot in act.slots:
                    single = Act(act.name, (slot,))
                    single_sig = act_signature((single,))
                    if single_sig not in self.templates:
                        raise NlgError(f"no {self.speaker} template for {single_sig} (in {self.source})")
                    plan.append((single_sig, (single,)))
            else:
                raise NlgError(f"no {self.speaker} template for {sig} (in {self.source})")
        return plan

    def canonical(self, act: Act) -> Act:
        """``ask(attr=obj)`` is ``ask()``, as the NLU reads it."""
        if ACT_SLOT_RULES[act.name] == "attr" and act.slots and act.slots[0][1] == self._nlu.default_attribute:
            return Act(act.name)
        return act

    def readable(self, attribute: str, value: str) -> str:
        """How a value is said: the vocabulary's first form, else the id with spaces."""
        forms = self._nlu.forms(attribute, value) if attribute in self._nlu.attributes else ()
        return forms[0] if forms else value.replace("_", " ")

    def with_article(self, attribute: str, value: str) -> str:
        grammar_attr = self._nlu.grammar.attributes.get(attribute)
        if grammar_attr is not None and value in grammar_attr.say:
            return grammar_attr.say[value]
        word = self.readable(attribute, value)
        return ("an " if word[:1] in "aeiou" else "a ") + word

    def fill(self, text: str, acts: tuple[Act, ...]) -> str:
        # Placeholders take the acts' values in order: in "no, it is not {obj}, it is {obj:a}"
        # for reject(obj=shampoo); inform(obj=stapler) the first {obj} is shampoo, the second stapler.
        values: dict[str, list[str]] = {}
        for act in acts:
            if ACT_SLOT_RULES[act.name] != "attr":
                for key, value in act.slots:
                    values.setdefault(key, []).append(value)
        used: dict[str, int] = {}

        def replace(match: re.Match[str]) -> str:
            name, form = match.group(1), match.group(2)
            if name not in values:
                raise NlgError(f"template {text!r} needs {{{name}}}, which {act_signature(acts)} does not have")
            k = used.get(name, 0)
            used[name] = k + 1
            value = values[name][min(k, len(values[name]) - 1)]
            if form == "a":
                return self.with_article(name, value)
            return self.readable(name, value)

        return _PLACEHOLDER.sub(replace, text)

    @staticmethod
    def _template_regex(text: str) -> re.Pattern[str]:
        """A template as a pattern over normalised corpus text: placeholders match any words."""
        pieces = []
        last = 0
        for match in _PLACEHOLDER.finditer(text):
            pieces.append(re.escape(_normalise(text[last : match.start()])))
            pieces.append("(.+?)")
            last = match.end()
        pieces.append(re.escape(_normalise(text[last:])))
        pattern = " ?".join(p for p in pieces if p)
        return re.compile(pattern.replace(r"\ ", " ?"))


# ----------------------------------------------------------------------------- loading and checking


def _default_dir() -> Path:
    from dialogue.config import PROJECT_ROOT

    return PROJECT_ROOT / "templates"


def check_templates(path: str | Path, nlu: NLU) -> tuple[NLG | None, list[Problem]]:
    """Read one template file: ``(nlg or None, problems (file, line, msg))``; counts are not set."""
    problems: list[Problem] = []
    where = str(path)
    try:
        data, node = load_language_yaml(path)
    except YamlError as exc:
        return None, [(exc.path, line, msg) for line, msg in exc.problems]
    try:
        document = _TemplatesFile.model_validate(data if data is not None else {})
    except ValidationError as exc:
        return None, [(where, line, msg) for line, msg in validation_error_lines(exc, node)]
    if document.version != TEMPLATES_VERSION:
        return None, [(where, line_of(node, ["version"]),
                       f"version: unsupported templates version {document.version} (this code reads {TEMPLATES_VERSION})")]
    attributes = set(nlu.attributes)
    templates: dict[str, list[Template]] = {}
    for signature, texts in document.templates.items():
        sline = line_of(node, ["templates", signature])
        try:
            parts = signature_slots(signature)
        except ValueError as exc:
            problems.append((where, sline, f"templates.{signature}: {exc}"))
            continue
        slot_names: set[str] = set()
        ok = True
        for name, slots in parts:
            for slot in slots:
                attribute = slot.split("=", 1)[1] if slot.startswith("attr=") else slot
                if attribute not in attributes:
                    problems.append((where, sline, f"templates.{signature}: unknown attribute {attribute!r}; "
                                     f"known attributes: {', '.join(nlu.attributes)}"))
                    ok = False
                if slot.startswith("attr=") != (ACT_SLOT_RULES[name] == "attr"):
                    problems.append((where, sline, f"templates.{signature}: {name} takes "
                                     + ("attr=<attribute>" if ACT_SLOT_RULES[name] == "attr" else "attribute names")))
                    ok = False
                if not slot.startswith("attr="):
                    slot_names.add(slot)
        canonical = "; ".join(f"{n}({', '.join(s)})" for n, s in parts)
        if ok and canonical != signature:
            problems.append((where, sline, f"templates.{signature}: write the signature as {canonical!r}"))
            ok = False
        if not ok:
            continue
        if not texts:
            problems.append((where, sline, f"templates.{signature}: no templates"))
            continue
        entries = []
        for index, entry in enumerate(texts):
            tline = line_of(node, ["templates", signature, index])
            text = entry if isinstance(entry, str) else entry.say
            after = () if isinstance(entry, str) else tuple(entry.after)
            for name in after:
                if name not in ACT_TYPES:
                    problems.append((where, tline, f"templates.{signature}: after: unknown dialogue act {name!r}; "
                                     f"known acts: {', '.join(sorted(ACT_TYPES))}"))
                    ok = False
            template = Template(text, tline or 0, after=after)
            for name, form in template.slots:
                if name not in slot_names:
                    problems.append((where, tline, f"templates.{signature}: template {text!r} uses slot "
                                     f"{{{name}}}, which {signature} does not have"))
                    ok = False
                if form not in (None, "a"):
                    problems.append((where, tline, f"templates.{signature}: {{{name}:{form}}}: the only form "
                                     "is ':a' (with its article)"))
                    ok = False
            if text.count("{") != len(template.slots) or text.count("}") != len(template.slots):
                problems.append((where, tline, f"templates.{signature}: unbalanced braces in {text!r}"))
                ok = False
            entries.append(template)
        if ok:
            templates[signature] = entries
    nlg = NLG(document.speaker, templates, nlu, document.smoothing, where)
    return nlg, problems


def load_nlg(templates_dir: str | Path | None = None, corpus: Corpus | None = None,
             speaker: Literal["learner", "tutor"] = "learner", nlu: NLU | None = None) -> NLG:
    """The NLG of one speaker: ``templates/<speaker>.yml`` counted over ``corpus``.

    ``corpus`` defaults to the project's ``corpora/``; ``nlu`` (for the values'
    readable forms) to the project's grammars. A broken template file raises
    :class:`robotio.YamlError` with every problem (file:line).
    """
    if speaker not in SPEAKER_CODES:
        raise NlgError(f"speaker must be 'learner' or 'tutor', got {speaker!r}")
    folder = Path(templates_dir) if templates_dir is not None else _default_dir()
    nlu = nlu if nlu is not None else load_nlu()
    path = folder / f"{speaker}.yml"
    nlg, problems = check_templates(path, nlu)
    if nlg is not None and nlg.speaker != speaker:
        problems.append((str(path), None, f"speaker: the file says {nlg.speaker!r}, expected {speaker!r}"))
    if problems or nlg is None:
        raise YamlError(path, [(line, msg) for _, line, msg in problems])
    nlg.count_corpus(corpus if corpus is not None else load_corpus(attributes=nlu.attributes))
    return nlg


def typical_context(acts: Sequence[Act]) -> tuple[Act, ...]:
    """The other speaker's previous acts under which ``acts`` is most naturally said.

    Used to check that templates parse back: an echoing ``ack(obj=apple)`` ("okay,
    apple") follows being told ``inform(obj=apple)``; a ``reject(obj=apple)`` follows
    the guess ``polar(obj=apple)``; a bare value answers a question about it.
    """
    valued = [a for a in acts if a.slots and ACT_SLOT_RULES[a.name] != "attr"]
    for act in acts:
        if act.name == "ack" and act.slots:
            return (Act("inform", act.slots),)
        if act.name == "reject" and act.slots:
            return (Act("polar", act.slots),)
        if act.name in ("ack", "reject"):
            # "no, it's orange": a guess about the attribute the rest of the turn is about.
            return (Act("polar", valued[0].slots if valued else (("obj", "apple"),)),)
        if act.name == "inform":
            first = act.slots[0][0]
            return (Act("ask", (("attr", first),)),)
    return ()


def sample_acts(signature: str, values: dict[str, str]) -> tuple[Act, ...]:
    """Acts of ``signature`` filled with ``values`` (attribute -> value)."""
    acts = []
    for name, slots in signature_slots(signature):
        pairs = []
        for slot in slots:
            if slot.startswith("attr="):
                pairs.append(("attr", slot[5:]))
            else:
                pairs.append((slot, values[slot]))
        acts.append(Act(name, tuple(pairs)))
    return tuple(acts)


def template_frequencies(nlg: NLG) -> Iterable[tuple[str, Template, float]]:
    """``(signature, template, probability)`` for every template, for ``stats``."""
    for signature, templates in nlg.templates.items():
        for template, p in zip(templates, nlg.probabilities(signature), strict=True):
            yield signature, template, float(p)
