"""``python -m vision`` verbs, run as a user would: generate, features, teach, classify."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys

import pytest

GENERATE = ["generate", "--seed", "2", "--categories", "lime,soda_can", "--instances", "1",
            "--frames", "2", "--workers", "1"]


def vision(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "vision", *map(str, args)], capture_output=True,
                          text=True, cwd=cwd, timeout=300)


@pytest.fixture(scope="module")
def world(tmp_path_factory):
    out = tmp_path_factory.mktemp("cli") / "world"
    result = vision(*GENERATE[:1], out, *GENERATE[1:])
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout)
    assert (summary["categories"], summary["instances"], summary["views"]) == (2, 2, 12)
    return out


def test_generate_reuses_an_up_to_date_world(world):
    again = vision(GENERATE[0], world, *GENERATE[1:])
    assert again.returncode == 0 and json.loads(again.stdout)["reused"] is True


def teach_lime_and_can(world, memory):
    lime = world / "rgbd-dataset/lime/lime_1"
    can = world / "rgbd-dataset/soda_can/soda_can_1"
    for label, folder in (("lime", lime), ("soda can", can)):
        taught = vision("teach", "--memory", memory, label, folder)
        assert taught.returncode == 0, taught.stderr
    assert json.loads(taught.stdout)["classes"] == ["lime", "soda_can"]
    return lime, can


def test_features_are_extracted_and_cached(world, tmp_path):
    out = vision("features", world, "--cache", tmp_path / "cache")
    assert out.returncode == 0, out.stderr
    summary = json.loads(out.stdout)
    assert summary["computed_views"] == 2 * (3 + 2) and summary["dim"] == 1280  # 6 views: 50% + 25%


@pytest.fixture(scope="module")
def taught(world, tmp_path_factory):
    """A memory taught lime (lesson 0) and soda_can (lesson 1) through the CLI, once."""
    memory = tmp_path_factory.mktemp("taught") / "memory.npz"
    lime, can = teach_lime_and_can(world, memory)
    return memory, lime, can


def test_teach_then_classify_a_folder_of_views(taught):
    memory, _, can = taught
    result = vision("classify", "--memory", memory, "--json", can)
    assert result.returncode == 0, result.stderr
    answer = json.loads(result.stdout)
    assert answer["label"] == "soda_can" and answer["views"] == 6 and answer["confidence"] > 0.5


@pytest.mark.slow
def test_cached_features_are_not_recomputed_and_one_image_classifies(world, tmp_path):
    cache = tmp_path / "cache"
    assert vision("features", world, "--cache", cache).returncode == 0
    assert json.loads(vision("features", world, "--cache", cache).stdout)["computed_views"] == 0
    memory = tmp_path / "memory.npz"
    lime, _ = teach_lime_and_can(world, memory)
    one = vision("classify", "--memory", memory, lime / "lime_1_1_1_crop.png",
                 "--depth", lime / "lime_1_1_1_depthcrop.png")
    assert one.returncode == 0 and one.stdout.startswith("lime")


@pytest.mark.parametrize(("args", "message"), [
    (["classify", "--memory", "{tmp}/absent.npz", "{tmp}"], "no such memory file"),
    (["features", "{tmp}"], "not a Washington RGB-D layout"),
    (["generate", "{tmp}/w", "--categories", "kettle"], "no category kettle"),
])
def test_errors_are_one_clear_line(tmp_path, args, message):
    result = vision(*[a.format(tmp=tmp_path) for a in args])
    assert result.returncode == 2
    assert message in result.stderr and "Traceback" not in result.stderr



def test_forget_a_lesson_then_a_label(taught, tmp_path, capsys):
    """Run in this process (no CNN needed: forgetting works on the saved lessons)."""
    from vision.__main__ import main

    memory = tmp_path / "memory.npz"
    shutil.copy(taught[0], memory)

    def forget(*args):
        code = main(["forget", "--memory", str(memory), *map(str, args)])
        out, err = capsys.readouterr()
        return code, json.loads(out) if code == 0 else err

    code, undone = forget("--lesson", 1, "--list")
    assert code == 0 and undone["lessons"] == [1] and undone["classes"] == ["lime"]
    assert [x["label"] for x in undone["lessons_left"]] == ["lime"]
    code, error = forget("--lesson", 1)
    assert code == 2 and "no lesson 1" in error
    code, gone = forget("lime")
    assert code == 0 and gone["lessons"] == [0] and gone["classes"] == []


def test_features_skip_an_unreadable_view_with_one_warning_or_fail_when_strict(world, tmp_path, capfd):
    """In process (the error comes before the CNN; the skip runs a small one)."""
    from vision.__main__ import main
    from vision.datasets import RGBDDataset

    root = tmp_path / "copy"
    shutil.copytree(world, root)
    view = RGBDDataset(root).split("lime_1").learn[0].rgb
    view.write_bytes(view.read_bytes()[:300])  # truncated, as a copy cut short leaves it
    command = ["features", str(root), "--cache", str(tmp_path / "cache"), "--image-size", "64"]
    assert main([*command, "--strict"]) == 2
    err = capfd.readouterr().err.splitlines()
    assert len(err) == 1 and "error" in err[0] and f"{view.name}: not a readable image" in err[0]
    assert main(command) == 0
    out, err = capfd.readouterr()
    summary = json.loads(out)
    assert summary["skipped_views"] == 1 and summary["computed_views"] == 2 * (3 + 2) - 1
    assert err.splitlines() == [err.strip()] and "warning: skipped 1 unreadable view(s)" in err and view.name in err


def _blank_folder(folder, kind: str):
    """A folder of frames that show nothing: white, black or noise, each with a flat depth map."""
    import cv2
    import numpy as np

    folder.mkdir()
    rng = np.random.default_rng(0)
    for i in range(4):
        rgb = {"white": np.full((60, 80, 3), 255, np.uint8), "black": np.zeros((60, 80, 3), np.uint8),
               "noise": rng.integers(0, 256, (60, 80, 3), dtype=np.uint8)}[kind]
        cv2.imwrite(str(folder / f"f_1_1_{i}_crop.png"), rgb)
        cv2.imwrite(str(folder / f"f_1_1_{i}_depthcrop.png"), np.full((60, 80), 900, np.uint16))
    return folder


def test_frames_that_show_nothing_are_never_taught_nor_trusted(taught, tmp_path, capfd):
    """In process, with the real CNN: blank, black and noise frames are "I don't know" to a
    memory that knows lime and soda_can, and teaching them is refused, the memory unchanged."""
    from vision.__main__ import main

    memory = tmp_path / "memory.npz"
    shutil.copy(taught[0], memory)
    before = memory.read_bytes()
    for kind in ("white", "black", "noise"):
        folder = _blank_folder(tmp_path / kind, kind)
        assert main(["classify", "--memory", str(memory), "--json", str(folder)]) == 0
        answer = json.loads(capfd.readouterr().out)
        assert answer["label"] is None and answer["confidence"] == 0.0 and answer["views"] == 4, kind
        assert main(["teach", "--memory", str(memory), "wall", str(folder)]) == 2
        err = capfd.readouterr().err.splitlines()
        assert len(err) == 1 and "none of the 4 views shows anything" in err[0], err
    assert main(["classify", "--memory", str(memory), str(folder)]) == 0
    assert capfd.readouterr().out.startswith("I don't know what this is")
    assert memory.read_bytes() == before


def test_a_view_without_any_depth_reading_is_skipped_by_teach_and_classify(taught, tmp_path, capfd):
    """An all-zero depth map (the sensor saw nothing) is an incomplete view: skipped with a warning."""
    import cv2
    import numpy as np

    from vision.__main__ import main

    memory, lime, _ = taught
    folder = tmp_path / "lime"
    shutil.copytree(lime, folder)
    depth = sorted(folder.glob("*_depthcrop.png"))[0]
    cv2.imwrite(str(depth), np.zeros(cv2.imread(str(depth), cv2.IMREAD_UNCHANGED).shape, np.uint16))
    copy = tmp_path / "memory.npz"
    shutil.copy(memory, copy)
    for verb in (["classify", "--memory", str(copy), "--json"], ["teach", "--memory", str(copy), "lime"]):
        assert main([*verb, str(folder)]) == 0
        out, err = capfd.readouterr()
        assert f"{depth.name}: depth map has no valid pixel" in err and len(err.splitlines()) == 1
        assert json.loads(out)["views"] == 5 and json.loads(out).get("label", "lime") == "lime"
    assert main(["classify", "--memory", str(copy), "--strict", str(folder)]) == 2
    assert "depth map has no valid pixel" in capfd.readouterr().err
