"""The chat's loop: a tour of the world's objects with you as the tutor, over a saved robot session.

:class:`Chat` picks the next object, has the :class:`~chatui.worlds.Looker` see it (and the
one after it, in the background), hands your lines to :class:`dialogue.session.RobotSession`
and shows what comes back through an output: :class:`PlainOutput` (a pipe: plain text, one
robot turn per line prefixed ``L:``), :class:`JsonlOutput` (one JSON object per turn) or
:class:`~chatui.terminal.TerminalOutput` (the rich screen). Every dialogue decision is the
robot's (:meth:`dialogue.robot.Robot.answer`, ``undo``, ``summary``); the chat only routes
lines, runs the slash commands and moves on to the next object.
"""

from __future__ import annotations

import itertools
import json
import shlex
import sys
from collections.abc import Callable, Iterator
from concurrent.futures import Future, ThreadPoolExecutor
from concurrent.futures import TimeoutError as FutureTimeout
from pathlib import Path
from typing import Any

from chatui.worlds import Looker, Sighting, photo_sighting_spec, photo_views_id
from dialogue.acts import acts_to_json

__all__ = ["HELP", "Chat", "JsonlOutput", "PlainOutput"]

HELP = """\
You are the tutor. The robot looks at one object at a time and asks, guesses, or trusts itself.
Answer in your own words: "it's a coffee mug", "yes", "no, that's a lime", "I don't know".
  (empty line)      move on to the next object once the robot is done with this one
  /next             move on now
  /show PATH [DEPTH] teach it your own photo (a depth image beside it, optional)
  /say FILE.wav     say your turn out loud: a 16 kHz mono recording, heard by the offline recogniser
  /state            threshold, labels, memory nodes, tutoring cost, objects met, Acc_loc
  /undo             forget the last lesson
  /save             save now (every turn is saved anyway)
  /quit             leave (so do "bye", Ctrl-C and end of input); the next chat carries on"""

#: Seconds a step may take before it shows progress.
PATIENCE = 1.0


class PlainOutput:
    """Plain text for a pipe: ``L: ...`` robot turns, ``T: ...`` your turns echoed, ``[...]`` notes."""

    def __init__(self, stream=None, echo: bool = True, progress_stream=None):
        self.stream = stream or sys.stdout
        self.echo = echo
        self.progress_stream = progress_stream if progress_stream is not None else sys.stderr

    def _print(self, text: str) -> None:
        print(text, file=self.stream, flush=True)

    def info(self, text: str) -> None:
        self._print(f"[{text}]")

    def help(self, text: str) -> None:
        self._print(text)

    def sighting(self, chat: Chat, sighting: Sighting, result) -> None:
        self._print(f"[{chat.status()}  ({sighting.seconds:.1f} s to look)]")

    def learner(self, chat: Chat, result) -> None:
        if result.acts:
            self._print(f"L: {result.text or '(listens)'}")

    def tutor(self, chat: Chat, text: str, result) -> None:
        if self.echo:
            self._print(f"T: {text}")

    def repeat(self, chat: Chat, text: str) -> None:
        """The robot's last words before a restart, said again."""
        self._print(f"L: {text}")

    def command(self, chat: Chat, text: str) -> None:
        if self.echo:
            self._print(f"T: {text}")

    def waiting(self, description: str) -> Callable[[], None]:
        """Progress for a slow step: a line on standard error; returns what ends it."""
        print(f"[{description} ...]", file=self.progress_stream, flush=True)
        return lambda: None

    def show(self, chat: Chat) -> None:
        """Bring the screen up to date (nothing to do on a pipe)."""


class JsonlOutput(PlainOutput):
    """One JSON object per line: turns (speaker, object, text, acts, confidence, events), arrivals, notes."""

    def _json(self, data: dict) -> None:
        self._print(json.dumps(data, ensure_ascii=False))

    def info(self, text: str) -> None:
        self._json({"info": text})

    def help(self, text: str) -> None:
        self._json({"info": text})

    def sighting(self, chat: Chat, sighting: Sighting, result) -> None:
        p = result.state.perception
        self._json({"event": "meet", "object": sighting.name, "views": sighting.views_id, "path": sighting.path,
                    "label": p.label, "confidence": p.confidence, "threshold": result.state.threshold,
                    "trusted": result.state.trusted, "seconds": round(sighting.seconds, 3)})

    def learner(self, chat: Chat, result) -> None:
        events = [{k: v for k, v in (("kind", e.kind), ("label", e.label), ("value", e.value)) if v is not None}
                  for e in result.events if e.kind != "cost"]
        if result.acts or events:
            state = result.state
            self._json({"speaker": "L", "object": state and state.object_id, "text": result.text,
                        "acts": acts_to_json(result.acts), "confidence": state and state.confidence,
                        "threshold": state and state.threshold, "events": events})

    def repeat(self, chat: Chat, text: str) -> None:
        self._json({"speaker": "L", "object": chat.robot.state.object_id, "text": text, "repeated": True})

    def command(self, chat: Chat, text: str) -> None:
        self._json({"speaker": "T", "text": text, "command": True})

    def tutor(self, chat: Chat, text: str, result) -> None:
        cost = [e.value for e in result.events if e.kind == "cost"]
        self._json({"speaker": "T", "object": result.state and result.state.object_id, "text": text,
                    "acts": acts_to_json(result.understood), "confidence": result.confidence,
                    "events": [{"kind": "cost", "value": c} for c in cost]})


class Chat:
    """The tour of ``world`` (chatui.worlds) in ``order`` (object names), over a RobotSession (:meth:`attach`)."""

    def __init__(self, world, order, looker: Looker, output, *, folder: Path):
        self.session = self.robot = None
        self.world = world
        self.order = list(order)
        self.looker = looker
        self.out = output
        self.folder = folder
        self.stepper = ThreadPoolExecutor(1, thread_name_prefix="step")
        self.cells: dict[str, str] = {}
        self.sighting_now: Sighting | None = None
        self.transcript: list[tuple[str, str]] = []

    def attach(self, session) -> Chat:
        """The robot session to talk through (opened with ``views_of=chat.views_of``)."""
        self.session, self.robot = session, session.robot
        for line in session.log():
            if line.get("event") == "close":
                self._record(line["outcome"])
            elif line.get("speaker") in ("L", "T") and line.get("text"):
                self.transcript.append((line["speaker"], line["text"]))
        self.transcript = self.transcript[-14:]
        return self

    # -- what the screen and the notes say

    def status(self) -> str:
        robot = self.robot
        return (f"object {len(self.met()) or 1} of {len(self.order)} | threshold {robot.threshold:.2f} | "
                f"cost so far {robot.cost:g} | knows {len(self.labels())} label(s)")

    def labels(self) -> dict[str, int]:
        lessons = getattr(self.robot.perceiver, "lessons", ()) or ()
        counts = {label: 0 for label in getattr(self.robot.perceiver, "classes_", [])}
        for lesson in lessons:
            counts[lesson.label] = counts.get(lesson.label, 0) + 1
        return counts

    def met(self) -> set[str]:
        met = set(self.cells)
        if self.robot.state is not None:
            met.add(self.robot.state.object_id)
        return met & set(self.order)

    def _record(self, outcome: dict) -> None:
        self.cells[outcome["object"]] = ("recognised" if outcome["correct"] else
                                         "taught" if outcome["learned"] else "unsettled")

    def note(self, text: str) -> None:
        self.transcript.append(("note", text))
        self.out.info(text)

    # -- slow things, with progress

    def wait(self, future: Future, description: str) -> Any:
        """The future's result; progress is shown when it takes longer than a second. Ctrl-C while a
        step runs lets the step finish (it saves itself) and then leaves."""
        try:
            return future.result(timeout=PATIENCE)
        except FutureTimeout:
            pass
        except KeyboardInterrupt:
            future.result()
            raise
        done = self.out.waiting(description)
        try:
            return future.result()
        except KeyboardInterrupt:
            future.result()
            raise
        finally:
            done()

    def step(self, description: str, fn: Callable[[], Any]) -> Any:
        return self.wait(self.stepper.submit(fn), description)

    # -- seeing objects

    def _loader(self, name: str):
        def load():
            views, view, path = self.world.look(name)
            return views, view, path, self.world.views_id(name), self.world.category_of(name)
        return load

    def see(self, name: str) -> Sighting:
        future = self.looker.see(name, self._loader(name))
        return self.wait(future, f"looking at {name} (rendering its views, computing their features)")

    def views_of(self, views_id: str):
        """The features of a resumed object's views (the session's ``views_of``); None if gone."""
        photo = photo_sighting_spec(views_id)
        if photo is not None:
            if not photo[0].is_file():
                return None
            return self.wait(self.looker.see(views_id, self._photo_loader(*photo)), "looking again").features
        name = self.world.name_of(views_id)
        if name is None:
            return None
        return self.wait(self.looker.see(name, self._loader(name)), f"looking at {name} again").features

    def _photo_loader(self, path: Path, depth: Path | None):
        def load():
            from vision.sources import ImageSource

            source = ImageSource(path, depth)
            return source, source.views()[0], str(path), photo_views_id(path, depth), None
        return load

    def next_name(self, after: str | None = None) -> str | None:
        met = self.met()
        skip = {after} if after else set()
        return next((n for n in self.order if n not in met and n not in skip), None)

    def prefetch(self) -> None:
        upcoming = self.next_name(after=self.robot.state.object_id if self.robot.state else None)
        if upcoming is not None:
            self.looker.see(upcoming, self._loader(upcoming))
        self.looker.warm()

    # -- the tour

    def _close(self) -> None:
        if self.robot.current is not None:
            outcome = self.step("closing the object", self.session.close)
            self._record(outcome.as_dict())

    def meet(self, sighting: Sighting) -> Any:
        if self.robot.current is not None:
            self._close()
        result = self.step(f"classifying {sighting.name}", lambda: self.session.meet(
            sighting.features, sighting.name, views_id=sighting.views_id))
        self.sighting_now = sighting
        self.transcript.append(("note", f"-- {sighting.name}"))
        self.out.sighting(self, sighting, result)
        state = result.state
        if state.trusted:
            self.note(f"classified: {state.label} ({state.confidence:.2f} > {state.threshold:.2f}): "
                      "trusted, no question")
        self._said(result)
        self.prefetch()
        return result

    def _said(self, result) -> None:
        if result.acts:
            self.transcript.append(("L", result.text or "(listens)"))
        self.out.learner(self, result)

    def advance(self) -> bool:
        """Meet the next object of the tour, and on past those the robot trusts; False at the end."""
        while True:
            name = self.next_name()
            if name is None:
                if self.robot.current is not None:
                    self._close()
                self.note("every object has been met: /show PATH teaches me your own, /quit leaves")
                return False
            result = self.meet(self.see(name))
            if not result.state.trusted:
                return True
            self.out.show(self)

    def start(self) -> bool:
        """Carry on with the object under discussion, or meet the next one."""
        robot = self.robot
        if robot.current is not None and not robot.state.finished:
            name = robot.state.object_id
            if name in self.order:
                self.sighting_now = self.see(name)
            self.note(f"carrying on with {name}")
            said = [text for speaker, text in self.transcript if speaker == "L"]
            if said:
                self.out.repeat(self, said[-1])
            self.prefetch()
            return True
        return self.advance()

    def leave(self) -> None:
        """Close an object whose dialogue is over (one still open is resumed by the next chat)."""
        if self.robot.current is not None and self.robot.state.finished:
            self._close()
        self.stepper.shutdown(wait=True)

    # -- your lines

    def handle(self, line: str) -> bool:
        """One line from the tutor; False when the chat should end."""
        text = line.strip()
        if text.startswith("/"):
            return self.command(text)
        robot = self.robot
        if robot.current is None:
            if text:
                result = self.step("thinking", lambda: self.session.farewell(text))
                if result is not None:  # "bye" with nothing in front of the robot
                    self.transcript.append(("T", text))
                    self.out.tutor(self, text, result)
                    self._said(result)
                    return False
                self.note("no object in front of me: /next, /show PATH, or /quit")
            return True
        done = robot.state.finished
        if not text:
            if done:
                self.advance()
            else:
                self.note("I am waiting for your answer (/next moves on)")
            return True
        result = self.step("thinking", lambda: self.session.answer(text))
        self.transcript.append(("T", text))
        self.out.tutor(self, text, result)
        self._said(result)
        if result.event("bye") is not None:
            return False
        if result.state.finished and not result.acts and done:
            self.advance()  # your closing words ("good job") after the robot was done: on to the next
        return True

    def command(self, text: str) -> bool:
        try:
            words = shlex.split(text)
        except ValueError as exc:
            self.note(f"{text}: {exc}")
            return True
        name, args = words[0].lower(), words[1:]
        self.out.command(self, text)
        if name in ("/quit", "/stop", "/exit"):
            return False
        if name == "/help":
            self.out.help(HELP)
        elif name == "/next":
            self.advance()
        elif name == "/show":
            self.show_photo(args)
        elif name == "/state":
            self.state()
        elif name == "/say":
            return self.say(args)
        elif name == "/undo":
            undone = self.step("forgetting", self.session.undo)
            if undone is None:
                self.note("nothing to undo: I have no lessons")
            else:
                lesson, label = undone
                self.note(f"forgot lesson {lesson} ({label}); I now know: {', '.join(self.labels()) or 'nothing'}")
        elif name == "/save":
            self.step("saving", self.session.save)
            self.note(f"saved in {self.folder}")
        else:
            self.note(f"unknown command {name}: /help lists them")
        return True

    def say(self, args: list[str]) -> bool:
        """A tutor turn from a recording: the recogniser's n-best list goes to the robot as it is."""
        if len(args) != 1 or not Path(args[0]).expanduser().is_file():
            self.note("usage: /say FILE.wav  (a recording of your turn, 16 kHz mono WAV)")
            return True
        from dialogue.asr import transcribe

        try:
            hypotheses = self.step("listening", lambda: transcribe(Path(args[0]).expanduser()))
        except (ValueError, OSError, RuntimeError) as exc:
            self.note(f"{args[0]}: {exc}")
            return True
        if not hypotheses:
            self.note(f"{args[0]}: I heard nothing I could make out")
            return True
        self.note("heard: " + " | ".join(f"{t} ({c:.2f})" if c is not None else t for t, c in hypotheses[:3]))
        if self.robot.current is None:
            self.note("no object in front of me: /next, /show PATH, or /quit")
            return True
        best = hypotheses[0][0]
        result = self.step("thinking", lambda: self.session.answer(hypotheses))
        self.transcript.append(("T", best))
        self.out.tutor(self, best, result)
        self._said(result)
        return result.event("bye") is None

    def show_photo(self, args: list[str]) -> None:
        if not args or len(args) > 2:
            self.note("usage: /show PATH [DEPTH]  (an image file; a depth image beside it, optional)")
            return
        path, depth = Path(args[0]).expanduser(), Path(args[1]).expanduser() if len(args) > 1 else None
        for p in (path, depth):
            if p is not None and not p.is_file():
                self.note(f"{p}: no such image file")
                return
        views_id = photo_views_id(path, depth)
        try:
            sighting = self.wait(self.looker.see(views_id, self._photo_loader(path.resolve(), depth and depth.resolve())),
                                 f"looking at {path.name}")
        except (ValueError, OSError) as exc:
            self.note(f"{path}: {exc}")
            return
        self.meet(Sighting(path.stem, views_id, sighting.features, sighting.view, sighting.path, None,
                           sighting.seconds))

    def state(self) -> None:
        s = self.robot.summary()
        acc = ", ".join(f"{a:.2f}" for a in s["acc_loc"]) or "no bin finished yet"
        self.out.help(
            f"threshold {s['threshold']:.2f} | labels known ({len(s['labels'])}): {', '.join(s['labels']) or 'none'}\n"
            f"memory: {s['nodes']} nodes, {s['lessons']} lessons | tutoring cost so far {s['cost']:g}\n"
            f"objects met {s['objects']} ({s['bins']} bins of {self.robot.bin_size} finished, {s['in_bin']} in this one)"
            f" | Acc_loc of the last bins: {acc}\nmemory folder: {self.folder}")

    # -- the simulated tutor

    def demo(self, objects: int = 4) -> None:
        """The simulated tutor (the n-gram model, speaking through its templates) teaches a few objects."""
        import numpy as np

        from dialogue.simulator import TutorSimulator

        tutor = TutorSimulator.from_config(self.robot.config)
        rng = np.random.default_rng(self.robot.config.seed)
        self.note("demo: the simulated tutor plays the tutor")
        robot = self.robot
        for _ in range(objects):
            if robot.current is None or robot.state.finished:
                if self.next_name() is None:
                    break
                self.meet(self.see(self.next_name()))
            sighting = self.sighting_now
            truth = sighting.category if sighting is not None else None
            if truth is None:
                self.note("the simulated tutor knows only the embedded world's and a dataset's objects")
                break
            while not robot.state.finished and robot.current.turns < robot.config.dialogue.max_turns:
                meant, words, _ = tutor.respond(robot.state.history, {"obj": truth}, rng)
                result = self.step("thinking", lambda w=words, m=meant: self.session.hear(w, spoken=m))
                self.transcript.append(("T", words or "(says nothing)"))
                self.out.tutor(self, words or "(says nothing)", result)
                self._said(result)
            self._close()
        self.leave()


def lines_from(stream) -> Iterator[str]:
    """Lines as they arrive (never the whole stream first); stops at end of input."""
    while True:
        line = stream.readline()
        if not line:
            return
        yield line.rstrip("\n")


def run_piped(chat: Chat, stream) -> None:
    """The chat over a pipe: the first object is met before anything is read, so a driver that
    waits for the robot's turn before answering never deadlocks; no input at all: the demo."""
    chat.start()
    lines = lines_from(stream)
    pending: list[str] = []
    for line in lines:
        if line.strip():
            pending.append(line)
            break
        pending.append(line)
    else:
        chat.demo()
        return
    try:
        for line in itertools.chain(pending, lines):  # not a list: lines are read as they come
            if not chat.handle(line):
                break
    finally:
        chat.leave()

