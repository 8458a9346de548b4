"""Every world is found by name, and every RunConfig field reaches what a world builds or is
refused there: each field is set to a non-default valid value on each world, and the world's
settings (ROS: the UVS node's, built without a graph) or built run (simulated: nothing moves)
must differ from those of the same configuration without it, or validation names the field."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import fields, is_dataclass
from typing import Any

import numpy as np
import pytest
from pydantic import BaseModel

from uvs.errors import ConfigError, ParameterError, validated
from uvs.runs import worlds
from uvs.runs.build import build
from uvs.runs.config import WORLDS, RunConfig, merge
from uvs.sim.scenes import scene

# Each world's configuration without the field under test (ROS: its simulated system's pick).
BASES: dict[str, dict[str, Any]] = {
    "geometric": {"world": "geometric"},
    "mujoco": {"world": "mujoco"},
    "ros": {"world": "ros"},
    "ros2": {"world": "ros2"},
}
# The loop takes these sections whole from the run's configuration (Run.execute: Servo's
# config, exploration and safety; uvs.runs.record: recording), the same on every world.
LOOP = ("servo", "jacobian", "safety", "recording")
# What a world takes without a trace in what it builds, and why (nothing else may be so).
UNTRACED = {
    ("geometric", "tracker.name"): "one configuration serves both simulated worlds "
    "(uvs.experiments); on the geometric world every source is the projected marker",
    ("ros", "seed"): "the episode's name in its record; nothing is drawn over ROS",
    ("ros2", "seed"): "the episode's name in its record; nothing is drawn over ROS",
    ("mujoco", "gui"): "opens the task window (tests/test_gui.py picks in it)",
    ("ros", "ros.real"): "refuses the simulated system's pick: a region and a target, or the "
    "GUI, must be given (validation)",
}
START = [*scene("3dof-near", "wam7").start]
START[0] += 0.05
WAM7_JOINTS = [f"j{i}" for i in range(1, 8)]


def leaves(model: type[BaseModel] = RunConfig, prefix: str = "") -> Iterator[str]:
    for name, info in model.model_fields.items():
        kind = info.annotation
        if isinstance(kind, type) and issubclass(kind, BaseModel):
            yield from leaves(kind, f"{prefix}{name}.")
        else:
            yield prefix + name


def changed(path: str, world: str) -> tuple[Any, dict[str, Any]]:
    """A valid value of ``path`` that is not its default, and what it needs beside it."""
    ros_world = world in ("ros", "ros2")
    target = [300.0, 200.0, 1.0] if world != "geometric" else [300.0, 200.0, 320.0, 210.0]
    region = {world: {"region": [320.0, 240.0]}} if ros_world else {}
    ccd = {"cameras": {"model": "ccd"}}
    values: dict[str, tuple[Any, dict[str, Any]]] = {
        "scene": ("2dof", {}),
        "seed": (7, {}),
        "target": (target, region),
        "gui": (True, {}),
        "realtime": (True, {}),
        "arm.robot": ("wam4", {}),
        "arm.active_joints": ([1, 2], {}),
        "arm.start": (START, {}),
        "arm.target_spread": (0.3, {}),
        "cameras.count": (1 if world == "geometric" else 2, {}),
        "cameras.depth": (world == "geometric", {}),
        "cameras.model": ("perfect-3d", {}),
        "cameras.ccd.focal_mm": (6.0, ccd),
        "cameras.ccd.sensor_mm": ([6.4, 4.8], ccd),
        "cameras.ccd.pixel_mm": ([0.01, 0.01], ccd),
        "cameras.pixel_noise": (1.5, {}),
        "cameras.depth_noise": (0.004, {}),
        "cameras.latency": (0.05, {}),
        "tracker.name": ("lmes", {}),
        "tracker.redetect": (False, {}),
        "ros.wam_namespace": ("/left/wam", {}),
        "ros.camera_namespace": ("/left/camera", {}),
        "ros.region": ([320.0, 240.0], {"target": [300.0, 200.0, 1.0]}),
        "ros.real": (True, {"gui": True}),
        "ros.connect_timeout": (7.0, {}),
        "ros2.preset": ("fr3", {}),
        "ros2.controller": ("velocity", {}),
        "ros2.joints": (WAM7_JOINTS, {}),
        "ros2.tf_prefix": ("left_", {}),
        "ros2.velocity_controller": ("my_velocity", {}),
        "ros2.trajectory_controller": ("my_trajectory", {}),
        "ros2.position_controller": ("my_position", {}),
        "ros2.joint_states": ("arm/joint_states", {}),
        "ros2.camera_namespace": ("/left/camera", {}),
        "ros2.region": ([320.0, 240.0], {"target": [300.0, 200.0, 1.0]}),
        "ros2.reach": (4.0, {}),
        "ros2.domain": (17, {}),
        "ros2.connect_timeout": (7.0, {}),
        "ros2.use_sim_time": (True, {}),
    }
    return values[path]


def nested(path: str, value: Any) -> dict[str, Any]:
    *sections, leaf = path.split(".")
    out: dict[str, Any] = {leaf: value}
    for section in reversed(sections):
        out = {section: out}
    return out


def plain(obj: Any, depth: int = 0, seen: frozenset[int] = frozenset()) -> Any:
    """``obj`` as comparable data, its attributes followed a few levels deep."""
    if isinstance(obj, str | int | float | bool | type(None)):
        return obj
    if isinstance(obj, np.ndarray):
        return ("array", obj.shape, np.round(obj.astype(float), 9).tobytes())
    if isinstance(obj, np.random.Generator):
        return ("rng", str(obj.bit_generator.state))
    if depth > 7 or id(obj) in seen:
        return type(obj).__name__
    seen = seen | {id(obj)}
    if isinstance(obj, list | tuple):
        return tuple(plain(x, depth + 1, seen) for x in obj)
    if isinstance(obj, dict):
        return tuple(sorted((str(k), plain(v, depth + 1, seen)) for k, v in obj.items()))
    if isinstance(obj, BaseModel):
        return plain(obj.model_dump(), depth, seen)
    if is_dataclass(obj):
        state = {f.name: getattr(obj, f.name) for f in fields(obj)}
    else:
        state = getattr(obj, "__dict__", None)
    if state is None or callable(obj):
        return type(obj).__name__
    return (type(obj).__name__, plain(state, depth + 1, seen))


def view(config: RunConfig) -> Any:
    """What ``config``'s world takes of it: the UVS node's settings, or the built run."""
    if config.world in ("ros", "ros2"):
        settings = worlds.world(config.world).settings(config)
        return plain({f.name: getattr(settings, f.name) for f in fields(settings)} | {"config": 0})
    with build(config) as run:
        sensor = run.world.sensor
        return plain(
            {
                "description": run.description,
                "scene": run.world.scene,
                "start": run.world.arm.joint_positions(),
                "goal": run.goal,
                "clock": type(run.clock).__name__,
                "cameras": [(c.intrinsics, c.project(np.zeros(3))) for c in sensor.cameras],
                "source": run.source,
                "tracked": run.tracked,
                "truth": run.truth is None,
                "gui": run.gui is None,
            }
        )


CASES = [
    (world, path)
    for world in WORLDS
    for path in leaves()
    if path != "world" and path.split(".")[0] not in LOOP and (world, path) not in UNTRACED
]


def test_every_world_is_registered_and_an_unknown_one_names_them() -> None:
    assert set(worlds.WORLDS) == set(WORLDS)
    for name, module in worlds.WORLDS.items():
        assert callable(module.open), name
    with pytest.raises(ParameterError, match=", ".join(worlds.WORLDS)):
        worlds.world("gazebo")


def test_every_field_is_given_a_value() -> None:
    for world, path in CASES:
        changed(path, world)  # a field without a value here fails as a KeyError


@pytest.mark.parametrize(("world", "path"), CASES, ids=[f"{w}-{p}" for w, p in CASES])
def test_a_field_reaches_what_the_world_builds_or_is_refused(world: str, path: str) -> None:
    if world == "mujoco":
        pytest.importorskip("mujoco")
    value, needs = changed(path, world)
    try:
        config = validated(RunConfig, **merge(merge(BASES[world], needs), nested(path, value)))
    except ConfigError as refused:
        named = any(p.startswith(path) for p in refused.problems)
        assert named or not valid(merge(BASES[world], needs)), refused.problems
        return
    without = merge(BASES[world], needs)
    assert view(config) != base_view(without if valid(without) else BASES[world]), (
        f"{path} is ignored on world {world}"
    )


def valid(data: dict[str, Any]) -> bool:
    try:
        validated(RunConfig, **data)
    except ConfigError:
        return False
    return True


VIEWS: dict[str, Any] = {}


def base_view(data: dict[str, Any]) -> Any:
    """:func:`view` of ``data``, each configuration's once."""
    key = repr(sorted(data.items()))
    if key not in VIEWS:
        VIEWS[key] = view(validated(RunConfig, **data))
    return VIEWS[key]


def test_a_built_run_and_the_ros_sessions_are_sessions() -> None:
    from uvs.protocols import Session
    from uvs.ros.uvs_node import UvsSession
    from uvs.ros2.node import Ros2Session

    with build(validated(RunConfig, world="geometric")) as run:
        assert isinstance(run, Session)
    members = {"arm", "source", "layout", "goal", "target", "clock", "tracked", "close"}
    for session in (UvsSession, Ros2Session):
        declared = {f.name for f in fields(session)} | set(dir(session))
        assert members <= declared, (session.__name__, members - declared)


def test_build_refuses_what_the_world_does_not_take() -> None:
    ros = validated(RunConfig, world="ros")
    with pytest.raises(ParameterError, match="ros_args"):
        build(ros, ros_args=["-r", "a:=b"])
    geometric = validated(RunConfig, world="geometric")
    with pytest.raises(ParameterError, match="world"):
        build(ros, world=worlds.world("geometric").build(geometric))
