"""The robot's server: the tablet (or any client) talks to one saved robot session over HTTP and WebSocket.

``python -m dialogue serve`` runs it (FastAPI on uvicorn). The API is versioned
under ``/v1``; its OpenAPI schema is at ``/openapi.json`` (``/docs`` shows it):

========================  ==========================================================
``POST /v1/turn``         a tutor turn: ``{"text": ...}`` or ASR n-best
                          ``{"hypotheses": [{"transcript", "confidence"}]}``; the answer
                          is the robot's utterance and acts, what it understood (and how
                          confidently) and the state a client shows
``POST /v1/audio``        a tutor turn as a 16 kHz mono WAV body: the offline recogniser
                          (:mod:`dialogue.asr`) makes the n-best list, then as ``/v1/turn``
``POST /v1/next``         the next object (the current one is closed first)
``GET /v1/state``         what a client shows: the object, its image URLs, confidence,
                          threshold, cost so far, known labels
``GET /v1/log``           the dialogue log lines after a mark (``?since=``)
``GET /v1/objects/{name}/views/{i}.png``  the session's own images, nothing else
``WS /v1/ws``             live: every committed log line, turn and object change is
                          pushed to every connected client; a client may send turns too
``GET /healthz``          liveness, the session's id
``GET /``                 the tablet page (``dialogue/web/``)
========================  ==========================================================

One session, one worker. Every step that touches the session (a turn, the next
object, a read of its log) runs on the hub's single worker thread, in arrival
order (the steps queued together run as one batch, with one journal record; a batch's
``next`` requests come after its turns), so turns are serialised and each is on disk
(:class:`~dialogue.session.RobotSession`) before its answer leaves: a second thread,
the flusher, flushes the journal once for every batch written meanwhile and only then
hands their answers out, in order, while the worker goes on with the next batch; what the log gained is pushed to the WebSocket clients in
commit order, each line tagged with the log mark after it (``seq``), so a client
that reconnects with ``?since=<seq>`` gets exactly the lines it missed, across
server restarts too (the mark is the log's committed length).

Security (:class:`Guard`, plain ASGI middleware in front of everything): on a
loopback address no token is needed unless one is given; on any other address a
token is required on every request and WebSocket (``Authorization: Bearer``,
``X-Robot-Token``, ``?token=``, or the cookie the page gets when opened with ``?token=``), compared in
constant time; missing or wrong: 401. Request bodies are capped (JSON 64 KiB, audio
2 MiB: 413), requests are rate limited per client address and WebSocket messages
per connection (429), and every error is JSON that names the problem:
``{"error": "...", "detail": "..."}``.
"""

from __future__ import annotations

import asyncio
import gc
import hmac
import json
import math
import queue
import secrets
import threading
import time
from collections import deque
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from ipaddress import ip_address
from itertools import groupby
from operator import attrgetter
from pathlib import Path
from typing import Any, Literal

import orjson
from fastapi import FastAPI, Query, Request, WebSocket, WebSocketDisconnect
from fastapi.exceptions import RequestValidationError
from fastapi.responses import FileResponse, JSONResponse, Response
from fastapi.staticfiles import StaticFiles
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator
from starlette.exceptions import HTTPException as StarletteHTTPException

from dialogue.acts import acts_to_json

__all__ = ["API_VERSION", "BatchTiming", "Guard", "Hub", "Limits", "create_app", "is_loopback", "serve", "settle"]

API_VERSION = "v1"
WEB = Path(__file__).with_name("web")
#: The cookie the page's own requests carry the token in (set when the page is opened with ?token=).
COOKIE = "robot_token"
#: Views of the current object a client is given URLs for (evenly spread over the 30).
SHOWN_VIEWS = 6
#: At most this many steps share one commit.
MAX_BATCH = 64


def _json_text(message: dict) -> str:
    """A WebSocket message's text. orjson: every push (to every client) and every reply is one, and
    it writes them about ten times faster than ``json.dumps`` (numpy scalars as numbers)."""
    return orjson.dumps(message, option=orjson.OPT_SERIALIZE_NUMPY).decode()


# ----------------------------------------------------------------------------- the API's shapes


class Hypothesis(BaseModel):
    model_config = ConfigDict(extra="forbid")
    transcript: str = Field(max_length=500, description="what the recogniser heard")
    confidence: float | None = Field(None, ge=-1.0, le=1.0, description=(
        "0..1; -1 or null when the recogniser gives no score (Android's SpeechRecognizer)"))

    @field_validator("confidence")
    @classmethod
    def _unknown(cls, value: float | None) -> float | None:
        if value is not None and not math.isfinite(value):
            raise ValueError("confidence must be a finite number")
        return None if value is None or value < 0 else value


class TurnRequest(BaseModel):
    """A tutor turn: plain ``text`` or the recogniser's ``hypotheses`` (best first), not both."""

    model_config = ConfigDict(extra="forbid", json_schema_extra={"examples": [
        {"hypotheses": [{"transcript": "this is an apple", "confidence": 0.9},
                        {"transcript": "this is a nappel", "confidence": 0.05}]},
        {"text": "no, it's a lime"}]})
    text: str | None = Field(None, max_length=500)
    hypotheses: list[Hypothesis] | None = Field(None, min_length=1, max_length=10)
    session: str | None = Field(None, max_length=64, description="the session id this client is in (optional)")
    object: str | None = Field(None, max_length=200, description=(
        "the object this turn is about, as the state named it (optional): if another client has moved the "
        "robot on meanwhile, the turn is refused (409) instead of teaching the new object the old one's label"))

    @model_validator(mode="after")
    def _one_input(self) -> TurnRequest:
        if (self.text is None) == (self.hypotheses is None):
            raise ValueError("give either 'text' or 'hypotheses' (one of them)")
        return self


class NextRequest(BaseModel):
    model_config = ConfigDict(extra="forbid")
    session: str | None = Field(None, max_length=64)
    object: str | None = Field(None, max_length=200, description=(
        "the object this client is done with (optional): if the robot has already moved on, 409"))


class ObjectView(BaseModel):
    id: str
    number: int = Field(description="1-based: the n-th object the robot met")
    total: int
    images: list[str]
    label: str | None = Field(description="the robot's classification")
    confidence: float
    threshold: float
    trusted: bool
    finished: bool
    taught: str | None


class State(BaseModel):
    session: str
    seq: int = Field(description="the log mark: committed log bytes (give it back as ?since=)")
    object: ObjectView | None
    threshold: float
    cost: float
    labels: list[str]
    objects_met: int
    remaining: int
    done: bool = Field(description="every object of the tour has been met")
    robot_said: str | None = Field(description="the robot's last words about the current object")


class Spoken(BaseModel):
    text: str
    acts: list[dict[str, Any]]
    action: str | None = None


class Understood(BaseModel):
    acts: list[dict[str, Any]]
    confidence: float | None
    transcript: str | None = Field(description="the hypothesis the robot went by (n-best input)")


class TurnResponse(BaseModel):
    session: str
    seq: int
    robot: Spoken
    understood: Understood | None
    events: list[dict[str, Any]]
    state: State
    hypotheses: list[Hypothesis] | None = Field(None, description="what the recogniser heard (audio turns)")


class Health(BaseModel):
    status: Literal["ok"]
    session: str
    api: str
    uptime_s: float
    pending_lessons: int = Field(description="lessons not yet in the memory file (listed in the session, "
                                 "learned again on a restart)")
    memory_error: str | None = Field(None, description="why the last memory file could not be written "
                                     "(the lessons stay listed; the next commit tries again)")


class ErrorBody(BaseModel):
    error: str
    detail: str


# ----------------------------------------------------------------------------- security


def is_loopback(host: str) -> bool:
    """True for 127.0.0.0/8, ::1 and ``localhost``: the only addresses served without a token by default."""
    if host in ("localhost", ""):
        return True
    try:
        return ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


@dataclass(frozen=True)
class Limits:
    json_body: int = 64 * 1024
    audio_body: int = 2 * 1024 * 1024
    rate: float = 50.0  # requests per second per client address (token bucket) ...
    burst: int = 100  # ... with this burst
    ws_rate: float = 50.0  # messages per second per WebSocket connection
    ws_burst: int = 100
    ws_message: int = 64 * 1024


class _Bucket:
    __slots__ = ("rate", "burst", "tokens", "stamp")

    def __init__(self, rate: float, burst: int):
        self.rate, self.burst, self.tokens, self.stamp = rate, burst, float(burst), time.monotonic()

    def take(self) -> bool:
        now = time.monotonic()
        self.tokens = min(self.burst, self.tokens + (now - self.stamp) * self.rate)
        self.stamp = now
        if self.tokens >= 1.0:
            self.tokens -= 1.0
            return True
        return False


def _error(status: int, error: str, detail: str, headers: dict[str, str] | None = None) -> JSONResponse:
    return JSONResponse({"error": error, "detail": detail}, status_code=status, headers=headers)


class Guard:
    """ASGI middleware: the token, body limits and per-address rate limits, before any route runs."""

    def __init__(self, app, token: str | None, limits: Limits):
        self.app = app
        self.token = token.encode() if token else None
        self.limits = limits
        self.buckets: dict[str, _Bucket] = {}

    def _token_ok(self, scope) -> bool:
        if self.token is None:
            return True
        given = b""
        for name, value in scope.get("headers", ()):
            if name == b"authorization" and value[:7].lower() == b"bearer ":
                given = value[7:].strip()
            elif name == b"x-robot-token":
                given = value.strip()
            elif name == b"cookie" and not given:
                for part in value.split(b";"):
                    key, _, val = part.strip().partition(b"=")
                    if key == COOKIE.encode():
                        given = val.strip()
        if not given:
            from urllib.parse import parse_qs

            query = parse_qs(scope.get("query_string", b"").decode("latin-1"))
            given = (query.get("token") or [""])[0].encode("latin-1", "replace")
        # constant time whatever is given (compare_digest of bytes does not stop at the first difference)
        return hmac.compare_digest(given, self.token)

    def _rate_ok(self, scope) -> bool:
        client = (scope.get("client") or ("?", 0))[0]
        bucket = self.buckets.get(client)
        if bucket is None:
            if len(self.buckets) > 10000:
                self.buckets.clear()
            bucket = self.buckets[client] = _Bucket(self.limits.rate, self.limits.burst)
        return bucket.take()

    async def __call__(self, scope, receive, send):
        kind = scope["type"]
        if kind not in ("http", "websocket"):
            return await self.app(scope, receive, send)
        if not self._token_ok(scope):
            if kind == "websocket":
                return await self._refuse_ws(scope, receive, send)
            return await _error(401, "unauthorized", "a valid access token is required: send "
                                "'Authorization: Bearer <token>' (or ?token=<token>)",
                                {"WWW-Authenticate": "Bearer"})(scope, receive, send)
        if kind == "websocket":
            return await self.app(scope, receive, send)
        if not self._rate_ok(scope):
            return await _error(429, "too many requests", f"at most {self.limits.rate:g} requests/s "
                                f"(burst {self.limits.burst}) per client", {"Retry-After": "1"})(scope, receive, send)
        cap = self.limits.audio_body if scope["path"].endswith("/audio") else self.limits.json_body
        length = dict(scope.get("headers", ())).get(b"content-length")
        if length is not None:
            try:
                declared = int(length)
            except ValueError:
                return await _error(400, "bad request", "Content-Length is not a number")(scope, receive, send)
            if declared > cap:
                return await _error(413, "body too large", f"{declared} bytes; at most {cap}")(scope, receive, send)
        seen = 0

        async def capped():
            nonlocal seen
            message = await receive()
            if message["type"] == "http.request":
                seen += len(message.get("body", b""))
                if seen > cap:
                    raise _TooLarge(cap)
            return message

        try:
            return await self.app(scope, capped, send)
        except _TooLarge as exc:
            return await _error(413, "body too large", f"at most {exc.cap} bytes")(scope, receive, send)

    async def _refuse_ws(self, scope, receive, send):
        await receive()  # websocket.connect
        if "websocket.http.response" in scope.get("extensions", {}):
            body = json.dumps({"error": "unauthorized", "detail": "a valid access token is required "
                               "(?token=<token> or Authorization: Bearer <token>)"}).encode()
            await send({"type": "websocket.http.response.start", "status": 401,
                        "headers": [(b"content-type", b"application/json"), (b"www-authenticate", b"Bearer")]})
            await send({"type": "websocket.http.response.body", "body": body})
        else:
            await send({"type": "websocket.close", "code": 1008, "reason": "unauthorized"})


class _TooLarge(Exception):
    def __init__(self, cap: int):
        self.cap = cap


# ----------------------------------------------------------------------------- the hub: one session, one worker


class ClientError(Exception):
    """A request the session cannot take as it stands (409/404/422), with a message that says why."""

    def __init__(self, status: int, error: str, detail: str):
        super().__init__(detail)
        self.status, self.error, self.detail = status, error, detail


@dataclass(eq=False)
class _Client:
    ws: WebSocket
    queue: asyncio.Queue
    bucket: _Bucket
    name: str
    task: asyncio.Task | None = None
    loop: asyncio.AbstractEventLoop | None = None  # its connection's (a test client runs one per connection)


@dataclass(eq=False)
class _Call:
    """A function to run on the session's worker thread, outside any batch (:meth:`Hub.on_worker`)."""

    fn: Callable
    args: tuple
    done: threading.Event = field(default_factory=threading.Event)
    outcome: tuple[bool, Any] = (False, None)

    def run(self) -> None:
        try:
            self.outcome = (True, self.fn(*self.args))
        except BaseException as exc:  # noqa: BLE001 - raised again in the caller's thread
            self.outcome = (False, exc)
        self.done.set()


@dataclass(frozen=True, slots=True)
class _Written:
    """A batch the worker has written, waiting for the flusher (its answers go out once it is on disk)."""

    loop: asyncio.AbstractEventLoop
    message: dict | None  # the push to the WebSocket clients (None: the batch logged nothing)
    answers: list
    timing: BatchTiming | None
    state: dict | None
    durable: bool  # on disk already: the flusher need not flush for it
    handed: float  # when the worker handed it over (perf_counter)


@dataclass(frozen=True)
class _Answer:
    """A step's answer before its batch is committed (the worker adds ``seq`` and ``state``)."""

    body: dict


@dataclass(slots=True)
class BatchTiming:
    """Where one batch's time went (seconds): the oldest step's wait in the queue, the steps' work,
    the commit (its journal record written, then flushed by the flusher: until it is on disk), and
    the wait for the event loop to push it and hand out the answers."""

    steps: int
    queued: float
    work: float  # from the batch's opening to its closing: its steps, and the waits for more (gather)
    commit: float
    answer: float = 0.0  # the state snapshot and the answers, after the commit
    gather: float = 0.0  # of ``work``, the waits for a connected client's request while the batch was open
    deliver: float | None = None  # from the flush to the event loop's taking it up
    push: float | None = None  # the loop's time to queue the push to every client and the answers


@dataclass
class _Images:
    name: str
    arrays: list = field(default_factory=list)
    png: dict[int, bytes] = field(default_factory=dict)


class Hub:
    """The tour's session behind one worker thread, and the WebSocket clients it pushes to.

    A batch (one commit, one push) opens with the first request the worker takes and runs
    its steps as they come; it closes when every connected WebSocket client has a request in
    it or still on its way back (a client has one at a time), when none has come for
    ``gather_s``, after ``gather_max_s``, or at ``max_batch`` steps. Its ``next`` steps run
    last. So clients that talk at once share one batch, hear the object change together and
    are pushed to once, instead of some of them being refused because another's ``next``
    overtook what they said; a lone client's batch closes at once.

    ``checkpoint_idle_s``: after this long without a request, the worker writes the
    memory lessons the session still lists to learn again and folds the session's journal
    into ``session.json`` (:meth:`RobotSession.checkpoint`), so that turns never wait for
    the whole memory file, nor for more than one disk flush, while they keep coming. The
    memory file is written on a thread of its own (``behind``): a turn that comes while it is
    written does not wait for it; the next idle moment names it and folds.
    """

    def __init__(self, tour, *, recognise: Callable[[bytes], list[tuple[str, float]]] | None = None,
                 auto_meet: bool = True, checkpoint_idle_s: float = 1.0, max_batch: int = MAX_BATCH,
                 gather_s: float = 0.002, gather_max_s: float = 0.025):
        self.tour = tour
        self.session = tour.session
        self.recognise = recognise
        self.checkpoint_idle_s = checkpoint_idle_s
        self.max_batch = max_batch
        self.gather_s, self.gather_max_s = gather_s, gather_max_s
        self.started = time.time()
        self._jobs: queue.SimpleQueue = queue.SimpleQueue()
        self._worker = threading.Thread(target=self._work, name="robot-session", daemon=True)
        # the disk's side: batches written by the worker wait here for one flush (all of them), then
        # their answers go out, in order, while the worker goes on with the next batch
        self._written: queue.SimpleQueue = queue.SimpleQueue()
        self._flusher = threading.Thread(target=self._flush, name="robot-session-flush", daemon=True)
        self.batches = 0
        self.checkpoints = 0
        #: set when a disk flush failed: what is on disk is then unknown (the robot in memory has
        #: moved on past it), so no further step is taken; a restart goes on from what the disk kept
        self.storage_failed: ClientError | None = None
        #: the last batches' timings: where a turn's time goes on the server
        self.timings: deque[BatchTiming] = deque(maxlen=100_000)
        #: the last WebSocket turns' and nexts' seconds from the message handed to the app to the
        #: reply handed to its connection: the server's share of a turn's latency
        self.served: deque[float] = deque(maxlen=100_000)
        self._asr = ThreadPoolExecutor(1, thread_name_prefix="robot-asr")
        self.clients: set[_Client] = set()
        #: the connected WebSocket clients with no turn or next outstanding (the event loop's): an
        #: open batch waits for them (``gather_s``); the worker reads only how many there are
        self.idle: set[_Client] = set()
        self._held_back: list = []  # a job that ended a batch, taken before the queue's next
        #: requests about an object the worker has moved past, until the push that says so (the loop's)
        self._overtaken: list[tuple[str, tuple]] = []
        self._images: _Images | None = None
        self._images_lock = threading.Lock()
        first = self.session.log_since(0)[:1] if self.session.log_bytes else []
        import hashlib

        stamp = f"{tour.folder.resolve()}|{first[0].get('time') if first else ''}"
        self.id = hashlib.sha256(stamp.encode()).hexdigest()[:12]
        self._state = None
        if auto_meet and self.session.robot.current is None and tour.next_name() is not None:
            self._meet()
        self._state = self._latest = self._snapshot()  # the loop's (what clients are shown) and the worker's
        self.mark = self.session.log_bytes
        self._flusher.start()
        self._worker.start()

    @classmethod
    def from_config(cls, tour, server, **options) -> Hub:
        """A hub with the ``server`` section's settings (:class:`dialogue.config.ServerConfig`)."""
        return cls(tour, checkpoint_idle_s=server.checkpoint_idle_s, gather_s=server.gather_ms / 1000,
                   gather_max_s=server.gather_max_ms / 1000, **options)

    # -- reading (worker thread)

    def _snapshot(self) -> dict:
        robot = self.session.robot
        state = robot.state
        obj = None
        said = None
        if state is not None:
            name = state.object_id
            count = len(self._image_arrays(name)) if name in self.tour.order else 0
            picks = _spread(count, SHOWN_VIEWS)
            obj = {"id": name, "number": robot.objects, "total": len(self.tour.order),
                   "images": [f"/v1/objects/{name}/views/{i}.png" for i in picks],
                   "label": state.label, "confidence": round(float(state.confidence), 4),
                   "threshold": round(float(state.threshold), 4), "trusted": bool(state.trusted),
                   "finished": bool(state.finished), "taught": state.taught}
            for turn in reversed(state.history):
                if getattr(turn, "speaker", None) == "L" and getattr(turn, "text", None):
                    said = turn.text
                    break
        labels = list(getattr(robot.perceiver, "classes_", []) or [])
        return {"session": self.id, "seq": self.session.log_bytes, "object": obj,
                "threshold": round(float(robot.threshold), 4), "cost": float(robot.cost), "labels": labels,
                "objects_met": robot.objects, "remaining": self.tour.remaining,
                "done": state is None and self.tour.next_name() is None, "robot_said": said}

    def _image_arrays(self, name: str) -> list:
        with self._images_lock:
            if self._images is None or self._images.name != name:
                arrays = []
                current = self.session.robot.current
                views = current.views if current is not None and current.state.object_id == name else None
                if isinstance(views, (list, tuple)) and views and hasattr(views[0], "rgb"):
                    arrays = [v.rgb for v in views]
                elif hasattr(self.tour.world, "images"):
                    arrays = list(self.tour.world.images(name))
                elif views is None:
                    arrays = [v.rgb for v in self.tour.world.views(name)]
                self._images = _Images(name, arrays)
            return self._images.arrays

    def png(self, name: str, index: int) -> bytes:
        """View ``index`` of ``name`` as PNG; only the session's own objects (met or current)."""
        robot = self.session.robot
        met = set(self.tour.order[: robot.objects])
        if name not in met:
            raise ClientError(404, "not found", f"no object {name!r} in this session")
        arrays = self._image_arrays(name)
        if not 0 <= index < len(arrays):
            raise ClientError(404, "not found", f"object {name!r} has views 0..{len(arrays) - 1}")
        with self._images_lock:
            cached = self._images.png.get(index) if self._images and self._images.name == name else None
        if cached is not None:
            return cached
        import cv2

        ok, data = cv2.imencode(".png", arrays[index][:, :, ::-1])
        if not ok:  # pragma: no cover
            raise ClientError(500, "internal error", "could not encode the image")
        with self._images_lock:
            if self._images is not None and self._images.name == name:
                self._images.png[index] = data.tobytes()
        return data.tobytes()

    # -- steps (worker thread)

    def _meet(self):
        name = self.tour.next_name()
        if name is None:
            if self.session.robot.current is not None:
                self.session.close()
            return None
        views = self.tour.world.views(name)
        result = self.session.meet(views, name, views_id=self.tour.world.identity(name))
        return result

    def _check(self, session: str | None, obj: str | None) -> None:
        """A request about another session, or about an object the robot has moved on from: 409."""
        if session is not None and session != self.id:
            raise ClientError(409, "session mismatch", f"this server runs session {self.id!r}, not {session!r}: "
                              "reload the state (GET /v1/state)")
        state = self.session.robot.state
        current = state.object_id if state is not None else None
        if obj is not None and obj != current:
            # another client moved the robot on: this turn's words were about what it saw before
            raise _object_changed(obj, current)

    def _turn(self, text: str | None, hypotheses: list[tuple[str, float | None]] | None, session: str | None,
              obj: str | None = None):
        self._check(session, obj)
        robot = self.session.robot
        tutor_input: Any = text if text is not None else hypotheses
        words = text if text is not None else _joined(hypotheses)
        context = robot.state.learner_acts if robot.state is not None else ()
        if robot.current is None:
            result = self.session.farewell(tutor_input, text=words)
            if result is None:
                raise ClientError(409, "no object", "the robot has met every object of its tour; "
                                  "nothing is under discussion")
        else:
            result = self.session.answer(tutor_input, text=words)
        chosen = None
        if hypotheses:
            nlu = robot.manager.nlu
            chosen = next((t for t, _ in hypotheses if nlu.parse(t, context) == tuple(result.understood)),
                          hypotheses[0][0])
        return self._reply(result, chosen)

    def _next(self, session: str | None, obj: str | None = None):
        self._check(session, obj)
        result = self._meet()
        if result is None:
            return _Answer({"session": self.id, "robot": {"text": "", "acts": [], "action": None},
                            "understood": None, "events": []})
        return self._reply(result, None, tutor=False)

    def _reply(self, result, chosen: str | None, tutor: bool = True) -> _Answer:
        """A step's answer; its ``seq`` and ``state`` are the batch's, filled in once it is committed."""
        events = [{k: v for k, v in (("kind", e.kind), ("label", e.label), ("value", e.value)) if v is not None}
                  for e in result.events]
        return _Answer({"session": self.id,
                        "robot": {"text": result.text, "acts": acts_to_json(result.acts), "action": result.action},
                        "understood": {"acts": acts_to_json(result.understood), "confidence": result.confidence,
                                       "transcript": chosen} if tutor else None,
                        "events": events})

    # -- the event loop's side

    def _work(self) -> None:
        """The session's one worker: every job queued meanwhile runs in one batch, one commit."""
        while True:
            try:
                pending = self.session.pending_lessons or self.session.pending_journal
                idle = self.checkpoint_idle_s if pending else None
                first = self._held_back.pop() if self._held_back else self._jobs.get(timeout=idle)
            except queue.Empty:  # nobody is waiting: a good time to write the memory file and fold the journal
                if self.storage_failed is not None:
                    continue  # the disk failed: nothing more is written until a restart
                try:
                    self.checkpoints += self.session.checkpoint(behind=True)  # a turn need not wait for it
                except Exception:  # noqa: BLE001 - the lessons stay listed; the next commit tries again
                    pass
                continue
            if first is None:
                return
            if isinstance(first, _Call):
                first.run()
                continue
            self._batch(first)

    def _more(self, steps: int, opened: float) -> tuple[tuple | None, float]:
        """The open batch's next request (None: the batch closes, see the class's docstring)
        and the seconds spent waiting for it. A shutdown or a call for the worker that comes
        meanwhile closes the batch and is taken after it."""
        if steps >= self.max_batch:
            return None, 0.0
        waited = 0.0
        try:
            job = self._jobs.get_nowait()
        except queue.Empty:
            now = time.perf_counter()
            wait = min(self.gather_s, opened + self.gather_max_s - now)
            if wait <= 0 or not self.idle:  # every client's request is in (or none is connected)
                return None, 0.0
            try:
                job = self._jobs.get(timeout=wait)
            except queue.Empty:  # none came: the others are not talking now
                return None, time.perf_counter() - now
            waited = time.perf_counter() - now
        if job is None or isinstance(job, _Call):
            self._held_back.append(job)
            return None, waited
        return job, waited

    def _batch(self, first: tuple) -> None:
        if self.storage_failed is not None:
            answers = [(first[2], (False, self.storage_failed))]
            self._written.put(_Written(first[3], None, answers, None, None, True, time.perf_counter()))
            return
        jobs: list = []
        outcomes: list = []
        moves: list[int] = []  # the batch's nexts, by place: they run once it closes
        message = None
        started = time.perf_counter()
        worked = committed = started
        waited = 0.0  # of the batch's time, the waits for more requests
        timing = None
        commit = None

        def run(job) -> tuple:
            try:
                return True, job[0](*job[1])
            except ClientError as exc:  # a refusal: its traceback would hold this batch's frame in a cycle
                return False, exc.with_traceback(None)
            except BaseException as exc:  # noqa: BLE001 - answered to its caller
                return False, exc

        try:
            with self.session.batch(sync=False) as commit:
                job = first
                while job is not None:
                    jobs.append(job)
                    if job[0] == self._next:
                        moves.append(len(outcomes))
                        outcomes.append(None)
                    else:
                        outcomes.append(run(job))
                    job, wait = self._more(len(jobs), started)
                    waited += wait
                # The batch's requests were all sent before any of them was answered: the robot hears
                # every turn among them before it moves on to the next object (a WebSocket client has
                # one request in flight at a time, so no client's own order changes).
                for place in moves:
                    outcomes[place] = run(jobs[place])
                worked = time.perf_counter()
            committed = time.perf_counter()
            timing = BatchTiming(len(jobs), started - first[4], worked - started, committed - worked,
                                 gather=waited)
            self.timings.append(timing)
            if commit.lines:
                self._latest = self._snapshot()
                message = {"type": "log", "since": commit.since, "seq": commit.mark, "lines": commit.lines,
                           "state": self._latest}
            self.mark = commit.mark
        except BaseException as exc:  # noqa: BLE001 - the commit failed: nobody is told it happened
            outcomes = [(False, exc)] * len(jobs)
        self.batches += 1
        state = self._latest
        answers = []
        for job, (ok, value) in zip(jobs, outcomes, strict=True):
            if ok and isinstance(value, _Answer):
                value = {**value.body, "seq": state["seq"], "state": state}
            answers.append((job[2], (ok, value)))
        handed = time.perf_counter()
        if timing is not None:
            timing.answer = handed - committed
        self._written.put(_Written(jobs[0][3], message, answers, timing, state, commit is None or commit.durable,
                                   handed))

    def _flush(self) -> None:
        """The flusher: one disk flush for every batch written meanwhile, then their answers, in order."""
        while True:
            first = self._written.get()
            if first is None:
                return
            written = [first]
            while True:
                try:
                    more = self._written.get_nowait()
                except queue.Empty:
                    break
                if more is None:
                    self._written.put(None)
                    break
                written.append(more)
            failed = self.storage_failed
            if failed is None and not all(item.durable for item in written):
                try:
                    self.session.flush()
                except BaseException as exc:  # noqa: BLE001 - not on disk: nobody is told it happened
                    failed = self.storage_failed = ClientError(
                        503, "storage failed",
                        f"the session's last steps could not be written to disk ({type(exc).__name__}: {exc}); "
                        "the server takes no more turns: restart it to go on from what the disk kept")
            flushed = time.perf_counter()
            for item in written:
                if item.timing is not None:
                    item.timing.commit += flushed - item.handed  # until the batch is on disk
            for loop, group in groupby(written, key=attrgetter("loop")):  # one event loop's batches go out as one
                message, answers, timings, state = _pushed_together(list(group), failed)
                loop.call_soon_threadsafe(self._deliver, message, answers, timings, flushed, state)

    def _deliver(self, message, answers, timings: Sequence[BatchTiming] = (), handed: float = 0.0,
                 state: dict | None = None) -> None:
        """On the event loop: the batches' push and their answers; a client sees its line before
        its reply (the push is in every client's queue before any waiting request resumes; to
        another loop, the push is handed before the answer, so that it runs there first).

        The answers are given first: the requests waiting for them resume, and queue their
        replies, before the clients' senders wake, so that each sender sends its client's push
        and reply together and the first clients hear back while the last are still being sent
        to (the other way, every push went out before the first reply).

        The state clients are shown (:attr:`state`, a new WebSocket's hello) moves on here, with
        the push, so that no client is greeted with a state whose lines it is then pushed again."""
        taken = time.perf_counter()
        if state is not None:
            self._state = state
        here = asyncio.get_running_loop()
        elsewhere = []  # a batch may hold requests from other loops (a test client has one per connection)
        for future, outcome in answers:
            if future.get_loop() is here:
                _settle(future, outcome)
            else:
                elsewhere.append((future, outcome))
        if message is not None:
            self.broadcast(message)  # queued now: before any reply (the requests resume after this)
        for future, outcome in elsewhere:  # after the push handed to that loop, so it runs first there
            future.get_loop().call_soon_threadsafe(_settle, future, outcome)
        pushed = time.perf_counter()
        for timing in timings:
            timing.deliver, timing.push = taken - handed, pushed - taken
        if self._overtaken:
            self._refuse_overtaken()

    def on_worker(self, fn: Callable, *args, timeout: float = 60.0) -> Any:
        """Run ``fn(*args)`` on the session's worker thread, between batches, and return what it
        returns (for a setting that is the thread's own, as torch's thread count is)."""
        call = _Call(fn, args)
        self._jobs.put(call)
        if not call.done.wait(timeout):
            raise TimeoutError(f"the session's worker did not run {fn!r} within {timeout:g} s")
        ok, value = call.outcome
        if not ok:
            raise value
        return value

    async def run(self, step: Callable, *args, about: str | None = None) -> dict:
        """Queue a step for the session's worker; its answer comes once its batch is committed and pushed.

        ``about``: the object the request names. When the worker has already moved the robot
        past it (another client's ``next``, not yet on disk), no batch can take the step: it
        waits, off the worker's queue, for the push that moves the clients on too, and is
        refused with it (:meth:`_refuse_overtaken`), a batch earlier than the worker could."""
        loop = asyncio.get_running_loop()
        future = loop.create_future()
        job = (step, args, future, loop, time.perf_counter())
        if about is not None and about != _object_id(self._latest):
            self._overtaken.append((about, job))
            self._refuse_overtaken()
        else:
            self._jobs.put(job)
        try:
            return await future
        finally:  # a refusal raised here would hold this frame, and through it the future, in a cycle
            del future, job

    def _refuse_overtaken(self) -> None:
        """On the event loop: refuse the requests about an object the clients have been moved past."""
        waiting, self._overtaken = self._overtaken, []
        shown, latest = _object_id(self._state), _object_id(self._latest)
        for about, job in waiting:
            future = job[2]
            if future.done():
                continue
            if self.storage_failed is not None:
                future.set_exception(self.storage_failed)
            elif about == latest:  # the tour came back to it (an object may be met again)
                self._jobs.put(job)
            elif about != shown:
                future.set_exception(_object_changed(about, shown))
            else:  # the push that moves past it is not out yet
                self._overtaken.append((about, job))

    async def turn(self, text=None, hypotheses=None, session=None, obj=None) -> dict:
        return await self.run(self._turn, text, hypotheses, session, obj, about=self._about(session, obj))

    async def next(self, session=None, obj=None) -> dict:
        return await self.run(self._next, session, obj, about=self._about(session, obj))

    def _about(self, session: str | None, obj: str | None) -> str | None:
        """The object a step names, when only the object can refuse it (a wrong session is the worker's to say)."""
        return obj if session is None or session == self.id else None

    async def log(self, since: int) -> dict:
        def read():
            if since > self.session.log_bytes:
                raise ClientError(416, "bad mark", f"the log has {self.session.log_bytes} bytes; since={since}")
            return {"session": self.id, "seq": self.session.log_bytes, "lines": self.session.log_since(since)}

        try:
            return await self.run(read)
        except ValueError as exc:  # a mark in the middle of a line
            raise ClientError(416, "bad mark", f"since={since} is not a mark the server gave ({exc})") from None

    async def audio(self, body: bytes, session: str | None, obj: str | None = None) -> dict:
        if self.recognise is None:
            raise ClientError(503, "no recogniser", "this server has no speech recogniser (pip install "
                              "'robot-tutor[asr]')")
        from dialogue.asr import AsrError

        try:
            hyps = await asyncio.get_running_loop().run_in_executor(self._asr, self.recognise, body)
        except AsrError as exc:
            raise ClientError(400, "bad audio", str(exc)) from None
        if not hyps:
            raise ClientError(422, "nothing heard", "the recogniser heard no words in the audio")
        out = await self.turn(None, [(t, c) for t, c in hyps], session, obj)
        out["hypotheses"] = [{"transcript": t, "confidence": c} for t, c in hyps]
        return out

    @property
    def state(self) -> dict:
        return self._state

    def broadcast(self, message: dict) -> None:
        data = _json_text(message)
        here = asyncio.get_running_loop()
        for client in list(self.clients):
            if client.loop is None or client.loop is here:
                self._push(client, data)
            else:
                client.loop.call_soon_threadsafe(self._push, client, data)

    def _push(self, client: _Client, data: str) -> None:
        try:
            client.queue.put_nowait(data)
        except asyncio.QueueFull:  # a client that does not read: let it go, it can reconnect
            self.drop(client)

    def drop(self, client: _Client) -> None:
        """A WebSocket client is gone (or let go): no more pushes, and no batch waits for it."""
        self.clients.discard(client)
        self.idle.discard(client)
        if client.task is not None:
            client.task.cancel()

    def close(self) -> None:
        self._jobs.put(None)
        self._worker.join(timeout=30)
        self._written.put(None)  # after the worker's last batch: its answers go out before the files close
        self._flusher.join(timeout=30)
        self._asr.shutdown(wait=True)
        self.session.release()


def _pushed_together(written: Sequence[_Written], failed: ClientError | None) -> tuple:
    """``(message, answers, timings, state)`` of batches flushed together: one push (their lines,
    the last one's state) to every client instead of one per batch, and each answer shows the
    state the push just did. After a failed flush nothing is pushed and every answer is the failure."""
    timings = [item.timing for item in written if item.timing is not None]
    answers = [answer for item in written for answer in item.answers]
    if failed is not None:
        return None, [(future, (False, failed)) for future, _ in answers], timings, None
    messages = [item.message for item in written if item.message is not None]
    state = next((item.state for item in reversed(written) if item.state is not None), None)
    if len(written) == 1:
        return written[0].message, answers, timings, state
    message = None if not messages else {
        "type": "log", "since": messages[0]["since"], "seq": messages[-1]["seq"],
        "lines": [line for m in messages for line in m["lines"]], "state": messages[-1]["state"]}
    if state is not None:
        answers = [(future, (ok, {**value, "seq": state["seq"], "state": state}
                             if ok and isinstance(value, dict) and "state" in value else value))
                   for future, (ok, value) in answers]
    return message, answers, timings, state


def _settle(future: asyncio.Future, outcome: tuple[bool, Any]) -> None:
    """Give a waiting request its answer (or its error), unless it has stopped waiting."""
    if future.cancelled():
        return
    ok, value = outcome
    if ok:
        future.set_result(value)
    else:
        future.set_exception(value)


def _object_id(state: dict | None) -> str | None:
    """The id of the object a state shows (None: none)."""
    obj = state.get("object") if state is not None else None
    return obj["id"] if obj else None


def _object_changed(obj: str, current: str | None) -> ClientError:
    return ClientError(409, "object changed", f"this request is about {obj!r}, but the robot is now "
                       f"looking at {current!r}: nothing was done (reload the state and say it again)")


def _spread(count: int, k: int) -> list[int]:
    if count <= 0:
        return []
    if count <= k:
        return list(range(count))
    return sorted({round(i * (count - 1) / (k - 1)) for i in range(k)})


def _joined(hypotheses) -> str | None:
    return " | ".join(t for t, _ in hypotheses) if hypotheses else None


# ----------------------------------------------------------------------------- the app


def _validation_detail(exc: RequestValidationError | ValidationError) -> tuple[int, str, str]:
    errors = exc.errors()
    for e in errors:
        if e.get("type") == "json_invalid":
            ctx = e.get("ctx", {}).get("error", "")
            return 400, "malformed JSON", f"the body is not valid JSON ({ctx})" if ctx else "the body is not valid JSON"
    parts = []
    for e in errors[:5]:
        where = ".".join(str(p) for p in e.get("loc", ()) if p != "body") or "body"
        parts.append(f"{where}: {e.get('msg', 'invalid')}")
    return 422, "invalid request", "; ".join(parts)


def create_app(hub: Hub, *, token: str | None = None, limits: Limits = Limits()) -> Guard:
    """The ASGI app: the API over ``hub``, behind the :class:`Guard` (``token``: required on every request)."""
    app = FastAPI(title="robot-tutor", version="1.0",
                  description="The robot learner's session, for the tablet and other clients (API v1).",
                  openapi_url="/openapi.json")
    app.state.hub = hub

    @app.exception_handler(RequestValidationError)
    async def _invalid(request: Request, exc: RequestValidationError):
        status, error, detail = _validation_detail(exc)
        return _error(status, error, detail)

    @app.exception_handler(StarletteHTTPException)
    async def _http(request: Request, exc: StarletteHTTPException):
        names = {404: "not found", 405: "method not allowed"}
        return _error(exc.status_code, names.get(exc.status_code, "error"), str(exc.detail))

    @app.exception_handler(ClientError)
    async def _client(request: Request, exc: ClientError):
        return _error(exc.status, exc.error, exc.detail)

    @app.exception_handler(Exception)
    async def _internal(request: Request, exc: Exception):  # the session stays as it was saved
        return _error(500, "internal error", f"{type(exc).__name__}: {exc}")

    errors = {400: {"model": ErrorBody}, 401: {"model": ErrorBody}, 409: {"model": ErrorBody},
              413: {"model": ErrorBody}, 422: {"model": ErrorBody}, 429: {"model": ErrorBody}}

    @app.get("/healthz", response_model=Health, tags=["service"])
    async def healthz() -> dict:
        return {"status": "ok", "session": hub.id, "api": API_VERSION, "uptime_s": round(time.time() - hub.started, 3),
                "pending_lessons": hub.session.pending_lessons, "memory_error": hub.session.memory_error}

    @app.get("/v1/state", response_model=State, responses=errors, tags=["session"])
    async def get_state() -> dict:
        return hub.state

    @app.post("/v1/turn", response_model=TurnResponse, responses=errors, tags=["session"])
    async def post_turn(turn: TurnRequest) -> dict:
        hyps = [(h.transcript, h.confidence) for h in turn.hypotheses] if turn.hypotheses else None
        return await hub.turn(turn.text, hyps, turn.session, turn.object)

    @app.post("/v1/next", response_model=TurnResponse, responses=errors, tags=["session"])
    async def post_next(body: NextRequest | None = None) -> dict:
        return await hub.next(body.session if body else None, body.object if body else None)

    @app.post("/v1/audio", response_model=TurnResponse, responses=errors, tags=["session"],
              openapi_extra={"requestBody": {"required": True, "content": {"audio/wav": {
                  "schema": {"type": "string", "format": "binary"}}}}})
    async def post_audio(request: Request, session: str | None = Query(None, max_length=64),
                         object: str | None = Query(None, max_length=200)) -> dict:  # noqa: A002 - the API's name
        body = await request.body()
        if not body:
            raise ClientError(400, "bad audio", "the body is empty: send a 16 kHz mono 16-bit WAV file")
        return await hub.audio(body, session, object)

    @app.get("/v1/log", responses=errors, tags=["session"])
    async def get_log(since: int = Query(0, ge=0)) -> dict:
        return await hub.log(since)

    @app.get("/v1/objects/{name}/views/{index}.png", responses={404: {"model": ErrorBody}}, tags=["session"],
             response_class=Response)
    async def get_view(name: str, index: int) -> Response:
        loop = asyncio.get_running_loop()
        data = await loop.run_in_executor(None, hub.png, name, index)
        return Response(data, media_type="image/png", headers={"Cache-Control": "max-age=3600"})

    @app.websocket("/v1/ws")
    async def ws(websocket: WebSocket, since: int | None = None):
        await websocket.accept()
        client = _Client(websocket, asyncio.Queue(maxsize=2000), _Bucket(limits.ws_rate, limits.ws_burst),
                         secrets.token_hex(4), loop=asyncio.get_running_loop())
        try:
            hello: dict[str, Any] = {"type": "hello", "client": client.name, "session": hub.id, "state": hub.state}
            hub.clients.add(client)  # from here on nothing committed is missed: queued behind the hello
            hub.idle.add(client)
            if since is not None:
                try:
                    hello.update(await hub.log(min(since, hub.state["seq"])))
                except ClientError as exc:
                    hello["error"] = exc.detail
                hello["type"] = "hello"
            await websocket.send_text(_json_text(hello))
            client.task = asyncio.create_task(_sender(client))
            while True:
                raw = await websocket.receive_text()
                await _on_message(hub, client, raw, limits)
        except (WebSocketDisconnect, RuntimeError):
            pass
        finally:
            hub.drop(client)

    @app.get("/", include_in_schema=False)
    async def index(request: Request):
        page = FileResponse(WEB / "index.html", headers={"Cache-Control": "no-cache"})
        if token and request.query_params.get("token"):
            # the page's own files, images and WebSocket then carry the (already checked) token
            page.set_cookie(COOKIE, request.query_params["token"], httponly=True, samesite="strict")
        return page

    app.mount("/static", StaticFiles(directory=WEB), name="static")
    return Guard(app, token, limits)


async def _sender(client: _Client) -> None:
    try:
        while True:
            data = await client.queue.get()
            await client.ws.send_text(data)
    except (WebSocketDisconnect, RuntimeError, asyncio.CancelledError):
        pass
    except Exception:  # noqa: BLE001 - a broken connection ends this client only
        pass


async def _on_message(hub: Hub, client: _Client, raw: str, limits: Limits) -> None:
    arrived = time.perf_counter()
    step = False  # a turn or a next: its answer's time goes into hub.served

    def reply(message: dict) -> None:
        try:
            client.queue.put_nowait(_json_text(message))
        except asyncio.QueueFull:
            pass
        if step:
            hub.served.append(time.perf_counter() - arrived)
            if client in hub.clients:  # its answer is out: an open batch may wait for its next request
                hub.idle.add(client)

    if len(raw) > limits.ws_message:
        return reply({"type": "error", "status": 413, "error": "message too large",
                      "detail": f"at most {limits.ws_message} bytes"})
    if not client.bucket.take():
        return reply({"type": "error", "status": 429, "error": "too many messages",
                      "detail": f"at most {limits.ws_rate:g} messages/s"})
    try:
        message = json.loads(raw)
    except ValueError as exc:
        return reply({"type": "error", "status": 400, "error": "malformed JSON", "detail": str(exc)})
    if not isinstance(message, dict):
        return reply({"type": "error", "status": 400, "error": "bad message", "detail": "send a JSON object"})
    kind, ident = message.get("type"), message.get("id")
    step = kind in ("turn", "next")
    if step:
        hub.idle.discard(client)
    try:
        if kind == "turn":
            body = {k: v for k, v in message.items() if k not in ("type", "id")}
            turn = TurnRequest.model_validate(body)
            hyps = [(h.transcript, h.confidence) for h in turn.hypotheses] if turn.hypotheses else None
            out = await hub.turn(turn.text, hyps, turn.session, turn.object)
        elif kind == "next":
            moved = NextRequest.model_validate({k: v for k, v in message.items() if k not in ("type", "id")})
            out = await hub.next(moved.session, moved.object)
        elif kind == "state":
            out = {"state": hub.state}
        elif kind == "ping":
            out = {}
        else:
            return reply({"type": "error", "id": ident, "status": 400, "error": "bad message",
                          "detail": "type must be one of turn, next, state, ping"})
    except ValidationError as exc:
        status, error, detail = _validation_detail(exc)
        return reply({"type": "error", "id": ident, "status": status, "error": error, "detail": detail})
    except ClientError as exc:
        return reply({"type": "error", "id": ident, "status": exc.status, "error": exc.error, "detail": exc.detail})
    reply({"type": "reply", "id": ident, **out})


# ----------------------------------------------------------------------------- running it


def resolve_token(host: str, token: str | None = None, environ=None) -> tuple[str | None, bool]:
    """The token to require: given, else ``DIALOGUE_TOKEN``, else (off loopback only) a new one.

    Returns ``(token, generated)``; None on loopback with no token set.
    """
    import os

    environ = os.environ if environ is None else environ
    token = token or environ.get("DIALOGUE_TOKEN") or None
    if token is None and not is_loopback(host):
        return secrets.token_urlsafe(24), True
    return token, False


def settle(hub: Hub) -> None:
    """Ready this process to answer turns at once; call it once, before serving.

    The memory's compiled kernels are loaded now (:func:`vision.eyes.warm_up`), not during
    the first lessons a tutor waits for (about 1.5 s; a node split's and a node removal's,
    10-20 ms, came a few objects later, in the middle of a turn); torch
    computes with one thread: the memory's products are small (a lesson's views against
    its nodes), and on a busy machine each one waited for a second OpenMP thread the
    kernel had put aside (a classification took 16-19 ms instead of 1.2 ms, a lesson up to
    70 ms instead of 7, at load 7 on 2 cores; the CNN runtimes keep their own threads); and
    everything built so far is moved out of the garbage collector's reach
    (``gc.freeze``): a full collection scans every object the process holds (torch, the
    grammars, the web app), a pause of 100-400 ms in the middle of someone's turn.
    """
    import torch

    from vision.eyes import Eyes, warm_up

    torch.set_num_threads(1)
    hub.on_worker(torch.set_num_threads, 1)  # a thread's own setting (OpenMP): where the memory's work runs
    if isinstance(hub.session.robot.perceiver, Eyes):
        warm_up()
    gc.collect()
    gc.freeze()


def serve(config=None, *, host: str = "127.0.0.1", port: int = 8000, folder: str | Path | None = None,
          new: bool = False, objects: str | Sequence[str] | None = None, views: int = 30,
          setting: str | None = None, token: str | None = None, asr: bool = True, limits: Limits = Limits(),
          log_level: str = "warning", print_fn=print) -> int:
    """Run the server until interrupted: the session in ``folder`` over the embedded world (:func:`open_tour`)."""
    import uvicorn

    from dialogue.config import Config
    from dialogue.frontends import open_tour

    config = config or Config()
    token, generated = resolve_token(host, token)
    tour = open_tour(config, folder, new=new, objects=objects, views=views, setting=setting,
                     lessons_behind=config.server.lessons_behind)
    recognise = None
    if asr:
        try:
            from dialogue.asr import transcribe

            recognise = transcribe
        except ImportError:  # pragma: no cover
            recognise = None
    hub = Hub.from_config(tour, config.server, recognise=recognise)
    shown = "localhost" if is_loopback(host) else host
    url = f"http://{shown}:{port}/"
    if token is not None:
        if generated:
            print_fn(f"access token (printed once; set DIALOGUE_TOKEN to choose it): {token}")
        url += f"?token={token}"
    print_fn(f"robot-tutor server: session {hub.id} in {tour.folder}; open {url}", flush=True)
    try:
        app = create_app(hub, token=token, limits=limits)
        settle(hub)
        # no per-message deflate: every push goes to every client, and compressing it once per
        # client costs the robot's CPU more than the few kilobytes save on its own network
        uvicorn.run(app, host=host, port=port, log_level=log_level, ws_max_size=limits.ws_message,
                    ws_per_message_deflate=False)
    finally:
        hub.close()
    return 0
