"""What every front end builds the same way: the shipped robot's saved session over the embedded world.

:func:`open_tour` gives a :class:`Tour`: the :class:`~dialogue.session.RobotSession`
(the shipped robot with real eyes, saved to its folder after every step), the world
whose objects it meets (:class:`vision.datasets.synthetic.OnDemandWorld`, rendered on
demand) and the order they come in. The chat and the server call it; neither holds
dialogue logic. A world is anything with ``instances``, ``category_of(name)``,
``identity(name)`` and ``views(name)`` (and, for a page to show, ``images(name)``:
RGB arrays): :class:`FeatureWorld` serves precomputed feature rows (a benchmark's
"cached features") under another world's names.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

__all__ = ["FeatureWorld", "Tour", "open_tour"]


class FeatureWorld:
    """A world whose views are precomputed feature rows: ``rows[name]`` (n, d) float32."""

    def __init__(self, rows: dict[str, Any], categories: dict[str, str], images=None, tag: str = "features"):
        self._rows = rows
        self._categories = categories
        self._images = images
        self._tag = tag

    @property
    def instances(self) -> tuple[str, ...]:
        return tuple(self._rows)

    def category_of(self, name: str) -> str:
        return self._categories[name]

    def identity(self, name: str) -> str:
        if name not in self._rows:
            raise KeyError(f"no instance {name!r}")
        return f"{self._tag}:{name}"

    def views(self, name: str):
        from vision.eyes import Features

        return Features(self._rows[name], self.identity(name))

    def images(self, name: str) -> list:
        return self._images(name) if self._images is not None else []


@dataclass
class Tour:
    """A saved session and the objects it meets, in order (``robot.objects`` counts those met)."""

    session: Any  # RobotSession
    world: Any
    order: list[str]
    folder: Path

    @property
    def robot(self):
        return self.session.robot

    @property
    def remaining(self) -> int:
        return max(0, len(self.order) - self.robot.objects)

    def next_name(self) -> str | None:
        """The object the robot meets next (None: every object has been met)."""
        return self.order[self.robot.objects] if self.robot.objects < len(self.order) else None

    def meet_next(self):
        """Show the robot the next object (the one before is closed first); None when the tour is over."""
        name = self.next_name()
        if name is None:
            return None
        return self.session.meet(self.world.views(name), name, views_id=self.world.identity(name))

    def images(self, name: str) -> list:
        """RGB arrays of ``name`` (what a page shows); the world's views' RGB when it has no ``images``."""
        if hasattr(self.world, "images"):
            return list(self.world.images(name))
        return [view.rgb for view in self.world.views(name)]


def open_tour(config=None, folder: str | Path | None = None, *, new: bool = False,
              objects: str | Sequence[str] | None = None, views: int = 30, setting: str | None = None,
              world=None, eyes=None, seed: int | None = None, lessons_behind: int = 0) -> Tour:
    """The shipped robot's session in ``folder`` (default ``paths.memory``) over the embedded world.

    ``new``: keep the old folder aside (renamed with a time stamp) and start afresh.
    ``objects``: instance names (a list or ``"apple_1,lime_2"``) to meet in that order
    (default: every instance of the world, shuffled by the config's seed). ``world`` and
    ``eyes`` replace the embedded world and fresh eyes (tests, benchmarks).
    ``lessons_behind``: the lessons the memory file may lag (:class:`~dialogue.session.RobotSession`;
    the server's ``server.lessons_behind``).
    """
    import numpy as np

    from dialogue.config import Config
    from dialogue.robot import load_robot
    from dialogue.session import RobotSession
    from vision.eyes import Eyes

    config = config or Config()
    folder = Path(folder) if folder else config.paths.resolve("memory")
    if new and folder.exists():
        kept = folder.with_name(f"{folder.name}.{time.strftime('%Y%m%d-%H%M%S')}")
        folder.rename(kept)
    if world is None:
        from vision.datasets.synthetic import OnDemandWorld, WorldSpec

        world = OnDemandWorld(WorldSpec(seed=config.dataset.world_seed), per_object=views)
    if objects:
        order = [n.strip() for n in (objects.split(",") if isinstance(objects, str) else objects) if n.strip()]
        for name in order:
            world.category_of(name)  # a clear error for an unknown instance
    else:
        instances = list(world.instances)
        order = [instances[i] for i in np.random.default_rng(config.seed).permutation(len(instances))]
    by_identity = {world.identity(name): name for name in order}

    def load_eyes(path):
        return Eyes.load(path, config.features)

    robot = load_robot(eyes if eyes is not None else Eyes(config.soinn, config.features, seed=config.seed),
                       config, setting, seed=seed)
    session = RobotSession(folder, robot, views_of=lambda views_id: world.views(by_identity[views_id]),
                           load_perceiver=load_eyes, lessons_behind=lessons_behind)
    return Tour(session, world, order, folder)
