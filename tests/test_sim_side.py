"""The simulated robot side's configuration (uvs.runs.sim_side): one validated model per simulated
system, its CLI flags a view of it, the ``up`` commands handing it on as flags unchanged."""

from __future__ import annotations

import pytest

from uvs.cli.main import build_parser
from uvs.cli.ros_options import sim_config
from uvs.errors import ConfigError
from uvs.robots import ROBOTS, robot
from uvs.runs.config import RunConfig
from uvs.runs.sim_side import Ros2SimConfig, SimWamConfig, arguments

COMMANDS = {SimWamConfig: ["ros", "sim-wam"], Ros2SimConfig: ["ros2", "sim"]}


def _parsed(model: type, argv: list[str]) -> object:
    words = COMMANDS[model]
    return sim_config(model, build_parser([words[0]]).parse_args([*words, *argv]))


def test_the_defaults_are_the_run_configurations() -> None:
    run = RunConfig()
    wam, ros2 = SimWamConfig(), Ros2SimConfig()
    for sim in (wam, ros2):
        assert (sim.robot, sim.seed, sim.scene) == (run.arm.robot, run.seed, run.scene)
    assert (wam.namespace, wam.camera_namespace) == (
        run.ros.wam_namespace,
        run.ros.camera_namespace,
    )
    assert (ros2.camera_namespace, ros2.active_controller, ros2.preset) == (
        run.ros2.camera_namespace,
        run.ros2.controller,
        run.ros2.preset,
    )
    assert _parsed(SimWamConfig, []) == wam and _parsed(Ros2SimConfig, []) == ros2


@pytest.mark.parametrize(
    "config",
    [
        SimWamConfig(robot="wam4", physics="kinematic", sim_time=False, node_name="sim_2"),
        SimWamConfig(seed=7, camera_rate=12.5, real_time=True, camera_namespace="/a/cam"),
        SimWamConfig(scene="4dof", robot="panda"),
        Ros2SimConfig(robot="ur5e", seed=3, image_qos="best_effort", sim_time=True),
        Ros2SimConfig(robot="wam7", preset="wam7", active_controller="velocity", real_time=True),
        Ros2SimConfig(robot="gen3", scene="2dof", camera_namespace="/lab/cam", camera_rate=90),
    ],
    ids=repr,
)
def test_a_config_goes_through_the_command_line_unchanged(config: object) -> None:
    assert _parsed(type(config), arguments(config)) == config


def test_every_bad_field_is_reported_at_once_before_anything_starts() -> None:
    with pytest.raises(ConfigError) as caught:
        _parsed(SimWamConfig, ["--node-name", "ok", "--namespace", "no slash"])
    assert "namespace='no slash'" in str(caught.value)
    with pytest.raises(ConfigError) as caught:
        sim_config(Ros2SimConfig, _namespace(robot="ur5e", preset="wam7", image_qos="x"))
    assert "image_qos='x'" in str(caught.value)


def test_a_preset_must_name_the_robots_joints() -> None:
    for name in ROBOTS:
        sim = Ros2SimConfig(robot=name)  # each arm's own preset
        assert len(sim.controllers().joints) == robot(name).dof
    with pytest.raises(ConfigError, match="preset='wam7' is invalid: expected a preset with the "):
        sim_config(Ros2SimConfig, _namespace(robot="ur5e", preset="wam7"))
    with pytest.raises(ConfigError, match="preset='nope'"):
        sim_config(Ros2SimConfig, _namespace(preset="nope"))


def _namespace(**values: object) -> object:
    import argparse

    return argparse.Namespace(**values)


def test_ros2_up_starts_the_sim_the_run_drives() -> None:
    from uvs.cli.ros2 import sim_of
    from uvs.runs.config import load_config

    run = load_config(
        None,
        {
            "world": "ros2",
            "seed": 5,
            "scene": "4dof",
            "arm": {"robot": "ur5e"},
            "ros2": {"controller": "velocity", "camera_namespace": "/c/c", "use_sim_time": True},
        },
    )
    sim = sim_of(run, real_time=True)
    assert (sim.robot, sim.seed, sim.scene) == ("ur5e", 5, "4dof")
    assert (sim.active_controller, sim.camera_namespace, sim.sim_time) == ("velocity", "/c/c", True)
    assert (
        sim.real_time
        and sim.controllers().joints == Ros2SimConfig(robot="ur5e").controllers().joints
    )
