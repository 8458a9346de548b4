"""The rigid-body inverse-dynamics regressor of a DH arm: ``tau = Y(q, qdot, qddot) pi``.

Inverse dynamics is linear in each link's ten standard inertial parameters, expressed in its DH
frame ``i`` about the frame's origin: ``pi_i = (m, m c_x, m c_y, m c_z, Ixx, Ixy, Ixz, Iyy, Iyz,
Izz)``. The regressor follows from Newton-Euler, vectorised over samples (no per-sample Python):

- forward: angular velocity/acceleration and the linear acceleration of each frame origin
  (gravity entering as an upward base acceleration), in world coordinates;
- each link's force and moment about its origin are ``F_i pi_i`` and ``N_i pi_i`` with
  ``f = m a + alpha x mc + omega x (omega x mc)``, ``n = I alpha + omega x I omega + mc x a``
  (computed in frame ``i`` and rotated to the world);
- joint ``k`` carries the wrench of every link ``i >= k`` about its axis:
  ``Y[k, i] = z_{k-1}^T N_i + (z_{k-1} x (o_i - o_{k-1}))^T F_i``.

``tests/test_dynamics_models.py`` checks ``Y pi`` against MuJoCo's ``mj_inverse`` on the model
built from the same description.
"""

from __future__ import annotations

import numpy as np

from uvs.robots import RobotDescription

GRAVITY = 9.81
PARAMETERS_PER_LINK = 10


def _skew(v: np.ndarray) -> np.ndarray:
    """(..., 3) -> (..., 3, 3) cross-product matrices."""
    z = np.zeros(v.shape[:-1])
    x, y, w = v[..., 0], v[..., 1], v[..., 2]
    return np.stack(
        [np.stack([z, -w, y], -1), np.stack([w, z, -x], -1), np.stack([-y, x, z], -1)], -2
    )


def _inertia_map(w: np.ndarray) -> np.ndarray:
    """(..., 3) -> (..., 3, 6) with ``I w = L(w) (Ixx, Ixy, Ixz, Iyy, Iyz, Izz)``."""
    z = np.zeros(w.shape[:-1])
    x, y, v = w[..., 0], w[..., 1], w[..., 2]
    rows = ([x, y, v, z, z, z], [z, x, z, y, v, z], [z, z, x, z, y, v])
    return np.stack([np.stack(r, -1) for r in rows], -2)


def _bmm(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Batched small matrix product (einsum beats matmul's loop on 3 x 3 blocks)."""
    return np.einsum("nij,njk->nik", a, b)


def _frames(robot: RobotDescription, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World rotations (N, n+1, 3, 3) and origins (N, n+1, 3) of DH frames 0..n."""
    n = q.shape[0]
    R, o = [np.broadcast_to(np.eye(3), (n, 3, 3))], [np.zeros((n, 3))]
    for i, link in enumerate(robot.links):
        th = q[:, i] + link.offset
        c, s = np.cos(th), np.sin(th)
        ca, sa = np.cos(link.alpha), np.sin(link.alpha)
        local = np.zeros((n, 3, 3))
        local[:, 0] = np.stack([c, -s * ca, s * sa], -1)
        local[:, 1] = np.stack([s, c * ca, -c * sa], -1)
        local[:, 2] = (0.0, sa, ca)
        step = np.stack([link.a * c, link.a * s, np.full(n, link.d)], -1)
        o.append(o[-1] + np.einsum("nij,nj->ni", R[-1], step))
        R.append(_bmm(R[-1], local))
    return np.stack(R, 1), np.stack(o, 1)


def rigid_body_regressor(
    robot: RobotDescription, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray
) -> np.ndarray:
    """``Y`` of shape (N, dof, 10 dof) for (N, dof) joint positions, velocities, accelerations."""
    n, dof = q.shape
    R, o = _frames(robot, q)
    z = R[..., 2]  # z[:, i] is the axis of joint i + 1
    w, dw = np.zeros((n, 3)), np.zeros((n, 3))
    acc = np.broadcast_to(np.array([0.0, 0.0, GRAVITY]), (n, 3))
    Y = np.zeros((n, dof, PARAMETERS_PER_LINK * dof))
    for i in range(dof):
        axis = z[:, i]
        dw = dw + axis * qdd[:, i, None] + np.cross(w, axis) * qd[:, i, None]
        w = w + axis * qd[:, i, None]
        r = o[:, i + 1] - o[:, i]
        acc = acc + np.cross(dw, r) + np.cross(w, np.cross(w, r))
        Rt = np.swapaxes(R[:, i + 1], 1, 2)
        wl, dwl, al = (np.einsum("nij,nj->ni", Rt, v) for v in (w, dw, acc))
        Sw = _skew(wl)
        F = np.zeros((n, 3, PARAMETERS_PER_LINK))
        F[:, :, 0] = al
        F[:, :, 1:4] = _skew(dwl) + _bmm(Sw, Sw)
        N = np.zeros((n, 3, PARAMETERS_PER_LINK))
        N[:, :, 1:4] = -_skew(al)
        N[:, :, 4:] = _inertia_map(dwl) + _bmm(Sw, _inertia_map(wl))
        F, N = _bmm(R[:, i + 1], F), _bmm(R[:, i + 1], N)
        cols = slice(PARAMETERS_PER_LINK * i, PARAMETERS_PER_LINK * (i + 1))
        axes = z[:, : i + 1]
        levers = np.cross(axes, o[:, i + 1, None] - o[:, : i + 1])
        Y[:, : i + 1, cols] = _bmm(axes, N) + _bmm(levers, F)
    return Y


def nominal_parameters(robot: RobotDescription) -> np.ndarray:
    """The description's inertial parameters as ``pi`` (10 dof): inertia moved to the origin."""
    out = []
    for link in robot.inertia:
        m, c = link.mass, np.asarray(link.com)
        inertia = np.diag(link.inertia) + m * (c @ c * np.eye(3) - np.outer(c, c))
        out += [m, *(m * c), *inertia[0], *inertia[1, 1:], inertia[2, 2]]
    return np.asarray(out)
