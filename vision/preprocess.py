"""RGB-D views to CNN input images (paper section 3.1).

Both channels end as square uint8 RGB images of the CNN's input side:

* RGB: the object mask (where given) blanks the background to neutral grey,
  the crop is padded to a square (keeping the aspect ratio) and resized;
* depth (16-bit millimetres, 0 = no reading): holes are filled, the surface is
  back-projected through the camera intrinsics, its normals are taken from the
  cross product of the image-space tangents and colourised (x, y, -z mapped to
  R, G, B), then masked, padded and resized like the RGB image.

Neutral grey (127) is what the CNN's input normalisation maps to zero, so the
blanked background adds as little as possible to the features.

>>> import numpy as np
>>> view = RGBDView(np.full((40, 30, 3), 200, np.uint8), np.full((40, 30), 800, np.uint16))
>>> rgb, normals = prepare_view(view, 64)
>>> rgb.shape, normals.shape, normals.dtype
((64, 64, 3), (64, 64, 3), dtype('uint8'))
>>> [int(c) for c in normals[32, 32]]  # a flat wall facing the camera
[127, 127, 255]
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import cv2
import numpy as np

__all__ = [
    "KINECT",
    "NEUTRAL",
    "ImageError",
    "Intrinsics",
    "RGBDView",
    "colourise_normals",
    "depth_to_normals",
    "fill_holes",
    "prepare_depth",
    "prepare_rgb",
    "prepare_view",
    "read_depth",
    "read_loc",
    "read_mask",
    "read_rgb",
    "read_view",
    "require_depth_pixels",
    "shows_nothing",
    "to_square",
]

#: Grey level the CNN normalisation (x - 127) / 128 maps to zero: the "nothing here" colour.
NEUTRAL = 127


class ImageError(ValueError):
    """An image or depth map that cannot be used; the message names the file or view."""


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole camera: focal lengths and principal point, in pixels of the image at hand."""

    fx: float
    fy: float
    cx: float
    cy: float

    def for_crop(self, left: float, top: float) -> Intrinsics:
        """The intrinsics of a crop whose top-left pixel is (left, top) of this image."""
        return replace(self, cx=self.cx - left, cy=self.cy - top)

    def centred(self, width: int, height: int) -> Intrinsics:
        """Same focal length, principal point at the centre of a ``width`` x ``height`` image."""
        return replace(self, cx=(width - 1) / 2.0, cy=(height - 1) / 2.0)


#: The Kinect-style sensor of the Washington RGB-D dataset (640x480, registered RGB and depth).
KINECT = Intrinsics(570.3, 570.3, 319.5, 239.5)


@dataclass(frozen=True, eq=False)
class RGBDView:
    """One view of an object: RGB (H, W, 3) uint8 in RGB order, depth (H, W) uint16 mm or None,
    mask (H, W) bool or None, and the intrinsics of this pixel grid (None: a centred Kinect)."""

    rgb: np.ndarray
    depth: np.ndarray | None = None
    mask: np.ndarray | None = None
    intrinsics: Intrinsics | None = None
    name: str = "view"

    def __post_init__(self) -> None:
        rgb = self.rgb
        if not isinstance(rgb, np.ndarray) or rgb.dtype != np.uint8 or rgb.ndim != 3 or rgb.shape[2] != 3:
            raise ImageError(f"{self.name}: RGB must be an (H, W, 3) uint8 array, got "
                             f"{_describe(rgb)}")
        if min(rgb.shape[:2]) < 2:
            raise ImageError(f"{self.name}: RGB image is too small ({rgb.shape[1]}x{rgb.shape[0]})")
        if self.depth is not None:
            d = self.depth
            if not isinstance(d, np.ndarray) or d.ndim != 2 or d.dtype not in (np.uint16, np.float32, np.float64):
                raise ImageError(f"{self.name}: depth must be an (H, W) uint16 array of millimetres "
                                 f"(or float mm), got {_describe(d)}")
            if d.shape != rgb.shape[:2]:
                raise ImageError(f"{self.name}: depth is {d.shape[1]}x{d.shape[0]} but RGB is "
                                 f"{rgb.shape[1]}x{rgb.shape[0]}")
        if self.mask is not None:
            if not isinstance(self.mask, np.ndarray) or self.mask.shape != rgb.shape[:2]:
                raise ImageError(f"{self.name}: mask must be an (H, W) array matching the RGB image, "
                                 f"got {_describe(self.mask)}")
            object.__setattr__(self, "mask", self.mask.astype(bool, copy=False))

    @property
    def camera(self) -> Intrinsics:
        h, w = self.rgb.shape[:2]
        return self.intrinsics or KINECT.centred(w, h)


def _describe(a: object) -> str:
    if isinstance(a, np.ndarray):
        return f"{a.dtype} array of shape {a.shape}"
    return type(a).__name__


# --- reading files -----------------------------------------------------------------------------

def _imread(path: str | Path, flags: int, what: str) -> np.ndarray:
    p = Path(path)
    if not p.is_file():
        raise ImageError(f"{p}: {what} file not found")
    data = np.fromfile(p, dtype=np.uint8)
    image = cv2.imdecode(data, flags) if data.size else None
    if image is None:
        raise ImageError(f"{p}: not a readable image (corrupt or truncated {what} file)")
    return image


def read_rgb(path: str | Path) -> np.ndarray:
    """An 8-bit colour image as (H, W, 3) uint8 in RGB order (grey images are replicated)."""
    image = _imread(path, cv2.IMREAD_UNCHANGED, "RGB")
    if image.dtype != np.uint8:
        raise ImageError(f"{path}: RGB image must be 8-bit, got {image.dtype}")
    if image.ndim == 2:
        return cv2.cvtColor(image, cv2.COLOR_GRAY2RGB)
    if image.shape[2] == 4:
        return cv2.cvtColor(image, cv2.COLOR_BGRA2RGB)
    return cv2.cvtColor(image, cv2.COLOR_BGR2RGB)


def read_depth(path: str | Path) -> np.ndarray:
    """A 16-bit single-channel depth PNG in millimetres (0 = no reading), as uint16."""
    depth = _imread(path, cv2.IMREAD_UNCHANGED, "depth")
    if depth.dtype != np.uint16 or depth.ndim != 2:
        raise ImageError(f"{path}: depth must be a 16-bit single-channel image of millimetres, got "
                         f"{depth.dtype} with {1 if depth.ndim == 2 else depth.shape[2]} channel(s)")
    return depth


def read_mask(path: str | Path) -> np.ndarray:
    """A binary object mask (any non-zero pixel is object), as bool."""
    mask = _imread(path, cv2.IMREAD_GRAYSCALE, "mask")
    return mask > 0


def read_loc(path: str | Path) -> tuple[int, int]:
    """The Washington ``_loc.txt``: ``left,top`` of the crop in the full 640x480 frame."""
    p = Path(path)
    try:
        text = p.read_text(encoding="ascii").strip()
        left, top = (int(float(v)) for v in text.replace(" ", "").split(",")[:2])
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise ImageError(f"{p}:1: expected 'left,top' pixel coordinates ({exc})") from None
    return left, top


def read_view(rgb: str | Path, depth: str | Path | None = None, mask: str | Path | None = None,
              loc: str | Path | None = None, camera: Intrinsics = KINECT) -> RGBDView:
    """Read one view from its files; ``loc`` (a Washington crop location) fixes the intrinsics."""
    image = read_rgb(rgb)
    h, w = image.shape[:2]
    intrinsics = camera.for_crop(*read_loc(loc)) if loc is not None else camera.centred(w, h)
    try:
        return RGBDView(image, read_depth(depth) if depth is not None else None,
                        read_mask(mask) if mask is not None else None, intrinsics, name=str(rgb))
    except ImageError as exc:
        raise ImageError(f"{exc} (depth {depth}, mask {mask})") from None


# --- depth to colourised surface normals -------------------------------------------------------

def require_depth_pixels(depth: np.ndarray, name: str = "depth") -> None:
    """ImageError unless the depth map has at least one valid reading (finite, above 0)."""
    z = np.asarray(depth)
    if not (np.isfinite(z) & (z > 0)).any():
        raise ImageError(f"{name}: depth map has no valid pixel (all zero or NaN)")


def fill_holes(depth: np.ndarray, name: str = "depth") -> np.ndarray:
    """Depth in mm as float32 with its holes (0, NaN, inf) filled from the surroundings.

    Holes are filled by OpenCV's Navier-Stokes inpainting on a quarter-size image
    (cheap, and holes carry no detail worth the full resolution), then upsampled.
    """
    z = np.asarray(depth, dtype=np.float32)
    holes = ~np.isfinite(z) | (z <= 0)
    if holes.all():
        require_depth_pixels(z, name)
    if not holes.any():
        return z
    z = np.where(holes, 0.0, z).astype(np.float32)
    h, w = z.shape
    small_w, small_h = max(1, w // 4), max(1, h // 4)
    # Mean of the valid pixels per quarter-size cell: holes do not drag the average to 0.
    valid = (~holes).astype(np.float32)
    zs = cv2.resize(z, (small_w, small_h), interpolation=cv2.INTER_AREA)
    vs = cv2.resize(valid, (small_w, small_h), interpolation=cv2.INTER_AREA)
    small_holes = vs < 1e-3
    zs = np.divide(zs, vs, out=np.zeros_like(zs), where=~small_holes)
    if small_holes.any():
        zs = cv2.inpaint(zs, small_holes.astype(np.uint8), 3, cv2.INPAINT_NS)
    filled = cv2.resize(zs, (w, h), interpolation=cv2.INTER_LINEAR)
    return np.where(holes, filled, z)


def depth_to_normals(depth: np.ndarray, camera: Intrinsics, blur: int = 5, name: str = "depth") -> np.ndarray:
    """Unit surface normals (H, W, 3) float32 in camera axes (x right, y down, z forward),
    oriented towards the camera; holes are filled first."""
    z = fill_holes(depth, name)
    if blur:
        z = cv2.GaussianBlur(z, (blur, blur), 0)
    h, w = z.shape
    u = (np.arange(w, dtype=np.float32) - camera.cx) / camera.fx
    v = (np.arange(h, dtype=np.float32) - camera.cy) / camera.fy
    points = cv2.merge([z * u[None, :], z * v[:, None], z])
    du = cv2.Sobel(points, cv2.CV_32F, 1, 0, ksize=3)
    dv = cv2.Sobel(points, cv2.CV_32F, 0, 1, ksize=3)
    # du x dv and its length written out: the same arithmetic as np.cross and np.linalg.norm
    # (bit-identical), without their generic-axis overhead, which dominated on ~100 px crops.
    (ux, uy, uz), (vx, vy, vz) = cv2.split(du), cv2.split(dv)  # contiguous planes
    nx, ny, nz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
    length = np.sqrt(nx * nx + ny * ny + nz * nz)
    length += np.float32(1e-12)
    for plane in (nx, ny, nz):
        plane /= length
    # du x dv points away from the camera for a surface seen from the front: flip those.
    away = nz > 0
    for plane in (nx, ny, nz):
        np.negative(plane, out=plane, where=away)
    return cv2.merge([nx, ny, nz])


def colourise_normals(normals: np.ndarray) -> np.ndarray:
    """Normals to uint8 RGB: (x, y, -z) from [-1, 1] to [0, 255]; facing the camera is (127, 127, 255)."""
    rgb = normals * np.array([1.0, 1.0, -1.0], np.float32)
    rgb += 1.0
    rgb *= 127.5
    return np.clip(rgb, 0, 255, out=rgb).astype(np.uint8)


# --- CNN input ---------------------------------------------------------------------------------

def to_square(image: np.ndarray, size: int, fill: int = NEUTRAL) -> np.ndarray:
    """Pad to a square with ``fill`` (aspect kept, object centred), then resize to ``size``."""
    h, w = image.shape[:2]
    side = max(h, w)
    if h != w:
        top, left = (side - h) // 2, (side - w) // 2
        image = cv2.copyMakeBorder(image, top, side - h - top, left, side - w - left,
                                   cv2.BORDER_CONSTANT, value=(fill, fill, fill))
    if side == size:
        return np.ascontiguousarray(image)
    interpolation = cv2.INTER_AREA if side > size else cv2.INTER_LINEAR
    return cv2.resize(image, (size, size), interpolation=interpolation)


def _blank_background(image: np.ndarray, mask: np.ndarray | None) -> np.ndarray:
    if mask is None or not mask.any():  # an empty mask is a broken mask: keep the whole crop
        return image
    # OpenCV's masked copy: the same pixels as np.where(mask, image, NEUTRAL), 5-10x faster here
    out = np.full(image.shape, NEUTRAL, np.uint8)
    cv2.copyTo(np.ascontiguousarray(image), np.ascontiguousarray(mask).view(np.uint8), out)
    return out


def prepare_rgb(view: RGBDView, size: int) -> np.ndarray:
    """The RGB channel's CNN input: (size, size, 3) uint8."""
    return to_square(_blank_background(view.rgb, view.mask), size)


def prepare_depth(view: RGBDView, size: int, blur: int = 7) -> np.ndarray:
    """The depth channel's CNN input: colourised normals, (size, size, 3) uint8.

    ``blur`` (odd, 0 = none) smooths the depth first: at 1 mm quantisation a 7x7
    Gaussian brings the normals of a 10 cm sphere to about 0.8 degrees mean error.
    """
    if view.depth is None:
        raise ImageError(f"{view.name}: this view has no depth image")
    normals = colourise_normals(depth_to_normals(view.depth, view.camera, blur=blur, name=view.name))
    return to_square(_blank_background(normals, view.mask), size)


#: Side, in pixels, at which a view's content is judged (area-averaged: cheap, and averaging keeps
#: pixel noise uncorrelated while a real scene's neighbouring pixels stay alike).
CONTENT_SIDE = 128


def _content(image: np.ndarray, valid: np.ndarray | None = None) -> tuple[float, float]:
    """(contrast, structure) of one channel: the standard deviation of its values, and the
    correlation of neighbouring values (lag 1, rows and columns), over ``valid`` pixels.

    A real view has both: on the embedded world's RGB the structure is at least 0.82 and on
    its depth 0.93; a uniform frame has no contrast, random noise no structure (about 0.1).
    """
    a = image.astype(np.float32)
    if a.ndim == 3:
        a = a.mean(axis=2)
    ok = np.ones(a.shape, bool) if valid is None else valid
    h, w = a.shape
    scale = CONTENT_SIDE / max(h, w)
    if scale < 1:
        size = (max(2, round(w * scale)), max(2, round(h * scale)))
        weight = cv2.resize(ok.astype(np.float32), size, interpolation=cv2.INTER_AREA)
        a = cv2.resize(np.where(ok, a, 0).astype(np.float32), size, interpolation=cv2.INTER_AREA)
        ok = weight > 0.5
        a = np.divide(a, weight, out=np.zeros_like(a), where=ok)
    if ok.sum() < 4:
        return 0.0, 0.0
    x = np.where(ok, a - a[ok].mean(), 0.0)
    pairs = ((x[:, 1:], x[:, :-1], ok[:, 1:] & ok[:, :-1]), (x[1:], x[:-1], ok[1:] & ok[:-1]))
    num = sum(float((u * v)[m].sum()) for u, v, m in pairs)
    den = sum(0.5 * float((u * u)[m].sum() + (v * v)[m].sum()) for u, v, m in pairs)
    return float(a[ok].std()), (num / den if den > 0 else 0.0)


def shows_nothing(view: RGBDView, min_contrast: float = 1.0, min_structure: float = 0.5) -> bool:
    """True when no channel of ``view`` shows anything: each is flat (contrast below
    ``min_contrast``, in grey levels or millimetres), structureless (neighbouring pixels no
    more alike than ``min_structure``: random noise) or absent (no depth, or none valid).

    Such a view (a blank, grey or black frame, a frame of noise) gives the CNN nothing to
    describe; its features are set to zero, which the memory treats as seeing nothing.
    """
    box = (slice(None), slice(None)) if view.mask is None else _box(view.mask)
    rgb = view.rgb[box]
    if rgb.size == 0:
        return True

    def shows(image: np.ndarray, valid: np.ndarray | None = None) -> bool:
        contrast, structure = _content(image, valid)
        return contrast >= min_contrast and structure >= min_structure

    if shows(rgb):
        return False
    if view.depth is None:
        return True
    depth = view.depth[box]
    return not shows(depth, np.isfinite(depth) & (depth > 0))


def _box(mask: np.ndarray) -> tuple[slice, slice]:
    """The bounding box of a mask's pixels (empty slices for an empty mask)."""
    rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
    if rows.size == 0:
        return slice(0, 0), slice(0, 0)
    return slice(rows[0], rows[-1] + 1), slice(cols[0], cols[-1] + 1)


def prepare_view(view: RGBDView, size: int, blur: int = 7) -> tuple[np.ndarray, np.ndarray | None]:
    """Both channels' CNN inputs; the depth one is None for an RGB-only view."""
    return prepare_rgb(view, size), (prepare_depth(view, size, blur) if view.depth is not None else None)
