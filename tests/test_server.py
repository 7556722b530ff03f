"""The robot's server (dialogue/server.py): the API, the WebSocket push, sessions that survive, security."""

from __future__ import annotations

import json
import time

import pytest
from fastapi.testclient import TestClient
from server_world import tour

from dialogue.server import Hub, Limits, create_app, is_loopback, resolve_token, settle


@pytest.fixture
def made(tmp_path):
    hubs = []

    def make(token=None, limits=None, folder=None, recognise=None, **hub_options):
        behind = hub_options.pop("lessons_behind", 0)
        hub = Hub(tour(folder or tmp_path / "session", lessons_behind=behind), recognise=recognise, **hub_options)
        hubs.append(hub)
        return hub, TestClient(create_app(hub, token=token, limits=limits or Limits()))

    yield make
    for hub in hubs:
        hub.close()


def test_a_text_turn_an_nbest_turn_and_the_next_object(made):
    hub, c = made()
    assert c.get("/healthz").json()["status"] == "ok"
    state = c.get("/v1/state").json()
    assert state["object"]["id"] == "apple_1" and state["object"]["number"] == 1 and not state["done"]
    r = c.post("/v1/turn", json={"text": "this is an apple"}).json()
    assert r["understood"]["acts"] == [{"act": "inform", "slots": {"obj": "apple"}}]
    assert r["robot"]["text"] and r["state"]["object"]["finished"] and r["state"]["cost"] == 5.0
    n = c.post("/v1/next", json={}).json()
    assert n["state"]["object"]["id"] == "lime_1" and n["state"]["labels"] == ["apple"]
    assert n["robot"]["acts"]  # the robot speaks first about the new object
    # Android: scores of -1 mean "no score"; the second hypothesis is the one the NLU understands
    r = c.post("/v1/turn", json={"hypotheses": [{"transcript": "mmm", "confidence": -1},
                                                {"transcript": "no it's a lime", "confidence": -1}]}).json()
    assert r["understood"]["transcript"] == "no it's a lime"
    assert {"act": "inform", "slots": {"obj": "lime"}} in r["understood"]["acts"]
    assert 0 < r["understood"]["confidence"] <= 1
    lines = c.get("/v1/log", params={"since": 0}).json()["lines"]
    assert [line["text"] for line in lines if line.get("speaker") == "T"] == ["this is an apple", "mmm | no it's a lime"]


def test_the_openapi_schema_and_the_page(made):
    _, c = made()
    schema = c.get("/openapi.json").json()
    assert {"/v1/turn", "/v1/next", "/v1/state", "/v1/audio", "/healthz"} <= set(schema["paths"])
    assert "TurnRequest" in schema["components"]["schemas"]
    page = c.get("/")
    assert page.status_code == 200 and "speechSynthesis" in c.get("/static/app.js").text


def test_images_are_the_sessions_own_and_nothing_else(made):
    _, c = made()
    url = c.get("/v1/state").json()["object"]["images"][0]
    r = c.get(url)
    assert r.status_code == 200 and r.content[:8] == b"\x89PNG\r\n\x1a\n"
    for bad in ("/v1/objects/banana_2/views/0.png", "/v1/objects/apple_1/views/99.png",
                "/v1/objects/..%2F..%2Fsession.json/views/0.png", "/v1/objects/apple_1/views/-1.png",
                "/static/../server.py", "/static/%2e%2e/server.py"):
        r = c.get(bad)
        assert r.status_code == 404, bad
        assert "session" not in r.text or "no object" in r.text


@pytest.mark.parametrize("body, status, says", [
    (b"{not json", 400, "not valid JSON"),
    (b'{"text": 3}', 422, "text"),
    (b'{"hypotheses": [{"transcript": "yes", "confidence": "high"}]}', 422, "confidence"),
    (b'{"hypotheses": [{"transcript": "yes", "confidence": 7}]}', 422, "confidence"),
    (b'{"text": "a", "hypotheses": [{"transcript": "b"}]}', 422, "either"),
    (b"{}", 422, "either"),
    (b'{"text": "yes", "colour": 1}', 422, "colour"),
    (b"[1, 2]", 422, "body"),
])
def test_malformed_requests_get_a_4xx_that_names_the_problem(made, body, status, says):
    hub, c = made()
    before = hub.session.log_bytes
    r = c.post("/v1/turn", content=body, headers={"Content-Type": "application/json"})
    assert r.status_code == status and says in r.json()["detail"], r.text
    assert hub.session.log_bytes == before  # nothing reached the session
    assert c.post("/v1/turn", json={"text": "yes"}).status_code == 200


def test_bodies_and_rates_are_limited(made):
    _, c = made(limits=Limits(json_body=1000, rate=5, burst=5))
    r = c.post("/v1/turn", content=json.dumps({"text": "x" * 2000}), headers={"Content-Type": "application/json"})
    assert r.status_code == 413 and "at most 1000" in r.json()["detail"]
    codes = [c.get("/v1/state").status_code for _ in range(10)]
    assert 429 in codes and codes[0] == 200


def test_a_token_is_required_on_every_request_and_websocket(made):
    _, c = made(token="s3cret-token")
    for method, url in (("get", "/healthz"), ("get", "/v1/state"), ("post", "/v1/next"), ("get", "/"),
                        ("get", "/openapi.json"), ("get", "/static/app.js")):
        assert getattr(c, method)(url).status_code == 401, url
        assert getattr(c, method)(url, headers={"Authorization": "Bearer wrong"}).status_code == 401, url
        assert getattr(c, method)(url, headers={"Authorization": "Bearer s3cret-token"}).status_code < 400, url
    assert c.get("/v1/state?token=s3cret-token").status_code == 200
    assert c.get("/v1/state", headers={"X-Robot-Token": "s3cret-token"}).status_code == 200
    r = c.post("/v1/turn", json={"text": "yes"})
    assert r.status_code == 401 and "token" in r.json()["detail"] and r.headers["www-authenticate"] == "Bearer"
    from starlette.websockets import WebSocketDisconnect

    with pytest.raises(WebSocketDisconnect), c.websocket_connect("/v1/ws") as ws:
        ws.receive_json()
    with c.websocket_connect("/v1/ws?token=s3cret-token") as ws:
        assert ws.receive_json()["type"] == "hello"


def test_off_loopback_a_token_is_always_there():
    assert is_loopback("127.0.0.1") and is_loopback("::1") and is_loopback("localhost") and is_loopback("127.3.4.5")
    assert not is_loopback("0.0.0.0") and not is_loopback("192.168.1.4") and not is_loopback("::")
    assert resolve_token("127.0.0.1", environ={}) == (None, False)
    token, generated = resolve_token("0.0.0.0", environ={})
    assert generated and len(token) >= 24
    assert resolve_token("0.0.0.0", environ={"DIALOGUE_TOKEN": "abc"}) == ("abc", False)


def test_every_client_gets_every_committed_line_and_a_reconnect_catches_up(made):
    hub, c = made()
    with c.websocket_connect("/v1/ws") as a, c.websocket_connect("/v1/ws") as b:
        ha, hb = a.receive_json(), b.receive_json()
        assert ha["type"] == hb["type"] == "hello" and ha["session"] == hub.id
        seq = ha["state"]["seq"]
        a.send_text(json.dumps({"type": "turn", "id": 1, "text": "it's an apple"}))
        got = [a.receive_json(), a.receive_json()]
        push = next(m for m in got if m["type"] == "log")
        reply = next(m for m in got if m["type"] == "reply")
        assert reply["id"] == 1 and reply["robot"]["text"]
        assert push["since"] == seq and [line["speaker"] for line in push["lines"]] == ["T", "L"]
        assert b.receive_json() == push  # the other client sees the same turn
        a.send_text("{oops")
        assert a.receive_json()["status"] == 400
        a.send_text(json.dumps({"type": "turn", "id": 2, "text": 5}))
        assert a.receive_json()["status"] == 422
        seq = push["seq"]
    c.post("/v1/turn", json={"text": "good job"})
    c.post("/v1/next")
    with c.websocket_connect(f"/v1/ws?since={seq}") as again:
        hello = again.receive_json()
        assert [line.get("speaker") for line in hello["lines"]][:1] == ["T"]
        assert hello["seq"] == hub.session.log_bytes == hello["state"]["seq"]


def test_the_session_survives_a_server_restart(made, tmp_path):
    hub, c = made(folder=tmp_path / "s")
    c.post("/v1/turn", json={"text": "this is an apple"})
    c.post("/v1/next")
    before = c.get("/v1/state").json()
    hub.close()
    hub2, c2 = made(folder=tmp_path / "s")
    after = c2.get("/v1/state").json()
    assert after["session"] == before["session"] and after["object"]["id"] == "lime_1"
    assert after["labels"] == ["apple"] and after["cost"] == before["cost"]
    r = c2.post("/v1/turn", json={"text": "this is a lime", "session": before["session"]})
    assert r.status_code == 200
    r = c2.post("/v1/turn", json={"text": "yes", "session": "someone-else"})
    assert r.status_code == 409 and "session" in r.json()["detail"]
    lines = c2.get("/v1/log").json()["lines"]
    assert [x["text"] for x in lines if x.get("speaker") == "T"] == ["this is an apple", "this is a lime"]


def test_concurrent_turns_are_serialised_and_none_is_lost(made):
    import asyncio

    hub, _ = made()

    async def many():
        return await asyncio.gather(*(hub.turn(f"this is a lime {i}") for i in range(40)), hub.next(),
                                    *(hub.turn("yes") for _ in range(20)))

    answers = asyncio.run(many())
    assert len(answers) == 61 and hub.batches < 61  # group commit: fewer commits than steps
    lines = hub.session.log_since(0)
    assert sum(1 for line in lines if line.get("speaker") == "T") == 60
    assert len({a["seq"] for a in answers}) <= hub.batches


def test_audio_turns_go_through_the_recogniser(made):
    heard = []

    def recognise(body):
        heard.append(body)
        return [("this is an apple", 0.8), ("this is a nappel", 0.1)]

    _, c = made(recognise=recognise)
    r = c.post("/v1/audio", content=b"RIFF....", headers={"Content-Type": "audio/wav"})
    assert r.status_code == 200 and heard == [b"RIFF...."]
    assert r.json()["hypotheses"][0] == {"transcript": "this is an apple", "confidence": 0.8}
    assert r.json()["understood"]["acts"] == [{"act": "inform", "slots": {"obj": "apple"}}]
    assert c.post("/v1/audio", content=b"").status_code == 400
    big = c.post("/v1/audio", content=b"0" * (3 * 1024 * 1024))
    assert big.status_code == 413


def test_a_turn_about_an_object_the_robot_has_left_is_refused_and_changes_nothing(made):
    hub, c = made()
    first = c.get("/v1/state").json()["object"]["id"]
    assert c.post("/v1/next", json={"object": first}).status_code == 200  # one client moves on ...
    before = hub.session.log_bytes
    r = c.post("/v1/turn", json={"text": "this is an apple", "object": first})  # ... another still talks of it
    assert r.status_code == 409 and first in r.json()["detail"] and "now looking at 'lime_1'" in r.json()["detail"]
    assert c.post("/v1/next", json={"object": first}).status_code == 409  # nor skips the new one unseen
    assert hub.session.log_bytes == before and hub.session.robot.perceiver.classes_ == []
    r = c.post("/v1/turn", json={"text": "this is a lime", "object": "lime_1"})
    assert r.status_code == 200 and r.json()["seq"] == hub.session.log_bytes == r.json()["state"]["seq"]


def test_lessons_wait_for_an_idle_moment_to_reach_the_memory_file(made, tmp_path):
    import time

    folder = tmp_path / "lagging"
    hub, c = made(folder=folder, lessons_behind=8, checkpoint_idle_s=0.3)
    for text in ("this is an apple", "this is a lime"):
        c.post("/v1/turn", json={"text": text})
        c.post("/v1/next")
    assert hub.session.pending_lessons == 2 and not list(folder.glob("memory-*.npz"))  # turns did not wait for it
    deadline = time.time() + 10
    while not hub.checkpoints and time.time() < deadline:
        time.sleep(0.05)
    assert hub.session.pending_lessons == 0 and hub.checkpoints == 1 and list(folder.glob("memory-*.npz"))
    c.post("/v1/turn", json={"text": "this is a coffee mug"})
    assert hub.session.pending_lessons == 1
    hub.close()  # and a restart learns nothing twice, loses nothing
    hub2, c2 = made(folder=folder, lessons_behind=8)
    assert c2.get("/v1/state").json()["labels"] == ["apple", "lime", "coffee_mug"]


def test_a_label_heard_with_little_confidence_does_not_teach(made):
    hub, c = made()
    r = c.post("/v1/turn", json={"hypotheses": [{"transcript": "um", "confidence": 0.9},
                                                {"transcript": "this is a lime", "confidence": 0.03}]}).json()
    assert r["understood"]["acts"] == [] and r["understood"]["confidence"] == 0.03  # asr.min_confidence 0.05
    assert r["state"]["labels"] == [] and not r["state"]["object"]["finished"]
    r = c.post("/v1/turn", json={"hypotheses": [{"transcript": "this is an apple", "confidence": 0.6}]}).json()
    assert r["understood"]["acts"] == [{"act": "inform", "slots": {"obj": "apple"}}]
    assert r["state"]["object"]["finished"]


def test_settling_the_process_teaches_the_robot_nothing_and_freezes_what_it_holds(made):
    import gc
    import threading

    import torch

    hub, c = made()
    before = (hub.session.log_bytes, hub.session.robot.memory_version, c.get("/v1/state").json())
    threads = torch.get_num_threads()
    try:
        settle(hub)  # its throwaway memory learns two lessons: not the robot's
        assert gc.get_freeze_count() > 0
        assert hub.on_worker(lambda: (threading.current_thread().name, torch.get_num_threads())) == \
            ("robot-session", 1)  # the memory's work runs there, on one thread
        with pytest.raises(ZeroDivisionError):
            hub.on_worker(lambda: 1 / 0)  # raised in the caller's thread, the worker goes on
    finally:
        gc.unfreeze()
        torch.set_num_threads(threads)
    assert (hub.session.log_bytes, hub.session.robot.memory_version, c.get("/v1/state").json()) == before
    with c.websocket_connect("/v1/ws") as ws:
        ws.receive_json()
        ws.send_text(json.dumps({"type": "turn", "id": 1, "text": "this is an apple"}))
        assert {ws.receive_json()["type"], ws.receive_json()["type"]} == {"log", "reply"}
    assert len(hub.served) == 1 and hub.served[0] > 0  # the server's share of that turn, for the benchmark
    assert c.get("/v1/state").json()["labels"] == ["apple"]


def test_no_answer_leaves_before_its_batch_is_on_disk(made):
    hub, c = made()
    flushed, real = [], hub.session.flush
    hub.session.flush = lambda: (flushed.append(hub.session.log_bytes), real())[1]
    r = c.post("/v1/turn", json={"text": "this is an apple"})
    assert r.status_code == 200 and flushed and flushed[-1] >= r.json()["seq"]  # flushed, then answered

    def broken():
        raise OSError(28, "No space left on device")

    hub.session.flush = broken
    c = TestClient(create_app(hub), raise_server_exceptions=False)
    with c.websocket_connect("/v1/ws") as ws:
        ws.receive_json()
        r = c.post("/v1/next")
        assert r.status_code == 503 and "No space left" in r.json()["detail"]  # not told it happened
        # what the disk kept is unknown, and the robot in memory is past it: no further step is
        # taken (it would be told as done on top of one that may be lost), even with the disk back
        hub.session.flush = real
        r = c.post("/v1/turn", json={"text": "yes"})
        assert r.status_code == 503 and "restart it" in r.json()["detail"]
        ws.send_text(json.dumps({"type": "turn", "id": 7, "text": "yes"}))
        reply = ws.receive_json()
        assert reply["type"] == "error" and reply.get("id") == 7 and "storage failed" in json.dumps(reply)


def test_the_state_clients_are_shown_moves_on_with_its_push_not_before(made):
    """A WebSocket's hello shows ``hub.state``: were it ahead of the pushes still on their way, the
    new client would be pushed lines its hello already counted (the benchmark saw it as lost lines)."""
    import asyncio
    import time

    hub, c = made()
    before = hub.state["seq"]
    loop = asyncio.new_event_loop()  # not running: the batch's delivery waits in it
    try:
        future = loop.create_future()
        hub._jobs.put((hub._turn, ("this is an apple", None, None, None), future, loop, time.perf_counter()))
        deadline = time.time() + 10
        while hub.session.log_bytes == before and time.time() < deadline:
            time.sleep(0.01)
        time.sleep(0.2)  # written, flushed and handed to the loop
        assert hub.session.log_bytes > before and hub.state["seq"] == before  # not shown yet
        answer = loop.run_until_complete(future)
        assert hub.state["seq"] == answer["seq"] == hub.session.log_bytes  # shown with its push
    finally:
        loop.close()


def test_a_turn_about_an_object_already_left_is_refused_with_the_push_that_moves_on(made, monkeypatch):
    """A turn sent before its client heard of another's ``next`` never reaches the worker: it is
    refused (409) once that ``next`` is on disk and pushed, not a batch later."""
    import asyncio
    import threading

    from dialogue.server import ClientError

    hub, _ = made()
    first = hub.state["object"]["id"]
    on_disk, flush = threading.Event(), hub.session.flush
    monkeypatch.setattr(hub.session, "flush", lambda: (on_disk.wait(10), flush()))
    heard: list[str] = []
    monkeypatch.setattr(hub, "broadcast", lambda message: heard.append(message["state"]["object"]["id"]))

    async def scenario():
        moved = asyncio.ensure_future(hub.next(obj=first))
        while hub._latest["object"]["id"] == first:  # the worker has moved on; the disk has not yet
            await asyncio.sleep(0.005)
        batches = hub.batches
        late = asyncio.ensure_future(hub.turn("this is an apple", obj=first))
        await asyncio.sleep(0.1)
        assert not late.done() and hub.state["object"]["id"] == first  # nothing is said before the disk has it
        on_disk.set()
        await moved
        with pytest.raises(ClientError, match="robot is now looking at") as refused:
            await late
        assert (refused.value.status, refused.value.error) == (409, "object changed") and heard and heard[-1] != first  # the push went out first
        assert hub.batches == batches  # no step was taken for it
        again = await hub.turn("this is a lime", obj=hub.state["object"]["id"])  # said again: taken
        assert again["understood"]["acts"] == [{"act": "inform", "slots": {"obj": "lime"}}]

    asyncio.run(scenario())


def test_a_memory_file_that_cannot_be_written_is_reported_and_nothing_is_lost(made, tmp_path, monkeypatch):
    """A full disk under the memory file: turns go on (their lessons stay listed), /healthz says
    why, and the first write that works names the file and clears it."""
    import errno

    from vision.eyes import Eyes

    saver, full = Eyes.saver, [True]

    def failing_saver(self):
        write = saver(self)

        def attempt(path):
            if full[0]:
                raise OSError(errno.ENOSPC, "No space left on device")
            return write(path)
        return attempt

    monkeypatch.setattr(Eyes, "saver", failing_saver)
    folder = tmp_path / "full"
    hub, c = made(folder=folder, lessons_behind=1)
    for label in ("an apple", "a lime", "a coffee mug"):
        assert c.post("/v1/turn", json={"text": f"this is {label}"}).status_code == 200
        hub.session._wait_writing()
        c.post("/v1/next")
    health = c.get("/healthz").json()
    assert "No space left on device" in health["memory_error"] and health["pending_lessons"] == 3
    assert not list(folder.glob("memory-*.npz"))
    full[0] = False
    c.post("/v1/turn", json={"text": "this is a banana"})
    hub.session._wait_writing()
    c.post("/v1/next")  # the commit after the write names the file
    health = c.get("/healthz").json()
    assert health["memory_error"] is None and health["pending_lessons"] < 4 and list(folder.glob("memory-*.npz"))
    hub.close()
    _, again = made(folder=folder, lessons_behind=1)
    assert again.get("/v1/state").json()["labels"] == ["apple", "lime", "coffee_mug", "banana"]


def test_batches_flushed_together_go_out_as_one_push(made, monkeypatch):
    """Batches written while the disk was flushing are flushed at once and pushed as one message
    (their lines in order, the last state); every answer shows the state that push did."""
    import asyncio
    import threading

    hub, _ = made()
    obj = hub.state["object"]["id"]
    on_disk, flush, flushing = threading.Event(), hub.session.flush, threading.Event()

    def slow_flush():
        flushing.set()
        on_disk.wait(10)
        flush()

    monkeypatch.setattr(hub.session, "flush", slow_flush)
    pushed: list[dict] = []
    monkeypatch.setattr(hub, "broadcast", pushed.append)

    async def scenario():
        first = asyncio.ensure_future(hub.turn("what is this?", obj=obj))
        while not flushing.is_set():  # the first batch is being flushed ...
            await asyncio.sleep(0.005)
        later = []
        for text in ("um", "hello"):  # ... while two more are worked, one after the other
            batches = hub.batches
            later.append(asyncio.ensure_future(hub.turn(text, obj=obj)))
            while hub.batches == batches:
                await asyncio.sleep(0.005)
        on_disk.set()
        answers = [await first] + [await t for t in later]
        assert len(pushed) == 2 and pushed[1]["since"] == pushed[0]["seq"]
        assert [line["text"] for line in pushed[1]["lines"] if line["speaker"] == "T"] == ["um", "hello"]
        assert answers[0]["seq"] == pushed[0]["seq"]
        assert answers[1]["seq"] == answers[2]["seq"] == pushed[1]["seq"] == hub.state["seq"]
        assert answers[1]["state"] == answers[2]["state"] == pushed[1]["state"]

    asyncio.run(scenario())


def test_clients_talking_at_once_share_a_batch_and_hear_the_object_change_together(made):
    """One tablet moves the robot on while another is still talking about the object: the open
    batch waits for the other connected client, so both are in it, the turn is heard before the
    ``next`` and nobody is refused (before, the turn came a batch late and got 409)."""
    hub, c = made(gather_s=5.0, gather_max_s=10.0)  # only the second request can close the batch early
    with c.websocket_connect("/v1/ws") as a, c.websocket_connect("/v1/ws") as b:
        first = a.receive_json()["state"]["object"]["id"]
        b.receive_json()
        batches = hub.batches
        b.send_text(json.dumps({"type": "next", "id": 1, "object": first}))
        deadline = time.time() + 10
        while len(hub.idle) != 1 and time.time() < deadline:  # b's next is in the open batch
            time.sleep(0.01)
        assert hub.batches == batches  # ... which waits for a
        a.send_text(json.dumps({"type": "turn", "id": 2, "object": first, "text": "this is an apple"}))
        push, said = a.receive_json(), a.receive_json()
        assert b.receive_json() == push and b.receive_json()["type"] == "reply"
        assert said["type"] == "reply" and said["understood"]["acts"] == [{"act": "inform", "slots": {"obj": "apple"}}]
        assert hub.batches == batches + 1 and hub.timings[-1].steps == 2
        assert hub.timings[-1].gather < 5.0  # a's request closed it, not the wait
        events = [(line.get("speaker"), line.get("event")) for line in push["lines"]]
        assert events.index(("T", None)) < events.index(("robot", "meet"))  # the turn about the apple came first
        assert push["state"]["object"]["id"] != first
        deadline = time.time() + 10
        while len(hub.idle) != 2 and time.time() < deadline:  # both answered: both idle again
            time.sleep(0.01)
        assert len(hub.idle) == 2
    deadline = time.time() + 10
    while hub.idle and time.time() < deadline:
        time.sleep(0.01)
    assert not hub.idle and not hub.clients  # gone with their connections


def test_a_lone_client_is_not_kept_waiting_and_a_silent_one_only_briefly(made):
    """The batch closes as soon as every connected client has a request in: a lone tablet's turn
    waits for nobody. A connected page that says nothing holds a batch open ``gather_s`` at most."""
    hub, c = made(gather_s=0.2, gather_max_s=30.0)  # the first lesson may take a while: only gather_s bounds the wait
    with c.websocket_connect("/v1/ws") as talker:
        obj = talker.receive_json()["state"]["object"]["id"]
        talker.send_text(json.dumps({"type": "turn", "id": 1, "object": obj, "text": "what is this?"}))
        assert {talker.receive_json()["type"], talker.receive_json()["type"]} == {"log", "reply"}
        assert hub.timings[-1].gather == 0.0
        with c.websocket_connect("/v1/ws") as watcher:
            watcher.receive_json()
            talker.send_text(json.dumps({"type": "turn", "id": 2, "object": obj, "text": "it's an apple"}))
            assert {talker.receive_json()["type"], talker.receive_json()["type"]} == {"log", "reply"}
            assert watcher.receive_json()["type"] == "log"
            assert 0.15 < hub.timings[-1].gather < 2.0  # one wait for the watcher (0.2 s), then closed
    r = c.post("/v1/turn", json={"text": "yes", "object": obj})  # no WebSocket client: no wait at all
    assert r.status_code == 200 and hub.timings[-1].gather == 0.0


def test_refused_requests_leave_no_garbage_cycles(made):
    """A refusal's traceback held the worker's batch (every request and answer in it) or the
    waiting request's frame in a reference cycle: under load, the full collections those cycles
    brought paused the server for 40-100 ms. Refused in the worker or on the loop, none is left
    for the collector to find."""
    import asyncio
    import gc

    from dialogue.server import ClientError

    hub, _ = made()
    first = hub.state["object"]["id"]

    async def refused():
        for call in (lambda: hub.turn("yes", session="another"),  # refused by the worker
                     lambda: hub.turn("yes", obj="banana_9")):  # refused on the loop, before the worker
            with pytest.raises(ClientError):
                await call()

    gc.collect()
    gc.disable()
    gc.set_debug(gc.DEBUG_SAVEALL)  # what a collection finds unreachable is kept in gc.garbage
    try:
        asyncio.run(refused())
        assert hub.state["object"]["id"] == first
        gc.collect()
        assert not [o for o in gc.garbage if isinstance(o, ClientError)]
    finally:
        gc.set_debug(0)
        gc.garbage.clear()
        gc.enable()


def test_the_load_benchmark_runs_and_checks_that_no_line_is_lost():
    """benchmarks/server.py, small: its clients (websockets' sans-I/O protocol on bare transports)
    talk to a real server process; every turn is answered, every line reaches every client."""
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    out = subprocess.run([sys.executable, str(root / "benchmarks" / "server.py"), "--clients", "3", "--turns", "6",
                          "--next-every", "4", "--synthetic", "--timeout", "60"],
                         capture_output=True, text=True, timeout=180, cwd=root)
    assert out.returncode == 0, out.stderr[-2000:]
    figures = json.loads(out.stdout.strip().splitlines()[-1])
    assert figures["complete"] and figures["errors"] == 0
    assert figures["turns"] + figures["nexts"] == 18 and figures["warm_up_turns"] == 3
    assert figures["tutor_lines"] == figures["turns"] + figures["warm_up_turns"]
    assert figures["lost_lines"] == 0 and figures["clients_missing_lines"] == 0
    assert figures["server"]["batches"] > 0 and figures["turn_p99_ms"] > 0
