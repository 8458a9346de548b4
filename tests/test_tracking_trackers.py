"""Every tracker behind the Tracker protocol, and bad input rejected naming the parameter."""

from __future__ import annotations

import numpy as np
import pytest
from tracking_helpers import SQUARE, corner_error, moved, picture

from uvs.errors import ParameterError
from uvs.geometry.camera import Intrinsics
from uvs.protocols import Frame, Tracker, TrackState
from uvs.tracking import OPENCV_TRACKERS, SEARCH_METHODS, make_tracker
from uvs.tracking.opencv import BOX_TRACKERS

ALL = SEARCH_METHODS + OPENCV_TRACKERS


def frame_of(rgb: np.ndarray) -> Frame:
    h, w = rgb.shape[:2]
    return Frame(rgb, None, 0.0, Intrinsics.from_focal(500.0, w, h))


@pytest.mark.parametrize("name", ALL)
def test_protocol_conformance_on_colour_frames(name):
    rgb = picture("astronaut")
    tracker = make_tracker(name)
    assert isinstance(tracker, Tracker)
    tracker.initialize(frame_of(rgb), SQUARE)
    frame, truth = moved(rgb, SQUARE, np.full((4, 2), 2.0))
    state = tracker.update(frame_of(frame))
    assert isinstance(state, TrackState)
    assert state.corners.shape == (4, 2) and state.center.shape == (2,)
    assert isinstance(state.ok, bool) and isinstance(state.score, float)
    assert state.ok
    # Box trackers move in whole pixels; the particle filter alone is a coarse, stochastic stage.
    tolerance = 6.0 if name == "pf" else 3.0
    assert corner_error(state.corners, truth) < tolerance
    np.testing.assert_allclose(state.center, truth.mean(axis=0), atol=tolerance)


@pytest.mark.parametrize("name", ["esm", "lk", "csrt"])
def test_point_regions_and_grey_float_arrays(name):
    grey = picture("camera").astype(np.float32) / 255.0
    tracker = make_tracker(name)
    tracker.initialize(grey, np.array([250.0, 200.0]))
    state = tracker.update(np.roll(grey, 2, axis=1))
    assert state.ok
    np.testing.assert_allclose(state.center, [252.0, 200.0], atol=1.0)


def test_opencv_contrib_trackers_are_available():
    assert {"csrt", "kcf", "mosse", "mil"} <= set(BOX_TRACKERS)


BAD_REGIONS = {
    "three corners": SQUARE[:3],
    "repeated corner": np.array([SQUARE[0], SQUARE[0], SQUARE[2], SQUARE[3]]),
    "collinear": np.array([[200.0, 150], [250, 150], [300, 150], [250, 250]]),
    "bow tie": SQUARE[[0, 2, 1, 3]],
    "outside": SQUARE + 400,
    "not finite": np.where(SQUARE == 200, np.nan, SQUARE),
    "point outside": np.array([-10.0, 5.0]),
}


@pytest.mark.parametrize("name", ["esm", "lmes", "lk", "kcf", "ecc"])
@pytest.mark.parametrize("case", sorted(BAD_REGIONS))
def test_bad_regions_name_the_parameter(name, case):
    with pytest.raises(ParameterError, match="region"):
        make_tracker(name).initialize(picture("camera"), BAD_REGIONS[case])


BAD_FRAMES = {
    "empty": np.zeros((0, 0), np.uint8),
    "int64": np.zeros((100, 100), np.int64),
    "bool": np.zeros((100, 100), bool),
    "4 channels": np.zeros((100, 100, 4), np.uint8),
    "1-D": np.zeros(100, np.uint8),
    "list": [[0, 1], [2, 3]],
}


@pytest.mark.parametrize("name", ["ic", "pffc", "lk", "mosse", "ecc"])
@pytest.mark.parametrize("case", sorted(BAD_FRAMES))
def test_bad_frames_name_the_parameter(name, case):
    with pytest.raises(ParameterError, match="frame"):
        make_tracker(name).initialize(BAD_FRAMES[case], SQUARE)
    tracker = make_tracker(name)
    tracker.initialize(picture("camera"), SQUARE)
    with pytest.raises(ParameterError, match="frame"):
        tracker.update(BAD_FRAMES[case])


@pytest.mark.parametrize(
    ("kwargs", "parameter"),
    [
        ({"name": "sift"}, "tracker"),
        ({"name": "esm", "am": "mi"}, "am"),
        ({"name": "esm", "ssm": "perspective"}, "ssm"),
        ({"name": "esm", "resolution": 2}, "resolution"),
        ({"name": "esm", "resolution": 50.5}, "resolution"),
        ({"name": "esm", "max_iterations": 0}, "max_iterations"),
        ({"name": "esm", "epsilon": -1.0}, "epsilon"),
        ({"name": "esm", "levels": 9}, "levels"),
        ({"name": "lmes", "fit": "mode"}, "fit"),
        ({"name": "cascade", "parts": ("esm", "nope")}, "parts"),
        ({"name": "esm", "colour": True}, "colour"),
        ({"name": "kcf", "window": 3}, "options"),
    ],
)
def test_bad_options_name_the_parameter(kwargs, parameter):
    with pytest.raises(ParameterError, match=parameter):
        make_tracker(**kwargs)
