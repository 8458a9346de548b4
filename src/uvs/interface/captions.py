"""The run video's captions: what the run is doing, in words, from the records the servo hands
its observers (the exploration's motions, the steps, the result)."""

from __future__ import annotations

import numpy as np

from uvs.control.records import ExploreRecord, ServoResult, StepRecord


def caption(
    record: StepRecord | None,
    waypoints: int | None,
    result: ServoResult | None = None,
    explore: ExploreRecord | None = None,
) -> str:
    """What the run is doing, from the latest records the servo handed out: how it ended
    (``result``), else the latest step (``record``) on a path of ``waypoints`` (start included;
    None: not planned yet, so no step either), else the latest exploratory motion (``explore``)."""
    if result is not None:
        error = result.final_image_error
        at = f" at step {result.steps}" if result.steps else ""
        at += f", {error:.2f} px" if np.isfinite(error) else ""
        return f"reached{at}" if result.success else f"ended{at}: {result.reason}"
    if record is not None:
        return {
            "waypoint": f"waypoint {record.waypoint_index}/{waypoints - 1}",
            "convergence": "converging on the goal",
            "waiting": "waiting for the target (the arm holds)",
            "resumed": "the target is back: servoing on",
        }.get(record.phase, record.phase)
    if waypoints is not None:
        return f"servoing: {waypoints - 1} waypoints planned"
    if explore is None:
        return "starting"
    count = f"({explore.motion}/{explore.motions})"
    if explore.offset == 0:
        return f"exploring {explore.joint}: back to the start {count}"
    return f"exploring {explore.joint} {explore.offset:+.2f} rad {count}"
