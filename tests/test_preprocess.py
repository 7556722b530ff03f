"""Preprocessing: depth -> surface normals -> colours, CNN input images, and bad input."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from vision.preprocess import (
    NEUTRAL,
    ImageError,
    Intrinsics,
    RGBDView,
    colourise_normals,
    depth_to_normals,
    prepare_depth,
    prepare_rgb,
    read_depth,
    read_loc,
    read_view,
    to_square,
)


def render_sphere(size=200, radius=0.1, distance=0.8, f=570.3):
    """Analytic depth (mm, float) and true unit normals of a sphere in front of a wall."""
    cam = Intrinsics(f, f, (size - 1) / 2, (size - 1) / 2)
    u = (np.arange(size) - cam.cx) / cam.fx
    v = (np.arange(size) - cam.cy) / cam.fy
    rays = np.stack(np.broadcast_arrays(u[None, :], v[:, None], np.ones((size, size))), -1)
    rays /= np.linalg.norm(rays, axis=-1, keepdims=True)
    centre = np.array([0.0, 0.0, distance])
    b = rays @ centre
    disc = b * b - (centre @ centre - radius * radius)
    hit = disc > 0
    t = np.where(hit, b - np.sqrt(np.maximum(disc, 0)), 1.2 / rays[..., 2])
    points = rays * t[..., None]
    return points[..., 2] * 1000.0, (points - centre) / radius, hit, cam


def angular_error(estimate, truth, region):
    cos = np.clip((estimate * truth).sum(-1), -1, 1)
    return np.degrees(np.arccos(cos))[region]


def interior(hit, margin=11):
    return cv2.erode(hit.astype(np.uint8), np.ones((margin, margin), np.uint8)) > 0


def test_sphere_normals_within_two_degrees():
    depth, truth, hit, cam = render_sphere()
    error = angular_error(depth_to_normals(depth.astype(np.float32), cam), truth, interior(hit))
    assert error.max() < 2.0


def test_sphere_normals_from_millimetre_png_depth_within_two_degrees_on_average():
    depth, truth, hit, cam = render_sphere()
    quantised = np.round(depth).astype(np.uint16)  # what a 16-bit depth PNG holds
    error = angular_error(depth_to_normals(quantised, cam), truth, interior(hit))
    assert error.mean() < 2.0 and np.median(error) < 2.0


def test_holes_are_filled_before_normals():
    depth, truth, hit, cam = render_sphere()
    holed = np.round(depth).astype(np.uint16)
    holed[np.random.default_rng(0).random(holed.shape) < 0.05] = 0
    normals = depth_to_normals(holed, cam)
    assert np.isfinite(normals).all()
    assert np.median(angular_error(normals, truth, interior(hit))) < 2.0


def test_colours_encode_the_normal_direction():
    facing = np.array([[[0.0, 0.0, -1.0]]], np.float32)
    right = np.array([[[1.0, 0.0, 0.0]]], np.float32)
    assert colourise_normals(facing)[0, 0].tolist() == [127, 127, 255]
    assert colourise_normals(right)[0, 0].tolist()[0] == 255


def test_to_square_keeps_the_aspect_ratio_and_pads_neutral():
    wide = np.zeros((20, 60, 3), np.uint8)
    out = to_square(wide, 30)
    assert out.shape == (30, 30, 3)
    assert (out[0, 0] == NEUTRAL).all() and (out[15, 15] == 0).all()


def test_mask_blanks_the_background_in_both_channels():
    rgb = np.full((40, 40, 3), 250, np.uint8)
    depth = np.full((40, 40), 900, np.uint16)
    mask = np.zeros((40, 40), bool)
    mask[10:30, 10:30] = True
    view = RGBDView(rgb, depth, mask)
    for image in (prepare_rgb(view, 40), prepare_depth(view, 40)):
        assert (image[2, 2] == NEUTRAL).all()
        assert not (image[20, 20] == NEUTRAL).all()


def test_reading_files_round_trip(tmp_path):
    rgb = np.random.default_rng(1).integers(0, 255, (30, 20, 3), dtype=np.uint8)
    depth = np.full((30, 20), 812, np.uint16)
    cv2.imwrite(str(tmp_path / "a_crop.png"), cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
    cv2.imwrite(str(tmp_path / "a_depthcrop.png"), depth)
    (tmp_path / "a_loc.txt").write_text("300,200\n")
    view = read_view(tmp_path / "a_crop.png", tmp_path / "a_depthcrop.png", loc=tmp_path / "a_loc.txt")
    assert (view.rgb == rgb).all() and (view.depth == depth).all()
    assert read_loc(tmp_path / "a_loc.txt") == (300, 200)
    assert view.camera.cx == pytest.approx(319.5 - 300)


# --- bad input ---------------------------------------------------------------------------------

@pytest.fixture
def rgb_file(tmp_path):
    path = tmp_path / "x_crop.png"
    cv2.imwrite(str(path), np.zeros((10, 10, 3), np.uint8))
    return path


def test_missing_depth_file_is_named(rgb_file, tmp_path):
    with pytest.raises(ImageError, match=r"x_depthcrop\.png: depth file not found"):
        read_view(rgb_file, tmp_path / "x_depthcrop.png")


def test_corrupt_png_is_named(tmp_path):
    path = tmp_path / "broken.png"
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + b"garbage" * 10)
    with pytest.raises(ImageError, match=r"broken\.png: not a readable image"):
        read_depth(path)


def test_8_bit_depth_is_refused(tmp_path):
    path = tmp_path / "d.png"
    cv2.imwrite(str(path), np.full((10, 10), 80, np.uint8))
    with pytest.raises(ImageError, match="16-bit"):
        read_depth(path)


def test_all_zero_depth_is_refused():
    view = RGBDView(np.zeros((10, 10, 3), np.uint8), np.zeros((10, 10), np.uint16), name="v1")
    with pytest.raises(ImageError, match="v1: depth map has no valid pixel"):
        prepare_depth(view, 32)


def test_nan_depth_counts_as_holes():
    depth = np.full((20, 20), 700.0, np.float32)
    depth[5:8, 5:8] = np.nan
    normals = depth_to_normals(depth, Intrinsics(570.3, 570.3, 9.5, 9.5))
    assert np.isfinite(normals).all()


@pytest.mark.parametrize(("rgb", "depth", "message"), [
    (np.zeros((10, 10, 3), np.float64), None, "RGB must be an"),
    (np.zeros((10, 10), np.uint8), None, "RGB must be an"),
    (np.zeros((10, 10, 3), np.uint8), np.zeros((10, 10), np.int32), "depth must be"),
    (np.zeros((10, 10, 3), np.uint8), np.zeros((12, 10), np.uint16), "depth is 10x12 but RGB is 10x10"),
])
def test_wrong_arrays_are_refused(rgb, depth, message):
    with pytest.raises(ImageError, match=message):
        RGBDView(rgb, depth)
