"""YAML files validated with pydantic, with errors a person can act on.

A broken file must say where it is broken: :class:`YamlError` names the file, the
line and, for schema errors, the dotted key path, e.g.::

    config/mine.yaml:12: soinn.age_maxx: unknown key (allowed: age_max, c1, ...)

Line numbers come from composing the YAML node tree alongside the data, so each
pydantic error location is mapped back to the node it came from.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any, TypeVar

import yaml
from pydantic import BaseModel, ValidationError, ValidationInfo, field_validator

__all__ = ["StrictModel", "YamlError", "construct", "duplicate_keys", "line_of", "load_yaml", "load_yaml_model",
           "mapping_duplicates", "validation_error_lines"]

M = TypeVar("M", bound=BaseModel)


class YamlError(ValueError):
    """A YAML file that cannot be read or does not match its schema.

    ``problems`` holds ``(line, message)`` pairs (line is 1-based, or None);
    ``str()`` shows one ``file:line: message`` line per problem.
    """

    def __init__(self, path: str | Path, problems: Sequence[tuple[int | None, str]]):
        self.path = str(path)
        self.problems = list(problems)
        super().__init__("\n".join(
            f"{self.path}:{line}: {msg}" if line else f"{self.path}: {msg}" for line, msg in self.problems
        ))


def _key_identity(node: yaml.Node) -> tuple[str, str] | None:
    if isinstance(node, yaml.ScalarNode):
        value = node.value
        if node.tag == "tag:yaml.org,2002:str":
            return ("str", value)
        if node.tag == "tag:yaml.org,2002:bool":
            return ("bool", str(value.lower() in ("yes", "true", "on", "y")))
        if node.tag == "tag:yaml.org,2002:null":
            return ("null", "")
        return (node.tag, value)
    return None  # a complex key: rare, never duplicated by accident


def mapping_duplicates(node: yaml.MappingNode) -> list[tuple[int, str]]:
    """``(line, message)`` for every key of one mapping node that repeats an earlier key."""
    seen: dict[tuple[str, str], int] = {}
    problems = []
    for key_node, _ in node.value:
        if isinstance(key_node, yaml.ScalarNode) and key_node.tag == "tag:yaml.org,2002:merge":
            continue
        ident = _key_identity(key_node)
        if ident is None:
            continue
        line = key_node.start_mark.line + 1
        if ident in seen:
            problems.append((line, f"duplicate key {key_node.value!r} (first at line {seen[ident]}); "
                                   "YAML keeps only the last, so one of them would be silently lost"))
        else:
            seen[ident] = line
    return problems


def duplicate_keys(node: yaml.Node | None) -> list[tuple[int, str]]:
    """Every repeated key in the node tree, as ``(line, message)``."""
    problems: list[tuple[int, str]] = []
    stack = [node] if node is not None else []
    while stack:
        current = stack.pop()
        if isinstance(current, yaml.MappingNode):
            problems.extend(mapping_duplicates(current))
            for key, value in current.value:
                stack.append(key)
                stack.append(value)
        elif isinstance(current, yaml.SequenceNode):
            stack.extend(current.value)
    return sorted(problems)


# libyaml's parser (in every PyYAML wheel) is about 8x faster than the pure-Python one and keeps
# the same node marks; every process reads the grammars, corpora and catalogue at start.
_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def construct(node: yaml.Node | None) -> Any:
    """The data of a composed node tree (safe types only), without parsing the text again."""
    if node is None:
        return None
    loader = yaml.SafeLoader("")
    try:
        return loader.construct_document(node)
    finally:
        loader.dispose()


def _compose(text: str, path: str | Path) -> tuple[Any, yaml.Node | None]:
    try:
        node = yaml.compose(text, Loader=_LOADER)
        data = construct(node)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark else None
        what = " ".join(s for s in (exc.context, exc.problem) if s) or "invalid YAML"
        raise YamlError(path, [(line, f"YAML syntax error: {what}")]) from None
    except yaml.YAMLError as exc:  # pragma: no cover - pyyaml raises Marked errors for text
        raise YamlError(path, [(None, f"YAML error: {exc}")]) from None
    problems = duplicate_keys(node)
    if problems:
        raise YamlError(path, problems)
    return data, node


def _read_text(path: str | Path) -> str:
    p = Path(path)
    try:
        raw = p.read_bytes()
    except FileNotFoundError:
        raise YamlError(path, [(None, "file not found")]) from None
    except IsADirectoryError:
        raise YamlError(path, [(None, "is a directory, expected a YAML file")]) from None
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise YamlError(path, [(line, f"not UTF-8 text (byte 0x{raw[exc.start]:02x})")]) from None


def load_yaml(path: str | Path) -> tuple[Any, yaml.Node | None]:
    """Read a YAML file: ``(data, node tree)``; the node tree locates keys for errors."""
    return _compose(_read_text(path), path)


def line_of(node: yaml.Node | None, loc: Sequence[str | int]) -> int | None:
    """The 1-based line of the node at ``loc`` (keys and list indices) in ``node``.

    Walks as deep as the location exists; a missing key reports its parent's line,
    an unknown key reports the key's own line.
    """
    if node is None:
        return None
    best = node.start_mark.line + 1
    current: yaml.Node = node
    for part in loc:
        if isinstance(current, yaml.MappingNode):
            for key_node, value_node in current.value:
                if str(key_node.value) == str(part):
                    best = key_node.start_mark.line + 1
                    current = value_node
                    break
            else:
                return best
        elif isinstance(current, yaml.SequenceNode) and isinstance(part, int):
            if 0 <= part < len(current.value):
                current = current.value[part]
                best = current.start_mark.line + 1
            else:
                return best
        else:
            return best
    return best


def validation_error_lines(
    error: ValidationError, node: yaml.Node | None, prefix: Sequence[str | int] = ()
) -> list[tuple[int | None, str]]:
    """Turn a pydantic error into ``(line, "dotted.key: message")`` problems."""
    problems = []
    for item in error.errors(include_url=False):
        loc = [*prefix, *item["loc"]]
        # pydantic appends the tagged-union member or validator name; keep real keys only.
        keys = [p for p in loc if isinstance(p, int) or not str(p).startswith("function-")]
        dotted = ".".join(str(p) for p in keys) or "(top level)"
        message = item["msg"]
        if item["type"] == "extra_forbidden":
            message = "unknown key"
        elif item["type"] == "missing":
            message = "required key is missing"
        elif item["type"] == "model_type":  # pydantic names the model class: say what the file should hold
            message = "expected a mapping of keys to values"
        problems.append((line_of(node, keys), f"{dotted}: {message}"))
    return sorted(problems, key=lambda p: (p[0] or 0))


def load_yaml_model(path: str | Path, model: type[M], *, empty_ok: bool = True) -> M:
    """Load ``path`` and validate it as ``model``; an empty file gives the defaults."""
    data, node = load_yaml(path)
    if data is None:
        if not empty_ok:
            raise YamlError(path, [(None, "file is empty")])
        data = {}
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise YamlError(path, validation_error_lines(exc, node)) from None


class StrictModel(BaseModel):
    """Base for configuration and data-file schemas: unknown keys are errors, values frozen."""

    model_config = {"extra": "forbid", "frozen": True}

    @field_validator("*", mode="before")
    @classmethod
    def _no_booleans_for_numbers(cls, value: Any, info: ValidationInfo) -> Any:
        """``seed: true`` is a mistake, not 1: a boolean is accepted only where a field takes one."""
        if isinstance(value, bool) and info.field_name is not None:
            field = cls.model_fields.get(info.field_name)
            if field is not None and not _admits_bool(field.annotation):
                raise ValueError(f"expected {_expected(field.annotation)}, got the boolean {str(value).lower()}")
        return value


def _admits_bool(annotation: Any) -> bool:
    import typing

    if annotation is bool or annotation is Any or annotation is object:
        return True
    args = typing.get_args(annotation)
    origin = typing.get_origin(annotation)
    if origin is typing.Literal:
        return any(isinstance(a, bool) for a in args)
    if origin is typing.Annotated:
        return _admits_bool(args[0])
    if origin in (typing.Union, getattr(__import__("types"), "UnionType", None)):
        return any(_admits_bool(a) for a in args)
    if annotation is int or annotation is float or annotation is str:
        return False
    if origin is None and isinstance(annotation, type):
        return not issubclass(annotation, (int, float, str, BaseModel)) or issubclass(annotation, bool)
    return origin is None and not isinstance(annotation, type)


def _expected(annotation: Any) -> str:
    import typing

    args = [a for a in typing.get_args(annotation) if a is not type(None)] or [annotation]
    if any(a is int for a in args):
        return "an integer"
    if any(a is float for a in args):
        return "a number"
    if any(a is str for a in args):
        return "text"
    return "another type"
