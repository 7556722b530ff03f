"""The Washington reader on a generated tree, the paper's sampling, the world, the cache, selection."""

from __future__ import annotations

import shutil

import cv2
import numpy as np
import pytest

from robotio.atomic import FormatError
from robotio.yamlfile import YamlError
from vision.cache import FeatureCache
from vision.config import DatasetConfig, FeatureConfig
from vision.datasets import (
    WASHINGTON_CATEGORIES,
    LayoutError,
    RGBDDataset,
    WorldSpec,
    choose_instances,
    ensure_world,
    generate_world,
    protocol_instances,
)
from vision.datasets.catalogue import load_catalogue
from vision.preprocess import read_depth, read_mask

TINY = WorldSpec(seed=3, categories=("apple", "coffee_mug"), instances=2, frames=4)
SAMPLING = DatasetConfig(images_per_object=8)  # 12 views per instance: 8 kept, 4 learn, 2 test


@pytest.fixture(scope="module")
def tiny_world(tmp_path_factory):
    return generate_world(tmp_path_factory.mktemp("world") / "tiny", TINY, workers=1)


@pytest.fixture
def dataset(tiny_world, tmp_path):
    return RGBDDataset(tiny_world, SAMPLING, FeatureConfig(batch_size=8), cache=tmp_path / "cache")


def test_reader_sees_the_generated_tree(dataset):
    assert dataset.categories == ("apple", "coffee_mug")
    assert dataset.instances == ("apple_1", "apple_2", "coffee_mug_1", "coffee_mug_2")
    assert dataset.category_of("coffee_mug_2") == "coffee_mug"
    views = dataset.views("apple_1")
    assert len(views) == 12  # 3 elevations x 4 frames
    assert {(v.video, v.frame) for v in views} == {(e, f) for e in (1, 2, 3) for f in (1, 2, 3, 4)}
    assert all(v.mask is not None and v.loc is not None for v in views)


def test_generated_views_look_like_a_depth_sensor(dataset):
    view = dataset.views("coffee_mug_1")[0]
    depth, mask = read_depth(view.depth), read_mask(view.mask)
    assert depth.dtype == np.uint16 and depth.shape == mask.shape
    on_object = depth[mask & (depth > 0)]
    assert 500 < np.median(on_object) < 1200  # metric millimetres, about 0.85 m away
    assert (depth == 0).any()  # sensor holes
    assert 0.05 < mask.mean() < 0.95


def test_sampling_follows_the_paper(dataset):
    split = dataset.split("apple_1")
    assert (len(split.learn), len(split.test)) == (4, 2)
    assert not {v.name for v in split.learn} & {v.name for v in split.test}
    assert dataset.split("apple_1") == split  # seeded per instance
    full = RGBDDataset(dataset.root, DatasetConfig())  # 120 asked, 12 exist: all kept, 50% / 25%
    assert tuple(map(len, full.split("apple_1"))) == (6, 3)
    other = RGBDDataset(dataset.root, DatasetConfig(images_per_object=8, sampling_seed=1))
    assert other.split("apple_1") != split


def test_features_are_computed_once_and_cached(dataset, tmp_path):
    learn, test = dataset.features("apple_2")
    assert learn.shape == (4, 1280) and test.shape == (2, 1280) and learn.dtype == np.float32

    class NoCNN:  # a second dataset object must answer from the cache, without a network
        key = dataset.extractor.key

        def features(self, views):
            raise AssertionError("features were recomputed")

    again = RGBDDataset(dataset.root, SAMPLING, cache=tmp_path / "cache", extractor=NoCNN())
    learn2, test2 = again.features("apple_2")
    assert np.array_equal(learn, learn2) and np.array_equal(test, test2)


def test_changed_files_get_new_features(tiny_world, tmp_path):
    root = tmp_path / "copy"
    shutil.copytree(tiny_world, root)
    dataset = RGBDDataset(root, SAMPLING, cache=tmp_path / "cache")
    view = dataset.split("apple_1").learn[0]
    before = dataset.view_features([view])
    image = cv2.imread(str(view.rgb))
    cv2.imwrite(str(view.rgb), 255 - image)
    after = RGBDDataset(root, SAMPLING, cache=tmp_path / "cache").view_features([view])
    assert not np.allclose(before, after)


def test_world_is_deterministic_from_its_seed(tiny_world, tmp_path):
    again = generate_world(tmp_path / "again", WorldSpec(seed=3, categories=("apple",), instances=1, frames=4),
                           workers=1)
    name = "apple/apple_1/apple_1_2_3_depthcrop.png"
    assert (again / "rgbd-dataset" / name).read_bytes() == (tiny_world / "rgbd-dataset" / name).read_bytes()
    other = generate_world(tmp_path / "other", WorldSpec(seed=4, categories=("apple",), instances=1, frames=4),
                           workers=1)
    assert (other / "rgbd-dataset" / name).read_bytes() != (tiny_world / "rgbd-dataset" / name).read_bytes()


def test_instances_differ_in_colour_and_size(dataset):
    def look(instance):
        view = dataset.views(instance)[0].read()
        return view.rgb[view.mask].mean(0), view.mask.sum()

    (c1, s1), (c2, s2) = look("coffee_mug_1"), look("coffee_mug_2")
    assert np.abs(c1 - c2).max() > 10 or abs(int(s1) - int(s2)) > 0.1 * max(s1, s2)


def test_world_is_generated_once_and_reused(tmp_path):
    spec = WorldSpec(seed=0, categories=("lime",), instances=1, frames=2)
    root = ensure_world(tmp_path, spec, workers=1)
    stamp = (root / "lime/lime_1/lime_1_1_1_crop.png").stat().st_mtime_ns
    assert ensure_world(tmp_path, spec, workers=1) == root
    assert (root / "lime/lime_1/lime_1_1_1_crop.png").stat().st_mtime_ns == stamp


def test_catalogue_is_big_enough_for_the_protocol():
    catalogue, _ = load_catalogue()
    assert len(catalogue.categories) >= 25 and catalogue.instances >= 6
    assert set(catalogue.categories) <= set(WASHINGTON_CATEGORIES)
    assert len(catalogue.categories) * catalogue.instances >= 143


def test_catalogue_errors_name_file_and_line(tmp_path):
    bad = tmp_path / "world.yaml"
    bad.write_text("version: 1\ncategories:\n  apple:\n    parts: []\n    materials: {}\n")
    with pytest.raises(YamlError, match=r"world.yaml:4: categories.apple.parts: List should have at least 1"):
        load_catalogue(bad)
    bad.write_text("version: 1\ncategories:\n  kettle:\n    parts:\n      - {shape: box, size: [1, 1, 1], "
                   "at: [0, 0.5, 0], material: m}\n    materials:\n      m: {colours: ['#ffffff']}\n")
    with pytest.raises(YamlError, match=r"world.yaml:2: categories: Value error, not Washington RGB-D category ids: kettle"):
        load_catalogue(bad)


# --- bad layouts -------------------------------------------------------------------------------

def test_a_folder_that_is_not_the_layout(tmp_path):
    (tmp_path / "photos").mkdir()
    (tmp_path / "photos" / "cat.png").write_bytes(b"x")
    with pytest.raises(LayoutError, match="not a Washington RGB-D layout"):
        RGBDDataset(tmp_path)
    (tmp_path / "photos" / "holiday").mkdir()
    with pytest.raises(LayoutError, match="expected instance folders named photos_<n>"):
        RGBDDataset(tmp_path)
    with pytest.raises(LayoutError, match="no such folder"):
        RGBDDataset(tmp_path / "absent")


def test_missing_depth_is_named(tiny_world, tmp_path):
    root = tmp_path / "copy"
    shutil.copytree(tiny_world, root)
    victim = root / "rgbd-dataset/apple/apple_1/apple_1_1_2_depthcrop.png"
    victim.unlink()
    with pytest.raises(LayoutError, match=r"apple_1_1_2_depthcrop\.png: missing depth image"):
        RGBDDataset(root, strict=True).views("apple_1")
    lenient = RGBDDataset(root)  # the default (issue 16): the view is skipped and counted
    assert len(lenient.views("apple_1")) == len(RGBDDataset(tiny_world).views("apple_1")) - 1
    assert [why for _, why in lenient.skipped] == [lenient.skipped[0][1]] and "missing depth" in lenient.skipped[0][1]


class _RowsOfPixels:
    """A stand-in CNN: a view's row is its mean colour, NaN for views named in ``broken``."""

    key = "mean-colour"

    def __init__(self, broken=()):
        self.broken, self.seen = set(broken), []

    def features(self, views):
        self.seen += [v.name for v in views]
        return np.array([[np.nan] * 3 if v.name in self.broken else v.rgb.reshape(-1, 3).mean(0) for v in views],
                        np.float32)


def test_unreadable_views_are_skipped_and_counted_or_fail_when_strict(tiny_world, tmp_path):
    root = tmp_path / "copy"
    shutil.copytree(tiny_world, root)
    learn = RGBDDataset(root, SAMPLING).split("apple_1").learn
    learn[0].rgb.write_bytes(learn[0].rgb.read_bytes()[:300])  # a truncated file
    cv2.imwrite(str(learn[1].depth), np.zeros_like(read_depth(learn[1].depth)))  # depth without a reading
    cnn = _RowsOfPixels(broken=[str(learn[2].rgb)])  # features that come out NaN
    with pytest.raises(LayoutError, match=f"{learn[0].rgb.name}: not a readable image"):
        RGBDDataset(root, SAMPLING, cache=tmp_path / "cache", extractor=cnn, strict=True).features("apple_1")
    dataset = RGBDDataset(root, SAMPLING, cache=tmp_path / "cache", extractor=cnn)
    assert dataset.compute_features(["apple_1"]) == 3  # 6 sampled, 3 unreadable
    rows = dataset.features("apple_1")
    assert rows.learn.shape == (1, 3) and rows.test.shape == (2, 3) and np.isfinite(rows.learn).all()
    assert [path for path, _ in dataset.skipped] == [v.rgb for v in learn[:3]]  # each once, though read twice
    whys = [why for _, why in dataset.skipped]
    assert "not a readable image" in whys[0] and "no valid pixel" in whys[1] and "not finite" in whys[2]
    assert str(learn[1].depth) in whys[1] and str(learn[2].rgb) in whys[2]
    # only the readable views were cached: the broken ones are tried again (and skipped again) next time
    again = _RowsOfPixels(broken=cnn.broken)
    assert RGBDDataset(root, SAMPLING, cache=tmp_path / "cache", extractor=again).features("apple_1").learn.shape[0] == 1
    assert again.seen == [str(learn[2].rgb)]  # the truncated and the depth-less views never reach the CNN
    for view in learn[1:]:  # the whole learn half unreadable: the instance itself is refused, in words
        view.rgb.write_bytes(b"")
    with pytest.raises(LayoutError, match="apple_1: none of its learn views could be read"):
        RGBDDataset(root, SAMPLING, cache=tmp_path / "other", extractor=cnn).features("apple_1")


# --- cache -------------------------------------------------------------------------------------

def test_cache_round_trip_and_corruption(tmp_path):
    cache = FeatureCache(tmp_path, "ns")
    rows = np.arange(6, dtype=np.float32).reshape(3, 2)
    cache.put(["a", "b", "c"], rows)
    got, missing = FeatureCache(tmp_path, "ns").get(["c", "x", "a"])
    assert missing == [1] and np.array_equal(got[[0, 2]], rows[[2, 0]])
    assert FeatureCache(tmp_path, "other").get(["a"]) == (None, [0])
    reader = FeatureCache(tmp_path, "ns")
    assert reader.get(["e"]) == (None, [0])
    cache.put(["e"], rows[:1])  # written by another process after the reader looked
    assert reader.get(["e"])[1] == []
    for npy in (tmp_path / "features" / "ns").glob("*.npy"):
        npy.write_bytes(npy.read_bytes()[:-4])
    with pytest.raises(FormatError, match="do not match"):
        FeatureCache(tmp_path, "ns").get(["a"])
    with pytest.raises(ValueError, match="non-finite"):
        cache.put(["d"], np.array([[np.nan, 1]], np.float32))


# --- protocol selection ------------------------------------------------------------------------

class FakeWorld:
    """The default world's shape: 38 categories of 6 instances."""

    categories = tuple(sorted(WASHINGTON_CATEGORIES[:38]))

    def instances_of(self, category):
        return tuple(f"{category}_{n}" for n in range(1, 7))


def test_protocol_sets_match_the_paper_with_no_overlap():
    world = FakeWorld()
    train, test = protocol_instances(world, seed=5)
    category = lambda name: name.rsplit("_", 1)[0]  # noqa: E731
    assert len(train) == 48 and len({category(i) for i in train}) == 10
    assert len(test) == 143 and len({category(i) for i in test}) == 25
    assert not set(train) & set(test)
    assert protocol_instances(world, seed=5) == (train, test)
    assert protocol_instances(world, seed=6) != (train, test)


def test_each_fold_draws_its_own_test_instances_against_the_same_training_set():
    world = FakeWorld()
    train, first = protocol_instances(world, seed=5)
    folds = [protocol_instances(world, seed=5, fold=f) for f in range(4)]
    assert folds[0] == (train, first)  # fold 0 is the seed's own draw
    assert all(t == train for t, _ in folds)
    tests = [tuple(test) for _, test in folds]
    assert len(set(tests)) == 4 and all(len(t) == 143 and not set(t) & set(train) for t in tests)
    with pytest.raises(ValueError, match="fold"):
        protocol_instances(world, seed=5, fold=-1)


def test_choose_instances_covers_every_category_and_refuses_the_impossible():
    world = FakeWorld()
    chosen = choose_instances(world, 7, ["apple", "ball", "banana"], seed=0)
    assert len(chosen) == 7 and {c.rsplit("_", 1)[0] for c in chosen} == {"apple", "ball", "banana"}
    with pytest.raises(ValueError, match="cannot choose 19 instances"):
        choose_instances(world, 19, ["apple", "ball", "banana"], seed=0)


def test_an_instance_rendered_on_demand_is_the_world_s_files(tiny_world):
    """The chat renders objects as it meets them; they are the very views the world's files hold."""
    from vision.datasets.catalogue import load_catalogue
    from vision.datasets.synthetic import instance_views
    from vision.preprocess import read_view

    catalogue, _ = load_catalogue(TINY.catalogue)
    category = TINY.categories[0]
    folder = tiny_world / "rgbd-dataset" / category / f"{category}_1"
    seen = 0
    for video, frame, view, _ in instance_views(TINY.seed, category, catalogue.categories[category], 1,
                                                TINY.frames, TINY.elevations):
        stem = folder / f"{category}_1_{video}_{frame}"
        stored = read_view(f"{stem}_crop.png", f"{stem}_depthcrop.png", f"{stem}_maskcrop.png", f"{stem}_loc.txt")
        assert np.array_equal(stored.rgb, view.rgb) and np.array_equal(stored.depth, view.depth)
        assert np.array_equal(stored.mask, view.mask) and stored.intrinsics == view.intrinsics
        seen += 1
    assert seen == TINY.frames * len(TINY.elevations)
