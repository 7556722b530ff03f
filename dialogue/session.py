"""A robot session that saves itself: the chat, the server and the experiment all hold one.

:class:`RobotSession` wraps a :class:`~dialogue.robot.Robot` and a folder. After
every step (an object met, a tutor turn, an object closed) it writes, in this
order:

1. the step's lines to ``log.jsonl`` (one JSON object per line: time, object,
   speaker, text, acts, confidence, cost, events);
2. the perceiver's memory, only when it changed, to a new ``memory-<n>.npz``
   (atomically and durably);
3. one record to ``journal.jsonl``, synced to disk: the commit point. The record
   holds the step's log lines and the session document: the memory file's name,
   the log's committed length, the threshold, the bin accounting, the current
   object (its information state and its views' identity), the random
   generator's state and the policies' identities.

One disk flush per step instead of three (the log, session.json's temporary file,
its folder), and no rename (ext4 flushes a renamed file's data at once): under
load each costs milliseconds. The journal is folded into ``session.json`` now and
then (when it passes ``JOURNAL_LIMIT`` bytes, at a :meth:`~RobotSession.checkpoint`,
at a clean :meth:`~RobotSession.release`, when the folder is loaded): the log and
``session.json`` are written and synced, then the journal is emptied. So while a
session is open, ``session.json`` is its last fold and the journal holds the
commits after it.

A process killed at any moment leaves a folder that loads: ``session.json`` is
either the old or the new fold, and the journal's records past it are replayed
(the last whole record's document wins; the lines they hold are put back into
the log if the machine lost them); the log is cut back to the length the
document names (a half-written line, or the lines of a step that never
committed, go) and memory files it does not name are removed. So at most the
step in progress is lost, also when the machine loses power. The folds of an
open session write version 3, so that a reader that knows no journal refuses the
folder of a process that died; a clean release writes version 1 (or 2). A folder is held by one process at a time (an advisory lock the kernel
drops when the process dies); a second one is refused with a clear message. A
folder written by another format version is refused too.

Group commit (:meth:`RobotSession.batch`): inside ``with session.batch():`` the
steps' lines are held and written together at the end, in one journal record with
one flush; a caller that answers nobody before the block ends keeps the same
guarantee per batch (a server answers a turn only once it is on disk). With
``batch(sync=False)`` the flush is left to :meth:`RobotSession.flush`, which
another thread may call for every batch written meanwhile.

A memory that may lag (``lessons_behind=k``): writing the whole memory file for
every lesson costs more the more the robot knows, so a session may leave up to
``k`` lessons out of it. Each is recorded in ``session.json`` instead (its views'
identity and its label: the ``relearn`` list) and learned again from those views
when the folder is loaded; :meth:`RobotSession.checkpoint` writes the memory and
empties the list (a clean :meth:`~RobotSession.release` does). When the list
passes ``k``, a perceiver with ``saver()`` has its memory written behind the steps,
on a thread of its own, while the list goes on growing; the first commit after the
file is on disk names it and keeps only the lessons it lacks. Only a plain lesson
is deferred (the current object's first, from the views it was classified by), or
one that replaces it (the tutor took its label back: listed with the lesson it
replaces, forgotten again on load); a lesson forgotten otherwise rewrites the memory
at once. A folded ``session.json`` with a ``relearn`` list is version 2; without one
it is version 1, as before; with a replacement in the list, version 4 (open or
folded): older readers refuse exactly the folders they would misread.

>>> import tempfile
>>> from dialogue.acts import parse_acts
>>> from dialogue.manager import DialogueManager
>>> from dialogue.perception import Perception
>>> from dialogue.policies.rules import load_rules
>>> from dialogue.config import PROJECT_ROOT
>>> folder = tempfile.mkdtemp()
>>> make = lambda: Robot(DialogueManager(load_rules(PROJECT_ROOT / "policies" / "rules.yaml")))
>>> with RobotSession(folder, make()) as session:
...     session.begin(Perception("lemon", 0.7)).acts
(Act('polar(obj=lemon)'),)
>>> with RobotSession(folder, make()) as again:   # another process would see the same
...     again.hear(parse_acts("reject(); inform(obj=lime)")).acts
(Act('ack(obj=lime)'),)
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Future, ThreadPoolExecutor, wait
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from dialogue.acts import Act, acts_to_json
from dialogue.manager import TurnResult, TutorInput
from dialogue.perception import Perception
from dialogue.robot import BinRecord, CurrentObject, ObjectOutcome, Robot
from dialogue.state import state_from_json, state_to_json
from robotio.atomic import (
    FormatError,
    TornFile,
    _fsync_dir,
    read_versioned_json,
    remove_leftovers,
    write_versioned_json,
)
from robotio.lock import try_lock

__all__ = ["FORMAT", "VERSION", "Commit", "RobotSession", "SessionError", "SessionLocked", "policy_identity"]

FORMAT = "robot-tutor/session"
VERSION = 1
#: The version of a session.json that lists lessons to learn again (``relearn``).
VERSION_RELEARN = 2
#: The version of a session.json whose journal may hold commits past the last fold (replayed on load).
VERSION_JOURNAL = 3
#: As VERSION_JOURNAL, with a ``relearn`` list that replaces a lesson (an entry with ``replaces``:
#: that lesson is forgotten, then the entry's learned): a reader that did not forget it would
#: hold another memory, so only this version's readers take it.
VERSION_REPLACE = 4
STATE_FILE = "session.json"
LOG_FILE = "log.jsonl"
JOURNAL_FILE = "journal.jsonl"
LOCK_FILE = "lock"
#: The journal is folded into session.json (and emptied) once it holds this many bytes.
JOURNAL_LIMIT = 8 * 1024 * 1024
#: Flush a file's data (and the size it grew to) to disk; fsync where there is no fdatasync.
_datasync = getattr(os, "fdatasync", os.fsync)


class SessionError(RuntimeError):
    """A session folder that cannot be used as asked (locked, of another version, inconsistent)."""


class SessionLocked(SessionError):
    """Another process holds the session folder."""


def policy_identity(policy: Any) -> str | None:
    """A short, stable name for a policy's content: its kind and a digest of what it decides by."""
    if policy is None:
        return None
    parts: list[Any] = [type(policy).__name__]
    table = getattr(policy, "table", None)
    if table is not None:
        parts.append(table.to_json())
    rules = getattr(policy, "rules", None)
    if rules is not None and hasattr(rules, "model_dump"):
        parts.append(rules.model_dump(mode="json"))
    fallback = getattr(policy, "fallback", None)
    if fallback is not None:
        parts.append(policy_identity(fallback))
    for name in ("value", "min_visits", "min_advantage"):
        if hasattr(policy, name):
            parts.append([name, getattr(policy, name)])
    for name in ("backoff", "levels"):  # how a backed-off table reads its rows (None: no backoff, as before)
        if getattr(policy, name, None) is not None:
            parts.append([name, getattr(policy, name)])
    digest = hashlib.sha256(json.dumps(parts, sort_keys=True, default=str).encode()).hexdigest()[:16]
    return f"{parts[0]}:{digest}"


def _event_json(events) -> list[dict]:
    return [{k: v for k, v in (("kind", e.kind), ("label", e.label), ("value", e.value)) if v is not None}
            for e in events]


def _jsonable(value: Any) -> Any:
    """``value`` if JSON can hold it exactly (a lesson id), else None."""
    try:
        return value if json.loads(json.dumps(value)) == value else None
    except (TypeError, ValueError):
        return None


@dataclass
class Commit:
    """What a :meth:`RobotSession.batch` committed: the log lines and the log marks around them.

    Filled in when the batch's block ends: ``lines`` are the log's new lines (the
    dicts written, in order), ``since`` the log's committed length before them and
    ``mark`` after them (a :attr:`RobotSession.log_bytes`).
    """

    since: int
    mark: int | None = None
    lines: list[dict] = field(default_factory=list)
    #: False after ``batch(sync=False)``: written, not yet on disk until :meth:`RobotSession.flush`
    durable: bool = True


class RobotSession:
    """``robot`` bound to ``folder``: every step is logged and saved before it returns.

    ``views_of(views_id)`` gives back the views of an object a restarted process
    resumes (its views are not saved, only their identity); without it a resumed
    object cannot be learned and a restart says so in the log.
    ``load_perceiver(path)`` reads a saved memory (default: the perceiver's class's
    ``load``). The perceiver must have ``save(path)`` for its memory to be kept.
    ``lessons_behind``: how many plain lessons the memory file may lag behind (kept
    in ``session.json`` and learned again on load; module docstring); 0, the
    default, writes the memory at every step that changed it. It needs ``views_of``.
    """

    def __init__(self, folder: str | Path, robot: Robot, *, views_of: Callable[[str], Any] | None = None,
                 load_perceiver: Callable[[Path], Any] | None = None, lessons_behind: int = 0):
        if lessons_behind < 0:
            raise ValueError(f"lessons_behind must be >= 0, got {lessons_behind}")
        self.folder = Path(folder)
        self.robot = robot
        self.views_of = views_of
        self.load_perceiver = load_perceiver
        if lessons_behind and views_of is None:
            raise ValueError("lessons_behind needs views_of: a lesson left out of the memory file is learned "
                             "again from its views")
        self.lessons_behind = lessons_behind
        self.folder.mkdir(parents=True, exist_ok=True)
        self._lock = self._acquire_lock()
        self._log = None
        self._journal = None
        self._journal_bytes = 0  # what the journal holds past the last fold
        self._folded_final = False  # session.json is a clean release's (no journal may follow)
        self._commits = 0  # commits this folder has had: the journal's records are numbered by it
        self._held: list[dict] | None = None  # a batch's lines, until it commits
        self.memory_file: str | None = None
        self._file_version = robot.memory_version  # the memory version the memory file holds ...
        self._relearn: list[dict] = []  # ... and the lessons after it, one version each
        self._writer = None  # the thread that writes memory files behind the steps (made on first use)
        self._writing: tuple[int, str, Future] | None = None  # (version, file, its write) in progress
        #: why the last memory file written behind the steps is not on disk (None: it is); its
        #: lessons stay listed, so nothing is lost, but the list grows until a write succeeds
        self.memory_error: str | None = None
        self.policies = {"dialogue": policy_identity(robot.manager.policy),
                         "threshold": policy_identity(robot.threshold_policy)}
        self.policies_changed: dict[str, tuple[str | None, str | None]] = {}
        try:
            journal = self.folder / JOURNAL_FILE
            if (self.folder / STATE_FILE).exists() or (journal.exists() and journal.stat().st_size):
                self._restore()
            else:
                self._log_bytes = 0
                self._open_log(truncate=True)
                self._save([{"time": round(time.time(), 3), "speaker": "robot", "event": "start",
                             "policies": self.policies}])
                self._fold()  # a new folder's first session.json is on disk before anyone is answered
        except BaseException:
            self.release()
            raise

    # -- the robot's verbs, saved

    def meet(self, views: Any, object_id: str | None = None, *, views_id: str | None = None,
             truth: str | None = None, learn_views: Any = None) -> TurnResult:
        """A new object (the one before is closed and logged first)."""
        lines = self._close_lines() if self.robot.current is not None else []
        with self._noting_lessons():
            result = self.robot.meet(views, object_id, truth=truth, learn_views=learn_views, views_id=views_id)
        self._save(lines + self._arrival_lines(result))
        return result

    def begin(self, perception: Perception, object_id: str | None = None, *, views: Any = None,
              views_id: str | None = None, truth: str | None = None) -> TurnResult:
        """A new object already classified (a robot without eyes)."""
        lines = self._close_lines() if self.robot.current is not None else []
        with self._noting_lessons():
            result = self.robot.begin(perception, object_id, truth=truth, views=views, views_id=views_id)
        self._save(lines + self._arrival_lines(result))
        return result

    def hear(self, tutor_input: TutorInput, *, spoken: Sequence[Act] | None = None, text: str | None = None
             ) -> TurnResult:
        """A tutor turn and the learner's answer. ``text`` is what to log as the tutor's words."""
        before = self.robot.state
        with self._noting_lessons():
            result = self.robot.hear(tutor_input, spoken=spoken)
        self._save(self._turn_lines(before, tutor_input, text, result))
        return result

    def _turn_lines(self, before, tutor_input: TutorInput, text: str | None, result: TurnResult) -> list[dict]:
        """The log lines of one tutor turn and the learner's answer.

        The tutor's words are ``text``, the text input, or an ASR n-best list's best
        hypothesis (the whole list is logged beside it).
        """
        nbest = None
        if not isinstance(tutor_input, str) and tutor_input and all(isinstance(h, tuple) for h in tutor_input):
            nbest = [[h[0], h[1]] for h in tutor_input]
        words = text if text is not None else tutor_input if isinstance(tutor_input, str) else \
            (nbest[0][0] if nbest else None)
        lines = [self._line("T", words, result.understood, confidence=result.confidence, hypotheses=nbest,
                            cost=result.state.cost - (before.cost if before is not None else 0.0),
                            events=[e for e in result.events if e.kind == "cost"]),
                 self._learner_line(result, skip_cost=True)]
        return [line for line in lines if line is not None]

    def close(self) -> ObjectOutcome:
        """End the current object; its outcome (and the bin's, when the bin closed) goes to the log."""
        lines = self._close_lines()
        self._save(lines)
        return self._last_outcome

    # -- log lines

    def _line(self, speaker: str, text: str | None, acts: Sequence[Act] = (), **extra: Any) -> dict:
        state = self.robot.state
        line = {"time": round(time.time(), 3), "object": state.object_id if state is not None else None,
                "speaker": speaker, "text": text, "acts": acts_to_json(tuple(acts))}
        for key, value in extra.items():
            if key == "events":
                value = _event_json(value)
                if not value:
                    continue
            if value is not None:
                line[key] = value
        return line

    def _learner_line(self, result: TurnResult, skip_cost: bool = False) -> dict | None:
        events = [e for e in result.events if not (skip_cost and e.kind == "cost")]
        if not result.acts and not events:
            return None
        return self._line("L", result.text, result.acts, events=events)

    def _arrival_lines(self, result: TurnResult) -> list[dict]:
        state = result.state
        p = state.perception
        arrival = self._line("robot", None, event="meet", views=self.robot.current.views_id,
                             perception={"label": p.label, "confidence": p.confidence,
                                         "shares": {str(k): float(v) for k, v in p.shares.items()}},
                             threshold=state.threshold)
        learner = self._learner_line(result)
        return [arrival] + ([learner] if learner else [])

    def _close_lines(self) -> list[dict]:
        bins_before = len(self.robot.bins)
        object_id = self.robot.state.object_id
        outcome = self.robot.close()
        self._last_outcome = outcome
        line = {"time": round(time.time(), 3), "object": object_id, "speaker": "robot", "text": None,
                "acts": [], "event": "close", "outcome": outcome.as_dict()}
        lines = [line]
        if len(self.robot.bins) > bins_before:
            lines.append({"time": round(time.time(), 3), "object": None, "speaker": "robot", "text": None,
                          "acts": [], "event": "bin", "bin": self.robot.bins[-1].as_dict()})
        return lines

    # -- saving

    @contextmanager
    def batch(self, *, sync: bool = True) -> Iterator[Commit]:
        """Group commit: the steps taken inside the block are written together when it ends.

        Their log lines go to ``log.jsonl``, the memory (if it changed) and one journal
        record with one flush, in the usual order, so the folder holds the state
        after the whole block or, after a crash, the state before it. Until the block
        ends nothing of it is on disk: answer no one about its steps before then. The
        block commits even when it raises (its steps did change the robot). The
        :class:`Commit` yielded is filled in then. A batch inside a batch is part of
        the outer one.

        ``sync=False``: the batch's journal record is written but not flushed (unless it
        names a new memory file), so that the caller may take its next steps while the
        disk works; its ``Commit.durable`` is False until :meth:`flush`, which another
        thread may call. Answer no one about such a batch before the flush returns.
        """
        if self._held is not None:
            yield Commit(self._log_bytes)
            return
        commit = Commit(self._log_bytes)
        self._held = []
        try:
            yield commit
        finally:
            lines, self._held = self._held, None
            commit.durable = self._commit(lines, sync=sync)
            commit.lines, commit.mark = lines, self._log_bytes

    def _save(self, lines: Sequence[dict]) -> None:
        """A step's save: at once, or with its batch."""
        if self._held is not None:
            self._held.extend(lines)
            return
        self._commit(lines)

    def _commit(self, lines: Sequence[dict], *, checkpoint: bool = False, sync: bool = True) -> bool:
        """Write a step's (or batch's) lines, memory and journal record; True once it is on disk."""
        data = "".join(json.dumps(line, ensure_ascii=False, allow_nan=False) + "\n" for line in lines)
        since = self._log_bytes
        if data:
            encoded = data.encode("utf-8")
            self._log.write(encoded)
            self._log.flush()  # not synced: the journal's record holds these lines until the next fold
            self._log_bytes += len(encoded)
        old_memory = self.memory_file
        if checkpoint:
            self._wait_writing()
        self._adopt_written()
        version = self.robot.memory_version
        listed = self._file_version + len(self._relearn) == version  # every lesson since the file is listed
        covered = listed and len(self._relearn) <= self.lessons_behind
        if version != self._file_version and (checkpoint or not covered):
            if listed and not checkpoint and hasattr(self.robot.perceiver, "saver"):
                self._write_behind(version)  # the list stands in until that file is on disk
            else:
                self._drop_writing()
                if self._can_save_memory():  # a new file: session.json still names the old one until step 3
                    name = f"memory-{version:06d}.npz"
                    self.robot.perceiver.save(self.folder / name)
                    self.memory_file = name
                self._file_version = version
                self._relearn = []
        self._commits += 1
        document = {"format": FORMAT, "version": self._version(VERSION_JOURNAL), **self._document()}
        replaced = old_memory is not None and old_memory != self.memory_file
        sync = sync or replaced  # the old memory file goes only once a synced record names the new one
        self._append_journal({"commit": self._commits, "since": since, "data": data, "session": document}, sync)
        if replaced:
            (self.folder / old_memory).unlink(missing_ok=True)
        if self._journal_bytes > JOURNAL_LIMIT:
            self._fold()
            sync = True
        return sync

    # -- the memory file written behind the steps (lessons_behind > 0)

    def _write_behind(self, version: int) -> None:
        """Start writing the memory as it is now (``version``) on a thread of its own.

        Used when the listed lessons pass ``lessons_behind``: the whole memory file costs more
        with every lesson kept (measured: 20 ms at 30 lessons, 140 ms at 200), and a step that
        waited for it kept everyone waiting. Meanwhile the list goes on growing and the journal
        keeps naming the old file, so a crash at any moment loads as before; the first commit
        after the file is on disk names it (:meth:`_adopt_written`). One file at a time."""
        if self._writing is not None:
            return
        if self._writer is None:
            self._writer = ThreadPoolExecutor(1, thread_name_prefix="robot-memory")
        name = f"memory-{version:06d}.npz"
        write = self.robot.perceiver.saver()  # the memory's arrays copied here, between steps
        self._writing = (version, name, self._writer.submit(write, self.folder / name))

    def _adopt_written(self) -> None:
        """A memory file written behind the steps and on disk becomes the session's memory file."""
        if self._writing is None or not self._writing[2].done():
            return
        version, name, done = self._writing
        self._writing = None
        held = version - self._file_version
        failed = done.exception()
        if failed is not None or not 0 <= held <= len(self._relearn):
            (self.folder / name).unlink(missing_ok=True)  # not written: the list still holds its lessons
            if failed is not None:  # the next commit tries again; until then the folder's reader is told
                self.memory_error = f"{name}: {type(failed).__name__}: {failed}"
            return
        self.memory_error = None
        self.memory_file, self._file_version = name, version
        self._relearn = self._relearn[held:]  # the lessons the new file does not hold yet

    def _wait_writing(self) -> None:
        if self._writing is not None:
            wait([self._writing[2]])

    def _drop_writing(self) -> None:
        """A memory file being written behind is not needed (the memory is written now): let it go."""
        if self._writing is not None:
            version, name, done = self._writing
            self._writing = None
            wait([done])
            (self.folder / name).unlink(missing_ok=True)

    def _append_journal(self, record: dict, sync: bool = True) -> None:
        """The commit point: one record, synced (the memory file it names is already on disk)."""
        encoded = (json.dumps(record, ensure_ascii=False, allow_nan=False) + "\n").encode("utf-8")
        self._journal.write(encoded)
        self._journal.flush()
        if sync:
            _datasync(self._journal.fileno())
        self._journal_bytes += len(encoded)

    def flush(self) -> None:
        """Put every commit written so far on disk (one flush for all the ``batch(sync=False)`` ones).

        Safe from a thread other than the one taking the steps: it only syncs the journal's file."""
        journal = self._journal
        if journal is not None:
            _datasync(journal.fileno())

    def _fold(self, final: bool = False) -> None:
        """Make the log and ``session.json`` durable, then empty the journal (whose records they now hold).

        ``final``: no commit follows (a clean release), so the version an older reader knows."""
        if self._log is None:
            return
        self._log.flush()
        os.fsync(self._log.fileno())
        version = self._version(VERSION_JOURNAL if not final else VERSION_RELEARN if self._relearn else VERSION)
        write_versioned_json(self.folder / STATE_FILE, FORMAT, version, self._document())
        self._folded_final = final
        self._journal.seek(0)  # the next record goes at the start (the file may not be in append mode)
        self._journal.truncate(0)
        os.fsync(self._journal.fileno())
        self._journal_bytes = 0

    def _version(self, version: int) -> int:
        """The version a document is written with: VERSION_REPLACE while a listed lesson replaces one."""
        return VERSION_REPLACE if any("replaces" in entry for entry in self._relearn) else version

    def _can_save_memory(self) -> bool:
        return self.robot.perceiver is not None and hasattr(self.robot.perceiver, "save")

    @contextmanager
    def _noting_lessons(self) -> Iterator[None]:
        """Record the step's lesson for ``relearn`` when it is a plain one (module docstring)."""
        robot = self.robot
        version, before = robot.memory_version, robot.current
        learned = before.learned if before is not None else None
        replaced = _jsonable(before.lesson) if learned is not None else None
        yield
        current = robot.current
        plain = (self.lessons_behind and robot.memory_version == version + 1 and current is before
                 and current is not None and current.learned is not None
                 and current.views_id is not None and current.learn_views is current.views
                 and version == self._file_version + len(self._relearn))
        # the object's first lesson, or the tutor took its label back (that lesson forgotten, this one learned)
        if plain and (learned is None or (replaced is not None and current.learned != learned
                                          and hasattr(robot.perceiver, "forget"))):
            entry = {"views": current.views_id, "label": current.learned, "lesson": _jsonable(current.lesson)}
            if learned is not None:
                entry["replaces"] = replaced
            self._relearn.append(entry)

    def save(self) -> None:
        """Save now (every step already did; for a caller that changed the robot directly)."""
        self._save(())

    def checkpoint(self, *, final: bool = False, behind: bool = False) -> bool:
        """Write the memory the ``relearn`` list stands in for and fold the journal into
        ``session.json``, now (False: it had nothing to write).

        For a caller with time to spare (a server between turns): the next load then has
        nothing to learn again nor to replay. Inside a batch it waits for the batch's end.
        ``final``: the last one before a release (module docstring: versions).
        ``behind``: the memory file is written on its own thread (as past ``lessons_behind``),
        so that a step asked for meanwhile does not wait for it: this call starts it and
        answers False while it is being written; a call after it is on disk names it and folds.
        """
        if not (self._relearn or self._journal_bytes or (final and not self._folded_final)) \
                or self._held is not None:
            return False
        if self._relearn and behind and hasattr(self.robot.perceiver, "saver"):
            if self._writing is None:
                self._write_behind(self.robot.memory_version)
            if not self._writing[2].done():
                return False
            self._commit(())  # names the file written and removes the one before it
        elif self._relearn:
            self._commit((), checkpoint=True)
        self._fold(final)
        return True

    @property
    def pending_lessons(self) -> int:
        """Lessons learned but not yet in the memory file (each listed in ``session.json``)."""
        return len(self._relearn)

    @property
    def pending_journal(self) -> int:
        """Bytes of commits the journal holds past the last fold (0: ``session.json`` holds them all)."""
        return self._journal_bytes

    def _document(self) -> dict:
        robot = self.robot
        current = robot.current
        return {
            "saved": round(time.time(), 3),
            "commit": self._commits,
            "policies": self.policies,
            "memory": self.memory_file,
            "memory_version": robot.memory_version,
            **({"relearn": self._relearn} if self._relearn else {}),
            "log": {"file": LOG_FILE, "bytes": self._log_bytes},
            "robot": {
                "threshold": robot.threshold, "bin_size": robot.bin_size, "objects": robot.objects,
                "cost": robot.cost, "bin_opened": robot.bin_opened, "rng": robot.rng.bit_generator.state,
                "bins": [b.as_dict() for b in robot.bins], "pending": [o.as_dict() for o in robot.pending],
            },
            "current": None if current is None else {
                "state": state_to_json(current.state), "views": current.views_id, "truth": current.truth,
                "trusted": current.trusted, "learned": current.learned, "lesson": _jsonable(current.lesson),
                "turns": current.turns,
            },
        }

    # -- loading

    def _restore(self) -> None:
        path = self.folder / STATE_FILE
        records = self._journal_records()
        try:
            document = read_versioned_json(path, FORMAT, {VERSION, VERSION_RELEARN, VERSION_JOURNAL, VERSION_REPLACE})
        except FormatError as exc:
            # only a machine that lost power mid-rename leaves a torn session.json; its journal then
            # holds every commit since the last fold, each with the whole document
            if not (records and isinstance(exc, TornFile)):
                raise SessionError(f"{exc}; this folder was written by another version of robot-tutor "
                                   "(or is damaged): open another folder, or move this one away") from None
            document = None
        try:
            base = int(document.get("commit", 0)) if document is not None else records[0]["commit"] - 1
            newer = [r for r in records if r["commit"] > base]
            if newer and newer[0]["commit"] != base + 1:
                raise SessionError(f"{self.folder / JOURNAL_FILE}: its first record after commit {base} is "
                                   f"commit {newer[0]['commit']}: the journal and session.json disagree")
            if newer:
                document = newer[-1]["session"]
                if document.get("format") != FORMAT or document.get("version") not in (VERSION_JOURNAL, VERSION_REPLACE):
                    raise SessionError(f"{self.folder / JOURNAL_FILE}: commit {newer[-1]['commit']} holds a "
                                       f"{document.get('format')!r} document of version {document.get('version')!r}, "
                                       "not one this version of robot-tutor reads")
                self._replay_log(newer)
            self._commits = int(document.get("commit", 0))
            self._apply(document)
        except (KeyError, TypeError, ValueError) as exc:
            raise SessionError(f"{path}: malformed session ({type(exc).__name__}: {exc})") from None

    def _journal_records(self) -> list[dict]:
        """The journal's whole records, in order: the first torn or out-of-sequence one ends it."""
        path = self.folder / JOURNAL_FILE
        try:
            data = path.read_bytes()
        except FileNotFoundError:
            return []
        records: list[dict] = []
        self._journal_bytes = 0
        for raw in data.split(b"\n")[:-1]:  # after the last newline: nothing, or a record never finished
            try:
                record = json.loads(raw)
                commit, since, text, document = record["commit"], record["since"], record["data"], record["session"]
            except (ValueError, TypeError, KeyError):  # a record the process died writing
                break
            if not (isinstance(commit, int) and isinstance(since, int) and isinstance(text, str)
                    and isinstance(document, dict)) or (records and commit != records[-1]["commit"] + 1):
                break
            records.append(record)
            self._journal_bytes += len(raw) + 1
        return records

    def _replay_log(self, records: list[dict]) -> None:
        """Put back into the log the committed lines a machine lost (they were not synced), then sync it."""
        log = self.folder / LOG_FILE
        with open(log, "r+b" if log.exists() else "w+b") as fh:
            for record in records:
                data = record["data"].encode("utf-8")
                if record["since"] > fh.seek(0, os.SEEK_END):
                    raise SessionError(f"{log}: ends before byte {record['since']}, where the journal's commit "
                                       f"{record['commit']} begins: lines synced to disk are missing")
                fh.seek(record["since"])
                if fh.read(len(data)) != data:
                    fh.seek(record["since"])
                    fh.truncate()
                    fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())

    def _apply(self, document: dict) -> None:
        robot = self.robot
        saved = document["robot"]
        if int(saved["bin_size"]) != robot.bin_size:
            raise SessionError(f"{self.folder / STATE_FILE}: saved with bins of {saved['bin_size']}, "
                               f"this robot counts bins of {robot.bin_size}")
        log = self.folder / LOG_FILE
        self._log_bytes = int(document["log"]["bytes"])
        size = log.stat().st_size if log.exists() else 0
        if size < self._log_bytes:
            raise SessionError(f"{log}: shorter ({size} bytes) than the session says ({self._log_bytes})")
        with open(log, "r+b" if log.exists() else "w+b") as fh:
            fh.truncate(self._log_bytes)  # the lines of a step that never committed
        self.memory_file = document["memory"]
        for stray in self.folder.glob("memory-*.npz"):
            if stray.name != self.memory_file:
                stray.unlink()
        for stray in self.folder.glob(".*.tmp"):
            stray.unlink()
        if self.memory_file is not None:
            loader = self.load_perceiver or type(robot.perceiver).load
            robot.perceiver = loader(self.folder / self.memory_file)
        relearn = document.get("relearn", [])
        self._relearn_lessons(relearn)
        robot.memory_version = int(document["memory_version"])
        # the memory file lags by the lessons just learned again: the resume commit writes it
        self._file_version = robot.memory_version - len(relearn)
        self._relearn = []
        robot.threshold = float(saved["threshold"])
        robot.objects = int(saved["objects"])
        robot.cost = float(saved["cost"])
        robot.bin_opened = bool(saved["bin_opened"])
        robot.rng.bit_generator.state = saved["rng"]
        robot.bins = [BinRecord.from_dict(b) for b in saved["bins"]]
        robot.pending = [ObjectOutcome.from_dict(o) for o in saved["pending"]]
        current = document["current"]
        notes: list[dict] = []
        if current is None:
            robot.current = None
        else:
            views = None
            if current["views"] is not None and self.views_of is not None:
                views = self.views_of(current["views"])
            elif current["views"] is not None:
                notes.append({"event": "views unavailable", "views": current["views"]})
            robot.current = CurrentObject(state_from_json(current["state"]), views, views, current["views"],
                                          current["truth"], bool(current["trusted"]), current["learned"],
                                          current["lesson"], int(current["turns"]))
        for name, identity in self.policies.items():
            if document["policies"].get(name) != identity:
                self.policies_changed[name] = (document["policies"].get(name), identity)
        if self.policies_changed:
            notes.append({"event": "policies changed",
                          "policies": {k: {"saved": a, "now": b} for k, (a, b) in self.policies_changed.items()}})
        self._open_log(truncate=False)
        self._save([{"time": round(time.time(), 3), "speaker": "robot", "event": "resume", **n} for n in notes]
                   or [{"time": round(time.time(), 3), "speaker": "robot", "event": "resume"}])
        self._fold()  # what was replayed is in session.json and the log now: the journal starts empty

    def _relearn_lessons(self, relearn: list) -> None:
        """Learn again the lessons the memory file does not hold yet, from their views, in order."""
        if not relearn:
            return
        where = self.folder / STATE_FILE
        if self.views_of is None or self.robot.perceiver is None:
            raise SessionError(f"{where}: {len(relearn)} lessons are not in the memory file yet and must be "
                               "learned again from their views: open the session with its world (views_of)")
        for entry in relearn:
            views_id, label = entry["views"], entry["label"]
            try:
                views = self.views_of(views_id)
            except KeyError:
                raise SessionError(f"{where}: the views {views_id!r} of a lesson to learn again are not in "
                                   "this world") from None
            if entry.get("replaces") is not None:  # the tutor took that lesson's label back
                try:
                    self.robot.perceiver.forget(entry["replaces"])
                except (KeyError, ValueError) as exc:
                    raise SessionError(f"{where}: lesson {entry['replaces']!r}, replaced by a lesson to learn "
                                       f"again, cannot be forgotten ({exc})") from None
            lesson = self.robot.perceiver.learn(views, label)
            if entry.get("lesson") is not None and _jsonable(lesson) != entry["lesson"]:
                raise SessionError(f"{where}: lesson {entry['lesson']!r} ({label}) learned again as {lesson!r}: "
                                   "the memory file and the session disagree")

    def _open_log(self, truncate: bool) -> None:
        self._log = open(self.folder / LOG_FILE, "wb" if truncate else "ab")  # noqa: SIM115 - held open
        # a loaded journal keeps its whole records (emptied only once session.json holds them: the
        # load's fold), not a torn one the next record would hide behind
        self._journal = open(self.folder / JOURNAL_FILE, "wb" if truncate else "ab")  # noqa: SIM115 - held open
        if truncate:
            self._journal_bytes = 0
        else:
            self._journal.truncate(self._journal_bytes)
        _fsync_dir(self.folder)

    # -- the lock

    def _acquire_lock(self):
        fh, holder = try_lock(self.folder / LOCK_FILE)
        if fh is None:
            raise SessionLocked(f"{self.folder}: this robot session is in use by {holder}; "
                                "close that program first, or open another folder") from None
        remove_leftovers(self.folder)  # temporary files of killed saves (their writers are gone)
        return fh

    def release(self) -> None:
        """Let go of the folder (the saved state stays; lessons still to write go into the memory file)."""
        try:
            if self._log is not None and self._lock is not None:
                self.checkpoint(final=True)
        finally:
            if self._writer is not None:
                self._drop_writing()  # a released session's file is named by session.json already
                self._writer.shutdown(wait=True)
                self._writer = None
            if self._journal is not None:
                self._journal.close()
                self._journal = None
            if self._log is not None:
                self._log.close()
                self._log = None
            if self._lock is not None:
                self._lock.close()
                self._lock = None

    def __enter__(self) -> RobotSession:
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()

    # -- reading

    def log(self) -> list[dict]:
        """The committed dialogue log, one dict per line."""
        with open(self.folder / LOG_FILE, "rb") as fh:
            data = fh.read(self._log_bytes)
        return [json.loads(line) for line in data.decode("utf-8").splitlines() if line.strip()]

    # -- front-end steps (the chat's): a polite goodbye, /undo, the log since a mark

    def answer(self, tutor_input: TutorInput, *, spoken: Sequence[Act] | None = None, text: str | None = None
               ) -> TurnResult:
        """A tutor turn as :meth:`hear`, with a farewell answered by the learner's goodbye
        (:meth:`dialogue.robot.Robot.answer`); logged and saved the same way."""
        before = self.robot.state
        with self._noting_lessons():
            result = self.robot.answer(tutor_input, spoken=spoken)
        self._save(self._turn_lines(before, tutor_input, text, result))
        return result

    def farewell(self, tutor_input: TutorInput, *, text: str | None = None) -> TurnResult | None:
        """With no object under discussion, a tutor's goodbye gets the learner's (logged); else None."""
        result = self.robot.farewell(tutor_input)
        if result is not None:
            words = text if text is not None else tutor_input if isinstance(tutor_input, str) else None
            self._save([self._line("T", words, result.understood, confidence=result.confidence),
                        self._line("L", result.text, result.acts, events=result.events)])
        return result

    def undo(self) -> tuple[Any, str] | None:
        """Forget the last lesson (:meth:`dialogue.robot.Robot.undo`): the memory file and the log
        (an ``undo`` line naming the lesson and its label) change in one committed step."""
        undone = self.robot.undo()
        if undone is not None:
            lesson, label = undone
            self._save([{"time": round(time.time(), 3), "object": self.robot.state.object_id if self.robot.state
                         else None, "speaker": "robot", "text": None, "acts": [], "event": "undo",
                         "lesson": _jsonable(lesson), "label": label}])
        return undone

    @property
    def log_bytes(self) -> int:
        """The committed length of the log: a mark for :meth:`log_since`."""
        return self._log_bytes

    def log_since(self, mark: int) -> list[dict]:
        """The committed log lines written after ``mark`` (a :attr:`log_bytes` taken earlier)."""
        with open(self.folder / LOG_FILE, "rb") as fh:
            fh.seek(mark)
            data = fh.read(self._log_bytes - mark)
        return [json.loads(line) for line in data.decode("utf-8").splitlines() if line.strip()]
