"""A robot session saves itself after every step, survives SIGKILL, and is held by one process."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
import session_driver
from stub_perception import CentroidPerceiver

from dialogue.acts import parse_acts
from dialogue.session import SessionError, SessionLocked

DRIVER = Path(session_driver.__file__)


def comparable(log):
    """The log without its clock and the restarts' own lines."""
    return [{k: v for k, v in line.items() if k != "time"} for line in log if line.get("event") != "resume"]


def summary(session):
    robot = session.robot
    return {"bins": [b.as_dict() for b in robot.bins], "pending": [o.as_dict() for o in robot.pending],
            "threshold": robot.threshold, "cost": robot.cost, "objects": robot.objects,
            "state": robot.state, "learned": robot.perceiver.learned, "memory_version": robot.memory_version}


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The whole scripted session, never interrupted."""
    folder = tmp_path_factory.mktemp("reference")
    with session_driver.open_session(folder) as session:
        session_driver.drive(session)
        return summary(session), comparable(session.log())


def test_the_scripted_session_teaches_and_trusts(reference):
    final, log = reference
    assert len(final["bins"]) == 3 and final["objects"] == 12 and final["pending"] == []
    assert sum(b["trusted"] for b in final["bins"]) > 0  # it came to trust its eyes
    assert [line["event"] for line in log if line.get("event") == "bin"] == ["bin"] * 3
    turns = [line for line in log if line["speaker"] in ("T", "L")]
    assert turns and all(isinstance(line["acts"], list) for line in turns)
    assert any(line.get("cost") == 5.0 for line in turns if line["speaker"] == "T")


def test_a_restarted_process_continues_the_same_conversation(tmp_path, reference):
    session = session_driver.open_session(tmp_path)
    robot = session.robot
    for obj in session_driver.ORDER[:5]:
        session.meet(obj.test_views, obj.object_id, views_id=obj.object_id)
        if not robot.state.finished:
            session.hear(session_driver.tutor_turn(robot.state.history, obj.label))
    middle = summary(session)
    session.release()
    again = session_driver.open_session(tmp_path)  # a new robot from the folder alone
    assert summary(again) == middle
    session_driver.drive(again)
    assert summary(again) == reference[0]
    assert comparable(again.log()) == reference[1]
    again.release()


@pytest.mark.parametrize("point, n", [("step", 3), ("step", 12), ("commit", 7), ("commit", 20),
                                      ("replace", 5), ("replace", 9)])
def test_a_session_killed_at_any_point_loads_and_loses_at_most_the_step_in_progress(tmp_path, reference, point, n):
    killed = subprocess.run([sys.executable, str(DRIVER), str(tmp_path), point, str(n)], capture_output=True,
                            text=True, timeout=120)
    assert killed.returncode == -9, killed.stderr  # SIGKILL, mid-session
    with session_driver.open_session(tmp_path) as session:
        log = comparable(session.log())
        assert log == reference[1][:len(log)]  # a prefix of the real log: no torn or invented line
        assert not list(tmp_path.glob(".*.tmp")) and len(list(tmp_path.glob("memory-*.npz"))) <= 1
        session_driver.drive(session)  # and it carries on to the very same end
        assert summary(session) == reference[0]
        assert comparable(session.log()) == reference[1]


def test_a_second_process_is_refused(tmp_path):
    with session_driver.open_session(tmp_path):
        other = subprocess.run([sys.executable, "-c", (
            f"import sys; sys.path.insert(0, {str(DRIVER.parent)!r})\n"
            "import session_driver\n"
            "from dialogue.session import SessionLocked\n"
            "try:\n"
            f"    session_driver.open_session({str(tmp_path)!r})\n"
            "except SessionLocked as exc:\n"
            "    print(exc); sys.exit(3)\n")],
            capture_output=True, text=True, timeout=120)
        assert other.returncode == 3, other.stderr
        assert "in use by process" in other.stdout
        with pytest.raises(SessionLocked, match="in use"):
            session_driver.open_session(tmp_path)
    session_driver.open_session(tmp_path).release()  # free again once the first let go


def test_a_folder_of_another_version_is_refused(tmp_path):
    session_driver.open_session(tmp_path).release()
    document = json.loads((tmp_path / "session.json").read_text())
    document["version"] = 99
    (tmp_path / "session.json").write_text(json.dumps(document))
    with pytest.raises(SessionError, match="version 99 is not supported.*another version"):
        session_driver.open_session(tmp_path)
    (tmp_path / "session.json").write_text("{ not json")
    with pytest.raises(SessionError, match="session.json:1: corrupt JSON"):
        session_driver.open_session(tmp_path)


def test_the_memory_is_written_only_when_it_changed(tmp_path):
    session = session_driver.open_session(tmp_path)
    obj = session_driver.ORDER[0]
    session.meet(obj.test_views, obj.object_id, views_id=obj.object_id)
    assert session.memory_file is None  # nothing learned yet
    session.hear(parse_acts(f"inform(obj={obj.label})"))
    first = session.memory_file
    assert first is not None and (tmp_path / first).exists()
    stamp = (tmp_path / first).stat().st_mtime_ns
    session.hear(parse_acts("ack()"))  # the closing "good job": nothing new to learn
    assert session.memory_file == first and (tmp_path / first).stat().st_mtime_ns == stamp
    session.release()
    assert CentroidPerceiver.load(tmp_path / first).learned == [obj.label]


# -- the front end's steps: a polite goodbye, /undo, the log since a mark (the chat uses them)

def _eyes_session(folder):
    import numpy as np

    from dialogue.config import Config
    from dialogue.robot import load_robot
    from dialogue.session import RobotSession
    from vision.eyes import Eyes

    rng = np.random.default_rng(0)
    views = {name: (rng.normal(0, 0.05, (6, 16)) + centre).astype(np.float32)
             for name, centre in (("apple_1", np.eye(16)[0]), ("lime_1", np.eye(16)[5]))}
    robot = load_robot(Eyes(seed=0), Config(), "FT")
    session = RobotSession(folder, robot, views_of=lambda name: views[name], load_perceiver=Eyes.load)
    return session, views


def test_bye_is_answered_with_a_goodbye_and_the_object_stays_open(tmp_path):
    session, views = _eyes_session(tmp_path)
    with session:
        session.meet(views["apple_1"], "apple_1", views_id="apple_1")
        mark = session.log_bytes
        result = session.answer("bye")
        assert [a.name for a in result.acts] == ["bye"] and result.event("bye") is not None
        assert result.text and "?" not in result.text
        assert [line["speaker"] for line in session.log_since(mark)] == ["T", "L"]
        assert session.log_since(session.log_bytes) == []
    again, _ = _eyes_session(tmp_path)
    with again:
        assert again.robot.state.object_id == "apple_1" and not again.robot.state.finished
        answered = again.answer("it's an apple")  # and any other turn is the plain dialogue
        assert answered.event("learned") is not None and again.robot.perceiver.classes_ == ["apple"]


def test_undo_forgets_the_last_lesson_in_the_memory_file_and_the_log(tmp_path):
    session, views = _eyes_session(tmp_path)
    with session:
        session.meet(views["apple_1"], "apple_1", views_id="apple_1")
        session.answer("this is an apple")
        session.meet(views["lime_1"], "lime_1", views_id="lime_1")
        session.answer("a lime")
        assert session.robot.perceiver.classes_ == ["apple", "lime"]
        assert session.undo() == (1, "lime")
        state = session.robot.state
        assert state.taught is None and not state.finished  # the current object may be taught anew
        assert session.robot.summary()["labels"] == ["apple"]
        undo = [line for line in session.log() if line.get("event") == "undo"]
        assert undo == [{**undo[0], "lesson": 1, "label": "lime", "object": "lime_1"}]
    again, _ = _eyes_session(tmp_path)  # a new process: the memory file says the same
    with again:
        assert again.robot.perceiver.classes_ == ["apple"]
        outcome = again.close()
        assert outcome.learned is None  # closing the reopened object learned nothing
        assert again.undo() == (0, "apple") and again.undo() is None
        assert again.robot.summary()["labels"] == [] and again.robot.summary()["objects"] == 2


def test_a_goodbye_with_no_object_in_front_of_the_robot(tmp_path):
    session, _ = _eyes_session(tmp_path)
    with session:
        assert session.farewell("what a nice day") is None
        mark = session.log_bytes
        result = session.farewell("ok bye")
        assert [a.name for a in result.acts] == ["bye"] and result.text
        assert [(line["speaker"], line["acts"]) for line in session.log_since(mark)] == \
            [("T", [{"act": "bye", "slots": {}}]), ("L", [{"act": "bye", "slots": {}}])]


# -- group commit and a memory that may lag (what the server uses)

def test_a_batch_commits_its_steps_with_one_disk_flush_and_nothing_before(tmp_path, monkeypatch):
    import os

    import dialogue.session as session_module

    session = session_driver.open_session(tmp_path)
    objects = session_driver.ORDER[:3]
    synced, flushed = [], []
    real, real_data = os.fsync, session_module._datasync
    monkeypatch.setattr(session_module.os, "fsync", lambda fd: (synced.append(fd), real(fd))[1])
    monkeypatch.setattr(session_module, "_datasync", lambda fd: (flushed.append(fd), real_data(fd))[1])
    start = session.log_bytes
    with session.batch() as commit:
        for obj in objects:
            session.meet(obj.test_views, obj.object_id, views_id=obj.object_id)
            with session.batch():  # a batch in a batch is part of it
                session.hear(parse_acts(f"inform(obj={obj.label})"))
        assert session.log_bytes == start and session.log_since(start) == []  # nothing on disk yet
    # every step's lines and the session: one journal record, one flush; the log is synced at folds only
    assert flushed == [session._journal.fileno()] and session._log.fileno() not in synced
    assert commit.since == start and commit.mark == session.log_bytes > start
    assert commit.lines == session.log_since(start)
    assert [line["object"] for line in commit.lines if line["speaker"] == "T"] == [o.object_id for o in objects]
    session.release()
    with session_driver.open_session(tmp_path) as again:
        assert again.robot.objects == 3 and again.robot.perceiver.learned == [o.label for o in objects]


def last_commit(folder) -> dict:
    """The session document of the journal's last record: what a load would go by."""
    lines = (folder / "journal.jsonl").read_bytes().splitlines()
    return json.loads(lines[-1])["session"] if lines else json.loads((folder / "session.json").read_text())


def _lagging(folder, behind=3):
    from dialogue.session import RobotSession

    return RobotSession(folder, session_driver.make_robot(), lessons_behind=behind,
                        views_of=lambda views_id: session_driver.BY_ID[views_id].test_views)


def test_a_lagging_memory_lists_its_lessons_and_a_clean_release_writes_them(tmp_path):
    session = _lagging(tmp_path)
    robot = session.robot
    for obj in session_driver.ORDER[:2]:
        session.meet(obj.test_views, obj.object_id, views_id=obj.object_id)
        while not robot.state.finished:
            session.hear(session_driver.tutor_turn(robot.state.history, obj.label))
    document = last_commit(tmp_path)
    assert session.memory_file is None and session.pending_lessons == 2  # no memory file written yet
    assert document["version"] == 3 and [e["views"] for e in document["relearn"]] == \
        [o.object_id for o in session_driver.ORDER[:2]]
    assert session.checkpoint() and session.pending_lessons == 0 and session.memory_file is not None
    folded = json.loads((tmp_path / "session.json").read_text())
    assert folded["version"] == 3 and "relearn" not in folded  # the session is open: a journal may follow
    session.meet(session_driver.ORDER[2].test_views, session_driver.ORDER[2].object_id,
                 views_id=session_driver.ORDER[2].object_id)
    session.hear(parse_acts(f"inform(obj={session_driver.ORDER[2].label})"))
    assert session.pending_lessons == 1
    session.release()
    document = json.loads((tmp_path / "session.json").read_text())
    assert document["version"] == 1 and "relearn" not in document
    with pytest.raises(SessionError, match="learned again from their views"):
        (tmp_path / "session.json").write_text(json.dumps({**document, "version": 2, "relearn": [
            {"views": "o1", "label": "x", "lesson": None}]}))
        from dialogue.session import RobotSession

        RobotSession(tmp_path, session_driver.make_robot())  # no world: the lessons cannot be learned again


def test_a_lagging_memory_learns_its_lessons_again_and_ends_as_a_plain_session(tmp_path, reference):
    session = _lagging(tmp_path)
    session_driver.drive(session)
    assert summary(session) == reference[0] and comparable(session.log()) == reference[1]


LAGGING_DRIVER = """
import sys
sys.path.insert(0, {tests!r})
import session_driver
from dialogue.session import RobotSession
point, n = {point!r}, {n}
owner, name = (RobotSession, "_commit") if point == "step" else (RobotSession, "_append_journal")
session_driver._kill_on(owner, name, n)  # SIGKILL at the n-th call
session = RobotSession({folder!r}, session_driver.make_robot(), lessons_behind=3,
                       views_of=lambda views_id: session_driver.BY_ID[views_id].test_views)
session_driver.drive(session)
"""


@pytest.mark.parametrize("point, n", [("step", 9), ("step", 16), ("commit", 9), ("commit", 14)])
def test_a_lagging_session_killed_loads_its_lessons_from_their_views(tmp_path, reference, point, n):
    code = LAGGING_DRIVER.format(tests=str(DRIVER.parent), point=point, n=n, folder=str(tmp_path))
    killed = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert killed.returncode == -9, killed.stderr
    assert "relearn" in last_commit(tmp_path)  # killed with lessons to learn again
    with _lagging(tmp_path) as session:
        log = comparable(session.log())
        assert log == reference[1][:len(log)]
        session_driver.drive(session)
        assert summary(session) == reference[0] and comparable(session.log()) == reference[1]


# -- the journal: one flush per commit, and what a machine that lost power still holds


def _abandon(session) -> None:
    """The process dies here (no fold, no checkpoint): its files are closed as the kernel would."""
    session._journal.close()
    session._log.close()
    session._lock.close()
    session._journal = session._log = session._lock = None


@pytest.mark.parametrize("session_json", ["as folded", "torn", "missing"])
def test_the_journal_alone_brings_back_every_commit_a_power_loss_kept(tmp_path, reference, session_json):
    session = session_driver.open_session(tmp_path)  # opening folds: what is on disk for sure from here on
    durable = {name: (tmp_path / name).read_bytes() for name in ("session.json", "log.jsonl")}
    robot = session.robot
    for obj in session_driver.ORDER[:5]:
        session.meet(obj.test_views, obj.object_id, views_id=obj.object_id)
        while not robot.state.finished:
            session.hear(session_driver.tutor_turn(robot.state.history, obj.label))
    before, log = summary(session), comparable(session.log())
    assert session.pending_journal > 0 and json.loads((tmp_path / "session.json").read_text())["version"] == 3
    assert json.loads((tmp_path / "session.json").read_text())["robot"]["objects"] == 0  # the last fold's
    _abandon(session)
    # the power went: nothing that was not synced reached the disk, only the journal's records did
    (tmp_path / "log.jsonl").write_bytes(durable["log.jsonl"])
    if session_json == "as folded":
        (tmp_path / "session.json").write_bytes(durable["session.json"])
    elif session_json == "torn":
        (tmp_path / "session.json").write_bytes(durable["session.json"][:40])
    else:
        (tmp_path / "session.json").unlink()
    with open(tmp_path / "journal.jsonl", "ab") as fh:
        fh.write(b'{"commit": 999, "since": 0, "da')  # and a record it was writing when it died
    with session_driver.open_session(tmp_path) as again:
        assert summary(again) == before and comparable(again.log()) == log
        assert again.pending_journal == 0  # loading folded the journal into session.json
        session_driver.drive(again)
        assert summary(again) == reference[0] and comparable(again.log()) == reference[1]
    assert json.loads((tmp_path / "session.json").read_text())["version"] == 1  # released: as older builds read


def test_a_journal_that_disagrees_with_the_session_is_refused_by_name(tmp_path):
    session = session_driver.open_session(tmp_path)
    obj = session_driver.ORDER[0]
    session.meet(obj.test_views, obj.object_id, views_id=obj.object_id)
    session.hear(parse_acts(f"inform(obj={obj.label})"))
    _abandon(session)
    records = (tmp_path / "journal.jsonl").read_bytes().splitlines(keepends=True)
    (tmp_path / "journal.jsonl").write_bytes(b"".join(records[1:]))  # a record after the fold is gone
    folded = json.loads((tmp_path / "session.json").read_text())["commit"]
    with pytest.raises(SessionError, match=f"journal.jsonl: its first record after commit {folded} is commit "
                                           f"{folded + 2}: the journal and session.json disagree"):
        session_driver.open_session(tmp_path)


def test_an_unsynced_batch_waits_for_a_flush_unless_it_replaced_the_memory_file(tmp_path, monkeypatch):
    import dialogue.session as session_module

    session = session_driver.open_session(tmp_path)
    flushed, real = [], session_module._datasync
    monkeypatch.setattr(session_module, "_datasync", lambda fd: (flushed.append(fd), real(fd))[1])
    first, second = session_driver.ORDER[:2]
    with session.batch(sync=False) as commit:
        session.meet(first.test_views, first.object_id, views_id=first.object_id)
        session.hear(parse_acts(f"inform(obj={first.label})"))  # the first memory file: none to replace
    assert not commit.durable and flushed == []  # written, the disk not waited for
    session.flush()
    assert flushed == [session._journal.fileno()]
    with session.batch(sync=False) as commit:
        session.meet(second.test_views, second.object_id, views_id=second.object_id)
        session.hear(parse_acts(f"inform(obj={second.label})"))  # a new memory file replaces the first
    assert commit.durable and len(flushed) == 2  # the record naming it is on disk before the old one goes
    assert len(list(tmp_path.glob("memory-*.npz"))) == 1
    session.release()
    with session_driver.open_session(tmp_path) as again:
        assert again.robot.perceiver.learned == [first.label, second.label]


@pytest.fixture
def held_writes(monkeypatch):
    """Memory files written behind the steps wait for ``gate``; ``started`` says one began."""
    import threading

    from vision.eyes import Eyes

    gate, started = threading.Event(), threading.Event()
    saver = Eyes.saver

    def held_saver(self):
        write = saver(self)

        def slow(path):
            started.set()
            assert gate.wait(30)
            return write(path)
        return slow

    monkeypatch.setattr(Eyes, "saver", held_saver)
    return gate, started


def _teaching(folder, lessons_behind=2):
    """A real-eyes tour of feature rows, and a step that teaches its next object (its labels so far)."""
    from server_world import tour

    t = tour(folder, lessons_behind=lessons_behind)
    labels: list[str] = []

    def teach():
        name = t.next_name()
        label = name.rsplit("_", 1)[0]
        t.session.meet(t.world.views(name), name, views_id=t.world.identity(name))
        t.session.hear(f"this is a {label.replace('_', ' ')}")
        labels.append(label)

    return t, teach, labels


def test_a_memory_file_past_the_lag_is_written_behind_the_steps_and_a_crash_meanwhile_loses_nothing(
        tmp_path, held_writes):
    """Past ``lessons_behind`` the memory file is written on a thread of its own: the steps go on
    (listing their lessons) and the first commit after it is on disk names it."""
    import shutil

    from server_world import tour

    gate, started = held_writes
    folder = tmp_path / "session"
    t, teach, labels = _teaching(folder)
    session = t.session
    for _ in range(3):
        teach()
    assert started.wait(10)  # the third lesson passed the lag: its file is being written ...
    teach()  # ... and a step does not wait for it
    assert session.memory_file is None and session.pending_lessons == 4
    assert not list(folder.glob("memory-*.npz"))
    crashed = tmp_path / "crashed"  # the folder as a kill now would leave it (the write not done)
    shutil.copytree(folder, crashed, ignore=shutil.ignore_patterns("lock"))
    gate.set()
    session._wait_writing()
    written = tmp_path / "written"  # a kill after the file was written, before a commit named it
    shutil.copytree(folder, written, ignore=shutil.ignore_patterns("lock"))
    (crashed / ".memory-000003.npz.1234.abcd.tmp").write_bytes(b"PK\x03\x04 cut short")  # killed mid-write
    teach()  # the next commit names the file written (the memory as of the third lesson)
    assert session.memory_file == "memory-000003.npz" and session.pending_lessons == 2
    assert last_commit(folder)["memory"] == "memory-000003.npz"
    assert [e["label"] for e in last_commit(folder)["relearn"]] == labels[3:]
    session.release()
    assert (written / "memory-000003.npz").exists()
    for where, taught in ((folder, labels), (crashed, labels[:4]), (written, labels[:4])):
        again = tour(where, lessons_behind=2)
        assert list(again.session.robot.perceiver.classes_) == list(dict.fromkeys(taught))
        assert [p.name for p in where.glob("memory-*.npz")] == [again.session.memory_file]  # strays removed
        assert not list(where.glob(".*.tmp"))
        again.session.release()


def test_an_idle_checkpoint_writes_the_memory_behind_and_folds_once_it_is_on_disk(tmp_path, held_writes):
    gate, started = held_writes
    folder = tmp_path / "session"
    t, teach, labels = _teaching(folder, lessons_behind=8)
    session = t.session
    teach()
    teach()
    assert session.pending_lessons == 2 and not session.checkpoint(behind=True)  # started, not on disk yet
    assert started.wait(10)
    teach()  # a turn meanwhile does not wait for the file
    assert session.pending_lessons == 3 and session.memory_file is None
    gate.set()
    session._wait_writing()
    assert session.checkpoint(behind=True)  # on disk: named, and the journal folded into session.json
    folded = json.loads((folder / "session.json").read_text())
    assert folded["memory"] == session.memory_file == "memory-000002.npz"
    assert [e["label"] for e in folded["relearn"]] == labels[2:] and session.pending_journal == 0
    session.release()


def test_a_corrected_lesson_is_listed_not_written_and_a_crash_then_loses_nothing(tmp_path):
    """The tutor takes a label back ("no, it's an apple"): the lesson it replaces is forgotten and
    the new one learned, and neither rewrites the memory file inside the turn (it grows with every
    lesson kept: 40-90 ms at 200). Both are listed; a folder copied as a kill would leave it
    loads to the same memory, forgetting the taken-back lesson again."""
    import shutil

    import numpy as np
    from server_world import tour

    folder = tmp_path / "session"
    t = tour(folder, lessons_behind=3)
    session = t.session
    name = t.next_name()
    views = t.world.views(name)
    session.meet(views, name, views_id=t.world.identity(name))
    session.hear("this is a lime")
    session.hear("no, it's an apple")
    assert session.robot.current.learned == "apple" and session.memory_file is None
    assert not list(folder.glob("memory-*.npz"))
    document = last_commit(folder)
    assert document["version"] == 4  # readers that would not forget the lesson refuse it
    assert [(e["label"], e.get("replaces")) for e in document["relearn"]] == [("lime", None), ("apple", 0)]
    live = session.robot.perceiver
    crashed = tmp_path / "crashed"
    shutil.copytree(folder, crashed, ignore=shutil.ignore_patterns("lock"))
    again = tour(crashed, lessons_behind=3).session
    loaded = again.robot.perceiver
    assert loaded.classes_ == live.classes_ and [x.label for x in loaded.lessons] == ["apple"]
    np.testing.assert_array_equal(loaded.network.predict_proba(views.rows), live.network.predict_proba(views.rows))
    again.release()
    session.release()
    assert json.loads((folder / "session.json").read_text())["version"] == 1  # written, nothing listed
