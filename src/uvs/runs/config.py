"""The validated run configuration of ``uvs servo --config FILE.toml``.

One TOML file says every choice: world, arm and active joints, cameras, tracker, features,
Jacobian, solver, trajectory, control mode, limits and thresholds (the ``[servo]`` table is
:class:`~uvs.control.servo.ServoConfig`). Unknown keys, wrong types and out-of-range values are
all reported at once, before anything is built or moves.
"""

from __future__ import annotations

import dataclasses
import tomllib
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from uvs.control.servo import ServoConfig
from uvs.errors import ConfigError, validated
from uvs.robots import ROBOTS
from uvs.sim.scenes import SCENES, ServoScene


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class ArmConfig(_Strict):
    robot: Literal["wam7", "wam4"] = "wam7"
    active_joints: list[int] = Field([1, 2, 4], min_length=1, description="WAM joint numbers")
    start: list[float] | None = Field(None, description="full joint vector (rad); default scene's")
    target_spread: float = Field(0.5, gt=0, le=2, description="random targets: +- rad per joint")

    @field_validator("active_joints")
    @classmethod
    def _distinct(cls, joints: list[int]) -> list[int]:
        if len(set(joints)) != len(joints) or not all(1 <= j <= 7 for j in joints):
            raise ValueError("distinct joint numbers in 1..7")
        return joints


class CameraConfig(_Strict):
    count: Literal[1, 2] = 1
    depth: bool = True
    pixel_noise: float = Field(0.5, ge=0, le=20, description="privileged/geometric source (px)")


class TrackerConfig(_Strict):
    name: str = Field(
        "esm", description="a uvs tracker (esm, lmes, ic, pffc, lk, ...) or privileged"
    )


class RosConfig(_Strict):
    """``world = "ros"``: the WAM and the camera over ROS (``uvs ros servo``'s settings)."""

    wam_namespace: str = Field("/wam", pattern=r"^/[A-Za-z0-9_/]*$")
    camera_namespace: str = Field("/camera", pattern=r"^/[A-Za-z0-9_/]*$")
    region: list[float] | None = Field(
        None, description="u v or 4 corners (8 numbers); default: the simulated system's pick"
    )
    stale_after: float = Field(0.5, gt=0, le=10, description="data age limit (s)")
    connect_timeout: float = Field(20.0, gt=0, le=600, description="s")

    @field_validator("region")
    @classmethod
    def _point_or_corners(cls, region: list[float] | None) -> list[float] | None:
        if region is not None and len(region) not in (2, 8):
            raise ValueError("u v, or 4 corners u1 v1 ... u4 v4")
        return region


class JacobianConfig(_Strict):
    delta: float = Field(0.15, gt=0, le=0.5, description="exploratory motion (rad)")


class RunConfig(_Strict):
    """Everything one servo run needs."""

    world: Literal["geometric", "mujoco", "ros"] = "mujoco"
    scene: Literal[tuple(SCENES)] = "3dof"  # type: ignore[valid-type]
    seed: int = 0
    target: list[float] | None = Field(None, description="goal features; default: random")
    arm: ArmConfig = ArmConfig()
    cameras: CameraConfig = CameraConfig()
    tracker: TrackerConfig = TrackerConfig()
    jacobian: JacobianConfig = JacobianConfig()
    servo: ServoConfig = ServoConfig()
    ros: RosConfig = RosConfig()

    @model_validator(mode="after")
    def _arm_fits_robot(self) -> RunConfig:
        robot = ROBOTS[self.arm.robot]()
        if max(self.arm.active_joints) > robot.dof:
            raise ValueError(
                f"arm.active_joints must be joints of the {robot.dof}-DOF {robot.name}"
            )
        if self.arm.start is not None and len(self.arm.start) != robot.dof:
            raise ValueError(f"arm.start needs {robot.dof} joint angles")
        if self.world == "ros":
            if self.cameras.count != 1 or self.tracker.name == "privileged":
                raise ValueError("world ros needs one camera (its topics) and a real tracker")
            if (self.ros.region is None) != (self.target is None):
                raise ValueError("world ros needs ros.region and target together (or neither)")
        return self

    def servo_scene(self) -> ServoScene:
        """The base scene with this config's active joints, start and target ranges."""
        base = SCENES[self.scene]
        robot = ROBOTS[self.arm.robot]()
        active = tuple(j - 1 for j in self.arm.active_joints)
        start = np.asarray(
            self.arm.start if self.arm.start is not None else base.start[: robot.dof]
        )
        lower, upper = np.asarray(robot.lower), np.asarray(robot.upper)
        ranges = tuple(
            (
                float(max(lower[j], start[j] - self.arm.target_spread)),
                float(min(upper[j], start[j] + self.arm.target_spread)),
            )
            for j in active
        )
        return dataclasses.replace(
            base,
            name=f"{self.scene}-config",
            active=active,
            start=tuple(map(float, start)),
            target_ranges=ranges,
        )


def load_config(path: Path) -> RunConfig:
    """Parse and validate a TOML run configuration (ConfigError lists every problem)."""
    try:
        data = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ConfigError([f"config={str(path)!r} is invalid: no such file"]) from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError([f"config={str(path)!r} is invalid: not TOML ({exc})"]) from None
    return validated(RunConfig, **data)
