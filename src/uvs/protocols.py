"""The seams between packages: small typed protocols every backend implements.

Joint vectors at the ``Arm`` seam are in *active-joint space*: one entry per active joint, in the
order of ``Arm.active_joints``; the other joints stay locked where the backend holds them.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

from uvs.clock import PHYSICS
from uvs.geometry.camera import Intrinsics


@dataclass(frozen=True)
class JointLimits:
    """Position limits (rad) and speed limits (rad/s) of the active joints."""

    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray

    def contains(self, q: np.ndarray, tol: float = 1e-9) -> bool:
        return bool(np.all(q >= self.lower - tol) and np.all(q <= self.upper + tol))


@runtime_checkable
class Clock(Protocol):
    """Simulation time or wall time; everything that waits or stamps takes one."""

    def now(self) -> float: ...

    def sleep(self, seconds: float) -> None: ...


@runtime_checkable
class TickingClock(Clock, Protocol):
    """Simulated time (:class:`uvs.clock.SimClock`): it moves only by ``tick``, which calls every
    subscribed ``step(period)`` once, stage by stage (``uvs.clock``'s PHYSICS, SENSING,
    OBSERVING); ``sleep`` ticks."""

    period: float

    def tick(self) -> None: ...

    def subscribe(self, step: Callable[[float], None], stage: int = PHYSICS) -> None: ...


@runtime_checkable
class ArmDriver(Protocol):
    """What an arm backend implements (the simulated arms, the ROS clients).

    A velocity command is followed until the next command or ``stop``. Only the safety layer
    (:class:`uvs.safety.SafeArm`) commands a driver; the control code sees an :class:`Arm`.
    """

    dof: int
    active_joints: tuple[int, ...]
    joint_names: tuple[str, ...]
    limits: JointLimits
    clock: Clock

    def joint_positions(self) -> np.ndarray: ...

    def move_to(self, q: np.ndarray, blocking: bool = True) -> None: ...

    def command_velocity(self, qdot: np.ndarray) -> None: ...

    def stop(self) -> None: ...


@runtime_checkable
class Arm(Protocol):
    """A supervised arm with position and velocity control of its active joints.

    Every velocity command carries its duration: the arm is stopped when it expires.
    """

    dof: int
    active_joints: tuple[int, ...]
    joint_names: tuple[str, ...]
    limits: JointLimits
    clock: Clock

    def joint_positions(self) -> np.ndarray: ...

    def move_to(self, q: np.ndarray, blocking: bool = True) -> None: ...

    def command_velocity(self, qdot: np.ndarray, duration: float) -> None: ...

    def stop(self) -> None: ...


class FeatureLost(RuntimeError):
    """A feature source cannot measure: a tracker lost its target or a camera stopped."""


@runtime_checkable
class FeatureSource(Protocol):
    """Produces the feature vector ``y`` (stacked image coordinates, optionally depths).

    ``measure`` raises :class:`FeatureLost` when it cannot; the servo then stops the arm.
    """

    size: int

    def measure(self) -> np.ndarray: ...


@dataclass(frozen=True)
class Frame:
    """One camera frame: the same type for simulated, RealSense, webcam and ROS cameras."""

    rgb: np.ndarray  # (H, W, 3) uint8, RGB order
    depth: (
        np.ndarray | None
    )  # (H, W) float32 metres aligned to rgb, NaN where invalid; None: no depth
    stamp: float  # seconds on the producing camera's clock
    intrinsics: Intrinsics


@runtime_checkable
class Camera(Protocol):
    """A source of frames."""

    intrinsics: Intrinsics

    def read(self) -> Frame: ...


TRACK_STATUSES = ("tracking", "lost", "redetected")


@dataclass(frozen=True)
class TrackState:
    """What a tracker reports each frame.

    On a lost frame (``ok`` False) ``corners`` and ``center`` are the LAST GOOD pose (where the
    target was last seen), never the rejected estimate, and ``reason`` says why the frame was
    flagged. A tracker keeps taking frames while lost: ``update`` returns ``ok`` False until the
    target is found again, then ``ok`` True with ``status`` "redetected" on that one frame.
    ``status`` defaults to "tracking" or "lost" from ``ok``.
    """

    corners: np.ndarray  # (4, 2) float pixels, or (1, 2) for a point tracker
    center: np.ndarray  # (2,) the region's centre, see tracking.regions (the servo's feature)
    ok: bool  # False when the tracker has lost the target
    score: float  # appearance similarity (higher is better; tracker-specific scale)
    status: str = ""  # "tracking" | "lost" | "redetected" (re-acquired on this frame)
    reason: str = ""  # why the frame was flagged (empty when ok)
    # (K, 2) pixels where the target's own appearance was matched on this frame, e.g. beside an
    # occluder (None: the tracker does not know; the whole region)
    seen: np.ndarray | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        if not self.status:
            object.__setattr__(self, "status", "tracking" if self.ok else "lost")
        if self.status not in TRACK_STATUSES or (self.status == "lost") == self.ok:
            raise ValueError(f"status {self.status!r} with ok={self.ok}")


@runtime_checkable
class Tracker(Protocol):
    """Tracks a point or a 4-corner region through frames."""

    def initialize(self, frame: Frame, region: np.ndarray) -> None: ...

    def update(self, frame: Frame) -> TrackState: ...

    def reinitialize(self, frame: Frame, region: np.ndarray) -> None:
        """Continue from ``region`` (a point or 4 corners), the target's pose in ``frame`` (e.g.
        re-detected, or ground truth), keeping the template taken by ``initialize``: the next
        ``update`` starts there; nothing new is learned about the target's appearance."""
        ...


@runtime_checkable
class Layout(Protocol):
    """How the feature vector is stacked (:class:`uvs.features.layout.FeatureLayout`): what the
    loop needs of it."""

    size: int
    has_depth: bool

    def image_error(self, e: np.ndarray) -> float: ...

    def depth_error(self, e: np.ndarray) -> float | None: ...

    def check_target(self, target: np.ndarray, name: str = "target") -> np.ndarray: ...


@runtime_checkable
class TrackedFrames(Protocol):
    """Frames as they are tracked (:class:`uvs.features.tracked.TrackedFeatures`): each listener
    gets ``(camera, frame, state)``; ``latest`` is camera's newest pair (None before any)."""

    def subscribe(self, listener: Callable[[int, Frame, TrackState], None]) -> None: ...

    def latest(self, camera: int = 0) -> tuple[Frame, TrackState] | None: ...


@runtime_checkable
class Session(Protocol):
    """What a built world hands the loop (``uvs.runs.worlds``): the arm to drive (the loop wraps
    it in :class:`uvs.safety.SafeArm`), the source of ``y`` and its layout, the goal (``target``:
    a tracked target the goal follows, or None), the clock the loop waits on, the tracked frames
    (None without images), and ``close``, which releases all of it."""

    arm: ArmDriver
    source: FeatureSource
    layout: Layout
    goal: np.ndarray
    target: FeatureSource | None
    clock: Clock
    tracked: TrackedFrames | None

    def close(self) -> None: ...
