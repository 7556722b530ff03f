"""The eyes know when they see nothing they know (issue 16, item 7; vision.soinn Q13).

A view whose cosine distance to its nearest node is more than ``unknown_beyond`` x the
memory's own scale (the mean cosine distance at which the inputs it learned met their
nearest node) votes for no class; an object at least half of whose views are that far is
unknown: label None, confidence 0, so the robot's cStatus is 0 and it asks. On by default.
The embedded-world checks (CNN features of noise, blank and black frames against memories
of one to every category) are marked slow.
"""

from __future__ import annotations

import numpy as np
import pytest

from vision.classifier import ObjectClassifier
from vision.config import SoinnConfig
from vision.eyes import Eyes
from vision.soinn import LBSOINN, UNKNOWN_BEYOND


def _two_clusters(seed: int = 0, **params) -> LBSOINN:
    rng = np.random.default_rng(seed)
    a = rng.normal(0.0, 0.1, (40, 8)) + np.eye(8)[0] * 3
    b = rng.normal(0.0, 0.1, (40, 8)) + np.eye(8)[1] * 3
    X = np.concatenate([a, b]).astype(np.float32)
    return LBSOINN(**params).partial_fit(X, ["a"] * 40 + ["b"] * 40)


def _far(seed: int = 2, n: int = 6) -> np.ndarray:
    """Views in directions no node has (each along its own unused axes)."""
    rng = np.random.default_rng(seed)
    return (np.abs(rng.normal(0, 1, (n, 8))) * np.r_[0, 0, np.ones(6)] * 3).astype(np.float32)


def test_on_by_default_and_off_is_the_paper() -> None:
    assert SoinnConfig().unknown_beyond == LBSOINN().unknown_beyond == UNKNOWN_BEYOND > 0
    assert _two_clusters().classify_object(_far()).label is None
    for off in (None, 0):
        vote = _two_clusters(unknown_beyond=off).classify_object(_far())
        assert vote.label in ("a", "b") and vote.confidence == 1.0  # eq. (1)-(2) trust anything


def test_far_objects_are_unknown_near_ones_are_not() -> None:
    net = _two_clusters()
    near = np.random.default_rng(1).normal(0, 0.1, (6, 8)).astype(np.float32) + np.eye(8, dtype=np.float32)[0] * 3
    assert net.classify_object(near).label == "a" and net.classify_object(near).confidence == 1.0
    assert (net.novelty(near) < UNKNOWN_BEYOND).all()
    far = _far()
    assert (net.novelty(far) > 2 * UNKNOWN_BEYOND).all()
    assert net.classify_object(far) == type(net.classify_object(far))(None, 0.0, {})
    # a view too far abstains: it lowers the share; at least half too far makes the object unknown
    mixed = np.concatenate([near[:4], far[:2]])
    vote = net.classify_object(mixed)
    assert vote.label == "a" and vote.confidence == pytest.approx(4 / 6) and vote.shares == {"a": pytest.approx(4 / 6)}
    assert net.classify_object(np.concatenate([near[:3], far[:3]])).label is None
    # predict and predict_proba are not touched by the rule
    assert net.predict(far).tolist() == _two_clusters(unknown_beyond=None).predict(far).tolist()


def test_a_zero_feature_vector_has_no_direction_and_is_never_trusted() -> None:
    """Zero features are what the eyes give a view that shows nothing: infinitely novel, however
    wide the memory's own scale (a memory of two far-apart views has a wide one)."""
    net = _two_clusters()
    assert net.novelty(np.zeros((1, 8), np.float32))[0] == np.inf
    assert net.classify_object(np.zeros((30, 8), np.float32)).label is None
    wide = LBSOINN().partial_fit(np.array([[1, 0, 0], [0, 1, 0], [0.7, 0.7, 0.1]], np.float32), ["a", "b", "a"])
    assert wide.distance_scale_ > 0.2  # 1 / 4.5: a zero row's cosine distance (1) would be within the cut
    assert wide.classify_object(np.zeros((5, 3), np.float32)).label is None


def test_the_scale_is_the_mean_cosine_distance_of_arrivals() -> None:
    net = _two_clusters()
    # 79 arrivals; each input's nearest node by eq. (3) (see test_soinn for the exact check)
    assert net._arrivals[0] == 79 and net.distance_scale_ == pytest.approx(net._arrivals[1] / 79)
    assert 0 < net.distance_scale_ < 0.05  # views of one cluster are close in direction
    one = LBSOINN().partial_fit(np.ones((1, 3), np.float32), ["x"])
    assert one.distance_scale_ == 0.0  # nothing arrived at a node yet
    assert one.novelty(np.array([[2, 2, 2], [2, 0, 1]], np.float32)).tolist() == [0.0, np.inf]
    assert one.classify_object(np.array([[2, 0, 1]], np.float32)).label is None
    with pytest.raises(AttributeError):
        LBSOINN().distance_scale_  # noqa: B018 (not fitted)


def test_setting_is_validated_and_saved(tmp_path) -> None:
    for bad in (-0.1, True, "far", float("nan")):
        with pytest.raises(ValueError, match="unknown_beyond"):
            LBSOINN(unknown_beyond=bad)
    with pytest.raises(ValueError):
        SoinnConfig(unknown_beyond=-1)
    net = _two_clusters(unknown_beyond=3.0)
    net.save(tmp_path / "m.npz")
    back = LBSOINN.load(tmp_path / "m.npz")
    assert back.unknown_beyond == 3.0 and back.distance_scale_ == net.distance_scale_
    assert ObjectClassifier(SoinnConfig(unknown_beyond=3.5)).network.unknown_beyond == 3.5
    assert LBSOINN(unknown_beyond=3.0).set_params(unknown_beyond=None).unknown_beyond is None


def test_the_robot_asks_about_what_it_does_not_know() -> None:
    """An unknown object reaches the dialogue as label None and confidence 0: cStatus 0, "what is this?"."""
    from dialogue.robot import load_robot

    rng = np.random.default_rng(0)
    eyes = Eyes(seed=0)  # the default settings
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
    """Memories of the default settings, from one category of the embedded world to every
    category with five instances each: noise, blank, grey and black frames show nothing (zero
    features through the real pipeline), so they are unknown, never trusted, whatever was taught."""
    from vision.datasets import default_world

    world = default_world()
    seer = Eyes()
    odd = {name: seer.see(views).rows for name, views in _odd_views().items()}
    assert not any(rows.any() for rows in odd.values())
    rng = np.random.default_rng(0)
    cats = world.categories
    memories = [(cats, 5), (cats, 1), (cats[:3], 1), (cats[::4], 2), (cats[:1], 1), (cats[7:8], 3),
                (cats[5:7], 1), (cats[10:30], 3)]
    for categories, instances in memories:
        memory = ObjectClassifier(SoinnConfig())
        for category in categories:
            for instance in world.instances_of(category)[:instances]:
                memory.learn(world.features(instance).learn, category)
        for name, rows in odd.items():
            assert (memory.network.novelty(rows) == np.inf).all()
            for row in rows:  # one frame seen 30 times, as a still camera would
                vote = memory.classify(np.repeat(row[None], 30, axis=0))
                assert vote.label is None and vote.confidence == 0.0, (name, len(categories), vote)
            views = rows[rng.permutation(len(rows))]
            assert memory.classify(views).label is None, (name, len(categories))


# ------------------------------------------------------------------ views that show nothing
def test_blank_black_grey_and_noise_frames_show_nothing_real_views_do() -> None:
    from vision.datasets import RGBDDataset, WorldSpec, generate_world
    from vision.preprocess import RGBDView, shows_nothing

    for name, views in _odd_views().items():
        assert all(shows_nothing(view) for view in views), name
    rng = np.random.default_rng(3)
    noise = rng.integers(0, 256, (120, 160, 3), dtype=np.uint8)
    shaped = np.fromfunction(lambda y, x: 800 + (x - 80) ** 2 / 8 + (y - 60) ** 2 / 8, (120, 160)).astype(np.uint16)
    assert not shows_nothing(RGBDView(noise, shaped))  # noise in colour, but the depth shows a shape
    holes = shaped.copy()
    holes[::2] = 0  # a depth map with holes is judged on its readings
    assert not shows_nothing(RGBDView(noise, holes))
    assert shows_nothing(RGBDView(noise, np.zeros_like(shaped)))  # no reading at all
    mask = np.zeros((120, 160), bool)
    mask[10:40, 10:40] = True
    flat_under_mask = np.full((120, 160, 3), 90, np.uint8)
    flat_under_mask[60:] = 200  # contrast outside the object's mask only
    assert shows_nothing(RGBDView(flat_under_mask, mask=mask)) and not shows_nothing(RGBDView(flat_under_mask))
    spec = WorldSpec(seed=4, categories=("apple", "coffee_mug", "cereal_box", "lime"), instances=1, frames=3)
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as tmp:
        world = RGBDDataset(generate_world(Path(tmp) / "w", spec, workers=1))
        real = [files.read() for name in world.instances for files in world.views(name)]
    assert len(real) >= 12 and not any(shows_nothing(view) for view in real)
    # a darker, washed-out copy of a real view still shows something
    dim = RGBDView((real[0].rgb // 8 + 100).astype(np.uint8))
    assert not shows_nothing(dim)


def test_the_eyes_give_nothing_zero_features_and_never_learn_it() -> None:
    """With the real CNN: a frame that shows nothing gets zero features (the others' rows are
    as if computed alone), is never trusted, and teaching only such frames learns nothing."""
    from vision.config import FeatureConfig
    from vision.preprocess import RGBDView

    eyes = Eyes(features=FeatureConfig(image_size=64, precision="float32", runtime="torch"), seed=0)

    def scene(seed: int) -> RGBDView:
        import cv2

        rng = np.random.default_rng(seed)
        coarse = rng.integers(0, 255, (5, 6, 3)).astype(np.float32)
        smooth = cv2.resize(coarse, (60, 50), interpolation=cv2.INTER_CUBIC) + rng.normal(0, 3, (50, 60, 3))
        return RGBDView(np.clip(smooth, 0, 255).astype(np.uint8))

    odd = [view for views in _odd_views().values() for view in views]
    mixed = eyes.see([scene(1), *odd[:3], scene(2)]).rows
    alone = eyes.see([scene(1), scene(2)]).rows
    assert not mixed[1:4].any() and np.allclose(mixed[[0, 4]], alone, atol=1e-5)
    assert eyes.learn(odd, "wall") is None and eyes.classes_ == [] and eyes.lessons == ()
    lesson = eyes.learn([scene(1), odd[0], scene(2)], "poster")
    assert eyes.lessons[0].id == lesson and len(eyes.lessons[0].rows) == 2  # the blank frame is not learned
    assert eyes.classify([scene(1)]).label == "poster"
    assert eyes.classify(odd).label is None and eyes.classify(odd).confidence == 0.0


def test_rows_holding_nan_are_skipped_or_refused_when_strict() -> None:
    eyes = _eyes_with_two_clusters()
    rows = np.random.default_rng(1).normal(0, 0.1, (6, 8)).astype(np.float32) + np.eye(8, dtype=np.float32)[0] * 3
    broken = rows.copy()
    broken[[1, 4], 2] = [np.nan, np.inf]
    assert eyes.classify(broken) == eyes.classify(rows[[0, 2, 3, 5]])
    assert [str(path) for path, _ in eyes.skipped] == ["row 1", "row 4"]
    with pytest.raises(ValueError, match="NaN or infinity in every row"):
        eyes.classify(np.full((3, 8), np.nan, np.float32))
    eyes.strict = True
    with pytest.raises(ValueError, match="row 1"):
        eyes.classify(broken)


def _eyes_with_two_clusters() -> Eyes:
    eyes = Eyes(seed=0)
    rng = np.random.default_rng(0)
    for label, axis in (("a", 0), ("b", 1)):
        eyes.learn((rng.normal(0, 0.1, (40, 8)) + np.eye(8)[axis] * 3).astype(np.float32), label)
    return eyes
