"""Stand-in perceivers for the dialogue tests (the shipped policies use the real classifier).

``FixedPerceiver`` answers set predictions; ``CentroidPerceiver`` is a tiny real
learner (nearest class mean, one vote per view) so that confidence grows with
what was taught, as with LB-SOINN, at a fraction of the cost.
"""

from __future__ import annotations

import numpy as np

from dialogue.envs import WorldObject
from dialogue.perception import Perception


class FixedPerceiver:
    """Classifies every object as ``label`` with ``confidence``; records what it learns."""

    def __init__(self, label: str | None = "apple", confidence: float = 0.3):
        self.prediction = Perception(label, confidence, {label: confidence} if label else {})
        self.learned: list[str] = []

    def classify(self, views):
        return self.prediction

    def learn(self, views, label):
        self.learned.append(label)


class CentroidPerceiver:
    def __init__(self):
        self.sums: dict[str, np.ndarray] = {}
        self.counts: dict[str, int] = {}
        self.learned: list[str] = []

    def classify(self, views):
        if not self.sums:
            return Perception(None, 0.0, {})
        labels = list(self.sums)
        means = np.stack([self.sums[c] / self.counts[c] for c in labels])
        nearest = ((views[:, None, :] - means[None]) ** 2).sum(-1).argmin(1)
        votes = np.bincount(nearest, minlength=len(labels)) / len(views)
        best = int(votes.argmax())
        return Perception(labels[best], float(votes[best]), dict(zip(labels, votes.tolist(), strict=True)))

    def learn(self, views, label):
        self.sums[label] = self.sums.get(label, 0) + views.sum(0)
        self.counts[label] = self.counts.get(label, 0) + len(views)
        self.learned.append(label)

    def save(self, path):
        """A saved memory: the class sums and counts (written atomically, as the real memory is)."""
        import io

        from robotio.atomic import atomic_write_bytes

        buffer = io.BytesIO()
        labels = list(self.sums)
        np.savez(buffer, labels=np.array(labels, dtype=str), learned=np.array(self.learned, dtype=str),
                 sums=np.stack([self.sums[c] for c in labels]) if labels else np.zeros((0, 0)),
                 counts=np.array([self.counts[c] for c in labels], dtype=np.int64))
        atomic_write_bytes(path, buffer.getvalue())

    @classmethod
    def load(cls, path):
        memory = cls()
        with np.load(path, allow_pickle=False) as data:
            for i, label in enumerate(data["labels"].tolist()):
                memory.sums[label] = data["sums"][i]
                memory.counts[label] = int(data["counts"][i])
            memory.learned = data["learned"].tolist()
        return memory


def gaussian_world(classes: int = 10, instances: int = 48, dim: int = 16, seed: int = 0,
                   spread: float = 0.9) -> list[WorldObject]:
    """Instances of ``classes`` categories as clouds of noisy view features."""
    rng = np.random.default_rng(seed)
    means = rng.normal(size=(classes, dim))
    world = []
    for i in range(instances):
        c = i % classes
        centre = means[c] + 0.5 * rng.normal(size=dim)
        world.append(WorldObject(f"class{c}_{i}", f"class{c}", centre + spread * rng.normal(size=(12, dim)),
                                 centre + spread * rng.normal(size=(6, dim))))
    return world
