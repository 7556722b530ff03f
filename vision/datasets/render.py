"""A small vectorised ray caster for the synthetic world: primitives, shading, a Kinect-like sensor.

Objects are unions of closed-form primitives (ellipsoids, cylinders, cone
frusta, boxes), so every pixel's ray is intersected analytically with numpy:
no mesh, no marching, a few milliseconds per view. Each primitive reports the
hit distance, the surface normal and texture coordinates (u around the part's
axis, v along it); the nearest hit wins. World axes: y up, the turntable is the
plane y = 0. Camera axes follow OpenCV: x right, y down, z forward.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Hit", "Part", "cast", "look_at", "part_corners", "rotation"]

_INF = np.float32(np.inf)


def rotation(degrees_xyz: tuple[float, float, float]) -> np.ndarray:
    """Rotation matrix for Euler angles applied x, then y, then z (degrees)."""
    ax, ay, az = np.radians(degrees_xyz)
    rx = np.array([[1, 0, 0], [0, np.cos(ax), -np.sin(ax)], [0, np.sin(ax), np.cos(ax)]])
    ry = np.array([[np.cos(ay), 0, np.sin(ay)], [0, 1, 0], [-np.sin(ay), 0, np.cos(ay)]])
    rz = np.array([[np.cos(az), -np.sin(az), 0], [np.sin(az), np.cos(az), 0], [0, 0, 1]])
    return rz @ ry @ rx


def look_at(eye: np.ndarray, target: np.ndarray) -> np.ndarray:
    """World-to-camera rotation (rows: camera x, y, z in world axes) for a camera at ``eye``."""
    forward = target - eye
    forward = forward / np.linalg.norm(forward)
    right = np.cross(forward, np.array([0.0, 1.0, 0.0]))
    right /= np.linalg.norm(right)
    down = np.cross(forward, right)
    return np.stack([right, down, forward])


@dataclass(frozen=True)
class Part:
    """One primitive: ``shape`` in ellipsoid/cylinder/cone/box, full ``size`` (x, y, z) in metres,
    centre ``at``, orientation ``rot`` (local to world), ``taper`` = top/bottom diameter of a cone,
    ``material`` index into the object's materials."""

    shape: str
    size: np.ndarray
    at: np.ndarray
    rot: np.ndarray
    material: int
    taper: float = 1.0


@dataclass
class Hit:
    """Per-ray nearest hit: distance t (inf = miss), world normal, texture (u, v), part index."""

    t: np.ndarray
    normal: np.ndarray
    u: np.ndarray
    v: np.ndarray
    part: np.ndarray


def _smallest_positive_root(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Both roots of a t^2 + b t + c = 0 (NaN where none), ordered."""
    disc = b * b - 4 * a * c
    ok = (disc >= 0) & (np.abs(a) > 1e-12)
    sq = np.sqrt(np.where(ok, disc, 0))
    with np.errstate(divide="ignore", invalid="ignore"):
        t0 = np.where(ok, (-b - sq) / (2 * a), np.nan)
        t1 = np.where(ok, (-b + sq) / (2 * a), np.nan)
    return np.minimum(t0, t1), np.maximum(t0, t1)


def _keep(t: np.ndarray, ok: np.ndarray) -> np.ndarray:
    return np.where(ok & (t > 1e-6), t, _INF)


def _ellipsoid(o, d, half):
    os_, ds = o / half, d / half
    t0, t1 = _smallest_positive_root((ds * ds).sum(1), 2 * (os_ * ds).sum(1), (os_ * os_).sum(1) - 1)
    t = np.where(t0 > 1e-6, t0, t1)
    t = _keep(np.nan_to_num(t, nan=np.inf), np.isfinite(t))
    p = o + d * np.where(np.isfinite(t), t, 0)[:, None]
    n = p / (half * half)
    u = np.arctan2(p[:, 2], p[:, 0]) / (2 * np.pi) + 0.5
    v = p[:, 1] / (2 * half[1]) + 0.5
    return t, n, u, v


def _radial(o, d, half, taper):
    """Cylinder (taper 1) or cone frustum along local y, capped; radii scale with half x/z."""
    h = half[1]
    sx, sz = half[0], half[2]
    ox, oz, dx, dz = o[:, 0] / sx, o[:, 2] / sz, d[:, 0] / sx, d[:, 2] / sz
    oy, dy = o[:, 1], d[:, 1]
    # normalised radius k(y) = k0 + k1 * y: 1 at the bottom (y = -h), taper at the top.
    k1 = (taper - 1.0) / (2 * h)
    k0 = 1.0 + k1 * h
    ko = k0 + k1 * oy
    a = dx * dx + dz * dz - (k1 * dy) ** 2
    b = 2 * (ox * dx + oz * dz - ko * k1 * dy)
    c = ox * ox + oz * oz - ko * ko
    t0, t1 = _smallest_positive_root(a, b, c)
    best = np.full(len(o), _INF, np.float64)
    for t_side in (t0, t1):
        y = oy + dy * np.nan_to_num(t_side)
        ok = np.isfinite(t_side) & (np.abs(y) <= h) & (k0 + k1 * y >= 0)
        t_side = _keep(np.nan_to_num(t_side, nan=np.inf), ok)
        closer = t_side < best
        best = np.where(closer, t_side, best)
    p = o + d * np.where(np.isfinite(best), best, 0)[:, None]
    radius = k0 + k1 * p[:, 1]
    # Gradient of x'^2 + z'^2 - k(y)^2 (x' = x / sx, z' = z / sz): the outward side normal.
    normal = np.stack([p[:, 0] / (sx * sx), -radius * k1, p[:, 2] / (sz * sz)], 1)
    v = p[:, 1] / (2 * h) + 0.5
    u = np.arctan2(p[:, 2] / sz, p[:, 0] / sx) / (2 * np.pi) + 0.5
    for y_cap, k_cap, sign in ((h, taper, 1.0), (-h, 1.0, -1.0)):
        with np.errstate(divide="ignore", invalid="ignore"):
            t_cap = (y_cap - oy) / dy
        px, pz = ox + dx * np.nan_to_num(t_cap), oz + dz * np.nan_to_num(t_cap)
        ok = np.isfinite(t_cap) & (px * px + pz * pz <= k_cap * k_cap)
        t_cap = _keep(np.nan_to_num(t_cap, nan=np.inf), ok)
        closer = t_cap < best
        best = np.where(closer, t_cap, best)
        normal = np.where(closer[:, None], np.array([0.0, sign, 0.0]), normal)
        # Caps are textured in planar coordinates, away from the side's v range.
        u = np.where(closer, px * 0.25 + 0.5, u)
        v = np.where(closer, pz * 0.25 + (1.5 if sign > 0 else -0.5), v)
    return best, normal, u, v


def _box(o, d, half):
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / d
        ta, tb = (-half - o) * inv, (half - o) * inv
    tmin, tmax = np.minimum(ta, tb), np.maximum(ta, tb)
    tmin = np.nan_to_num(tmin, nan=-np.inf)
    tmax = np.nan_to_num(tmax, nan=np.inf)
    t_near, axis = tmin.max(1), tmin.argmax(1)
    t = _keep(t_near, t_near <= tmax.min(1))
    normal = np.zeros_like(o)
    rows = np.arange(len(o))
    normal[rows, axis] = -np.sign(d[rows, axis])
    p = o + d * np.where(np.isfinite(t), t, 0)[:, None]
    q = p / half  # -1..1 on each axis
    # Planar texture per face: the two axes other than the face's.
    first = np.where(axis == 0, q[:, 2], q[:, 0])
    second = np.where(axis == 1, q[:, 2], q[:, 1])
    u = first * 0.5 + 0.5 + axis  # faces side by side in u, so they differ
    v = second * 0.5 + 0.5
    return t, normal, u * 0.25, v


def part_corners(part: Part) -> np.ndarray:
    """The 8 corners (8, 3) of a part's oriented bounding box, world frame."""
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    return part.at + (signs * part.size / 2) @ part.rot.T


def cast(parts: list[Part], origin: np.ndarray, dirs: np.ndarray,
         windows: list[tuple[int, int, int, int]] | None = None) -> Hit:
    """Nearest hit of every ray with the union of parts.

    ``dirs`` is an (H, W, 3) grid of world ray directions from ``origin``; ``windows``
    optionally limits each part to the rays of its screen rectangle (row0, row1,
    col0, col1), which is where most of the speed comes from. Results are flat (H * W).
    """
    h, w = dirs.shape[:2]
    hit = Hit(np.full((h, w), _INF), np.zeros((h, w, 3)), np.zeros((h, w)), np.zeros((h, w)),
              np.full((h, w), -1))
    for index, part in enumerate(parts):
        r0, r1, c0, c1 = windows[index] if windows is not None else (0, h, 0, w)
        if r1 <= r0 or c1 <= c0:
            continue
        sub = dirs[r0:r1, c0:c1].reshape(-1, 3)
        n = len(sub)
        o = np.broadcast_to((origin - part.at) @ part.rot, (n, 3))  # world -> part frame
        d = sub @ part.rot
        half = part.size / 2.0
        if part.shape == "ellipsoid":
            t, normal, u, v = _ellipsoid(o, d, half)
        elif part.shape in ("cylinder", "cone"):
            t, normal, u, v = _radial(o, d, half, part.taper)
        elif part.shape == "box":
            t, normal, u, v = _box(o, d, half)
        else:  # pragma: no cover - the catalogue schema allows only the shapes above
            raise ValueError(f"unknown shape {part.shape!r}")
        shape = (r1 - r0, c1 - c0)
        t = t.reshape(shape)
        closer = t < hit.t[r0:r1, c0:c1]
        if not closer.any():
            continue
        region = (slice(r0, r1), slice(c0, c1))
        hit.t[region] = np.where(closer, t, hit.t[region])
        hit.normal[region] = np.where(closer[..., None], (normal @ part.rot.T).reshape(*shape, 3),
                                      hit.normal[region])
        hit.u[region] = np.where(closer, u.reshape(shape), hit.u[region])
        hit.v[region] = np.where(closer, v.reshape(shape), hit.v[region])
        hit.part[region] = np.where(closer, index, hit.part[region])
    hit.t, hit.u, hit.v, hit.part = hit.t.reshape(-1), hit.u.reshape(-1), hit.v.reshape(-1), hit.part.reshape(-1)
    normal = hit.normal.reshape(-1, 3)
    norm = np.linalg.norm(normal, axis=1, keepdims=True)
    hit.normal = normal / np.where(norm > 0, norm, 1.0)
    return hit
