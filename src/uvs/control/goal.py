"""A goal that moves: measured from a source every step (e.g. trackers on a target region), its
last position kept once it is lost (the tool may hide it as it arrives) or found further away
than a target moves between two steps (re-detected on a look-alike)."""

from __future__ import annotations

import logging

import numpy as np

from uvs.features.layout import FeatureLayout
from uvs.protocols import FeatureLost, FeatureSource

log = logging.getLogger(__name__)


class MovingGoal:
    """The goal ``source`` measures, checked against ``layout``; ``jump``: the most image px it
    may move between two steps (None: any)."""

    def __init__(self, source: FeatureSource, layout: FeatureLayout, jump: float | None) -> None:
        self.source, self.layout, self.jump = source, layout, jump
        self.hidden = False  # lost or jumped: its last position is the goal from now on

    def measure(self) -> np.ndarray:
        return self.layout.check_target(self.source.measure(), "goal")

    def follow(self, goal: np.ndarray) -> np.ndarray:
        """The goal now: as measured, or ``goal`` (its last position) once hidden."""
        if self.hidden:
            return goal
        try:
            seen = self.measure()
        except FeatureLost as exc:  # e.g. the tool now hides it
            log.warning("target lost (%s): servoing to its last position", exc)
            self.hidden = True
            return goal
        jump = self.layout.image_error(seen - goal)
        if self.jump is not None and jump > self.jump:
            log.warning(
                "the target jumped %.0f px (over servo.target_jump = %g): "
                "servoing to its last position",
                jump,
                self.jump,
            )
            self.hidden = True
            return goal
        return seen
