"""Synthetic CNN features of objects on a turntable, for the memory's benchmarks.

The robot meets an object and looks at it from around: 40 frames of a full turn at three
elevations, as the embedded world renders them; a lesson is 60 of those 120 views. Here a
view's feature is a rectified sum, as a CNN's pooled activations are::

    x = g * s * max(0, class centre + instance offset + turn(theta) + elevation e + noise)

``turn`` is a smooth closed curve (three harmonics of the angle, random directions per
object), ``s`` a per-feature gain (log-normal: a few features carry most of the norm).
The parameters were fitted to the embedded world's EfficientNet-Lite0 features (d = 1280,
learn views of its objects), measured by :func:`calibration` on 20 classes (two instances
each) and by teaching 228 objects of 38 classes one at a time; real against synthetic:

=================================================  =====  =========
statistic                                          real   synthetic
=================================================  =====  =========
share of features exactly 0                        0.45   0.50
view norm                                          14.2   14.3
cosine distance of two views of an object          0.150  0.148
cosine distance of a view to its nearest view      0.043  0.051
cosine distance of two instances' mean views       0.118  0.109
cosine distance of two classes' objects            0.368  0.404
nearest other class's mean view (median)           0.052  0.055
within-object variance in 3 / 10 components        58/79% 49/78%
nodes per view: ESOINN's thresholds, no denoising  0.79   0.75
the same, thresholds x 1.5; and with denoising     0.16,  0.13,
                                                   0.058  0.082
=================================================  =====  =========
"""

from __future__ import annotations

import numpy as np

D = 1280
FRAMES, ELEVATIONS = 40, 3


class Turntable:
    """Objects of ``classes`` classes; :meth:`lesson` draws a new instance's views."""

    def __init__(self, classes: int, seed: int = 0, *, d: int = D, families: int = 8, spread: float = 0.2,
                 kin: float = 0.07, instance: float = 0.11, turn: float = 0.07, elevation: float = 0.06,
                 noise: float = 0.075, gain: float = 1.7):
        rng = np.random.default_rng(seed)
        self.d, self.instance, self.turn, self.elevation, self.noise = d, instance, turn, elevation, noise
        # classes come in families (fruits, boxes, ...): a family's classes are kin, as the
        # embedded world's nearest classes are (their mean views 0.05 apart in cosine)
        family = rng.normal(0.0, spread, (families, d))[rng.integers(0, families, classes)]
        self.centres = rng.normal(0.0, 0.2, d) + family + rng.normal(0.0, kin, (classes, d))
        scale = np.exp(rng.normal(0.0, 1.0, d))
        self.gain = gain * scale / np.sqrt(np.mean(scale**2))

    @property
    def classes(self) -> int:
        return len(self.centres)

    def lesson(self, label: int, rng: np.random.Generator, views: int = 60) -> np.ndarray:
        """``views`` of the 120 turntable views of a new instance of class ``label``, shuffled."""
        d = self.d
        centre = self.centres[label] + rng.normal(0.0, self.instance, d)
        harmonics = np.arange(1, 4).repeat(2)
        curve = rng.normal(0.0, self.turn, (6, d)) / np.sqrt(harmonics)[:, None]
        tilt = rng.normal(0.0, self.elevation, d)
        pick = rng.permutation(FRAMES * ELEVATIONS)[:views]
        theta = (pick % FRAMES) * 2 * np.pi / FRAMES
        up = (pick // FRAMES) - 1.0
        basis = np.stack([f(k * theta) for k in range(1, 4) for f in (np.cos, np.sin)], axis=1)
        pre = centre + basis @ curve + up[:, None] * tilt + rng.normal(0.0, self.noise, (views, d))
        return (self.gain * np.maximum(pre, 0.0)).astype(np.float32)


def calibration(lessons: list[np.ndarray], instance_pairs: list[tuple[np.ndarray, np.ndarray]],
                class_pairs: list[tuple[np.ndarray, np.ndarray]]) -> dict[str, float]:
    """The table's statistics of a set of lessons (real or synthetic): ``instance_pairs`` are
    two lessons of one class, ``class_pairs`` of two classes."""

    def cosine(a: np.ndarray, b: np.ndarray) -> float:
        return float(1 - a @ b / (np.linalg.norm(a) * np.linalg.norm(b)))

    X = np.concatenate(lessons).astype(np.float64)
    within, nearest, spectrum = [], [], []
    for views in lessons:
        v = views.astype(np.float64)
        unit = v / np.linalg.norm(v, axis=1, keepdims=True)
        co = 1 - unit @ unit.T
        np.fill_diagonal(co, np.nan)
        within.append(np.nanmedian(co))
        nearest.append(np.nanmin(co, axis=1).mean())
        s = np.linalg.svd(v - v.mean(0), compute_uv=False) ** 2
        spectrum.append(np.cumsum(s / s.sum())[[2, 9]])
    return {
        "zero_share": float((X == 0).mean()), "norm": float(np.linalg.norm(X, axis=1).mean()),
        "views_cosine": float(np.mean(within)), "nearest_view_cosine": float(np.mean(nearest)),
        "instances_cosine": float(np.mean([cosine(a.mean(0), b.mean(0)) for a, b in instance_pairs])),
        "classes_cosine": float(np.mean([cosine(a.mean(0), b.mean(0)) for a, b in class_pairs])),
        "variance_3": float(np.mean(spectrum, axis=0)[0]), "variance_10": float(np.mean(spectrum, axis=0)[1]),
    }
