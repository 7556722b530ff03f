"""Live sources: an image file (optional depth), a folder of views, an OpenCV capture device."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from vision.preprocess import ImageError
from vision.sources import CameraSource, FolderSource, ImageSource, open_source


def write_rgb(path, value=100, size=(24, 32)):
    image = np.full((*size, 3), value, np.uint8)
    image[4:10, 4:10] = (255, 0, 0)
    cv2.imwrite(str(path), image)
    return path


def test_image_file_with_and_without_depth(tmp_path):
    rgb = write_rgb(tmp_path / "mug.png")
    cv2.imwrite(str(tmp_path / "mug_depth.png"), np.full((24, 32), 750, np.uint16))
    (view,) = ImageSource(rgb).views()
    assert view.depth is None and view.rgb.shape == (24, 32, 3)
    assert view.rgb[5, 5].tolist() == [0, 0, 255]  # BGR on disk, RGB in memory
    (view,) = ImageSource(rgb, tmp_path / "mug_depth.png").views()
    assert view.depth.dtype == np.uint16 and view.depth[0, 0] == 750


def test_folder_pairs_companion_files(tmp_path):
    write_rgb(tmp_path / "a.png")
    cv2.imwrite(str(tmp_path / "a_depth.png"), np.full((24, 32), 700, np.uint16))
    write_rgb(tmp_path / "b.jpg")
    write_rgb(tmp_path / "mug_1_1_1_crop.png")
    cv2.imwrite(str(tmp_path / "mug_1_1_1_depthcrop.png"), np.full((24, 32), 800, np.uint16))
    cv2.imwrite(str(tmp_path / "mug_1_1_1_maskcrop.png"), np.full((24, 32), 255, np.uint8))
    (tmp_path / "notes.txt").write_text("ignored")
    views = FolderSource(tmp_path).views()
    assert [v.depth is not None for v in views] == [True, False, True]
    assert views[2].mask is not None and views[2].mask.all()
    assert len(FolderSource(tmp_path).views(limit=2)) == 2


def test_empty_or_missing_folder_is_an_error(tmp_path):
    with pytest.raises(ImageError, match="no images"):
        FolderSource(tmp_path).views()
    with pytest.raises(ImageError, match="no such folder"):
        FolderSource(tmp_path / "absent")


def test_capture_device_reads_frames(tmp_path):
    video = tmp_path / "turntable.avi"
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"MJPG"), 10, (64, 48))
    if not writer.isOpened():
        pytest.skip("this OpenCV build cannot write MJPG video")
    for i in range(12):
        writer.write(np.full((48, 64, 3), i * 20, np.uint8))
    writer.release()
    with CameraSource(str(video)) as camera:
        views = camera.views(limit=5)
    assert len(views) == 5 and views[0].rgb.shape == (48, 64, 3) and views[0].depth is None
    assert isinstance(open_source(str(video)), CameraSource)


def test_unopenable_camera_is_an_error(tmp_path):
    with pytest.raises(ImageError, match="cannot open"):
        CameraSource(str(tmp_path / "no-such-device.avi"))


def test_open_source_dispatches(tmp_path):
    rgb = write_rgb(tmp_path / "x.png")
    assert isinstance(open_source(str(rgb)), ImageSource)
    assert isinstance(open_source(str(tmp_path)), FolderSource)
    with pytest.raises(ImageError, match="not an image, a folder"):
        open_source(str(tmp_path / "nothing"))
