"""The chat's responsiveness (issue 12). Prints its figures beside the CPU model; the last line is JSON.

* **first object on screen**: seconds from starting ``python chat.py`` (a pipe, 30 views per
  object) to the robot's first turn about the first object, on a fresh install (an empty feature
  cache and an empty numba cache: the CNN runs, the memory's kernels are not compiled yet) and
  again with the features cached. Target: under 10 s.
* **tutor turn latency**: the chat's :meth:`chatui.app.Chat.handle` for a tutor line (NLU, the
  robot's turn, learning the views when the label settles, saving the session with fsync), the
  object's features cached, the simulated tutor's words, over a tour of ``--objects`` objects.
  Target: p99 under 50 ms. Moving on to the next object (rendering it, its cached features,
  classifying) is timed apart: that is the robot looking, not answering.

Run: .venv/bin/python benchmarks/chat.py [--objects 16] [--skip-cold]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


def cpu_model() -> str:
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True, timeout=10).stdout
    except OSError:
        return "unknown"
    model = next((line.split(":", 1)[1].strip() for line in out.splitlines() if line.startswith("Model name")),
                 "unknown")
    return f"{model}, {os.cpu_count()} cores"


def first_object(folder: Path) -> float:
    """Seconds from the chat's start to its first robot turn, with the feature and numba caches in
    ``folder`` (empty on the first call: a fresh install)."""
    with tempfile.TemporaryDirectory() as tmp:
        (folder / "fresh.yaml").write_text(f"paths:\n  cache: {folder / 'cache'}\n")
        env = dict(os.environ, NUMBA_CACHE_DIR=str(folder / "numba"))
        command = [sys.executable, str(ROOT / "chat.py"), "--memory", str(Path(tmp) / "memory"),
                   "--config", str(folder / "fresh.yaml")]
        started = time.perf_counter()
        process = subprocess.Popen(command, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                                   text=True, env=env, cwd=ROOT)
        seconds = None
        for line in process.stdout:
            if line.startswith("L: ") or line.startswith("[classified"):
                seconds = time.perf_counter() - started
                break
        time.sleep(8)  # let the background warm-up finish writing the numba cache
        process.stdin.close()
        process.kill()
        process.wait()
        if seconds is None:
            raise RuntimeError("the chat never spoke")
        return seconds


def fsync_ms(folder: Path, repeats: int = 20) -> float:
    """The median cost of writing 1 KB and fsyncing it, where the benchmark's session lives."""
    path = folder / "probe"
    times = []
    with open(path, "wb") as fh:
        for _ in range(repeats):
            t0 = time.perf_counter()
            fh.write(b"x" * 1024)
            fh.flush()
            os.fsync(fh.fileno())
            times.append(time.perf_counter() - t0)
    path.unlink()
    return float(np.median(times) * 1000)


def turn_latency(objects: int) -> dict:
    from chatui.app import Chat, PlainOutput
    from chatui.worlds import EmbeddedWorld, Looker, warm_memory
    from dialogue.config import Config
    from dialogue.robot import load_robot
    from dialogue.session import RobotSession
    from dialogue.simulator import TutorSimulator
    from vision.eyes import Eyes

    config = Config()
    world = EmbeddedWorld(config.dataset.world_seed, 30, config.paths.resolve("data"))
    instances = list(world.instances)
    order = [instances[i] for i in np.random.default_rng(config.seed).permutation(len(instances))][:objects]
    seer = Eyes(config.soinn, config.features, seed=0, cache=config.paths.resolve("cache"))
    looker = Looker(seer, keep=objects + 2)
    sink = open(os.devnull, "w")  # noqa: SIM115
    chat = Chat(world, order, looker, PlainOutput(stream=sink, progress_stream=sink), folder=Path("."))
    started = time.perf_counter()
    for name in order:  # the features once (cached for the next run)
        looker.see(name, chat._loader(name)).result()
    prepare = time.perf_counter() - started
    warm_memory(config.soinn)
    tutor = TutorSimulator.from_config(config)
    rng = np.random.default_rng(0)
    turns, learning, arrivals = [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        robot = load_robot(Eyes(config.soinn, config.features, seed=0), config)
        with RobotSession(tmp, robot, views_of=chat.views_of, load_perceiver=Eyes.load) as session:
            chat.folder = Path(tmp)
            chat.attach(session)
            chat.start()
            while robot.current is not None:
                state = robot.state
                truth = world.category_of(state.object_id)
                if state.finished or robot.current.turns >= config.dialogue.max_turns:
                    t0 = time.perf_counter()
                    chat.handle("/next")
                    arrivals.append(time.perf_counter() - t0)
                    if chat.next_name() is None and (robot.current is None or robot.state.finished):
                        break
                    continue
                _, words, _ = tutor.respond(state.history, {"obj": truth}, rng)
                version = robot.memory_version
                t0 = time.perf_counter()
                chat.handle(words or "I don't know")
                seconds = time.perf_counter() - t0
                (learning if robot.memory_version != version else turns).append(seconds)
            summary = robot.summary()
    looker.close()
    both = np.array(turns + learning) * 1000
    return {"objects": objects, "tutor_turns": len(both), "features_seconds": round(prepare, 1),
            "turn_ms_p50": round(float(np.percentile(both, 50)), 1), "turn_ms_p99": round(float(np.percentile(both, 99)), 1),
            "turn_ms_max": round(float(both.max()), 1),
            "learning_turns": len(learning), "learning_turn_ms_p99": round(float(np.percentile(np.array(learning) * 1000, 99)), 1)
            if learning else None,
            "next_object_s_p50": round(float(np.percentile(arrivals, 50)), 2) if arrivals else None,
            "labels_known": len(summary["labels"]), "memory_nodes": summary["nodes"], "cost": summary["cost"]}


def main() -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--objects", type=int, default=16)
    parser.add_argument("--skip-cold", action="store_true", help="skip the fresh-install start (it recomputes features)")
    args = parser.parse_args()
    cpu = cpu_model()
    figures: dict = {"cpu": cpu}
    print(f"CPU: {cpu}")
    if not args.skip_cold:
        with tempfile.TemporaryDirectory() as caches:
            figures["first_object_s_fresh"] = round(first_object(Path(caches)), 2)
            print(f"first object on screen, fresh install (empty feature and numba caches): "
                  f"{figures['first_object_s_fresh']:.2f} s (target < 10 s)  [{cpu}]")
            figures["first_object_s_cached"] = round(first_object(Path(caches)), 2)
            print(f"first object on screen, second start (its features cached): "
                  f"{figures['first_object_s_cached']:.2f} s  [{cpu}]")
    with tempfile.TemporaryDirectory() as tmp:
        figures["fsync_ms"] = round(fsync_ms(Path(tmp)), 2)
    print(f"one 1 KB write + fsync on this disk: {figures['fsync_ms']} ms (a saved turn makes up to 5)")
    latency = turn_latency(args.objects)
    figures.update(latency)
    real_fsync = os.fsync
    os.fsync = lambda fd: None  # the same tour with the disk's durability taken out: the compute alone
    try:
        compute = turn_latency(args.objects)
    finally:
        os.fsync = real_fsync
    figures["no_fsync"] = {k: compute[k] for k in ("turn_ms_p50", "turn_ms_p99", "turn_ms_max", "learning_turn_ms_p99")}
    print(f"tutor turns through Chat.handle, cached features, {latency['tutor_turns']} turns over "
          f"{latency['objects']} objects: p50 {latency['turn_ms_p50']} ms, p99 {latency['turn_ms_p99']} ms, "
          f"max {latency['turn_ms_max']} ms (target p99 < 50 ms); turns that learned: {latency['learning_turns']} "
          f"(p99 {latency['learning_turn_ms_p99']} ms)  [{cpu}]")
    print(f"the same without fsync (compute only): p50 {compute['turn_ms_p50']} ms, p99 {compute['turn_ms_p99']} ms, "
          f"max {compute['turn_ms_max']} ms")
    print(f"moving on to the next object (render 30 views, cached features, classify): p50 "
          f"{latency['next_object_s_p50']} s")
    print(json.dumps(figures))
    return figures


if __name__ == "__main__":
    main()
