"""Issue 16, item 6: every CLI verb meets bad arguments with exit 2 and one clear stderr line, no traceback.

Each row runs the real ``main`` in process (so the table stays fast), with the file
descriptors captured (a native library's own line on stderr counts as a second line).
The whole table then runs once more in a fresh interpreter, to show that no row needs
torch to be told its input is wrong (torch, the CNN and LB-SOINN's kernels take 3-5 s).
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

BAD = [
    # (program, arguments, words the message must hold); {tmp} is a scratch folder with
    # "notes.txt", "fake.mp4" and "fake.wav" (text), "list.yml" (a YAML list), "garbage.npz", "other.npz" (an .npz of
    # something else), "mem.npz" (a memory taught "apple", lesson 0), "img.png" (a tiny image),
    # "world/" (a generated world with apple_1) and "user/" (a user's folder)
    ("vision", ["generate", "."], "current folder"),
    ("vision", ["generate", "{tmp}/user"], "did not write"),
    ("vision", ["generate", "{tmp}/new", "--instances", "0"], "at least 1"),
    ("vision", ["generate", "{tmp}/new", "--frames", "0"], "at least 1"),
    ("vision", ["generate", "{tmp}/new", "--categories", "nosuch"], "no category nosuch"),
    ("vision", ["generate", "{tmp}/new", "--categories", ","], "--categories: name at least one"),
    ("vision", ["generate", "{tmp}/new", "--workers", "-1"], "--workers"),
    ("vision", ["generate", "{tmp}/notes.txt"], "not a folder"),
    ("vision", ["features", "{tmp}/nosuch"], "no such folder"),
    ("vision", ["features", "{tmp}/notes.txt"], "not a folder"),
    ("vision", ["features", "{tmp}/user"], "Washington"),
    ("vision", ["features", "{tmp}/user", "--instances", ","], "at least one instance"),
    ("vision", ["features", "{tmp}/world", "--instances", "nosuch_1"], "no instance nosuch_1"),
    ("vision", ["features", "{tmp}/world", "--image-size", "0"], "--image-size 0"),
    ("vision", ["features", "{tmp}/world", "--cache", "{tmp}/notes.txt"], "--cache"),
    ("vision", ["classify", "--memory", "{tmp}/nosuch.npz", "{tmp}/img.png"], "no such memory file"),
    ("vision", ["classify", "--memory", "{tmp}/garbage.npz", "{tmp}/img.png"], "not a memory file"),
    ("vision", ["classify", "--memory", "{tmp}/notes.txt", "{tmp}/img.png"], "not an .npz archive"),
    ("vision", ["classify", "--memory", "{tmp}/other.npz", "{tmp}/img.png"], "'eyes' entry"),
    ("vision", ["classify", "--memory", "{tmp}/user", "{tmp}/img.png"], "no memory there"),
    ("vision", ["classify", "--memory", "{tmp}/mem.npz", "{tmp}/nosuch"], "no such file or folder"),
    ("vision", ["classify", "--memory", "{tmp}/mem.npz", "camera:"], "name the camera"),
    ("vision", ["classify", "--memory", "{tmp}/mem.npz", "camera:99"], "cannot open the camera"),
    ("vision", ["classify", "--memory", "{tmp}/mem.npz", "{tmp}/img.png", "--limit", "0"], "--limit"),
    ("vision", ["classify", "--memory", "{tmp}/mem.npz", "{tmp}/img.png", "--image-size", "8"], "--image-size 8"),
    ("vision", ["teach", "--memory", "{tmp}/m.npz", "apple", "{tmp}/nosuch.png"], "no such file or folder"),
    ("vision", ["teach", "--memory", "{tmp}/m.npz", "apple", "{tmp}/fake.mp4"], "nor a video file"),
    ("vision", ["teach", "--memory", "{tmp}/m.npz", "apple", "{tmp}/notes.txt"], "nor a video file"),
    ("vision", ["teach", "--memory", "{tmp}/m.npz", "apple", "{tmp}/img.png", "--limit", "0"], "--limit"),
    ("vision", ["teach", "--memory", "{tmp}/m.npz", " ", "{tmp}/img.png"], "not a label"),
    ("vision", ["teach", "--memory", "{tmp}/m.npz", "apple", "{tmp}/img.png", "--depth", "{tmp}/no.png"], "--depth"),
    ("vision", ["teach", "--memory", "{tmp}/m.npz", "apple", "{tmp}/user", "--depth", "{tmp}/img.png"],
     "goes with a single image"),
    ("vision", ["teach", "--memory", "{tmp}/nofolder/m.npz", "apple", "{tmp}/img.png"], "does not exist"),
    ("vision", ["teach", "--memory", "{tmp}/m.npz", "apple", "{tmp}/user"], "no images"),
    ("vision", ["teach", "--memory", "{tmp}/garbage.npz", "apple", "{tmp}/img.png"], "not a memory file"),
    ("vision", ["teach", "--memory", "{tmp}/m.npz", "apple", "{tmp}/img.png", "--batch-size", "0"], "--batch-size"),
    ("vision", ["teach", "--memory", "{tmp}/m.npz", "apple", "{tmp}/img.png", "--threads", "0"], "--threads"),
    ("vision", ["teach", "--memory", "{tmp}/m.npz", "apple", "{tmp}/img.png", "--backbone", "{tmp}/no.pt"],
     "--backbone"),
    ("vision", ["teach", "--memory", "{tmp}/m.npz", "apple", "{tmp}/img.png", "--backbone", "{tmp}/notes.txt"],
     "not a TorchScript file"),
    ("vision", ["teach", "--memory", "{tmp}/m.npz", "apple", "{tmp}/img.png", "--cache", "{tmp}/notes.txt"],
     "--cache"),
    ("vision", ["forget", "--memory", "{tmp}/nosuch.npz", "apple"], "no such memory file"),
    ("vision", ["forget", "--memory", "{tmp}/garbage.npz", "apple"], "not a memory file"),
    ("vision", ["forget", "--memory", "{tmp}/mem.npz", "kettle"], "no label 'kettle' (labels: apple)"),
    ("vision", ["forget", "--memory", "{tmp}/mem.npz", "--lesson", "7"], "no lesson 7 (lessons: [0])"),
    ("dialogue", ["train", "--episodes", "0"], "--episodes"),
    ("dialogue", ["train", "--checkpoint-every", "-5", "--out", "{tmp}/p"], "--checkpoint-every"),
    ("dialogue", ["train", "--jobs", "0", "--out", "{tmp}/p"], "--jobs must be at least 1"),
    ("dialogue", ["train", "--out", "{tmp}/notes.txt"], "not a folder"),
    ("dialogue", ["train", "--out", "{tmp}/user", "--resume"], "no checkpoint.json"),
    ("dialogue", ["train", "--out", "{tmp}/p", "--dataset", "{tmp}/notes.txt"], "not a folder"),
    ("dialogue", ["train", "--out", "{tmp}/p", "--dataset", "{tmp}/user"], "Washington"),
    ("dialogue", ["--config", "{tmp}/nosuch.yaml", "parse", "hi"], "file not found"),
    ("dialogue", ["--config", "{tmp}/notes.txt", "parse", "hi"], "notes.txt"),
    ("dialogue", ["parse", "--context", "garbage((", "hi"], "--context: expected a slot name"),
    ("dialogue", ["simulate", "-n", "-1"], "--dialogues"),
    ("dialogue", ["simulate", "--confidence", "2"], "--confidence"),
    ("dialogue", ["simulate", "--policy", "{tmp}/notes.txt"], "notes.txt"),
    ("dialogue", ["simulate", "--jsonl", "{tmp}/user"], "is a folder"),
    ("dialogue", ["simulate", "--jsonl", "{tmp}/nosuch/d.jsonl"], "does not exist"),
    ("dialogue", ["evaluate", "--folds", "0", "--out", "{tmp}/ev"], "--folds"),
    ("dialogue", ["evaluate", "--dataset", "{tmp}/nosuch", "--out", "{tmp}/ev"], "no such folder"),
    ("dialogue", ["evaluate", "--policies", "{tmp}/user", "--out", "{tmp}/ev"], "dialogue.json"),
    ("dialogue", ["evaluate", "--rlt-states", "bogus", "--out", "{tmp}/ev"], "--rlt-states"),
    ("dialogue", ["evaluate", "--out", "{tmp}/notes.txt"], "is a file, not a folder"),
    ("dialogue", ["serve", "--port", "70000"], "--port"),
    ("dialogue", ["serve", "--views", "0"], "--views"),
    ("dialogue", ["serve", "--rate", "0"], "--rate"),
    ("dialogue", ["serve", "--objects", "nosuch_1"], "no nosuch_1 in the embedded world"),
    ("dialogue", ["serve", "--session", "{tmp}/notes.txt"], "not a folder"),
    ("dialogue", ["stats", "--corpora", "{tmp}/nosuch"], "file not found"),
    ("dialogue", ["stats", "--corpora", "{tmp}/list.yml"], "list.yml:1: (top level): expected a mapping"),
    ("dialogue", ["validate", "--grammars", "{tmp}/nosuch"], "--grammars"),
    ("dialogue", ["validate", "--templates", "{tmp}/notes.txt"], "not a folder"),
    ("dialogue", ["validate", "--corpora", "{tmp}/nosuch"], "no such file or folder"),
    ("dialogue", ["train-dialogue", "--dialogues", "0", "--out", "{tmp}/q.json"], "--dialogues"),
    ("dialogue", ["train-dialogue", "--wer", "2", "--out", "{tmp}/q.json"], "must lie in [0, 1]"),
    ("dialogue", ["train-dialogue", "--out", "{tmp}/user"], "must be a file"),
    ("dialogue", ["train-dialogue", "--out", "{tmp}/notes.txt"], "--force replaces it"),
    ("dialogue", ["transcribe"], "give one or more WAV files"),
    ("dialogue", ["transcribe", "{tmp}/nosuch.wav"], "no such file"),
    ("dialogue", ["transcribe", "{tmp}/fake.wav"], "not a PCM WAV file"),
    ("chat", ["--config", "{tmp}/nosuch.yaml"], "file not found"),
    ("chat", ["--memory", "{tmp}/notes.txt"], "not a folder"),
    ("chat", ["--world", "{tmp}/nosuch"], "nosuch"),
    ("chat", ["--world", "{tmp}/notes.txt"], "not a folder"),
    ("chat", ["--seed", "-1"], "--seed must be a non-negative integer"),
]


def _make_scratch(tmp: Path) -> Path:
    import cv2
    import numpy as np

    from vision.datasets.synthetic import WorldSpec, generate_world
    from vision.eyes import Eyes

    (tmp / "notes.txt").write_text("my notes\n")
    (tmp / "fake.mp4").write_text("not a video\n")
    (tmp / "fake.wav").write_text("not a sound\n")
    (tmp / "list.yml").write_text("- a list, not a corpus\n")
    (tmp / "garbage.npz").write_bytes(b"PK\x03\x04 not really")
    np.savez(tmp / "other.npz", weights=np.zeros(3))
    eyes = Eyes()
    eyes.learn(np.random.default_rng(0).normal(size=(3, 8)), "apple")
    eyes.save(tmp / "mem.npz")
    cv2.imwrite(str(tmp / "img.png"), np.full((8, 8, 3), 128, np.uint8))
    generate_world(tmp / "world", WorldSpec(seed=0, categories=("apple",), instances=1, frames=2), workers=1)
    (tmp / "user").mkdir()
    (tmp / "user" / "notes.txt").write_text("mine\n")
    return tmp


@pytest.fixture(scope="module")
def scratch(tmp_path_factory):
    return _make_scratch(tmp_path_factory.mktemp("bad"))


def _main(program):
    if program == "vision":
        from vision.__main__ import main
    elif program == "dialogue":
        from dialogue.__main__ import main
    else:
        import importlib.util

        from dialogue.config import PROJECT_ROOT

        spec = importlib.util.spec_from_file_location("chat_main", PROJECT_ROOT / "chat.py")
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        main = module.main
    return main


def _argv(args, scratch):
    return [a.replace("{tmp}", str(scratch)) for a in args]


@pytest.mark.parametrize(("program", "args", "words"), BAD, ids=[" ".join([p, *a]) for p, a, _ in BAD])
def test_bad_arguments_exit_2_with_one_clear_line(program, args, words, scratch, capfd, monkeypatch):
    monkeypatch.setattr("sys.stdin", open("/dev/null"))  # noqa: SIM115 - the chat must not wait for a tutor
    try:
        code = _main(program)(_argv(args, scratch))
    except SystemExit as exc:  # argparse
        code = exc.code
    err = capfd.readouterr().err
    assert code == 2, err
    assert "Traceback" not in err
    lines = [line for line in err.splitlines() if line.strip()]
    assert lines and "error" in lines[-1].lower() and words in lines[-1], err
    if not lines[0].startswith("usage:"):
        assert len(lines) == 1, err
    assert (scratch / "user" / "notes.txt").read_text() == "mine\n" and (scratch / "notes.txt").exists()
    assert sorted(p.name for p in (scratch / "user").iterdir()) == ["notes.txt"]


def _verb(program, args):
    words = iter(args)
    for word in words:
        if word == "--config":
            next(words)
        elif not word.startswith("-"):
            return word
    return None


def test_every_verb_of_both_programs_has_rows():
    from robotio.cli import discover_verbs

    covered = {(p, _verb(p, a)) for p, a, _ in BAD if p != "chat"}
    verbs = {(p, v) for p in ("vision", "dialogue") for v in discover_verbs(f"{p}.commands")}
    missing = sorted(verbs - covered)
    assert not missing, f"verbs without a row of bad arguments in tests/test_bad_arguments.py BAD: {missing}"


def test_no_bad_argument_needs_torch_to_be_refused(scratch):
    """The whole table in one fresh interpreter: after every row, torch is still not imported."""
    script = (
        "import json, sys\n"
        "sys.stdin = open('/dev/null')\n"
        "import test_bad_arguments as t\n"
        "for program, args, _ in t.BAD:\n"
        "    try:\n"
        "        t._main(program)(t._argv(args, sys.argv[1]))\n"
        "    except SystemExit:\n"
        "        pass\n"
        "    if 'torch' in sys.modules:\n"
        "        print(json.dumps([program, *args])); break\n"
    )
    root = Path(__file__).resolve().parent
    done = subprocess.run([sys.executable, "-c", script, str(scratch)], capture_output=True, text=True,
                          cwd=root.parent, env={**os.environ, "PYTHONPATH": str(root)}, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    loaded = done.stdout.strip()
    assert not loaded, f"torch was imported before this row was refused: {loaded}"


def test_the_checks_know_the_memory_formats(tmp_path):
    from vision import soinn, sources
    from vision.commands import _checks
    from vision.eyes import FILE_NAME, FORMAT, FORMAT_VERSION

    assert (_checks.EYES_FORMAT, _checks.EYES_VERSION, _checks.MEMORY_FILE) == (FORMAT, FORMAT_VERSION, FILE_NAME)
    assert _checks.SOINN_FORMAT == soinn.FORMAT and _checks.IMAGE_SUFFIXES == sources.IMAGE_SUFFIXES
    import numpy as np

    bare = soinn.LBSOINN().partial_fit(np.eye(4), ["a", "a", "b", "b"])  # a memory without lessons
    bare.save(tmp_path / "bare.npz")
    assert _checks.check_memory(tmp_path / "bare.npz").labels == ("a", "b")

