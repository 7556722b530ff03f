"""Issue 16, item 6: every CLI verb meets bad arguments with exit 2 and one clear stderr line, no traceback.

Each row runs the real ``main`` in process (so the table stays fast); the error must come
before any long work (torch is never needed to say an input is wrong).
"""

from __future__ import annotations

import pytest

BAD = [
    # (program, arguments, words the message must hold); {tmp} is a scratch folder with
    # "notes.txt", "fake.mp4" (text), "garbage.npz", "img.png" (a tiny image), "user/" (a user's folder)
    ("vision", ["generate", "."], "current folder"),
    ("vision", ["generate", "{tmp}/user"], "did not write"),
    ("vision", ["generate", "{tmp}/new", "--instances", "0"], "at least 1"),
    ("vision", ["generate", "{tmp}/new", "--categories", "nosuch"], "no category nosuch"),
    ("vision", ["generate", "{tmp}/new", "--workers", "-1"], "--workers"),
    ("vision", ["generate", "{tmp}/notes.txt"], "not a folder"),
    ("vision", ["features", "{tmp}/nosuch"], "no such folder"),
    ("vision", ["features", "{tmp}/notes.txt"], "not a folder"),
    ("vision", ["features", "{tmp}/user"], "Washington"),
    ("vision", ["features", "{tmp}/user", "--instances", ","], "at least one instance"),
    ("vision", ["classify", "--memory", "{tmp}/nosuch.npz", "{tmp}/img.png"], "no such memory file"),
    ("vision", ["classify", "--memory", "{tmp}/garbage.npz", "{tmp}/img.png"], "not a memory file"),
    ("vision", ["classify", "--memory", "{tmp}/garbage.npz", "{tmp}/nosuch"], "no such file or folder"),
    ("vision", ["teach", "--memory", "{tmp}/m.npz", "apple", "{tmp}/nosuch.png"], "no such file or folder"),
    ("vision", ["teach", "--memory", "{tmp}/m.npz", "apple", "{tmp}/fake.mp4"], "nor a video file"),
    ("vision", ["teach", "--memory", "{tmp}/m.npz", "apple", "{tmp}/img.png", "--limit", "0"], "--limit"),
    ("vision", ["teach", "--memory", "{tmp}/m.npz", " ", "{tmp}/img.png"], "not a label"),
    ("vision", ["teach", "--memory", "{tmp}/m.npz", "apple", "{tmp}/img.png", "--depth", "{tmp}/no.png"], "--depth"),
    ("vision", ["teach", "--memory", "{tmp}/nofolder/m.npz", "apple", "{tmp}/img.png"], "does not exist"),
    ("vision", ["teach", "--memory", "{tmp}/m.npz", "apple", "{tmp}/user"], "no images"),
    ("vision", ["forget", "--memory", "{tmp}/nosuch.npz", "apple"], "no such memory file"),
    ("vision", ["forget", "--memory", "{tmp}/garbage.npz", "apple"], "not a memory file"),
    ("dialogue", ["train", "--episodes", "0"], "--episodes"),
    ("dialogue", ["train", "--checkpoint-every", "-5", "--out", "{tmp}/p"], "--checkpoint-every"),
    ("dialogue", ["train", "--out", "{tmp}/notes.txt"], "not a folder"),
    ("dialogue", ["train", "--out", "{tmp}/user", "--resume"], "no checkpoint.json"),
    ("dialogue", ["--config", "{tmp}/nosuch.yaml", "parse", "hi"], "file not found"),
    ("dialogue", ["--config", "{tmp}/notes.txt", "parse", "hi"], "notes.txt"),
    ("dialogue", ["simulate", "-n", "-1"], "--dialogues"),
    ("chat", ["--config", "{tmp}/nosuch.yaml"], "file not found"),
    ("chat", ["--memory", "{tmp}/notes.txt"], "not a folder"),
    ("chat", ["--world", "{tmp}/nosuch"], "nosuch"),
]


@pytest.fixture(scope="module")
def scratch(tmp_path_factory):
    import cv2
    import numpy as np

    tmp = tmp_path_factory.mktemp("bad")
    (tmp / "notes.txt").write_text("my notes\n")
    (tmp / "fake.mp4").write_text("not a video\n")
    (tmp / "garbage.npz").write_bytes(b"PK\x03\x04 not really")
    cv2.imwrite(str(tmp / "img.png"), np.full((8, 8, 3), 128, np.uint8))
    (tmp / "user").mkdir()
    (tmp / "user" / "notes.txt").write_text("mine\n")
    return tmp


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


@pytest.mark.parametrize(("program", "args", "words"), BAD, ids=[" ".join([p, *a]) for p, a, _ in BAD])
def test_bad_arguments_exit_2_with_one_clear_line(program, args, words, scratch, capsys, monkeypatch):
    monkeypatch.setattr("sys.stdin", open("/dev/null"))  # noqa: SIM115 - the chat must not wait for a tutor
    argv = [a.replace("{tmp}", str(scratch)) for a in args]
    try:
        code = _main(program)(argv)
    except SystemExit as exc:  # argparse
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2, err
    assert "Traceback" not in err
    lines = [line for line in err.splitlines() if line.strip()]
    assert lines and "error" in lines[-1].lower() and words in lines[-1], err
    if not lines[0].startswith("usage:"):
        assert len(lines) == 1, err
    assert (scratch / "user" / "notes.txt").read_text() == "mine\n" and (scratch / "notes.txt").exists()
