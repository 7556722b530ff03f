"""The robot's visual memory as the dialogue side sees it: objects in, labels out.

:class:`ObjectClassifier` satisfies ``dialogue.perception.Perceiver`` (structurally:
vision never imports dialogue). It is a thin layer over :class:`vision.soinn.LBSOINN`:
the maths, the voting and the file format all live there.

>>> import numpy as np
>>> from vision.config import SoinnConfig
>>> memory = ObjectClassifier(SoinnConfig(), seed=0)
>>> memory.classify(np.ones((3, 4))).label is None
True
>>> memory.learn(np.array([[1, 0, 0, 0], [0.9, 0.1, 0, 0]]), "apple")
>>> memory.learn(np.array([[0, 0, 1, 0], [0, 0, 0.9, 0.1]]), "lime")
>>> p = memory.classify(np.array([[1, 0.05, 0, 0], [0, 0, 1, 0.05], [0.95, 0, 0, 0]]))
>>> p.label, round(p.confidence, 3), sorted(p.shares)
('apple', 0.667, ['apple', 'lime'])
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from vision.config import SoinnConfig
from vision.soinn import LBSOINN, ObjectVote

__all__ = ["ObjectClassifier", "ObjectPrediction"]

# The object-level result: label (None when the memory is empty), confidence (the vote
# share of the label, which the dialogue manager compares with its threshold) and the
# vote share of every known class.
ObjectPrediction = ObjectVote


class ObjectClassifier:
    """Classify an object from its views; learn an object's views under a tutor's label.

    ``seed`` drives the one random choice made here: the order in which an object's views
    are learned. The LB-SOINN is order-sensitive, and consecutive video frames are near
    copies of each other, so views are shuffled (reproducibly) before learning.
    """

    def __init__(self, config: SoinnConfig | None = None, seed: int = 0, *, network: LBSOINN | None = None):
        self.config = config or SoinnConfig()
        self.seed = seed
        self._rng = np.random.default_rng(seed)
        self.network = network if network is not None else LBSOINN.from_config(self.config)

    @property
    def classes_(self) -> list[Any]:
        """Known labels, in order of first teaching (empty before the first lesson)."""
        return self.network.classes_.tolist() if self.network.__sklearn_is_fitted__() else []

    def classify(self, views: Any) -> ObjectPrediction:
        """Vote over ``views`` (n, d); an empty memory answers label None, confidence 0.

        The robot meets its first object with an empty memory, so that is an answer here,
        not the network's NotFittedError; the views are still checked (NaN, shape).
        """
        if not self.network.__sklearn_is_fitted__():
            self.network.validate(views)
            return ObjectPrediction(None, 0.0, {})
        return self.network.classify_object(views)

    def learn(self, views: Any, label: str, *, shuffle_seed: int | None = None) -> None:
        """Learn every view of an object under ``label`` (a new label is a new class).

        The views are shuffled by the memory's own random stream, or, given
        ``shuffle_seed``, by a generator of that seed alone (so that a lesson's order does
        not depend on the lessons before it: :class:`vision.eyes.Eyes` replays lessons).
        """
        if not isinstance(label, str) or not label:
            raise ValueError(f"label must be a non-empty string, got {label!r}")
        views = np.asarray(views, dtype=np.float32)
        if views.ndim == 2 and len(views) > 1:
            rng = self._rng if shuffle_seed is None else np.random.default_rng(shuffle_seed)
            views = views[rng.permutation(len(views))]
        self.network.partial_fit(views, [label] * (len(views) if views.ndim == 2 else 1))

    def forget(self, label: str) -> int:
        """Forget the class ``label`` (all its nodes; KeyError if unknown); returns the
        number of nodes removed. See :meth:`vision.soinn.LBSOINN.forget_class`."""
        return self.network.forget_class(label)

    def save(self, path: str | Path) -> None:
        """Save the memory (the LB-SOINN's versioned ``.npz`` format), atomically."""
        self.network.save(path)

    @classmethod
    def load(cls, path: str | Path, config: SoinnConfig | None = None, seed: int = 0) -> ObjectClassifier:
        """Load a memory saved by :meth:`save` (raises robotio's FormatError if broken)."""
        return cls(config, seed, network=LBSOINN.load(path))
