"""Command-line flags as views of :class:`~uvs.runs.config.RunConfig`: each flag names a field,
takes its default and help from the model, and is set only when given; ``--set key=value``
reaches every field."""

from __future__ import annotations

import argparse
from typing import Any, Literal, get_args, get_origin

from pydantic import BaseModel

from uvs.runs.config import RunConfig, merge, parse_overrides

FIELD = "_uvs_field:"  # dest prefix of the flags bound to a configuration field


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    """Every subcommand's help: defaults shown, the epilog's examples kept as written."""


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
