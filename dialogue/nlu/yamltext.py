"""YAML for language files: words stay words.

YAML 1.1 (what PyYAML reads) turns the bare scalars ``yes``, ``no``, ``on``,
``off``, ``y``, ``n``, ``true`` and ``false`` into booleans. In grammars,
templates and corpora those are utterances ("- T: yes"), so a language file
reads every would-be boolean back as the text it was written as. Numbers and
``null`` keep their meaning (``version: 1``, ``learner_confidence: null``).

A key written twice in one mapping (a second ``lemon:`` in a vocabulary, a template
signature repeated) is an error naming the file and both lines, never a silent
"last one wins".

>>> import tempfile, pathlib
>>> path = pathlib.Path(tempfile.mkdtemp()) / "t.yml"
>>> _ = path.write_text("- T: yes\\n  n: 3\\n  x: null\\n")
>>> load_language_yaml(path)[0]
[{'T': 'yes', 'n': 3, 'x': None}]
"""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

import yaml

from robotio.yamlfile import YamlError, construct, load_yaml, mapping_duplicates

__all__ = ["load_language_yaml"]

_BOOL_TAG = "tag:yaml.org,2002:bool"
_STR_TAG = "tag:yaml.org,2002:str"


def _words_not_booleans(node: yaml.Node | None) -> list[tuple[int, str]]:
    """Retag boolean scalars as strings, in place, over the whole node tree; returns the
    repeated keys found on the way (``(line, message)``), after retagging (``yes`` = ``"yes"``)."""
    duplicates: list[tuple[int, str]] = []
    stack = [node] if node is not None else []
    while stack:
        current = stack.pop()
        if isinstance(current, yaml.ScalarNode):
            if current.tag == _BOOL_TAG:
                current.tag = _STR_TAG
        elif isinstance(current, yaml.SequenceNode):
            stack.extend(current.value)
        elif isinstance(current, yaml.MappingNode):
            for key, value in current.value:
                if isinstance(key, yaml.ScalarNode) and key.tag == _BOOL_TAG:
                    key.tag = _STR_TAG
                stack.append(key)
                stack.append(value)
            duplicates.extend(mapping_duplicates(current))
    return duplicates


_FAST_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def _compose_fast(path: str | Path, raw: bytes | None) -> yaml.Node | None:
    """The node tree of the file's bytes ``raw`` via libyaml when present (the corpus is large;
    pure-Python YAML is slow).

    Any failure (unreadable file: ``raw`` None, not UTF-8, bad YAML) goes through
    :func:`robotio.load_yaml`, which raises the project's file:line :class:`robotio.YamlError`.
    """
    try:
        if raw is not None:
            return yaml.compose(raw.decode("utf-8"), Loader=_FAST_LOADER)
    except (UnicodeDecodeError, yaml.YAMLError):
        pass
    _, node = load_yaml(path)
    return node


# A process reads the same grammars, templates and corpora several times (the robot's NLU and
# the simulated tutor's, a test suite's many robots); building the data is pure Python and costs
# most of a start-up. Kept per file and content (a digest of its bytes: a time stamp can miss a
# quick rewrite); callers only read what they get (they validate it into their own models).
_READ: dict[tuple, tuple[Any, yaml.Node | None]] = {}
_READ_LIMIT = 64


def load_language_yaml(path: str | Path) -> tuple[Any, yaml.Node | None]:
    """Like :func:`robotio.load_yaml` (errors name file and line), with words kept as text.

    The result is shared by every caller that reads the same unchanged file: do not modify it."""
    try:
        raw: bytes | None = Path(path).read_bytes()
    except OSError:
        raw = None  # load_yaml names the problem
    key = None if raw is None else (str(Path(path).resolve()), hashlib.blake2b(raw, digest_size=16).digest())
    if key is not None and key in _READ:
        return _READ[key]
    read = _read_language_yaml(path, raw)
    if key is not None:
        if len(_READ) >= _READ_LIMIT:
            _READ.pop(next(iter(_READ)))
        _READ[key] = read
    return read


def _read_language_yaml(path: str | Path, raw: bytes | None) -> tuple[Any, yaml.Node | None]:
    node = _compose_fast(path, raw)
    if node is None:
        return None, None
    duplicates = _words_not_booleans(node)
    if duplicates:
        raise YamlError(path, sorted(duplicates))
    return construct(node), node  # the data of the retagged tree, so data and line map agree
