"""Safety limits applied to every command before it reaches an arm."""

from __future__ import annotations

import numpy as np

from uvs.protocols import JointLimits


def clip_velocity(qdot: np.ndarray, max_norm: float, joint_limits: np.ndarray) -> np.ndarray:
    """Rescale ``qdot`` (direction kept) so its norm is <= ``max_norm`` and no joint is too fast."""
    scale = 1.0
    norm = float(np.linalg.norm(qdot))
    if norm > max_norm:
        scale = max_norm / norm
    over = np.abs(qdot) * scale / joint_limits
    if np.max(over, initial=0.0) > 1.0:
        scale /= float(np.max(over))
    return qdot * scale


def limit_step(
    q: np.ndarray, dq: np.ndarray, limits: JointLimits, margin: float = 0.02
) -> np.ndarray:
    """Shorten ``dq`` (direction kept) so ``q + dq`` stays ``margin`` rad inside the limits."""
    lower, upper = limits.lower + margin, limits.upper - margin
    scale = 1.0
    for qi, di, lo, hi in zip(q, dq, lower, upper, strict=True):
        room = (hi - qi) if di > 0 else (lo - qi)
        if di != 0 and room / di < scale:
            scale = max(0.0, room / di)
    return dq * scale
