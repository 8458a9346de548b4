"""Features from vision on rendered frames: tracked centre and depth against the model's truth,
and the runs that end cleanly when the camera or the tracker fails."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from conftest import needs

from uvs.clock import SENSING
from uvs.control.records import Outcome
from uvs.control.servo import Servo, ServoConfig
from uvs.features.depth import region_depth
from uvs.features.task import Task
from uvs.features.tracked import CameraFeed, TrackedFeatures
from uvs.protocols import FeatureLost, Frame
from uvs.runs.build import auto_task, build, build_world
from uvs.runs.config import RunConfig
from uvs.sim.mujoco._gl import render_problem
from uvs.sim.mujoco.picking import point_sensor
from uvs.tracking import make_tracker

needs_render = needs(render_problem())


def test_region_depth_is_the_median_inside_the_region():
    depth = np.full((40, 60), np.nan, np.float32)
    depth[10:30, 20:40] = np.arange(400, dtype=np.float32).reshape(20, 20) / 100.0
    corners = np.array([[22.0, 12.0], [35.0, 12.0], [35.0, 25.0], [22.0, 25.0]])
    mask = np.zeros(depth.shape, np.uint8)
    cv2.fillConvexPoly(mask, corners.astype(np.int32), 1)
    expected = np.nanmedian(depth[mask.astype(bool)])
    assert region_depth(depth, corners) == pytest.approx(expected)
    # a point: the window around it; NaNs are skipped, all-NaN gives NaN
    assert region_depth(depth, np.array([[20.0, 10.0]]), radius=1) == pytest.approx(
        np.nanmedian(depth[9:12, 19:22])
    )
    assert np.isnan(region_depth(depth, np.array([[5.0, 5.0]])))


def test_region_depth_leaves_out_an_occluder_in_front_of_where_the_target_is_seen():
    """A target on a slanted plane (1.50-1.56 m) with a pipe at 1.30 m over 60 % of it: with
    the points where the tracker saw the target, the median is the target's pixels' (the pipe
    left out), not the pipe's."""
    depth = np.tile(np.linspace(1.5, 1.56, 60, dtype=np.float32), (40, 1))
    depth[16:, :] = 1.3  # the pipe, over the region's lower rows
    corners = np.array([[10.0, 0.0], [50.0, 0.0], [50.0, 39.0], [10.0, 39.0]])
    assert region_depth(depth, corners) == pytest.approx(1.3)
    seen = np.array([[20.0, 5.0], [40.0, 10.0]])  # above the pipe
    expected = np.median(depth[:16, 10:51])
    assert region_depth(depth, corners, seen=seen) == pytest.approx(expected, abs=1e-6)
    # a matching cell's centre may land on the pipe's edge: one seen point of many there (or on
    # no depth) is not where the target is
    edge = np.vstack([np.column_stack([np.arange(11, 50, 4.0), np.full(10, 8.0)]), [[30, 20]]])
    assert region_depth(depth, corners, seen=edge) == pytest.approx(expected, abs=1e-6)
    # a hand just in front of the target (1 cm) counts as the target, like any other pixel
    depth[16:, :] = 1.49
    assert region_depth(depth, corners, seen=seen) == pytest.approx(1.49)


class Failing:
    """A real camera that fails once ``failed`` is set: unplugged (``read`` raises) or with the
    lights out (black frames: the tracker cannot follow)."""

    def __init__(self, camera, how: str):
        self.camera, self.intrinsics, self.how, self.failed = camera, camera.intrinsics, how, False

    def read(self) -> Frame:
        if self.failed and self.how == "unplugged":
            raise RuntimeError("USB device disconnected")
        frame = self.camera.read()
        if self.failed:
            return Frame(np.zeros_like(frame.rgb), frame.depth, frame.stamp, frame.intrinsics)
        return frame


def _tracked_world(seed: int = 0, how: str | None = None):
    world = build_world(RunConfig(seed=seed))
    task, tool_point = auto_task(world, seed)
    camera = world.camera("center")
    camera = camera if how is None else Failing(camera, how)
    tracked = TrackedFeatures([camera.intrinsics], [make_tracker("esm")], depth=True)
    feed = CameraFeed([camera], [tracked])
    tracked.initialize(feed.read(), task.regions)
    world.clock.subscribe(feed, SENSING)
    return world, tracked, point_sensor(world, tool_point, depth=True), task, camera


@needs_render
def test_tracked_centre_and_depth_follow_the_true_face_centre():
    world, tracked, truth, _, _ = _tracked_world()
    try:
        for dq in ([0.0, 0.0, 0.0], [0.15, -0.1, 0.2]):
            world.arm.move_to(world.arm.joint_positions() + np.array(dq))
            world.clock.sleep(0.3)  # settle; the trackers ran on every frame of the move
            y, y_true = tracked.measure(), truth.true_features(world.arm.joint_positions())
            assert np.linalg.norm(y[:2] - y_true[:2]) < 1.0  # px
            assert abs(y[2] - y_true[2]) < 0.01  # m: the face's median depth vs its centre's
    finally:
        world.close()


@needs_render
@pytest.mark.parametrize(
    ("how", "reason"),
    [
        ("unplugged", "camera 0 stopped delivering frames"),
        ("lights out", "camera 0: the tracker lost its target"),
    ],
)
def test_failing_vision_ends_the_servo_with_the_reason_and_the_arm_stopped(how, reason):
    world, tracked, _, task, camera = _tracked_world(how=how)

    class FailAtStep3:
        def on_step(self, record) -> None:
            camera.failed = record.step >= 3

    try:
        servo = Servo(world.arm, tracked, tracked.layout, ServoConfig(), [FailAtStep3()])
        result = servo.run(task.goal)  # explores, then servos
        assert result.outcome is Outcome.FEATURES_LOST and reason in result.reason, result.reason
        assert result.steps <= 4  # ended in the sub-reach after the failure
        world.clock.sleep(0.5)
        np.testing.assert_allclose(world.arm.joint_velocities(), 0.0, atol=1e-3)
        with pytest.raises(FeatureLost, match=reason):
            tracked.measure()
    finally:
        world.close()


@needs_render
def test_target_regions_become_a_tracked_goal_source():
    """A selection with a target region (here a patch of the static floor): the run's goal is
    measured by its own trackers, at the region's centre and depth."""
    config = RunConfig()
    world = build_world(config)
    auto, _ = auto_task(world, 0)
    patch = np.array([[80.0, 380.0], [120.0, 380.0], [120.0, 420.0], [80.0, 420.0]])
    try:
        run = build(config, world, Task(auto.regions, auto.goal, [patch]))
        world.clock.sleep(0.2)
        frame = world.camera("center").read()
        goal = run.target.measure()
        np.testing.assert_allclose(goal[:2], [100.0, 400.0], atol=0.5)
        assert goal[2] == pytest.approx(region_depth(frame.depth, patch), abs=0.01)
    finally:
        world.close()


class _Listener:
    def __init__(self) -> None:
        self.seen: list[tuple[int, float, bool]] = []

    def __call__(self, camera: int, frame: Frame, state) -> None:
        self.seen.append((camera, frame.stamp, state.ok))


@needs_render
def test_pushed_frames_are_tracked_once_each_and_listeners_see_them():
    """Every new frame pushed is tracked and shown to the listeners once; a frame pushed
    again (the same stamp) is not; the latest state is what ``measure`` reports."""
    world, tracked, truth, _, camera = _tracked_world()
    listener = _Listener()
    tracked.subscribe(listener)
    try:
        world.clock.sleep(0.5)  # 15 frames at 30 Hz of simulated time
        stamps = [stamp for _, stamp, _ in listener.seen]
        assert len(stamps) == len(set(stamps)) and 14 <= len(stamps) <= 16
        frame, state = tracked.latest(0)
        tracked.push(0, frame)  # the same frame again: ignored
        assert len(listener.seen) == len(stamps) and frame.stamp == stamps[-1]
        np.testing.assert_allclose(tracked.measure()[:2], state.center)
    finally:
        world.close()
