"""Picking the task in the GUI: one window per camera, what to track and where to go.

Shared by ``uvs demo --gui`` and ``uvs ros servo --gui``: whatever the cameras are (simulated,
RealSense, ROS topics), the user picks a region and a target in each camera's window, and with
depth the goal's depth is read at the clicked target.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from uvs.features.depth import region_depth
from uvs.interface.gui import PickedTask, TaskGUI
from uvs.protocols import Camera

TARGET_DEPTH_RADIUS = 4  # px: the goal depth is the median over a 9 x 9 window at the target


def pick_selection(
    cameras: Mapping[str, Camera], depth: bool, title: str
) -> tuple[TaskGUI, list[np.ndarray], np.ndarray, list[np.ndarray] | None]:
    """Ask the user, in a window ``"<title>: camera <name>"`` per camera, what to track and where
    to go. Returns the first camera's GUI (it then shows the run; the others are closed), the
    regions (a point or 4 corners per camera), the goal (u, v[, z] per camera) and the target
    regions (4 corners per camera, or None: a fixed target).

    A pick is refused, and asked again, when the target has no valid depth (with ``depth``) or
    when it is not of the same kind (point or region) as in the first camera. Raises
    :class:`~uvs.interface.gui.QuitRequested` if the user quits.
    """
    regions, goal, targets, guis = [], [], [], []
    kind = None  # whether the target is a tracked region: the first camera's pick decides
    try:
        for name, camera in cameras.items():
            guis.append(TaskGUI(camera, window=f"{title}: camera {name}"))
            picked, z = _pick(guis[-1], camera, depth, kind)
            kind = picked.target_region is not None
            regions.append(picked.region)
            goal.extend([*picked.target, *z])
            targets.append(picked.target_region)
    except BaseException:
        for gui in guis:
            gui.close()
        raise
    for gui in guis[1:]:
        gui.close()
    return guis[0], regions, np.asarray(goal), targets if kind else None


def _pick(
    gui: TaskGUI, camera: Camera, depth: bool, target_region: bool | None
) -> tuple[PickedTask, list[float]]:
    """A valid pick in ``gui`` and the target's depth ([] without ``depth``); ``target_region``:
    whether the target must be a tracked region (None: either)."""
    while True:
        picked = gui.pick()
        problem = _kind_problem(picked, target_region)
        if problem is None and not depth:
            return picked, []
        if problem is None:
            frame = camera.read()
            z = region_depth(frame.depth, picked.target[None, :], radius=TARGET_DEPTH_RADIUS)
            if np.isfinite(z):
                return picked, [z]
            u, v = picked.target
            problem = f"no depth at the target ({u:.0f}, {v:.0f})"
        gui.message = f"refused: {problem}; pick again"


def _kind_problem(picked: PickedTask, target_region: bool | None) -> str | None:
    if target_region is None or (picked.target_region is not None) == target_region:
        return None
    if target_region:
        return "the target must be a tracked region (t), as in the first camera"
    return "the target must be a clicked point, as in the first camera"
