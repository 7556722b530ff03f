"""What the robot looks at in the chat: a world of objects, each seen on demand, and a looker that
fetches the next one in the background while you type.

A world names its objects (``instances``) and, for one of them, gives what the robot's eyes
take (``eye_views``: views, image paths or a folder), one view to show on screen and the path
to print. Worlds: the embedded synthetic world (the default: rendered on demand, never the
whole world), a Washington RGB-D folder (:class:`vision.datasets.RGBDDataset`), a folder of
your own images (each image, or each sub-folder of images, is one object) and ``camera:N``.

:class:`Looker` turns an object into a :class:`Sighting` (its CNN features, with the feature
cache of ``paths.cache`` so that a view is embedded once) on one background thread: the chat
asks for the current object and, right after, for the next one, so that the next object is
usually ready when the tutor moves on. Only vision is used here; the dialogue lives in
:mod:`dialogue.robot`.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["CameraWorld", "EmbeddedWorld", "ImageWorld", "Looker", "Sighting", "WashingtonWorld", "open_world",
           "photo_sighting_spec", "photo_views_id", "warm_memory"]


@dataclass(frozen=True)
class Sighting:
    """One object as the robot saw it: features for its eyes, one view for your eyes."""

    name: str
    views_id: str
    features: Any  # vision.eyes.Features
    view: Any  # a vision.preprocess.RGBDView to show (None: nothing to show)
    path: str  # the image shown, as a path (rendered views: the file it would be in the world's layout)
    category: str | None  # the true category where the world knows it (the simulated tutor uses it)
    seconds: float  # how long it took to see


def _spread(items: Sequence[Any], count: int) -> list[Any]:
    """``count`` items spread evenly over ``items`` (all of them when there are fewer)."""
    if len(items) <= count:
        return list(items)
    keep = np.linspace(0, len(items) - 1, count).round().astype(int)
    return [items[i] for i in keep]


def _shown(path: Path) -> str:
    """A path as the user reads it best: relative to the current folder when it lies below it."""
    try:
        return str(path.resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)


class EmbeddedWorld:
    """The embedded synthetic world, each instance rendered when it is needed (about 1 s)."""

    kind = "embedded"

    def __init__(self, seed: int = 0, per_object: int = 30, data: Path | None = None):
        from vision.datasets.layout import DATASET_FOLDER
        from vision.datasets.synthetic import OnDemandWorld, WorldSpec, world_folder_name

        spec = WorldSpec(seed=seed)
        self.world = OnDemandWorld(spec, per_object=per_object)
        self.instances: tuple[str, ...] = self.world.instances
        self.root = (data or Path("data")) / world_folder_name(spec) / DATASET_FOLDER
        self.description = f"the embedded world (seed {seed}: {len(self.instances)} objects, rendered on demand)"

    def category_of(self, name: str) -> str | None:
        return self.world.category_of(name)

    def views_id(self, name: str) -> str:
        return self.world.identity(name)

    def name_of(self, views_id: str) -> str | None:
        for name in self.instances:  # identities embed the name: world:version:seed:name:views
            if views_id == self.world.identity(name):
                return name
        return None

    def look(self, name: str) -> tuple[Any, Any, str]:
        views = self.world.views(name)
        category = self.world.category_of(name)
        return views, views[0], f"{_shown(self.root / category / name / views[0].name)} (rendered on demand)"


class WashingtonWorld:
    """A folder in the Washington RGB-D layout; ``per_object`` views of each instance, spread over its videos."""

    kind = "washington"

    def __init__(self, root: str | Path, per_object: int = 30, config: Any = None):
        from vision.datasets import RGBDDataset

        self.dataset = RGBDDataset(root, config)
        self.per_object = per_object
        self.instances = self.dataset.instances
        self.description = f"{self.dataset.root} ({len(self.instances)} objects, Washington RGB-D layout)"

    def category_of(self, name: str) -> str | None:
        return self.dataset.category_of(name)

    def views_id(self, name: str) -> str:
        return f"washington:{self.dataset.root}:{name}:{self.per_object}"

    def name_of(self, views_id: str) -> str | None:
        name = views_id.split(":")[-2] if views_id.startswith("washington:") else None
        return name if name in self.instances else None

    def look(self, name: str) -> tuple[Any, Any, str]:
        files = _spread(self.dataset.views(name), self.per_object)
        return [str(f.rgb) for f in files], files[0].read(self.dataset.camera), str(files[0].rgb)


class ImageWorld:
    """A folder of your own images: every image in it (with its ``_depth``/``_mask`` companions,
    if any) is one object, and so is every sub-folder (its images are the object's views)."""

    kind = "images"

    def __init__(self, folder: str | Path, per_object: int = 30):
        from vision.sources import IMAGE_SUFFIXES, FolderSource

        self.folder = Path(folder).resolve()
        self.per_object = per_object
        objects: dict[str, Path] = {}
        for sub in sorted(p for p in self.folder.iterdir() if p.is_dir() and not p.name.startswith(".")):
            if any(f.suffix.lower() in IMAGE_SUFFIXES for f in sub.iterdir()):
                objects[sub.name] = sub
        self.companions: dict[Path, tuple] = {}
        if any(f.suffix.lower() in IMAGE_SUFFIXES for f in self.folder.iterdir() if f.is_file()):
            for rgb, depth, mask, _ in FolderSource(self.folder).files():
                objects.setdefault(rgb.stem, rgb)
                self.companions[rgb] = (depth, mask)
        if not objects:
            raise ValueError(f"{self.folder}: no images and no folders of images ({', '.join(IMAGE_SUFFIXES)})")
        self.objects = objects
        self.instances = tuple(objects)
        self.description = f"{self.folder} ({len(objects)} objects: your images)"

    def category_of(self, name: str) -> str | None:
        return None

    def views_id(self, name: str) -> str:
        return f"images:{self.objects[name]}:{self.per_object}"

    def name_of(self, views_id: str) -> str | None:
        return next((n for n in self.instances if self.views_id(n) == views_id), None)

    def look(self, name: str) -> tuple[Any, Any, str]:
        from vision.sources import FolderSource, ImageSource

        path = self.objects[name]
        if path.is_dir():
            files = _spread(FolderSource(path).files(), self.per_object)
            rgb, depth, mask, _ = files[0]
            return [str(f[0]) for f in files], ImageSource(rgb, depth, mask).views()[0], str(rgb)
        return str(path), ImageSource(path, *self.companions.get(path, (None, None))).views()[0], str(path)


class CameraWorld:
    """``camera:N``: every object is ``per_object`` frames grabbed when the robot turns to it."""

    kind = "camera"

    def __init__(self, spec: str, per_object: int = 30, objects: int = 1000):
        self.spec = spec
        self.per_object = per_object
        self.instances = tuple(f"camera-object-{i}" for i in range(1, objects + 1))
        self.description = f"{spec} ({per_object} frames per object)"
        self._grabbed: dict[str, Any] = {}

    def category_of(self, name: str) -> str | None:
        return None

    def views_id(self, name: str) -> str:
        return f"camera:{self.spec}:{name}"

    def name_of(self, views_id: str) -> str | None:
        return None  # frames are not kept: a resumed camera object cannot be looked at again

    def look(self, name: str) -> tuple[Any, Any, str]:
        from vision.sources import open_source

        with open_source(self.spec) as camera:
            views = camera.views(self.per_object)
        if not views:
            raise ValueError(f"{self.spec}: the camera gave no frames")
        return views, views[0], f"{self.spec} (live frames)"


def open_world(spec: str | None, *, seed: int = 0, per_object: int = 30, data: Path | None = None,
               dataset_config: Any = None):
    """The world a ``--world`` word names: None (the embedded world), ``camera:N``, a Washington
    RGB-D folder (one with ``rgbd-dataset/`` or ``<category>/<category>_<n>/``), a folder of images."""
    if spec is None or spec == "embedded":
        return EmbeddedWorld(seed, per_object, data)
    if spec.startswith("camera:"):
        return CameraWorld(spec, per_object)
    folder = Path(spec)
    if not folder.is_dir():
        raise ValueError(f"--world {spec}: not a folder, camera:N or 'embedded'")
    from vision.datasets import LayoutError

    try:
        return WashingtonWorld(folder, per_object, dataset_config)
    except LayoutError:
        return ImageWorld(folder, per_object)


def photo_views_id(path: str | Path, depth: str | Path | None = None) -> str:
    """The views' name of a ``/show PATH [DEPTH]`` object (a resumed session looks at it again)."""
    return f"photo:{Path(path).resolve()}" + (f"|{Path(depth).resolve()}" if depth else "")


def photo_sighting_spec(views_id: str) -> tuple[Path, Path | None] | None:
    if not views_id.startswith("photo:"):
        return None
    path, _, depth = views_id[len("photo:"):].partition("|")
    return Path(path), Path(depth) if depth else None


class Looker:
    """Sees objects on one background thread: features through ``eyes`` (an Eyes with the
    feature cache), so that the current object's features are computed once and the next
    object's while the tutor types. ``warm`` runs once first (e.g. compiling the memory's kernels)."""

    def __init__(self, eyes: Any, warm: Callable[[], None] | None = None, keep: int = 4):
        self.eyes = eyes
        self.pool = ThreadPoolExecutor(1, thread_name_prefix="looker")
        self.lock = threading.Lock()
        self.futures: dict[str, Future] = {}
        self.keep = keep
        self._warm = warm

    def see(self, key: str, load: Callable[[], tuple[Any, Any, str, str, str | None]]) -> Future:
        """The sighting of ``key`` (a future): ``load()`` gives (eye views, view, path, views_id, category)."""
        with self.lock:
            future = self.futures.get(key)
            if future is None or (future.done() and future.exception() is not None):
                future = self.pool.submit(self._see, key, load)
                self.futures[key] = future
                while len(self.futures) > self.keep:
                    self.futures.pop(next(iter(self.futures)))
            return future

    def warm(self) -> None:
        """Run the warm-up job (once) behind whatever is queued."""
        if self._warm is not None:
            job, self._warm = self._warm, None
            self.pool.submit(job)

    def _see(self, key: str, load) -> Sighting:
        started = time.perf_counter()
        eye_views, view, path, views_id, category = load()
        features = self.eyes.see(eye_views)
        from vision.eyes import Features

        features = Features(features.rows, views_id)  # the session names the views as the world does
        return Sighting(key, views_id, features, view, path, category, time.perf_counter() - started)

    def close(self) -> None:
        self.pool.shutdown(wait=True, cancel_futures=True)


def warm_memory(soinn: Any = None) -> None:
    """Compile the memory's kernels (numba, cached on disk after the first time) on a throwaway
    memory, so that the first lesson of a fresh install does not wait for the compiler."""
    from vision.eyes import Eyes

    rng = np.random.default_rng(0)
    eyes = Eyes(soinn, seed=0, keep_lessons=False)
    for label, centre in (("a", 0.0), ("b", 1.0)):
        eyes.learn((rng.normal(centre, 0.1, (4, 8))).astype(np.float32), label)
    eyes.classify(rng.normal(0, 0.1, (3, 8)).astype(np.float32))
