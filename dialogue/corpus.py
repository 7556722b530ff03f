"""The synthetic dialogue corpus: annotated tutor/learner dialogues read from YAML.

The corpus is what the n-gram user simulator and the statistical NLG learn from
(paper section 3.1 and 4.3). It is a folder of YAML files (``corpora/``), one
theme per file; ``corpora/README.md`` documents the format. A dialogue names the
object's true attribute values, who takes the initiative (paper Table 1), how
confident the learner is (Table 2), and its turns, each with the acts it carries:

.. code-block:: yaml

    version: 1
    dialogues:
      - id: tutor-initiative-apple
        truth: {obj: apple, color: red, shape: round}
        initiative: tutor
        learner_confidence: low
        turns:
          - T: this is an apple
            acts: inform(obj=apple)
          - L: okay, an apple. got it.
            acts: ack(obj=apple)

A LISTEN learner turn is written ``- L: ""`` with ``acts: listen()``.

Every problem is reported with its file and line (:class:`robotio.YamlError`),
and all problems of a file are reported together, not only the first.

>>> import textwrap, tempfile, pathlib
>>> folder = pathlib.Path(tempfile.mkdtemp())
>>> _ = (folder / "demo.yml").write_text(textwrap.dedent('''
...     version: 1
...     dialogues:
...       - id: demo
...         truth: {obj: lime}
...         initiative: learner
...         learner_confidence: high
...         turns:
...           - L: this is a lemon, right?
...             acts: polar(obj=lemon)
...           - T: no, it's a lime
...             acts: reject(); inform(obj=lime)
...     '''))
>>> corpus = load_corpus(folder)
>>> d = corpus.dialogues[0]
>>> d.id, d.initiative, [t.speaker for t in d.turns], d.turns[1].line
('demo', 'learner', ['L', 'T'], 11)
>>> act_signature(d.turns[1].acts)
'reject(); inform(obj)'
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from pydantic import ValidationError, field_validator, model_validator

from dialogue.acts import ACT_SLOT_RULES, Act, ActError, parse_acts
from dialogue.nlu.yamltext import load_language_yaml
from robotio.yamlfile import StrictModel, YamlError, line_of, validation_error_lines

__all__ = [
    "CORPUS_VERSION",
    "Corpus",
    "Dialogue",
    "CorpusTurn",
    "act_signature",
    "corpus_files",
    "load_corpus",
    "read_corpus_file",
]

#: The file format version this module reads (the ``version:`` key of every file).
CORPUS_VERSION = 1

Speaker = Literal["T", "L"]


# ----------------------------------------------------------------------------- the objects


@dataclass(frozen=True)
class CorpusTurn:
    """One turn: who spoke (``"T"`` tutor, ``"L"`` learner), the words and their acts."""

    speaker: Speaker
    text: str
    acts: tuple[Act, ...]
    line: int = 0  # 1-based line of the turn in its file (0 when built in code)

    @property
    def is_listen(self) -> bool:
        return self.acts == (Act("listen"),)


@dataclass(frozen=True)
class Dialogue:
    """One annotated dialogue about one object."""

    id: str
    truth: dict[str, str]  # the object's true attribute values, e.g. {"obj": "apple"}
    initiative: Literal["tutor", "learner"]
    learner_confidence: Literal["low", "high"] | None
    turns: list[CorpusTurn]
    source: str = ""  # file the dialogue came from
    line: int = 0  # line of the dialogue's ``- id:`` entry

    @property
    def where(self) -> str:
        return f"{self.source}:{self.line}"


def act_signature(acts: Iterable[Act]) -> str:
    """The acts with their values abstracted: what a template or an n-gram is keyed by.

    Attribute names stay (``inform(obj)``); an ``attr=`` slot keeps its value because
    the value *is* an attribute name (``ask(attr=color)``).

    >>> act_signature(parse_acts("ack(obj=apple, color=red)"))
    'ack(obj, color)'
    >>> act_signature(parse_acts("ask(attr=shape); listen()"))
    'ask(attr=shape); listen()'
    """
    parts = []
    for act in acts:
        if ACT_SLOT_RULES[act.name] == "attr":
            inner = ", ".join(f"attr={v}" for _, v in act.slots)
        else:
            inner = ", ".join(k for k, _ in act.slots)
        parts.append(f"{act.name}({inner})")
    return "; ".join(parts)


@dataclass
class Corpus:
    """All dialogues of a corpus folder (or one file), in file then entry order."""

    dialogues: list[Dialogue] = field(default_factory=list)
    files: list[Path] = field(default_factory=list)

    def __len__(self) -> int:
        return len(self.dialogues)

    def __iter__(self) -> Iterator[Dialogue]:
        return iter(self.dialogues)

    def turns(self, speaker: Speaker | None = None) -> Iterator[tuple[Dialogue, CorpusTurn]]:
        """Every ``(dialogue, turn)``, optionally of one speaker only."""
        for dialogue in self.dialogues:
            for turn in dialogue.turns:
                if speaker is None or turn.speaker == speaker:
                    yield dialogue, turn

    def signature_counts(self, speaker: Speaker | None = None) -> Counter[str]:
        """How often each act signature (``act_signature``) occurs in turns of ``speaker``."""
        return Counter(act_signature(turn.acts) for _, turn in self.turns(speaker))

    def act_counts(self, speaker: Speaker | None = None) -> Counter[str]:
        """How often each act name occurs in turns of ``speaker``."""
        return Counter(act.name for _, turn in self.turns(speaker) for act in turn.acts)

    def values(self, attribute: str) -> set[str]:
        """The true values of ``attribute`` over all dialogues (e.g. the objects taught)."""
        return {d.truth[attribute] for d in self.dialogues if attribute in d.truth}


# ----------------------------------------------------------------------------- the file schema


class _TurnEntry(StrictModel):
    T: str | None = None
    L: str | None = None
    acts: str

    @model_validator(mode="after")
    def _one_speaker(self) -> _TurnEntry:
        if (self.T is None) == (self.L is None):
            raise ValueError("a turn needs exactly one of 'T:' (tutor) or 'L:' (learner)")
        return self


class _DialogueEntry(StrictModel):
    id: str
    truth: dict[str, str]
    initiative: Literal["tutor", "learner"]
    learner_confidence: Literal["low", "high"] | None = None
    turns: list[_TurnEntry]

    @field_validator("id")
    @classmethod
    def _id_is_a_name(cls, value: str) -> str:
        if not value or any(ch.isspace() for ch in value):
            raise ValueError("an id must be non-empty and contain no spaces")
        return value

    @field_validator("turns")
    @classmethod
    def _has_turns(cls, value: list[_TurnEntry]) -> list[_TurnEntry]:
        if not value:
            raise ValueError("a dialogue needs at least one turn")
        return value


class _CorpusFile(StrictModel):
    version: int
    dialogues: list[Any]  # validated entry by entry so one bad dialogue hides no other

    @field_validator("version")
    @classmethod
    def _supported(cls, value: int) -> int:
        if value != CORPUS_VERSION:
            raise ValueError(f"unsupported corpus version {value} (this code reads version {CORPUS_VERSION})")
        return value


# ----------------------------------------------------------------------------- reading


def corpus_files(path: str | Path) -> list[Path]:
    """The corpus files at ``path``: the file itself, or a folder's ``*.yml``/``*.yaml``.

    Only the folder's top level is read, so helper data in sub-folders (such as
    the generator's phrasings) is never mistaken for dialogues.
    """
    p = Path(path)
    if p.is_dir():
        return sorted(f for f in p.iterdir() if f.is_file() and f.suffix in (".yml", ".yaml"))
    return [p]


def _turn_from_entry(entry: _TurnEntry, line: int, attributes: frozenset[str] | None) -> CorpusTurn:
    speaker: Speaker = "T" if entry.T is not None else "L"
    text = entry.T if entry.T is not None else entry.L
    acts = parse_acts(entry.acts, attributes)
    if not acts:
        raise ActError("a turn needs at least one act (a silent learner turn is 'listen()')")
    listen = Act("listen")
    if listen in acts and (speaker != "L" or acts != (listen,)):
        raise ActError("listen() is a learner act and stands alone in its turn")
    if acts == (listen,) and text.strip():
        raise ActError('a listen() turn says nothing: write L: ""')
    if not text.strip() and acts != (listen,):
        raise ActError("an empty turn must be a learner's listen()")
    return CorpusTurn(speaker, text, acts, line)


def _check_truth(dialogue: Dialogue, node, index: int) -> list[tuple[int | None, str]]:
    """Tutor informs must teach the truth: a corpus that lies would train a lying simulator."""
    problems = []
    for t, turn in enumerate(dialogue.turns):
        for act in turn.acts:
            if turn.speaker != "T" or act.name != "inform":
                continue
            for attribute, value in act.slots:
                truth = dialogue.truth.get(attribute)
                if truth is not None and truth != value:
                    line = line_of(node, ["dialogues", index, "turns", t, "acts"])
                    problems.append((line, f"dialogues.{index}.turns.{t}.acts: tutor informs "
                                           f"{attribute}={value} but the truth is {attribute}={truth}"))
    return problems


def read_corpus_file(
    path: str | Path, attributes: Iterable[str] | None = None
) -> tuple[list[Dialogue], list[tuple[int | None, str]]]:
    """Read one corpus file: ``(valid dialogues, problems as (line, message))``.

    ``attributes``, when given, is the set of known attribute names: an act or a
    truth using another attribute is a problem. Nothing raises for bad content;
    an unreadable file (missing, not UTF-8, YAML syntax) raises :class:`YamlError`.
    """
    known = frozenset(attributes) if attributes is not None else None
    data, node = load_language_yaml(path)
    source = str(path)
    try:
        document = _CorpusFile.model_validate(data if data is not None else {})
    except ValidationError as exc:
        return [], validation_error_lines(exc, node)
    dialogues: list[Dialogue] = []
    problems: list[tuple[int | None, str]] = []
    for index, raw in enumerate(document.dialogues):
        here = ["dialogues", index]
        try:
            entry = _DialogueEntry.model_validate(raw)
        except ValidationError as exc:
            problems.extend(validation_error_lines(exc, node, here))
            continue
        if known is not None:
            for attribute in entry.truth:
                if attribute not in known:
                    problems.append((line_of(node, [*here, "truth", attribute]),
                                     f"dialogues.{index}.truth: unknown attribute {attribute!r}; "
                                     f"known attributes: {', '.join(sorted(known))}"))
        turns: list[CorpusTurn] = []
        for t, turn_entry in enumerate(entry.turns):
            line = line_of(node, [*here, "turns", t]) or 0
            try:
                turns.append(_turn_from_entry(turn_entry, line, known))
            except ActError as exc:
                acts_line = line_of(node, [*here, "turns", t, "acts"])
                problems.append((acts_line, f"dialogues.{index}.turns.{t}.acts: {exc}"))
        if len(turns) != len(entry.turns):
            continue
        dialogue = Dialogue(
            id=entry.id, truth=dict(entry.truth), initiative=entry.initiative,
            learner_confidence=entry.learner_confidence, turns=turns,
            source=source, line=line_of(node, here) or 0,
        )
        truth_problems = _check_truth(dialogue, node, index)
        problems.extend(truth_problems)
        if not truth_problems:
            dialogues.append(dialogue)
    return dialogues, sorted(problems, key=lambda p: p[0] or 0)


def load_corpus(path: str | Path | None = None, attributes: Iterable[str] | None = None) -> Corpus:
    """Load a corpus file, or every corpus file of a folder (default: the project's ``corpora/``).

    Raises :class:`YamlError` (file:line for each problem) for the first file with
    problems, and for a dialogue id used twice across the corpus.
    """
    if path is None:
        from dialogue.config import PROJECT_ROOT

        path = PROJECT_ROOT / "corpora"
    files = corpus_files(path)
    if not files:
        raise YamlError(path, [(None, "no corpus files (*.yml) here")])
    corpus = Corpus(files=files)
    seen: dict[str, Dialogue] = {}
    for file in files:
        dialogues, problems = read_corpus_file(file, attributes)
        problems = problems + _duplicate_ids(dialogues, seen)
        if problems:
            raise YamlError(file, problems)
        corpus.dialogues.extend(dialogues)
    return corpus


def _duplicate_ids(dialogues: Sequence[Dialogue], seen: dict[str, Dialogue]) -> list[tuple[int | None, str]]:
    """Problems for ids already in ``seen`` (which is updated): ids name dialogues in logs."""
    problems = []
    for dialogue in dialogues:
        first = seen.get(dialogue.id)
        if first is not None:
            problems.append((dialogue.line, f"dialogue id {dialogue.id!r} is already used at {first.where}"))
        else:
            seen[dialogue.id] = dialogue
    return problems
