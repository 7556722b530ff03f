"""The vision verbs' inputs, checked before torch loads (3-5 s), and said in the user's terms.

Loading torch, the CNN and LB-SOINN's kernels is most of a verb's start-up, so every
check that can be made from the command line and the files alone is made first: a
memory file is read by its header (the ``.npz`` archive's JSON entries, no arrays), a
video file is opened by OpenCV with its library's chatter kept off the terminal, the
feature options are validated with their flags' names.
"""

from __future__ import annotations

import argparse
import json
import zipfile
from dataclasses import dataclass
from pathlib import Path

from pydantic import ValidationError

from robotio.atomic import npz_header
from robotio.cli import quiet_stderr
from vision.config import FeatureConfig

__all__ = ["IMAGE_SUFFIXES", "MEMORY_FILE", "MemoryHeader", "check_feature_options", "check_memory",
           "check_source"]

#: vision.sources' image suffixes (not imported from there: that imports OpenCV)
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff")
#: the file a memory folder holds (vision.eyes.FILE_NAME), and the formats of vision.eyes and
#: vision.soinn (tests/test_bad_arguments.py checks they agree)
MEMORY_FILE = "eyes.npz"
EYES_FORMAT, EYES_VERSION = "robot-tutor.eyes", 1
SOINN_FORMAT = "lbsoinn"

@dataclass(frozen=True)
class MemoryHeader:
    """What a memory file says of itself: its labels and its lessons' ids."""

    path: Path
    labels: tuple[str, ...]
    lessons: tuple[int, ...]


def check_memory(memory: Path) -> MemoryHeader:
    """The memory file (or folder holding ``eyes.npz``) exists and reads as one, by its header;
    the arrays are checked when :meth:`vision.eyes.Eyes.load` reads them."""
    path = memory / MEMORY_FILE if memory.is_dir() else memory
    if not path.exists():
        raise ValueError(f"{memory}: no memory there (a folder without {MEMORY_FILE})" if memory.is_dir()
                         else f"{memory}: no such memory file")
    if not zipfile.is_zipfile(path):
        raise ValueError(f"{path}: not a memory file (not an .npz archive)")
    try:
        import numpy as np

        with np.load(path, allow_pickle=False) as archive:
            names = set(archive.files)
            if "eyes" in names:
                meta = npz_header(path, {"eyes": archive["eyes"]}, "eyes", EYES_FORMAT, EYES_VERSION)
                lessons = tuple(x.get("id") for x in meta.get("lessons", []) if isinstance(x, dict))
                soinn = json.loads(str(archive["memory.meta"])) if "memory.meta" in names else {}
            elif "meta" in names:  # a bare LB-SOINN file: a memory without lessons (its versions: its load's)
                soinn, lessons = json.loads(str(archive["meta"])), ()
                if not isinstance(soinn, dict) or soinn.get("format") != SOINN_FORMAT:
                    raise ValueError(f"{path}: not a memory file (an .npz archive of another kind)")
            else:
                raise ValueError(f"{path}: not a memory file (an .npz archive without the robot's 'eyes' entry)")
    except (OSError, EOFError, zipfile.BadZipFile, json.JSONDecodeError) as exc:
        raise ValueError(f"{path}: not a memory file ({exc})") from None
    labels = soinn.get("classes", []) if isinstance(soinn, dict) else []
    return MemoryHeader(path, tuple(str(c) for c in labels), lessons)


def check_feature_options(args: argparse.Namespace) -> FeatureConfig:
    """The CNN options as a :class:`FeatureConfig`; a bad one is named by its flag. Every
    option named as a field (``--image-size`` is ``image_size``) is taken, so a new one needs
    no change here."""
    given = {name: getattr(args, name) for name in FeatureConfig.model_fields if hasattr(args, name)}
    try:
        config = FeatureConfig(**given)
    except ValidationError as exc:
        error = exc.errors()[0]
        field = str(error["loc"][0]) if error["loc"] else ""
        flag = "--" + field.replace("_", "-") if field in given else "the feature settings"
        raise ValueError(f"{flag} {given.get(field, '')}: {error['msg'][0].lower()}{error['msg'][1:]}") from None
    if config.backbone != FeatureConfig().backbone:
        backbone = Path(config.backbone)
        if not backbone.is_file():
            raise ValueError(f"--backbone {backbone}: no such file (give {FeatureConfig().backbone!r} "
                             "or a TorchScript file)")
        if not zipfile.is_zipfile(backbone):  # TorchScript and torch.export files are zip archives
            raise ValueError(f"--backbone {backbone}: not a TorchScript file (not a zip archive)")
    cache = getattr(args, "cache", None)
    if cache is not None and cache.exists() and not cache.is_dir():
        raise ValueError(f"--cache {cache}: not a folder")
    return config


def check_source(args: argparse.Namespace) -> None:
    """The views named on the command line exist and can be read: a missing path, a file
    that is neither an image nor a video, a camera that does not open."""
    if args.limit < 1:
        raise ValueError("--limit must be at least 1")
    spec = args.source
    for flag, path in (("--depth", args.depth), ("--mask", args.mask)):
        if path is None:
            continue
        if not path.is_file():
            raise ValueError(f"{flag} {path}: no such file")
        if Path(spec).suffix.lower() not in IMAGE_SUFFIXES:
            raise ValueError(f"{flag} goes with a single image, not with {spec}")
    if spec.startswith("camera:"):
        device = spec[len("camera:"):]
        if not device:
            raise ValueError(f"{spec}: name the camera, e.g. camera:0")
        if not _capture_opens(int(device) if device.isdigit() else device):
            raise ValueError(f"{spec}: cannot open the camera")
        return
    path = Path(spec)
    if not path.exists():
        raise ValueError(f"{spec}: no such file or folder")
    if path.is_dir():
        if not any(p.suffix.lower() in IMAGE_SUFFIXES for p in path.rglob("*")):
            raise ValueError(f"{spec}: the folder holds no images ({', '.join(IMAGE_SUFFIXES)})")
        return
    if path.suffix.lower() in IMAGE_SUFFIXES:
        try:
            with path.open("rb"):
                pass
        except OSError as exc:
            raise ValueError(f"{spec}: cannot read the image ({exc.strerror})") from None
        return
    if not _capture_opens(str(path), read=True):
        raise ValueError(f"{spec}: neither an image ({', '.join(IMAGE_SUFFIXES)}) nor a video file OpenCV can read")


def _capture_opens(device: int | str, read: bool = False) -> bool:
    """OpenCV opens the device (and reads a frame); its libraries' warnings ("moov atom not
    found", "can't open camera by index") stay off the terminal: the caller says it in words."""
    import cv2

    with quiet_stderr():
        capture = cv2.VideoCapture(device)
        try:
            return bool(capture.isOpened() and (not read or capture.read()[0]))
        finally:
            capture.release()
