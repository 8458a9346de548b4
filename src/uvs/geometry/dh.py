"""Standard (Spong) Denavit-Hartenberg chains: forward kinematics, Jacobians, numerical IK."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from uvs.errors import ParameterError, finite_vector, positive
from uvs.geometry.transforms import _matrix


def dh_transform(a: float, alpha: float, d: float, theta: float) -> np.ndarray:
    """Link transform ``Rz(theta) Tz(d) Tx(a) Rx(alpha)``."""
    ct, st = np.cos(theta), np.sin(theta)
    ca, sa = np.cos(alpha), np.sin(alpha)
    return np.array(
        [
            [ct, -st * ca, st * sa, a * ct],
            [st, ct * ca, -ct * sa, a * st],
            [0.0, sa, ca, d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


@dataclass(frozen=True)
class DHLink:
    """One revolute link; the joint angle is ``theta = q + offset``."""

    a: float
    alpha: float
    d: float
    offset: float = 0.0

    def __post_init__(self) -> None:
        for name in ("a", "alpha", "d", "offset"):
            if not np.isfinite(getattr(self, name)):
                raise ParameterError(name, getattr(self, name), "a finite number")


@dataclass(frozen=True)
class IKResult:
    """Outcome of :meth:`DHChain.ik`.

    ``error`` is the final position error in metres, or the norm of the stacked position (m) and
    orientation (rad) errors when an orientation was requested.
    """

    q: np.ndarray
    success: bool
    error: float
    iterations: int
    message: str


def _rotation_error(R_target: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Axis-angle vector (world frame) of ``R_target R^T``: the rotation still to be applied."""
    E = R_target @ R.T
    w = 0.5 * np.array([E[2, 1] - E[1, 2], E[0, 2] - E[2, 0], E[1, 0] - E[0, 1]])
    s, c = np.linalg.norm(w), 0.5 * (np.trace(E) - 1.0)
    angle = np.arctan2(s, c)
    if s > 1e-6:
        return w * (angle / s)
    if c > 0:
        return w  # small angle: sin(angle) ~ angle
    # angle ~ pi: the axis is the dominant column of (E + I) / 2 = axis axis^T
    M = 0.5 * (E + np.eye(3))
    k = int(np.argmax(np.diag(M)))
    axis = M[:, k] / np.linalg.norm(M[:, k])
    return axis * angle


class DHChain:
    """Serial chain of revolute DH links between a fixed ``base`` and a ``tool`` transform."""

    def __init__(
        self,
        links: Sequence[DHLink],
        lower: Sequence[float] | np.ndarray,
        upper: Sequence[float] | np.ndarray,
        base: np.ndarray | None = None,
        tool: np.ndarray | None = None,
    ) -> None:
        self.links = tuple(links)
        if not self.links or not all(isinstance(link, DHLink) for link in self.links):
            raise ParameterError("links", links, "a non-empty sequence of DHLink")
        n = len(self.links)
        self._lower = finite_vector("lower", lower, n)
        self._upper = finite_vector("upper", upper, n)
        if np.any(self._lower > self._upper):
            raise ParameterError("upper", upper, f"values >= lower {self._lower}")
        self.base = np.eye(4) if base is None else _matrix("base", base, (4, 4))
        self.tool = np.eye(4) if tool is None else _matrix("tool", tool, (4, 4))

    @property
    def dof(self) -> int:
        """Number of joints."""
        return len(self.links)

    @property
    def lower(self) -> np.ndarray:
        """Lower joint limits (rad)."""
        return self._lower.copy()

    @property
    def upper(self) -> np.ndarray:
        """Upper joint limits (rad)."""
        return self._upper.copy()

    def frames(self, q: Sequence[float] | np.ndarray) -> np.ndarray:
        """Frames 0..dof in the world: ``frames[0] = base``, ``frames[i] = base A_1 ... A_i``."""
        q = finite_vector("q", q, self.dof)
        out = np.empty((self.dof + 1, 4, 4))
        out[0] = self.base
        for i, (link, qi) in enumerate(zip(self.links, q, strict=True)):
            out[i + 1] = out[i] @ dh_transform(link.a, link.alpha, link.d, qi + link.offset)
        return out

    def fk(self, q: Sequence[float] | np.ndarray) -> np.ndarray:
        """World pose of the tool frame."""
        return self.frames(q)[-1] @ self.tool

    def tool_position(self, q: Sequence[float] | np.ndarray) -> np.ndarray:
        """World position of the tool frame origin."""
        return self.fk(q)[:3, 3]

    def jacobian(self, q: Sequence[float] | np.ndarray) -> np.ndarray:
        """Geometric Jacobian (6, dof) of the tool origin: rows 0-2 linear, 3-5 angular velocity."""
        F = self.frames(q)
        p = (F[-1] @ self.tool)[:3, 3]
        z, o = F[:-1, :3, 2], F[:-1, :3, 3]
        return np.vstack([np.cross(z, p - o).T, z.T])

    def position_jacobian(self, q: Sequence[float] | np.ndarray) -> np.ndarray:
        """Linear-velocity rows (3, dof) of :meth:`jacobian`."""
        return self.jacobian(q)[:3]

    def _reach(self) -> float:
        """Upper bound (m) on the distance of the tool origin from the first joint axis origin."""
        links = sum(np.hypot(link.a, link.d) for link in self.links)
        return float(links + np.linalg.norm(self.tool[:3, 3]))

    def ik(
        self,
        target_position: Sequence[float] | np.ndarray,
        q0: Sequence[float] | np.ndarray,
        *,
        target_rotation: np.ndarray | None = None,
        joints: Sequence[int] | None = None,
        tol: float = 1e-6,
        max_iter: int = 200,
        damping: float = 1e-2,
        restarts: int = 0,
        rng: np.random.Generator | None = None,
    ) -> IKResult:
        """Levenberg-Marquardt (adaptive damped least squares) inverse kinematics.

        Only the joints in ``joints`` (default all) move; the others stay at their ``q0`` values.
        Every iterate is clamped into ``[lower, upper]`` (``q0`` included). If the first attempt
        fails, up to ``restarts`` more start from uniform random joint values drawn with ``rng``
        (default ``np.random.default_rng(0)``, for reproducibility). The best attempt is returned.
        """
        target = finite_vector("target_position", target_position, 3)
        q0 = finite_vector("q0", q0, self.dof)
        R_t = None
        if target_rotation is not None:
            R_t = _matrix("target_rotation", target_rotation, (3, 3))
            if not np.allclose(R_t @ R_t.T, np.eye(3), atol=1e-6) or np.linalg.det(R_t) < 0:
                raise ParameterError("target_rotation", target_rotation, "a rotation matrix")
        active = self._joint_indices(joints)
        tol = positive("tol", tol)
        damping = positive("damping", damping)
        if int(max_iter) != max_iter or max_iter < 1:
            raise ParameterError("max_iter", max_iter, "an integer >= 1")
        if int(restarts) != restarts or restarts < 0:
            raise ParameterError("restarts", restarts, "an integer >= 0")
        rng = np.random.default_rng(0) if rng is None else rng

        start = np.clip(q0, self._lower, self._upper)
        best = self._solve(target, R_t, start, active, tol, int(max_iter), damping)
        for _ in range(int(restarts)):
            if best[1] < tol:
                break
            start = np.clip(q0, self._lower, self._upper)
            start[active] = rng.uniform(self._lower[active], self._upper[active])
            attempt = self._solve(target, R_t, start, active, tol, int(max_iter), damping)
            if attempt[1] < best[1]:
                best = attempt
        q, err, iterations = best
        if err < tol:
            return IKResult(q, True, err, iterations, "converged")
        message = self._failure(target, q, active, err, iterations, R_t is not None)
        return IKResult(q, False, err, iterations, message)

    def _joint_indices(self, joints: Sequence[int] | None) -> np.ndarray:
        if joints is None:
            return np.arange(self.dof)
        idx = np.asarray(joints)
        ok = (
            idx.ndim == 1
            and idx.size > 0
            and np.issubdtype(idx.dtype, np.integer)
            and np.all((idx >= 0) & (idx < self.dof))
            and np.unique(idx).size == idx.size
        )
        if not ok:
            raise ParameterError("joints", joints, f"distinct joint indices in 0..{self.dof - 1}")
        return idx

    def _residual(self, q: np.ndarray, target: np.ndarray, R_t: np.ndarray | None) -> np.ndarray:
        T = self.fk(q)
        e = target - T[:3, 3]
        return e if R_t is None else np.concatenate([e, _rotation_error(R_t, T[:3, :3])])

    def _solve(
        self,
        target: np.ndarray,
        R_t: np.ndarray | None,
        q: np.ndarray,
        active: np.ndarray,
        tol: float,
        max_iter: int,
        damping: float,
    ) -> tuple[np.ndarray, float, int]:
        rows = 3 if R_t is None else 6
        e = self._residual(q, target, R_t)
        err = float(np.linalg.norm(e))
        lam = damping
        iterations = 0
        while err >= tol and iterations < max_iter and lam < 1e8:
            iterations += 1
            J = self.jacobian(q)[:rows, active]
            A = J.T @ J + lam**2 * np.eye(active.size)
            trial = q.copy()
            trial[active] += np.linalg.solve(A, J.T @ e)
            trial = np.clip(trial, self._lower, self._upper)
            e_new = self._residual(trial, target, R_t)
            err_new = float(np.linalg.norm(e_new))
            if err_new < err:
                q, e, err = trial, e_new, err_new
                lam = max(lam / 3.0, 1e-9)
            else:
                lam *= 4.0
        return q, err, iterations

    def _failure(
        self,
        target: np.ndarray,
        q: np.ndarray,
        active: np.ndarray,
        err: float,
        iterations: int,
        oriented: bool,
    ) -> str:
        unit = " (position m and orientation rad combined)" if oriented else " m"
        residual = f"residual {err:.3g}{unit} after {iterations} iterations"
        dist = float(np.linalg.norm(target - self.base[:3, 3]))
        if dist > self._reach():
            return (
                f"target {dist:.2f} m from base is out of reach (at most {self._reach():.2f} m): "
                f"{residual}"
            )
        q_act = q[active]
        at_limit = np.isclose(q_act, self._lower[active]) | np.isclose(q_act, self._upper[active])
        if np.any(at_limit):
            names = ", ".join(str(int(j)) for j in active[at_limit])
            return f"did not converge within joint limits (joints {names} at a limit): {residual}"
        return (
            "did not converge (local minimum, or target outside the moving joints' workspace): "
            f"{residual}"
        )
