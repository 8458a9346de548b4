"""The seed's bad start (seed 4.2): the hand above the shoulder, where turning J1 barely moves
the tracked point. The run names the weak joint and what to do, at exploration."""

from __future__ import annotations

import json
import logging

import numpy as np
import pytest

from uvs.control.jacobian import JacobianConfig, weak_joint_warning
from uvs.runs.api import run
from uvs.runs.build import build
from uvs.runs.config import load_config

# the seed's 3-DOF arm (J1, J2, J4) with the elbow straight or nearly: the hand above the shoulder
ABOVE = {"world": "geometric", "scene": "3dof", "servo": {"max_steps": 100}}


def start(q4: float) -> list[float]:
    return [0.0, 0.0, 0.0, q4, 0.0, 0.0, 0.0]


@pytest.mark.parametrize("q4", [0.0, 0.05])
def test_the_j1_column_is_a_few_percent_and_the_run_says_so(q4, caplog):
    config = load_config(overrides={**ABOVE, "arm": {"start": start(q4)}})
    with caplog.at_level(logging.WARNING, logger="uvs"), build(config) as built:
        result = built.execute([]).servo
    norms = np.linalg.norm(result.initial_jacobian, axis=0)
    share = norms / norms.max()
    # the seed's numbers: J1's column 4-7 % of the largest, over the 2 % degeneracy cut
    assert 0.03 < share[0] < 0.09 and share[1] == 1.0
    assert result.excluded_joints == ()
    (warning,) = result.warnings
    assert warning.startswith("J1 barely moves the tracked point")
    assert f"{100 * share[0]:.0f} % of the strongest (J2's)" in warning
    assert "elbow bent" in warning and "arm.active_joints" in warning
    assert [r.getMessage() for r in caplog.records if "J1 barely" in r.getMessage()] == [warning]


def test_the_summary_carries_the_warning(tmp_path):
    config = load_config(overrides={**ABOVE, "arm": {"start": start(0.05)}})
    record = run(config, out=tmp_path)
    summary = json.loads((record.folder / "summary.json").read_text())
    assert len(summary["warnings"]) == 1 and summary["warnings"][0].startswith("J1 barely")


def test_the_scene_start_with_the_elbow_bent_warns_of_nothing():
    with build(load_config(overrides={"world": "geometric", "scene": "3dof"})) as built:
        result = built.execute([]).servo
    assert result.success and result.warnings == ()


def test_the_warning_against_the_columns_by_hand():
    # three features, three joints: J1's column 0.5 of J2's 10.05, off the plane the other two
    # span (0.45 of it: |J1 . (J2 x J4)| / |J2 x J4|), so nothing makes up for it
    J = np.array([[0.0, 10.0, -4.0], [0.0, 0.0, 3.0], [0.5, 1.0, 1.0]])
    config = JacobianConfig()
    text = weak_joint_warning(J, ["J1", "J2", "J4"], config)
    assert (
        text is not None and text.startswith("J1 barely") and "5 % of the strongest (J2's)" in text
    )
    assert weak_joint_warning(J[:, 1:], ["J2", "J4"], config) is None
    # two features and three joints: J2 and J4 alone span the image (a redundant arm's weak
    # wrist joint), so the same weak J1 is no dead end
    assert weak_joint_warning(J[:2], ["J1", "J2", "J4"], config) is None
    # under min_relative_norm a joint is left out of the solve (its own warning), not named here
    assert weak_joint_warning(np.array([[0.1, 10.0]]), ["J1", "J2"], config) is None
