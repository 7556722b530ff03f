"""The Washington RGB-D Object Dataset reader, with the paper's view sampling and cached features.

One reader serves the real dataset and the embedded world (both are written in
the layout of :mod:`vision.datasets.layout`). Per object instance the paper
keeps 120 random views, shuffled per object, and uses 50% of them to learn and
25% to test (section 4.2, :class:`~vision.config.DatasetConfig`). The draw is
seeded per instance (from the sampling seed and the instance name), so an
instance's split never depends on which other instances are loaded.

>>> from vision.datasets import RGBDDataset  # doctest: +SKIP
>>> world = RGBDDataset("data/world-seed0/rgbd-dataset")  # doctest: +SKIP
>>> learn, test = world.features("coffee_mug_1")  # (60, 1280), (30, 1280) float32  # doctest: +SKIP
"""

from __future__ import annotations

import os
import zlib
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from robotio.cli import quiet_stderr
from robotio.progress import progress
from vision.cache import FeatureCache, FileDigests, view_key
from vision.config import DatasetConfig, FeatureConfig
from vision.datasets.layout import DATASET_FOLDER, SUFFIXES, parse_instance, parse_view_file
from vision.preprocess import KINECT, ImageError, Intrinsics, RGBDView, read_view

if TYPE_CHECKING:  # torch is imported only when features must be computed
    from vision.features import FeatureExtractor

__all__ = ["LayoutError", "RGBDDataset", "Split", "ViewFeatures", "ViewFiles"]


class LayoutError(ValueError):
    """A folder that is not (or not entirely) in the Washington RGB-D layout."""


@dataclass(frozen=True)
class ViewFiles:
    """The files of one view; ``mask`` and ``loc`` may be absent."""

    instance: str
    video: int
    frame: int
    rgb: Path
    depth: Path
    mask: Path | None
    loc: Path | None

    @property
    def name(self) -> str:
        return f"{self.instance}_{self.video}_{self.frame}"

    def files(self) -> tuple[Path | None, ...]:
        return self.rgb, self.depth, self.mask, self.loc

    def read(self, camera: Intrinsics = KINECT) -> RGBDView:
        return read_view(self.rgb, self.depth, self.mask, self.loc, camera)


class Split(NamedTuple):
    """An instance's sampled views: those to learn from and those to classify."""

    learn: tuple[ViewFiles, ...]
    test: tuple[ViewFiles, ...]


class ViewFeatures(NamedTuple):
    """Feature rows (float32, one per view) of an instance's learn and test views."""

    learn: np.ndarray
    test: np.ndarray


class RGBDDataset:
    """A dataset in the Washington layout: categories, instances, sampled views, features.

    ``root`` is the ``rgbd-dataset`` folder or its parent. Features come from
    ``cache`` (default ``<project>/.cache``) and are computed on first request.
    """

    def __init__(self, root: str | Path, config: DatasetConfig | None = None,
                 features: FeatureConfig | None = None, cache: str | Path | None = None,
                 camera: Intrinsics = KINECT, extractor: FeatureExtractor | None = None, strict: bool = False):
        root = Path(root)
        if (root / DATASET_FOLDER).is_dir():
            root = root / DATASET_FOLDER
        if not root.is_dir():
            raise LayoutError(f"{root}: not a folder" if root.exists() else f"{root}: no such folder")
        self.root = root
        self.config = config or DatasetConfig()
        self.feature_config = features or FeatureConfig()
        self.camera = camera
        self.cache_dir = Path(cache) if cache is not None else _default_cache()
        self._extractor = extractor
        #: an incomplete view (RGB without depth, depth without RGB) fails (True) or is skipped
        #: and listed here as ``(path, why)`` (the real dataset has such gaps)
        self.strict = strict
        self.skipped: list[tuple[Path, str]] = []
        self._skipped_paths: set[Path] = set()
        self._views: dict[str, tuple[ViewFiles, ...]] = {}
        self._instances = self._scan_instances()

    # -- structure --------------------------------------------------------------------------

    def _scan_instances(self) -> dict[str, str]:
        instances: dict[str, str] = {}
        for category in sorted(os.scandir(self.root), key=lambda e: e.name):
            if not category.is_dir() or category.name.startswith("."):
                continue
            for entry in os.scandir(category.path):
                if not entry.is_dir() or entry.name.startswith("."):
                    continue
                try:
                    owner, _ = parse_instance(entry.name)
                except ValueError:
                    owner = None
                if owner != category.name:
                    raise LayoutError(f"{entry.path}: expected instance folders named "
                                      f"{category.name}_<n> inside {category.name}/")
                instances[entry.name] = category.name
        if not instances:
            raise LayoutError(
                f"{self.root}: not a Washington RGB-D layout: expected <category>/<category>_<n>/"
                f"<category>_<n>_<video>_<frame>_{SUFFIXES['rgb']} (with _{SUFFIXES['depth']})")
        return dict(sorted(instances.items(), key=lambda kv: parse_instance(kv[0])))

    @property
    def categories(self) -> tuple[str, ...]:
        return tuple(sorted(set(self._instances.values())))

    @property
    def instances(self) -> tuple[str, ...]:
        """Every instance, ordered by category then number (``apple_2`` before ``apple_10``)."""
        return tuple(self._instances)

    def instances_of(self, category: str) -> tuple[str, ...]:
        if category not in self.categories:
            raise KeyError(f"no category {category!r} in {self.root}")
        return tuple(i for i, c in self._instances.items() if c == category)

    def category_of(self, instance: str) -> str:
        try:
            return self._instances[instance]
        except KeyError:
            raise KeyError(f"no instance {instance!r} in {self.root}") from None

    def __len__(self) -> int:
        return len(self._instances)

    def __repr__(self) -> str:
        return f"RGBDDataset({str(self.root)!r}: {len(self.categories)} categories, {len(self)} instances)"

    def views(self, instance: str) -> tuple[ViewFiles, ...]:
        """All views of an instance, ordered by (video, frame); checked for missing depth."""
        if instance not in self._views:
            folder = self.root / self.category_of(instance) / instance
            found: dict[tuple[int, int], dict[str, Path]] = {}
            for entry in os.scandir(folder):
                parsed = parse_view_file(entry.name, instance)
                if parsed is not None:
                    video, frame, channel = parsed
                    found.setdefault((video, frame), {})[channel] = Path(entry.path)
            views = []
            for (video, frame), files in sorted(found.items()):
                stem = folder / f"{instance}_{video}_{frame}"
                problem = None
                if "crop" not in files:
                    if "depthcrop" not in files:
                        continue  # a stray mask or loc file alone is not a view
                    problem = (Path(f"{stem}_{SUFFIXES['rgb']}"), f"{stem}_{SUFFIXES['rgb']}: missing "
                                                                  "(its depth image exists)")
                elif "depthcrop" not in files:
                    problem = (files["crop"], f"{stem}_{SUFFIXES['depth']}: missing depth image for "
                                              f"{stem.name}_{SUFFIXES['rgb']}")
                if problem is not None:
                    if self.strict:
                        raise LayoutError(problem[1])
                    self.skipped.append(problem)
                    continue
                views.append(ViewFiles(instance, video, frame, files["crop"], files["depthcrop"],
                                       files.get("maskcrop"), files.get("loc")))
            if not views:
                raise LayoutError(f"{folder}: no views (<instance>_<video>_<frame>_{SUFFIXES['rgb']})")
            self._views[instance] = tuple(views)
        return self._views[instance]

    # -- the paper's sampling ---------------------------------------------------------------

    def split(self, instance: str) -> Split:
        """The instance's learn and test views: ``images_per_object`` random views, shuffled,
        the first ``learn_fraction`` to learn, the next ``test_fraction`` to test."""
        views = self.views(instance)
        c = self.config
        rng = np.random.default_rng([c.sampling_seed, zlib.crc32(instance.encode())])
        kept = rng.permutation(len(views))[: c.images_per_object]
        n = len(kept)
        n_learn = int(round(c.learn_fraction * n))
        n_test = min(int(round(c.test_fraction * n)), n - n_learn)
        return Split(tuple(views[i] for i in kept[:n_learn]), tuple(views[i] for i in kept[n_learn:n_learn + n_test]))

    # -- features ---------------------------------------------------------------------------

    @cached_property
    def _digests(self) -> FileDigests:
        return FileDigests(self.cache_dir / "file-digests.json")

    @cached_property
    def _cache(self) -> FeatureCache:
        from vision.features import backbone_identity, pipeline_key

        if self._extractor is not None:
            return FeatureCache(self.cache_dir, self._extractor.key)
        spec = self.feature_config.backbone
        return FeatureCache(self.cache_dir, pipeline_key(self.feature_config, backbone_identity(spec)))

    @property
    def cache_folder(self) -> Path:
        """Where this dataset's features live (one folder per feature pipeline)."""
        return self._cache.folder

    @property
    def extractor(self) -> FeatureExtractor:
        """The CNN, built on first need (reading cached features never needs it)."""
        if self._extractor is None:
            from vision.features import FeatureExtractor

            self._extractor = FeatureExtractor(self.feature_config)
        return self._extractor

    def view_keys(self, views: Sequence[ViewFiles]) -> list[str]:
        return [view_key(self._digests.digest(f) if f is not None else None for f in v.files()) for v in views]

    def view_features(self, views: Sequence[ViewFiles]) -> np.ndarray:
        """Features (n, D) float32 of the views that read whole, in order, from the cache or
        computed; the others are listed in :attr:`skipped` (or fail, when ``strict``)."""
        rows, readable = self._rows(views)
        return rows[readable]

    def _rows(self, views: Sequence[ViewFiles]) -> tuple[np.ndarray, np.ndarray]:
        """(N, D) rows of ``views`` and which of them are real: a view that cannot be read
        (corrupt, truncated, a depth map without one valid pixel, features that are not
        finite) keeps a row of NaNs, is never cached, and is skipped or fails (``strict``)."""
        keys = self.view_keys(views)
        cached, missing = self._cache.get(keys)
        readable = np.ones(len(views), bool)
        if missing:
            read = {i: view for i in missing if (view := self._read(views[i])) is not None}
            fresh = self._embed(views, read)
            good = [i for i, row in fresh.items()
                    if np.isfinite(row).all() or self._skip(views[i], f"{views[i].rgb}: its features are not finite")]
            if good:
                self._cache.put([keys[i] for i in good], np.stack([fresh[i] for i in good]))
            dim = next(iter(fresh.values())).shape[0] if fresh else (cached.shape[1] if cached is not None else 0)
            if cached is None:
                cached = np.empty((len(views), dim), np.float32)
            for i in missing:
                cached[i] = fresh[i] if i in good else np.nan
            readable[[i for i in missing if i not in good]] = False
        self._digests.save()
        return (cached if cached is not None else np.zeros((len(views), 0), np.float32)), readable

    def _read(self, view: ViewFiles) -> RGBDView | None:
        try:
            with quiet_stderr():  # libpng's own "error:" line for a truncated file: the warning says it
                rgbd = view.read(self.camera)
            if rgbd.depth is not None and not (rgbd.depth > 0).any():
                raise ImageError(f"{view.depth}: depth map has no valid pixel (all zero)")
        except (ImageError, OSError) as exc:
            self._skip(view, str(exc))
            return None
        return rgbd

    def _embed(self, views: Sequence[ViewFiles], read: dict[int, RGBDView]) -> dict[int, np.ndarray]:
        """The CNN's row for each view read; one at a time if the batch fails on one of them."""
        if not read:
            return {}
        try:
            return dict(zip(read, self.extractor.features(list(read.values())), strict=True))
        except ImageError:
            rows = {}
            for i, rgbd in read.items():
                try:
                    rows[i] = self.extractor.features([rgbd])[0]
                except ImageError as exc:
                    self._skip(views[i], str(exc))
            return rows

    def _skip(self, view: ViewFiles, why: str) -> bool:
        """Record an unreadable view (once), or fail with ``why`` when strict; always False."""
        if self.strict:
            raise LayoutError(why)
        if view.rgb not in self._skipped_paths:
            self._skipped_paths.add(view.rgb)
            self.skipped.append((view.rgb, why))
        return False

    def features(self, instance: str) -> ViewFeatures:
        """The instance's learn and test features, e.g. (60, 1280) and (30, 1280) float32
        (fewer where views were skipped as unreadable)."""
        split = self.split(instance)
        rows, readable = self._rows(split.learn + split.test)
        n = len(split.learn)
        learn, test = rows[:n][readable[:n]], rows[n:][readable[n:]]
        if len(learn) == 0 or len(test) == 0:
            raise LayoutError(f"{self.root / self.category_of(instance) / instance}: none of its "
                              f"{'learn' if len(learn) == 0 else 'test'} views could be read "
                              f"({len(split.learn) if len(learn) == 0 else len(split.test)} sampled)")
        return ViewFeatures(learn, test)

    def compute_features(self, instances: Iterable[str] | None = None, show_progress: bool | None = None) -> int:
        """Fill the cache for ``instances`` (default: all); returns how many views were computed."""
        chosen = list(instances) if instances is not None else list(self.instances)
        computed = 0
        for instance in progress(chosen, total=len(chosen), desc="features", unit="object", enabled=show_progress):
            split = self.split(instance)
            views = split.learn + split.test
            keys = self.view_keys(views)
            _, missing = self._cache.get(keys)
            if missing:
                computed += int(self._rows(views)[1][missing].sum())
        self._digests.save()
        return computed


def _default_cache() -> Path:
    return Path(__file__).resolve().parents[2] / ".cache"
