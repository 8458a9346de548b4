"""What the run configuration's sections share, wherever they are declared (``runs.config`` and
each world's module under ``runs.worlds``): the strict base model, region and ROS-name checks,
and the names of the feature sources that are not trackers."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict

# Feature sources that are not trackers (simulation only): the true projection of the tracked
# face's centre with pixel noise, and the scene's marker ball as the world projects it.
PRIVILEGED, MARKER = "privileged", "marker"
REGION_HELP = "u v or 4 corners (8 numbers); default: the simulated system's pick"
# a node-relative ROS name (remapped by a namespace or --ros-args -r), and a namespace that may
# also be absolute
RELATIVE_NAME = r"^[A-Za-z_][A-Za-z0-9_]*(/[A-Za-z0-9_]+)*$"
NAMESPACE = r"^/?[A-Za-z_][A-Za-z0-9_]*(/[A-Za-z0-9_]+)*$"


class Strict(BaseModel):
    """A configuration section: unknown keys, NaN and infinities refused; read-only."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


def point_or_corners(region: list[float] | None) -> list[float] | None:
    """A region is a point (u v) or four corners (8 numbers)."""
    if region is not None and len(region) not in (2, 8):
        raise ValueError("u v, or 4 corners u1 v1 ... u4 v4")
    return region
