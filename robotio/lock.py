"""One writer at a time: an advisory lock per store, dropped by the kernel when its holder dies.

A store (a memory file, a session folder, a policy folder, a feature cache, a world) is
guarded by a lock file beside it or inside it. The holder writes who it is into the
file (``process 1234 (python -m vision teach ...) since 12:03:04``), so a second
writer is refused at once with a message that names the holder, or waits for it with
``wait=True``. The lock is ``flock(2)``: a process killed with SIGKILL holds nothing,
and a stale lock file is simply taken over.

>>> import tempfile, pathlib
>>> folder = pathlib.Path(tempfile.mkdtemp())
>>> with StoreLock(folder / ".lock", "the test store"):
...     held = holder_of(folder / ".lock")
>>> held.startswith("process ")
True
"""

from __future__ import annotations

import fcntl
import os
import sys
import time
from pathlib import Path
from typing import IO

__all__ = ["StoreLock", "StoreLocked", "holder_of", "process_alive", "try_lock"]


class StoreLocked(OSError):
    """Another process is writing the store; the message names it."""

    def __init__(self, message: str, holder: str = ""):
        super().__init__(message)
        self.holder = holder

    def __str__(self) -> str:
        return str(self.args[0])


def _me() -> str:
    command = " ".join(Path(a).name if i == 0 else a for i, a in enumerate(sys.argv[:6]))
    if len(sys.argv) > 6:
        command += " ..."
    return f"process {os.getpid()} ({command or 'python'}) since {time.strftime('%H:%M:%S')}"


def process_alive(pid: int) -> bool:
    """True when a process of that id exists (on this machine)."""
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's process
        return True
    return True


def try_lock(path: str | Path, *, wait: bool = False) -> tuple[IO[str] | None, str]:
    """Take the lock file ``path``: ``(handle, "")`` when held (keep the handle open), else
    ``(None, holder)`` naming who holds it. ``wait`` blocks until the holder lets go."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fh = open(p, "a+")  # noqa: SIM115 - held for as long as the lock
    try:
        fcntl.flock(fh.fileno(), fcntl.LOCK_EX | (0 if wait else fcntl.LOCK_NB))
    except BlockingIOError:
        fh.seek(0)
        holder = fh.read().strip() or "another process"
        fh.close()
        return None, holder
    fh.seek(0)
    fh.truncate()
    fh.write(_me() + "\n")
    fh.flush()
    return fh, ""


def holder_of(path: str | Path) -> str:
    """What the lock file says about its last holder ("" when none wrote it)."""
    try:
        return Path(path).read_text(encoding="utf-8", errors="replace").strip()
    except OSError:
        return ""


class StoreLock:
    """``with StoreLock(path, "the memory m.npz"):`` holds ``path`` or raises :class:`StoreLocked`.

    ``wait=True`` waits for the holder instead (saying so once on stderr).
    """

    def __init__(self, path: str | Path, what: str, *, wait: bool = False, hint: str = "--wait waits for it",
                 quiet: bool = False):
        self.path = Path(path)
        self.quiet = quiet
        self.what = what
        self.wait = wait
        self.hint = hint
        self._fh: IO[str] | None = None

    def acquire(self) -> StoreLock:
        fh, holder = try_lock(self.path)
        if fh is None and self.wait:
            if not self.quiet:
                print(f"waiting for {holder}, which is writing {self.what}", file=sys.stderr)
            fh, holder = try_lock(self.path, wait=True)
        if fh is None:
            hint = f"; {self.hint}" if self.hint else ""
            raise StoreLocked(f"{self.what} is being written by {holder}{hint}", holder)
        self._fh = fh
        return self

    def release(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None

    @property
    def held(self) -> bool:
        return self._fh is not None

    def __enter__(self) -> StoreLock:
        return self if self.held else self.acquire()

    def __exit__(self, *exc: object) -> None:
        self.release()
