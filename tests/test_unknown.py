"""The eyes know when they see nothing they know (issue 16, item 7; vision.soinn Q13).

A view farther from every node than ``unknown_beyond`` x the memory's own scale (its two most
distant nodes' eq. (3) distance) votes for no class; an object at least half of whose views
are that far is unknown: label None, confidence 0, so the robot's cStatus is 0 and it asks.
The embedded-world checks (CNN features of noise, blank and black frames against a memory of
every category) are marked slow.
"""

from __future__ import annotations

import numpy as np
import pytest

from vision.classifier import ObjectClassifier
from vision.config import SoinnConfig
from vision.eyes import Eyes
from vision.soinn import LBSOINN


def _two_clusters(seed: int = 0, unknown_beyond: float | None = 0.5) -> LBSOINN:
    rng = np.random.default_rng(seed)
    a = rng.normal(0.0, 0.1, (40, 8)) + np.eye(8)[0] * 3
    b = rng.normal(0.0, 0.1, (40, 8)) + np.eye(8)[1] * 3
    X = np.concatenate([a, b]).astype(np.float32)
    return LBSOINN(unknown_beyond=unknown_beyond).partial_fit(X, ["a"] * 40 + ["b"] * 40)


def test_off_by_default_the_paper() -> None:
    assert SoinnConfig().unknown_beyond is None and LBSOINN().unknown_beyond is None
    net = _two_clusters(unknown_beyond=None)
    far = np.full((5, 8), 40.0, np.float32)
    vote = net.classify_object(far)
    assert vote.label in ("a", "b") and vote.confidence == 1.0  # eq. (1)-(2) trust anything
    assert net.classify_object(far) == _two_clusters(unknown_beyond=0).classify_object(far)  # 0 is off too


def test_far_objects_are_unknown_near_ones_are_not() -> None:
    net = _two_clusters()
    near = np.random.default_rng(1).normal(0, 0.1, (6, 8)).astype(np.float32) + np.eye(8, dtype=np.float32)[0] * 3
    assert net.classify_object(near).label == "a" and net.classify_object(near).confidence == 1.0
    assert (net.novelty(near) < 0.5).all()
    far = np.random.default_rng(2).normal(0, 1, (6, 8)).astype(np.float32) * 30
    assert (net.novelty(far) > 1).all()
    assert net.classify_object(far) == type(net.classify_object(far))(None, 0.0, {})
    # a view too far abstains: it lowers the share; at least half too far makes the object unknown
    mixed = np.concatenate([near[:4], far[:2]])
    vote = net.classify_object(mixed)
    assert vote.label == "a" and vote.confidence == pytest.approx(4 / 6) and vote.shares == {"a": pytest.approx(4 / 6)}
    assert net.classify_object(np.concatenate([near[:3], far[:3]])).label is None
    # predict and predict_proba are not touched by the rule
    assert net.predict(far).tolist() == _two_clusters(unknown_beyond=None).predict(far).tolist()


def test_scale_is_the_largest_node_distance() -> None:
    net = _two_clusters()
    a, b, c = net._bounds.mix(net.alpha_)
    lo_eu, hi_eu, lo_co, hi_co = net.bounds_
    assert net.distance_scale_ == pytest.approx(a * (hi_eu - lo_eu) + b * (hi_co - lo_co))
    one = LBSOINN(unknown_beyond=0.5).partial_fit(np.ones((1, 3), np.float32), ["x"])
    assert one.distance_scale_ == 0.0
    assert one.novelty(np.array([[1, 1, 1], [2, 0, 1]], np.float32)).tolist() == [0.0, np.inf]
    assert one.classify_object(np.array([[2, 0, 1]], np.float32)).label is None
    with pytest.raises(AttributeError):
        LBSOINN().distance_scale_  # noqa: B018 (not fitted)


def test_setting_is_validated_and_saved(tmp_path) -> None:
    for bad in (-0.1, True, "far", float("nan")):
        with pytest.raises(ValueError, match="unknown_beyond"):
            LBSOINN(unknown_beyond=bad)
    with pytest.raises(ValueError):
        SoinnConfig(unknown_beyond=-1)
    net = _two_clusters()
    net.save(tmp_path / "m.npz")
    assert LBSOINN.load(tmp_path / "m.npz").unknown_beyond == 0.5
    memory = ObjectClassifier(SoinnConfig(unknown_beyond=0.3))
    assert memory.network.unknown_beyond == 0.3
    assert LBSOINN(unknown_beyond=0.3).set_params(unknown_beyond=None).unknown_beyond is None


def test_the_robot_asks_about_what_it_does_not_know() -> None:
    """An unknown object reaches the dialogue as label None and confidence 0: cStatus 0, "what is this?"."""
    from dialogue.robot import load_robot

    rng = np.random.default_rng(0)
    eyes = Eyes(SoinnConfig(unknown_beyond=0.5), seed=0)
    for label, axis in (("apple", 0), ("lime", 1)):
        eyes.learn((rng.normal(0, 0.1, (30, 16)) + np.eye(16)[axis] * 3).astype(np.float32), label)
    robot = load_robot(eyes, setting="RT")
    robot.threshold = 0.0  # trust anything it claims to know
    known = robot.meet((rng.normal(0, 0.1, (30, 16)) + np.eye(16)[0] * 3).astype(np.float32), truth="apple")
    assert known.state.c_status == 2 and known.state.label == "apple"
    noise = robot.meet((rng.normal(0, 1, (30, 16)) * 20).astype(np.float32), truth="kettle")
    assert noise.state.c_status == 0 and noise.state.label is None and noise.state.confidence == 0.0
    assert [act.name for act in noise.acts] == ["ask"]


# ------------------------------------------------------------------ embedded world (slow)
def _odd_views() -> dict[str, list]:
    from vision.preprocess import RGBDView

    rng = np.random.default_rng(0)
    sizes = [(224, 224), (480, 640), (120, 90), (1000, 1000)]
    noise = [RGBDView(rng.integers(0, 256, (*sizes[k % 4], 3), dtype=np.uint8)) for k in range(8)]
    noisy_depth = [RGBDView(rng.integers(0, 256, (*sizes[k % 4], 3), dtype=np.uint8),
                            rng.integers(300, 3000, sizes[k % 4]).astype(np.uint16)) for k in range(8)]
    flat = np.full((240, 320), 1000, np.uint16)
    return {"noise": noise, "noise with depth": noisy_depth,
            "blank": [RGBDView(np.full((240, 320, 3), 255, np.uint8)), RGBDView(np.full((240, 320, 3), 255, np.uint8), flat)],
            "grey": [RGBDView(np.full((240, 320, 3), 128, np.uint8))],
            "black": [RGBDView(np.zeros((240, 320, 3), np.uint8)), RGBDView(np.zeros((240, 320, 3), np.uint8), flat)]}


@pytest.mark.slow
def test_noise_blank_and_black_are_never_trusted_on_the_embedded_world() -> None:
    """A memory of every category of the embedded world (the widest it gets there), and ones of
    a few: noise, blank, grey and black frames are unknown, so never trusted."""
    from vision.datasets import default_world

    world = default_world()
    default = SoinnConfig.model_fields["unknown_beyond"].default
    k = default if default else 0.4  # the rule as the benchmark calibrated it
    seer = Eyes()
    odd = {name: seer.see(views).rows for name, views in _odd_views().items()}
    rng = np.random.default_rng(0)
    for categories, instances in ((world.categories, 5), (world.categories[:3], 1), (world.categories[::4], 2)):
        memory = ObjectClassifier(SoinnConfig(unknown_beyond=k))
        for category in categories:
            for instance in world.instances_of(category)[:instances]:
                memory.learn(world.features(instance).learn, category)
        for name, rows in odd.items():
            for row in rows:  # one frame seen 30 times, as a still camera would
                vote = memory.classify(np.repeat(row[None], 30, axis=0))
                assert vote.label is None and vote.confidence == 0.0, (name, len(categories), vote)
            views = rows[rng.permutation(len(rows))]
            assert memory.classify(views).label is None, (name, len(categories))
