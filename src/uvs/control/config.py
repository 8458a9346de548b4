"""Every choice of the servo: the control law's (solver, weights, step limits, Broyden) and the
loop's (trajectory, waypoints, convergence, success, budgets, waits)."""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, PositiveFloat


class ServoConfig(BaseModel):
    """Every choice of the servo loop, validated on construction (see ``uvs.errors.validated``)."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    mode: Literal["position", "velocity"] = Field(
        "velocity", description="position: move_to per sub-reach; velocity: dq/T for T s"
    )
    solver: Literal["pinv", "qr", "svd", "dls"] = Field(
        "svd", description="how J dq = e is solved (dls: damped least squares)"
    )
    rcond: float = Field(0.01, gt=0, lt=1, description="singular-value cut-off (pinv, qr, svd)")
    damping: PositiveFloat = Field(20.0, description="dls damping (px per rad)")
    depth_weight: PositiveFloat = Field(
        500.0, description="px per metre: weight of depth rows against pixel rows in the solve"
    )
    trajectory: Literal["line", "bezier"] = Field(
        "bezier", description="waypoints on a straight line or a cubic Bezier curve"
    )
    waypoints: int = Field(15, ge=2, le=1000, description="number of waypoints incl. the start")
    bezier_turn: float = Field(0.3, ge=0, le=10, description="how strongly the curve turns")
    bezier_uniformity: float = Field(0.5, ge=0, le=1, description="1 even speed, 0 slow ends")
    alpha: float = Field(0.5, gt=0, le=1, description="Broyden update scale")
    epsilon: PositiveFloat = Field(0.01, description="Broyden denominator guard")
    update_jacobian: bool = True
    step_duration: float = Field(0.3, gt=0, le=10, description="T of a velocity sub-reach (s)")
    max_joint_speed: float = Field(0.5, gt=0, le=10, description="velocity norm limit (rad/s)")
    max_joint_step: float = Field(0.25, gt=0, le=3, description="norm limit of one dq (rad)")
    convergence_steps: bool = True
    convergence_threshold: PositiveFloat = Field(15.0, description="start convergence below (px)")
    success_threshold: PositiveFloat = Field(1.0, description="image error for success (px)")
    depth_threshold: PositiveFloat = Field(0.005, description="depth error for success (m)")
    max_steps: int = Field(100, gt=0, le=100_000, description="step budget of a run")
    divergence_steps: int = Field(
        6, gt=0, le=1000, description="stop after the error grows this many steps in a row"
    )
    lost_wait: float = Field(
        2.0, ge=0, le=60, description="lost features: the arm holds this long for them (s)"
    )
    target_jump: float | None = Field(
        None,
        gt=0,
        le=10000,
        description="a tracked target that moves more image px than this between two steps was "
        "found somewhere else (re-detected on a look-alike as the tool hides it): its last "
        "position is the goal (none: it may move any amount)",
    )
