"""What a run tracks and where it goes: per camera a region (a point or 4 corners, pixels), the
goal feature vector, and optionally per camera a target region that is tracked too (the goal
then follows it)."""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from uvs.errors import ParameterError


def _region(name: str, region: np.ndarray, corners_only: bool = False) -> np.ndarray:
    points = np.asarray(region, float).reshape(-1, 2)
    sizes = (4,) if corners_only else (1, 4)
    if len(points) not in sizes or not np.all(np.isfinite(points)):
        allowed = "4 corners (8 numbers)" if corners_only else "a point (u v) or 4 corners"
        raise ParameterError(name, region, allowed)
    return points


@dataclass(frozen=True)
class Task:
    """A point-to-point task: ``regions`` (one per camera), ``goal`` (the feature vector),
    ``target_regions`` (4 corners per camera) when the target is tracked."""

    regions: Sequence[np.ndarray]
    goal: np.ndarray
    target_regions: Sequence[np.ndarray] | None = None

    def __post_init__(self) -> None:
        regions = [_region("region", r) for r in self.regions]
        goal = np.asarray(self.goal, float).ravel()
        if not regions or goal.size == 0 or not np.all(np.isfinite(goal)):
            raise ParameterError("target", self.goal, "finite goal features (u v [z] per camera)")
        object.__setattr__(self, "regions", regions)
        object.__setattr__(self, "goal", goal)
        if self.target_regions is not None:
            targets = [_region("target region", r, corners_only=True) for r in self.target_regions]
            object.__setattr__(self, "target_regions", targets)

    def to_json(self) -> str:
        return json.dumps(
            {"regions": [r.tolist() for r in self.regions], "goal": self.goal.tolist()}
        )

    @classmethod
    def from_json(cls, text: str) -> Task:
        data = json.loads(text)
        return cls([np.asarray(r) for r in data["regions"]], np.asarray(data["goal"]))
