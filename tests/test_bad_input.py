"""Every bad input is refused before anything is built or moves: one line naming the field or
flag, exit status 2, no traceback (property-based: hypothesis, derandomized).

The bad values are derived from what the code declares: the pydantic fields of RunConfig (their
types and bounds) and the argparse actions of every ``uvs`` subcommand (``choices``,
:class:`~uvs.cli.options.Number`, :class:`~uvs.cli.options.OutputPath`, or a RunConfig field).
In-process runs replace the entry points of the work (build, experiments, simulators, ROS,
tracking) by a function that fails the test, so a bad value that gets through is caught before
anything starts; a few subprocess runs check the real exit codes.
"""

from __future__ import annotations

import argparse
import importlib
import math
import os
import re
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any, Literal, get_args, get_origin

import annotated_types as at
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pydantic import BaseModel

from uvs.cli import main as cli
from uvs.cli.options import FIELD, Number, OutputPath, model_field
from uvs.errors import ConfigError, validated
from uvs.robots import robot
from uvs.runs.config import RunConfig

EXAMPLES = settings(
    max_examples=12,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
DOF = robot(RunConfig().arm.robot).dof
# list fields whose valid lengths come from cross-field checks (the defaults: 1 RGB-D camera)
LENGTHS = {
    "arm.start": {DOF},
    "target": {3},
    "ros.region": {2, 8},
    "ros2.region": {2, 8},
    "ros2.joints": {DOF},
}
NON_FINITE = [math.nan, math.inf, -math.inf]
WRONG_TYPES = st.sampled_from([{"a": 1}, [[1.0]], "word", ""])


# -- the configuration's fields -------------------------------------------------------------


def leaf_fields(model: type[BaseModel] = RunConfig, prefix: str = "") -> Iterator[str]:
    """Dotted paths of every field of ``model``, sections walked recursively."""
    for name, info in model.model_fields.items():
        if isinstance(info.annotation, type) and issubclass(info.annotation, BaseModel):
            yield from leaf_fields(info.annotation, f"{prefix}{name}.")
        else:
            yield prefix + name


def _bounds(metadata: list[Any]) -> tuple[float | None, float | None, bool, bool]:
    low = high = None
    low_open = high_open = False
    for m in metadata:
        if isinstance(m, at.Gt | at.Ge):
            low, low_open = (m.gt, True) if isinstance(m, at.Gt) else (m.ge, False)
        if isinstance(m, at.Lt | at.Le):
            high, high_open = (m.lt, True) if isinstance(m, at.Lt) else (m.le, False)
    return low, high, low_open, high_open


def _base(annotation: Any) -> Any:
    """``X`` of ``X | None``."""
    args = [a for a in get_args(annotation) if a is not type(None)]
    return args[0] if get_origin(annotation) is not Literal and len(args) == 1 else annotation


def out_of_range(kind: type, metadata: list[Any]) -> st.SearchStrategy:
    """Values a ``kind`` field with these bounds refuses: outside them, not finite (floats),
    fractional (ints), or not numbers at all."""
    low, high, low_open, high_open = _bounds(metadata)

    def inside(v: float) -> bool:
        above_low = low is None or (v > low if low_open else v >= low)
        return above_low and (high is None or (v < high if high_open else v <= high))

    options = [WRONG_TYPES, st.sampled_from(NON_FINITE if kind is float else [1.5, -0.5])]
    if low is not None or high is not None:
        ends = [v for v in (low, high) if v is not None]
        near = st.sampled_from(ends).flatmap(lambda e: st.sampled_from([e, e - 1, e + 1, -e]))
        numbers = st.integers() if kind is int else st.floats(allow_nan=False, allow_infinity=False)
        huge = st.sampled_from([10**30, -(10**30)] if kind is int else [1e300, -1e300])
        candidates = st.one_of(numbers, near, huge).map(kind)
        options.append(candidates.filter(lambda v: not inside(v)))
    return st.one_of(options)


def bad_value(path: str) -> st.SearchStrategy:
    """Values that ``path`` of RunConfig refuses (with every other field at its default)."""
    info = model_field(path)
    kind = _base(info.annotation)
    if kind is bool:
        return st.sampled_from(["maybe", 2, [True], {"a": 1}])
    if get_origin(kind) is Literal:
        choices = [str(c) for c in get_args(kind)]
        return st.one_of(st.text(max_size=12).filter(lambda t: t not in choices), WRONG_TYPES)
    if kind in (int, float):
        return out_of_range(kind, info.metadata)
    if kind is str:
        wrong = st.sampled_from([5, [1], {"a": 1}])
        patterns = [m.pattern for m in info.metadata if getattr(m, "pattern", None)]
        if patterns:
            misfits = [
                t
                for t in ["no slash", "/a b", "", "/a;rm", "a b"]
                if not all(re.search(p, t) for p in patterns)
            ]
            return st.one_of(wrong, st.sampled_from(misfits))
        return wrong
    if kind is Path:
        return st.sampled_from([5, [1], {"a": 1}])
    (item,) = get_args(kind)  # list[int] or list[float]
    lengths = LENGTHS.get(path, set(range(1, 8)))
    size = min(lengths)
    wrong_length = st.integers(0, 10).filter(lambda n: n not in lengths)
    options = [
        st.sampled_from(["word", 3, {"a": 1}]),
        wrong_length.map(lambda n: [1.0] * n),
        st.sampled_from(NON_FINITE).map(lambda v: [v] * size),
        st.just(["x"] * size),
    ]
    if item is int:  # joint numbers: distinct, 1 .. dof
        options += [st.just([]), st.sampled_from([[0], [DOF + 1], [2, 2], [1.5], [-1]])]
    if path == "arm.start":
        options.append(st.just([10.0] * DOF))
    if path == "target":
        options.append(st.just([-1.0, 0.0, 1.0]))
    return st.one_of(options)


def nested(path: str, value: Any) -> dict[str, Any]:
    *sections, leaf = path.split(".")
    out: dict[str, Any] = {leaf: value}
    for section in reversed(sections):
        out = {section: out}
    return out


FIELDS = list(leaf_fields())


def test_every_field_is_walked() -> None:
    assert {"seed", "servo.damping", "safety.max_step", "ros.region", "arm.start"} <= set(FIELDS)
    assert len(FIELDS) > 50


@pytest.mark.parametrize("path", FIELDS)
@EXAMPLES
@given(data=st.data())
def test_every_field_refuses_bad_values(path: str, data: st.DataObject) -> None:
    value = data.draw(bad_value(path))
    with pytest.raises(ConfigError) as err:
        validated(RunConfig, **nested(path, value))
    problems = err.value.problems  # one per bad element of a list
    assert all(p.startswith(path) and "\n" not in p for p in problems), problems


# -- every flag of every subcommand -----------------------------------------------------------


class Started(AssertionError):
    """A bad value got through: the work started."""


WORK = [
    "uvs.runs.build.build",
    "uvs.runs.build.build_world",
    "uvs.experiments.tables.run_experiment",
    "uvs.experiments.executor.run_task",
    "uvs.sim.mujoco.world.MujocoWorld.build",
    "uvs.dynamics.plant.SimulatedWam",
    "uvs.dynamics.evaluation.run_trial",
    "uvs.ros.env.check_master",
    "uvs.tracking.streams.track_frames",
]


HOLDERS = [
    "uvs.experiments.episode",
    "uvs.experiments.tables",
    "uvs.dynamics.feedforward",
    "uvs.dynamics.recording",
    "uvs.ros.recording",
    "uvs.ros.wam_client",
    "uvs.ros.uvs_node",
    "uvs.ros.launch",
    "uvs.sim.mujoco.picking",
]


@pytest.fixture
def nothing_starts(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> Path:
    """Every entry point of the work fails the test; the working directory is ``tmp_path``."""

    def started(*_args: object, **_kwargs: object) -> None:
        raise Started("the work started")

    for module in HOLDERS:  # imported first: they keep what they import from WORK's modules
        try:
            importlib.import_module(module)
        except ImportError:  # an optional part (mujoco, rospy, ...) not installed
            pass
    for target in WORK:
        try:
            monkeypatch.setattr(target, started)
        except (ImportError, AttributeError):  # an optional part (mujoco, ...) not installed
            pass
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    (tmp_path / "a_file").write_text("x")
    (tmp_path / "a_dir.json").mkdir()  # a folder where a file is expected, suffix or not
    (tmp_path / "empty.toml").write_text("")
    return tmp_path


BASE = {  # a command line each flag is added to (the positionals it needs)
    ("demo",): ["demo", "--world", "geometric"],
    ("servo",): ["servo", "--config", "empty.toml", "--world", "geometric"],
    ("experiment",): ["experiment", "model"],
    ("sim",): ["sim"],
    ("track",): ["track", "clip.mp4", "--box", "1,1,20,20"],
    ("dynamics", "collect"): ["dynamics", "collect", "d.json"],
    ("dynamics", "train"): ["dynamics", "train", "d.json", "--out", "m.json"],
    ("dynamics", "evaluate"): ["dynamics", "evaluate", "m.json", "d.json"],
    ("ros", "sim-wam"): ["ros", "sim-wam"],
    ("ros", "servo"): ["ros", "servo"],
    ("ros", "up"): ["ros", "up"],
    ("ros2", "sim"): ["ros2", "sim"],
    ("ros2", "servo"): ["ros2", "servo"],
    ("ros2", "up"): ["ros2", "up"],
}
NO_VALUE = (
    argparse._HelpAction,
    argparse._StoreConstAction,
    argparse._StoreTrueAction,
    argparse._StoreFalseAction,
    argparse.BooleanOptionalAction,
)
FREE_TEXT = {"--set", "--config"}  # --set: the fields above; --config: the files below


def leaf_parsers(
    parser: argparse.ArgumentParser, words: tuple[str, ...] = ()
) -> Iterator[tuple[tuple[str, ...], argparse.ArgumentParser]]:
    subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    if not subs:
        yield words, parser
    for sub in subs:
        for name, child in sub.choices.items():
            yield from leaf_parsers(child, (*words, name))


def flags() -> list[tuple[tuple[str, ...], str, argparse.Action]]:
    """(command words, flag, action) of every flag that takes a value."""
    out = []
    for name in cli.COMMANDS:
        for words, parser in leaf_parsers(cli.build_parser([name])):
            for action in parser._actions:
                if action.option_strings and not isinstance(action, NO_VALUE):
                    flag = action.option_strings[-1]
                    if flag not in FREE_TEXT:
                        out.append((words, flag, action))
    return out


def _declared(action: argparse.Action) -> bool:
    """Whether the flag says what it accepts (else only argparse's own checks apply)."""
    return (
        action.dest.startswith(FIELD)
        or action.choices is not None
        or isinstance(action.type, Number | OutputPath)
    )


def _text(value: Any) -> str:
    return repr(value) if isinstance(value, float) else str(value)


def bad_flag_values(action: argparse.Action) -> st.SearchStrategy[list[str]]:
    """Command-line words after the flag that it refuses."""
    if isinstance(action.type, OutputPath):
        wrong = ["a_file/x", "/proc/uvs/x", "a_file" if action.type.folder else "a_dir.json", ""]
        return st.sampled_from(wrong).map(lambda t: [t])
    if action.dest.startswith(FIELD):
        path = action.dest[len(FIELD) :]
        if action.nargs == "+":
            values = bad_value(path).filter(lambda v: isinstance(v, list))
            return values.map(lambda v: [_text(x) for x in v])
        return bad_value(path).map(lambda v: [_text(v)])
    if action.choices is not None:
        choices = [str(c) for c in action.choices]
        return st.text(max_size=12).filter(lambda t: t not in choices).map(lambda t: [t])
    number: Number = action.type
    bounds = [at.Ge(number.low) if not number.low_open else at.Gt(number.low)]
    bounds += [at.Le(number.high)] if number.high is not None else []
    values = out_of_range(number.kind, bounds).filter(lambda v: not isinstance(v, dict | list))
    return values.map(lambda v: [_text(v)])


FLAGS = flags()
DECLARED = [(w, f, a) for w, f, a in FLAGS if _declared(a)]
UNDECLARED = sorted(" ".join((*w, f)) for w, f, a in FLAGS if not _declared(a))


def test_every_flag_is_walked() -> None:
    names = {" ".join((*w, f)) for w, f, _ in FLAGS}
    assert {"demo --seed", "dynamics collect --count", "sim --out", "ros servo --region"} <= names
    assert {words for words, _, _ in FLAGS} == set(BASE)


FREE_FLAGS = {  # text checked by the command itself (names, addresses, regions, folders)
    "ros sim-wam --namespace",
    "ros sim-wam --camera-namespace",
    "ros sim-wam --address",
    "ros sim-wam --node-name",
    "ros servo --address",
    "ros up --address",
    "ros2 sim --ros-args",  # ROS 2 arguments, parsed and checked by rcl
    "ros2 servo --ros-args",
    "ros2 up --ros-args",
    "experiment --ray",
    "ros servo --rosparam",
    "ros2 sim --camera-namespace",
    "ros2 servo --camera-namespace",
    "ros2 up --camera-namespace",
    "ros up --ros-home",
    "ros up --tracker",
    "track --corners",
    "track --box",
    "track --point",
    "track --am",
    "track --ssm",
    "track --hierarchy",  # SSM names, checked by the tracker factory (check_hierarchy)
}
TO_DECLARE = {  # cli/track.py: plain int/str flags, still to declare with Number / OutputPath
    "track --resolution",
    "track --levels",
    "track --max-frames",
    "track --output",
}


def test_flags_that_declare_nothing_are_known() -> None:
    assert set(UNDECLARED) <= FREE_FLAGS | TO_DECLARE, UNDECLARED


def _named(line: str, flag: str, action: argparse.Action) -> bool:
    names = {flag, flag.lstrip("-"), flag.lstrip("-").replace("-", "_")}
    if action.dest.startswith(FIELD):
        names.add(action.dest[len(FIELD) :])
    return any(name in line for name in names)


@pytest.mark.parametrize(
    ("words", "flag", "action"), DECLARED, ids=[" ".join((*w, f)) for w, f, _ in DECLARED]
)
@EXAMPLES
@given(data=st.data())
def test_every_flag_refuses_bad_values(
    nothing_starts: Path,
    capsys: pytest.CaptureFixture,
    words: tuple[str, ...],
    flag: str,
    action: argparse.Action,
    data: st.DataObject,
) -> None:
    values = data.draw(bad_flag_values(action))
    argv = [*BASE[words], f"{flag}={values[0]}"] if action.nargs is None else [*BASE[words]]
    if action.nargs is not None:
        argv += [flag, *values]
    assert cli.main(argv) == 2, argv
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and _named(lines[0], flag, action), (argv, lines)
    assert not any(nothing_starts.glob("*/*-seed*")), "a run folder was made"


# -- files ------------------------------------------------------------------------------------

FILES = {  # configuration file contents that are refused, and a word of the reason
    "a directory": (None, "not a file"),
    "not UTF-8": (b"\xff\xfe[servo]", "UTF-8"),
    "not TOML": (b"world = [", "not TOML"),
    "nested 5000 deep": (b"a = " + b"[" * 5000 + b"]" * 5000, "nested"),
    "a bad field": (b"[servo]\ndamping = inf\n", "servo.damping"),
    "a bad section": (b"servo = 3\n", "servo"),
    "an unknown section": (b"[colour]\nred = 1\n", "colour"),
}


@pytest.mark.parametrize("name", list(FILES))
def test_bad_config_files(nothing_starts: Path, capsys: pytest.CaptureFixture, name: str) -> None:
    content, word = FILES[name]
    path = nothing_starts / "config.toml"
    if content is None:
        path.mkdir()
    else:
        path.write_bytes(content)
    assert cli.main(["servo", "--config", str(path)]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert word in line


# -- the real exit codes ----------------------------------------------------------------------

UVS = str(Path(sys.executable).with_name("uvs"))


@pytest.mark.parametrize(
    ("args", "name"),
    [
        (["demo", "--seed", "-1"], "seed"),
        (["demo", "--gui"], "gui"),
        (["demo", "--world", "geometric", "--out", "a_file"], "--out"),
        (["servo", "--config", "a_dir"], "config"),
        (["dynamics", "collect", "a_dir", "--count", "5"], "out"),
        (["sim", "--frames", "nan"], "--frames"),
    ],
)
def test_exit_status_and_one_line(tmp_path: Path, args: list[str], name: str) -> None:
    (tmp_path / "a_file").write_text("x")
    (tmp_path / "a_dir").mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    done = subprocess.run(
        [UVS, *args], capture_output=True, text=True, cwd=tmp_path, env=env, timeout=120
    )
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1 and name in lines[0], done.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_dir", "a_file"]  # nothing made


def test_a_window_needs_a_display_that_answers(monkeypatch: pytest.MonkeyPatch) -> None:
    import socket

    from uvs.interface.display import display_problem

    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.delenv("DISPLAY", raising=False)
    assert "DISPLAY" in display_problem()
    with socket.create_server(("127.0.0.1", 0)) as server:  # an X server's TCP port: 6000 + N
        number = server.getsockname()[1] - 6000
        monkeypatch.setenv("DISPLAY", f"127.0.0.1:{number}")
        assert display_problem() is None
    assert "no X server" in display_problem()
    monkeypatch.setenv("DISPLAY", "nonsense")
    assert "[host]:N" in display_problem()
