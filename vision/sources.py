"""Live view sources for the chat and the server: an image file, a folder, an OpenCV camera.

Each source yields :class:`~vision.preprocess.RGBDView` objects, the same type the
datasets read, so classifying a live object is the same call as classifying a
dataset object. Depth is optional everywhere: an RGB-only view is described by
its RGB features alone.

A folder holds either Washington-style crops (``X_crop.png`` with ``X_depthcrop.png``
and ``X_maskcrop.png``) or plain images, each with an optional ``<stem>_depth.png``
and ``<stem>_mask.png`` beside it.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np

from vision.preprocess import KINECT, ImageError, Intrinsics, RGBDView, read_view

__all__ = ["CameraSource", "FolderSource", "ImageSource", "open_source"]

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff")
_COMPANIONS = ("_depth", "_mask", "_depthcrop", "_maskcrop", "_loc")


class ImageSource:
    """One view from an image file, with optional depth (16-bit mm PNG) and mask files."""

    def __init__(self, rgb: str | Path, depth: str | Path | None = None, mask: str | Path | None = None,
                 camera: Intrinsics = KINECT):
        self.rgb, self.depth, self.mask, self.camera = Path(rgb), depth, mask, camera

    def views(self, limit: int | None = None) -> list[RGBDView]:
        return [read_view(self.rgb, self.depth, self.mask, camera=self.camera)][:limit]


def _companion(image: Path, *suffixes: str) -> Path | None:
    for suffix in suffixes:
        candidate = image.with_name(image.stem + suffix + ".png")
        if candidate.is_file():
            return candidate
    return None


class FolderSource:
    """Every view in a folder, in name order."""

    def __init__(self, folder: str | Path, camera: Intrinsics = KINECT):
        self.folder = Path(folder)
        self.camera = camera
        if not self.folder.is_dir():
            raise ImageError(f"{self.folder}: no such folder")

    def files(self) -> list[tuple[Path, Path | None, Path | None, Path | None]]:
        """(rgb, depth, mask, loc) per view."""
        out = []
        for path in sorted(self.folder.iterdir()):
            if path.suffix.lower() not in IMAGE_SUFFIXES or not path.is_file():
                continue
            stem = path.stem
            if stem.endswith("_crop"):  # Washington naming
                base = path.with_name(stem[: -len("_crop")])
                depth, mask = (Path(f"{base}_{s}.png") for s in ("depthcrop", "maskcrop"))
                loc = Path(f"{base}_loc.txt")
                out.append((path, depth if depth.is_file() else None, mask if mask.is_file() else None,
                            loc if loc.is_file() else None))
            elif not stem.endswith(_COMPANIONS):
                out.append((path, _companion(path, "_depth"), _companion(path, "_mask"), None))
        if not out:
            raise ImageError(f"{self.folder}: no images ({', '.join(IMAGE_SUFFIXES)})")
        return out

    def views(self, limit: int | None = None) -> list[RGBDView]:
        return [read_view(rgb, depth, mask, loc, self.camera) for rgb, depth, mask, loc in self.files()[:limit]]


class CameraSource:
    """Frames from an OpenCV capture device (an index, a video file or a URL).

    With ``depth=True`` the device is opened through OpenNI2 (Kinect/Xtion-class
    sensors, like the paper's Asus Xtion) and each frame carries registered depth.
    """

    def __init__(self, device: int | str = 0, depth: bool = False, camera: Intrinsics = KINECT,
                 skip: int = 0):
        import cv2

        self.device, self.use_depth, self.camera, self.skip = device, depth, camera, skip
        if depth:
            api = getattr(cv2, "CAP_OPENNI2", None)
            if api is None:
                raise ImageError("this OpenCV build has no OpenNI2 support for depth cameras")
            self._capture = cv2.VideoCapture(device if isinstance(device, int) else str(device), api)
        else:
            self._capture = cv2.VideoCapture(device)
        if not self._capture.isOpened():
            raise ImageError(f"camera {device!r}: cannot open the capture device")

    def _grab(self) -> RGBDView | None:
        import cv2

        for _ in range(self.skip + 1):
            if not self._capture.grab():
                return None
        if self.use_depth:
            ok_d, depth = self._capture.retrieve(None, cv2.CAP_OPENNI_DEPTH_MAP)
            ok_c, bgr = self._capture.retrieve(None, cv2.CAP_OPENNI_BGR_IMAGE)
            if not (ok_d and ok_c):
                return None
            depth = np.asarray(depth, np.uint16)
        else:
            ok, bgr = self._capture.retrieve()
            if not ok:
                return None
            depth = None
        if bgr.ndim == 2:
            bgr = cv2.cvtColor(bgr, cv2.COLOR_GRAY2BGR)
        rgb = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
        h, w = rgb.shape[:2]
        return RGBDView(rgb, depth, None, self.camera.centred(w, h) if (w, h) != (640, 480) else self.camera,
                        name=f"camera {self.device!r}")

    def __iter__(self) -> Iterator[RGBDView]:
        while (view := self._grab()) is not None:
            yield view

    def views(self, limit: int | None = 30) -> list[RGBDView]:
        """Up to ``limit`` views (the paper's robot captured 30 per object)."""
        out = []
        for view in self:
            out.append(view)
            if limit is not None and len(out) >= limit:
                break
        if not out:
            raise ImageError(f"camera {self.device!r}: no frame could be read")
        return out

    def close(self) -> None:
        self._capture.release()

    def __enter__(self) -> CameraSource:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def open_source(spec: str, depth: str | None = None, mask: str | None = None,
                camera: Intrinsics = KINECT) -> ImageSource | FolderSource | CameraSource:
    """A source from a command-line word: a folder, an image file, ``camera:N`` or a video file."""
    if spec.startswith("camera:"):
        device = spec.split(":", 1)[1]
        return CameraSource(int(device) if device.isdigit() else device, camera=camera)
    path = Path(spec)
    if path.is_dir():
        return FolderSource(path, camera)
    if path.suffix.lower() in IMAGE_SUFFIXES:
        return ImageSource(path, depth, mask, camera)
    if path.is_file():  # a video file: OpenCV reads it like a camera
        return CameraSource(str(path), camera=camera)
    raise ImageError(f"{spec}: not an image, a folder, a video file or camera:N")
