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


def run_in_process(command: list[str], typed: str, root: Path, monkeypatch) -> int:
    """The chat's own ``main`` with ``typed`` on its standard input, in this process."""
    import chat as chat_program

    monkeypatch.chdir(root)
    monkeypatch.setattr(sys, "stdin", io.StringIO(typed))
    monkeypatch.setattr(signal, "signal", lambda *a: None)  # keep pytest's own SIGTERM handler
    return chat_program.main(command[2:])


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


def test_a_restart_keeps_what_was_learned_and_jsonl_and_your_own_photos(root, tmp_path, monkeypatch):
    """The second chat, a new process, knows the apple; it is shown your own photo of one, and a
    folder of photos is a world. --jsonl prints one JSON object per turn. A third chat on the
    same folder while it is held is refused."""
    import cv2

    from vision.datasets.synthetic import OnDemandWorld

    # the first chat runs in this process (a process of its own costs seconds); the second is a new one
    assert run_in_process(chat_command(root, tmp_path), "it's an apple\n/quit\n", root, monkeypatch) == 0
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
    with open(tmp_path / "lock") as held:  # a chat holding the folder refuses a second one
        import fcntl

        fcntl.flock(held.fileno(), fcntl.LOCK_EX)
        refused = subprocess.run(chat_command(root, tmp_path), input="", capture_output=True, text=True,
                                 timeout=120, cwd=root)
    assert refused.returncode == 2 and "in use" in refused.stderr and "Traceback" not in refused.stderr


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
    for inherited in ("COLUMNS", "LINES"):  # pytest-xdist's workers export 80x24, which rich obeys over the pty's size
        env.pop(inherited, None)
    child = pexpect.spawn(sys.executable, chat_command(root, tmp_path)[1:], env=env, cwd=str(root),
                          dimensions=(50, 140), encoding="utf-8", timeout=60)
    child.logfile_read = seen = io.StringIO()
    try:
        child.expect("not yet discovered")  # the map's legend
        child.expect("apple_1_1_1_crop.png")  # the image's path, under the thumbnails
        # the prompt, once prompt_toolkit reads keys (bracketed paste on): typing earlier could be lost
        child.expect_exact("\x1b[?2004h")
        child.expect("T:")
        screen = seen.getvalue()
        assert "▀" in screen and "\x1b[38;2;" in screen  # a truecolor half-block thumbnail
        assert "labels I know" in screen and "what is this?" in screen
        child.sendline("it's an apple")
        child.expect("okay")
        child.expect_exact("\x1b[?2004h")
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


# -- the front end's parts, in process (no CNN)

def test_worlds_are_told_apart_and_give_views_the_eyes_take(tmp_path):
    import cv2

    from chatui.worlds import CameraWorld, EmbeddedWorld, ImageWorld, WashingtonWorld, open_world
    from vision.datasets.synthetic import WorldSpec, generate_world
    from vision.eyes import Eyes

    root = generate_world(tmp_path / "tiny", WorldSpec(seed=3, categories=("apple",), instances=1, frames=2),
                          workers=1)
    washington = open_world(str(root), per_object=4)
    assert isinstance(washington, WashingtonWorld) and washington.instances == ("apple_1",)
    views, view, path = washington.look("apple_1")
    assert len(views) == 4 and path.endswith("_crop.png") and view.depth is not None
    assert washington.name_of(washington.views_id("apple_1")) == "apple_1"
    assert Eyes().identity(views).startswith("sha256:")  # the eyes take the world's views as they are
    photos = tmp_path / "photos"
    (photos / "mug").mkdir(parents=True)
    for target in (photos / "lime.png", photos / "mug" / "a.png", photos / "mug" / "b.png"):
        cv2.imwrite(str(target), cv2.cvtColor(view.rgb, cv2.COLOR_RGB2BGR))
    cv2.imwrite(str(photos / "lime_depth.png"), view.depth)
    images = open_world(str(photos))
    assert isinstance(images, ImageWorld) and set(images.instances) == {"lime", "mug"}  # the depth is a companion
    assert len(images.look("mug")[0]) == 2 and images.category_of("lime") is None
    assert images.look("lime")[1].depth is not None
    assert isinstance(open_world("camera:0"), CameraWorld)
    embedded = open_world(None, per_object=2)
    assert isinstance(embedded, EmbeddedWorld) and embedded.name_of(embedded.views_id("apple_2")) == "apple_2"
    with pytest.raises(ValueError, match="not a folder"):
        open_world(str(tmp_path / "nowhere"))


def test_the_screen_draws_labels_map_legend_dialogue_and_thumbnails():
    from rich.console import Console

    from chatui.screen import Scene, half_blocks, render
    from vision.datasets.synthetic import OnDemandWorld

    view = OnDemandWorld(per_object=1).views("apple_1")[0]
    assert half_blocks(view.rgb, 10).plain.count("▀") == 10 * 6  # 68x60 at 10 wide: 12 pixels, 6 rows
    scene = Scene(status="[object 2 of 3]", labels={"apple": 2}, order=["apple_1", "apple_2", "lime_1"],
                  cells={"apple_1": "taught"}, current="apple_2", transcript=[("L", "is this an apple?")],
                  view=view, path="data/apple_1_1_1_crop.png")
    console = Console(record=True, width=120, color_system="truecolor", force_terminal=True)
    console.print(render(scene))
    text = console.export_text()
    for expected in ("labels I know", "apple", "the world", "not yet discovered", "L: is this an apple?",
                     "RGB", "normals", "apple_1_1_1_crop.png", "○ R ·"):
        assert expected in text, expected
    plain = Console(record=True, width=120, color_system=None)
    plain.print(render(scene, colour=False))
    text = plain.export_text()
    assert "▀" not in text and "crop.png" in text  # no colour: the path alone


def test_say_sends_a_recording_through_the_offline_recogniser(root, tmp_path, monkeypatch, capsys):
    """/say FILE.wav: real speech (espeak-ng) through pocketsphinx, its n-best list to the robot."""
    import shutil

    if shutil.which("espeak-ng") is None and not os.environ.get("CI"):
        pytest.skip("espeak-ng is not installed (.ci/run installs it)")
    from dialogue.asr import speak, write_wav

    wav = write_wav(tmp_path / "yes.wav", speak("yes"))
    code = run_in_process(chat_command(root, tmp_path / "memory", "--objects", "apple_1", "--views", "4"),
                          f"/say {wav}\n/say {tmp_path / 'missing.wav'}\n/quit\n", root, monkeypatch)
    out = capsys.readouterr().out
    assert code == 0
    assert "[heard: " in out  # the recogniser's hypotheses, shown before the robot answers
    assert "usage: /say FILE.wav" in out  # a missing recording is a clear word, not a crash
    heard = [line for line in log(tmp_path / "memory") if line["speaker"] == "T"]
    assert len(heard) == 1 and heard[0]["text"]  # one tutor turn, from the recording


def test_serve_starts_the_robot_s_server(root, tmp_path):
    import socket
    import urllib.request

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    server = subprocess.Popen([sys.executable, str(root / "chat.py"), "--serve", "--port", str(port), "--memory",
                               str(tmp_path / "memory"), "--objects", "apple_1", "--views", "4"],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        while True:
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{port}/healthz", timeout=2) as reply:
                    assert reply.status == 200
                    break
            except OSError:
                assert server.poll() is None, server.stderr.read()
                assert time.monotonic() < deadline, "the server did not come up"
                time.sleep(0.3)
        from websockets.sync.client import connect

        with connect(f"ws://127.0.0.1:{port}/v1/ws") as ws:  # a client offering per-message deflate
            assert json.loads(ws.recv())["type"] == "hello"
            assert "permessage-deflate" not in (ws.response.headers.get("Sec-WebSocket-Extensions") or "")
    finally:
        server.send_signal(signal.SIGINT)
        server.wait(timeout=60)
    assert (tmp_path / "memory" / "session.json").exists()  # the same saved session the chat holds
