"""The UVS control law apart from the loop (as ViSP's ``vpServo::computeControlLaw()``).

:meth:`ControlLaw.step` turns the joints ``q``, the features ``y``, the Jacobian estimate ``J``
and the step's sub-goal into the joint step: ``J dq = target - y`` solved with the configured
solver on weighted rows (one unit, px) and the solvable joints only, then norm-clipped and kept
inside the joint limits. :meth:`ControlLaw.update` is the Broyden update of ``J`` from the
motion made and the feature change seen. Pure: no arm, clock, observers or I/O.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uvs.control.broyden import broyden_update
from uvs.control.config import ServoConfig
from uvs.control.solvers import solve
from uvs.features.layout import FeatureLayout
from uvs.protocols import JointLimits
from uvs.safety.limits import clip_norm, limit_step


@dataclass(frozen=True)
class Command:
    """One step of the law: the joint step to make (``dq``: clipped, inside the limits), what
    the solver asked for (``requested``; 0 for joints left out) and the condition number of
    the weighted Jacobian it solved with."""

    dq: np.ndarray
    requested: np.ndarray
    condition: float


def row_weights(layout: FeatureLayout, depth_weight: float) -> np.ndarray:
    """Pixel rows weigh 1, depth rows ``depth_weight`` (px per metre): the solve sees px."""
    weights = np.ones(layout.size)
    for s in layout.slots:
        if s.z is not None:
            weights[s.z] = depth_weight
    return weights


@dataclass(frozen=True)
class ControlLaw:
    """The law of ``config`` for joints with ``limits``; ``weights`` per feature row, ``used``
    the joints in the solve (a boolean mask; None: all)."""

    config: ServoConfig
    limits: JointLimits
    weights: np.ndarray
    used: np.ndarray | None = None

    def step(self, q: np.ndarray, y: np.ndarray, J: np.ndarray, target: np.ndarray) -> Command:
        """The joint step from ``q`` that ``J`` predicts brings ``y`` to ``target``."""
        cfg, weights = self.config, self.weights
        used = slice(None) if self.used is None else self.used
        solution = solve(
            (weights[:, None] * J)[:, used],
            weights * (target - y),
            cfg.solver,
            rcond=cfg.rcond,
            damping=cfg.damping,
        )
        requested = np.zeros(len(q))
        requested[used] = solution.dq
        dq = limit_step(q, clip_norm(requested, cfg.max_joint_step), self.limits)
        return Command(dq, requested, solution.condition)

    def update(self, J: np.ndarray, dq: np.ndarray, dy: np.ndarray) -> tuple[np.ndarray, bool]:
        """``J`` after the motion ``dq`` changed the features by ``dy`` (Broyden), and whether
        it was updated (not with ``update_jacobian`` off, nor for a vanishing ``dq``)."""
        if not self.config.update_jacobian:
            return J, False
        return broyden_update(J, dq, dy, self.config.alpha, self.config.epsilon)
