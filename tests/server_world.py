"""A small world of feature rows for the server's tests: fast, no CNN, no rendering."""

from __future__ import annotations

import numpy as np

from dialogue.config import Config
from dialogue.frontends import FeatureWorld, open_tour
from vision.eyes import Eyes

CATEGORIES = ("apple", "lime", "coffee_mug", "banana")


def feature_world(instances: int = 2, views: int = 8, dim: int = 16, seed: int = 0) -> FeatureWorld:
    rng = np.random.default_rng(seed)
    centres = {c: rng.normal(0, 1, dim) * 3 for c in CATEGORIES}
    rows, categories = {}, {}
    for n in range(1, instances + 1):
        for c in CATEGORIES:
            name = f"{c}_{n}"
            rows[name] = (centres[c] + rng.normal(0, 0.3, (views, dim))).astype(np.float32)
            categories[name] = c

    def images(name: str):
        shade = 40 + 50 * CATEGORIES.index(categories[name])
        return [np.full((24, 24, 3), (shade + 10 * i) % 256, np.uint8) for i in range(views)]

    return FeatureWorld(rows, categories, images, tag="test-world")


def tour(folder, order=None, lessons_behind=0, **world):
    w = feature_world(**world)
    return open_tour(Config(), folder, objects=order or list(w.instances), world=w, eyes=Eyes(seed=0),
                     lessons_behind=lessons_behind)
