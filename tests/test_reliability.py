"""Issue 16: never lose the user's files, survive every kill, meet bad input with a clear word."""

from __future__ import annotations

import json
import os

import pytest

from robotio.atomic import atomic_write_text, remove_leftovers
from robotio.lock import StoreLock, StoreLocked
from robotio.yamlfile import YamlError

# ----------------------------------------------------------------------------- train: checkpoint and resume


def _small_world(monkeypatch):
    from stub_perception import gaussian_world

    from dialogue.commands import train

    monkeypatch.setattr(train, "load_training_objects",
                        lambda config, dataset=None, show_progress=None: (gaussian_world(classes=3, instances=4),
                                                                          "test-world"))


def _tables(folder):
    return {name: {k: v for k, v in json.loads((folder / name).read_text()).items() if k != "trained"}
            for name in ("dialogue.json", "threshold.json")} | {"csv": (folder / "training.csv").read_text()}


def test_train_killed_and_resumed_equals_uninterrupted(tmp_path, monkeypatch):
    from dialogue import training
    from dialogue.__main__ import main
    from dialogue.envs import ThresholdEnv

    _small_world(monkeypatch)
    common = ["train", "--episodes", "7", "--seed", "3", "--checkpoint-every", "2", "--no-progress"]
    assert main([*common, "--out", str(tmp_path / "whole")]) == 0

    real, played = training.sarsa_episode, []

    def killed_in_episode_six(env, learner, options=None, masked=True):
        if isinstance(env, ThresholdEnv):
            if len(played) == 5:
                raise KeyboardInterrupt  # the kill, mid-episode
            played.append(1)
        return real(env, learner, options, masked)

    monkeypatch.setattr(training, "sarsa_episode", killed_in_episode_six)
    assert main([*common, "--out", str(tmp_path / "cut")]) == 130
    checkpoint = json.loads((tmp_path / "cut" / "checkpoint.json").read_text())
    assert checkpoint["episodes"] == 4 and len(checkpoint["state"]["curve"]) == 4
    # a kill between the checkpoint and the exports: the exports lag; resume repairs them
    (tmp_path / "cut" / "training.csv").write_text("episode,cost\n")
    monkeypatch.setattr(training, "sarsa_episode", real)
    assert main([*common, "--out", str(tmp_path / "cut")]) == 2  # another run there: refused
    assert main([*common, "--out", str(tmp_path / "cut"), "--resume"]) == 0
    assert _tables(tmp_path / "cut") == _tables(tmp_path / "whole")
    # and a completed run resumed to more episodes equals the longer uninterrupted run
    more = ["train", "--episodes", "9", "--seed", "3", "--checkpoint-every", "0", "--no-progress"]
    assert main([*more, "--out", str(tmp_path / "cut"), "--resume"]) == 0
    assert main([*more, "--out", str(tmp_path / "nine")]) == 0
    assert _tables(tmp_path / "cut") == _tables(tmp_path / "nine")


def test_train_refuses_bad_outputs_and_other_settings_before_training(tmp_path, monkeypatch, capsys):
    from dialogue.__main__ import main

    _small_world(monkeypatch)
    (tmp_path / "file").write_text("mine")
    assert main(["train", "--episodes", "2", "--out", str(tmp_path / "file")]) == 2
    assert "not a folder" in capsys.readouterr().err and (tmp_path / "file").read_text() == "mine"
    assert main(["train", "--episodes", "2", "--checkpoint-every", "-5", "--out", str(tmp_path / "a")]) == 2
    assert "--checkpoint-every" in capsys.readouterr().err
    assert main(["train", "--episodes", "2", "--out", str(tmp_path / "a"), "--resume"]) == 2
    assert "no checkpoint.json" in capsys.readouterr().err
    assert main(["train", "--episodes", "2", "--seed", "1", "--no-progress", "--out", str(tmp_path / "a")]) == 0
    assert main(["train", "--episodes", "3", "--seed", "2", "--no-progress", "--out", str(tmp_path / "a"),
                 "--resume"]) == 2
    assert "seed" in capsys.readouterr().err
    with StoreLock(tmp_path / "a" / ".train.lock", "x"):
        assert main(["train", "--episodes", "2", "--out", str(tmp_path / "a"), "--force"]) == 2
    assert "being written by process" in capsys.readouterr().err
    assert main(["train", "--episodes", "2", "--seed", "2", "--no-progress", "--out", str(tmp_path / "a"),
                 "--force"]) == 0


# ----------------------------------------------------------------------------- generate: never a user's files


def test_generate_never_deletes_what_it_did_not_write(tmp_path, capsys):
    from vision.__main__ import main

    tiny = ["--categories", "apple", "--instances", "1", "--frames", "2", "--workers", "1"]
    mine = tmp_path / "mine"
    (mine / "sub").mkdir(parents=True)
    (mine / "notes.txt").write_text("my notes")
    for extra in ([], ["--force"]):
        assert main(["generate", str(mine), *tiny, *extra]) == 2
        assert "did not write (notes.txt, sub)" in capsys.readouterr().err
    assert (mine / "notes.txt").read_text() == "my notes" and (mine / "sub").is_dir()
    world = tmp_path / "w"
    assert main(["generate", str(world), *tiny]) == 0
    assert main(["generate", str(world), *tiny]) == 0 and '"reused": true' in capsys.readouterr().out
    assert main(["generate", str(world), *tiny[:-3], "3", "--workers", "1"]) == 2
    assert "--force replaces it" in capsys.readouterr().err
    (tmp_path / ".w.424242424.abcdefgh").mkdir()  # a killed generation's folder
    assert main(["generate", str(world), *tiny, "--force"]) == 0
    assert not (tmp_path / ".w.424242424.abcdefgh").exists()
    with StoreLock(tmp_path / ".w.lock", "x"):
        assert main(["generate", str(world), *tiny, "--force"]) == 2
    assert "being written by process" in capsys.readouterr().err


# ----------------------------------------------------------------------------- YAML: duplicates and types


@pytest.mark.parametrize(("text", "expected"), [
    ("seed: 1\nseed: 2\n", ":2: duplicate key 'seed' (first at line 1)"),
    ("seed: true\n", ":1: seed: Value error, expected an integer, got the boolean true"),
    ("sarsa:\n  epsilon: false\n", ":2: sarsa.epsilon: Value error, expected a number, got the boolean false"),
])
def test_config_refuses_duplicates_and_booleans_for_numbers(tmp_path, text, expected):
    from dialogue.config import load_config

    (tmp_path / "c.yaml").write_text(text)
    with pytest.raises(YamlError) as info:
        load_config(tmp_path / "c.yaml")
    assert expected in str(info.value)


def test_language_yaml_refuses_duplicate_keys_even_yes_and_no(tmp_path):
    from dialogue.nlu.yamltext import load_language_yaml

    (tmp_path / "g.yml").write_text("obj:\n  lemon: [lemon]\n  lime: [lime]\n  lemon: [lime]\nyes: 1\n'yes': 2\n")
    with pytest.raises(YamlError) as info:
        load_language_yaml(tmp_path / "g.yml")
    assert "g.yml:4: duplicate key 'lemon' (first at line 2)" in str(info.value)
    assert "g.yml:6: duplicate key 'yes' (first at line 5)" in str(info.value)


def test_rules_and_catalogue_refuse_duplicate_keys(tmp_path):
    from dialogue.config import PROJECT_ROOT
    from dialogue.policies.rules import load_rules

    text = (PROJECT_ROOT / "policies" / "rules.yaml").read_text()
    first = next(line for line in text.splitlines() if line and not line.startswith((" ", "#")))
    (tmp_path / "r.yaml").write_text(text + "\n" + first + "\n")
    with pytest.raises(YamlError, match="duplicate key"):
        load_rules(tmp_path / "r.yaml")


# ----------------------------------------------------------------------------- locks, leftovers, modes


def test_a_second_writer_is_refused_naming_the_holder_or_waits(tmp_path):
    import subprocess
    import sys

    holder = subprocess.Popen([sys.executable, "-c", (
        "import sys, time; from robotio.lock import StoreLock\n"
        f"l = StoreLock({str(tmp_path / '.lock')!r}, 'x').acquire(); print('held', flush=True); time.sleep(1.5)")],
        stdout=subprocess.PIPE, text=True)
    assert holder.stdout.readline().strip() == "held"
    with pytest.raises(StoreLocked, match=f"being written by process {holder.pid}"):
        StoreLock(tmp_path / ".lock", "the store").acquire()
    with StoreLock(tmp_path / ".lock", "the store", wait=True) as lock:  # waits for it to exit
        assert lock.held and holder.wait(timeout=10) == 0


def test_leftovers_of_dead_writers_go_and_live_ones_stay(tmp_path):
    dead = tmp_path / ".m.npz.999999999.abcdefgh.tmp"
    live = tmp_path / f".m.npz.{os.getpid()}.abcdefgh.tmp"
    other = tmp_path / ".notes.tmp"
    for p in (dead, live, other):
        p.write_text("x")
    assert remove_leftovers(tmp_path) == [dead]
    assert live.exists() and other.exists()


def test_written_files_respect_the_umask(tmp_path):
    old = os.umask(0o022)
    try:
        atomic_write_text(tmp_path / "a.txt", "x")
        assert (tmp_path / "a.txt").stat().st_mode & 0o777 == 0o644
        os.umask(0o077)
        atomic_write_text(tmp_path / "b.txt", "x")
        assert (tmp_path / "b.txt").stat().st_mode & 0o777 == 0o600
        (tmp_path / "a.txt").chmod(0o640)
        atomic_write_text(tmp_path / "a.txt", "y")  # a rewrite keeps the file's own mode
        assert (tmp_path / "a.txt").stat().st_mode & 0o777 == 0o640
    finally:
        os.umask(old)
