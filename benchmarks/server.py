"""The robot's server under load (issue 17). Prints its figures; the last line is JSON.

50 WebSocket clients (``--clients``) each send 100 tutor turns (``--turns``) as fast
as their answers come, all to the one shared robot session, on a server bound to
127.0.0.1 (traffic to the loopback address only; bounded in count and in time,
``--timeout``). The robot's views are cached features: real CNN features of a few
embedded-world objects, computed once and kept in ``.cache/`` (``--synthetic``: random
rows, no CNN). Every 25th turn of the run is ``next`` (a new object, classified
by the LB-SOINN). Checks: no error; no lost log line (every client saw every line
the server's log committed, in order, and the log has one tutor line per turn).
Reports p50/p99 turn latency (send to answer) and turns/s, beside the CPU model.
Target: p99 under 50 ms.

Run: .venv/bin/python benchmarks/server.py [--clients 50] [--turns 100]
"""

from __future__ import annotations

import argparse
import asyncio
import json
import multiprocessing as mp
import socket
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from dialogue.experiment import cpu_model  # noqa: E402

OBJECTS = ("apple_1", "lime_1", "coffee_mug_1", "banana_1", "stapler_1", "bowl_1", "lemon_1", "peach_1")
TURNS = ("this is {}", "yes", "no, it's {}", "what is this?", "good job", "it's {}")


def cached_features(objects, synthetic: bool) -> tuple[dict, dict]:
    from vision.datasets.synthetic import OnDemandWorld

    world = OnDemandWorld(per_object=30)
    categories = {name: world.category_of(name) for name in objects}
    if synthetic:
        rng = np.random.default_rng(0)
        centres = {c: rng.normal(0, 1, 1280) for c in set(categories.values())}
        return {n: (centres[categories[n]] + rng.normal(0, 0.2, (30, 1280))).astype(np.float32)
                for n in objects}, categories
    cache = ROOT / ".cache" / "benchmark-server-features.npz"
    if cache.exists():
        with np.load(cache) as data:
            if all(n in data.files for n in objects):
                return {n: data[n] for n in objects}, categories
    from vision.eyes import Eyes

    eyes = Eyes()
    rows = {n: eyes.see(world.views(n)).rows for n in objects}
    cache.parent.mkdir(parents=True, exist_ok=True)
    np.savez(cache, **rows)
    return rows, categories


def run_server(port: int, folder: str, synthetic: bool, ready) -> None:
    import uvicorn

    from dialogue.config import Config
    from dialogue.frontends import FeatureWorld, open_tour
    from dialogue.server import Hub, Limits, create_app
    from vision.eyes import Eyes

    rows, categories = cached_features(OBJECTS, synthetic)
    world = FeatureWorld(rows, categories, tag="bench-features")
    order = [OBJECTS[i % len(OBJECTS)] for i in range(len(OBJECTS))]
    tour = open_tour(Config(), folder, objects=order * 40, world=world, eyes=Eyes(seed=0))
    hub = Hub(tour)
    limits = Limits(rate=1000.0, burst=2000, ws_rate=200.0, ws_burst=400)
    ready.set()
    uvicorn.run(create_app(hub, limits=limits), host="127.0.0.1", port=port, log_level="error",
                ws_per_message_deflate=False)


async def client(index: int, port: int, turns: int, every_next: int, counter: list, results: dict) -> None:
    import websockets

    latencies: list[float] = []
    nexts: list[float] = []
    errors: list[str] = []
    seq = None
    lines = 0
    gaps = 0
    async with websockets.connect(f"ws://127.0.0.1:{port}/v1/ws", max_size=None, compression=None) as ws:
        hello = json.loads(await ws.recv())
        seq = hello["state"]["seq"]
        for t in range(turns):
            n = counter[0]
            counter[0] += 1
            is_next = n % every_next == every_next - 1
            obj = hello["state"]["object"]["id"].rsplit("_", 1)[0].replace("_", " ") if hello["state"]["object"] \
                else "apple"
            message = {"type": "next", "id": t} if is_next else \
                {"type": "turn", "id": t, "text": TURNS[(index + t) % len(TURNS)].format("a " + obj)}
            started = time.perf_counter()
            await ws.send(json.dumps(message))
            while True:
                msg = json.loads(await ws.recv())
                if msg["type"] == "log":
                    if msg["since"] != seq:
                        gaps += 1
                    seq = msg["seq"]
                    lines += len(msg["lines"])
                    hello["state"] = msg["state"]
                    continue
                if msg.get("id") == t:
                    break
            (nexts if is_next else latencies).append(time.perf_counter() - started)
            if msg["type"] == "error":
                errors.append(f"{msg['status']} {msg['detail']}")
        # read what is still in flight for a moment: the pushes of others' last turns
        try:
            while True:
                msg = json.loads(await asyncio.wait_for(ws.recv(), timeout=1.0))
                if msg["type"] == "log":
                    if msg["since"] != seq:
                        gaps += 1
                    seq = msg["seq"]
                    lines += len(msg["lines"])
        except TimeoutError:
            pass
    results[index] = {"latencies": latencies, "nexts": nexts, "errors": errors, "seq": seq, "lines": lines,
                      "gaps": gaps}


async def load(port: int, clients: int, turns: int, every_next: int, timeout: float) -> tuple[dict, float]:
    results: dict = {}
    counter = [0]
    started = time.perf_counter()
    await asyncio.wait_for(asyncio.gather(*(client(i, port, turns, every_next, counter, results)
                                            for i in range(clients))), timeout)
    return results, time.perf_counter() - started


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def main() -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--clients", type=int, default=50)
    parser.add_argument("--turns", type=int, default=100)
    parser.add_argument("--next-every", type=int, default=25)
    parser.add_argument("--timeout", type=float, default=300.0, help="the whole load's limit (s)")
    parser.add_argument("--synthetic", action="store_true", help="random feature rows instead of CNN features")
    args = parser.parse_args()
    if args.clients * args.turns > 20000:
        parser.error("at most 20000 turns in all")
    import httpx

    cached_features(OBJECTS, args.synthetic)  # the CNN runs here, once, not under load
    folder = tempfile.mkdtemp(prefix="bench-server-")
    port = free_port()
    ctx = mp.get_context("spawn")
    ready = ctx.Event()
    server = ctx.Process(target=run_server, args=(port, folder, args.synthetic, ready), daemon=True)
    server.start()
    try:
        ready.wait(120)
        for _ in range(200):
            try:
                start = httpx.get(f"http://127.0.0.1:{port}/v1/state", timeout=2).json()
                break
            except httpx.HTTPError:
                time.sleep(0.1)
        results, wall = asyncio.run(load(port, args.clients, args.turns, args.next_every, args.timeout))
        log = httpx.get(f"http://127.0.0.1:{port}/v1/log", params={"since": start["seq"]}, timeout=30).json()
    finally:
        server.terminate()
        server.join(10)
    lat = np.array([x for r in results.values() for x in r["latencies"]]) * 1000
    nxt = np.array([x for r in results.values() for x in r["nexts"]]) * 1000
    errors = [e for r in results.values() for e in r["errors"]]
    tutor_lines = sum(1 for line in log["lines"] if line.get("speaker") == "T")
    expected_tutor = len(lat)
    lost = [i for i, r in results.items() if r["seq"] != log["seq"] or r["gaps"] or r["lines"] != len(log["lines"])]
    figures = {
        "cpu": cpu_model(), "clients": args.clients, "turns_per_client": args.turns,
        "turns": int(len(lat)), "nexts": int(len(nxt)), "wall_s": round(wall, 2),
        "turns_per_s": round((len(lat) + len(nxt)) / wall, 1),
        "turn_p50_ms": round(float(np.percentile(lat, 50)), 2), "turn_p99_ms": round(float(np.percentile(lat, 99)), 2),
        "turn_max_ms": round(float(lat.max()), 2),
        "next_p50_ms": round(float(np.percentile(nxt, 50)), 2) if len(nxt) else None,
        "next_p99_ms": round(float(np.percentile(nxt, 99)), 2) if len(nxt) else None,
        "errors": len(errors), "log_lines": len(log["lines"]), "tutor_lines": tutor_lines,
        "lost_lines": int(expected_tutor - tutor_lines) + len(lost), "features": "synthetic" if args.synthetic else "cnn",
        "target_p99_ms": 50.0,
    }
    print(f"CPU: {figures['cpu']}")
    print(f"{args.clients} WebSocket clients x {args.turns} turns on one shared session (127.0.0.1): "
          f"{figures['turns']} turns + {figures['nexts']} next in {wall:.1f} s ({figures['turns_per_s']} steps/s)")
    print(f"turn latency p50 {figures['turn_p50_ms']} ms, p99 {figures['turn_p99_ms']} ms (target < 50), "
          f"max {figures['turn_max_ms']} ms; next p50 {figures['next_p50_ms']} ms, p99 {figures['next_p99_ms']} ms")
    print(f"errors {len(errors)}{': ' + errors[0] if errors else ''}; log lines {len(log['lines'])}, "
          f"tutor lines {tutor_lines} for {expected_tutor} turns; clients that missed a line: {len(lost)}")
    print(json.dumps(figures))
    return figures


if __name__ == "__main__":
    main()
