"""Failure detection, honest lost states, re-detection and reinitialize, on every tracker."""

from __future__ import annotations

import argparse

import cv2
import numpy as np
import pytest
from occlusion_sequence import corner_error as mean_error
from occlusion_sequence import sequence
from tracking_helpers import SQUARE, corner_error, moved, picture

from uvs.cli import track
from uvs.errors import ParameterError
from uvs.protocols import TrackState
from uvs.tracking import OPENCV_TRACKERS, SEARCH_METHODS, make_tracker
from uvs.tracking.guard import FailureDetector, distortion
from uvs.tracking.opencv import BOX_TRACKERS, ECCTracker
from uvs.tracking.recovering import Recovering
from uvs.tracking.redetect import MatchDetector
from uvs.tracking.regions import region_center


def covered(image: np.ndarray) -> np.ndarray:
    occluded = image.copy()
    patch = picture("coins")[:140, :140]
    occluded[130:270, 180:320] = patch if image.ndim == 2 else patch[..., None]
    return occluded


@pytest.mark.parametrize("name", ["esm", "ic", "lmes", "pffc"])
def test_a_lost_frame_reports_the_last_good_pose_and_why(name):
    image = picture("camera")
    tracker = make_tracker(name)
    tracker.initialize(image, SQUARE)
    frame, truth = moved(image, SQUARE, np.full((4, 2), 2.0))
    good = tracker.update(frame)
    assert good.ok and good.status == "tracking" and corner_error(good.corners, truth) < 0.5
    for _ in range(3):  # keeps being called while lost
        lost = tracker.update(covered(frame))
        assert not lost.ok and lost.status == "lost" and lost.reason
        np.testing.assert_array_equal(lost.corners, good.corners)


@pytest.mark.parametrize("name", ["esm", "ic", "lmes"])
def test_redetection_finds_the_target_elsewhere_and_hands_it_back(name):
    image = picture("astronaut")
    tracker = make_tracker(name)
    tracker.initialize(image, SQUARE)
    assert not tracker.update(covered(image)).ok
    shift = np.array([90.0, 60.0]) + np.array([[0, 0], [4, 0], [4, 5], [0, 5]])  # and a warp
    frame, truth = moved(image, SQUARE, shift)
    state = tracker.update(frame)
    assert state.ok and state.status == "redetected"
    assert corner_error(state.corners, truth) < 0.5
    after, truth = moved(frame, truth, np.full((4, 2), 1.5))
    state = tracker.update(after)
    assert state.ok and state.status == "tracking" and corner_error(state.corners, truth) < 0.5


def test_without_redetection_a_moved_target_stays_lost():
    image = picture("astronaut")
    tracker = make_tracker("esm", redetect=False)
    tracker.initialize(image, SQUARE)
    tracker.update(covered(image))
    frame, _ = moved(image, SQUARE, np.full((4, 2), 90.0))
    assert tracker.update(frame).status == "lost"


def test_detector_on_a_labelled_sequence_with_an_occluder():
    """>= 95 % of frames off by > 20 px flagged, <= 2 % of frames within 5 px flagged, and the
    target re-acquired within 5 frames of being >= 70 % visible again."""
    # a slow, wide bar: the target is wholly hidden long enough to drift > 20 px from its last
    # pose (with a narrower one the tracker keeps what shows and is hardly ever that far off)
    frames = list(sequence(seed=1, frames=90, bar=(30, 70), bar_width=1.5))
    tracker = make_tracker()
    tracker.initialize(frames[0].rgb, frames[0].corners)
    errors, flagged, visible = [], [], []
    for frame in frames[1:]:
        state = tracker.update(frame.rgb)
        errors.append(mean_error(state.corners, frame.corners))
        flagged.append(not state.ok)
        visible.append(frame.visible)
    errors, flagged, visible = np.array(errors), np.array(flagged), np.array(visible)
    far, near = errors > 20, errors < 5
    assert far.sum() >= 3 and flagged[far].mean() >= 0.95
    assert flagged[near].mean() <= 0.02
    back = np.flatnonzero(flagged)[-1]  # the last lost frame
    start = back - np.flatnonzero(visible[: back + 1][::-1] < 0.7)[0] + 1  # visible since
    assert back - start < 5


ALL = SEARCH_METHODS + OPENCV_TRACKERS


@pytest.mark.parametrize("name", ALL)
def test_reinitialize_continues_from_a_region_with_the_first_template(name):
    image = picture("astronaut")
    tracker = make_tracker(name)
    tracker.initialize(image, SQUARE)
    frame, truth = moved(image, SQUARE, np.full((4, 2), 30.0))
    tracker.reinitialize(frame, truth + 1.5)
    state = tracker.update(moved(frame, truth, np.full((4, 2), 1.0))[0])
    # box trackers move in whole pixels; the particle filter alone is coarse and stochastic
    tolerance = 8.0 if name == "pf" else 6.0 if name in BOX_TRACKERS else 3.0
    assert state.ok and corner_error(state.corners, truth + 1.0) < tolerance


@pytest.mark.parametrize("name", ["esm", "lk", "kcf", "ecc"])
def test_redetect_true_wraps_any_tracker(name):
    assert isinstance(make_tracker(name, redetect=True), Recovering)


@pytest.mark.parametrize(
    ("kwargs", "parameter"),
    [
        ({"name": "kcf", "ssm": "affine"}, "ssm"),
        ({"name": "ecc", "am": "ncc"}, "am"),
        ({"name": "ecc", "ssm": "similarity"}, "ssm"),
        ({"name": "esm", "particles": 10}, "particles"),
        ({"name": "pf", "max_iterations": 10}, "max_iterations"),
        ({"name": "ic", "grid": 4}, "grid"),
        ({"name": "lmes", "parts": ("esm",)}, "parts"),
    ],
)
def test_an_option_a_tracker_does_not_use_is_an_error(kwargs, parameter):
    with pytest.raises(ParameterError, match=parameter):
        make_tracker(**kwargs)


def test_options_a_tracker_uses_are_taken():
    assert make_tracker("ecc", ssm="affine").rows == 2
    assert isinstance(make_tracker("ecc", ssm="affine"), ECCTracker)
    assert make_tracker("cascade", parts=("pf", "fc"), particles=50).tracker.search
    assert make_tracker("pffc", seed=3, max_iterations=5)


@pytest.mark.parametrize("flag", [["--resolution", "30"], ["--levels", "2"], ["--am", "ssd"]])
def test_uvs_track_refuses_registration_options_for_ecc(flag, tmp_path):
    parser = argparse.ArgumentParser()
    track.register(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["track", str(tmp_path), "--point", "1,1", "--tracker", "ecc", *flag])
    with pytest.raises(ParameterError, match=flag[0].strip("-")):
        args.func(args)


def shaded(image: np.ndarray, rows: slice) -> np.ndarray:
    """``image`` with ``rows`` covered by a smooth occluder (a shaded pipe: a vertical ramp)."""
    out = image.copy()
    n = rows.stop - rows.start
    out[rows] = np.linspace(90, 150, n, dtype=np.uint8)[:, None]
    return out


def test_a_smooth_occluder_over_half_the_target_does_not_hide_the_true_pose():
    """The region's lower half under a smooth ramp: the verify vote counts the visible cells
    only, so the true pose passes it (it does not when shading counts as a failed cell) and a
    pose 8 px off does not."""
    image = picture("camera")
    detector = FailureDetector()
    detector.remember(image, SQUARE)
    frame = shaded(image, slice(200, 260))
    _, visible, _ = detector.vote(frame, SQUARE)
    assert visible <= 0.8  # most ramp cells stop voting (not those about as smooth before)
    assert detector.verify(frame, SQUARE) is None
    assert detector.verify(frame, SQUARE + [8.0, 0.0]) is not None
    shading_votes = FailureDetector(contrast=0.0)
    shading_votes.remember(image, SQUARE)
    assert shading_votes.verify(frame, SQUARE) is not None


class Converging:
    """A stand-in tracker that finds the target only from within ``reach`` px of it."""

    def __init__(self, truth: list[np.ndarray], reach: float = 4.0):
        self.truth, self.reach, self.frame, self.start = truth, reach, 0, None

    def initialize(self, frame, region):
        self.start = np.asarray(region, float)

    reinitialize = initialize

    def update(self, frame):
        truth = self.truth[self.frame]
        if np.abs(self.start - truth).max() > self.reach:
            return TrackState(self.start, region_center(self.start), False, 0.0, reason="far")
        self.start = truth
        return TrackState(truth, region_center(truth), True, 1.0)


def test_a_fast_target_is_found_from_the_pose_its_motion_predicts():
    """8 px per frame: out of the tracker's 4 px reach from the last pose, within it from the
    pose the last frame's motion predicts; never lost."""
    image = picture("camera")
    frames = [moved(image, SQUARE, np.full((4, 2), [x, 0.0])) for x in (4.0, 12.0, 20.0, 28.0)]
    stand_in = Converging([truth for _, truth in frames])
    tracker = Recovering(stand_in)
    tracker.initialize(image, SQUARE)
    for k, (frame, truth) in enumerate(frames):
        stand_in.frame = k
        state = tracker.update(frame)
        assert state.ok, state.reason
        np.testing.assert_allclose(state.corners, truth)


def test_a_target_sliding_behind_a_smooth_occluder_is_tracked_while_enough_shows():
    """Gravel slides down behind a smooth pipe: with the fallback (the default), once most of it
    is hidden the low-DOF fit keeps the pose (corners within 2 px, the centre within 1.5 px) and
    every accepted state says where the target is seen (``seen``: above the pipe only) until
    under 20 % shows, while a pose 3 px off is rejected. Without the fallback the pose is lost or
    off sooner."""
    image = picture("gravel")
    pipe = slice(250, 480)  # the pipe's top edge: the region's bottom edge on frame 0
    CELL = 100 / FailureDetector().n

    def slide(tracker) -> float:
        """The least share of the region in view while tracked within the bounds."""
        tracker.initialize(image, SQUARE)
        least = 1.0
        for k in range(1, 50):
            frame, truth = moved(image, SQUARE, np.full((4, 2), [0.6 * k, 2.0 * k]))
            state = tracker.update(shaded(frame, pipe))
            visible = (pipe.start - truth[0, 1]) / (truth[2, 1] - truth[0, 1])
            if not state.ok or corner_error(state.corners, truth) >= 2.0:
                return least
            assert np.linalg.norm(state.center - region_center(truth)) < 1.5
            assert state.seen is not None and len(state.seen)
            assert state.seen[:, 1].max() < pipe.start + CELL / 2  # cells straddle the edge
            if visible < 0.3 and tracker.partial is not None:  # a pose 3 px off is no target
                off = truth + [3.0, 0.0]
                assert tracker.detector.check(shaded(frame, pipe), off, truth, True) is not None
            least = visible
        return least

    least = slide(make_tracker())
    assert least < 0.2 and least < slide(make_tracker(fallback=False)) - 0.1
    with pytest.raises(ParameterError, match="fallback"):
        make_tracker("kcf", fallback=True)


def test_a_target_that_turns_slowly_is_judged_against_its_recent_appearance():
    """The target's texture fades into another one (as shading does when it turns): where the
    first template alone would reject the true pose (fewer than ``min_vote`` of its cells match,
    at least ``min_original`` do), the appearance last matched in full view vouches for it; a
    pose 6 px off stays rejected, and a target unlike the first template is rejected."""
    image, other = picture("camera").astype(float), picture("coins")[:480, :640].astype(float)
    other = cv2.resize(other, image.shape[::-1])
    detector, fresh = FailureDetector(), FailureDetector()
    detector.remember(image.astype(np.uint8), SQUARE)
    fresh.remember(image.astype(np.uint8), SQUARE)
    rescued = 0
    for mix in np.arange(0.0, 0.7, 0.005):
        frame = ((1 - mix) * image + mix * other).astype(np.uint8)
        original, _, _ = fresh.vote(frame, SQUARE)
        if original < detector.min_original:
            break
        assert detector.check(frame, SQUARE, SQUARE) is None, mix
        assert detector.check(frame, SQUARE + [6.0, 0.0], SQUARE) is not None
        rescued += original < detector.min_vote
    assert rescued > 0  # the first template alone rejects some of these frames
    assert detector.check(other.astype(np.uint8), SQUARE, SQUARE) is not None


def test_redetection_also_looks_for_the_template_in_its_own_shape():
    """The last good pose was distorted (a sheared, squashed quad, as a drifting fit leaves
    it): the target, back in its own shape elsewhere, is found within 3 px; drawn in the last
    pose's shape only it is not."""
    image = picture("astronaut")
    frame, truth = moved(image, SQUARE, np.full((4, 2), [90.0, 60.0]))
    distorted = SQUARE + [[25.0, 10.0], [-5.0, 30.0], [-30.0, -10.0], [0.0, -30.0]]
    detector = MatchDetector()
    detector.remember(image, SQUARE)
    assert corner_error(detector.detect(frame, distorted), truth) < 3.0
    detector.shape = distorted - distorted.mean(axis=0)  # as if taken in the distorted shape
    found = detector.detect(frame, distorted)
    assert found is None or corner_error(found, truth) > 10.0


def test_a_pose_that_runs_off_into_perspective_in_one_frame_is_rejected():
    """A fit whose far corners ran off in one frame (its centre about right) is no
    frame-to-frame motion of a plane; a turn of a few degrees, a zoom and a rotation are."""
    image = picture("camera")
    detector = FailureDetector()
    detector.remember(image, SQUARE)
    bent = SQUARE + [[5.0, 3.0], [-7.0, -3.0], [20.0, 22.0], [-12.0, 18.0]]
    assert "shape" in detector.check(image, bent, SQUARE)
    turned = SQUARE + [[0.0, 0.0], [0.0, -2.0], [0.0, 2.0], [0.0, 0.0]]  # a small turn
    assert distortion(SQUARE, turned) < 0.03
    centre = SQUARE.mean(axis=0)
    spun = (SQUARE - centre) @ np.array([[0.98, 0.2], [-0.2, 0.98]]) * 1.2 + centre + 4.0
    assert distortion(SQUARE, spun) < 1e-9
