"""The robot's server under load (issue 17). Prints its figures; the last line is JSON.

50 WebSocket clients (``--clients``) each send 100 tutor turns (``--turns``) as fast
as their answers come (``--think-ms``: a pause before each turn instead, drawn from an
exponential of that mean, for a tutor's pace), all to the one shared robot session, on
a server bound to 127.0.0.1 (traffic to the loopback address only). Bounded in count
(at most 20000 turns) and in time (``--timeout``: the load is stopped there and the
figures of what was done are printed, marked ``"complete": false``). The robot's views
are cached features: real CNN features of a few embedded-world objects, computed once
and kept in ``.cache/`` (``--synthetic``: random rows, no CNN). Every 25th turn of the run
is ``next`` (a new object, classified by the LB-SOINN). A turn names the object its
client last saw; one that another client's ``next`` overtook is refused (409) and said
again about the new object, its latency counted from the first try ("retries").
Checks: no error; no lost log line (every client saw every line the server's log
committed, in order, and the log has one tutor line per turn). Reports p50/p99 turn
latency (send to answer) and steps/s, beside the CPU model. Target: p99 under 50 ms.

How it measures: the server runs in its own process, set up as ``python -m dialogue
serve`` sets it up (:func:`dialogue.server.settle`); the fifty clients share one asyncio
loop in this process, and take as little of the CPU as they can: uvloop, their garbage
collector frozen, websockets' sans-I/O protocol on bare asyncio transports (the library's
asyncio client cost several times more per message), and a push, the same bytes to every
client, is parsed once for all (fifty tablets would each parse it on their own CPU; the
server still sends it fifty times). The timed turns start once every client is connected
and has had one untimed turn answered (a warm-up round, reported apart: the connections'
and the server's first use of each code path). On one machine both sides still share its cores, so beside
the clients' latency it reports the server's share of each step (the message handed to
the app to the reply handed to its connection, timed in the server), the CPU seconds
each side spent during the load, the load average before and after (the machine's other
work), and where a batch's time went (queued, work, commit until on disk, delivery).
With no pause between turns the load is closed: each client waits for its answer, so the
latency is about clients / steps-per-second, a figure of throughput as much as of delay.

Run: .venv/bin/python benchmarks/server.py [--clients 50] [--turns 100] [--think-ms 0]
"""

from __future__ import annotations

import argparse
import asyncio
import gc
import json
import multiprocessing as mp
import os
import shutil
import socket
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from websockets.client import ClientProtocol  # the server extra's, as the server's own
from websockets.frames import Opcode
from websockets.http11 import Response
from websockets.protocol import State
from websockets.uri import parse_uri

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


def run_server(port: int, folder: str, synthetic: bool, loop: str, ready, load_on, dump_now) -> None:
    import uvicorn

    from dialogue.config import Config
    from dialogue.frontends import FeatureWorld, open_tour
    from dialogue.server import Hub, Limits, create_app, settle
    from vision.eyes import Eyes

    rows, categories = cached_features(OBJECTS, synthetic)
    world = FeatureWorld(rows, categories, tag="bench-features")
    order = [OBJECTS[i % len(OBJECTS)] for i in range(len(OBJECTS))]
    config = Config()  # the shipped settings: server.lessons_behind, checkpoint_idle_s, gather_ms
    tour = open_tour(config, folder, objects=order * 40, world=world, eyes=Eyes(seed=0),
                     lessons_behind=config.server.lessons_behind)
    hub = Hub.from_config(tour, config.server)
    limits = Limits(rate=1000.0, burst=2000, ws_rate=200.0, ws_burst=400)
    app = create_app(hub, limits=limits)
    settle(hub)  # as `python -m dialogue serve` does
    ready.set()

    pauses: list[tuple[int, float]] = []  # the garbage collector's, during the load: (generation, seconds)

    def timed(phase: str, info: dict, began=[0.0]) -> None:  # noqa: B006 - the start's time, kept between calls
        if phase == "start":
            began[0] = time.perf_counter()
        elif load_on.is_set():
            pauses.append((info["generation"], time.perf_counter() - began[0]))

    gc.callbacks.append(timed)

    def dump() -> None:  # the server's side of the load, written when it is over
        load_on.wait()
        cpu, batches, served = _cpu_seconds(), len(hub.timings), len(hub.served)
        dump_now.wait()
        cpu = _cpu_seconds() - cpu
        timings = [[t.steps, t.queued, t.work, t.commit, t.answer, t.deliver or 0.0, t.push or 0.0, t.gather]
                   for t in list(hub.timings)[batches:]]
        Path(folder, "bench-stats.json").write_text(json.dumps({
            "timings": timings, "checkpoints": hub.checkpoints, "cpu_s": cpu, "served": list(hub.served)[served:],
            "gc": pauses}))

    threading.Thread(target=dump, daemon=True).start()
    uvicorn.run(app, host="127.0.0.1", port=port, log_level="error", loop=loop, ws_per_message_deflate=False)


def _cpu_seconds() -> float:
    """This process's CPU time so far, every thread's, user and system."""
    times = os.times()
    return times.user + times.system


def server_side(folder: str, dump_now, wait: float = 10.0) -> dict:
    """Where the server's time went: batch sizes, work and commit per batch."""
    dump_now.set()
    path = Path(folder, "bench-stats.json")
    deadline = time.time() + wait
    while not path.exists() and time.time() < deadline:
        time.sleep(0.05)
    try:
        stats = json.loads(path.read_text())
    except (OSError, ValueError):
        return {}
    t = np.array(stats["timings"]).reshape(-1, 8)
    if not len(t):
        return {}
    served = np.array(stats["served"]) * 1000
    side = {"batches": len(t), "steps_per_batch": round(float(t[:, 0].mean()), 1), "cpu_s": round(stats["cpu_s"], 2),
            "served_p50_ms": _ms(served, 50), "served_p99_ms": _ms(served, 99)}
    for column, name in enumerate(("queued", "work", "commit", "answer", "deliver", "push", "gather"), start=1):
        side[f"{name}_p50_ms"] = round(1000 * float(np.percentile(t[:, column], 50)), 2)
        side[f"{name}_p99_ms"] = round(1000 * float(np.percentile(t[:, column], 99)), 2)
        side[f"{name}_total_s"] = round(float(t[:, column].sum()), 2)
    side["idle_checkpoints"] = stats["checkpoints"]
    for generation in (0, 1, 2):  # the server's garbage collections during the load
        pauses = [seconds for g, seconds in stats["gc"] if g == generation]
        side[f"gc{generation}_count"] = len(pauses)
        side[f"gc{generation}_max_ms"] = round(1000 * max(pauses, default=0.0), 2)
        side[f"gc{generation}_total_ms"] = round(1000 * sum(pauses), 1)
    return side


class Connection(asyncio.Protocol):
    """A client's WebSocket: websockets' own protocol (its sans-I/O core: the handshake, framing,
    pings, closing) on a bare asyncio transport. The library's asyncio client spent about five
    times more of the CPU per message in its own machinery, CPU that the fifty clients take from
    the server they share the machine with; the frames are the same."""

    def __init__(self, url: str, on_message: Callable[[bytes], None]):
        self.ws = ClientProtocol(parse_uri(url), max_size=None)
        self.on_message = on_message
        self.opened = asyncio.get_running_loop().create_future()
        self.closed = asyncio.get_running_loop().create_future()
        self.transport: asyncio.Transport | None = None
        self.parts: list[bytes] = []  # a fragmented message's frames so far

    def connection_made(self, transport) -> None:
        self.transport = transport
        self.ws.send_request(self.ws.connect())
        self._write()

    def data_received(self, data: bytes) -> None:
        self.ws.receive_data(data)
        for event in self.ws.events_received():
            if isinstance(event, Response):
                if self.ws.state is State.OPEN:
                    self.opened.set_result(None)
                else:
                    self.opened.set_exception(ConnectionError(f"handshake refused: {event.status_code}"))
            elif event.opcode in (Opcode.TEXT, Opcode.BINARY, Opcode.CONT):
                self.parts.append(event.data)
                if event.fin:
                    message, self.parts = b"".join(self.parts), []
                    self.on_message(message)
        self._write()  # pongs, a close's answer

    def send(self, text: bytes) -> None:
        self.ws.send_text(text)
        self._write()

    def close(self) -> None:
        if self.ws.state is State.OPEN:
            self.ws.send_close()
            self._write()
        if self.transport is not None:
            self.transport.close()

    def _write(self) -> None:
        for chunk in self.ws.data_to_send():
            if chunk and self.transport is not None and not self.transport.is_closing():
                self.transport.write(chunk)

    def connection_lost(self, exc) -> None:
        self.ws.receive_eof()
        for future in (self.opened, self.closed):
            if not future.done():
                future.set_exception(ConnectionError(f"connection lost: {exc or 'closed by the server'}"))


async def client(index: int, port: int, turns: int, every_next: int, think_ms: float, shared: dict,
                 record: dict) -> None:
    """One tutor: ``turns`` steps, each answered before the next; what it saw goes into ``record`` as it goes."""
    import orjson

    rng = np.random.default_rng(index)
    loop = asyncio.get_running_loop()
    pending: dict[int, asyncio.Future] = {}
    hello = loop.create_future()
    view: dict = {}

    def seen(msg: dict) -> None:
        if msg["since"] != record["seq"]:
            record["gaps"] += 1
        record["seq"] = msg["seq"]
        record["lines"] += len(msg["lines"])
        view["state"] = msg["state"]

    def received(data: bytes) -> None:
        """Everything the server sends, as it comes (a page keeps its view current while the tutor thinks)."""
        last = shared["push"]
        if data == last[0]:  # the push every client was sent: read once, as fifty tablets would each on its own CPU
            msg = last[1]
        else:
            msg = orjson.loads(data)
            if msg["type"] == "log":
                shared["push"] = (data, msg)
        if msg["type"] == "log":
            seen(msg)
        elif msg["type"] == "hello" and not hello.done():
            hello.set_result(msg)
        elif msg.get("id") in pending:
            pending.pop(msg["id"]).set_result(msg)

    _, connection = await loop.create_connection(lambda: Connection(f"ws://127.0.0.1:{port}/v1/ws", received),
                                                 "127.0.0.1", port)

    async def answer(message: dict) -> dict:
        future = loop.create_future()
        pending[message["id"]] = future
        connection.send(orjson.dumps(message))
        done, _ = await asyncio.wait((future, connection.closed), return_when=asyncio.FIRST_COMPLETED)
        if future not in done:
            connection.closed.result()  # raises: the connection is gone
        return future.result()

    try:
        await connection.opened
        first = await hello
        record["seq"] = first["state"]["seq"]
        view["state"] = first["state"]
        # the load starts once every client is connected (the turns' latency, not the handshakes'),
        # after one round of untimed turns, one per client: the connections' and the server's first
        # use of each code path (its latency is reported apart, as the warm-up round's)
        await _all_at(shared, "connected")
        started = time.perf_counter()
        said = view["state"]["object"]["id"] if view["state"]["object"] else None
        warm = await answer({"type": "turn", "id": -1, "object": said, "text": "hello"})
        record["warm_up"] = time.perf_counter() - started
        if warm["type"] == "error":
            record["errors"].append(f"warm-up: {warm['status']} {warm['detail']}")
        else:
            shared["final"] = max(shared["final"], warm["seq"])
        await _all_at(shared, "warmed")

        for t in range(turns):
            if think_ms > 0:
                await asyncio.sleep(rng.exponential(think_ms / 1000.0))
            n = shared["counter"]
            shared["counter"] += 1
            is_next = n % every_next == every_next - 1
            started = time.perf_counter()
            tries = 0
            while True:
                tries += 1
                current = view["state"]["object"]
                name = current["id"] if current else None
                said = current["id"].rsplit("_", 1)[0].replace("_", " ") if current else "apple"
                message = {"type": "next", "id": t, "object": name} if is_next else \
                    {"type": "turn", "id": t, "object": name, "text": TURNS[(index + t) % len(TURNS)].format("a " + said)}
                msg = await answer(message)
                if msg["type"] == "error" and msg.get("error") == "object changed":
                    if is_next:  # another client's next already moved the robot on: done
                        msg = {"type": "reply", "seq": view["state"]["seq"]}
                        break
                    record["retries"] += 1  # the push that moved the robot on came before this answer
                    continue
                break
            (record["nexts"] if is_next else record["latencies"]).append(time.perf_counter() - started)
            if not is_next and tries == 1:
                record["at_once"].append(record["latencies"][-1])
            if msg["type"] == "error":
                record["errors"].append(f"{msg['status']} {msg['detail']}")
            else:
                shared["final"] = max(shared["final"], msg["seq"])
        record["done"] = True
        # every client stays until the last turn of all is answered, then reads up to the log's final mark
        await _all_at(shared, "finished")
        deadline = time.perf_counter() + 10.0
        while record["seq"] < shared["final"] and time.perf_counter() < deadline and not connection.closed.done():
            await asyncio.sleep(0.01)
    finally:
        connection.close()


async def _all_at(shared: dict, mark: str) -> None:
    """Wait until every client has reached ``mark``."""
    shared[mark] += 1
    if shared[mark] == shared["clients"]:
        shared[mark + "_all"].set()
        shared[mark + "_at"] = time.perf_counter()
    await shared[mark + "_all"].wait()


async def load(port: int, clients: int, turns: int, every_next: int, think_ms: float, timeout: float
               ) -> tuple[dict, float, bool]:
    """The clients' records (partial ones too), the wall time and whether the time bound stopped it."""
    shared = {"counter": 0, "final": 0, "clients": clients, "push": (b"", None)}
    for mark in ("connected", "warmed", "finished"):  # the clients' meeting points (_all_at)
        shared[mark], shared[mark + "_all"] = 0, asyncio.Event()
    records = {i: {"latencies": [], "at_once": [], "nexts": [], "errors": [], "seq": None, "lines": 0, "gaps": 0,
                   "retries": 0, "done": False, "warm_up": None} for i in range(clients)}
    started = time.perf_counter()
    tasks = [asyncio.create_task(client(i, port, turns, every_next, think_ms, shared, records[i]))
             for i in range(clients)]
    done, pending = await asyncio.wait(tasks, timeout=timeout)
    for task in pending:
        task.cancel()
    await asyncio.gather(*pending, return_exceptions=True)
    for i, task in enumerate(tasks):
        if task in done and task.exception() is not None:
            records[i]["errors"].append(f"client failed: {type(task.exception()).__name__}: {task.exception()}")
    timed_from = shared.get("warmed_at", started)  # steps/s of the timed turns only
    return records, time.perf_counter() - timed_from, bool(pending)


def _run_clients(coroutine):
    """The clients' event loop: uvloop where it is installed (the server extra), as the server's is,
    so that the fifty clients take less of the CPU they share with the server."""
    try:
        import uvloop
    except ImportError:
        return asyncio.run(coroutine)
    return uvloop.run(coroutine)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _ms(values, q):
    return round(float(np.percentile(values, q)), 2) if len(values) else None


def main() -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--clients", type=int, default=50)
    parser.add_argument("--turns", type=int, default=100)
    parser.add_argument("--next-every", type=int, default=25)
    parser.add_argument("--think-ms", type=float, default=0.0, help="mean pause before each turn (0: none)")
    parser.add_argument("--timeout", type=float, default=300.0, help="the load's limit (s): partial figures then")
    parser.add_argument("--synthetic", action="store_true", help="random feature rows instead of CNN features")
    parser.add_argument("--loop", choices=("auto", "asyncio", "uvloop"), default="auto",
                        help="the server's event loop (auto: uvloop where it is installed, as `serve` runs)")
    args = parser.parse_args()
    if args.clients * args.turns > 20000:
        parser.error("at most 20000 turns in all")
    if args.clients < 1 or args.turns < 1 or args.next_every < 2 or args.timeout <= 0 or args.think_ms < 0:
        parser.error("--clients and --turns at least 1, --next-every at least 2, --timeout above 0")
    import httpx

    cached_features(OBJECTS, args.synthetic)  # the CNN runs here, once, not under load
    folder = tempfile.mkdtemp(prefix="bench-server-")
    port = free_port()
    ctx = mp.get_context("spawn")
    ready, load_on, dump_now = ctx.Event(), ctx.Event(), ctx.Event()
    server = ctx.Process(target=run_server, args=(port, folder, args.synthetic, args.loop, ready, load_on, dump_now), daemon=True)
    server.start()
    log = {"lines": [], "seq": None}
    side: dict = {}
    clients_cpu = 0.0
    load_average = (os.getloadavg()[0], 0.0)
    try:
        if not ready.wait(120):
            raise SystemExit("the server did not start within 120 s")
        for _ in range(200):
            try:
                start = httpx.get(f"http://127.0.0.1:{port}/v1/state", timeout=2).json()
                break
            except httpx.HTTPError:
                time.sleep(0.1)
        # warm-up, not timed: the first lesson and classification compile the memory's kernels
        warm = time.perf_counter()
        first = start["object"]["id"]
        httpx.post(f"http://127.0.0.1:{port}/v1/turn", json={"text": "this is a " + first.rsplit("_", 1)[0]},
                   timeout=60)
        start = httpx.post(f"http://127.0.0.1:{port}/v1/next", json={}, timeout=60).json()["state"]
        print(f"warm-up (a lesson and a classification, not timed): {time.perf_counter() - warm:.2f} s")
        gc.collect()
        gc.freeze()  # the clients' own garbage collections would stall all fifty of them at once
        load_on.set()
        clients_cpu = _cpu_seconds()
        records, wall, stopped = _run_clients(load(port, args.clients, args.turns, args.next_every, args.think_ms,
                                                   args.timeout))
        clients_cpu = _cpu_seconds() - clients_cpu
        try:
            log = httpx.get(f"http://127.0.0.1:{port}/v1/log", params={"since": start["seq"]}, timeout=30).json()
        except httpx.HTTPError as exc:
            print(f"could not read the log back: {exc}")
        side = server_side(folder, dump_now)
        load_average = (load_average[0], os.getloadavg()[0])
    finally:
        server.terminate()
        server.join(10)
        shutil.rmtree(folder, ignore_errors=True)  # the session the load wrote
    return report(args, records, wall, stopped, log, side, clients_cpu, load_average)


def report(args, records: dict, wall: float, stopped: bool, log: dict, side: dict, clients_cpu: float,
           load_average: tuple[float, float]) -> dict:
    lat = np.array([x for r in records.values() for x in r["latencies"]]) * 1000
    nxt = np.array([x for r in records.values() for x in r["nexts"]]) * 1000
    once = np.array([x for r in records.values() for x in r["at_once"]]) * 1000
    errors = [e for r in records.values() for e in r["errors"]]
    warm = np.array([r["warm_up"] for r in records.values() if r["warm_up"] is not None]) * 1000
    tutor_lines = sum(1 for line in log["lines"] if line.get("speaker") == "T")
    complete = not stopped and all(r["done"] for r in records.values())
    # a client missed a line: a gap in its marks, or it did not reach the log's final mark with every line
    missed = [i for i, r in records.items() if r["gaps"] or r["seq"] != log["seq"] or r["lines"] != len(log["lines"])]
    figures = {
        "cpu": cpu_model(), "complete": complete, "clients": args.clients, "turns_per_client": args.turns,
        "think_ms": args.think_ms, "turns": int(len(lat)), "nexts": int(len(nxt)), "wall_s": round(wall, 2),
        "steps_per_s": round((len(lat) + len(nxt)) / wall, 1) if wall else None,
        "turn_p50_ms": _ms(lat, 50), "turn_p99_ms": _ms(lat, 99), "turn_max_ms": round(float(lat.max()), 2)
        if len(lat) else None, "next_p50_ms": _ms(nxt, 50), "next_p99_ms": _ms(nxt, 99),
        "taken_at_once_p50_ms": _ms(once, 50), "taken_at_once_p99_ms": _ms(once, 99),
        "retries": sum(r["retries"] for r in records.values()), "errors": len(errors),
        "log_lines": len(log["lines"]), "tutor_lines": tutor_lines,
        "warm_up_turns": int(len(warm)), "warm_up_p50_ms": _ms(warm, 50), "warm_up_max_ms": round(float(warm.max()), 2)
        if len(warm) else None,
        "lost_lines": max(0, int(len(lat) + len(warm)) - tutor_lines), "clients_missing_lines": len(missed),
        "features": "synthetic" if args.synthetic else "cnn", "loop": args.loop, "target_p99_ms": 50.0,
        # the machine's other work, from the 1-minute load average before and after the run (2 cores here)
        "load_average": list(load_average), "clients_cpu_s": round(clients_cpu, 2),
        "server_cpu_s": side.get("cpu_s"), "server_cpu_ms_per_step": round(1000 * side["cpu_s"] / max(1, len(lat) + len(nxt)), 3)
        if side else None, "served_p50_ms": side.get("served_p50_ms"), "served_p99_ms": side.get("served_p99_ms"),
        "server": side,
    }
    print(f"CPU: {figures['cpu']}")
    if not complete:
        print(f"STOPPED at the {args.timeout:g} s bound: the figures below are of the steps done by then")
    pace = f", {args.think_ms:g} ms mean pause before each turn" if args.think_ms else ", no pause between turns"
    print(f"{args.clients} WebSocket clients x {args.turns} turns on one shared session (127.0.0.1{pace}): "
          f"{figures['turns']} turns + {figures['nexts']} next in {wall:.1f} s ({figures['steps_per_s']} steps/s), "
          f"after a warm-up round of one untimed turn per client (p50 {figures['warm_up_p50_ms']} ms, "
          f"max {figures['warm_up_max_ms']} ms)")
    print(f"turn latency p50 {figures['turn_p50_ms']} ms, p99 {figures['turn_p99_ms']} ms (target < 50), "
          f"max {figures['turn_max_ms']} ms; next p50 {figures['next_p50_ms']} ms, p99 {figures['next_p99_ms']} ms; "
          f"{figures['retries']} turns said again after another client's next (turns taken at once: "
          f"p50 {figures['taken_at_once_p50_ms']} ms, p99 {figures['taken_at_once_p99_ms']} ms)")
    print(f"the server's share (message handed to the app -> reply handed to its connection, turns and nexts): "
          f"p50 {figures['served_p50_ms']} ms, p99 {figures['served_p99_ms']} ms; CPU during the load: server "
          f"{figures['server_cpu_s']} s ({figures['server_cpu_ms_per_step']} ms per step), the clients "
          f"{figures['clients_cpu_s']} s; load average {load_average[0]:.1f} before, {load_average[1]:.1f} after")
    print(f"errors {len(errors)}{': ' + errors[0] if errors else ''}; log lines {len(log['lines'])}, "
          f"tutor lines {tutor_lines} for {figures['turns']} turns and {figures['warm_up_turns']} warm-up turns; "
          f"clients that missed a line: {len(missed)}")
    if side:
        print(f"server side: {side['batches']} batches of {side['steps_per_batch']} steps on average; "
              f"{side['idle_checkpoints']} idle checkpoints; per batch (p50 / p99 ms, total s; gather: of work, "
              f"the waits for the other clients' requests):")
        for name in ("queued", "work", "gather", "commit", "answer", "deliver", "push"):
            print(f"  {name:8} {side[name + '_p50_ms']:8.2f} {side[name + '_p99_ms']:8.2f} {side[name + '_total_s']:7.2f}")
        print("  garbage collections during the load: " + "; ".join(
            f"generation {g}: {side[f'gc{g}_count']}, longest {side[f'gc{g}_max_ms']} ms, "
            f"{side[f'gc{g}_total_ms']} ms in all" for g in (0, 1, 2)))
    print(json.dumps(figures))
    return figures


if __name__ == "__main__":
    main()
