"""Command-line flags as views of :class:`~uvs.runs.config.RunConfig`: each flag names a field,
takes its default and help from the model, and is set only when given; ``--set key=value``
reaches every field. The other flags declare what they accept (:class:`Number`,
:class:`OutputPath`, ``choices``), so a bad value is refused while parsing, naming the flag."""

from __future__ import annotations

import argparse
import math
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, get_args, get_origin

from pydantic import BaseModel

from uvs.errors import ParameterError
from uvs.runs.config import MAX_SEED, RunConfig, merge, parse_overrides

FIELD = "_uvs_field:"  # dest prefix of the flags bound to a configuration field


class HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Every subcommand's help: the epilog's examples kept as written, and a flag's default
    shown when it has one and its help does not already say it (not for a switch such as
    ``--no-servo``, whose default is just its absence)."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if "default" in text or action.default in (None, argparse.SUPPRESS) or action.nargs == 0:
            return text
        return f"{text} (default: %(default)s)"


@dataclass(frozen=True)
class Number:
    """An argparse ``type``: a finite ``kind`` (int or float) in ``[low, high]`` (``low``
    excluded when ``low_open``; None: unbounded)."""

    kind: type = int
    low: float | None = None
    high: float | None = None
    low_open: bool = False

    def __call__(self, text: str) -> int | float:
        try:
            value = self.kind(text)
        except ValueError:
            value = None
        if value is None or not self.accepts(value):
            raise argparse.ArgumentTypeError(f"{text!r} is invalid: expected {self.allowed}")
        return value

    def accepts(self, value: float) -> bool:
        low, high = self.low, self.high
        return (
            math.isfinite(value)
            and (low is None or (value > low if self.low_open else value >= low))
            and (high is None or value <= high)
        )

    @property
    def allowed(self) -> str:
        bounds = [f"{'>' if self.low_open else '>='} {self.low!r}"] if self.low is not None else []
        bounds += [f"<= {self.high!r}"] if self.high is not None else []
        return " ".join(["an integer" if self.kind is int else "a number", " and ".join(bounds)])


SEED = Number(int, 0, MAX_SEED)


@dataclass(frozen=True)
class OutputPath:
    """An argparse ``type``: a path this command can write, checked before any work: a file
    (written with ``suffix`` if given), or with ``folder`` a folder (made if missing), except
    that a path ending in ``file_suffix`` is a file."""

    folder: bool = False
    file_suffix: str | None = None
    suffix: str | None = None

    def __call__(self, text: str) -> Path:
        if not text.strip():
            raise argparse.ArgumentTypeError(f"{text!r} is invalid: expected a path")
        path = Path(text) if self.suffix is None else Path(text).with_suffix(self.suffix)
        folder = self.folder and path.suffix.lower() != self.file_suffix
        problem = output_problem(path, folder)
        if problem is not None:
            raise argparse.ArgumentTypeError(f"{text!r} is invalid: {problem}")
        return path


def output_problem(path: Path, folder: bool = False) -> str | None:
    """Why ``path`` cannot be written as a file (or a folder), or None; creates nothing."""
    if path.exists() and folder != path.is_dir():
        return "a file, expected a folder" if folder else "a folder, expected a file"
    if path.exists() and not folder:
        try:
            path.open("ab").close()  # appends nothing: only asks for write access
        except OSError as exc:
            return f"not writable ({exc.strerror})"
        return None
    where = next(p for p in (path.absolute(), *path.absolute().parents) if p.exists())
    if not where.is_dir():
        return f"{where} is a file"
    try:
        tempfile.TemporaryFile(dir=where).close()
    except OSError as exc:
        return f"cannot write in {where} ({exc.strerror})"
    return None


def check_output(name: str, path: Path, folder: bool = False) -> Path:
    """``path`` if it can be written (else a ParameterError naming ``name``)."""
    problem = output_problem(Path(path), folder)
    if problem is not None:
        raise ParameterError(
            name, str(path), f"a writable {'folder' if folder else 'file'} ({problem})"
        )
    return Path(path)


def model_field(path: str) -> Any:
    """The pydantic field at dotted ``path`` of RunConfig (e.g. ``servo.alpha``)."""
    model: type[BaseModel] = RunConfig
    *sections, leaf = path.split(".")
    for section in sections:
        model = model.model_fields[section].annotation
    return model.model_fields[leaf]


def add_field(parser: argparse._ActionsContainer, flag: str, path: str, **kwargs: Any) -> None:
    """``flag`` sets the configuration field ``path``; its help shows the model's default and
    choices. The model validates the value (every bad field reported at once)."""
    info = model_field(path)
    text = kwargs.pop("help", None) or info.description or path.split(".")[-1]
    text, _, implied = text.partition("; default: ")  # e.g. "...; default: the scene's"
    shown = kwargs.pop("default_text", None) or implied or _shown(info.default)
    options = _choices(info.annotation)
    if options and "action" not in kwargs:
        text += f"; one of {', '.join(map(str, options))}"
    if "action" not in kwargs or kwargs["action"] == "append":
        kwargs.setdefault("metavar", path.split(".")[-1].upper())
    parser.add_argument(
        flag,
        dest=FIELD + path,
        default=argparse.SUPPRESS,
        help=f"{text} (default: {shown}; --set {path}=...)",
        **kwargs,
    )


def _shown(default: Any) -> str:
    return "none" if default is None else str(default)


def _choices(annotation: Any) -> tuple[Any, ...]:
    """The values of a Literal (or Optional Literal) annotation, else ()."""
    if get_origin(annotation) is Literal:
        return get_args(annotation)
    for arg in get_args(annotation):
        if get_origin(arg) is Literal:
            return get_args(arg)
    return ()


def add_set(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="set any configuration field, e.g. --set servo.alpha=0.3 --set tracker.name=lmes "
        "(repeatable; applied last)",
    )


def add_servo_fields(parser: argparse.ArgumentParser) -> None:
    """The servo's most used choices (every other one through ``--set servo.KEY=VALUE``)."""
    g = parser.add_argument_group("servo")
    add_field(g, "--mode", "servo.mode")
    add_field(g, "--solver", "servo.solver")
    add_field(g, "--trajectory", "servo.trajectory")
    add_field(g, "--waypoints", "servo.waypoints", type=int)
    add_field(g, "--alpha", "servo.alpha", type=float)
    add_field(g, "--step-duration", "servo.step_duration", type=float)
    add_field(g, "--max-joint-speed", "servo.max_joint_speed", type=float)
    add_field(g, "--max-steps", "servo.max_steps", type=int)
    add_field(g, "--delta", "jacobian.delta", type=float)


def overrides(args: argparse.Namespace) -> dict[str, Any]:
    """The fields the flags set (as a nested dict), then ``--set``'s."""
    nested: dict[str, Any] = {}
    for dest, value in vars(args).items():
        if dest.startswith(FIELD):
            node = nested
            *sections, leaf = dest[len(FIELD) :].split(".")
            for section in sections:
                node = node.setdefault(section, {})
            node[leaf] = list(value) if isinstance(value, tuple) else value
    return merge(nested, parse_overrides(getattr(args, "overrides", [])))


def joints_flag(parser: argparse._ActionsContainer) -> None:
    add_field(
        parser,
        "--joints",
        "arm.active_joints",
        type=int,
        nargs="+",
        metavar="J",
        default_text="the scene's",
        help="active joints, numbered from 1 as on the WAM",
    )


def gui_flag(parser: argparse._ActionsContainer) -> None:
    """``--gui`` of a ROS UVS node: the pick in a window, then the run shown there."""
    add_field(
        parser,
        "--gui",
        "gui",
        action="store_const",
        const=True,
        help="pick the region (p: a point, c: 4 corners) and the target in a window, then watch "
        "the run there (space pause, s stop, q quit)",
    )
