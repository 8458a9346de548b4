"""No path around the supervisor: arm drivers are commanded only through ``uvs.safety.SafeArm``.

The static check reads every call of ``move_to``/``command_velocity`` in ``src/uvs`` and admits
only the supervisor, the loop and the dynamics excitation on a supervised arm, and the simulated
robots' own sides (a node or world driving the model it simulates). The behavioural tests drive
``uvs dynamics collect --source ros``'s excitation (:mod:`uvs.dynamics.supervised`) on a
simulated WAM and compare what reached the driver with what the supervisor passed.
"""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest

from uvs.clock import SimClock
from uvs.dynamics.excitation import fourier_trajectory, gaussian_setpoints
from uvs.dynamics.supervised import drive_setpoints, stream_fourier
from uvs.robots import ActiveSubset
from uvs.robots.wam import wam7
from uvs.safety import SafeArm, SafetyConfig, SafetyFault
from uvs.sim.geometric import SimArm

SRC = Path(__file__).resolve().parents[1] / "src"
COMMANDS = ("move_to", "command_velocity")

# (module, outermost function or class, receiver) -> why the call is no way around the supervisor
ALLOWED = {
    ("uvs/safety/arm.py", "SafeArm", "self._driver"): "the supervisor itself",
    ("uvs/control/servo.py", "Servo", "self.arm"): "the loop's SafeArm (checked below)",
    ("uvs/control/jacobian.py", "explore_jacobian", "arm"): "given the loop's SafeArm (below)",
    ("uvs/dynamics/supervised.py", "drive_setpoints", "arm"): "a SafeArm (tested below)",
    ("uvs/dynamics/supervised.py", "stream_fourier", "arm"): "a SafeArm (tested below)",
    ("uvs/experiments/faults.py", "FaultyArm", "self.driver"): "a driver under SafeArm",
    ("uvs/features/pace.py", "PacedArm", "self.arm"): "a driver (ArmDriver's calls) under SafeArm",
    # the simulated robots' own sides: each drives the model it simulates
    ("uvs/ros/sim_wam_node.py", "SimWamNode", "self.arm"): "the simulated wam_node",
    ("uvs/ros2/sim.py", "SimControl", "self.arm"): "the simulated ros2_control",
    ("uvs/sim/mujoco/world.py", "MujocoArm", "self.controller"): "the MuJoCo driver",
    ("uvs/dynamics/recording.py", "record_setpoints", "wam.controller"): "the MuJoCo plant",
    ("uvs/dynamics/recording.py", "record_fourier", "ctrl"): "the MuJoCo plant",
    ("uvs/dynamics/feedforward.py", "tracking_error", "ctrl"): "the MuJoCo plant",
    ("uvs/cli/sim.py", "record", "world.arm"): "uvs sim record: the MuJoCo world, no real arm",
}


def _calls(names: tuple[str, ...]) -> list[tuple[str, str, str, ast.Call]]:
    """Every call ``receiver.name(...)`` in src/uvs: (module, its outermost function or class,
    receiver, call)."""
    found = []

    def walk(node: ast.AST, module: str, scope: tuple[str, ...]) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
                walk(child, module, (*scope, child.name))
                continue
            func = getattr(child, "func", None)
            if isinstance(child, ast.Call) and isinstance(func, ast.Attribute | ast.Name):
                name = func.attr if isinstance(func, ast.Attribute) else func.id
                if name in names:
                    receiver = ast.unparse(func.value) if isinstance(func, ast.Attribute) else ""
                    found.append((module, scope[0] if scope else "", receiver, child))
            walk(child, module, scope)

    for path in sorted((SRC / "uvs").rglob("*.py")):
        walk(ast.parse(path.read_text()), path.relative_to(SRC).as_posix(), ())
    return found


def test_arm_commands_are_issued_only_where_the_supervisor_allows() -> None:
    calls = {(m, f, r) for m, f, r, _ in _calls(COMMANDS)}
    assert calls - ALLOWED.keys() == set(), "command the arm through uvs.safety.SafeArm"
    assert ALLOWED.keys() - calls == set(), "a stale entry: remove it"


def test_the_loop_supervises_the_arm_it_explores_and_servos_with() -> None:
    servo = ast.parse((SRC / "uvs/control/servo.py").read_text())
    wraps = [
        node
        for node in ast.walk(servo)
        if isinstance(node, ast.Assign)
        and ast.unparse(node.targets[0]) == "self.arm"
        and ast.unparse(node.value).startswith("SafeArm.around(")
    ]
    assert len(wraps) == 1
    assigned = [
        node
        for node in ast.walk(servo)
        if isinstance(node, ast.Assign | ast.AugAssign | ast.AnnAssign)
        and "self.arm"
        in [ast.unparse(t) for t in getattr(node, "targets", [])]
        + [ast.unparse(getattr(node, "target", node))]
    ]
    assert assigned == wraps  # nothing replaces it later
    explorations = [c for m, _, _, c in _calls(("explore_jacobian",))]
    assert [ast.unparse(c.args[0]) for c in explorations] == ["self.arm"]


class Logged:
    """A simulated WAM driver that logs every command it receives, with the position then."""

    def __init__(self, arm: SimArm):
        self.arm, self.log = arm, []

    def __getattr__(self, name: str):
        return getattr(self.arm, name)

    def move_to(self, q: np.ndarray, blocking: bool = True) -> None:
        self.log.append(("move", np.array(q, float), self.arm.joint_positions()))
        self.arm.move_to(q, blocking)

    def command_velocity(self, qdot: np.ndarray) -> None:
        self.log.append(("velocity", np.array(qdot, float), self.arm.joint_positions()))
        self.arm.command_velocity(qdot)

    def stop(self) -> None:
        self.log.append(("stop", None, self.arm.joint_positions()))
        self.arm.stop()


def _supervised(config: SafetyConfig | None = None) -> tuple[SafeArm, Logged]:
    robot = wam7()
    home = np.zeros(robot.dof)
    driver = Logged(SimArm(ActiveSubset(robot, range(robot.dof), locked=home), home, SimClock()))
    return SafeArm(driver, config), driver


def _passed(arm: SafeArm, kind: str) -> list[np.ndarray]:
    return [c.value for c in arm.commands if c.kind == kind]


def test_setpoints_reach_the_arm_only_as_supervised_steps() -> None:
    arm, driver = _supervised(SafetyConfig(max_step=0.3))
    points = gaussian_setpoints(wam7(), np.random.default_rng(3), 4, spread=0.5)
    moves = drive_setpoints(arm, points)
    sent = [(value, at) for kind, value, at in driver.log if kind == "move"]
    assert len(sent) == moves == len(_passed(arm, "move"))
    for (value, at), passed in zip(sent, _passed(arm, "move"), strict=True):
        np.testing.assert_array_equal(value, passed)  # what reached the driver was passed
        assert np.linalg.norm(value - at) <= 0.3  # from the position the arm was at
    far = np.linalg.norm(np.diff(np.vstack([np.zeros(7), points]), axis=0), axis=1)
    assert moves >= np.sum(np.ceil(far / 0.3)) > len(points)  # the far ones took several
    ends = [v for v, _ in sent if any(np.array_equal(v, p) for p in points)]
    assert len(ends) == len(points)  # each set-point reached exactly
    np.testing.assert_allclose(arm.joint_positions(), points[-1])
    assert driver.log[-1][0] == "stop"


def test_a_setpoint_outside_the_limits_never_reaches_the_driver() -> None:
    arm, driver = _supervised()
    bad = np.zeros(7)
    bad[1] = wam7().upper[1] + 0.2
    with pytest.raises(SafetyFault, match="outside its limits"):
        drive_setpoints(arm, [np.full(7, 0.1), bad])
    assert not any(kind == "move" and v[1] > wam7().upper[1] for kind, v, _ in driver.log)
    assert driver.log[-1][0] == "stop" and arm.refused >= 1


def test_fourier_streaming_passes_the_supervisor_and_follows_the_trajectory() -> None:
    arm, driver = _supervised()
    traj = fourier_trajectory(wam7(), np.random.default_rng(1))
    sent = stream_fourier(arm, traj, 3.0, rate=50.0)
    velocities = [v for kind, v, _ in driver.log if kind == "velocity"]
    assert len(velocities) == sent == len(_passed(arm, "velocity")) == pytest.approx(150, abs=2)
    for value, passed in zip(velocities, _passed(arm, "velocity"), strict=True):
        np.testing.assert_array_equal(value, passed)
        assert np.all(np.abs(value) <= arm.limits.velocity + 1e-12)
    assert [c.kind for c in arm.commands].count("expired") == 0  # each came before the last ran out
    # the arm is on the trajectory (the series evaluated on its own), well inside the speeds
    end = traj.position(3.0)[0]
    assert np.max(np.abs(arm.joint_positions() - end)) < 0.05
    assert driver.log[-1][0] == "stop"
