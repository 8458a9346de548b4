"""Initial visual-motor Jacobian by orthogonal exploratory motions (seed 3.4.1, eq. 3.6-3.7)."""

from __future__ import annotations

import logging

import numpy as np

from uvs.errors import ParameterError, positive
from uvs.protocols import Arm, FeatureSource

log = logging.getLogger(__name__)


class DegenerateJacobianError(RuntimeError):
    """An exploratory motion barely moved the tracked point: the initial Jacobian is singular."""

    def __init__(self, joints: list[str], norms: np.ndarray, jacobian: np.ndarray):
        self.joints, self.norms, self.jacobian = joints, norms, jacobian
        super().__init__(
            f"moving {', '.join(joints)} barely moves the tracked point "
            f"(column norm {', '.join(f'{n:.3g}' for n in norms)}): the initial Jacobian is "
            "near singular. Change the initial configuration so that each active joint moves "
            "the tracked point on its own (e.g. hand not straight above the shoulder)."
        )


def explore_jacobian(
    arm: Arm, source: FeatureSource, delta: float = 0.15, min_relative_norm: float = 0.02
) -> np.ndarray:
    """Move each active joint +delta and -delta from the start, most distal first.

    Column j is the central difference (y(+delta) - y(-delta)) / (2 delta); the arm returns to
    the start after each joint. Raises :class:`DegenerateJacobianError` naming every joint whose
    column norm is below ``min_relative_norm`` times the largest, and ParameterError when an
    exploratory position would leave the joint limits (before anything moves).
    """
    delta = positive("delta", delta)
    q0 = arm.joint_positions()
    lower, upper = arm.limits.lower, arm.limits.upper
    outside = [
        arm.joint_names[j]
        for j in range(len(q0))
        if q0[j] - delta < lower[j] or q0[j] + delta > upper[j]
    ]
    if outside:
        raise ParameterError(
            "delta", delta, f"exploration inside the joint limits (fails for {', '.join(outside)})"
        )
    J = np.zeros((source.size, len(q0)))
    for j in reversed(range(len(q0))):
        samples = []
        for sign in (1.0, -1.0):
            q = q0.copy()
            q[j] += sign * delta
            arm.move_to(q)
            samples.append(source.measure())
        arm.move_to(q0)
        J[:, j] = (samples[0] - samples[1]) / (2 * delta)
        log.debug("exploratory column %s: %s", arm.joint_names[j], J[:, j])
    norms = np.linalg.norm(J, axis=0)
    weak = np.flatnonzero(norms < min_relative_norm * max(float(norms.max()), 1e-12))
    if weak.size or not np.any(norms):
        bad = weak if weak.size else np.arange(len(q0))
        raise DegenerateJacobianError([arm.joint_names[j] for j in bad], norms[bad], J)
    return J
