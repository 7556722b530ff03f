"""A content-addressed store of feature vectors: computed once, reused by every experiment.

A view's key is the SHA-256 of its files' bytes (RGB, depth, mask, crop location);
the store is namespaced by :attr:`vision.features.FeatureExtractor.key`, which
names the backbone's weights, the resolved precision (float32 or bfloat16: what
``precision: auto`` chose on this CPU) and every preprocessing setting. So a view whose
files or pipeline change is recomputed, and nothing else is. The runtime is not named:
torch, ONNX Runtime and OpenVINO give the same float32 features to rounding.

On disk, under ``<cache>/features/<namespace>/``, features are written in shards:
``<id>.npy`` (float32 rows) and ``<id>.json`` (a versioned index: the keys, the
shape, the SHA-256 of the ``.npy``). The index is written last, atomically, so a
shard without a valid index is ignored, and a corrupt or foreign one is refused
with a clear :class:`~robotio.atomic.FormatError`. No pickle anywhere.

Hashing thousands of image files on every start would be slow, so
:class:`FileDigests` remembers each file's digest with its size and mtime (like
git's index) and re-reads only files that changed.
"""

from __future__ import annotations

import hashlib
import io
import os
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np

from robotio.atomic import (
    FormatError,
    atomic_write_bytes,
    read_versioned_json,
    write_versioned_json,
)

__all__ = ["FeatureCache", "FileDigests", "view_key"]

SHARD_FORMAT = "robot-tutor.feature-shard"
DIGESTS_FORMAT = "robot-tutor.file-digests"


def view_key(digests: Iterable[str | None]) -> str:
    """One key for a view from its files' digests (None for an absent optional file)."""
    return hashlib.sha256("|".join(d or "-" for d in digests).encode()).hexdigest()


class FileDigests:
    """SHA-256 of files, remembered per (path, size, mtime) in one JSON file."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self._known: dict[str, list] = {}
        self._dirty = False
        if self.path.exists():
            try:
                self._known = read_versioned_json(self.path, DIGESTS_FORMAT, {1})["files"]
            except (FormatError, KeyError, TypeError):
                self._known = {}  # a damaged memo is only a cache: start again

    def digest(self, file: Path) -> str:
        # an absolute name, not Path.resolve: resolve walks every component with lstat
        # (measured: about half of loading cached features); a file reached through a
        # symlink is then remembered once per name, which only costs one more hash
        name = os.path.abspath(file)
        stat = os.stat(name)
        known = self._known.get(name)
        if known and known[0] == stat.st_size and known[1] == stat.st_mtime_ns:
            return known[2]
        value = hashlib.sha256(file.read_bytes()).hexdigest()
        self._known[name] = [stat.st_size, stat.st_mtime_ns, value]
        self._dirty = True
        return value

    def save(self) -> None:
        if self._dirty:
            write_versioned_json(self.path, DIGESTS_FORMAT, 1, {"files": self._known})
            self._dirty = False


class FeatureCache:
    """Feature rows by view key, for one extractor namespace."""

    def __init__(self, folder: str | Path, namespace: str):
        self.folder = Path(folder) / "features" / namespace
        self.namespace = namespace
        self._index: dict[str, tuple[str, int]] | None = None
        self._seen: set[str] = set()
        self._arrays: dict[str, np.ndarray] = {}
        self._cleaned = False

    # -- index ------------------------------------------------------------------------------

    def _load_index(self, refresh: bool = False) -> dict[str, tuple[str, int]]:
        """Key -> (shard, row); ``refresh`` also reads shards other processes wrote since."""
        if self._index is None:
            self._index, self._seen = {}, set()
            refresh = True
        if refresh and self.folder.is_dir():
            for meta in sorted(self.folder.glob("*.json")):
                if meta.stem in self._seen:
                    continue
                try:
                    doc = read_versioned_json(meta, SHARD_FORMAT, {1})
                except FormatError:
                    continue  # a shard being written by another process, or junk: not ours to use
                self._seen.add(meta.stem)
                for row, key in enumerate(doc.get("keys", [])):
                    self._index[key] = (meta.stem, row)
        return self._index

    def __contains__(self, key: str) -> bool:
        return key in self._load_index()

    def __len__(self) -> int:
        return len(self._load_index())

    def _shard(self, shard: str) -> np.ndarray:
        if shard not in self._arrays:
            meta = self.folder / f"{shard}.json"
            doc = read_versioned_json(meta, SHARD_FORMAT, {1})
            raw = (self.folder / f"{shard}.npy").read_bytes() if (self.folder / f"{shard}.npy").exists() else b""
            if hashlib.sha256(raw).hexdigest() != doc.get("sha256"):
                raise FormatError(f"{self.folder / (shard + '.npy')}: contents do not match {meta.name} "
                                  "(corrupt or truncated); delete both to recompute")
            array = np.load(io.BytesIO(raw), allow_pickle=False)
            if array.dtype != np.float32 or array.shape != (len(doc["keys"]), doc["dim"]):
                raise FormatError(f"{self.folder / (shard + '.npy')}: expected float32 "
                                  f"({len(doc['keys'])}, {doc['dim']}), found {array.dtype} {array.shape}")
            self._arrays[shard] = array
        return self._arrays[shard]

    # -- access -----------------------------------------------------------------------------

    def get(self, keys: Sequence[str]) -> tuple[np.ndarray | None, list[int]]:
        """Rows for ``keys`` (None when none is cached) and the positions that are missing."""
        index = self._load_index()
        if any(k not in index for k in keys):
            index = self._load_index(refresh=True)  # another process may have computed them
        missing = [i for i, k in enumerate(keys) if k not in index]
        found = [i for i, k in enumerate(keys) if k in index]
        if not found:
            return None, missing
        first = self._shard(index[keys[found[0]]][0])
        out = np.full((len(keys), first.shape[1]), np.nan, np.float32)
        for i in found:
            shard, row = index[keys[i]]
            out[i] = self._shard(shard)[row]
        return out, missing

    def put(self, keys: Sequence[str], features: np.ndarray) -> None:
        """Store rows (one shard per call); keys already stored are overwritten by the new shard."""
        features = np.ascontiguousarray(features, dtype=np.float32)
        if features.ndim != 2 or len(features) != len(keys):
            raise ValueError(f"need one feature row per key: {len(keys)} keys, array {features.shape}")
        if not np.isfinite(features).all():
            raise ValueError("refusing to cache non-finite features")
        if not keys:
            return
        from robotio.atomic import remove_leftovers
        from robotio.lock import StoreLock

        shard = hashlib.sha256("".join(keys).encode()).hexdigest()[:24]
        buf = io.BytesIO()
        np.save(buf, features, allow_pickle=False)
        raw = buf.getvalue()
        self.folder.mkdir(parents=True, exist_ok=True)
        # one writer at a time (a shard is written in two files); others wait their turn: short
        with StoreLock(self.folder / ".lock", f"the feature cache {self.folder}", wait=True, quiet=True):
            if not self._cleaned:
                remove_leftovers(self.folder)  # temporary files of killed writers
                self._cleaned = True
            atomic_write_bytes(self.folder / f"{shard}.npy", raw)
            write_versioned_json(self.folder / f"{shard}.json", SHARD_FORMAT, 1, {
                "namespace": self.namespace, "dim": int(features.shape[1]),
                "sha256": hashlib.sha256(raw).hexdigest(), "keys": list(keys)})
        self._arrays[shard] = features
        index = self._load_index()
        self._seen.add(shard)
        for row, key in enumerate(keys):
            index[key] = (shard, row)

