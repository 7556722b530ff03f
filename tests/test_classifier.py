"""ObjectClassifier: the dialogue side's view of the visual memory."""

from __future__ import annotations

import numpy as np
import pytest

from dialogue.perception import Perceiver, PredictionLike
from robotio.atomic import FormatError
from vision.classifier import ObjectClassifier
from vision.config import SoinnConfig


def views(centre: float, n: int, seed: int, d: int = 16) -> np.ndarray:
    rng = np.random.default_rng(seed)
    base = np.zeros(d, dtype=np.float32)
    base[int(centre) % d] = 5.0
    return np.abs(base + rng.normal(0, 0.2, (n, d))).astype(np.float32)


def test_is_a_perceiver_and_answers_prediction_likes():
    memory = ObjectClassifier(SoinnConfig(), seed=0)
    assert isinstance(memory, Perceiver)
    assert isinstance(memory.classify(views(0, 3, 0)), PredictionLike)


def test_empty_memory_knows_nothing():
    memory = ObjectClassifier()
    p = memory.classify(views(0, 5, 0))
    assert (p.label, p.confidence, p.shares) == (None, 0.0, {})
    assert memory.classes_ == []


def test_forgetting_the_only_class_empties_the_memory_again():
    memory = ObjectClassifier(seed=4)
    memory.learn(views(0, 10, 0), "apple")
    memory.learn(views(5, 10, 1), "pear")
    assert memory.forget("apple") > 0 and memory.classes_ == ["pear"]
    assert memory.classify(views(5, 3, 2)).label == "pear"
    assert memory.classify(views(0, 3, 2)).label is None  # an apple is now something never seen
    memory.forget("pear")
    assert memory.classify(views(0, 3, 2)).label is None and memory.classes_ == []


def test_learns_objects_and_recognises_new_views_of_them():
    memory = ObjectClassifier(SoinnConfig(), seed=1)
    memory.learn(views(0, 30, 0), "apple")
    memory.learn(views(5, 30, 1), "coffee_mug")
    assert memory.classes_ == ["apple", "coffee_mug"]
    p = memory.classify(views(5, 30, 2))
    assert p.label == "coffee_mug" and p.confidence > 0.9
    assert sum(p.shares.values()) == pytest.approx(1.0)


def _two_lime_views_among_many_apples(config: SoinnConfig) -> ObjectClassifier:
    memory = ObjectClassifier(config, seed=2)
    memory.learn(views(0, 40, 0), "apple")
    memory.learn(views(9, 2, 1), "lime")  # two views, then 14 periods of 10 inputs pass
    for k in range(5):
        memory.learn(views(0, 20, 10 + k), "apple")
    return memory


def test_a_class_taught_from_a_few_views_survives_denoising():
    config = SoinnConfig(lambda_=10, denoise=True)
    kept = _two_lime_views_among_many_apples(config).network.node_labels_.tolist()
    undenoised = _two_lime_views_among_many_apples(config.model_copy(update={"denoise": False}))
    # denoising ran: it removed most apple nodes (128 without it, 8 with it, measured) ...
    assert kept.count("apple") < undenoised.network.node_labels_.tolist().count("apple") / 4
    # ... but the class guard (min_class_nodes=3) spared both isolated lime nodes
    assert kept.count("lime") == 2
    assert _two_lime_views_among_many_apples(config).classify(views(9, 5, 3)).label == "lime"
    # without the guard, ESOINN's rule deletes them, and lime is lost: a lime is now unknown
    # (label None), or an apple where the novelty rule is off
    unguarded = _two_lime_views_among_many_apples(config.model_copy(update={"min_class_nodes": 0}))
    assert "lime" not in unguarded.network.node_labels_.tolist()
    assert unguarded.classify(views(9, 5, 3)).label is None
    off = _two_lime_views_among_many_apples(config.model_copy(update={"min_class_nodes": 0, "unknown_beyond": None}))
    assert off.classify(views(9, 5, 3)).label == "apple"


def test_seed_makes_learning_reproducible():
    a, b = ObjectClassifier(seed=7), ObjectClassifier(seed=7)
    for m in (a, b):
        m.learn(views(0, 25, 0), "apple")
        m.learn(views(3, 25, 1), "pear")
    assert np.array_equal(a.network.nodes_, b.network.nodes_)


def test_save_and_load_keep_the_memory(tmp_path):
    memory = ObjectClassifier(seed=3)
    memory.learn(views(0, 20, 0), "apple")
    memory.learn(views(4, 20, 1), "pear")
    memory.save(tmp_path / "memory.npz")
    back = ObjectClassifier.load(tmp_path / "memory.npz")
    probe = views(4, 10, 5)
    assert back.classify(probe) == memory.classify(probe)
    (tmp_path / "bad.npz").write_bytes(b"PK\x03\x04 broken")
    with pytest.raises(FormatError):
        ObjectClassifier.load(tmp_path / "bad.npz")


def test_bad_labels_and_views_are_refused():
    memory = ObjectClassifier()
    with pytest.raises(ValueError, match="non-empty string"):
        memory.learn(views(0, 3, 0), "")
    bad = views(0, 3, 0)
    bad[1, 2] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        memory.learn(bad, "apple")
    with pytest.raises(ValueError, match="NaN"):
        memory.classify(bad)
