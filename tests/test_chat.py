"""The chat as its users meet it: a program driving it through a pipe line by line, a person at a
terminal (a pseudo-terminal), a restart, /undo, /show, and a SIGKILL in the middle of a session.

Real components throughout: the embedded world rendered on demand, the CNN, LB-SOINN, the
shipped policies and the saved session. Objects get 8 views to keep each chat to seconds.
"""

from __future__ import annotations

import io
import json
import os
import queue
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

OBJECTS = "apple_1,apple_2,banana_1"


def chat_command(root: Path, memory: Path, *extra: str) -> list[str]:
    return [sys.executable, str(root / "chat.py"), "--memory", str(memory), "--objects", OBJECTS, "--views", "8",
            "--setting", "FT", *extra]


class Driver:
    """Another program talking to the chat: it writes a line only after reading the robot's turn."""

    def __init__(self, command: list[str], cwd: Path):
        self.process = subprocess.Popen(command, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                        stderr=subprocess.PIPE, text=True, bufsize=1, cwd=cwd)
        self.lines: list[str] = []
        self.queue: queue.Queue = queue.Queue()
        threading.Thread(target=self._pump, daemon=True).start()

    def _pump(self) -> None:
        for line in self.process.stdout:
            self.queue.put(line.rstrip("\n"))
        self.queue.put(None)

    def read_until(self, predicate, timeout: float = 60.0) -> list[str]:
        """Lines read until one satisfies ``predicate`` (that one included)."""
        got: list[str] = []
        deadline = time.monotonic() + timeout
        while True:
            try:
                line = self.queue.get(timeout=max(0.0, deadline - time.monotonic()))
            except queue.Empty:
                raise AssertionError(f"timed out; read so far: {self.lines}") from None
            if line is None:
                raise AssertionError(f"the chat ended: {self.lines}\n{self.process.stderr.read()}")
            self.lines.append(line)
            got.append(line)
            if predicate(line):
                return got

    def turn(self) -> str:
        """The robot's next turn (an ``L:`` line)."""
        return self.read_until(lambda line: line.startswith("L: "))[-1]

    def say(self, text: str) -> None:
        self.process.stdin.write(text + "\n")
        self.process.stdin.flush()

    def finish(self, timeout: float = 60) -> str:
        self.process.stdin.close()
        assert self.process.wait(timeout=timeout) == 0, self.process.stderr.read()
        rest = []
        while (line := self.queue.get(timeout=timeout)) is not None:
            rest.append(line)
        self.lines += rest
        return "\n".join(rest)


def log(folder: Path) -> list[dict]:
    return [json.loads(line) for line in (folder / "log.jsonl").read_text().splitlines()]


def test_a_program_drives_the_chat_line_by_line_and_the_robot_learns(root, tmp_path):
    """Each line is written only after the robot's answer was read: a chat that read the whole
    pipe first would never answer. Taught once, the robot recognises a new view of the apple
    and the tutor's "yes" costs less than naming it; /state, /undo and "bye" work as said."""
    chat = Driver(chat_command(root, tmp_path), root)
    assert chat.turn() == "L: what is this?"
    assert "\x1b" not in "".join(chat.lines)  # plain text on a pipe
    chat.say("it's an apple")
    assert "apple" in chat.turn()  # "okay, apple."
    chat.say("")  # the robot is done: on to the next object
    guess = chat.turn()
    assert "apple" in guess and "?" in guess  # it guesses the apple it was taught, from new views
    chat.say("yes")
    chat.turn()
    chat.say("/state")
    state = chat.read_until(lambda line: line.startswith("memory folder:"))
    assert any("labels known (1): apple" in line for line in state)
    chat.say("/undo")
    assert "forgot lesson 1 (apple)" in chat.read_until(lambda line: "forgot" in line)[-1]
    chat.say("bye")
    farewell = chat.turn()
    assert "bye" in farewell.lower() or "goodbye" in farewell.lower()
    out = chat.finish()
    assert "labels known: apple" in out  # the first lesson stays, the second was undone
    lines = log(tmp_path)
    closed = [line["outcome"] for line in lines if line.get("event") == "close"]
    assert [(o["object"], o["learned"]) for o in closed] == [("apple_1", "apple")]  # apple_2 reopened by /undo
    cost = {line["text"]: line.get("cost", 0) for line in lines if line["speaker"] == "T"}
    assert cost["yes"] < cost["it's an apple"]  # recognised, it needs less from the tutor
    assert [line["label"] for line in lines if line.get("event") == "undo"] == ["apple"]


def test_a_restart_keeps_what_was_learned_and_jsonl_and_your_own_photos(root, tmp_path):
    """The second chat, a new process, knows the apple; it is shown your own photo of one, and a
    folder of photos is a world. --jsonl prints one JSON object per turn."""
    import cv2

    from vision.datasets.synthetic import OnDemandWorld

    first = subprocess.run(chat_command(root, tmp_path), input="it's an apple\n/quit\n", capture_output=True,
                           text=True, timeout=120, cwd=root)
    assert first.returncode == 0, first.stderr
    photos = tmp_path / "photos"
    photos.mkdir()
    view = OnDemandWorld(per_object=8).views("apple_3")[3]
    cv2.imwrite(str(photos / "my_apple.png"), cv2.cvtColor(view.rgb, cv2.COLOR_RGB2BGR))
    cv2.imwrite(str(photos / "my_apple_depth.png"), view.depth)
    second = subprocess.run(
        [sys.executable, str(root / "chat.py"), "--memory", str(tmp_path), "--world", str(photos), "--jsonl",
         "--setting", "FT", "--views", "8"],
        input=f"/show {photos / 'my_apple.png'} {photos / 'my_apple_depth.png'}\nyes\n/quit\n",
        capture_output=True, text=True, timeout=120, cwd=root)
    assert second.returncode == 0, second.stderr
    turns = [json.loads(line) for line in second.stdout.splitlines()]
    meets = [t for t in turns if t.get("event") == "meet"]
    assert [m["object"] for m in meets] == ["my_apple", "my_apple"]  # the photo world's object, then /show
    assert meets[0]["label"] == "apple" and meets[0]["path"].endswith("my_apple.png")  # a restart remembers
    said = [t for t in turns if t.get("speaker") == "L" and not t.get("repeated")]
    assert said and all({"text", "acts", "confidence", "events"} <= set(t) for t in said)
    assert any(t.get("speaker") == "T" and t["text"] == "yes" and t["acts"] == [{"act": "ack", "slots": {}}]
               for t in turns)


def test_sigkill_mid_session_loses_at_most_the_turn_in_progress(root, tmp_path):
    chat = Driver(chat_command(root, tmp_path), root)
    chat.turn()
    chat.say("it's an apple")
    chat.turn()
    chat.say("")
    chat.turn()  # the robot's guess about apple_2
    chat.say("no, it's a pear")
    os.kill(chat.process.pid, signal.SIGKILL)  # the turn may be anywhere: in the pipe, learning, saving
    chat.process.wait(timeout=30)
    again = Driver(chat_command(root, tmp_path), root)
    resumed = again.read_until(lambda line: line.startswith("L: "))
    again.say("/state")
    state = again.read_until(lambda line: line.startswith("memory folder:"))
    labels = next(line for line in state if "labels known" in line)
    again.say("/quit")
    again.finish()
    tutor = [line["text"] for line in log(tmp_path) if line["speaker"] == "T"]
    assert tutor[0] == "it's an apple" and "apple" in labels  # the committed lesson survived
    if tutor[1:] == ["no, it's a pear"]:  # the turn committed before the kill: it was learned
        assert "pear" in labels and not any("carrying on" in line for line in resumed)
    else:  # it was lost: the conversation goes on about the same object, from the robot's guess
        assert tutor == ["it's an apple"] and "pear" not in labels
        assert any("carrying on with apple_2" in line for line in resumed) and "apple" in resumed[-1]


@pytest.fixture
def pexpect():
    return pytest.importorskip("pexpect")


def test_the_terminal_chat_shows_the_map_a_thumbnail_and_leaves_on_ctrl_c(root, tmp_path, pexpect):
    env = dict(os.environ, TERM="xterm-256color", COLORTERM="truecolor", PROMPT_TOOLKIT_NO_CPR="1")
    child = pexpect.spawn(sys.executable, chat_command(root, tmp_path)[1:], env=env, cwd=str(root),
                          dimensions=(50, 140), encoding="utf-8", timeout=60)
    child.logfile_read = seen = io.StringIO()
    try:
        child.expect("not yet discovered")  # the map's legend
        child.expect("apple_1_1_1_crop.png")  # the image's path, under the thumbnails
        child.expect("T:")  # the prompt
        screen = seen.getvalue()
        assert "▀" in screen and "\x1b[38;2;" in screen  # a truecolor half-block thumbnail
        assert "labels I know" in screen and "what is this?" in screen
        child.sendline("it's an apple")
        child.expect("okay")
        child.expect("T:")
        child.sendintr()  # Ctrl-C at the prompt
        child.expect("the robot is saved in")
        child.expect(pexpect.EOF)
    finally:
        child.close()
    assert child.exitstatus == 0
    assert [line["text"] for line in log(tmp_path) if line["speaker"] == "T"] == ["it's an apple"]
    assert list(tmp_path.glob("memory-*.npz"))  # the lesson is in the memory file
    assert (tmp_path / "history").read_text().count("it's an apple") == 1  # prompt_toolkit's history
