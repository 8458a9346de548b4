"""A robot as data (DH table, limits, home, inertia, gains, and the rest of its record:
:mod:`uvs.robots.record`) and a subset of its joints."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from uvs.errors import ParameterError, finite_vector
from uvs.geometry import DHChain, DHLink, dh_transform, homogeneous
from uvs.robots.record import JointDynamics, Ros2Preset, SceneMapping


@dataclass(frozen=True)
class LinkInertia:
    """Mass (kg), centre of mass in the link's DH frame (m), diagonal inertia about it (kg m^2)."""

    mass: float
    com: tuple[float, float, float]
    inertia: tuple[float, float, float]


def rod_inertia(link: DHLink, mass: float, radius: float, com=None) -> LinkInertia:  # noqa: ANN001
    """An approximate inertia: ``mass`` at ``com`` (default: the middle of the link's DH segment,
    in its frame ``i``) with the isotropic inertia of a rod of the segment's length and
    ``radius`` (its largest principal moment), for arms whose vendors publish no tensors."""
    length = float(np.hypot(link.a, link.d))
    if com is None:  # frame i-1's origin in frame i is (-a, -d sin alpha, -d cos alpha)
        com = (-link.a / 2, -link.d * np.sin(link.alpha) / 2, -link.d * np.cos(link.alpha) / 2)
    moment = mass * (3 * radius**2 + length**2) / 12
    return LinkInertia(mass, tuple(float(c) for c in com), (moment,) * 3)


@dataclass(frozen=True)
class PIDGains:
    """Per-joint PID gains and torque limits (N m) of a joint controller."""

    kp: tuple[float, ...]
    ki: tuple[float, ...]
    kd: tuple[float, ...]
    torque_limits: tuple[float, ...] = ()


@dataclass(frozen=True)
class RobotDescription:
    """Everything the library knows about a serial arm, as plain data: its record (one file
    per arm in ``uvs.robots``; ``uvs.robots._template`` shows every field)."""

    name: str
    links: tuple[DHLink, ...]
    lower: tuple[float, ...]
    upper: tuple[float, ...]
    home: tuple[float, ...]
    velocity_limits: tuple[float, ...]
    tool_offset: float = 0.0  # tool frame along the last joint's z axis (m)
    inertia: tuple[LinkInertia, ...] = ()
    position_gains: PIDGains | None = None
    velocity_gains: PIDGains | None = None
    joint_names: tuple[str, ...] = field(default=())
    mount: DHLink | None = None  # a fixed DH row between the base and joint 1 (Kinova's B row)
    dynamics: JointDynamics | None = None  # the MuJoCo model's joint dynamics
    scenes: SceneMapping | None = None  # how the servo scenes start on this arm
    ros2: tuple[Ros2Preset, ...] = ()  # its ROS 2 drivers' names; the first is the default

    @property
    def dof(self) -> int:
        return len(self.links)

    @property
    def names(self) -> tuple[str, ...]:
        return self.joint_names or tuple(f"J{i + 1}" for i in range(self.dof))

    def need(self, entry: str) -> Any:
        """The record's ``entry``; a ParameterError naming the arm and the entry if it has none."""
        value = getattr(self, entry)
        if value is None or value == ():
            raise ParameterError(
                f"{self.name}.{entry}", value, f"the {self.name} record's {entry} (uvs.robots)"
            )
        return value

    def chain(self, base: np.ndarray | None = None) -> DHChain:
        """The kinematic chain, with the tool frame at ``tool_offset`` along the last z axis."""
        tool = homogeneous(t=(0.0, 0.0, self.tool_offset))
        if self.mount is not None:
            m = self.mount
            base = (np.eye(4) if base is None else base) @ dh_transform(m.a, m.alpha, m.d, m.offset)
        return DHChain(self.links, self.lower, self.upper, base=base, tool=tool)

    def joint_index(self, name_or_number: str | int) -> int:
        """0-based index of a joint given as a name ("J2") or a 1-based number (2)."""
        if isinstance(name_or_number, str) and name_or_number in self.names:
            return self.names.index(name_or_number)
        if isinstance(name_or_number, int) and 1 <= name_or_number <= self.dof:
            return name_or_number - 1
        raise ParameterError(
            "joint", name_or_number, f"a joint number 1..{self.dof} or a name in {self.names}"
        )


def from_modified_dh(
    rows: Sequence[tuple[float, float, float, float]], flange: tuple[float, float, float]
) -> tuple[tuple[DHLink, ...], DHLink | None, float]:
    """Standard DH links, mount and tool offset of a modified (Craig) DH table.

    ``rows`` are ``(a_{i-1}, alpha_{i-1}, d_i, theta_offset_i)`` per joint, ``flange`` the
    fixed row ``(a_n, alpha_n, d_flange)``. Craig's product ``Rx(alpha_{i-1}) Tx(a_{i-1})
    Rz(theta_i) Tz(d_i)`` regroups into standard links ``Rz(theta_i) Tz(d_i) Tx(a_i)
    Rx(alpha_i)`` (the x-axis factors commute): each standard link takes its ``a, alpha`` from
    the next row, the first row's go to the mount and the flange's ``d`` to the tool.
    """
    after = [(a, alpha) for a, alpha, _, _ in rows[1:]] + [flange[:2]]
    links = tuple(
        DHLink(a=a, alpha=alpha, d=d, offset=offset)
        for (_, _, d, offset), (a, alpha) in zip(rows, after, strict=True)
    )
    a0, alpha0 = rows[0][:2]
    mount = DHLink(a=a0, alpha=alpha0, d=0.0) if (a0 or alpha0) else None
    return links, mount, float(flange[2])


class ActiveSubset:
    """Some joints of a robot active, the others locked at given values.

    Joint vectors of length ``len(active)`` are in active-joint space; ``expand`` turns them into
    full joint vectors.
    """

    def __init__(
        self,
        robot: RobotDescription,
        active: Sequence[int],
        locked: Sequence[float] | None = None,
        marker: Sequence[float] = (0.0, 0.0, 0.0),
        base: np.ndarray | None = None,
    ) -> None:
        active = tuple(int(i) for i in active)
        if (
            not active
            or len(set(active)) != len(active)
            or not all(0 <= i < robot.dof for i in active)
        ):
            raise ParameterError(
                "active_joints", active, f"distinct joint indices in 0..{robot.dof - 1}"
            )
        self.robot = robot
        self.active = active
        self.locked = finite_vector("locked", robot.home if locked is None else locked, robot.dof)
        self.marker = finite_vector("marker", marker, 3)
        self.chain = robot.chain(base)
        self.lower = np.asarray(robot.lower, float)[list(active)]
        self.upper = np.asarray(robot.upper, float)[list(active)]
        self.velocity_limits = np.asarray(robot.velocity_limits, float)[list(active)]
        self.names = tuple(robot.names[i] for i in active)

    @property
    def dof(self) -> int:
        return len(self.active)

    def expand(self, q: np.ndarray) -> np.ndarray:
        """Full joint vector: locked values with the active entries replaced by ``q``."""
        full = self.locked.copy()
        full[list(self.active)] = q
        return full

    def reduce(self, q_full: np.ndarray) -> np.ndarray:
        return np.asarray(q_full, float)[list(self.active)]

    def marker_position(self, q: np.ndarray) -> np.ndarray:
        """World position of the tracked marker (fixed in the tool frame)."""
        T = self.chain.fk(self.expand(q))
        return T[:3, :3] @ self.marker + T[:3, 3]

    def marker_jacobian(self, q: np.ndarray) -> np.ndarray:
        """d(marker position)/dq for the active joints, (3, dof)."""
        full = self.expand(q)
        J = self.chain.jacobian(full)
        T = self.chain.fk(full)
        r = T[:3, :3] @ self.marker
        # v_marker = v_tool + w x r  =>  J_marker = J_v - [r]x J_w
        skew = np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])
        return (J[:3] - skew @ J[3:])[:, list(self.active)]
