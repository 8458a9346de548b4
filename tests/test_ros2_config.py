"""The lab's names and settings on ROS 2: the ``ros2`` configuration and its flags, the UVS
node's parameters (declared from RunConfig, read from a params file), its status topic and its
stop/pause services, remappings, the graph's environment, and the ament package (its launch file
and params file)."""

from __future__ import annotations

import ast
import json
import os
import time
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import missing_dependency
from ros2_graph import private_graph, wait

try:
    import rclpy  # noqa: F401
    from sensor_msgs.msg import JointState
    from std_msgs.msg import String
    from std_srvs.srv import SetBool, Trigger
except ImportError as exc:  # pragma: no cover - depends on the machine
    missing_dependency(f"ROS 2 wheels ({exc}); pip install 'uvs-servo[ros2]'")

from uvs.control.stop import RunSignal
from uvs.errors import ConfigError, ParameterError, validated
from uvs.ros2 import env, params
from uvs.ros2.env import Graph, private_domain
from uvs.ros2.status import RunStatus
from uvs.runs.config import RunConfig, load_config
from uvs.runs.worlds.ros2 import settings as ros2_settings

ROOT = Path(__file__).parents[1]
PACKAGE = ROOT / "ros2" / "uvs_ros2"
PARAMS = PACKAGE / "config" / "params.yaml"
LAUNCH = PACKAGE / "launch" / "uvs.launch.py"


@pytest.fixture(autouse=True)
def environment() -> Iterator[None]:
    """Every test leaves the process environment as it found it (a Graph sets the DDS's)."""
    saved = dict(os.environ)
    yield
    os.environ.clear()
    os.environ.update(saved)


@pytest.fixture(scope="module")
def graph() -> Iterator[Graph]:
    with private_graph() as graph:
        yield graph


def _call(node, kind, name: str, request, timeout: float = 10.0):
    """Call service ``name`` from ``node`` (spinning in its own thread); the response."""
    client = node.create_client(kind, name)
    try:
        assert client.wait_for_service(timeout_sec=timeout), f"no service {name}"
        future = client.call_async(request)
        assert wait(future.done, timeout), f"no answer from {name}"
        return future.result()
    finally:
        node.destroy_client(client)


# the configuration: the lab's names


def test_the_lab_names_reach_the_controllers_through_set() -> None:
    """Every name is a ``--set ros2.<field>``; the preset fills in the rest; tf_prefix prefixes
    every joint; a position controller replaces the preset's trajectory controller."""
    from uvs.cli.options import overrides

    config = load_config(
        None,
        {
            "world": "ros2",
            "arm": {"robot": "ur5e"},
            **overrides(
                _args(
                    "ros2.tf_prefix=left_",
                    "ros2.velocity_controller=lab/velocity",
                    "ros2.joint_states=left/joint_states",
                    "ros2.controller=velocity",
                )
            ),
        },
    )
    settings = ros2_settings(config)
    controllers = settings.controllers()
    assert settings.interface == "velocity"
    assert controllers.joint_names[0] == "left_shoulder_pan_joint"
    assert controllers.velocity_topic == "lab/velocity/commands"
    assert controllers.position_topic == "scaled_joint_trajectory_controller/joint_trajectory"
    assert controllers.joint_states == "left/joint_states"
    joints = [f"j{i}" for i in range(1, 7)]
    config = RunConfig(
        world="ros2",
        arm={"robot": "ur5e"},
        ros2={"joints": joints, "position_controller": "forward_position_controller"},
    )
    controllers = ros2_settings(config).controllers()
    assert controllers.joints == tuple(joints) and controllers.trajectory is None
    assert controllers.position_topic == "forward_position_controller/commands"


def _args(*pairs: str):
    import argparse

    return argparse.Namespace(overrides=list(pairs))


@pytest.mark.parametrize(
    ("ros2", "field"),
    [
        ({"velocity_controller": "/absolute"}, "ros2.velocity_controller"),
        ({"joint_states": "two words"}, "ros2.joint_states"),
        ({"controller": "effort"}, "ros2.controller"),
        ({"tf_prefix": "left/"}, "ros2.tf_prefix"),
        ({"joints": ["a", "b"]}, "ros2.joints"),
        ({"joints": ["a"] * 6}, "ros2.joints"),
        (
            {"trajectory_controller": "jtc", "position_controller": "fpc"},
            "ros2.position_controller",
        ),
        ({"region": [1.0, 2.0, 3.0]}, "ros2.region"),
        ({"region": [300.0, 200.0]}, "ros2.region"),  # without a target
    ],
)
def test_bad_lab_names_are_refused_naming_the_field(ros2: dict, field: str) -> None:
    with pytest.raises((ConfigError, ParameterError), match=field.replace(".", r"\.")):
        validated(RunConfig, world="ros2", arm={"robot": "ur5e"}, ros2=ros2)


def test_servo_flags_are_the_configuration_and_ros_args_pass_through() -> None:
    """``uvs ros2 servo`` takes --region/--target, --gui and --controller as fields of the run,
    everything after --ros-args for rclpy; --gui with a region is refused before anything."""
    from uvs.cli.main import Parser
    from uvs.cli.ros2 import _config, register

    parser = Parser(prog="uvs")
    register(parser.add_subparsers(dest="command", required=True))
    region = ["306", "170", "337", "140", "367", "172", "336", "202"]
    args = parser.parse_args(
        ["ros2", "servo", "--robot", "ur5e", "--controller", "velocity", "--region", *region]
        + ["--target", "293", "37", "1.5", "--ros-args", "-r", "joint_states:=/lab/js"]
    )
    assert args.ros_args == ["-r", "joint_states:=/lab/js"]
    config = _config(args)
    assert (config.ros2.controller, config.arm.robot) == ("velocity", "ur5e")
    assert config.ros2.region == [float(v) for v in region] and config.target == [293, 37, 1.5]
    gui = ["ros2", "servo", "--gui", "--region", "1", "2", "--target", "1", "2", "1.5"]
    with pytest.raises((ConfigError, ParameterError), match=r"ros2\.region"):
        _config(parser.parse_args(gui))
    assert _config(parser.parse_args(["ros2", "servo", "--gui"])).gui
    sim = parser.parse_args(
        ["ros2", "sim", "--active-controller", "velocity", "--image-qos", "best_effort"]
    )
    assert (sim.active_controller, sim.image_qos, sim.ros_args) == ("velocity", "best_effort", [])
    with pytest.raises(SystemExit):
        parser.parse_args(["ros2", "sim", "--active-controller", "effort"])


# the node's parameters


def test_every_field_is_a_parameter_with_its_type_and_range() -> None:
    """The parameters are RunConfig's fields (no second list): every leaf of a dumped
    configuration, with the model's bounds."""

    def leaves(tree: dict, prefix: str = "") -> set[str]:
        out = set()
        for key, value in tree.items():
            out |= leaves(value, f"{prefix}{key}.") if isinstance(value, dict) else {prefix + key}
        return out

    declared = {p.name: p for p in params.parameters(RunConfig)}
    assert set(declared) == leaves(RunConfig().model_dump())
    alpha, steps = declared["servo.alpha"], declared["servo.max_steps"]
    assert (alpha.kind, alpha.low, alpha.high, alpha.constraints) == ("DOUBLE", 0, 1, "> 0")
    assert (steps.kind, steps.default) == ("INTEGER", 100)
    assert declared["arm.active_joints"].kind == "INTEGER_ARRAY"
    assert declared["ros2.joints"].kind == "STRING_ARRAY"
    assert declared["ros2.controller"].constraints == "one of trajectory, velocity"
    assert declared["recording.out"].default == "runs"


def test_the_node_declares_the_run_configuration_read_only(graph: Graph) -> None:
    """On a real node: each parameter holds the run's value (unset where it is none), with the
    model's description and range, and cannot be changed."""
    from rclpy.parameter import Parameter

    config = RunConfig(world="ros2", arm={"robot": "ur5e"}, servo={"alpha": 0.3})
    node = graph.node("declaring")
    params.declare(node, config)
    assert node.get_parameter("servo.alpha").value == 0.3
    assert node.get_parameter("arm.robot").value == "ur5e"
    assert node.get_parameter("ros2.controller").value == "trajectory"
    assert not node.has_parameter("nonexistent")
    described = node.describe_parameter("servo.alpha")
    assert described.read_only and "Broyden" in described.description
    (span,) = described.floating_point_range
    assert (span.from_value, span.to_value) == (0.0, 1.0)
    assert node.describe_parameter("ros2.domain").integer_range[0].to_value == 101
    refused = node.set_parameters([Parameter("servo.alpha", value=0.9)])
    assert not refused[0].successful and node.get_parameter("servo.alpha").value == 0.3
    unset = node.describe_parameter("arm.start")  # none: typed, no value
    assert unset.type == Parameter.Type.DOUBLE_ARRAY.value


def test_the_params_file_is_a_valid_run_configuration() -> None:
    """config/params.yaml, as rcl's own parser reads it for the node uvs_servo, is the same
    valid run configuration as its YAML."""
    given = yaml.safe_load(PARAMS.read_text())["uvs_servo"]["ros__parameters"]
    config = validated(RunConfig, **given)
    assert (config.world, config.arm.robot, config.ros2.preset) == ("ros2", "ur5e", "ur")
    assert params.from_arguments(["--params-file", str(PARAMS)], "uvs_servo") == given
    assert ros2_settings(config).controllers().joint_names[0] == "shoulder_pan_joint"


def test_a_params_file_and_flags_make_the_run_configuration(tmp_path: Path) -> None:
    """Parameters for uvs_servo (a params file, ``-p``), flags over them; an unknown key or a
    bad value is refused naming it; a params file rcl cannot read is a ConfigError."""
    from uvs.cli.main import Parser
    from uvs.cli.ros2 import _config, register

    path = tmp_path / "lab.yaml"
    path.write_text(
        "uvs_servo:\n  ros__parameters:\n    arm: {robot: ur5e}\n"
        "    ros2: {tf_prefix: left_, controller: velocity}\n    servo: {alpha: 0.25}\n"
        "other_node:\n  ros__parameters: {seed: 99}\n"
    )
    parser = Parser(prog="uvs")
    register(parser.add_subparsers(dest="command", required=True))

    def config(*argv: str) -> RunConfig:
        return _config(parser.parse_args(["ros2", "servo", *argv]))

    loaded = config("--alpha", "0.4", "--ros-args", "--params-file", str(path), "-p", "seed:=3")
    assert (loaded.arm.robot, loaded.ros2.tf_prefix, loaded.ros2.controller) == (
        "ur5e",
        "left_",
        "velocity",
    )
    assert (loaded.servo.alpha, loaded.seed) == (0.4, 3)  # the flag over the file
    with pytest.raises(ConfigError, match="servo.nonsense"):
        config("--ros-args", "-p", "servo.nonsense:=1.0")
    with pytest.raises(ConfigError, match="servo.alpha"):
        config("--ros-args", "-p", "servo.alpha:=7.0")
    with pytest.raises(ConfigError, match="--ros-args"):
        config("--ros-args", "--params-file", str(tmp_path / "missing.yaml"))


# status, stop and pause


class _Record:
    def __init__(self, **fields: object):
        self.__dict__.update(fields)


def test_status_topic_and_the_stop_and_pause_services(graph: Graph) -> None:
    """~/status follows the run's hooks (``held`` from the loop's ``on_hold``); ~/pause and
    ~/stop only set the run's signal (never blocking, never commanding the arm); a stop ends a
    pause, and a stopping run refuses one."""
    from uvs.control.records import Outcome

    signal = RunSignal()
    status = RunStatus(graph.node("uvs_servo_status"), signal)
    heard = []
    probe = graph.node("status_probe")
    from uvs.ros2.task import latched

    probe.create_subscription(
        String, "/uvs_servo_status/status", lambda m: heard.append(json.loads(m.data)), latched()
    )
    try:
        assert wait(lambda: heard and heard[-1]["phase"] == "connecting", 10.0)
        status.on_explore(_Record(motion=1, motions=6))
        status.on_step(_Record(phase="waypoint", step=1, image_error=12.345678))
        assert wait(lambda: heard[-1]["phase"] == "waypoint", 5.0)
        assert (heard[-1]["step"], heard[-1]["error"]) == (1, 12.346)
        assert not signal.requested and not signal.paused

        answer = _call(probe, SetBool, "/uvs_servo_status/pause", SetBool.Request(data=True))
        assert answer.success and signal.paused and not signal.requested
        assert wait(lambda: heard[-1]["paused"] and not heard[-1]["held"], 5.0)
        status.on_hold(True)  # the loop stopped the arm and holds
        assert wait(lambda: heard[-1]["held"], 5.0)
        answer = _call(probe, SetBool, "/uvs_servo_status/pause", SetBool.Request(data=False))
        assert answer.success and not signal.paused
        status.on_hold(False)
        assert wait(lambda: not heard[-1]["held"] and not heard[-1]["paused"], 5.0)

        _call(probe, SetBool, "/uvs_servo_status/pause", SetBool.Request(data=True))
        answer = _call(probe, Trigger, "/uvs_servo_status/stop", Trigger.Request())
        assert answer.success and signal.requested and not signal.paused  # it ends the pause
        assert signal.reason == "the stop service"
        refused = _call(probe, SetBool, "/uvs_servo_status/pause", SetBool.Request(data=True))
        assert not refused.success and "stopping" in refused.message and not signal.paused

        status.on_end(
            _Record(steps=7, final_image_error=0.5, outcome=Outcome.STOPPED, reason="stopped")
        )
        assert wait(lambda: heard[-1]["phase"] == "ended", 5.0)
        assert (heard[-1]["outcome"], heard[-1]["step"]) == ("stopped", 7)
    finally:
        status.close()
    status.publish(phase="late")  # after the close: dropped, no InvalidHandle
    assert heard[-1]["phase"] == "ended"


def test_the_overlay_publisher_drops_a_frame_after_its_close(graph: Graph) -> None:
    """The tracking thread may hand over a frame while the run closes: it is dropped."""
    from uvs.features.layout import FeatureLayout
    from uvs.ros2.overlay_topic import ros2_overlay

    frames = ros2_overlay(graph.node("overlay_close"), FeatureLayout.points([(4, 4)]))
    frames.close()
    frames.publish(np.zeros((4, 4, 3), np.uint8), 0.0)


# names that remap, the graph's environment


def test_node_relative_names_remap_with_ros_args() -> None:
    """``--ros-args -r`` (uvs ros2 servo passes them to its graph) remaps every node's
    node-relative topics; a namespace prefixes them."""
    domain = private_domain()
    with Graph(domain, args=["-r", "joint_states:=/lab/joint_states"]) as remapped:
        node = remapped.node("remapped")
        assert node.create_subscription(JointState, "joint_states", print, 1).topic_name == (
            "/lab/joint_states"
        )
    with Graph(domain, args=["-r", "__ns:=/left"]) as spaced:
        node = spaced.node("spaced")
        topic = node.create_publisher(JointState, "joint_states", 1).topic_name
        assert topic == "/left/joint_states"


def test_a_labs_dds_settings_are_kept_and_uvs_graphs_are_loopback(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The user's RMW, profile and domain stay when they set them; without any, uvs's loopback
    profile; a graph uvs starts itself (private) is always loopback."""
    for name in (*env.GRAPH_VARIABLES, "ROS_DOMAIN_ID"):
        monkeypatch.delenv(name, raising=False)
    env.use_environment(None)
    assert os.environ["RMW_IMPLEMENTATION"] == "rmw_fastrtps_cpp"
    assert os.environ["FASTDDS_DEFAULT_PROFILES_FILE"].endswith(env.PROFILE_NAME)
    for name in env.GRAPH_VARIABLES:
        monkeypatch.delenv(name, raising=False)
    monkeypatch.setenv("RMW_IMPLEMENTATION", "rmw_cyclonedds_cpp")
    monkeypatch.setenv("ROS_DOMAIN_ID", "42")
    assert env.use_environment(None) == {}
    assert os.environ["RMW_IMPLEMENTATION"] == "rmw_cyclonedds_cpp"
    assert "FASTDDS_DEFAULT_PROFILES_FILE" not in os.environ
    assert os.environ["ROS_DOMAIN_ID"] == "42"
    env.use_environment(7)  # --domain over the environment's
    assert os.environ["ROS_DOMAIN_ID"] == "7"
    monkeypatch.delenv("RMW_IMPLEMENTATION")
    monkeypatch.setenv("FASTDDS_DEFAULT_PROFILES_FILE", "/lab/profile.xml")
    env.use_environment(None)
    assert os.environ["FASTDDS_DEFAULT_PROFILES_FILE"] == "/lab/profile.xml"
    env.use_loopback(9)  # uvs ros2 up, the tests
    assert os.environ["FASTDDS_DEFAULT_PROFILES_FILE"].endswith(env.PROFILE_NAME)
    assert os.environ["ROS_DOMAIN_ID"] == "9"


# the ament package


def test_the_package_is_an_ament_python_package() -> None:
    root = ET.parse(PACKAGE / "package.xml").getroot()
    assert root.get("format") == "3" and root.findtext("name") == "uvs_ros2"
    assert root.find("export/build_type").text == "ament_python"
    depends = {e.text for e in root.findall("exec_depend")}
    assert {"launch", "launch_ros", "rclpy", "std_srvs"} <= depends
    assert (PACKAGE / "resource" / "uvs_ros2").exists()
    setup = (PACKAGE / "setup.py").read_text()
    assert "uvs_servo = uvs_ros2.servo:main" in setup
    assert "launch/*.launch.py" in setup and "config/*.yaml" in setup
    assert "install_scripts=$base/lib/uvs_ros2" in (PACKAGE / "setup.cfg").read_text()


def test_the_launch_file_declares_its_arguments_and_passes_the_given_ones() -> None:
    """launch/uvs.launch.py parses (the launch packages are not on PyPI: its syntax tree), has
    generate_launch_description and the lab's arguments, starts uvs_servo with the params
    file, and turns the given arguments into uvs ros2 servo flags (its own function, run)."""
    try:
        import launch  # noqa: F401
    except ImportError:
        pass
    else:  # a ROS 2 installation: the real thing
        import importlib.util

        spec = importlib.util.spec_from_file_location("uvs_launch", LAUNCH)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        assert module.generate_launch_description().entities
    tree = ast.parse(LAUNCH.read_text())
    functions = {f.name: f for f in tree.body if isinstance(f, ast.FunctionDef)}
    assert "generate_launch_description" in functions
    (arguments,) = [
        n.value for n in tree.body if isinstance(n, ast.Assign) and n.targets[0].id == "ARGUMENTS"
    ]
    names = set(ast.literal_eval(arguments))
    assert {"robot", "controller", "tf_prefix", "camera", "params_file"} <= names
    assert {"driver_launch", "camera_launch"} <= names
    assert 'executable="uvs_servo"' in LAUNCH.read_text()
    space: dict = {}
    source = ast.Module([ast.Import([ast.alias("shlex")]), functions["servo_arguments"]], [])
    exec(compile(ast.fix_missing_locations(source), str(LAUNCH), "exec"), space)
    flags = space["servo_arguments"]("ur5e", "velocity", "left_", "", "--gui --out 'my runs'")
    assert flags == [
        "--robot",
        "ur5e",
        "--controller",
        "velocity",
        "--set",
        "ros2.tf_prefix=left_",
        "--gui",
        "--out",
        "my runs",
    ]
    assert space["servo_arguments"]("", "", "", "", "") == []
    from uvs.cli.main import Parser
    from uvs.cli.ros2 import _config, register

    parser = Parser(prog="uvs")
    register(parser.add_subparsers(dest="command", required=True))
    config = _config(parser.parse_args(["ros2", "servo", *flags[:6]]))
    assert (config.arm.robot, config.ros2.controller, config.ros2.tf_prefix) == (
        "ur5e",
        "velocity",
        "left_",
    )


# the GUI pick and the services in a run


@pytest.mark.slow
def test_servo_gui_picks_on_ros2_and_the_pause_service_holds_the_arm(
    graph: Graph, xvfb_display: str, tmp_path: Path
) -> None:
    """``uvs ros2 servo --gui`` on the simulated system: the user picks the cube face's corners
    and the target in the window (as on ROS 1); during the run /uvs_servo/pause makes the loop
    hold the arm still (no step meanwhile) until resumed, and /uvs_servo/stop ends the run as
    stopped, recorded."""
    import shutil
    import subprocess
    import sys

    from conftest import require
    from test_gui import Xdo, wait_for

    require("mujoco")
    if shutil.which("xdotool") is None:  # pragma: no cover
        missing_dependency("xdotool, to drive the window (Debian xdotool)")
    from uvs.ros2.controllers import preset
    from uvs.ros2.sim_mujoco import MujocoSystem
    from uvs.ros2.task import latched
    from uvs.runs.build import demo_world

    world, task = demo_world(0)
    corners, goal = task.regions[0], task.goal
    system = MujocoSystem(graph.node("gui_sim"), world, task, preset("wam7"), sim_time=True)
    states, statuses = [], []
    probe = graph.node("gui_probe")
    probe.create_subscription(
        JointState, "/joint_states", lambda m: states.append((time.monotonic(), m.position)), 10
    )
    probe.create_subscription(
        String, "/uvs_servo/status", lambda m: statuses.append(json.loads(m.data)), latched()
    )

    def moved(start: float, end: float) -> float:
        window = np.array([q for t, q in list(states) if start <= t <= end])
        return float(np.abs(window - window[0]).max()) if len(window) > 1 else 0.0

    def status(key: str, value: object) -> bool:
        return bool(statuses) and statuses[-1].get(key) == value

    log = tmp_path / "servo.out"
    system.start()
    env = {**os.environ, "DISPLAY": xvfb_display, "QT_QPA_PLATFORM": "xcb"}
    argv = [sys.executable, "-m", "uvs.cli.ros2", "servo", "--gui", "--no-depth", "--sim-time"]
    argv += ["--domain", str(graph.context.get_domain_id()), "--mode", "position"]
    argv += ["--out", str(tmp_path / "runs"), "--max-steps", "60"]
    try:
        with log.open("w") as out:
            servo = subprocess.Popen(
                argv, env={**env, "XDG_CACHE_HOME": str(tmp_path / "cache")}, stdout=out
            )
        try:
            x = Xdo(xvfb_display, "uvs ros2 servo: camera /camera/camera")
            x.id  # noqa: B018 (waits until the window is mapped)
            x.key_taken("c")
            for corner in corners:
                x.click_taken(*corner)
            x.click_taken(*goal[:2])
            x.key_taken("Return")
            wait_for(lambda: status("phase", "waypoint"), 300.0)  # explored, servoing
            assert _call(probe, SetBool, "/uvs_servo/pause", SetBool.Request(data=True)).success
            wait_for(lambda: status("held", True), 120.0)  # after the motion under way
            held, step = time.monotonic(), statuses[-1]["step"]
            time.sleep(3.0)
            assert moved(held, time.monotonic()) < 2e-3  # the arm held still
            assert statuses[-1]["step"] == step
            assert _call(probe, SetBool, "/uvs_servo/pause", SetBool.Request(data=False)).success
            wait_for(lambda: statuses[-1]["step"] > step, 120.0)  # it went on
            assert _call(probe, Trigger, "/uvs_servo/stop", Trigger.Request()).success
            servo.wait(timeout=120.0)
        finally:
            if servo.poll() is None:
                servo.kill()
                servo.wait()
    finally:
        system.close()
    text = log.read_text()
    assert "Traceback" not in text, text[-3000:]
    (folder,) = (tmp_path / "runs").iterdir()
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["outcome"] == "stopped" and "the stop service" in summary["reason"], summary
    wait_for(lambda: status("phase", "ended"), 10.0)
    assert statuses[-1]["outcome"] == "stopped"


@pytest.mark.slow
def test_up_starts_the_sim_with_the_controller_the_servo_drives(tmp_path: Path) -> None:
    """``uvs ros2 up --controller velocity``: the sim's one active controller is the forward
    velocity controller, and the run (exploration included) goes through it."""
    import subprocess
    import sys

    from conftest import require

    require("mujoco")
    logs, out = tmp_path / "sim.log", tmp_path / "runs"
    done = subprocess.run(
        [sys.executable, "-m", "uvs.cli.ros2", "up", "--controller", "velocity"]
        + ["--max-steps", "2", "--logs", str(logs), "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, "XDG_CACHE_HOME": str(tmp_path / "cache")},
    )
    sim = logs.read_text()
    assert "(velocity controller active)" in sim, sim
    (folder,) = out.iterdir()
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["config"]["ros2"]["controller"] == "velocity"
    assert summary["outcome"] in ("step_budget", "reached"), done.stdout + done.stderr + sim
