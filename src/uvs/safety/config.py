"""The safety layer's limits (``[safety]`` of a run configuration)."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field

STALE_AFTER = 0.5  # s: the age limit of joint states, frames and features (the clients' too)


class SafetyConfig(BaseModel):
    """What :class:`~uvs.safety.arm.SafeArm` and the loop's input watchdogs allow."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    max_step: float = Field(
        0.35, gt=0, le=3, description="largest position move from the measured position (rad)"
    )
    reading_tolerance: float = Field(
        0.1,
        gt=0,
        le=1,
        description="a joint reading may be this far from where the commands can have taken "
        "the arm (rad)",
    )
    command_grace: float = Field(
        0.05, ge=0, le=1, description="a velocity command expires this long after its T (s)"
    )
    move_timeout: float = Field(
        10.0, gt=0, le=120, description="a blocking move or driver call must end within (s)"
    )
    frozen_after: float = Field(
        1.0,
        gt=0,
        le=60,
        description="features unchanged this long while the arm moves them are a fault (s)",
    )
    stale_after: float = Field(
        STALE_AFTER, gt=0, le=10, description="age limit of joint states, frames and features (s)"
    )
