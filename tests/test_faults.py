"""Issue 16, item 9: SIGKILL at many points in every writer; the previous or the new state always loads.

Each writer runs in a forked child that commits numbered states in a loop; the parent
kills it with SIGKILL after a random delay, then loads the store: it must load, hold
exactly one state that was committed (never a mixture), and the next writer must clean
up what the killed one left. The default run samples a few kills per writer; the slow
variant (``-m slow``) makes 25 per writer. Each prints "N kills, 0 corrupt".
"""

from __future__ import annotations

import json
import os
import signal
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


WRITERS = {"checkpoint": (_checkpoint, 0.01, 0.15), "memory": (_memory, 0.2, 1.2),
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
