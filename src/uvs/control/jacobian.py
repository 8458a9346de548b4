"""Initial visual-motor Jacobian by orthogonal exploratory motions (seed 3.4.1, eq. 3.6-3.7)."""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from uvs.control.records import ExploreRecord
from uvs.errors import ParameterError
from uvs.protocols import Arm, FeatureSource

log = logging.getLogger(__name__)


class DegenerateJacobianError(RuntimeError):
    """No active joint moves the tracked point: the run cannot go on."""

    def __init__(self, joints: list[str], norms: np.ndarray, jacobian: np.ndarray) -> None:
        self.joints, self.norms, self.jacobian = joints, norms, jacobian
        super().__init__(
            f"no active joint moves the tracked point ({', '.join(joints)}: column norm "
            f"{', '.join(f'{n:.3g}' for n in norms)}). Change the initial configuration or the "
            "active joints so that at least one joint moves the tracked point."
        )


class JacobianConfig(BaseModel):
    """How the initial Jacobian is estimated."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    delta: float = Field(0.15, gt=0, le=0.5, description="exploratory motion per joint (rad)")
    order: Literal["central", "forward"] = Field(
        "central", description="central: +-delta per joint (eq. 3.6); forward: +delta only"
    )
    min_relative_norm: float = Field(
        0.02, gt=0, lt=1, description="a column weaker than this times the largest is degenerate"
    )
    weak_relative_norm: float = Field(
        0.1,
        gt=0,
        lt=1,
        description="a kept column weaker than this times the largest is named at exploration, "
        "with what to do (the run may stall along it)",
    )

    @model_validator(mode="after")
    def _ordered(self) -> JacobianConfig:
        if self.weak_relative_norm < self.min_relative_norm:
            raise ParameterError(
                "jacobian.weak_relative_norm",
                self.weak_relative_norm,
                f">= jacobian.min_relative_norm ({self.min_relative_norm})",
            )
        return self


def check_room(q0: np.ndarray, arm: Arm, config: JacobianConfig) -> None:
    """ParameterError when an exploratory position from ``q0`` would leave the joint limits."""
    delta, lower, upper = config.delta, arm.limits.lower, arm.limits.upper
    outside = [
        arm.joint_names[j]
        for j in range(len(q0))
        if q0[j] - delta < lower[j] or q0[j] + delta > upper[j]
    ]
    if outside:
        raise ParameterError(
            "delta", delta, f"exploration inside the joint limits (fails for {', '.join(outside)})"
        )


def explore_jacobian(
    arm: Arm,
    source: FeatureSource,
    config: JacobianConfig | None = None,
    check: Callable[[], None] | None = None,
    on_motion: Callable[[ExploreRecord], None] | None = None,
) -> np.ndarray:
    """Move each active joint +delta (and -delta) from the start, most distal first.

    Column j is the central difference (y(+delta) - y(-delta)) / (2 delta), or with ``order =
    "forward"`` (y(+delta) - y(0)) / delta; the arm returns to the start after each joint.
    Raises ParameterError when an exploratory position would leave the joint limits (before
    anything moves). ``check`` is called before each offset motion (the loop's: it holds while
    the run is paused and raises to stop it). Joints that barely move the features are found
    by :func:`weak_joints`. ``on_motion`` is told every motion (an
    :class:`~uvs.control.records.ExploreRecord`) before the arm moves.
    """
    cfg = config or JacobianConfig()
    delta = cfg.delta
    q0 = arm.joint_positions()
    check_room(q0, arm, cfg)
    signs = (1.0, -1.0) if cfg.order == "central" else (1.0,)
    y0 = None if cfg.order == "central" else source.measure()
    J = np.zeros((source.size, len(q0)))
    total = len(q0) * (len(signs) + 1)  # each joint's offsets and its return to the start
    done = 0

    def move(j: int, offset: float) -> None:
        nonlocal done
        q = q0.copy()
        q[j] += offset
        done += 1
        if on_motion is not None:
            on_motion(ExploreRecord(done, total, arm.joint_names[j], offset, q))
        arm.move_to(q)

    for j in reversed(range(len(q0))):
        samples = []
        for sign in signs:
            if check is not None:
                check()
            move(j, sign * delta)
            samples.append(source.measure())
        move(j, 0.0)
        if cfg.order == "central":
            J[:, j] = (samples[0] - samples[1]) / (2 * delta)
        else:
            J[:, j] = (samples[0] - y0) / delta
        log.debug("exploratory column %s: %s", arm.joint_names[j], J[:, j])
    return J


def weak_joints(J: np.ndarray, min_relative_norm: float) -> np.ndarray:
    """Indices of the columns of ``J`` weaker than ``min_relative_norm`` times the largest
    (joints that barely move the features); every column when all are zero."""
    norms = np.linalg.norm(J, axis=0)
    largest = float(norms.max(initial=0.0))
    if largest <= 0:
        return np.arange(J.shape[1])
    return np.flatnonzero(norms < min_relative_norm * largest)


def solvable_joints(
    J: np.ndarray, names: Sequence[str], min_relative_norm: float
) -> np.ndarray | None:
    """The joints (a boolean mask; None: all of them) whose columns of ``J`` move the features.

    The weak ones (:func:`weak_joints`) are reported and left out; :class:`DegenerateJacobianError`
    when none is left."""
    weak = weak_joints(J, min_relative_norm)
    if weak.size == 0:
        return None
    weak_names = [names[j] for j in weak]
    norms = np.linalg.norm(J, axis=0)
    if weak.size == J.shape[1]:
        raise DegenerateJacobianError(weak_names, norms, J)
    log.warning(
        "%s barely move the tracked point (column norm %s of %.3g): left out of the solve",
        ", ".join(weak_names),
        ", ".join(f"{norms[j]:.3g}" for j in weak),
        norms.max(),
    )
    used = np.ones(J.shape[1], bool)
    used[weak] = False
    return used


def weak_joint_warning(J: np.ndarray, names: Sequence[str], config: JacobianConfig) -> str | None:
    """What to tell the user when joints kept in the solve barely move the features: columns
    of ``J`` under ``config.weak_relative_norm`` times the largest (and over
    ``min_relative_norm``: weaker ones are left out). The servo can hardly correct the error
    along such a joint and may stall (seed 4.2: the hand above the shoulder, J1's column a few %
    of J2's, the run short of its goal until the step budget). None when every kept column is
    strong enough, or when the other joints make up for the weak ones (a redundant arm's wrist
    joint near the tracked point is no dead end)."""
    norms = np.linalg.norm(J, axis=0)
    strongest = int(np.argmax(norms))
    if norms[strongest] <= 0:
        return None
    share = norms / norms[strongest]
    low, high = config.min_relative_norm, config.weak_relative_norm
    weak = [j for j in range(len(norms)) if low <= share[j] < high]
    if not weak:
        return None
    if _made_up(J[:, share >= low], J[:, share >= high], low, high):
        return None
    joints = ", ".join(names[j] for j in weak)
    shares = ", ".join(f"{100 * share[j]:.0f} %" for j in weak)
    moves = "barely moves" if len(weak) == 1 else "barely move"
    return (
        f"{joints} {moves} the tracked point: exploratory column {shares} of the strongest "
        f"({names[strongest]}'s), so the servo can hardly correct the error along it and may "
        "stall. The point is near the joint's axis (or moves along the line of sight): start "
        f"where turning {joints} moves it, e.g. with the elbow bent so that the hand is not "
        f"above the shoulder, or leave {joints} out of arm.active_joints."
    )


def _made_up(kept: np.ndarray, strong: np.ndarray, low: float, high: float) -> bool:
    """Whether the strong columns alone span what all kept columns span: as many singular values
    over ``low`` of the largest (the task's rank: two views of a point have 4 rows, rank 3), the
    smallest of them over ``high`` of it."""
    every = np.linalg.svd(kept, compute_uv=False)
    rank = int(np.sum(every > low * every[0]))
    alone = np.linalg.svd(strong, compute_uv=False)
    return alone.size >= rank and alone[rank - 1] >= high * every[0]
