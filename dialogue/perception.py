"""The one door between dialogue and vision: what the learner sees of an object.

The dialogue side never touches images, features or the LB-SOINN. The robot
(:class:`dialogue.robot.Robot`) asks a :class:`Perceiver` to classify an object's
views and, when the tutor gave a label, to learn them. :class:`vision.eyes.Eyes`
(CNN features + LB-SOINN) is the real perceiver; tests may pass any object with
the same two methods. A perceiver that also has ``forget(lesson)`` lets the robot
replace a lesson the tutor took back; one with ``save(path)`` and a ``load``
classmethod is kept by a saved session (:mod:`dialogue.session`), and one that also has
``saver()`` (``save`` of the memory as it is now, callable later from another thread) has
its memory file written behind the robot's steps.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

__all__ = ["Perceiver", "Perception", "PredictionLike"]


@runtime_checkable
class PredictionLike(Protocol):
    """What a classification result must offer (vision's ObjectPrediction does)."""

    label: str | None  # winning class, None when the memory is empty
    confidence: float  # object confidence: share of views voting for ``label``
    shares: Mapping[str, float]  # vote share per class that got a vote (classes with none are left out)


@dataclass(frozen=True)
class Perception:
    """A plain classification result (for tests, logs and external clients)."""

    label: str | None
    confidence: float
    shares: Mapping[str, float] = field(default_factory=dict)

    @classmethod
    def of(cls, prediction: PredictionLike) -> Perception:
        return cls(prediction.label, float(prediction.confidence), dict(prediction.shares))


@runtime_checkable
class Perceiver(Protocol):
    """Classify an object from its views; learn an object's views under a label."""

    def classify(self, views: Any) -> PredictionLike: ...

    def learn(self, views: Any, label: str) -> Any:
        """The lesson's handle (what ``forget`` takes back), or None when the views gave
        nothing to learn (all of them blank, black or noise)."""
