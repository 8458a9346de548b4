"""Broyden rank-one update of the visual-motor Jacobian (seed 3.4.1, eq. 3.8)."""

from __future__ import annotations

import numpy as np

from uvs.errors import ParameterError, finite_vector, in_range, positive


def broyden_update(
    J: np.ndarray,
    dq: np.ndarray,
    dy: np.ndarray,
    alpha: float = 0.5,
    eps: float = 0.01,
    min_step: float = 1e-6,
) -> tuple[np.ndarray, bool]:
    """Return ``(J + alpha (dy - J dq) dq^T / (dq^T dq + eps), True)``.

    ``J`` (m x n) is the previous estimate, ``dq`` the joint step (n) and ``dy`` the observed
    feature change (m). When ``||dq|| < min_step`` the step carries no information and
    ``(copy of J, False)`` is returned.
    """
    J = np.array(J, dtype=float)
    if J.ndim != 2 or 0 in J.shape:
        raise ParameterError("J", J, f"a non-empty 2-D matrix, got shape {J.shape}")
    if not np.all(np.isfinite(J)):
        raise ParameterError("J", J, "finite numbers (no NaN or inf)")
    m, n = J.shape
    dq = finite_vector("dq", dq, n)
    dy = finite_vector("dy", dy, m)
    alpha = in_range("alpha", alpha, 0.0, 1.0, low_open=True)
    eps = positive("eps", eps)
    if not (np.isfinite(min_step) and min_step >= 0):
        raise ParameterError("min_step", min_step, "a finite number >= 0")

    if np.linalg.norm(dq) < min_step:
        return J, False
    residual = dy - J @ dq
    return J + alpha * np.outer(residual, dq) / (dq @ dq + eps), True
