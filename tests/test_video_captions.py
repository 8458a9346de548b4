"""Every frame of the run video says what the run is doing, from the records the servo hands its
observers: exploring Jn +-delta, waypoint k/N, converging, waiting for the target, how it ended
(the last frame: the final step and error); no false banner while the arm holds."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import av
import numpy as np
import pytest
from conftest import require

from uvs.control.records import ExploreRecord, Outcome, ServoResult, StepLog, StepRecord
from uvs.control.servo import Servo, ServoConfig
from uvs.features.layout import FeatureLayout
from uvs.geometry import Intrinsics
from uvs.interface.captions import caption
from uvs.interface.overlay import (
    BANNER_COLOR,
    CAPTION_HEIGHT,
    OverlayView,
    draw_overlay,
    status_lines,
    view_from,
)
from uvs.interface.overlay_frames import OverlayFrames
from uvs.interface.run_video import END_HOLD, VideoRecorder
from uvs.protocols import FeatureLost, Frame, TrackState
from uvs.sim.geometric import GeometricWorld
from uvs.sim.scenes import scene

H, W = 120, 320


def gray() -> np.ndarray:
    return np.full((H, W, 3), 128, np.uint8)


def test_the_caption_band_is_drawn_across_the_bottom_and_a_banner_above_it():
    plain = draw_overlay(gray(), OverlayView())
    captioned = draw_overlay(gray(), OverlayView(caption="exploring J4 +0.15 rad (1/9)"))
    band = captioned[H - CAPTION_HEIGHT :]
    np.testing.assert_array_equal(captioned[: H - CAPTION_HEIGHT], plain[: H - CAPTION_HEIGHT])
    assert np.mean(np.all(band == 0, axis=-1)) > 0.8  # a black band...
    assert band.min(axis=-1).max() > 200  # ...with white text on it
    warned = draw_overlay(gray(), OverlayView(caption="x", warnings=("TARGET LOST",)))
    np.testing.assert_array_equal(warned[H - 3, W - 3], 0)  # the caption stays at the bottom
    np.testing.assert_array_equal(warned[H - CAPTION_HEIGHT - 3, W - 3], BANNER_COLOR)
    long = draw_overlay(gray(), OverlayView(caption="why it ended " * 40))
    assert long.shape == (H, W, 3)  # cut to the width, not wrapped off the image


def _result(outcome: Outcome, steps: int, error: float, **kwargs: object) -> ServoResult:
    z = np.zeros(3)
    return ServoResult(
        outcome, kwargs.pop("detail", ""), steps, error, None, np.eye(3), z[None], z, z, **kwargs
    )


def test_the_end_caption_says_how_it_ended_at_which_step_and_error():
    assert caption(None, 15, _result(Outcome.REACHED, 17, 0.45)) == "reached at step 17, 0.45 px"
    diverged = _result(Outcome.DIVERGED, 9, 80.25)
    assert caption(None, 15, diverged) == "ended at step 9, 80.25 px: diverged"
    interrupted = _result(Outcome.STOPPED, 0, np.nan, detail="interrupted", exploring=True)
    assert caption(None, None, interrupted) == "ended: stopped while exploring: interrupted"


class LostFor:
    """The world's features, lost for ``seconds`` of the clock from the measure after step 3."""

    def __init__(self, world: GeometricWorld, seconds: float):
        self.world, self.seconds, self.size = world, seconds, world.sensor.size
        self.steps, self.lost_at = 0, None

    def on_step(self, record: StepRecord) -> None:
        self.steps = max(self.steps, record.step)

    def measure(self) -> np.ndarray:
        now = self.world.clock.now()
        if self.steps >= 3 and self.lost_at is None:
            self.lost_at = now
        if self.lost_at is not None and now - self.lost_at < self.seconds:
            raise FeatureLost("behind the pipe")
        return self.world.sensor.measure()


def test_while_the_arm_holds_for_a_lost_target_the_caption_says_so_and_no_banner_shows():
    world = GeometricWorld.build(scene("3dof"), cameras=1, rng=np.random.default_rng(3))
    goal = world.sample_target(np.random.default_rng(5))[1]
    source, log = LostFor(world, 1.0), StepLog()
    result = Servo(world.arm, source, world.layout, ServoConfig(), [source, log]).run(goal)
    assert result.success, result.reason
    path = np.linspace(log.records[0].y, goal, 15)
    held = [r for r in log.records if r.phase in ("waiting", "resumed")]
    assert [r.phase for r in held] == ["waiting", "resumed"]
    for r in held:
        assert np.isnan(r.condition)  # nothing was solved
        view = view_from(r, world.layout, 0, None, path)
        assert view.warnings == ()  # no "ILL-CONDITIONED JACOBIAN (cond nan)"
    assert view_from(held[0], world.layout, 0, None, path).caption == (
        "waiting for the target (the arm holds)"
    )
    ill = dataclasses.replace(log.records[0], condition=1e6)
    assert any("ILL-CONDITIONED" in w for w in view_from(ill, world.layout, 0, None, path).warnings)


def test_the_published_overlay_says_what_the_run_does_and_shows_the_end_once():
    """OverlayFrames (the ROS overlay topic) draws the video's views: a lost target while
    exploring is warned of under the motion's caption, and the end is published once more."""
    layout = FeatureLayout.points([(W, H)], 1)
    sent: list[tuple[np.ndarray, float]] = []
    frames = OverlayFrames(layout, lambda image, stamp: sent.append((image, stamp)))
    corners = np.array([[40.0, 30.0], [80.0, 30.0], [80.0, 60.0], [40.0, 60.0]])
    lost = TrackState(corners, corners.mean(axis=0), ok=False, score=0.1, reason="occluded")
    frames.on_explore(ExploreRecord(2, 9, "J4", -0.15, np.zeros(3)))
    frames(0, Frame(gray(), None, 1.5, Intrinsics.from_focal(float(W), W, H)), lost)
    view = frames.view(lost)
    assert view.caption == "exploring J4 -0.15 rad (2/9)"
    assert view.warnings == ("TARGET LOST (occluded): ARM HOLDS, SEARCHING",)
    frames.on_end(_result(Outcome.STOPPED, 0, np.nan, detail="interrupted", exploring=True))
    assert [stamp for _, stamp in sent] == [1.5, 1.5]  # the last frame again, once
    assert frames.view(lost).caption == "ended: stopped while exploring: interrupted"
    np.testing.assert_array_equal(sent[-1][0], draw_overlay(gray(), frames.view(lost)))


class KeptVideo(VideoRecorder):
    """The run video, keeping every image it writes and how many times."""

    def __init__(self, *args: object, **kwargs: object):
        super().__init__(*args, **kwargs)
        self.written: list[tuple[np.ndarray, int]] = []

    def _emit(self, frame: Frame, image: np.ndarray, repeat: int) -> None:
        super()._emit(frame, image, repeat)
        self.written.append((image, repeat))


class Probe:
    """Watches as the video does: the latest record the servo handed out, and per frame that
    record and the view the video drew (the listener after the video's)."""

    def __init__(self, video: VideoRecorder):
        self.video, self.latest = video, None
        self.frames: list[tuple[object, OverlayView]] = []
        self.last: tuple[Frame, TrackState] | None = None

    def on_explore(self, record: ExploreRecord) -> None:
        self.latest = record

    def on_plan(self, waypoints: np.ndarray, _goal: np.ndarray) -> None:
        self.latest = len(waypoints)

    def on_step(self, record: StepRecord) -> None:
        self.latest = record

    def __call__(self, camera: int, frame: Frame, state: TrackState) -> None:
        if camera == 0:
            self.frames.append((self.latest, self.video.view(state)))
            self.last = frame, state


def _expected(latest: object, waypoints: int) -> str:
    """The caption for the latest record (written out here, as the issue asks for it)."""
    if latest is None:
        return "starting"
    if isinstance(latest, int):
        return f"servoing: {latest - 1} waypoints planned"
    if isinstance(latest, ExploreRecord):
        count = f"({latest.motion}/{latest.motions})"
        if latest.offset == 0:
            return f"exploring {latest.joint}: back to the start {count}"
        return f"exploring {latest.joint} {latest.offset:+.2f} rad {count}"
    if latest.phase == "waypoint":
        return f"waypoint {latest.waypoint_index}/{waypoints - 1}"
    return {"convergence": "converging on the goal"}[latest.phase]


@pytest.mark.slow
def test_every_frame_of_a_mujoco_run_is_captioned_from_its_records(tmp_path: Path):
    require("mujoco")
    from uvs.runs.build import build
    from uvs.runs.config import RunConfig

    waypoints = 5
    config = RunConfig.model_validate(
        {
            "world": "mujoco",
            "arm": {"active_joints": [2, 4]},
            "servo": {"waypoints": waypoints, "max_steps": 40},
            "recording": {"out": str(tmp_path)},
        }
    )
    with build(config) as run:
        video = KeptVideo(tmp_path / "run.mp4", run.layout, goal=run.goal)
        probe = Probe(video)
        run.tracked.subscribe(video)
        run.tracked.subscribe(probe)
        result = run.execute([video, probe]).servo
        video.close()
    assert result.success, result.reason
    captions = [view.caption for _, view in probe.frames]
    for (latest, _), text in zip(probe.frames, captions, strict=True):
        assert text == _expected(latest, waypoints)
    exploring = [c for c in dict.fromkeys(captions) if c.startswith("exploring")]
    assert exploring == [  # most distal first, +delta, -delta, back; every motion shown
        "exploring J4 +0.15 rad (1/6)",
        "exploring J4 -0.15 rad (2/6)",
        "exploring J4: back to the start (3/6)",
        "exploring J2 +0.15 rad (4/6)",
        "exploring J2 -0.15 rad (5/6)",
        "exploring J2: back to the start (6/6)",
    ]
    share = sum(c.startswith("exploring") for c in captions) / len(captions)
    print(f"{len(captions)} tracked frames, {share:.0%} of them exploring")

    # the end: the last frame again, held, with the final step and error
    final_image, repeat = video.written[-1]
    assert repeat == round(video.fps * END_HOLD)
    assert len(video.written) == len(probe.frames) + 1
    frame, state = probe.last
    final = video.view(state)
    last_step = [r for r, _ in probe.frames if isinstance(r, StepRecord)][-1].step
    assert result.steps == final.step >= last_step  # the final step, even with no frame after it
    assert final.caption == f"reached at step {result.steps}, {result.final_image_error:.2f} px"
    assert status_lines(final)[:2] == [
        f"step {result.steps}  reached",
        f"image error {result.final_image_error:.2f} px",
    ]
    np.testing.assert_array_equal(final_image, draw_overlay(frame.rgb, final))

    # the file: every image, and its last frame is that end frame (up to the codec)
    with av.open(str(tmp_path / "run.mp4")) as container:
        images = [f.to_ndarray(format="rgb24") for f in container.decode(video=0)]
    assert len(images) == video.frames_written == len(probe.frames) + repeat
    band = slice(final_image.shape[0] - CAPTION_HEIGHT, None)
    assert np.abs(images[-1][band].astype(int) - final_image[band]).mean() < 12
