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

from pathlib import Path
from typing import Any

import yaml

from robotio.yamlfile import YamlError, load_yaml, mapping_duplicates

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


def _compose_fast(path: str | Path) -> yaml.Node | None:
    """The node tree via libyaml when present (the corpus is large; pure-Python YAML is slow).

    Any failure (missing file, not UTF-8, bad YAML) goes through :func:`robotio.load_yaml`,
    which raises the project's file:line :class:`robotio.YamlError` for it.
    """
    try:
        text = Path(path).read_bytes().decode("utf-8")
        return yaml.compose(text, Loader=_FAST_LOADER)
    except (OSError, UnicodeDecodeError, yaml.YAMLError):
        _, node = load_yaml(path)
        return node


def load_language_yaml(path: str | Path) -> tuple[Any, yaml.Node | None]:
    """Like :func:`robotio.load_yaml` (errors name file and line), with words kept as text."""
    node = _compose_fast(path)
    if node is None:
        return None, None
    duplicates = _words_not_booleans(node)
    if duplicates:
        raise YamlError(path, sorted(duplicates))
    # Build the data from the retagged node tree so data and line map agree.
    loader = yaml.SafeLoader("")
    try:
        return loader.construct_document(node), node
    finally:
        loader.dispose()
