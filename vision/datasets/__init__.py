"""The robot's data: the Washington RGB-D layout reader and the embedded synthetic world.

The default world is what the robot sees when no dataset is given; it is
generated on first use under the data folder and its features are cached::

    from vision.datasets import default_world
    world = default_world()                     # RGBDDataset; generates data/world-seed0 once
    learn, test = world.features("coffee_mug_1")  # (60, 1280), (30, 1280) float32
"""

from __future__ import annotations

from pathlib import Path

from vision.config import DatasetConfig, FeatureConfig
from vision.datasets.layout import WASHINGTON_CATEGORIES
from vision.datasets.selection import choose_categories, choose_instances, protocol_instances
from vision.datasets.synthetic import WorldSpec, ensure_world, generate_world
from vision.datasets.washington import LayoutError, RGBDDataset, Split, ViewFeatures, ViewFiles

__all__ = [
    "DEFAULT_CACHE",
    "DEFAULT_DATA",
    "WASHINGTON_CATEGORIES",
    "LayoutError",
    "RGBDDataset",
    "Split",
    "ViewFeatures",
    "ViewFiles",
    "WorldSpec",
    "choose_categories",
    "choose_instances",
    "default_world",
    "ensure_world",
    "generate_world",
    "protocol_instances",
]

_PROJECT = Path(__file__).resolve().parents[2]
#: Defaults of ``paths.data`` and ``paths.cache`` (dialogue's PathsConfig), for vision used alone.
DEFAULT_DATA = _PROJECT / "data"
DEFAULT_CACHE = _PROJECT / ".cache"


def default_world(dataset: DatasetConfig | None = None, features: FeatureConfig | None = None,
                  data: str | Path | None = None, cache: str | Path | None = None,
                  show_progress: bool | None = None, strict: bool = False) -> RGBDDataset:
    """The embedded world as a dataset, generated under ``data`` on first use (a few minutes);
    ``strict``: an unreadable view fails instead of being skipped (:class:`RGBDDataset`)."""
    dataset = dataset or DatasetConfig()
    root = ensure_world(data if data is not None else DEFAULT_DATA, WorldSpec(seed=dataset.world_seed),
                        workers=dataset.world_workers or None, show_progress=show_progress)
    return RGBDDataset(root, dataset, features, cache if cache is not None else DEFAULT_CACHE, strict=strict)
