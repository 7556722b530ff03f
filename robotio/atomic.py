"""Crash-safe files: a reader sees the old file or the new one, never half of one.

The robot's learned memory (classifier, policies, dialogue log) must survive a
kill at any moment. Every write goes to a temporary file in the same folder, is
flushed and fsynced, then renamed over the target (rename is atomic on POSIX),
and the folder is fsynced so the rename itself is durable.

Versioned documents carry ``{"format": NAME, "version": N, ...}`` and are
checked on load, so a file from another tool or a future version is refused
with a clear :class:`FormatError` instead of being misread.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import tempfile
import time
import zipfile
from collections.abc import Collection, Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np

__all__ = [
    "FormatError", "atomic_write_bytes", "atomic_write_npz", "atomic_write_text", "atomic_writer", "file_mode",
    "file_sha256", "npz_header", "read_npz", "read_versioned_json", "remove_leftovers", "umask",
    "write_versioned_json",
]

#: A temporary file of :func:`atomic_write_bytes`: ``.<target>.<writer pid>.<random>.tmp``.
_TMP = re.compile(r"^\.(?P<name>.+)\.(?P<pid>\d+)\.(?P<rand>[A-Za-z0-9_]{8})\.tmp$")
#: The same, written before the writer's pid was part of the name.
_OLD_TMP = re.compile(r"^\.(?P<name>.+)\.(?P<rand>[A-Za-z0-9_]{8})\.tmp$")
#: A temporary file without a pid is a leftover once it is this old (seconds).
OLD_LEFTOVER_AGE = 600.0


def umask() -> int:
    """The process's umask, read without changing it where the system allows."""
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    mask = os.umask(0o022)  # pragma: no cover - not Linux
    os.umask(mask)
    return mask


def file_mode(existing: Path | None = None, *, folder: bool = False) -> int:
    """The mode a new file (or folder) gets: an existing target's, else 0o666 (0o777) less the umask."""
    if existing is not None:
        try:
            return existing.stat().st_mode & 0o7777
        except OSError:
            pass
    return (0o777 if folder else 0o666) & ~umask()


def remove_leftovers(folder: str | Path) -> list[Path]:
    """Remove the temporary files that killed writers left in ``folder``: only those whose
    writer process is gone (or, for nameless old ones, older than ten minutes). Returns them."""
    from robotio.lock import process_alive

    gone: list[Path] = []
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return gone
    now = time.time()
    for entry in entries:
        if not (entry.name.startswith(".") and entry.name.endswith(".tmp")):
            continue
        match = _TMP.match(entry.name)
        try:
            if match is not None:
                stale = not process_alive(int(match["pid"]))
            elif _OLD_TMP.match(entry.name):
                stale = now - entry.stat(follow_symlinks=False).st_mtime > OLD_LEFTOVER_AGE
            else:
                continue
            if stale and entry.is_file(follow_symlinks=False):
                os.unlink(entry.path)
                gone.append(Path(entry.path))
        except OSError:
            continue
    return gone


class FormatError(ValueError):
    """A saved file that is corrupt, of another format, or of an unsupported version."""


class TornFile(FormatError):
    """A saved document that is missing or whose JSON is cut short: what a power loss during its
    rename can leave, unlike a file of another format or version."""


def _fsync_dir(folder: Path) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:  # pragma: no cover - some filesystems refuse to open folders
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover
        pass
    finally:
        os.close(fd)


@contextmanager
def atomic_writer(path: str | Path) -> Iterator[BinaryIO]:
    """A binary file that becomes ``path`` when the block ends, atomically and durably (temp +
    fsync + rename); if the block raises, ``path`` is as it was and the temporary file is gone."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    mode = file_mode(target)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.{os.getpid()}.", suffix=".tmp", dir=target.parent)
    try:
        os.fchmod(fd, mode)  # mkstemp makes it 0600: the file gets the umask's mode (or the old file's)
        with os.fdopen(fd, "wb") as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    _fsync_dir(target.parent)


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically and durably (temp + fsync + rename)."""
    with atomic_writer(path) as fh:
        fh.write(data)


def atomic_write_npz(path: str | Path, arrays: Mapping[str, np.ndarray | Sequence[np.ndarray]]) -> None:
    """Write ``np.savez``'s archive of ``arrays`` to ``path`` atomically (:func:`atomic_writer`).

    A value may also be a non-empty sequence of blocks (arrays of one dtype and one shape
    but the first axis): the archive then holds their concatenation along the first axis,
    which is never built in memory. Numeric data goes to the file from the arrays' own
    memory, so the interpreter lock is let go while it is copied and checksummed: a memory
    file of tens of MB written on a thread of its own does not stall the threads that serve
    turns (``np.savez`` into a buffer held the lock for about 40 ms at 200 lessons).
    """
    with atomic_writer(path) as fh, zipfile.ZipFile(fh, mode="w", compression=zipfile.ZIP_STORED) as archive:
        for name, value in arrays.items():
            with archive.open(f"{name}.npy", "w", force_zip64=True) as member:
                _write_npy(member, name, value)


def _write_npy(member: BinaryIO, name: str, value: np.ndarray | Sequence[np.ndarray]) -> None:
    """One ``.npy`` entry: a header, then each block's bytes as they lie in memory."""
    blocks = [np.asarray(value)] if isinstance(value, np.ndarray) else [np.asarray(block) for block in value]
    if not blocks:
        raise ValueError(f"{name}: no blocks (give an empty array for no rows)")
    first = blocks[0]
    if len(blocks) == 1 and (first.ndim == 0 or first.dtype.kind not in "biufc"):
        np.lib.format.write_array(member, first, allow_pickle=False)  # small: the JSON header, the labels
        return
    for i, block in enumerate(blocks):
        if block.ndim == 0 or block.dtype != first.dtype or block.shape[1:] != first.shape[1:]:
            raise ValueError(f"{name}: block {i} is {block.dtype}{block.shape}, not {first.dtype} (n, "
                             f"{', '.join(map(str, first.shape[1:]))}) as block 0")
    header = np.lib.format.header_data_from_array_1_0(first)
    header["fortran_order"] = False
    header["shape"] = (sum(len(block) for block in blocks), *first.shape[1:])
    np.lib.format.write_array_header_1_0(member, header)  # a numeric dtype and a shape: a short header
    for block in blocks:
        if block.size:
            member.write(memoryview(np.ascontiguousarray(block)).cast("B"))


def atomic_write_text(path: str | Path, text: str) -> None:
    atomic_write_bytes(path, text.encode("utf-8"))


def write_versioned_json(path: str | Path, fmt: str, version: int, body: dict[str, Any]) -> None:
    """Save ``body`` as JSON with a ``format`` name and ``version`` header, atomically."""
    if "format" in body or "version" in body:
        raise ValueError("body must not use the reserved keys 'format' and 'version'")
    document = {"format": fmt, "version": version, **body}
    atomic_write_text(path, json.dumps(document, indent=1, sort_keys=False, allow_nan=False) + "\n")


def read_versioned_json(path: str | Path, fmt: str, supported: set[int] | frozenset[int]) -> dict[str, Any]:
    """Load a document written by :func:`write_versioned_json`; check format and version."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise TornFile(f"{p}: file not found") from None
    except UnicodeDecodeError:
        raise FormatError(f"{p}: not a UTF-8 JSON file") from None
    try:
        document = json.loads(text)
    except json.JSONDecodeError as exc:
        raise TornFile(f"{p}:{exc.lineno}: corrupt JSON ({exc.msg})") from None
    if not isinstance(document, dict):
        raise FormatError(f"{p}: expected a JSON object with 'format' and 'version'")
    if document.get("format") != fmt:
        raise FormatError(f"{p}: format is {document.get('format')!r}, expected {fmt!r}")
    version = document.get("version")
    if version not in supported:
        raise FormatError(
            f"{p}: {fmt} version {version!r} is not supported (this build reads {sorted(supported)})"
        )
    return document


def read_npz(path: str | Path, what: str) -> dict[str, np.ndarray]:
    """Every array of a NumPy ``.npz`` archive, read without pickles; FormatError names the file.

    ``what`` says what the file should have been ("an LB-SOINN file", "a memory file").
    """
    p = Path(path)
    try:
        archive = np.load(p, allow_pickle=False)
        if not isinstance(archive, np.lib.npyio.NpzFile):
            raise ValueError("a single array, not an .npz archive")
        with archive:
            return {key: archive[key] for key in archive.files}
    except FileNotFoundError:
        raise FormatError(f"{p}: file not found") from None
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        raise FormatError(f"{p}: not {what} ({exc})") from None


def npz_header(path: str | Path, arrays: dict[str, np.ndarray], entry: str, fmt: str,
               version: int | Collection[int]) -> dict:
    """The JSON header an ``.npz`` archive keeps under ``entry``, checked for ``fmt`` and
    ``version`` (one version, or every version this build reads)."""
    versions = sorted({version} if isinstance(version, int) else set(version))
    if entry not in arrays:
        raise FormatError(f"{path}: no '{entry}' entry: not a {fmt} file")
    try:
        meta = json.loads(str(arrays[entry]))
    except json.JSONDecodeError as exc:
        raise FormatError(f"{path}: corrupt '{entry}' JSON ({exc.msg})") from None
    if not isinstance(meta, dict) or meta.get("format") != fmt:
        found = meta.get("format") if isinstance(meta, dict) else None
        raise FormatError(f"{path}: format is {found!r}, expected {fmt!r}")
    found = meta.get("version")
    if isinstance(found, bool) or found not in versions:
        raise FormatError(f"{path}: {fmt} version {found!r} is not supported "
                          f"(this build reads {versions})")
    return meta


def file_sha256(path: str | Path) -> str:
    """The SHA-256 of a file's bytes (hex), read in 1 MiB blocks."""
    digest = hashlib.sha256()
    with Path(path).open("rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()
