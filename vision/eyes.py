"""The robot's eyes as one object: views in, a classification out; lessons learned and forgotten.

:class:`Eyes` composes, once, the two halves of vision: the CNN feature extractor
(:class:`vision.features.FeatureExtractor`, built on first need, optionally with the
feature cache of :mod:`vision.cache`) and the memory (:class:`vision.classifier.ObjectClassifier`
over :class:`vision.soinn.LBSOINN`). It satisfies the dialogue side's ``Perceiver``
protocol structurally (``classify(views)`` with ``.label``, ``.confidence`` and
``.shares``; ``learn(views, label)``); vision never imports dialogue.

Views, in every method that takes them (``classify``, ``learn``, ``see``, ``identity``):

* :class:`Features`: precomputed feature rows (n, d), and an optional identity;
* a NumPy array that is 2-D and of a floating dtype: feature rows (n, d). This is the
  only array taken as features; any other array is refused (an image is (H, W, 3) uint8:
  wrap it in an :class:`~vision.preprocess.RGBDView`), so there is no guessing;
* an :class:`~vision.preprocess.RGBDView`, or a list or tuple of them;
* a path (``str`` or ``Path``): an image file (with its depth and mask beside it, named
  as :mod:`vision.sources` says), a folder of views, a video file; or ``"camera:N"``;
* a source of :mod:`vision.sources` (``ImageSource``, ``FolderSource``, ``CameraSource``);
* a list or tuple of paths and views (not of numbers: wrap those in :class:`Features`).

Folders and cameras give at most ``view_limit`` views (a camera 30 when that is None).
The CNN is built only when images must be embedded: features, and views whose features
are in the cache, never build it.

Lessons. :meth:`Eyes.learn` returns a lesson id (an int, never reused) and keeps the
lesson: its label, its identity and its feature rows, stored as ``lesson_dtype``
(float16 by default: 2.5 KB per 1280-d view; the memory learns the stored values, so
a replay is exact). A lesson's views are shuffled by a seed drawn from the Eyes' seed
and the lesson's own features, so the order never depends on other lessons.

Forgetting. ``forget("mug")`` removes the class from the memory
(:meth:`vision.soinn.LBSOINN.forget_class`: its nodes and edges, nothing else) and drops
its lessons from the log. ``forget(3)`` undoes lesson 3 exactly: a fresh memory replays
the other lessons in order with the same seeds, so it answers as if lesson 3 never
happened (tests compare it with Eyes never taught it). Its cost is relearning every
remaining view (measured on 2 cores, 1280-d features: 100 lessons of 30 views, 3000
views, take about 0.3 s; see ``tests/test_eyes.py`` and the report in the commit log).
A memory not built from recorded lessons (a plain LB-SOINN file, or ``keep_lessons=False``)
can forget labels but not lessons.

File (``save``/``load``): one NumPy ``.npz`` archive, written atomically, read with
``allow_pickle=False``: ``eyes`` (a JSON string: format ``"robot-tutor.eyes"``, version,
seed, lesson dtype, feature settings, next lesson id, and per lesson its id, label, view
count and identity), ``lessons`` (all lessons' rows, stacked in order) and the memory's
arrays under ``memory.<name>`` (the LB-SOINN format, :meth:`LBSOINN.to_arrays`).
:meth:`Eyes.load` also reads a plain LB-SOINN file (no lessons). Anything malformed raises
:class:`robotio.atomic.FormatError` naming the file.

>>> import numpy as np
>>> eyes = Eyes(seed=0)
>>> eyes.classify(np.ones((2, 4))).label is None  # an empty memory knows nothing
True
>>> apple = eyes.learn(np.array([[1, 0, 0, 0], [0.9, 0.1, 0, 0]]), "apple")
>>> lime = eyes.learn(np.array([[0, 0, 1, 0], [0, 0, 0.9, 0.1]]), "lime")
>>> eyes.classify(np.array([[0, 0.1, 1, 0]])).label
'lime'
>>> eyes.forget(lime).lessons, eyes.classes_
((1,), ['apple'])
"""

from __future__ import annotations

import copy
import hashlib
import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from robotio.atomic import FormatError, atomic_write_npz, file_sha256, npz_header, read_npz
from vision.classifier import ObjectClassifier, ObjectPrediction
from vision.config import FeatureConfig, SoinnConfig
from vision.preprocess import KINECT, Intrinsics, RGBDView, read_view
from vision.soinn import FORMAT as SOINN_FORMAT
from vision.soinn import LBSOINN
from vision.sources import IMAGE_SUFFIXES, CameraSource, FolderSource, ImageSource, open_source

__all__ = ["FORMAT", "FORMAT_VERSION", "Eyes", "Features", "Forgotten", "Lesson", "warm_up"]

FORMAT = "robot-tutor.eyes"
FORMAT_VERSION = 1
#: The file name used when ``save``/``load`` are given a folder.
FILE_NAME = "eyes.npz"
LESSON_DTYPES = ("float16", "float32")
#: Views a camera gives when ``view_limit`` is None (the paper's robot took 30 per object).
CAMERA_VIEWS = 30


@dataclass(frozen=True, eq=False)
class Features:
    """Precomputed feature rows, (n, d) float32, and what they were computed from.

    ``identity`` is :meth:`Eyes.identity` of the views they came from (set by
    :meth:`Eyes.see`); None: the digest of the rows themselves.
    """

    rows: np.ndarray
    identity: str | None = None

    def __post_init__(self) -> None:
        rows = np.asarray(self.rows)
        if rows.ndim != 2 or rows.dtype.kind not in "fiu":
            raise ValueError(f"Features: rows must be a 2-D numeric array (n, d), got {rows.dtype}{list(rows.shape)}")
        object.__setattr__(self, "rows", np.ascontiguousarray(rows, dtype=np.float32))

    def __len__(self) -> int:
        return len(self.rows)


@dataclass(frozen=True, eq=False)
class Lesson:
    """One :meth:`Eyes.learn` call: what was learned under which label."""

    id: int
    label: str
    identity: str | None  # None for a lesson not kept (no one will ask)
    rows: np.ndarray = field(repr=False)  # (views, d) in the lesson dtype

    @property
    def views(self) -> int:
        return len(self.rows)


class Forgotten(NamedTuple):
    """What :meth:`Eyes.forget` removed: the lessons dropped from the log, and the memory's
    node count before minus after (after a lesson's replay this may even be negative)."""

    lessons: tuple[int, ...]
    nodes: int


@dataclass(frozen=True)
class _FileView:
    """A view still on disk: read only if its features are not cached."""

    rgb: Path
    depth: Path | None = None
    mask: Path | None = None
    loc: Path | None = None

    def files(self) -> tuple[Path | None, ...]:
        return self.rgb, self.depth, self.mask, self.loc

    def read(self, camera: Intrinsics) -> RGBDView:
        return read_view(self.rgb, self.depth, self.mask, self.loc, camera)


def _image_file_view(path: Path, depth: Path | None = None, mask: Path | None = None) -> _FileView:
    """An image file and its companions (the naming of :class:`vision.sources.FolderSource`)."""
    stem = path.stem
    if stem.endswith("_crop"):  # Washington naming
        base = path.with_name(stem[: -len("_crop")])
        found = [Path(f"{base}_{s}") for s in ("depthcrop.png", "maskcrop.png", "loc.txt")]
    else:
        found = [path.with_name(f"{stem}_{s}.png") for s in ("depth", "mask")] + [None]
    d, m, loc = (f if f is not None and f.is_file() else None for f in found)
    return _FileView(path, depth if depth is not None else d, mask if mask is not None else m, loc)


def _array_digest(digest: Any, array: np.ndarray | None) -> None:
    if array is None:
        digest.update(b"-")
        return
    array = np.ascontiguousarray(array)
    digest.update(f"{array.dtype.str}{array.shape}".encode())
    digest.update(array.tobytes())


def _rows_identity(rows: np.ndarray) -> str:
    digest = hashlib.sha256(b"features")
    _array_digest(digest, np.ascontiguousarray(rows, dtype=np.float32))
    return "sha256:" + digest.hexdigest()[:32]


class Eyes:
    """Feature extraction and the memory, composed once (see the module docstring).

    ``soinn`` and ``seed`` shape the memory (:class:`ObjectClassifier`), ``features`` the
    CNN (built on first need; or pass a ready ``extractor``). ``cache``: a folder for the
    feature cache of image files (:class:`vision.cache.FeatureCache`). ``view_limit``: at
    most this many views from a folder or camera. ``camera``: intrinsics for views read
    without a crop location. ``keep_lessons``: record lessons (needed to forget a lesson,
    and saved with the memory); ``lesson_dtype``: how their rows are stored.
    """

    def __init__(self, soinn: SoinnConfig | None = None, features: FeatureConfig | None = None, *,
                 seed: int = 0, cache: str | Path | None = None, extractor: Any = None,
                 view_limit: int | None = None, camera: Intrinsics = KINECT, keep_lessons: bool = True,
                 lesson_dtype: str = "float16", memory: ObjectClassifier | None = None, strict: bool = False):
        if lesson_dtype not in LESSON_DTYPES:
            raise ValueError(f"lesson_dtype must be one of {', '.join(LESSON_DTYPES)}, got {lesson_dtype!r}")
        if view_limit is not None and (not isinstance(view_limit, int) or view_limit < 1):
            raise ValueError(f"view_limit must be a positive integer or None, got {view_limit!r}")
        self.soinn = soinn or SoinnConfig()
        self.feature_config = features or (extractor.config if extractor is not None else FeatureConfig())
        self.seed = seed
        self.cache = Path(cache) if cache is not None else None
        self.view_limit = view_limit
        self.camera = camera
        self.keep_lessons = keep_lessons
        self.lesson_dtype = lesson_dtype
        self._extractor = extractor
        #: an unreadable view on disk fails the call (True) or is skipped and listed in ``skipped``
        self.strict = strict
        self.skipped: list[tuple[Path, str]] = []
        self._feature_cache: Any = None
        self._digests: Any = None
        self.memory = memory if memory is not None else ObjectClassifier(self.soinn, seed)
        self._lessons: list[Lesson] = []
        self._next_lesson = 0
        # True while the lesson log holds everything the memory learned (so a replay of it
        # is the memory without what was forgotten)
        self._replayable = keep_lessons and not self.memory.network.__sklearn_is_fitted__()
        #: (the last lesson's id, the memory as it was before it): forgetting that lesson, a
        #: tutor's correction of the object just taught, takes it back without a replay
        self._before_last: tuple[int, ObjectClassifier] | None = None

    # ------------------------------------------------------------------ state
    @property
    def classes_(self) -> list[str]:
        """Known labels, in order of first teaching (empty before the first lesson)."""
        return self.memory.classes_

    @property
    def network(self) -> LBSOINN:
        return self.memory.network

    @property
    def lessons(self) -> tuple[Lesson, ...]:
        """The recorded lessons, in the order they were learned."""
        return tuple(self._lessons)

    @property
    def extractor(self) -> Any:
        """The CNN feature extractor, built on first use (a second or so for the default)."""
        if self._extractor is None:
            from vision.features import FeatureExtractor

            self._extractor = FeatureExtractor(self.feature_config)
        return self._extractor

    def __repr__(self) -> str:
        return (f"Eyes({len(self.classes_)} classes, {len(self._lessons)} lessons, "
                f"CNN {'built' if self._extractor is not None else 'not built'})")

    # ------------------------------------------------------------------ views
    def _items(self, views: Any) -> Features | list[RGBDView | _FileView]:
        """Features, or a flat list of views (in memory or on disk); see the module docstring."""
        if isinstance(views, Features):
            return views
        if isinstance(views, np.ndarray):
            if views.ndim == 2 and views.dtype.kind == "f":
                return Features(views)
            raise TypeError(f"an array is taken as feature rows only when it is 2-D float (n, d); got "
                            f"{views.dtype}{list(views.shape)} (wrap an image in vision.preprocess.RGBDView)")
        if isinstance(views, RGBDView):
            return [views]
        if isinstance(views, (str, Path)):
            return self._from_path(views)
        if isinstance(views, ImageSource):
            return [_image_file_view(views.rgb, views.depth and Path(views.depth), views.mask and Path(views.mask))]
        if isinstance(views, FolderSource):
            return [_FileView(*files) for files in views.files()[: self.view_limit]]
        if isinstance(views, CameraSource):
            return views.views(self.view_limit or CAMERA_VIEWS)
        if isinstance(views, (list, tuple)):
            out: list[RGBDView | _FileView] = []
            for item in views:
                if not isinstance(item, (RGBDView, str, Path, ImageSource, FolderSource, CameraSource)):
                    raise TypeError(f"a list of views holds RGBDViews, paths or sources, not {type(item).__name__} "
                                    "(pass precomputed features as Features(rows) or a 2-D float array)")
                found = self._items(item)
                assert isinstance(found, list)
                out.extend(found)
            return out
        raise TypeError(f"cannot see {type(views).__name__}: pass Features, a 2-D float array, RGBDViews, "
                        "an image file, a folder, a video file, camera:N or a vision.sources source")

    def _from_path(self, spec: str | Path) -> list[RGBDView | _FileView]:
        path = Path(spec)
        if isinstance(spec, str) and spec.startswith("camera:"):
            with open_source(spec, camera=self.camera) as camera:
                return camera.views(self.view_limit or CAMERA_VIEWS)
        if path.is_dir():
            return [_FileView(*files) for files in FolderSource(path, self.camera).files()[: self.view_limit]]
        if path.suffix.lower() in IMAGE_SUFFIXES:
            if not path.is_file():
                from vision.preprocess import ImageError

                raise ImageError(f"{path}: no such image file")
            return [_image_file_view(path)]
        source = open_source(str(path), camera=self.camera)  # a video file, or a clear error
        with source:
            return source.views(self.view_limit or CAMERA_VIEWS)

    def _file_digest(self, path: Path) -> str:
        if self.cache is not None:
            if self._digests is None:
                from vision.cache import FileDigests

                self._digests = FileDigests(self.cache / "file-digests.json")
            return self._digests.digest(path)
        return file_sha256(path)

    def _view_key(self, item: RGBDView | _FileView) -> str:
        if isinstance(item, _FileView):
            from vision.cache import view_key

            return view_key(self._file_digest(f) if f is not None else None for f in item.files())
        digest = hashlib.sha256(b"rgbd-view")
        for array in (item.rgb, item.depth, item.mask):
            _array_digest(digest, array)
        digest.update(repr(item.intrinsics).encode())
        return digest.hexdigest()

    def identity(self, views: Any) -> str:
        """A stable name of the views, ``sha256:`` and 32 hex digits: files by their bytes,
        arrays by their values (a camera's frames are read, so each call names new frames:
        :meth:`see` once and use the :class:`Features` it returns). No CNN is run."""
        items = self._items(views)
        return self._identity(items)

    def _identity(self, items: Features | list[RGBDView | _FileView]) -> str:
        if isinstance(items, Features):
            return items.identity or _rows_identity(items.rows)
        digest = hashlib.sha256(b"views")
        for item in items:
            digest.update(self._view_key(item).encode())
        return "sha256:" + digest.hexdigest()[:32]

    def see(self, views: Any) -> Features:
        """The views' features (n, d) float32 with their identity (no memory involved)."""
        items = self._items(views)
        if isinstance(items, Features):
            return items if items.identity else Features(items.rows, self._identity(items))
        items = self._readable(items)
        return Features(self._embed(items), self._identity(items))

    def _readable(self, items: list[RGBDView | _FileView]) -> list[RGBDView | _FileView]:
        """The views on disk that exist and decode (a broken one is skipped and recorded in
        ``skipped``, or fails the call when ``strict``); views in memory pass as they are."""
        if len(items) < 2 or self.strict:
            return items  # a single view fails with its own message; strict fails on the first
        from vision.preprocess import ImageError, require_depth_pixels

        good = []
        for item in items:
            try:
                if isinstance(item, _FileView):
                    for file in item.files():
                        if file is not None and not file.is_file():
                            raise ImageError(f"{file}: missing")
                    if self.cache is None or self._view_key(item) not in self._cache_store():
                        # decodes: a corrupt file or an empty depth map shows here, not in the batch
                        view = item.read(self.camera)
                        if view.depth is not None:
                            require_depth_pixels(view.depth, str(item.depth or item.rgb))
                elif item.depth is not None:
                    require_depth_pixels(item.depth, item.name)
            except (ImageError, OSError) as exc:
                self.skipped.append((getattr(item, "rgb", None) if isinstance(item, _FileView) else Path(item.name),
                                     str(exc)))
                continue
            good.append(item)
        if not good:
            raise ValueError(f"none of the {len(items)} views could be read (first: {self.skipped[-1][1]})")
        return good

    def _cache_store(self) -> Any:
        if self._feature_cache is None:
            from vision.cache import FeatureCache
            from vision.features import backbone_identity, pipeline_key

            if self._extractor is not None:
                key = self._extractor.key
            else:  # the cache's namespace without building the network (pipeline_key resolves "auto")
                key = pipeline_key(self.feature_config, backbone_identity(self.feature_config.backbone))
            self._feature_cache = FeatureCache(self.cache, key)
        return self._feature_cache

    def _embed(self, items: list[RGBDView | _FileView]) -> np.ndarray:
        if not items:
            raise ValueError("no views to see")
        rows: np.ndarray | None = None
        missing = list(range(len(items)))
        keys: list[str] = []
        if self.cache is not None:
            keys = [self._view_key(item) for item in items]
            rows, missing = self._cache_store().get(keys)
        if missing:
            views = [item.read(self.camera) if isinstance(item, _FileView) else item for item in (items[i] for i in missing)]
            fresh = self.extractor.features(views)
            if self.cache is not None:
                self._cache_store().put([keys[i] for i in missing], fresh)
            if rows is None:
                rows = np.empty((len(items), fresh.shape[1]), np.float32)
            rows[missing] = fresh
        if self._digests is not None:
            self._digests.save()
        assert rows is not None
        return rows

    def _features(self, items: Features | list[RGBDView | _FileView]) -> np.ndarray:
        """The feature rows of views already resolved by ``_items`` (no identity computed)."""
        return items.rows if isinstance(items, Features) else self._embed(items)

    # ------------------------------------------------------------- the memory
    def classify(self, views: Any) -> ObjectPrediction:
        """The object's label by its views' vote: ``label`` (None while the memory is
        empty), ``confidence`` (the label's vote share) and ``shares`` per voted class."""
        items = self._items(views)
        return self.memory.classify(self._finite(self._features(items if isinstance(items, Features) else self._readable(items))))

    def _finite(self, rows: np.ndarray) -> np.ndarray:
        """The rows without NaN or infinity: a broken row is skipped and recorded in ``skipped``
        (or, when ``strict``, left for the memory to refuse, naming the row)."""
        if self.strict or rows.ndim != 2 or rows.dtype.kind != "f":
            return rows
        finite = np.isfinite(rows).all(axis=1)
        if finite.all():
            return rows
        bad = np.flatnonzero(~finite)
        self.skipped.extend((Path(f"row {i}"), "features hold NaN or infinity") for i in bad)
        if not finite.any():
            raise ValueError(f"none of the {len(rows)} feature rows is finite (NaN or infinity in every row)")
        return rows[finite]

    def learn(self, views: Any, label: str) -> int | None:
        """Learn the object's views under ``label``; returns the lesson's id.

        Views that show nothing (zero features: blank, black or noise frames, see
        :func:`vision.preprocess.shows_nothing`) are not learned; when no view shows
        anything, nothing is learned and the answer is None."""
        if not isinstance(label, str) or not label:
            raise ValueError(f"label must be a non-empty string, got {label!r}")
        items = self._items(views)
        if not isinstance(items, Features):
            items = self._readable(items)
        rows = self._finite(self._features(items))
        # the identity is recorded with a kept lesson; a lesson not kept needs none (no hashing)
        identity = self._identity(items) if self.keep_lessons else None
        if len(rows) == 0:
            raise ValueError("no views to learn")
        if rows.ndim == 2 and rows.dtype.kind == "f":
            seen = rows.any(axis=1)  # zero rows: views that show nothing (vision.preprocess.shows_nothing)
            if not seen.any():
                return None  # nothing to learn from: no lesson, and the memory is as it was
            rows = rows[seen]
        self.network.validate(rows)  # NaN, feature count: refused before anything is recorded
        stored = rows.astype(self.lesson_dtype)
        if not np.isfinite(stored).all():
            raise ValueError(f"features too large for {self.lesson_dtype} lessons (use lesson_dtype='float32')")
        lesson = Lesson(self._next_lesson, label, identity, stored)
        # a copy of the memory (about 1 ms) against a replay of every other lesson if the tutor
        # takes this one back (230 ms at 200 lessons, and growing with each)
        self._before_last = (lesson.id, copy.deepcopy(self.memory)) if self._replayable else None
        self._teach(self.memory, lesson)
        self._next_lesson += 1
        if self.keep_lessons:
            self._lessons.append(lesson)
        return lesson.id

    def _teach(self, memory: ObjectClassifier, lesson: Lesson) -> None:
        digest = hashlib.sha256(f"{self.seed}|".encode())
        digest.update(np.ascontiguousarray(lesson.rows).tobytes())
        memory.learn(lesson.rows.astype(np.float32), lesson.label,
                     shuffle_seed=int.from_bytes(digest.digest()[:8], "little"))

    def forget(self, what: str | int) -> Forgotten:
        """Forget a label (a string: the class and its lessons) or a lesson (an int id:
        that one :meth:`learn` call, exactly, by replaying the others). KeyError if unknown."""
        if isinstance(what, str):
            self._before_last = None
            nodes = self.memory.forget(what)  # KeyError for an unknown label
            gone = tuple(lesson.id for lesson in self._lessons if lesson.label == what)
            self._lessons = [lesson for lesson in self._lessons if lesson.label != what]
            return Forgotten(gone, nodes)
        if isinstance(what, (int, np.integer)) and not isinstance(what, bool):
            what = int(what)
            if not any(lesson.id == what for lesson in self._lessons):
                raise KeyError(f"no lesson {what} (lessons: {[lesson.id for lesson in self._lessons]})")
            if not self._replayable:
                raise ValueError("this memory was not built from recorded lessons alone (loaded from an "
                                 "LB-SOINN file, or lessons not kept): labels can be forgotten, lessons not")
            before = self.network.n_nodes_
            undo, self._before_last = self._before_last, None
            self._lessons = [lesson for lesson in self._lessons if lesson.id != what]
            # the memory before the last lesson is what a replay of the others builds, exactly
            self.memory = undo[1] if undo is not None and undo[0] == what else self.replay(self._lessons)
            after = self.network.n_nodes_ if self.network.__sklearn_is_fitted__() else 0
            return Forgotten((what,), before - after)
        raise TypeError(f"forget takes a label (str) or a lesson id (int), not {type(what).__name__}")

    def replay(self, lessons: Sequence[Lesson]) -> ObjectClassifier:
        """A fresh memory (same parameters and seed) taught ``lessons`` in order."""
        memory = ObjectClassifier(self.soinn, self.seed, network=LBSOINN(**self.network.get_params()))
        for lesson in lessons:
            self._teach(memory, lesson)
        return memory

    # ------------------------------------------------------------- persistence
    @staticmethod
    def _file(path: str | Path) -> Path:
        p = Path(path)
        return p / FILE_NAME if p.is_dir() else p

    def save(self, path: str | Path) -> Path:
        """Write the memory and the lessons to ``path`` (a folder: ``<folder>/eyes.npz``),
        atomically; returns the file written."""
        return self.saver()(path)

    def saver(self) -> Callable[[str | Path], Path]:
        """:meth:`save` of the memory as it is now, to call later, from any thread.

        The memory's arrays are copied now (a few milliseconds); the call builds and writes
        the file (the slow part, growing with every lesson kept), so a caller can go on
        learning meanwhile (the robot's session writes its memory in the background)."""
        lessons = tuple(self._lessons)  # a lesson's rows are never changed once learned
        dim = self.network.n_features_in_ if self.network.__sklearn_is_fitted__() else 0
        meta = {
            "format": FORMAT, "version": FORMAT_VERSION, "seed": self.seed, "lesson_dtype": self.lesson_dtype,
            "keep_lessons": self.keep_lessons, "replayable": self._replayable, "next_lesson": self._next_lesson,
            "features": self.feature_config.model_dump(mode="json"),
            "lessons": [{"id": x.id, "label": x.label, "views": x.views, "identity": x.identity} for x in lessons],
        }
        memory = {f"memory.{k}": np.array(v, copy=True) for k, v in self.network.to_arrays().items()}
        dtype = self.lesson_dtype

        def write(path: str | Path) -> Path:
            target = self._file(path)
            # the lessons' rows go to the file block by block: never concatenated, and written
            # without the interpreter lock (the turns' threads go on meanwhile)
            rows = [x.rows for x in lessons] if lessons else np.zeros((0, dim), dtype=dtype)
            atomic_write_npz(target, {"eyes": np.array(json.dumps(meta, allow_nan=False)), "lessons": rows, **memory})
            return target

        return write

    @classmethod
    def load(cls, path: str | Path, features: FeatureConfig | None = None, **options: Any) -> Eyes:
        """Read :meth:`save`'s file (or a plain LB-SOINN memory file); ``features`` overrides
        the saved feature settings, ``options`` are the constructor's (cache, view_limit, ...)."""
        p = cls._file(path)
        arrays = read_npz(p, "a memory file")

        def fail(msg: str) -> FormatError:
            return FormatError(f"{p}: {msg}")

        if "eyes" not in arrays:
            if "meta" in arrays:  # a bare LB-SOINN file: the memory without lessons
                network = LBSOINN.from_arrays(arrays, p)
                return cls(SoinnConfig(**network.get_params()), features, memory=ObjectClassifier(
                    SoinnConfig(**network.get_params()), options.get("seed", 0), network=network), **options)
            raise fail(f"neither a {FORMAT} nor an {SOINN_FORMAT} file (no 'eyes' entry)")
        meta = npz_header(p, arrays, "eyes", FORMAT, FORMAT_VERSION)
        network = LBSOINN.from_arrays({k[len("memory."):]: v for k, v in arrays.items() if k.startswith("memory.")}, p)
        seed, dtype, next_lesson = meta.get("seed"), meta.get("lesson_dtype"), meta.get("next_lesson")
        if not isinstance(seed, int) or isinstance(seed, bool):
            raise fail(f"'seed' must be an integer, got {seed!r}")
        if dtype not in LESSON_DTYPES:
            raise fail(f"'lesson_dtype' must be one of {LESSON_DTYPES}, got {dtype!r}")
        if not isinstance(next_lesson, int) or next_lesson < 0:
            raise fail(f"'next_lesson' must be an integer >= 0, got {next_lesson!r}")
        if features is None:
            try:
                features = FeatureConfig(**meta.get("features", {}))
            except (TypeError, ValueError) as exc:
                raise fail(f"bad feature settings ({exc})") from None
        rows = arrays.get("lessons")
        if rows is None or rows.dtype != np.dtype(dtype) or rows.ndim != 2:
            raise fail(f"'lessons' must be a 2-D {dtype} array, got "
                       f"{None if rows is None else f'{rows.dtype}{list(rows.shape)}'}")
        if not np.isfinite(rows).all():
            raise fail("'lessons' contains NaN or infinity")
        records = meta.get("lessons")
        if not isinstance(records, list):
            raise fail("'lessons' entry of the JSON must be a list")
        lessons, start, last = [], 0, -1
        for record in records:
            ok = (isinstance(record, dict) and isinstance(record.get("id"), int) and last < record["id"] < next_lesson
                  and isinstance(record.get("label"), str) and record["label"]
                  and isinstance(record.get("views"), int) and record["views"] >= 1
                  and isinstance(record.get("identity"), str))
            if not ok:
                raise fail(f"bad lesson record {record!r} (id increasing below next_lesson, label, views >= 1, identity)")
            stop = start + record["views"]
            if stop > len(rows):
                raise fail(f"lesson {record['id']} needs rows {start}-{stop} but 'lessons' has {len(rows)}")
            lessons.append(Lesson(record["id"], record["label"], record["identity"], rows[start:stop]))
            start, last = stop, record["id"]
        if start != len(rows):
            raise fail(f"'lessons' has {len(rows)} rows but the lesson records cover {start}")
        if lessons and network.__sklearn_is_fitted__() and rows.shape[1] != network.n_features_in_:
            raise fail(f"lessons are {rows.shape[1]}-d but the memory holds {network.n_features_in_}-d features")
        known = set(network.classes_.tolist()) if network.__sklearn_is_fitted__() else set()
        unknown = sorted({x.label for x in lessons} - known)
        if unknown:
            raise fail(f"lessons of labels the memory does not know: {', '.join(unknown)}")
        soinn = SoinnConfig(**network.get_params())
        options.setdefault("lesson_dtype", dtype)
        options.setdefault("keep_lessons", bool(meta.get("keep_lessons", True)))
        eyes = cls(soinn, features, seed=seed, memory=ObjectClassifier(soinn, seed, network=network), **options)
        eyes._lessons, eyes._next_lesson = lessons, next_lesson
        eyes._replayable = bool(meta.get("replayable", False)) and eyes.keep_lessons
        return eyes


def warm_up() -> None:
    """Load every compiled kernel the memory calls, in this process, by teaching a throwaway one.

    The kernels compile (or load from numba's cache) on first use: 1.5 s in all, and 10-20 ms
    for each one first needed later, a node split's or a node removal's a few objects into a
    session. A server calls this before its first turn so that no tutor waits for one. The
    throwaway memory makes a periodic pass every 6 inputs, so that load balancing splits a
    node and denoising removes one; two classes give it the kernels of a memory with nodes."""
    rng = np.random.default_rng(0)
    spare = Eyes(SoinnConfig(**{"lambda": 6}), seed=0)
    for lesson in range(4):
        rows = rng.normal(size=(12, 16)).astype(np.float32) + 4.0 * (lesson % 2)
        spare.learn(Features(rows), "ab"[lesson % 2])
    spare.classify(Features(rng.normal(size=(8, 16)).astype(np.float32)))
