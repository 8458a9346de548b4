"""The hierarchical tracker (translation, similarity, then homography) against known warps."""

from __future__ import annotations

import argparse

import cv2
import numpy as np
import pytest
from tracking_helpers import SQUARE, corner_error, moved, picture

from uvs.cli import track
from uvs.errors import ParameterError
from uvs.runs.config import load_config
from uvs.tracking import make_tracker
from uvs.tracking.composite import Cascade


def grey(name: str) -> np.ndarray:
    image = picture(name)
    return (image if image.ndim == 2 else image.mean(axis=2)).astype(np.float32)


def similarity_motion(rng: np.random.Generator, shift: float) -> np.ndarray:
    """SQUARE moved ``shift`` px in a random direction, turned, scaled and its corners jittered
    (a homography): the corners' displacements (4, 2)."""
    angle, turn, scale = rng.uniform(0, 2 * np.pi), rng.uniform(-0.15, 0.15), rng.uniform(0.9, 1.1)
    rotation = scale * np.array([[np.cos(turn), -np.sin(turn)], [np.sin(turn), np.cos(turn)]])
    centre = SQUARE.mean(axis=0)
    moved_to = (
        (SQUARE - centre) @ rotation.T + centre + shift * np.array([np.cos(angle), np.sin(angle)])
    )
    return moved_to + rng.normal(0.0, 2.0, (4, 2)) - SQUARE


def test_levels_are_translation_similarity_homography_on_one_template():
    tracker = make_tracker("hierarchical", redetect=False)
    search = tracker.tracker.search
    assert isinstance(search, Cascade)
    assert [stage.model.ssm.name for stage in search.stages] == [
        "translation",
        "similarity",
        "homography",
    ]
    assert [stage.robust for stage in search.stages] == [False, False, True]  # occlusion: last
    affine = make_tracker("hierarchical", ssm="affine", hierarchy=("translation",), redetect=False)
    assert [s.model.ssm.name for s in affine.tracker.search.stages] == ["translation", "affine"]


@pytest.mark.parametrize("name", ["camera", "astronaut"])
def test_recovers_the_corners_of_a_known_homography_from_20_px(name):
    image, rng = grey(name), np.random.default_rng(2)
    for _ in range(6):
        frame, truth = moved(image, SQUARE, similarity_motion(rng, 20.0))
        tracker = make_tracker("hierarchical", redetect=False)
        tracker.initialize(image, SQUARE)
        state = tracker.update(frame)
        assert state.ok
        assert corner_error(state.corners, truth) < 0.5


def test_the_last_level_recovers_perspective_a_similarity_cannot():
    image = grey("astronaut")
    keystone = np.array([[-6.0, 3.0], [6.0, 3.0], [-3.0, -3.0], [3.0, -3.0]])  # a tilt
    frame, truth = moved(image, SQUARE, keystone + [8.0, -5.0])
    tracker = make_tracker("hierarchical", redetect=False)
    tracker.initialize(image, SQUARE)
    state = tracker.update(frame)
    assert state.ok and corner_error(state.corners, truth) < 0.5


def test_converges_from_farther_than_esm_alone():
    """The same 30 px motions: the hierarchy brings more of them within 1 px than ESM alone."""
    image, rng = grey("astronaut"), np.random.default_rng(3)
    reached = {"esm": 0, "hierarchical": 0}
    for _ in range(8):
        frame, truth = moved(image, SQUARE, similarity_motion(rng, 30.0))
        for name in reached:
            tracker = make_tracker(name, redetect=False)
            tracker.initialize(image, SQUARE)
            state = tracker.update(frame)
            reached[name] += bool(state.ok and corner_error(state.corners, truth) < 1.0)
    assert reached["hierarchical"] == 8
    assert reached["esm"] < 8


@pytest.mark.parametrize(
    ("kwargs", "parameter"),
    [
        ({"hierarchy": ("similarity", "translation")}, "hierarchy"),
        ({"hierarchy": ()}, "hierarchy"),
        ({"hierarchy": ("rotation",)}, "hierarchy"),
        ({"hierarchy": ("translation", "homography")}, "hierarchy"),
        ({"hierarchy": ("affine",), "ssm": "similarity"}, "hierarchy"),
        ({"hierarchy_search": "pf"}, "hierarchy_search"),
        ({"particles": 50}, "particles"),
    ],
)
def test_bad_options_name_the_parameter(kwargs, parameter):
    with pytest.raises(ParameterError, match=parameter):
        make_tracker("hierarchical", **kwargs)


def test_other_trackers_refuse_the_hierarchy():
    with pytest.raises(ParameterError, match="hierarchy"):
        make_tracker("esm", hierarchy=("translation",))


def test_uvs_track_takes_the_hierarchy(tmp_path, capsys):
    image = picture("astronaut")
    for k in range(4):
        frame, _ = moved(image, SQUARE, np.full((4, 2), 6.0 * k))
        cv2.imwrite(str(tmp_path / f"{k:03d}.png"), cv2.cvtColor(frame, cv2.COLOR_RGB2BGR))
    argv = [str(tmp_path), "--box", "200,150,100,100", "--tracker", "hierarchical"]
    out = str(tmp_path / "out.mp4")
    assert run_track(*argv, "--hierarchy", "translation,affine", "--output", out) == 0
    assert "tracked 4 frames with hierarchical (0 lost" in capsys.readouterr().out
    with pytest.raises(ParameterError, match="hierarchy"):
        run_track(*argv, "--hierarchy", "affine,translation", "--output", out)


def run_track(*argv: str) -> int:
    parser = argparse.ArgumentParser()
    track.register(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["track", *argv])
    return args.func(args)


def test_the_run_configuration_takes_it_by_name():
    config = load_config(overrides={"tracker": {"name": "hierarchical"}})
    assert config.tracker.name == "hierarchical"
    assert isinstance(make_tracker(config.tracker.name).tracker.search, Cascade)
