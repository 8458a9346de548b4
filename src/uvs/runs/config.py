"""The validated configuration of one servo run: the TOML file and the CLI flags are views of it.

One model says every choice: world, arm and active joints, cameras, tracker, Jacobian
estimation, servo (``[servo]`` is :class:`~uvs.control.servo.ServoConfig`), recording, and the
ROS topics. Unknown keys, wrong types and out-of-range values are all reported at once, before
anything is built or moves. The defaults are ``uvs demo``'s run.

Long because the run's whole schema is here (but the worlds' own sections and checks, which
their modules in :mod:`uvs.runs.worlds` declare): every shared section, the cross-field checks,
and reading it from TOML and ``--set``.
"""

from __future__ import annotations

import dataclasses
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import Field, field_validator, model_validator

from uvs.control.jacobian import JacobianConfig
from uvs.control.servo import ServoConfig
from uvs.errors import ConfigError, ParameterError, validated
from uvs.geometry.camera import Intrinsics
from uvs.robots import ROBOTS, robot
from uvs.runs import examples
from uvs.runs.schema import MARKER, PRIVILEGED, Strict
from uvs.runs.worlds import WORLDS as WORLD_MODULES
from uvs.runs.worlds.ros import RosConfig
from uvs.runs.worlds.ros2 import Ros2Config
from uvs.safety.config import SafetyConfig
from uvs.sim.scenes import REALSENSE_640, SCENES, ServoScene, scene
from uvs.tracking import DEFAULT_TRACKER, TRACKERS

WORLDS = tuple(WORLD_MODULES)
MAX_SEED = 2**32 - 1  # seeds are 0 .. MAX_SEED everywhere (numpy refuses negative ones)
MAX_CONFIG_BYTES = 1_000_000  # a run configuration is a few hundred bytes


class ArmConfig(Strict):
    robot: Literal[tuple(ROBOTS)] = Field("wam7", description="the robot")  # type: ignore[valid-type]
    active_joints: list[int] | None = Field(
        None, min_length=1, description="joint numbers from 1; default: the scene's"
    )
    start: list[float] | None = Field(
        None, description="full joint vector (rad); default: the scene's"
    )
    target_spread: float | None = Field(
        None, gt=0, le=2, description="random targets: start +- rad per joint; default: the scene's"
    )

    @field_validator("active_joints")
    @classmethod
    def _distinct(cls, joints: list[int] | None) -> list[int] | None:
        if joints is not None and (len(set(joints)) != len(joints) or min(joints) < 1):
            raise ValueError("distinct joint numbers from 1")
        return joints


class CcdConfig(Strict):
    """A CCD camera (seed 4.1) by its lens and sensor, in mm: fx = f / pitch across, fy = f /
    pitch down, as many pixels as fit on the sensor. The default: a 1/3-inch sensor, 640 x 450
    pixels of 7.5 x 8 um (not square, as CCIR CCDs), a 4.8 mm lens."""

    focal_mm: float = Field(4.8, gt=0, le=1000, description="lens focal length (mm)")
    sensor_mm: list[float] = Field(
        [4.8, 3.6], min_length=2, max_length=2, description="sensor width, height (mm)"
    )
    pixel_mm: list[float] = Field(
        [0.0075, 0.008], min_length=2, max_length=2, description="pixel pitch x, y (mm)"
    )

    @field_validator("sensor_mm", "pixel_mm")
    @classmethod
    def _positive(cls, sizes: list[float]) -> list[float]:
        if min(sizes) <= 0 or max(sizes) > 100:
            raise ValueError("two sizes in mm, > 0 and <= 100")
        return sizes

    @model_validator(mode="after")
    def _image(self) -> CcdConfig:
        size = self.intrinsics()
        if min(size.width, size.height) < 16 or max(size.width, size.height) > 8192:
            raise ParameterError(
                "cameras.ccd", self.model_dump(), "16 to 8192 pixels a side (sensor / pitch)"
            )
        return self

    def intrinsics(self) -> Intrinsics:
        return Intrinsics.from_sensor(self.focal_mm, self.sensor_mm, self.pixel_mm)


CAMERA_MODELS = ("pinhole", "ccd", "pinhole+ccd", "perfect-3d")


class CameraConfig(Strict):
    count: Literal[1, 2] | None = Field(
        None, description="1 camera, or 2 side by side; default: 1 (2 on the geometric world)"
    )
    depth: bool | None = Field(None, description="depth features; default: with one camera")
    model: Literal[CAMERA_MODELS] = Field(  # type: ignore[valid-type]
        "pinhole",
        description="pinhole (RealSense-like); ccd: every camera the CCD of cameras.ccd; "
        "pinhole+ccd: the seed's pair, the left pinhole and the right CCD (geometric world, "
        "two cameras); perfect-3d: the tool's exact 3-D coordinates, 1 px = 1 mm (the seed's "
        "baseline; geometric world, two views, no depth)",
    )
    ccd: CcdConfig = CcdConfig()  # the CCD camera of model ccd and pinhole+ccd

    def intrinsics(self, count: int) -> list[Intrinsics] | None:
        """The ``count`` cameras' intrinsics, left first, for a ccd model (None: the scene's)."""
        if "ccd" not in self.model:
            return None
        ccd = self.ccd.intrinsics()
        return [REALSENSE_640, ccd] if self.model == "pinhole+ccd" else [ccd] * count

    pixel_noise: float = Field(0.5, ge=0, le=20, description="privileged/geometric source (px)")
    depth_noise: float = Field(0.001, ge=0, le=0.1, description="geometric depth noise (m)")
    latency: float = Field(0.0, ge=0, le=1, description="geometric sensor latency (s)")


class JacobianSection(JacobianConfig):
    model_based: bool = Field(
        False, description="simulation baseline: the true Jacobian at every step, no exploration"
    )


class TrackerConfig(Strict):
    name: Literal[(*TRACKERS, PRIVILEGED, MARKER)] = Field(  # type: ignore[valid-type]
        DEFAULT_TRACKER,
        description="a uvs tracker; in simulation also privileged (the true face centre) or "
        "marker (the projected marker, no images)",
    )
    redetect: bool | None = Field(
        None,
        description="search the whole frame for a lost target (re-detection); default: on for "
        "the registration trackers, off for OpenCV's",
    )


class RecordingConfig(Strict):
    out: Path = Field(Path("runs"), description="where the run folder goes")
    video: bool = Field(True, description="the annotated camera video (tracked worlds)")


class RunConfig(Strict):
    """Everything one servo run needs."""

    world: Literal[WORLDS] = Field("mujoco", description="the world: simulated or over ROS")  # type: ignore[valid-type]
    scene: Literal[tuple(SCENES)] = Field("3dof-near", description="the servo scene")  # type: ignore[valid-type]
    seed: int = Field(0, ge=0, le=MAX_SEED, description="same seed, same run")
    target: list[float] | None = Field(
        None, description="goal features (u v [z] per camera); default: a random reachable one"
    )
    gui: bool = Field(False, description="pick the region and target in a window")
    realtime: bool = Field(False, description="pace the MuJoCo simulation to the wall clock")
    arm: ArmConfig = ArmConfig()
    cameras: CameraConfig = CameraConfig()
    tracker: TrackerConfig = TrackerConfig()
    jacobian: JacobianSection = JacobianSection()
    servo: ServoConfig = ServoConfig()
    safety: SafetyConfig = SafetyConfig()
    recording: RecordingConfig = RecordingConfig()
    ros: RosConfig = RosConfig()
    ros2: Ros2Config = Ros2Config()

    @model_validator(mode="after")
    def _consistent(self) -> RunConfig:
        """Cross-field checks; each names its field (a ParameterError keeps its message)."""
        arm = robot(self.arm.robot)
        if max(self.active_joints) > arm.dof:
            raise ParameterError(
                "arm.active_joints", self.active_joints, f"joints of the {arm.dof}-DOF {arm.name}"
            )
        if self.arm.start is not None:
            start = np.asarray(self.arm.start)
            if start.size != arm.dof:
                raise ParameterError("arm.start", self.arm.start, f"{arm.dof} joint angles")
            if np.any(start < arm.lower) or np.any(start > arm.upper):
                limits = f"{np.round(arm.lower, 2).tolist()} .. {np.round(arm.upper, 2).tolist()}"
                raise ParameterError("arm.start", self.arm.start, f"angles within {limits} rad")
        if self.target is not None:
            size = self.camera_count * (3 if self.depth else 2)
            if len(self.target) != size:
                raise ParameterError(
                    "target", self.target, f"{size} numbers (u v{' z' * self.depth} per camera)"
                )
            if min(self.target) < 0:
                raise ParameterError("target", self.target, "pixels and depths >= 0")
        limit = self.safety.max_step
        if self.servo.max_joint_step > limit:
            raise ParameterError(
                "servo.max_joint_step", self.servo.max_joint_step, f"<= safety.max_step ({limit})"
            )
        travel = self.jacobian.delta * (2 if self.jacobian.order == "central" else 1)
        if travel > limit:
            raise ParameterError(
                "jacobian.delta",
                self.jacobian.delta,
                f"exploration moves of at most safety.max_step ({limit} rad between samples; "
                f"{self.jacobian.order} differences move {travel:g})",
            )
        if self.jacobian.model_based and not (
            self.world == "geometric" or self.tracker.name == MARKER
        ):
            raise ParameterError(
                "jacobian.model_based", True, "the projected marker (a known model)"
            )
        if self.cameras.model == "perfect-3d" and (
            self.world != "geometric" or self.camera_count != 2 or self.depth
        ):
            raise ParameterError(
                "cameras.model", "perfect-3d", "the geometric world's two views, without depth"
            )
        self._ccd_consistent()
        self._taken()
        WORLD_MODULES[self.world].check(self)
        return self

    def _ccd_consistent(self) -> None:
        model = self.cameras.model
        if "ccd" in model and self.world != "geometric":
            raise ParameterError(
                "cameras.model", model, "pinhole with a rendered or real camera (ccd: geometric)"
            )
        if model == "pinhole+ccd" and self.camera_count != 2:
            raise ParameterError("cameras.count", self.camera_count, "2 with pinhole+ccd")
        if self.cameras.ccd != CcdConfig() and "ccd" not in model:
            raise ParameterError(
                "cameras.ccd", self.cameras.ccd.model_dump(), "none unless cameras.model has ccd"
            )

    def _taken(self) -> None:
        """A field the world does not take is refused unless it is at its default (it would be
        ignored there); tests/test_worlds.py walks every field through every world."""
        for path in self._not_taken():
            section, _, leaf = path.rpartition(".")
            owner = getattr(self, section) if section else self
            default, value = type(owner).model_fields[leaf].default, getattr(owner, leaf)
            if value != default:
                raise ParameterError(
                    path, value, f"its default ({default!r}): world {self.world} does not take it"
                )

    def _not_taken(self) -> list[str]:
        """The world's own list, and every section of another world."""
        own = WORLD_MODULES[self.world]
        others = {module.SECTION for module in WORLD_MODULES.values()} - {own.SECTION, None}
        sections = [
            f"{name}.{leaf}"
            for name in sorted(others)
            for leaf in type(getattr(self, name)).model_fields
        ]
        return own.not_taken(self) + sections

    @property
    def region(self) -> list[float] | None:
        """The region to track on a ROS world (None: the simulated system's pick or the GUI's)."""
        return self.ros2.region if self.world == "ros2" else self.ros.region

    @property
    def camera_count(self) -> int:
        return self.cameras.count or (2 if self.world == "geometric" else 1)

    @property
    def depth(self) -> bool:
        return self.cameras.depth if self.cameras.depth is not None else self.camera_count == 1

    @property
    def active_joints(self) -> list[int]:
        """Active joint numbers (from 1)."""
        if self.arm.active_joints is not None:
            return self.arm.active_joints
        return [j + 1 for j in scene(self.scene, self.arm.robot).active]

    def servo_scene(self) -> ServoScene:
        """The base scene with this config's robot, active joints, start and target ranges."""
        base = scene(self.scene, self.arm.robot)
        description = robot(self.arm.robot)
        active = tuple(j - 1 for j in self.active_joints)
        start = np.asarray(
            self.arm.start if self.arm.start is not None else base.start[: description.dof]
        )
        if self.arm.target_spread is None and active == base.active:
            ranges = base.target_ranges
        else:
            spread = self.arm.target_spread or 0.5
            lower, upper = np.asarray(description.lower), np.asarray(description.upper)
            ranges = tuple(
                (
                    float(max(lower[j], start[j] - spread)),
                    float(min(upper[j], start[j] + spread)),
                )
                for j in active
            )
        unchanged = (active, tuple(start), ranges, self.arm.robot) == (
            base.active,
            base.start[: description.dof],
            base.target_ranges,
            base.robot_name,
        )
        return dataclasses.replace(
            base,
            name=base.name if unchanged else f"{self.scene}-config",
            active=active,
            start=tuple(map(float, start)),
            target_ranges=ranges,
            robot_name=self.arm.robot,
        )


def parse_overrides(pairs: list[str]) -> dict[str, Any]:
    """``section.key=value`` pairs as a nested dict; values are read as TOML (strings may go
    unquoted): ``servo.alpha=0.3``, ``arm.active_joints=[2, 4]``, ``tracker.name=lmes``."""
    nested: dict[str, Any] = {}
    for pair in pairs:
        key, sep, text = pair.partition("=")
        *sections, leaf = names = key.strip().split(".")
        if not sep or not all(name.strip() for name in names):
            raise ConfigError([f"--set={pair!r} is invalid: expected section.key=value"])
        node = nested
        for section in sections:
            node = node.setdefault(section, {})
            if not isinstance(node, dict):
                raise ConfigError([f"--set={pair!r} is invalid: {section} is set to a value"])
        node[leaf] = _toml_value(key.strip(), text)
    return nested


def _toml_value(key: str, text: str) -> Any:
    """``text`` read as a TOML value (a bare word as the string itself)."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text
    except RecursionError:
        raise ConfigError([f"{key}={text[:20]!r}... is invalid: nested too deeply"]) from None


def merge(base: Mapping[str, Any], overrides: Mapping[str, Any]) -> dict[str, Any]:
    """``base`` with ``overrides`` applied, section by section."""
    out = dict(base)
    for key, value in overrides.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = merge(out[key], value)
        else:
            out[key] = value
    return out


def read_toml(path: Path) -> dict[str, Any]:
    """The TOML file at ``path``, or the shipped example of that name (:func:`examples.find`), as
    a dict (ConfigError when it is not a readable UTF-8 TOML file)."""
    path = examples.find(path)

    def problem(why: str) -> ConfigError:
        return ConfigError([f"config={str(path)!r} is invalid: {why}"])

    if not path.is_file():
        raise problem("not a file")
    if path.stat().st_size > MAX_CONFIG_BYTES:
        raise problem(f"larger than {MAX_CONFIG_BYTES // 1000} kB")
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise problem(f"unreadable ({exc.strerror})") from None
    except UnicodeDecodeError:
        raise problem("not UTF-8 text") from None
    except tomllib.TOMLDecodeError as exc:
        raise problem(f"not TOML ({exc})") from None
    except RecursionError:
        raise problem("nested too deeply") from None


def load_config(path: Path | None = None, overrides: Mapping[str, Any] | None = None) -> RunConfig:
    """Validate the TOML file at ``path`` (or the defaults) with ``overrides`` applied
    (ConfigError lists every problem)."""
    data = read_toml(path) if path is not None else {}
    return validated(RunConfig, **merge(data, overrides or {}))
