"""What the ``uvs ros`` subcommands share: the address flag, the display check, the signals."""

from __future__ import annotations

import argparse
import re

from uvs.cli.interrupt import interrupt_on_signals as interrupt_on_signals  # the nodes' signals
from uvs.errors import ParameterError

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
