"""``validate``: check grammars, templates and corpora; report every problem as file:line.

What is checked (issue 5): schema errors in every file; a vocabulary form
claimed by two values; patterns that cannot be read or use unknown slots; a
template slot the act does not have; a learner act (one the policy may choose,
or one the corpus shows) without templates, and tutor acts of the corpus the
simulator could not say; a template whose words the NLU does not understand as
its act; a corpus utterance the NLU does not parse to its annotated acts
(read with the acts of the two turns before it as context, as in a live dialogue);
the simulated tutor's coherence table (``corpora/coherence/tutor.yml``, issue 18) and
every corpus tutor turn that breaks it; the learner's coherence rules (``policies/coherence.yaml``).
Exit status 0 when all is clean, 1 when there are problems, 2 when a folder named
on the command line is not there.

The summary also reports each intent ``family`` of the grammar (issue 14): how
many patterns it has and how many corpus turns were understood through it, so a
family the corpus never shows (and the simulator never learns) stands out.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

HELP = "check grammars, templates and corpora; list every problem as file:line"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--grammars", metavar="DIR", help="grammar folder (default: from the configuration)")
    parser.add_argument("--templates", metavar="DIR", help="template folder")
    parser.add_argument("--corpora", metavar="PATH", help="corpus folder or file")
    parser.add_argument("--quiet", action="store_true", help="print problems only, no summary")
    parser.add_argument("--families", action="store_true", help="also list the corpus turns of each intent family")


def run(args: argparse.Namespace, config) -> int:
    grammars = Path(args.grammars) if args.grammars else config.paths.resolve("grammars")
    templates = Path(args.templates) if args.templates else config.paths.resolve("templates")
    corpora = Path(args.corpora) if args.corpora else config.paths.resolve("corpora")
    for flag, path, folder in (("--grammars", grammars, True), ("--templates", templates, True),
                               ("--corpora", corpora, False)):
        # a path that is not there is a wrong argument (exit 2), not a problem of the files (exit 1)
        if not path.exists():
            raise ValueError(f"{flag} {path}: no such {'folder' if folder else 'file or folder'}")
        if folder and not path.is_dir():
            raise ValueError(f"{flag} {path}: not a folder")
    report = validate_all(grammars, templates, corpora)
    for path, line, message in report.problems:
        shown = _relative(path)
        print(f"{shown}:{line}: {message}" if line else f"{shown}: {message}")
    if not args.quiet:
        summary = (f"{len(report.problems)} problem(s); checked {report.files} files, {report.patterns} patterns, "
                   f"{report.templates} templates, {report.dialogues} dialogues, {report.turns} turns")
        print(("ok: " if not report.problems else "") + summary, file=sys.stderr)
        if report.families:
            print("intent families (patterns, corpus turns understood through them):", file=sys.stderr)
            for family, (patterns, turns) in sorted(report.families.items()):
                note = "" if turns else "  <- no corpus turn"
                print(f"  {family:26s} {patterns:4d} patterns {len(turns):5d} turns{note}", file=sys.stderr)
                if args.families:
                    for text in turns[:20]:
                        print(f"      {text}", file=sys.stderr)
    return 1 if report.problems else 0


def _relative(path: str) -> str:
    try:
        rel = os.path.relpath(path)
    except ValueError:  # pragma: no cover - another drive on Windows
        return path
    return path if rel.startswith("..") else rel


@dataclass
class Report:
    problems: list[tuple[str, int | None, str]] = field(default_factory=list)
    files: int = 0
    patterns: int = 0
    templates: int = 0
    dialogues: int = 0
    turns: int = 0
    families: dict = field(default_factory=dict)  # family -> [patterns, [corpus texts understood through it]]


def validate_all(grammars: Path, templates: Path, corpora: Path) -> Report:
    """Every check, over the three folders; problems sorted by file and line."""
    from dialogue.acts import format_acts
    from dialogue.corpus import _duplicate_ids, act_signature, corpus_files, read_corpus_file
    from dialogue.nlg import (
        SPEAKER_CODES,
        check_templates,
        required_signatures,
        sample_acts,
        typical_context,
    )
    from dialogue.nlu import check_grammars
    from robotio.yamlfile import YamlError

    report = Report()
    nlu, problems = check_grammars(grammars)
    report.problems.extend(problems)
    report.files += 3
    if nlu is None:
        return _sorted(report)
    report.patterns = sum(len(i.patterns) for i in nlu.grammar.intents)
    for intent in nlu.grammar.intents:
        if intent.family:
            report.families.setdefault(intent.family, [0, []])[0] += len(intent.patterns)

    # Corpora: schema, truth, ids, and the NLU reading of every turn.
    dialogues = []
    seen: dict = {}
    files = corpus_files(corpora) if corpora.exists() else []
    if not files:
        report.problems.append((str(corpora), None, "no corpus files (*.yml) found"))
    for file in files:
        report.files += 1
        try:
            found, file_problems = read_corpus_file(file, nlu.attributes)
        except YamlError as exc:
            report.problems.extend((exc.path, line, msg) for line, msg in exc.problems)
            continue
        report.problems.extend((str(file), line, msg) for line, msg in file_problems)
        report.problems.extend((str(file), line, msg) for line, msg in _duplicate_ids(found, seen))
        dialogues.extend(found)
    for dialogue in dialogues:
        report.dialogues += 1
        earlier: tuple = ()
        previous: tuple = ()
        for turn in dialogue.turns:
            report.turns += 1
            if not turn.is_listen:
                # Context: what a listener has just heard, the last two turns, the latest last
                # (a learner may echo its own guess after the tutor's "yes").
                context = earlier + previous
                got, trace = nlu.explain(turn.text, context)
                for family in dict.fromkeys(intent.family for intent, _ in trace if intent.family):
                    report.families[family][1].append(turn.text)
                if _unordered(got) != _unordered(turn.acts):
                    report.problems.append((dialogue.source, turn.line,
                        f"{dialogue.id}: {turn.text!r} is understood as {format_acts(got) or 'nothing'!r}, "
                        f"annotated {format_acts(turn.acts)!r}"
                        + (f" (after {format_acts(context)!r})" if context else "")))
            earlier, previous = previous, turn.acts

    # The simulated tutor's coherence table, and every tutor turn of the corpus against it;
    # the learner's coherence rules (policies/coherence.yaml), which every dialogue policy obeys.
    report.problems.extend(_coherence_problems(corpora, dialogues, nlu.default_attribute))
    report.problems.extend(_learner_coherence_problems())
    report.files += 2

    # Templates: schema, slots, coverage, and that each one says what it means.
    sample = {a: nlu.values(a)[0] for a in nlu.attributes}
    for speaker, code in SPEAKER_CODES.items():
        path = templates / f"{speaker}.yml"
        report.files += 1
        nlg, problems = check_templates(path, nlu)
        report.problems.extend(problems)
        if nlg is None:
            continue
        if nlg.speaker != speaker:
            report.problems.append((str(path), None, f"speaker: the file says {nlg.speaker!r}, expected {speaker!r}"))
        for signature, entries in nlg.templates.items():
            for template in entries:
                report.templates += 1
                acts = _rejected_differ(sample_acts(signature, sample), nlu)
                if acts == sample_acts("listen()", sample):
                    continue
                text = nlg.fill(template.text, acts)
                got = nlu.parse(text, typical_context(acts))
                if _unordered(got) != _unordered(tuple(nlg.canonical(a) for a in acts)):
                    report.problems.append((str(path), template.line,
                        f"template {template.text!r} for {signature} says {text!r}, understood as "
                        f"{format_acts(got) or 'nothing'!r}"))
        needed = list(required_signatures(nlu.attributes, nlu.default_attribute, speaker)) \
            if speaker == "learner" else []
        for signature in needed:
            if not nlg.can_realise(sample_acts(signature, sample)):
                report.problems.append((str(path), None, f"learner act {signature} has no template"))
        for dialogue in dialogues:
            for turn in dialogue.turns:
                if turn.speaker == code and not nlg.can_realise(turn.acts):
                    report.problems.append((dialogue.source, turn.line,
                        f"{speaker} acts {act_signature(turn.acts)} have no template in {path.name}"))
    return _sorted(report)


def _coherence_problems(corpora: Path, dialogues, default_attribute: str) -> list[tuple[str, int | None, str]]:
    """Schema problems of ``coherence/tutor.yml`` beside the corpus (or the project's), and corpus
    tutor turns it forbids: a corpus that breaks the table teaches the simulator turns it may not say."""
    from dialogue.simulator import incoherent_turns
    from dialogue.tutor_rules import load_tutor_rules, rules_path
    from robotio.yamlfile import YamlError

    path = rules_path(corpora) if corpora.exists() else None
    try:
        rules = load_tutor_rules(path if path is not None and path.exists() else None)
    except YamlError as exc:
        return [(exc.path, line, msg) for line, msg in exc.problems]
    problems = []
    for dialogue in dialogues:
        for turn, broken in incoherent_turns(dialogue, rules, default_attribute):
            problems.append((dialogue.source, turn.line, f"{dialogue.id}: tutor turn {turn.text!r} breaks the "
                             f"coherence rule(s) {', '.join(broken)} of {_relative(rules.source)}"))
    return problems


def _learner_coherence_problems() -> list[tuple[str, int | None, str]]:
    """Schema problems of the learner's coherence rules (``policies/coherence.yaml``)."""
    from dialogue.policies.control import CoherenceFile, coherence_path
    from robotio.yamlfile import YamlError, load_yaml_model

    try:
        load_yaml_model(coherence_path(), CoherenceFile, empty_ok=False)
    except YamlError as exc:
        return [(exc.path, line, msg) for line, msg in exc.problems]
    return []


def _rejected_differ(acts: tuple, nlu) -> tuple:
    """A sample correction rejects another value than it teaches ("not a pear, it's an apple"):
    rejecting the value a turn teaches is only a choice of words, which the NLU drops."""
    from dialogue.acts import Act

    taught = {pair for act in acts if act.name == "inform" for pair in act.slots}
    if not taught:
        return acts
    out = []
    for act in acts:
        if act.name == "reject" and any(pair in taught for pair in act.slots):
            slots = tuple((k, next((x for x in nlu.values(k) if x != v), v)) if (k, v) in taught else (k, v)
                          for k, v in act.slots)
            act = Act(act.name, slots)
        out.append(act)
    return tuple(out)


def _unordered(acts: Sequence) -> list:
    """Acts compared without regard to slot order: authors need not sort slots."""
    return [(a.name, frozenset(a.slots)) for a in acts]


def same_acts(a: Sequence, b: Sequence) -> bool:
    """The same acts in the same order, whatever the order of their slots."""
    return _unordered(a) == _unordered(b)


def _sorted(report: Report) -> Report:
    unique = list(dict.fromkeys(report.problems))
    report.problems = sorted(unique, key=lambda p: (p[0], p[1] or 0))
    return report
