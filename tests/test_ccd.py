"""The CCD camera (seed 4.1): intrinsics from lens and sensor, in the run configuration and the
geometric world, against projections computed by hand on the sensor in millimetres."""

from __future__ import annotations

import numpy as np
import pytest

from uvs.errors import ConfigError, ParameterError
from uvs.geometry.camera import Intrinsics, PinholeCamera
from uvs.runs.build import build
from uvs.runs.config import load_config
from uvs.sim.scenes import REALSENSE_640

# a 6 mm lens on a 4.8 x 3.6 mm sensor of 6.5 x 6.25 um pixels (not square)
FOCAL, SENSOR, PITCH = 6.0, (4.8, 3.6), (0.0065, 0.00625)


def by_hand(X_cam: np.ndarray) -> np.ndarray:
    """The pixel of a camera-frame point (m): its image on the sensor (mm from the centre),
    over the pitch, from the centre of the 738 x 576 whole pixels that fit."""
    x_mm, y_mm = FOCAL * X_cam[0] / X_cam[2], FOCAL * X_cam[1] / X_cam[2]
    columns, rows = 738, 576  # floor(4.8 / 0.0065) = floor(738.46), 3.6 / 0.00625 = 576
    return np.array([x_mm / PITCH[0] + (columns - 1) / 2, y_mm / PITCH[1] + (rows - 1) / 2])


def test_intrinsics_from_the_sensor():
    k = Intrinsics.from_sensor(FOCAL, SENSOR, PITCH)
    assert (k.width, k.height) == (738, 576)
    assert k.fx == pytest.approx(6.0 / 0.0065) and k.fy == pytest.approx(960.0)
    assert (k.cx, k.cy) == (368.5, 287.5)
    square = Intrinsics.from_sensor(4.8, (4.8, 3.6), (0.0075, 0.0075))  # 640 x 480 exactly
    assert (square.width, square.height, square.fx) == (640, 480, 640.0)


def test_a_known_point_projects_as_by_hand():
    camera = PinholeCamera(Intrinsics.from_sensor(FOCAL, SENSOR, PITCH))  # at 0, looking along z
    X = np.array([0.1, -0.05, 2.0])
    uv, depth = camera.project(X)
    # 0.3 mm right of the centre = 46.15 px; 0.15 mm up = 24 px
    np.testing.assert_allclose(uv, by_hand(X), atol=1e-9)
    np.testing.assert_allclose(uv, [368.5 + 0.3 / 0.0065, 287.5 - 24.0], atol=1e-9)
    assert depth == pytest.approx(2.0)


@pytest.mark.parametrize(
    ("sensor", "pitch", "name"),
    [
        ((4.8, 3.6), (0.0, 0.006), "pixel_pitch"),
        ((4.8, -1), (0.006, 0.006), "sensor_size"),
        ((0.001, 3.6), (0.006, 0.006), "pixel_pitch"),
    ],
)
def test_bad_sensors_name_the_parameter(sensor, pitch, name):
    with pytest.raises(ParameterError, match=name):
        Intrinsics.from_sensor(FOCAL, sensor, pitch)


def test_the_configuration_gives_the_seed_pair():
    config = load_config(
        overrides={
            "world": "geometric",
            "cameras": {
                "model": "pinhole+ccd",
                "ccd": {"focal_mm": FOCAL, "sensor_mm": SENSOR, "pixel_mm": PITCH},
            },
        }
    )
    left, right = config.cameras.intrinsics(config.camera_count)
    assert left == REALSENSE_640
    assert right == Intrinsics.from_sensor(FOCAL, SENSOR, PITCH)
    both = load_config(overrides={"world": "geometric", "cameras": {"model": "ccd"}})
    default_ccd = both.cameras.intrinsics(2)
    assert default_ccd[0] == default_ccd[1]
    assert (default_ccd[0].width, default_ccd[0].height, default_ccd[0].fy) == (640, 450, 600.0)


@pytest.mark.parametrize(
    ("overrides", "field"),
    [
        ({"world": "mujoco", "cameras": {"model": "ccd"}}, "cameras.model"),
        ({"world": "geometric", "cameras": {"model": "pinhole+ccd", "count": 1}}, "cameras.count"),
        ({"world": "geometric", "cameras": {"ccd": {"focal_mm": 8.0}}}, "cameras.ccd"),
        ({"world": "geometric", "cameras": {"model": "ccd", "ccd": {"pixel_mm": [1, 1]}}}, "ccd"),
        ({"world": "geometric", "cameras": {"model": "ccd", "ccd": {"focal_mm": 0}}}, "focal_mm"),
    ],
)
def test_bad_ccd_configurations_are_refused(overrides, field):
    with pytest.raises(ConfigError, match=field):
        load_config(overrides=overrides)


def test_the_geometric_world_sees_through_the_ccd_as_by_hand():
    """The seed's pair on the geometric world: the left camera the RealSense-like pinhole, the
    right the CCD; the marker's features (no noise) are its projections computed by hand."""
    ccd = {"focal_mm": FOCAL, "sensor_mm": list(SENSOR), "pixel_mm": list(PITCH)}
    config = load_config(
        overrides={
            "world": "geometric",
            "scene": "3dof",
            "cameras": {"model": "pinhole+ccd", "ccd": ccd, "pixel_noise": 0.0},
        }
    )
    with build(config) as built:
        sensor = built.world.sensor
        left, right = sensor.cameras
        assert left.intrinsics == REALSENSE_640
        assert (right.width, right.height) == (738, 576)
        X = sensor.observed_point()
        y = sensor.measure()
        np.testing.assert_allclose(y[2:], by_hand(right.R @ (X - right.C)), atol=1e-9)
        k = REALSENSE_640
        x, y_, z = left.R @ (X - left.C)
        np.testing.assert_allclose(y[:2], [k.fx * x / z + k.cx, k.fy * y_ / z + k.cy], atol=1e-9)


def test_the_seed_pair_servos_to_its_goal():
    config = load_config(
        overrides={"world": "geometric", "scene": "3dof", "cameras": {"model": "pinhole+ccd"}}
    )
    with build(config) as built:
        assert built.execute([]).success
