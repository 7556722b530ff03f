"""vision.eyes.Eyes: views in, a classification out; lessons learned, forgotten, saved."""

from __future__ import annotations

import json
import subprocess
import sys
import time

import cv2
import numpy as np
import pytest

from dialogue.perception import Perceiver, PredictionLike
from robotio.atomic import FormatError
from vision.classifier import ObjectClassifier
from vision.config import FeatureConfig, SoinnConfig
from vision.eyes import Eyes, Features
from vision.preprocess import RGBDView
from vision.soinn import LBSOINN

D = 16
SOINN = SoinnConfig(lambda_=10)  # periodic passes inside every few lessons


def views(centre: int, n: int, seed: int, d: int = D) -> np.ndarray:
    rng = np.random.default_rng(seed)
    base = np.zeros(d, dtype=np.float32)
    base[centre % d] = 5.0
    return np.abs(base + rng.normal(0, 0.3, (n, d))).astype(np.float32)


LESSONS = [(views(0, 12, 0), "apple"), (views(5, 9, 1), "pear"), (views(0, 7, 2), "apple"),
           (views(10, 11, 3), "lime"), (views(5, 8, 4), "pear")]
PROBES = np.vstack([views(c, 6, 50 + c) for c in (0, 5, 10, 3)])


def taught(lessons=LESSONS, **kw) -> tuple[Eyes, list[int]]:
    eyes = Eyes(SOINN, seed=kw.pop("seed", 1), **kw)
    return eyes, [eyes.learn(rows, label) for rows, label in lessons]


def same_memory(a: Eyes, b: Eyes) -> None:
    assert a.classes_ == b.classes_
    assert a.network.n_inputs_ == b.network.n_inputs_
    np.testing.assert_array_equal(a.network.nodes_, b.network.nodes_)
    assert a.network.edges_() == b.network.edges_() and a.network.bounds_ == b.network.bounds_
    np.testing.assert_array_equal(a.network.predict_proba(PROBES), b.network.predict_proba(PROBES))
    for k in range(0, len(PROBES), 6):
        assert a.classify(PROBES[k : k + 6]) == b.classify(PROBES[k : k + 6])


# ------------------------------------------------------------ features in, a vote out

def test_is_a_perceiver_and_answers_prediction_likes():
    eyes = Eyes()
    assert isinstance(eyes, Perceiver)
    first = eyes.classify(views(0, 3, 0))
    assert isinstance(first, PredictionLike) and (first.label, first.confidence, first.shares) == (None, 0.0, {})
    assert eyes.classes_ == []


def test_learns_from_feature_rows_and_classifies_by_vote():
    eyes, ids = taught()
    assert ids == [0, 1, 2, 3, 4] and eyes.classes_ == ["apple", "pear", "lime"]
    for centre, label in ((0, "apple"), (5, "pear"), (10, "lime")):
        vote = eyes.classify(views(centre, 10, 90 + centre))
        assert vote.label == label and vote.confidence > 0.8 and sum(vote.shares.values()) == pytest.approx(1)
    # the same rows, wrapped or bare, are the same views; no CNN was needed for any of it
    rows = views(5, 4, 7)
    assert eyes.classify(Features(rows)) == eyes.classify(rows)
    assert eyes._extractor is None


def test_what_counts_as_features_is_unambiguous():
    eyes = Eyes()
    with pytest.raises(TypeError, match="2-D float"):
        eyes.classify(np.zeros((8, 8, 3), np.uint8))  # an image is not features
    with pytest.raises(TypeError, match="2-D float"):
        eyes.classify(np.zeros((3, 4), np.int64))
    with pytest.raises(TypeError, match="Features"):
        eyes.classify([[0.0, 1.0], [1.0, 0.0]])  # a list of numbers: wrap it
    with pytest.raises(ValueError, match="NaN"):
        eyes.learn(np.full((2, 4), np.nan, np.float32), "apple")
    assert eyes.lessons == () and eyes.classes_ == []  # nothing half-learned
    with pytest.raises(ValueError, match="non-empty string"):
        eyes.learn(views(0, 2, 0), "")


def test_identity_is_stable_and_names_the_content(tmp_path):
    eyes = Eyes()
    rows = views(0, 5, 0)
    assert eyes.identity(rows) == eyes.identity(rows.copy()) == eyes.identity(Features(rows))
    assert eyes.identity(rows) != eyes.identity(views(0, 5, 1))
    assert eyes.identity(rows).startswith("sha256:") and len(eyes.identity(rows)) == 7 + 32
    assert eyes.see(rows).identity == eyes.identity(rows)
    rgb = np.full((20, 20, 3), 100, np.uint8)
    view = RGBDView(rgb)
    assert eyes.identity(view) == eyes.identity([RGBDView(rgb.copy())]) != eyes.identity(RGBDView(rgb + 1))
    for name in ("a.png", "b.png"):
        cv2.imwrite(str(tmp_path / name), rgb)
    folder = eyes.identity(tmp_path)
    assert folder == eyes.identity([tmp_path / "a.png", tmp_path / "b.png"]) == eyes.identity(str(tmp_path))
    cv2.imwrite(str(tmp_path / "b.png"), rgb + 1)
    assert eyes.identity(tmp_path) != folder  # the files' bytes, not their names
    assert eyes._extractor is None  # no CNN for an identity


# ----------------------------------------------------------------- forgetting

def test_forgetting_a_label_removes_the_class_and_its_lessons():
    eyes, _ = taught()
    nodes = eyes.network.n_nodes_
    pear_nodes = int((eyes.network.node_labels_ == "pear").sum())
    gone = eyes.forget("pear")
    assert gone.lessons == (1, 4) and gone.nodes == pear_nodes
    assert eyes.classes_ == ["apple", "lime"] and eyes.network.n_nodes_ == nodes - pear_nodes
    assert [x.label for x in eyes.lessons] == ["apple", "apple", "lime"]
    assert eyes.classify(views(5, 6, 9)).label != "pear"
    with pytest.raises(KeyError, match="pear"):
        eyes.forget("pear")


@pytest.mark.parametrize("forgotten", [0, 2, 4])
def test_forgetting_a_lesson_answers_as_if_it_never_happened(forgotten):
    eyes, ids = taught()
    assert eyes.forget(ids[forgotten]).lessons == (forgotten,)
    never, _ = taught([x for k, x in enumerate(LESSONS) if k != forgotten])
    same_memory(eyes, never)
    assert [x.id for x in eyes.lessons] == [k for k in ids if k != forgotten]
    # it learns on as the other would, and ids are never reused
    assert eyes.learn(views(3, 5, 8), "fig") == 5
    never.learn(views(3, 5, 8), "fig")
    same_memory(eyes, never)
    with pytest.raises(KeyError, match="no lesson"):
        eyes.forget(forgotten)


def test_taking_back_the_last_lesson_needs_no_replay(monkeypatch):
    """A tutor's correction ("no, it's a lime") replaces the object's lesson just taught: the
    memory goes back to what it was before that lesson, exactly what a replay would build,
    without replaying every other lesson (230 ms at 200 lessons, and growing)."""
    eyes, ids = taught()
    replayed = []
    real = eyes.replay
    monkeypatch.setattr(eyes, "replay", lambda lessons: (replayed.append(len(lessons)), real(lessons))[1])
    eyes.forget(ids[-1])
    assert replayed == []
    never, _ = taught(LESSONS[:-1])
    same_memory(eyes, never)
    eyes.learn(views(3, 5, 8), "fig")
    never.learn(views(3, 5, 8), "fig")
    same_memory(eyes, never)
    eyes.forget(ids[0])  # not the last: replayed, as before
    assert replayed == [len(LESSONS) - 1]
    eyes.forget(ids[2])  # the memory before the last lesson was taken by the replay: replayed again
    assert replayed == [len(LESSONS) - 1, len(LESSONS) - 2]


def test_forgetting_a_label_s_only_lesson_forgets_the_label():
    eyes, ids = taught()
    eyes.forget(ids[3])  # lime's only lesson
    assert "lime" not in eyes.classes_
    for lesson in list(eyes.lessons):
        eyes.forget(lesson.id)
    assert eyes.classes_ == [] and eyes.classify(views(0, 3, 0)).label is None


def test_a_memory_without_a_lesson_log_forgets_labels_only(tmp_path):
    network = LBSOINN(lambda_=10)
    memory = ObjectClassifier(SOINN, seed=1, network=network)
    memory.learn(views(0, 10, 0), "apple")
    memory.learn(views(5, 10, 1), "pear")
    memory.save(tmp_path / "plain.npz")  # a bare LB-SOINN file
    eyes = Eyes.load(tmp_path / "plain.npz")
    assert eyes.classes_ == ["apple", "pear"] and eyes.lessons == ()
    lesson = eyes.learn(views(10, 5, 2), "lime")
    with pytest.raises(ValueError, match="not built from recorded lessons"):
        eyes.forget(lesson)
    eyes.forget("apple")
    assert eyes.classes_ == ["pear", "lime"]


def test_the_cost_of_forgetting_a_lesson_is_a_replay():
    """100 lessons of 30 CNN-sized views: what forgetting one costs (printed with -s)."""
    rng = np.random.default_rng(0)
    centres = rng.gamma(2.0, 0.25, (20, 1280)).astype(np.float32)
    eyes = Eyes()
    ids = [eyes.learn(np.abs(centres[k % 20] + rng.normal(0, 0.05, (30, 1280))).astype(np.float32), f"c{k % 20}")
           for k in range(100)]
    start = time.perf_counter()
    eyes.forget(ids[50])
    seconds = time.perf_counter() - start
    stored = sum(x.rows.nbytes for x in eyes.lessons)
    print(f"forget 1 of 100 lessons (2970 views replayed): {seconds:.2f} s; lessons stored: {stored / 1e6:.1f} MB")
    assert stored == 99 * 30 * 1280 * 2  # float16
    assert seconds < 10


# ------------------------------------------------------------------- the file

def test_save_and_load_keep_the_memory_and_the_lessons(tmp_path):
    eyes, ids = taught()
    written = eyes.save(tmp_path)  # a folder: eyes.npz inside
    assert written == tmp_path / "eyes.npz"
    back = Eyes.load(tmp_path)
    same_memory(back, eyes)
    assert [(x.id, x.label, x.identity) for x in back.lessons] == [(x.id, x.label, x.identity) for x in eyes.lessons]
    # the loaded lessons replay exactly as the originals would
    back.forget(ids[1])
    eyes.forget(ids[1])
    same_memory(back, eyes)
    assert back.learn(views(3, 4, 0), "fig") == eyes.learn(views(3, 4, 0), "fig") == 5
    Eyes().save(tmp_path / "empty.npz")
    empty = Eyes.load(tmp_path / "empty.npz")
    assert empty.classes_ == [] and empty.classify(views(0, 2, 0)).label is None


def _resave(path, **changes):
    with np.load(path, allow_pickle=False) as archive:
        arrays = {k: archive[k] for k in archive.files}
    arrays.update(changes)
    np.savez(path, **arrays)


def test_a_broken_file_is_refused_naming_the_file(tmp_path):
    path = tmp_path / "memory.npz"
    path.write_bytes(b"PK\x03\x04 broken")
    with pytest.raises(FormatError, match="memory.npz: not a memory file"):
        Eyes.load(path)
    with pytest.raises(FormatError, match="absent.npz: file not found"):
        Eyes.load(tmp_path / "absent.npz")
    taught()[0].save(path)
    with np.load(path) as archive:
        meta = json.loads(str(archive["eyes"]))
        rows = archive["lessons"]
    _resave(path, eyes=np.array(json.dumps({**meta, "version": 99})))
    with pytest.raises(FormatError, match=r"memory.npz: robot-tutor.eyes version 99 is not supported"):
        Eyes.load(path)
    meta["lessons"][0]["views"] += 1
    _resave(path, eyes=np.array(json.dumps(meta)))
    with pytest.raises(FormatError, match="memory.npz: lesson 4 needs rows 40-48 but 'lessons' has 47"):
        Eyes.load(path)
    meta["lessons"][0]["views"] -= 1
    meta["lessons"][0]["label"] = "kiwi"
    _resave(path, eyes=np.array(json.dumps(meta)))
    with pytest.raises(FormatError, match="labels the memory does not know: kiwi"):
        Eyes.load(path)
    meta["lessons"][0]["label"] = "apple"
    _resave(path, eyes=np.array(json.dumps(meta)), lessons=rows.astype(np.float64))
    with pytest.raises(FormatError, match="'lessons' must be a 2-D float16 array"):
        Eyes.load(path)
    _resave(path, lessons=rows, **{"memory.weights": np.zeros((2, 2), np.float32)})
    with pytest.raises(FormatError, match="memory.npz: 'weights' is float32"):
        Eyes.load(path)


def test_save_is_atomic(tmp_path, monkeypatch):
    import robotio.atomic as module

    eyes, _ = taught()
    path = eyes.save(tmp_path / "m.npz")
    before = path.read_bytes()
    eyes.learn(LESSONS[0][0] + 3.0, "plum")  # the next file differs
    write = module._write_npy

    def fails_midway(member, name, value):  # the disk fills up after the first entries are written
        if name == "lessons":
            raise OSError(28, "No space left on device")
        write(member, name, value)

    monkeypatch.setattr(module, "_write_npy", fails_midway)
    with pytest.raises(OSError, match="No space left"):
        eyes.save(path)
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.npz"]  # no half-written file left behind


# ------------------------------------------------------------- imports, the CNN

def test_vision_imports_neither_dialogue_nor_sklearn_nor_the_cnn_for_features():
    code = ("import sys, numpy as np; from vision.eyes import Eyes; e = Eyes(); "
            "e.learn(np.eye(4, dtype=np.float32), 'a'); e.classify(np.eye(4, dtype=np.float32)); "
            "print(sorted({m.split('.')[0] for m in sys.modules} & {'dialogue', 'sklearn', 'efficientnet_lite_pytorch'}))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"


def test_warming_up_loads_every_kernel_the_memory_calls():
    """After :func:`vision.eyes.warm_up`, a memory that learns many objects (nodes split and
    removed) never loads a kernel in the middle of a lesson (a fresh process: no other test's)."""
    code = ("import numpy as np, vision._soinn_kernel as k; from vision.eyes import Eyes, Features, warm_up\n"
            "def loaded(): return {n for n, f in vars(k).items() if hasattr(f, 'signatures') and f.signatures}\n"
            "warm_up(); warm = loaded(); rng = np.random.default_rng(1); eyes = Eyes(seed=0)\n"
            "for i in range(60): eyes.learn(Features(rng.normal(size=(30, 32)).astype(np.float32) + i % 7), str(i % 7))\n"
            "eyes.classify(Features(rng.normal(size=(30, 32)).astype(np.float32)))\n"
            "print(sorted(loaded() - warm), eyes.network.n_nodes_ > 0)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["[]", "True"]


def test_images_go_through_the_real_cnn_once_then_come_from_the_cache(tmp_path):
    """EfficientNet-Lite0 at 64 px on four tiny written images (two objects)."""
    red, blue = tmp_path / "red", tmp_path / "blue"
    for folder, colour in ((red, (30, 30, 220)), (blue, (220, 60, 20))):  # BGR
        folder.mkdir()
        for k in range(2):
            image = np.full((48, 40, 3), 127, np.uint8)
            cv2.circle(image, (20, 24), 12 + 3 * k, colour, -1)
            cv2.imwrite(str(folder / f"view{k}.png"), image)
    features = FeatureConfig(image_size=64, precision="float32")
    eyes = Eyes(features=features, cache=tmp_path / "cache")
    assert eyes.learn(red, "red_ball") == 0 and eyes.learn(blue, "blue_ball") == 1
    assert eyes._extractor is not None and eyes.lessons[0].rows.shape == (2, 1280)
    seen = eyes.see(red / "view0.png")
    np.testing.assert_allclose(seen.rows[0], eyes.lessons[0].rows[0].astype(np.float32), rtol=2e-3, atol=1e-3)
    assert eyes.classify(red).label == "red_ball" and eyes.classify(blue / "view1.png").label == "blue_ball"
    again = Eyes(features=features, cache=tmp_path / "cache")  # a fresh robot: features from the cache
    np.testing.assert_array_equal(again.see(red).rows, eyes.see(red).rows)
    assert again._extractor is None
