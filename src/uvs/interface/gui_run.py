"""The task GUI of a run over ROS (1 or 2): the user's pick on a camera (:func:`pick_task`), then
the arm's clock whose waits draw each newly tracked frame with the overlay (:class:`GuiRun`)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Protocol

import numpy as np

from uvs.control.records import StepRecord
from uvs.features.layout import FeatureLayout
from uvs.features.task import Task
from uvs.interface.overlay import OverlayView, view_from
from uvs.protocols import Camera, Clock, Frame, TrackState

if TYPE_CHECKING:
    from uvs.interface.gui import TaskGUI

SHOW = 0.02  # s of the arm's clock between two looks for a newly tracked frame in the GUI


class Tracked(Protocol):
    """Live tracked features (``uvs.features.live.LiveFeatures``, ``uvs.ros.live_features``)."""

    layout: FeatureLayout

    def latest(self, newer_than: float | None, timeout: float) -> tuple[Frame, TrackState] | None:
        """The newest tracked frame and state stamped after ``newer_than``, or None."""
        ...


class GuiRun:
    """The arm's clock (wall or simulated time) whose waits show the run in the task GUI, and an
    observer of the servo.

    Every wait (the servo's velocity steps, the arm's ``move_to``) shows each newly tracked frame
    with the overlay: the region and the target while exploring, then the servo's plan and step.
    The GUI's keys set the run's signal (the GUI's ``stop``), which the servo loop checks between
    motions and within velocity steps: stop and quit end the run; pause makes the loop stop the
    arm and hold, waiting on this clock, which goes on showing frames until the user resumes (a
    ``move_to`` under way, at most one exploratory motion, still ends). Nothing here blocks.
    """

    def __init__(self, gui: TaskGUI, features: Tracked, goal: np.ndarray, clock: Clock) -> None:
        self.gui, self.features, self.goal, self.clock = gui, features, goal, clock
        self.waypoints: np.ndarray | None = None
        self._shown: float | None = None

    def on_plan(self, waypoints: np.ndarray, _goal: np.ndarray) -> None:
        self.waypoints = waypoints

    def on_step(self, record: StepRecord) -> None:
        self.gui.on_step(record)

    def now(self) -> float:
        return self.clock.now()

    def sleep(self, seconds: float) -> None:
        """Wait ``seconds`` of the arm's clock (with its watchdogs) in slices of :data:`SHOW`,
        showing the newest tracked frame after each."""
        end = self.clock.now() + seconds
        while (remaining := end - self.clock.now()) > 0:
            self.clock.sleep(min(remaining, SHOW))
            tracked = self.features.latest(self._shown, 0.0)
            if tracked is not None:
                frame, state = tracked
                self._shown = frame.stamp
                self.gui.on_frame(frame, self._view(state))

    def _view(self, state: TrackState) -> OverlayView:
        layout = self.features.layout
        if self.waypoints is None:
            target = layout.uv(self.goal, 0)[0]
            return OverlayView(state.corners, state.center, target, phase="exploring")
        return view_from(self.gui.record, layout, 0, state, self.waypoints)


def pick_task(name: str, camera: Camera, depth: bool, title: str) -> tuple[TaskGUI, Task]:
    """The user's pick in the task window on ``camera`` (named ``name``; the window then shows
    the run)."""
    from uvs.interface.selection import pick_selection

    gui, regions, goal, targets = pick_selection({name: camera}, depth, title)
    return gui, Task(regions, goal, targets)
