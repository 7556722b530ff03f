"""Configuration: paper defaults, partial files, and errors naming file, line and key."""

from __future__ import annotations

import pytest
from pydantic import ValidationError

from dialogue.config import Config, load_config
from robotio.yamlfile import YamlError


def test_defaults_reproduce_the_paper():
    c = Config()
    assert (c.costs.inform, c.costs.ack, c.costs.reject, c.costs.correction) == (5, 0.5, 0.5, 5)
    assert (c.threshold.minimum, c.threshold.maximum, c.threshold.step, c.threshold.fixed) == (0.9, 1.0, 0.02, 1.0)
    assert (c.sarsa.epsilon, c.sarsa.discount) == (0.1, 1.0)
    assert c.soinn.eta == 1.001
    p = c.protocol
    assert (p.train_classes, p.train_instances, p.train_bin_size, p.episodes) == (10, 48, 8, 5000)
    assert (p.test_classes, p.test_instances, p.test_bin_size, p.folds, p.repeats) == (25, 143, 9, 10, 2)
    d = c.dataset
    assert (d.images_per_object, d.learn_fraction, d.test_fraction) == (120, 0.5, 0.25)
    assert c.features.image_size == 224


def test_shipped_paper_file_equals_defaults(root):
    assert load_config(root / "config" / "paper.yaml") == Config()


def test_partial_file_overrides_only_what_it_names(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text("threshold:\n  minimum: 0.8\nsoinn:\n  lambda: 100\n")
    c = load_config(path)
    assert c.threshold.minimum == 0.8 and c.soinn.lambda_ == 100
    assert c.threshold.maximum == 1.0 and c.costs == Config().costs


def test_empty_file_gives_defaults(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text("# nothing\n")
    assert load_config(path) == Config()


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("costs:\n  inform: 5\nsoinn:\n  age_maxx: 3\n", "c.yaml:4: soinn.age_maxx: unknown key"),
        ("threshold:\n\n  step: fast\n", "c.yaml:3: threshold.step: Input should be a valid number"),
        ("costs:\n  inform: -1\n", "c.yaml:2: costs.inform: Input should be greater than or equal to 0"),
        ("colour: red\n", "c.yaml:1: colour: unknown key"),
        ("costs:\n  inform: [5\n", "c.yaml:3: YAML syntax error"),
        ("threshold:\n  minimum: 0.95\n  initial: 0.9\n", "c.yaml:1: threshold: Value error, need 0 <= minimum"),
        ("threshold:\n  setting: XT\n", "c.yaml:2: threshold.setting: Input should be 'FT', 'RT' or 'RLT'"),
        ("- a\n- b\n", "c.yaml:1: (top level): expected a mapping of keys to values"),
    ],
)
def test_broken_file_names_file_line_and_key(tmp_path, text, expected):
    path = tmp_path / "c.yaml"
    path.write_text(text)
    with pytest.raises(YamlError) as info:
        load_config(path)
    assert expected in str(info.value)
    assert str(path) in str(info.value)


def test_every_problem_is_reported(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text("costs:\n  inform: x\n  ack: y\n")
    with pytest.raises(YamlError) as info:
        load_config(path)
    assert [line for line, _ in info.value.problems] == [2, 3]


def test_missing_and_non_utf8_files(tmp_path):
    with pytest.raises(YamlError, match="file not found"):
        load_config(tmp_path / "absent.yaml")
    path = tmp_path / "bin.yaml"
    path.write_bytes(b"seed: 1\ncosts: \xff\n")
    with pytest.raises(YamlError, match=r"bin.yaml:2: not UTF-8"):
        load_config(path)


def test_config_is_frozen():
    with pytest.raises(ValidationError):
        Config().costs.inform = 3  # type: ignore[misc]
