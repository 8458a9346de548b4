"""The joint-state bookkeeping both ROS arm clients share (uvs.hardware.joint_states): active-joint
vectors expanded to the full arm, and a state's age on the wall clock."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest

from uvs.errors import ParameterError, StaleData
from uvs.hardware.joint_states import ActiveJoints, LatestJointState
from uvs.hardware.messages import Refusals
from uvs.robots import wam7


def test_active_joint_vectors_expand_to_the_full_arm_around_the_locked_joints() -> None:
    robot = wam7()
    joints = ActiveJoints(robot, (0, 3))
    assert joints.names == (robot.names[0], robot.names[3])
    np.testing.assert_array_equal(joints.limits.lower, np.asarray(robot.lower)[[0, 3]])
    locked = np.arange(7, dtype=float) * 0.1
    q = np.array([0.2, 1.5])
    full = joints.target(q, locked)
    expected = locked.copy()
    expected[[0, 3]] = q
    np.testing.assert_array_equal(full, expected)
    np.testing.assert_array_equal(joints.of(full), q)
    np.testing.assert_array_equal(locked, np.arange(7) * 0.1)  # the base is not changed


def test_bad_active_joints_and_targets_are_refused() -> None:
    robot = wam7()
    for bad in ((), (7,), (-1,)):
        with pytest.raises(ParameterError, match="active_joints"):
            ActiveJoints(robot, bad)
    joints = ActiveJoints(robot, (0, 1))
    locked = np.zeros(7)
    with pytest.raises(ParameterError, match="q"):
        joints.target(np.array([robot.upper[0] + 0.1, 0.0]), locked)
    with pytest.raises(ParameterError, match="q"):
        joints.target(np.array([np.nan, 0.0]), locked)
    with pytest.raises(ParameterError, match="q"):
        joints.target(np.zeros(3), locked)


def test_a_velocity_is_clipped_to_the_limits_and_zero_on_the_other_joints() -> None:
    robot = wam7()
    joints = ActiveJoints(robot, (1, 2))
    limit = np.asarray(robot.velocity_limits)[[1, 2]]
    full = joints.velocity(np.array([10 * limit[0], -0.5 * limit[1]]))
    expected = np.zeros(7)
    expected[[1, 2]] = [limit[0], -0.5 * limit[1]]
    np.testing.assert_allclose(full, expected)
    with pytest.raises(ParameterError, match="qdot"):
        joints.velocity(np.array([np.inf, 0.0]))


def test_names_come_from_the_driver_when_given() -> None:
    names = [f"left_j{i}" for i in range(7)]
    assert ActiveJoints(wam7(), (2, 5), names).names == ("left_j2", "left_j5")


def test_a_state_older_than_stale_after_is_stale_naming_the_topic_and_refusal() -> None:
    refused = Refusals("/wam/joint_states")
    states = LatestJointState("/wam/joint_states", 0.5, refused, threading.Lock())
    missing = states.missing("within 1 s")
    assert isinstance(missing, StaleData)
    assert "no usable /wam/joint_states within 1 s" in str(missing)
    q = np.arange(7.0)
    with states.lock:
        states.put(q, None, arrived=time.monotonic() - 0.2)
    assert states.missing("within 1 s") is None
    np.testing.assert_array_equal(states.positions(), q)
    assert states.positions() is not states.reading.q  # a copy
    with states.lock:
        states.put(q, None, arrived=time.monotonic() - 0.8)  # the age counts from the arrival
        assert states.age() >= 0.8
    refused("NaN in position")
    old = r"/wam/joint_states are 0\.\d\d s old \(limit 0.5 s\)"
    with pytest.raises(StaleData, match=old) as e:
        states.positions()
    assert "NaN in position" in str(e.value)


def test_a_take_runs_before_every_age_so_a_waiting_state_counts() -> None:
    taken = []
    lock = threading.Lock()

    def take() -> None:  # as ROS 2's polled subscription: the newest message when asked
        taken.append(True)
        states.put(np.zeros(3), np.ones(3), stamp=4.0)

    states = LatestJointState("joint_states", 1.0, Refusals("joint_states"), lock, take)
    assert states.missing("now") is None and taken
    assert states.reading.stamp == 4.0
    with lock:
        assert states.stale() is None
    with pytest.raises(ParameterError, match="stale_after"):
        LatestJointState("joint_states", 0.0, Refusals("joint_states"), lock)
