"""Issue 16, item 9: SIGKILL at many points in every writer; the previous or the new state always loads.

Each writer runs in a forked child that commits numbered states in a loop; the parent
kills it with SIGKILL after a random delay, then loads the store: it must load, hold
exactly one state that was committed (never a mixture), and the next writer must clean
up what the killed one left. The default run samples a few kills per writer; the slow
variant (``-m slow``) makes 25 per writer. Each prints "N kills, 0 corrupt".

The checkpoint is also killed the way a user's run dies: the real ``python -m dialogue
train`` in its own process, SIGKILLed at start-up, inside the checkpoint's atomic write,
between the checkpoint and the exports, inside an export and mid-episode, each run
resuming the last one's checkpoint; every checkpoint left is one committed state (its
curve the uninterrupted run's first episodes), and the last ``--resume`` ends on exactly
the uninterrupted run's tables (slow: each process loads torch, 3-5 s).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from robotio.atomic import FormatError, read_versioned_json, write_versioned_json


def _kill_during(work, delay: float) -> None:
    """Fork, run ``work()`` in the child, SIGKILL it after ``delay`` seconds."""
    pid = os.fork()
    if pid == 0:  # pragma: no cover - the child
        try:
            work()
        finally:
            os._exit(0)
    time.sleep(delay)
    os.kill(pid, signal.SIGKILL)
    os.waitpid(pid, 0)


# --- the writers: (write forever, check what is there) ------------------------------------------


def _checkpoint(folder):
    path = folder / "checkpoint.json"

    def work():
        n = 0
        while True:
            n += 1
            write_versioned_json(path, "fault-checkpoint", 1, {"episodes": n, "curve": list(range(n)),
                                                                  "tables": {"q": [n] * 200}})

    def check():
        if not path.exists():
            return True
        doc = read_versioned_json(path, "fault-checkpoint", {1})
        n = doc["episodes"]
        return doc["curve"] == list(range(n)) and doc["tables"]["q"] == [n] * 200

    return work, check


def _memory(folder):
    from vision.eyes import Eyes, Features

    path = folder / "eyes.npz"
    rng = np.random.default_rng(0)
    rows = {label: (rng.normal(size=(6, 8)) + 5 * i).astype(np.float32) for i, label in enumerate("abcdef")}
    # LB-SOINN's compiled kernels load on first use (about 1.5 s): load them here, once, so
    # each forked writer starts saving at once instead of being killed while loading them
    Eyes().learn(Features(rows["a"]), "a")

    def work():
        eyes = Eyes.load(path) if path.exists() else Eyes()
        for label in ("abcdef" * 100)[len(eyes.lessons):]:
            eyes.learn(Features(rows[label]), label)
            eyes.save(path)

    def check():
        if not path.exists():
            return True
        eyes = Eyes.load(path)
        labels = [x.label for x in eyes.lessons]
        return labels == list(("abcdef" * 100)[: len(labels)]) and sorted(eyes.classes_) == sorted(set(labels))

    return work, check


def _cache(folder):
    from vision.cache import FeatureCache

    def rows_of(keys):
        return np.array([[int(k[1:]) + j for j in range(4)] for k in keys], np.float32)

    def work():
        cache = FeatureCache(folder, "ns")
        for start in range(0, 100000, 10):
            keys = [f"k{i}" for i in range(start, start + 10)]
            cache.put(keys, rows_of(keys))

    def check():
        cache = FeatureCache(folder, "ns")
        keys = [k for k in (f"k{i}" for i in range(20000)) if k in cache]
        if not keys:
            return True
        got, missing = cache.get(keys)
        return not missing and np.array_equal(got, rows_of(keys))

    return work, check


def _session(folder):
    from stub_perception import CentroidPerceiver

    from dialogue.acts import parse_acts
    from dialogue.config import PROJECT_ROOT
    from dialogue.manager import DialogueManager
    from dialogue.perception import Perception
    from dialogue.policies.rules import load_rules
    from dialogue.robot import Robot
    from dialogue.session import RobotSession

    rules = load_rules(PROJECT_ROOT / "policies" / "rules.yaml")

    def make():
        return Robot(DialogueManager(rules), CentroidPerceiver())

    def work():
        with RobotSession(folder / "s", make()) as session:
            for i in range(100000):
                session.begin(Perception("lemon", 0.7), f"o{i}")
                session.hear(parse_acts("reject(); inform(obj=lime)"))

    def check():
        with RobotSession(folder / "s", make()) as session:
            log = session.log()
            return all(isinstance(line, dict) for line in log)

    return work, check


def _world(folder):
    from vision.datasets.synthetic import WorldSpec, generate_world, world_matches

    spec = WorldSpec(seed=1, categories=("apple", "lime"), instances=1, frames=3)
    out = folder / "w"

    def work():
        while True:
            generate_world(out, spec, workers=1, replace=True)

    def check():
        if out.exists() and not world_matches(out, spec):
            return False  # a half world that looks like one
        generate_world(out, spec, workers=1, replace=True, reuse=True)  # the next run: cleans, reuses
        leftovers = [p.name for p in folder.iterdir() if p.name.startswith(".w.") and p.name != ".w.lock"]
        return world_matches(out, spec) and not leftovers

    return work, check


WRITERS = {"checkpoint": (_checkpoint, 0.01, 0.15), "memory": (_memory, 0.05, 0.4),
           "feature cache": (_cache, 0.01, 0.15), "session": (_session, 0.05, 0.4),
           "world": (_world, 0.05, 0.5)}


def _sweep(tmp_path, name, kills, seed=0):
    make, low, high = WRITERS[name]
    folder = tmp_path / name.replace(" ", "_")
    folder.mkdir()
    work, check = make(folder)
    rng = np.random.default_rng(seed)
    corrupt = 0
    for _ in range(kills):
        _kill_during(work, float(rng.uniform(low, high)))
        try:
            ok = check()
        except (FormatError, ValueError, OSError, json.JSONDecodeError) as exc:
            print(f"{name}: {exc}")
            ok = False
        corrupt += not ok
    if name == "memory":
        from vision.eyes import Eyes

        assert len(Eyes.load(folder / "eyes.npz").lessons) > 0  # the kills fell between commits too
    print(f"{name}: {kills} kills, {corrupt} corrupt")
    return corrupt


@pytest.mark.parametrize("name", list(WRITERS))
def test_sigkill_sample_never_corrupts(tmp_path, name, capsys):
    kills = 2 if name in ("world", "session", "memory") else 4
    assert _sweep(tmp_path, name, kills) == 0


@pytest.mark.slow
@pytest.mark.parametrize("name", list(WRITERS))
def test_sigkill_sweep_never_corrupts(tmp_path, name, capsys):
    corrupt = _sweep(tmp_path, name, 25, seed=1)
    with capsys.disabled():
        print(f"\n{name}: 25 kills, {corrupt} corrupt")
    assert corrupt == 0


# --- the whole train process: SIGKILL at chosen points, then --resume ---------------------------

TRAIN_CONFIG = """\
protocol: {{train_classes: 3, train_instances: 6, train_bin_size: 4, test_classes: 3, test_instances: 6,
           test_bin_size: 3, folds: 1, repeats: 2}}
dataset: {{images_per_object: 8}}
features: {{image_size: 32, threads: 1, batch_size: 16}}
paths: {{cache: {cache}}}
"""
TRAIN_EPISODES = 40
#: Where a run is killed: at start-up, inside the checkpoint's atomic write, between the
#: checkpoint and the exports, inside an export's write, in the middle of an episode.
KILL_POINTS = ("start-up", "checkpoint write", "after checkpoint", "export write", "mid-episode")


@pytest.fixture(scope="module")
def train_world(tmp_path_factory):
    """A world of 3 categories x 2 instances (9 views each) and a config that trains on it in
    about 0.1 s per episode; the reference run, uninterrupted, is made once."""
    from vision.datasets.synthetic import WorldSpec, generate_world

    root = tmp_path_factory.mktemp("train")
    generate_world(root / "world", WorldSpec(seed=0, categories=("apple", "banana", "lime"), instances=2, frames=3),
                   workers=1)
    (root / "config.yaml").write_text(TRAIN_CONFIG.format(cache=root / "cache"))
    reference = root / "reference"
    done = subprocess.run(_train_command(root, reference), capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    return root


def _train_command(root, out, resume=False):
    return [sys.executable, "-m", "dialogue", "--config", str(root / "config.yaml"), "train",
            "--dataset", str(root / "world"), "--episodes", str(TRAIN_EPISODES), "--seed", "3",
            "--checkpoint-every", "1", "--no-progress", "--out", str(out), *(["--resume"] if resume else [])]


def _inode(path):
    try:
        return os.stat(path).st_ino
    except FileNotFoundError:
        return None


def _temporary(out, name):
    return any(n.startswith(f".{name}.") and n.endswith(".tmp") for n in os.listdir(out)) if out.is_dir() else False


def _kill_train_at(command, out, point, rng) -> bool:
    """Run ``command`` and SIGKILL it at ``point``; False if it ended before getting there."""
    proc = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    start, first = time.monotonic(), _inode(out / "checkpoint.json")
    delay = float(rng.uniform(0.3, 2.5))  # start-up: importing, reading the cached features
    trained = False  # this process has written a checkpoint
    try:
        while proc.poll() is None:
            if time.monotonic() - start > 300:
                raise AssertionError(f"train did not reach {point} in 300 s")
            trained = trained or _inode(out / "checkpoint.json") != first
            hit = {
                "start-up": time.monotonic() - start > delay,
                "checkpoint write": _temporary(out, "checkpoint.json"),
                "after checkpoint": trained,
                "export write": trained and any(_temporary(out, n) for n in ("dialogue.json", "training.csv")),
                "mid-episode": trained,
            }[point]
            if hit:
                if point == "mid-episode":
                    time.sleep(float(rng.uniform(0.0, 0.08)))
                proc.send_signal(signal.SIGKILL)
                proc.wait()
                return True
            time.sleep(0.0003)
        return False
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def _run_state(out):
    """(checkpoint document or None, training.csv lines or None): both must read whole."""
    from dialogue.commands.train import CHECKPOINT_FORMAT

    doc = read_versioned_json(out / "checkpoint.json", CHECKPOINT_FORMAT, {1}) if (out / "checkpoint.json").exists() \
        else None
    for name in ("dialogue.json", "threshold.json"):
        if (out / name).exists():
            json.loads((out / name).read_text())
    csv = (out / "training.csv").read_text().splitlines() if (out / "training.csv").exists() else None
    return doc, csv


def _tables(folder):
    return {name: {k: v for k, v in json.loads((folder / name).read_text()).items() if k != "trained"}
            for name in ("dialogue.json", "threshold.json")} | {"csv": (folder / "training.csv").read_text()}


def _train_kills(root, out, points, seed) -> tuple[int, int, int]:
    """Kill a train run at each of ``points`` in turn (each run resuming the last one's
    checkpoint), then let a last --resume finish; (kills made, of them inside an atomic
    write (its temporary file left behind), corrupt states seen)."""
    reference, reference_csv = _run_state(root / "reference")
    curve = reference["state"]["curve"]
    rng = np.random.default_rng(seed)
    kills = in_write = corrupt = done_before = 0
    for point in points:
        resume = (out / "checkpoint.json").exists()
        left = {n for n in os.listdir(out) if n.endswith(".tmp")} if out.is_dir() else set()
        if not _kill_train_at(_train_command(root, out, resume), out, point, rng):
            break  # it finished first: nothing left to kill
        kills += 1
        in_write += bool({n for n in os.listdir(out) if n.endswith(".tmp")} - left)
        try:
            doc, csv = _run_state(out)
        except (FormatError, ValueError, OSError) as exc:
            print(f"train, killed at {point}: {exc}")
            corrupt += 1
            continue
        done = 0 if doc is None else doc["episodes"]
        # one committed state: the tables' episode count, its curve and the uninterrupted run's
        # first episodes agree; nothing committed is lost; the exports are whole (maybe one behind)
        ok = done >= done_before and (doc is None or (doc["state"]["episodes"] == done
                                                       and doc["state"]["curve"] == curve[:done]))
        ok = ok and (csv is None or (csv == reference_csv[:len(csv)] and len(csv) - 1 <= done))
        if not ok:
            print(f"train, killed at {point}: checkpoint of {done} episodes does not match the uninterrupted run")
        corrupt += not ok
        done_before = done
    finish = subprocess.run(_train_command(root, out, (out / "checkpoint.json").exists()),
                            capture_output=True, text=True, timeout=300)
    assert finish.returncode == 0, finish.stderr
    assert _tables(out) == _tables(root / "reference"), "killed and resumed differs from the uninterrupted run"
    assert _run_state(out)[0]["state"] == reference["state"]
    assert not [n for n in os.listdir(out) if n.endswith(".tmp")], "leftovers of the killed runs remain"
    return kills, in_write, corrupt


@pytest.mark.slow
def test_train_process_killed_at_every_point_resumes_to_the_uninterrupted_result(train_world, tmp_path, capsys):
    points = [p for p in KILL_POINTS for _ in range(2)]
    kills, in_write, corrupt = _train_kills(train_world, tmp_path / "run", points, seed=4)
    with capsys.disabled():
        print(f"\ntrain process: {kills} kills ({in_write} inside an atomic write), {corrupt} corrupt")
    assert kills == len(points) and corrupt == 0 and in_write > 0
