"""Initial visual-motor Jacobian by orthogonal exploratory motions (seed 3.4.1, eq. 3.6-3.7)."""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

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
