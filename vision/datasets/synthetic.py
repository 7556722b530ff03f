"""The embedded default world: synthetic RGB-D views of household-like objects on a turntable.

Every instance of the catalogue (``world.yaml``) is filmed like the Washington
RGB-D objects: three camera elevations (30, 45, 60 degrees), a full turn of the
turntable per elevation (40 frames, 9 degrees apart with a little jitter), lit
RGB with sensor noise, metric depth with Kinect-like noise, disparity
quantisation and holes (grazing surfaces, silhouette edges, glossy highlights,
dropouts), and an imperfect object mask. Views are cropped around the object
and written in exactly the Washington layout (``vision.datasets.layout``), so
the one reader serves the real dataset and this world.

The world is a pure function of the seed and the catalogue: each instance has
its own generator seeded from (seed, category, n), so instances are generated in
parallel and any subset reproduces the same files. :func:`ensure_world`
generates it once under the data folder and reuses it while its manifest
(generator version, seed, catalogue digest) matches.
"""

from __future__ import annotations

import os
import shutil
import tempfile
import time
import zlib
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from robotio.atomic import FormatError, file_mode, read_versioned_json, write_versioned_json
from robotio.progress import progress
from vision.datasets.catalogue import (
    CATALOGUE_PATH,
    CategorySpec,
    InstanceModel,
    load_catalogue,
    sample_instance,
)
from vision.datasets.layout import DATASET_FOLDER, SUFFIXES, instance_name, view_stem
from vision.datasets.render import cast, look_at, part_corners
from vision.preprocess import KINECT, RGBDView

__all__ = [
    "ELEVATIONS", "FRAMES", "OnDemandWorld", "WorldSpec", "WorldTargetError", "check_world_target", "ensure_world",
    "generate_world", "instance_views", "render_view",
]

GENERATOR_VERSION = 2
MANIFEST = "world.json"
MANIFEST_FORMAT = "robot-tutor.synthetic-world"
#: Camera elevations above the turntable, degrees (Washington: about 30, 45, 60).
ELEVATIONS = (30.0, 45.0, 60.0)
#: Frames per turn of the turntable.
FRAMES = 40
_FULL = (640, 480)
_TURNTABLE_RADIUS = 0.24
_WALL_DISTANCE = 1.9  # metres behind the turntable axis, along the camera's view


@dataclass(frozen=True)
class WorldSpec:
    """What to generate: the seed, the catalogue, and optionally a subset (for tests)."""

    seed: int = 0
    catalogue: Path = CATALOGUE_PATH
    categories: tuple[str, ...] | None = None  # None: all of the catalogue
    instances: int | None = None  # per category; None: the catalogue's count
    frames: int = FRAMES
    elevations: tuple[float, ...] = ELEVATIONS


# --- shading -----------------------------------------------------------------------------------

def _lookup(field: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    h, w = field.shape
    return field[(np.floor(v * h).astype(np.int64)) % h, (np.floor(u * w).astype(np.int64)) % w]


def _albedo(material, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Surface colour (N, 3) of a material at texture coordinates (u, v)."""
    c1, c2, f = material.colour, material.second, material.frequency
    coarse = _lookup(material.coarse, u, v)
    fine = _lookup(material.fine, u * 2, v * 2)
    kind = material.texture
    if kind == "blotch":
        w = np.clip((coarse - 0.35) * 2.5, 0, 1)
    elif kind == "speckle":
        w = (fine > 0.88).astype(np.float64)
    elif kind == "stripes":
        w = (np.mod(v * f, 1.0) < 0.45).astype(np.float64)
    elif kind == "vstripes":
        w = (np.mod(u * f * 2, 1.0) < 0.35).astype(np.float64) * 0.8
    elif kind == "band":
        # A label: a band of the pattern colour with blocky "print" in the base colour.
        band = (v > 0.25) & (v < 0.72)
        blocks = _lookup(material.fine, np.floor(u * 24) / 24 / 2, np.floor(v * 10) / 10 / 2) > 0.7
        w = (band & ~blocks).astype(np.float64)
    elif kind == "checker":
        w = (np.mod(np.floor(u * f * 2) + np.floor(v * f), 2) == 1).astype(np.float64)
    elif kind == "grid":
        w = ((np.mod(u * f * 3, 1.0) < 0.18) | (np.mod(v * f * 2, 1.0) < 0.18)).astype(np.float64)
    elif kind == "dots":
        du, dv = np.mod(u * f * 2, 1.0) - 0.5, np.mod(v * f, 1.0) - 0.5
        w = (du * du + dv * dv < 0.09).astype(np.float64)
    elif kind == "noise":
        w = np.clip(coarse * 0.6 + fine * 0.4 - 0.2, 0, 1)
    else:
        w = np.zeros_like(u)
    colour = c1[None, :] * (1 - w[:, None]) + c2[None, :] * w[:, None]
    return colour * (0.92 + 0.16 * coarse[:, None])  # gentle large-scale shading variation


def _shade(albedo, normal_cam, view_dir, light, shine, ambient):
    lambert = np.clip((normal_cam * light).sum(1), 0, None)
    half = light[None, :] - view_dir
    half /= np.linalg.norm(half, axis=1, keepdims=True)
    spec = np.clip((normal_cam * half).sum(1), 0, None) ** 40 * shine
    return albedo * (ambient + (1 - ambient) * lambert)[:, None] + spec[:, None] * 0.8, spec


# --- one view ----------------------------------------------------------------------------------

def render_view(model: InstanceModel, elevation: float, azimuth: float, rng: np.random.Generator,
                distance: float = 0.85, white: np.ndarray | None = None):
    """One cropped view: (rgb uint8 (h, w, 3), depth uint16 mm, mask bool, (left, top) in 640x480)."""
    cam = KINECT
    target = np.array([0.0, model.height / 2, 0.0])
    el, az = np.radians(elevation), np.radians(azimuth)
    eye = target + distance * np.array([np.cos(el) * np.sin(az), np.sin(el), np.cos(el) * np.cos(az)])
    world_to_cam = look_at(eye, target)
    # Each part's screen rectangle (its projected bounding box); the window is their union.
    cx_img, cy_img = cam.cx + rng.normal(0, 6), cam.cy + rng.normal(0, 6)
    boxes = []
    for part in model.parts:
        p = (part_corners(part) - eye) @ world_to_cam.T
        z = np.maximum(p[:, 2], 0.05)
        px, py = cam.fx * p[:, 0] / z + cx_img, cam.fy * p[:, 1] / z + cy_img
        boxes.append((np.floor(py.min()) - 1, np.ceil(py.max()) + 2, np.floor(px.min()) - 1, np.ceil(px.max()) + 2))
    boxes = np.array(boxes)
    margin = 0.15 * max(boxes[:, 1].max() - boxes[:, 0].min(), boxes[:, 3].max() - boxes[:, 2].min()) + 6
    y0, y1 = int(max(0, boxes[:, 0].min() - margin)), int(min(_FULL[1], boxes[:, 1].max() + margin))
    x0, x1 = int(max(0, boxes[:, 2].min() - margin)), int(min(_FULL[0], boxes[:, 3].max() + margin))
    windows = [(int(max(b[0] - y0, 0)), int(min(b[1] - y0, y1 - y0)), int(max(b[2] - x0, 0)),
                int(min(b[3] - x0, x1 - x0))) for b in boxes]
    us, vs = np.meshgrid(np.arange(x0, x1), np.arange(y0, y1))
    # Rays with camera z = 1, so a hit's t is its depth; the object sits where (cx_img, cy_img) looks.
    rays_cam = np.stack([(us - cx_img) / cam.fx, (vs - cy_img) / cam.fy, np.ones_like(us, float)], -1)
    dirs_grid = rays_cam @ world_to_cam
    hit = cast(list(model.parts), eye, dirs_grid, windows)
    h, w = y1 - y0, x1 - x0
    rays_cam, dirs = rays_cam.reshape(-1, 3), dirs_grid.reshape(-1, 3)
    obj = np.isfinite(hit.t)
    noise = rng.random((4, h * w), dtype=np.float32)  # uniform draws for the sensor model

    # Turntable disc (y = 0) and the wall behind it.
    with np.errstate(divide="ignore", invalid="ignore"):
        t_table = -eye[1] / dirs[:, 1]
    t_table = np.where(t_table > 0, t_table, 0.0)
    radius = np.hypot(eye[0] + dirs[:, 0] * t_table, eye[2] + dirs[:, 2] * t_table)
    on_table = (t_table > 0) & (radius < _TURNTABLE_RADIUS) & ~obj
    depth = np.where(obj, hit.t, np.where(on_table, t_table, distance + _WALL_DISTANCE))

    light = np.array([-0.4, -0.7, -0.6]) + rng.normal(0, 0.08, 3)
    light /= np.linalg.norm(light)
    colour = np.empty((h * w, 3))
    spec = np.zeros(h * w)
    facing = np.ones(h * w)  # |cos| between the surface and the ray: grazing surfaces lose depth
    if obj.any():
        normal_cam = hit.normal[obj] @ world_to_cam.T
        view_dir = rays_cam[obj] / np.linalg.norm(rays_cam[obj], axis=1, keepdims=True)
        facing[obj] = np.abs((normal_cam * view_dir).sum(1))
        albedo = np.empty((int(obj.sum()), 3))
        part_material = np.array([p.material for p in model.parts])[hit.part[obj]]
        u, v = hit.u[obj], hit.v[obj]
        for index, material in enumerate(model.materials):
            sel = part_material == index
            if sel.any():
                albedo[sel] = _albedo(material, u[sel], v[sel])
        shine = np.array([m.shine for m in model.materials])[part_material]
        colour[obj], spec[obj] = _shade(albedo, normal_cam, view_dir, light, shine, 0.35)
    ring = np.mod(radius * 60, 1.0) < 0.08
    colour[on_table] = np.where(ring[on_table, None], 0.42, 0.55) * np.array([1.0, 0.98, 0.95])
    wall = ~obj & ~on_table
    colour[wall] = np.array([0.62, 0.58, 0.52]) * (0.85 + 0.3 * (vs.reshape(-1)[wall] - y0) / max(h, 1))[:, None]

    # Exposure and white balance drift (the sensor's auto-exposure; each session's lighting).
    exposure = rng.uniform(0.8, 1.2) * 255 * (white if white is not None else 1.0)
    rgb = colour.reshape(h, w, 3) * exposure + rng.standard_normal((h, w, 3), dtype=np.float32) * 3.0
    rgb = cv2.GaussianBlur(np.clip(rgb, 0, 255).astype(np.uint8), (5, 5), rng.uniform(0.5, 1.4))
    depth_mm = _sensor_depth(depth.reshape(h, w), obj.reshape(h, w), spec.reshape(h, w),
                             facing.reshape(h, w), noise.reshape(4, h, w), rng)
    mask = _sensor_mask(obj.reshape(h, w), rng)

    # Crop around the object like Washington's crops: its bounding box plus a margin.
    rows, cols = np.nonzero(obj.reshape(h, w))
    if len(rows) == 0:  # pragma: no cover - the camera always looks at the object
        rows, cols = np.array([h // 2]), np.array([w // 2])
    margin = int(max(6, 0.12 * max(rows.max() - rows.min(), cols.max() - cols.min())))
    r0, r1 = max(0, rows.min() - margin), min(h, rows.max() + margin + 1)
    c0, c1 = max(0, cols.min() - margin), min(w, cols.max() + margin + 1)
    return (rgb[r0:r1, c0:c1], depth_mm[r0:r1, c0:c1], mask[r0:r1, c0:c1], (x0 + c0, y0 + r0))


def _sensor_depth(depth_m, obj, spec, facing, uniform, rng):
    """Kinect-like depth: axial noise growing with z^2, disparity quantisation, holes."""
    sigma = 0.0012 + 0.0019 * (depth_m - 0.4) ** 2
    z = depth_m + rng.standard_normal(depth_m.shape, dtype=np.float32) * sigma
    disparity_units = 342.0  # f * baseline * 8 (1/8-pixel disparity steps), metres
    z = disparity_units / np.maximum(np.round(disparity_units / np.maximum(z, 0.3)), 1)
    holes = uniform[0] < 0.004  # dropouts
    holes |= (facing < 0.22) & (uniform[1] < 0.7)  # grazing surfaces return nothing
    # Silhouette edges (depth jumps) lose a pixel or two; glossy highlights saturate.
    jump = cv2.dilate(depth_m.astype(np.float32), np.ones((3, 3), np.uint8)) - depth_m > 0.03
    holes |= jump & (uniform[2] < 0.6)
    holes |= obj & (spec > 0.6) & (uniform[3] < 0.8)
    return np.where(holes, 0, np.round(z * 1000)).astype(np.uint16)


def _sensor_mask(obj, rng):
    """The dataset's masks come from depth segmentation: a pixel off here and there."""
    mask = obj.astype(np.uint8)
    kernel = np.ones((3, 3), np.uint8)
    roll = rng.random()
    if roll < 0.25:
        mask = cv2.erode(mask, kernel)
    elif roll < 0.5:
        mask = cv2.dilate(mask, kernel)
    return mask > 0


# --- the world ---------------------------------------------------------------------------------

def _instance_rng(seed: int, category: str, n: int) -> np.random.Generator:
    return np.random.default_rng([seed, zlib.crc32(category.encode()), n])


def _encode_png(image: np.ndarray) -> bytes:
    ok, data = cv2.imencode(".png", image, [cv2.IMWRITE_PNG_COMPRESSION, 1])
    if not ok:  # pragma: no cover
        raise RuntimeError("PNG encoding failed")
    return data.tobytes()


def instance_views(seed: int, category: str, spec: CategorySpec, n: int, frames: int = FRAMES,
                   elevations: tuple[float, ...] = ELEVATIONS
                   ) -> Iterator[tuple[int, int, RGBDView, tuple[int, int]]]:
    """``(video, frame, view, (left, top))`` of one instance, in filming order, as the world's files hold them.

    ``(left, top)`` is the crop's place in the 640x480 frame (the ``_loc.txt`` file).

    The chat renders objects with this on demand, so it never waits for the whole world.
    """
    rng = _instance_rng(seed, category, n)
    name = instance_name(category, n)
    model = sample_instance(name, spec, rng)
    start = rng.uniform(0, 360)
    white = 1 + rng.uniform(-0.12, 0.12, 3)  # this instance's session lighting colour
    for video, elevation in enumerate(elevations, start=1):
        distance = rng.uniform(0.78, 0.92)
        for frame in range(1, frames + 1):
            azimuth = start + (frame - 1) * 360.0 / frames + rng.normal(0, 1.5)
            rgb, depth, mask, (left, top) = render_view(model, elevation + rng.normal(0, 1.0), azimuth, rng,
                                                        distance + rng.normal(0, 0.005), white)
            left, top = int(left), int(top)  # as read back from the _loc.txt file: plain ints
            yield video, frame, RGBDView(rgb, depth, mask, KINECT.for_crop(left, top),
                                         name=f"{view_stem(name, video, frame)}_{SUFFIXES['rgb']}"), (left, top)


def _write_instance(args: tuple[Path, int, str, CategorySpec, int, int, tuple[float, ...]]) -> int:
    root, seed, category, spec, n, frames, elevations = args
    name = instance_name(category, n)
    folder = root / category / name
    folder.mkdir(parents=True, exist_ok=True)
    count = 0
    for video, frame, view, (left, top) in instance_views(seed, category, spec, n, frames, elevations):
        stem = folder / view_stem(name, video, frame)
        Path(f"{stem}_{SUFFIXES['rgb']}").write_bytes(_encode_png(cv2.cvtColor(view.rgb, cv2.COLOR_RGB2BGR)))
        Path(f"{stem}_{SUFFIXES['depth']}").write_bytes(_encode_png(view.depth))
        Path(f"{stem}_{SUFFIXES['mask']}").write_bytes(_encode_png(view.mask.astype(np.uint8) * 255))
        Path(f"{stem}_{SUFFIXES['loc']}").write_text(f"{left},{top}\n")
        count += 1
    return count


def _plan(spec: WorldSpec) -> tuple[list[tuple[str, CategorySpec, int]], dict]:
    catalogue, digest = load_catalogue(spec.catalogue)
    names = list(spec.categories) if spec.categories is not None else sorted(catalogue.categories)
    unknown = [c for c in names if c not in catalogue.categories]
    if unknown:
        raise ValueError(f"{spec.catalogue}: no category {', '.join(unknown)} in the catalogue")
    count = spec.instances if spec.instances is not None else catalogue.instances
    jobs = [(c, catalogue.categories[c], n) for c in names for n in range(1, count + 1)]
    identity = {"generator": GENERATOR_VERSION, "seed": spec.seed, "catalogue": digest,
                "categories": names, "instances": count, "frames": spec.frames,
                "elevations": list(spec.elevations)}
    return jobs, identity


class WorldTargetError(ValueError):
    """A folder the world may not be written into (it holds something else)."""


def check_world_target(out: str | Path, spec: WorldSpec = WorldSpec(), replace: bool = False) -> Path:
    """``out`` as an absolute path, if a world may be written there; else :class:`WorldTargetError`.

    Allowed: a folder that does not exist, an empty folder, or (with ``replace``) a folder
    holding only a world this generator wrote (its ``world.json`` marker and ``rgbd-dataset``).
    Nothing else is ever deleted.
    """
    given = Path(out)
    out = given.expanduser().resolve()
    if not out.name or out == Path.home() or out == Path.cwd():
        raise WorldTargetError(f"{given}: refusing to write a world over {'the current folder' if out == Path.cwd() else out}; "
                               "name a new or empty folder")
    if out.is_symlink() or (out.exists() and not out.is_dir()):
        raise WorldTargetError(f"{given}: exists and is not a folder; name a new or empty folder")
    if not out.exists():
        return out
    entries = sorted(p.name for p in out.iterdir())
    if not entries:
        return out
    try:
        manifest = read_versioned_json(out / MANIFEST, MANIFEST_FORMAT, {1})
    except FormatError:
        manifest = None
    foreign = [e for e in entries if e not in (MANIFEST, DATASET_FOLDER)]
    if manifest is None or foreign:
        shown = ", ".join(foreign[:3] or entries[:3]) + (" ..." if len(foreign or entries) > 3 else "")
        raise WorldTargetError(f"{given}: the folder holds files this generator did not write ({shown}); "
                               "name a new or empty folder (nothing was changed)")
    if not replace:
        what = f"seed {manifest.get('seed')}, {len(manifest.get('categories') or [])} categories"
        raise WorldTargetError(f"{given}: holds another generated world ({what}); --force replaces it")
    return out


def _remove_world_leftovers(out: Path) -> list[Path]:
    """Temporary and stale folders of killed generations of ``out`` (call with its lock held:
    every live writer of ``out`` holds that lock, so whatever it finds is a leftover)."""
    gone = []
    for entry in out.parent.glob(f".{glob_escape(out.name)}.*"):
        if entry.name == f".{out.name}.lock" or not entry.is_dir() or entry.is_symlink():
            continue
        shutil.rmtree(entry, ignore_errors=True)
        gone.append(entry)
    return gone


def glob_escape(name: str) -> str:
    import glob

    return glob.escape(name)


def generate_world(out: str | Path, spec: WorldSpec = WorldSpec(), workers: int | None = None,
                   show_progress: bool | None = None, *, replace: bool = False, reuse: bool = False,
                   wait: bool = True) -> Path:
    """Write the world under ``out`` (``out/rgbd-dataset/...`` and ``out/world.json``).

    ``out`` must be new, empty, or (with ``replace``) hold only a world written here
    (:func:`check_world_target`, checked before any work). ``reuse`` returns an
    up-to-date world as it is. One generator per folder at a time (a lock beside it;
    ``wait=False`` refuses at once, naming the holder). Files go to a temporary sibling
    folder that replaces ``out`` only when complete, so an interrupted run never leaves a
    half world that looks finished; the next run removes what a killed one left.
    """
    from robotio.lock import StoreLock

    out = check_world_target(out, spec, replace=True)  # the path; the real check is under the lock
    started = time.perf_counter()
    jobs, identity = _plan(spec)
    out.parent.mkdir(parents=True, exist_ok=True)
    with StoreLock(out.parent / f".{out.name}.lock", f"the world {out}", wait=wait):
        _remove_world_leftovers(out)
        if reuse and world_matches(out, spec):  # another process finished the same world first
            return out
        check_world_target(out, spec, replace=replace)
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.{os.getpid()}.", dir=out.parent))
        tmp.chmod(file_mode(folder=True))  # mkdtemp makes it private; the world is shared data
        try:
            root = tmp / DATASET_FOLDER
            tasks = [(root, spec.seed, c, s, n, spec.frames, spec.elevations) for c, s, n in jobs]
            workers = workers or min(len(tasks), os.cpu_count() or 1)
            views = 0
            bar = progress(range(len(tasks)), total=len(tasks), desc="generating world", unit="object",
                           enabled=show_progress)
            if workers <= 1:
                for task, _ in zip(tasks, bar, strict=False):
                    views += _write_instance(task)
            else:
                with ProcessPoolExecutor(workers) as pool:
                    for done, _ in zip(pool.map(_write_instance, tasks), bar, strict=False):
                        views += done
            write_versioned_json(tmp / MANIFEST, MANIFEST_FORMAT, 1, {
                **identity, "views": views, "seconds": round(time.perf_counter() - started, 1),
                "workers": workers})
            if out.exists():
                stale = out.with_name(f".{out.name}.stale-{os.getpid()}")
                os.replace(out, stale)
                shutil.rmtree(stale, ignore_errors=True)
            os.replace(tmp, out)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
    return out


def world_matches(out: str | Path, spec: WorldSpec = WorldSpec()) -> bool:
    """True when ``out`` holds a complete world generated from exactly ``spec``."""
    try:
        manifest = read_versioned_json(Path(out) / MANIFEST, MANIFEST_FORMAT, {1})
    except (FormatError, OSError):
        return False
    _, identity = _plan(spec)
    return all(manifest.get(k) == v for k, v in identity.items())


def world_folder_name(spec: WorldSpec) -> str:
    """``world-seed<seed>`` for the whole catalogue, with a digest suffix for a subset."""
    if spec.categories is None and spec.instances is None and spec.frames == FRAMES \
            and tuple(spec.elevations) == ELEVATIONS and Path(spec.catalogue) == CATALOGUE_PATH:
        return f"world-seed{spec.seed}"
    _, identity = _plan(spec)
    digest = zlib.crc32(repr(sorted(identity.items())).encode())
    return f"world-seed{spec.seed}-{digest:08x}"


def ensure_world(data_dir: str | Path, spec: WorldSpec = WorldSpec(), workers: int | None = None,
                 show_progress: bool | None = None) -> Path:
    """The world's dataset root (``.../rgbd-dataset``), generating it on first use.

    Several experiments may start at once: one generates, the others wait for it. A
    stale world of an older generator in the data folder is this tool's own, so it is
    replaced; a folder of anything else is refused.
    """
    out = Path(data_dir) / world_folder_name(spec)
    if not world_matches(out, spec):
        generate_world(out, spec, workers, show_progress, replace=True, reuse=True, wait=True)
    return out / DATASET_FOLDER


class OnDemandWorld:
    """The embedded world's instances, each rendered only when the robot meets it (no files).

    ``views(name)`` gives ``per_object`` views spread evenly over the instance's filming
    (every elevation, around the turntable): the same pixels as the world's files.
    """

    def __init__(self, spec: WorldSpec = WorldSpec(), per_object: int = 30):
        if per_object < 1:
            raise ValueError(f"per_object must be at least 1, got {per_object}")
        jobs, _ = _plan(spec)
        self.spec = spec
        self.per_object = per_object
        self._jobs = {instance_name(c, n): (c, s, n) for c, s, n in jobs}

    @property
    def instances(self) -> tuple[str, ...]:
        return tuple(self._jobs)

    def category_of(self, name: str) -> str:
        return self._job(name)[0]

    def _job(self, name: str) -> tuple[str, CategorySpec, int]:
        try:
            return self._jobs[name]
        except KeyError:
            raise KeyError(f"no instance {name!r} in the embedded world (e.g. {next(iter(self._jobs))})") from None

    def identity(self, name: str) -> str:
        """A name for the views of ``name`` that a saved session can record and ask for again."""
        self._job(name)
        return f"synthetic-world:{GENERATOR_VERSION}:{self.spec.seed}:{name}:{self.per_object}"

    def views(self, name: str) -> list[RGBDView]:
        category, spec, n = self._job(name)
        total = self.spec.frames * len(self.spec.elevations)
        keep = set(np.linspace(0, total - 1, min(self.per_object, total)).round().astype(int).tolist())
        return [view for i, (_, _, view, _) in
                enumerate(instance_views(self.spec.seed, category, spec, n, self.spec.frames, self.spec.elevations))
                if i in keep]
