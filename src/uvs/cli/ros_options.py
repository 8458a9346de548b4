"""What the ``uvs ros`` subcommands share: the address flag, the display check, the signals."""

from __future__ import annotations

import argparse
import re
from collections.abc import Sequence
from typing import Any, Literal, get_args, get_origin

from pydantic import BaseModel

from uvs.cli.interrupt import interrupt_on_signals as interrupt_on_signals  # the nodes' signals
from uvs.cli.options import Number
from uvs.errors import ParameterError, validated

ADDRESS_HELP = (
    "the address this node binds and advertises (ROS_IP/ROS_HOSTNAME; default: theirs if set, "
    "else 127.0.0.1: loopback only)"
)


def address(text: str) -> str:
    """An argparse ``type``: an address other machines can reach this one at."""
    from uvs.ros.env import check_address

    try:
        return check_address(text)
    except ParameterError as exc:
        raise argparse.ArgumentTypeError(f"{text!r} is invalid: expected {exc.allowed}") from None


def node_name(text: str) -> str:
    """An argparse ``type``: a ROS base name (a letter, then letters, digits and underscores)."""
    if not re.fullmatch(r"[A-Za-z][A-Za-z0-9_]*", text):
        raise argparse.ArgumentTypeError(
            f"{text!r} is invalid: expected a letter, then letters, digits or underscores"
        )
    return text


def check_display() -> None:
    from uvs.interface.display import display_problem

    problem = display_problem()
    if problem is not None:
        raise ParameterError("gui", True, f"a display ({problem})")


def add_sim_fields(
    parser: argparse._ActionsContainer,
    model: type[BaseModel],
    only: Sequence[str] | None = None,
    **flags: dict[str, Any],
) -> None:
    """A flag ``--field-name`` for every field (or those named ``only``) of the simulated robot
    side's ``model`` (:mod:`uvs.runs.sim_side`) with its default, help, choices and range;
    ``flags`` adds argparse options per field name. Booleans are ``--field-name`` /
    ``--no-field-name``. :func:`sim_config` makes the model of them."""
    for name, info in model.model_fields.items():
        if only is not None and name not in only:
            continue
        kinds = [t for t in get_args(info.annotation) or (info.annotation,) if t is not type(None)]
        options: dict[str, Any] = {"type": kinds[0]}
        if info.annotation is bool:
            options = {"action": argparse.BooleanOptionalAction}
        elif get_origin(info.annotation) is Literal:
            options = {"choices": kinds}
        elif kinds[0] in (int, float):
            options = {"type": _number(kinds[0], info.metadata)}
        options.update(flags.get(name, {}))
        flag = "--" + name.replace("_", "-")
        parser.add_argument(flag, dest=name, default=info.default, help=info.description, **options)


def _number(kind: type, metadata: list[Any]) -> Number:
    """The argparse type of a number field with ``metadata``'s bounds (annotated_types)."""
    bounds = {type(m).__name__: getattr(m, type(m).__name__.lower(), None) for m in metadata}
    low = bounds.get("Gt", bounds.get("Ge"))
    return Number(kind, low, bounds.get("Le"), low_open="Gt" in bounds)


def sim_config(model: type[BaseModel], args: argparse.Namespace) -> Any:
    """The ``model`` of :func:`add_sim_fields`' flags in ``args``, its defaults for the fields
    without one (ConfigError: every bad field at once)."""
    given = {name: getattr(args, name) for name in model.model_fields if hasattr(args, name)}
    return validated(model, **given)
