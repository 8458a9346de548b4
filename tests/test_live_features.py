"""uvs.features.live on a camera whose frames, stamps and clock the test controls: measurements
come from frames stamped after the call, every frame is tracked in order, a tracker far behind
skips ahead and counts it, and a camera or tracker that stops is a clear failure."""

from __future__ import annotations

import logging
import threading
import time

import numpy as np
import pytest

from uvs.features.live import LiveFeatures, StaleFrames, stamp_age
from uvs.geometry import Intrinsics
from uvs.protocols import FeatureLost, Frame, TrackState

INTRINSICS = Intrinsics(100.0, 100.0, 1.5, 1.5, 4, 4)
WAIT = 10.0  # s: a generous bound for what must happen (no test depends on how fast)


class Camera:
    """A live camera on a clock the test sets (``time``); :meth:`push` hands listeners frame
    ``n`` (its pixels are ``n``) stamped ``stamp``; ``asked`` is set when a thread other than the
    tracker's reads the clock (a measurement has taken its call time)."""

    topic = "/test/color/image_raw"

    def __init__(self, stale_after: float = 1.0):
        self.intrinsics, self.stale_after, self.time = INTRINSICS, stale_after, 0.0
        self.listeners: list = []
        self.newest: Frame | None = None
        self.asked = threading.Event()

    def now(self) -> float:
        if threading.current_thread().name != "uvs-tracking":
            self.asked.set()
        return self.time

    def check(self) -> None:
        stamp_age(self, self.newest.stamp)

    def read(self) -> Frame:
        self.check()
        return self.newest

    def push(self, n: int, stamp: float) -> None:
        self.newest = Frame(np.full((4, 4, 3), n, np.uint8), None, stamp, INTRINSICS)
        for listener in list(self.listeners):
            listener(self.newest)


class Tracker:
    """A point tracker whose point is (n, n) on frame n; it notes every n it sees after the
    first, and with ``gate`` it waits for the gate on each of those (a busy tracker)."""

    def __init__(self, gate: threading.Event | None = None):
        self.seen: list[int] = []
        self.gate, self.entered = gate, threading.Event()

    def initialize(self, frame: Frame, region: np.ndarray) -> None:
        self.first = int(frame.rgb[0, 0, 0])

    reinitialize = initialize

    def update(self, frame: Frame) -> TrackState:
        n = int(frame.rgb[0, 0, 0])
        if n != self.first:
            self.entered.set()
            if self.gate is not None:
                assert self.gate.wait(WAIT)
            self.seen.append(n)
        point = np.array([[n, n]], float)
        return TrackState(point, point[0], True, 1.0)


def _until(condition, timeout: float = WAIT) -> bool:
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.005)
    return True


@pytest.fixture
def started():
    """A camera with frame 0 at t = 0 and live features started on it."""
    made = []

    def start(tracker: Tracker | None = None, **kwargs) -> tuple[Camera, Tracker, LiveFeatures]:
        camera, tracker = Camera(**kwargs), tracker or Tracker()
        camera.push(0, 0.0)
        features = LiveFeatures(camera, tracker, depth=False)
        features.start(np.array([1.0, 1.0]))
        made.append(features)
        return camera, tracker, features

    yield start
    for features in made:
        features.close()


class Measuring:
    """``features.measure()`` in a thread; ``result`` is its value or exception."""

    def __init__(self, features: LiveFeatures):
        self.result: object = None
        self.done = threading.Event()
        features.camera.asked.clear()
        threading.Thread(target=self._run, args=(features,), daemon=True).start()
        assert features.camera.asked.wait(WAIT)  # it took the clock's time as its call

    def _run(self, features: LiveFeatures) -> None:
        try:
            self.result = features.measure()
        except Exception as exc:
            self.result = exc
        self.done.set()


def test_measure_returns_a_frame_stamped_after_the_call(started) -> None:
    """Frame 1 is tracked before the call: measure waits (however long) for frame 2, stamped
    after the call, and returns its point."""
    camera, tracker, features = started()
    camera.time = 0.1
    camera.push(1, 0.1)
    assert _until(lambda: tracker.seen == [1])
    camera.time = 0.2  # the call: frame 1 was taken before it
    measuring = Measuring(features)
    assert not measuring.done.wait(0.3)  # still waiting: nothing stamped after 0.2 yet
    camera.push(2, 0.2)  # stamped at the call, not after it
    assert not measuring.done.wait(0.3)
    camera.time = 0.25
    camera.push(3, 0.25)
    assert measuring.done.wait(WAIT)
    np.testing.assert_array_equal(measuring.result, [3.0, 3.0])


def test_a_tracker_behind_is_waited_for_and_tracks_every_frame_in_order(started) -> None:
    """A busy tracker with 0.2 s of frames queued (under ``max_backlog``) tracks all of them in
    order; measure waits for it to reach a frame after the call."""
    gate = threading.Event()
    camera, tracker, features = started(Tracker(gate))
    camera.time = 0.01
    camera.push(1, 0.01)
    assert tracker.entered.wait(WAIT)  # busy on frame 1
    for n in range(2, 22):  # 0.2 s of frames at 100 Hz
        camera.time = n * 0.01
        camera.push(n, n * 0.01)
    camera.time = 0.205  # the call: frame 21 (0.21) is the first after it
    measuring = Measuring(features)
    assert not measuring.done.wait(0.2)
    gate.set()
    assert measuring.done.wait(WAIT)
    np.testing.assert_array_equal(measuring.result, [21.0, 21.0])
    assert tracker.seen == list(range(1, 22))
    report = features.report()
    assert report["frames_received"] == 21 and report["frames_tracked"] == 21
    assert report["frames_skipped"] == 0


def test_a_tracker_far_behind_skips_to_the_newest_frame_and_says_so(
    started,
    caplog: pytest.LogCaptureFixture,
) -> None:
    """1 s of frames queued behind a busy tracker (over the 0.25 s ``max_backlog``): it goes on
    with the newest, counts the 98 it left out and warns once."""
    gate = threading.Event()
    camera, tracker, features = started(Tracker(gate))
    camera.time = 0.01
    camera.push(1, 0.01)
    assert tracker.entered.wait(WAIT)
    for n in range(2, 101):
        camera.time = n * 0.01
        camera.push(n, n * 0.01)
    with caplog.at_level(logging.WARNING, "uvs.features.live"):
        gate.set()
        assert _until(lambda: features.report()["frames_tracked"] == 2)
        camera.time = 1.01
        camera.push(101, 1.01)
        assert _until(lambda: features.report()["frames_tracked"] == 3)
    assert tracker.seen == [1, 100, 101]
    report = features.report()
    assert report["frames_received"] == 101 and report["frames_skipped"] == 98
    warnings = [r.getMessage() for r in caplog.records if "skipped" in r.getMessage()]
    assert len(warnings) == 1 and "skipped 98 frames" in warnings[0], warnings


def test_report_gives_the_lag_from_stamp_to_tracked(started) -> None:
    """Frames that reach the tracker 0.05 s and 0.15 s after their stamps (camera clock)."""
    camera, tracker, features = started()
    for n, lag in ((1, 0.05), (2, 0.05), (3, 0.15)):
        camera.time = n + lag
        camera.push(n, float(n))
        assert _until(lambda n=n: features.report()["frames_tracked"] == n)
    report = features.report()
    assert report["lag_median"] == pytest.approx(0.05) and report["lag_max"] == pytest.approx(0.15)


def test_a_camera_that_stops_is_stale_by_the_stamp(started) -> None:
    """No frame since the one stamped 0: measure fails once the clock is ``stale_after`` past
    that stamp, naming the age."""
    camera, _tracker, features = started(stale_after=0.5)
    camera.time = 0.3
    measuring = Measuring(features)
    assert not measuring.done.wait(0.3)  # 0.3 s old: within the limit, still waiting
    camera.time = 0.55
    assert measuring.done.wait(WAIT)
    assert isinstance(measuring.result, StaleFrames)
    assert "is 0.55 s old (limit 0.5 s)" in str(measuring.result)


def test_a_tracker_that_cannot_reach_a_frame_after_the_call_is_lost(started) -> None:
    """Fresh frames keep coming but the tracker is stuck: once the clock is ``stale_after``
    past the call, measure fails (FeatureLost), naming the tracker's lag."""
    gate = threading.Event()
    camera, tracker, features = started(Tracker(gate), stale_after=0.5)
    camera.time = 0.01
    camera.push(1, 0.01)
    assert tracker.entered.wait(WAIT)
    camera.time = 0.1
    measuring = Measuring(features)
    camera.time = 0.7
    camera.push(2, 0.7)  # fresh: the camera is alive
    assert measuring.done.wait(WAIT)
    gate.set()
    assert type(measuring.result) is FeatureLost
    assert "the tracker is 0.70 s behind" in str(measuring.result)


def test_a_clock_that_stands_still_ends_the_wait(started) -> None:
    """No frame and a clock that never moves (a simulation that hung): measure gives up after
    ``timeout`` s of wall time."""
    camera, _tracker, features = started()
    features.timeout = 0.2
    camera.time = 0.1
    with pytest.raises(FeatureLost, match="or 0.2 s of wall time"):
        features.measure()


def test_a_failing_tracker_ends_the_features_with_its_reason(started) -> None:
    class Failing(Tracker):
        def update(self, frame: Frame) -> TrackState:
            if frame.stamp > 0:
                raise RuntimeError("boom")
            return super().update(frame)

    camera, _tracker, features = started(Failing())
    camera.time = 0.1
    camera.push(1, 0.1)
    with pytest.raises(FeatureLost, match="the tracker failed: RuntimeError: boom"):
        features.measure()


def test_close_leaves_the_camera_and_ends_the_thread(started) -> None:
    camera, _tracker, features = started()
    features.close()
    assert camera.listeners == []
    assert not features._thread.is_alive()


def test_peak_motion_is_the_largest_step_between_tracked_frames(started) -> None:
    camera, _tracker, features = started()
    for n in (1, 2, 5, 6):  # point (n, n): steps of 1, 3 and 1 px in u and in v
        camera.time = n * 0.01
        camera.push(n, n * 0.01)
    assert _until(lambda: features.report()["frames_tracked"] == 4)
    assert features.peak_motion() == pytest.approx(3 * np.sqrt(2))
    assert features.peak_motion() == 0.0  # since the last call


# pacing


def test_the_governor_slows_a_motion_to_half_the_trackers_reach() -> None:
    """A joint whose motion at speed s moves the target 120 s px per frame: its first motion
    goes at ``first`` (12 px/frame, over an 8 px reach), every later one at 4 px/frame; a joint
    that barely moves the target speeds up at most twofold per motion, up to ``highest``."""
    from uvs.features.pace import Governor

    governor = Governor(reach=8.0, first=0.1, highest=0.8)
    px = []
    for _ in range(4):
        speed = governor.speed((0,))
        px.append(120.0 * speed)
        governor.observe((0,), speed, px[-1])
    assert px[0] == pytest.approx(12.0) and px[1:] == pytest.approx([4.0] * 3)
    speeds = []
    for _ in range(5):
        speeds.append(governor.speed((2,)))
        governor.observe((2,), speeds[-1], 0.1)
    assert speeds == pytest.approx([0.1, 0.2, 0.4, 0.8, 0.8])
    # joints 1 and 3 together: as slow as the slower alone, until they have moved together
    assert governor.speed((2, 0)) == pytest.approx(0.1 / 3)


def test_a_paced_arm_times_each_motion_by_what_the_tracker_saw_of_the_last() -> None:
    from uvs.features.pace import Governor, PacedArm
    from uvs.protocols import JointLimits

    class Driver:
        limits = JointLimits(np.full(2, -3.0), np.full(2, 3.0), np.array([2.0, 1.0]))

        def __init__(self) -> None:
            self.speed, self.q, self.moves, self.velocities = 0.5, np.zeros(2), [], []

        def joint_positions(self) -> np.ndarray:
            return self.q.copy()

        def move_to(self, q: np.ndarray, blocking: bool = True) -> None:
            self.moves.append(self.speed)
            self.q = np.asarray(q, float)

        def command_velocity(self, qdot: np.ndarray) -> None:
            self.velocities.append(qdot)

    peaks = iter([0.0, 16.0, 0.0, 0.0, 0.0])  # before each motion: what the tracker saw since
    driver = Driver()
    arm = PacedArm(driver, Governor(reach=8.0, first=0.1), lambda: next(peaks))
    arm.move_to(np.array([0.1, 0.0]))  # joint 1's first motion
    arm.move_to(np.array([0.0, 0.0]))  # it made 16 px per frame at 0.1: a quarter of that
    arm.move_to(np.array([0.0, 0.2]))  # joint 2's first motion
    assert driver.moves == pytest.approx([0.1, 0.025, 0.1])
    assert arm.limits is driver.limits  # the driver's, through the wrapper
    # a velocity command passes as it is (the supervisor's record is what the driver gets)
    arm.command_velocity(np.array([1.0, 0.05]))
    np.testing.assert_allclose(driver.velocities[-1], [1.0, 0.05])
    # joint 2's first motion showed no motion: twice as fast next (0.2); joint 1's second
    # neither (0.05); both together go as the slower
    arm.move_to(np.array([0.0, 0.0]))
    arm.move_to(np.array([0.1, 0.1]))
    assert driver.moves[3:] == pytest.approx([0.2, 0.05])


def test_colour_and_depth_images_pair_into_frames_in_order() -> None:
    """Whichever of a colour and its depth image (stamps within 20 ms) comes second completes
    the frame; a colour image whose depth never came (a newer depth is here) is dropped."""
    from uvs.hardware.pairing import FramePairing

    frames = []
    pairing = FramePairing(lambda stamp, rgb, depth: frames.append((stamp, rgb, depth)))
    pairing.color(1.0, "c1")
    pairing.depth(1.01, "d1")  # depth second
    pairing.depth(2.0, "d2")
    pairing.color(2.0, "c2")  # colour second
    pairing.color(3.0, "c3")  # its depth is lost
    pairing.color(4.0, "c4")
    assert frames == [(1.0, "c1", "d1"), (2.0, "c2", "d2")]
    pairing.depth(4.0, "d4")
    assert frames[2:] == [(4.0, "c4", "d4")] and pairing.unpaired == 1
    alone = FramePairing(lambda *frame: frames.append(frame), depth=False)
    alone.color(5.0, "c5")
    assert frames[-1] == (5.0, "c5", None)


def test_a_frame_stamped_before_the_last_tracked_one_is_skipped(started) -> None:
    camera, tracker, features = started()
    for n, stamp in ((1, 0.1), (2, 0.05), (3, 0.2)):
        camera.time = stamp
        camera.push(n, stamp)
    assert _until(lambda: tracker.seen == [1, 3])
    assert features.report()["frames_skipped"] == 1
