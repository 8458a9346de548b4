"""The ``uvs`` command line: parses, validates, wires the pieces. Bad input exits with status 2,
a missing extra too (one line naming the install), an interrupt with 130 (one line).

Each subcommand lives in its own module with ``register(subparsers)``, which adds its parser and
sets ``func`` (returns the exit status). Only the chosen subcommand's module is imported, so
``uvs --help`` loads none of numpy, OpenCV, MuJoCo, torch or rospy. ``-v``/``-q`` go before or
after any subcommand and set the level of the ``uvs`` loggers only (not other libraries').
"""

from __future__ import annotations

import argparse
import importlib
import logging
import signal
import sys
from typing import NoReturn

from uvs import __version__

# name -> (module, one-line help); each module's register() uses the same help (tested)
COMMANDS = {
    "demo": ("uvs.cli.demo", "reach a target with the simulated WAM (the main job)"),
    "experiment": ("uvs.cli.experiment", "run a servo experiment and print its table"),
    "servo": ("uvs.cli.servo", "run the servo pipeline from a TOML configuration"),
    "sim": ("uvs.cli.sim", "record the simulated WAM scene (PNG frames or MP4)"),
    "track": ("uvs.cli.track", "track a region through a video and draw it"),
    "ros": ("uvs.cli.ros", "ROS 1 nodes"),
    "ros2": ("uvs.cli.ros2", "ROS 2 nodes: a simulated ros2_control arm + RealSense, the UVS node"),
    "dynamics": ("uvs.cli.dynamics", "data-driven inverse dynamics of the WAM"),
    "config": ("uvs.cli.config", "the effective run configuration (what --config reads)"),
}
# an optional module -> the extras that install it (any one of them)
EXTRAS = {
    "cv2": ("headless", "gui"),
    "mujoco": ("sim",),
    "torch": ("dynamics",),
    "ray": ("scale",),
    "rclpy": ("ros2",),
    "pyrealsense2": ("realsense",),
}
LEVELS = {"debug": logging.DEBUG, "quiet": logging.ERROR}  # default: warnings


def chosen_command(argv: list[str]) -> str | None:
    """The subcommand named in ``argv`` (the first word that is not an option), if known."""
    word = next((a for a in argv if not a.startswith("-")), None)
    return word if word in COMMANDS else None


class Parser(argparse.ArgumentParser):
    """An argument parser (its subcommands' too) whose errors are one line, exit status 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser(argv: list[str]) -> argparse.ArgumentParser:
    """The parser for ``argv``: the chosen subcommand registered in full, the others listed."""
    parser = Parser(prog="uvs", description="Uncalibrated visual servoing.")
    parser.add_argument("--version", action="version", version=f"uvs {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    chosen = chosen_command(argv)
    for name, (module, help_text) in COMMANDS.items():
        if name == chosen:
            importlib.import_module(module).register(sub)
        else:
            sub.add_parser(name, help=help_text)
    add_logging_flags(parser)
    return parser


def add_logging_flags(parser: argparse.ArgumentParser, top: bool = True) -> None:
    """``-v``/``-q`` on ``parser`` and every subcommand under it (a subcommand's keeps the
    value given before it)."""
    group = parser.add_mutually_exclusive_group()
    default = None if top else argparse.SUPPRESS
    for flags, level, text in (
        (("-v", "--verbose"), "debug", "debug messages of uvs"),
        (("-q", "--quiet"), "quiet", "errors only (no warnings) from uvs"),
    ):
        group.add_argument(
            *flags, dest="log_level", action="store_const", const=level, default=default, help=text
        )
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for child in action.choices.values():
                add_logging_flags(child, top=False)


def use_log_level(name: str | None) -> None:
    """Log the ``uvs`` loggers' records at ``name``'s level (default: warnings) to stderr."""
    logger = logging.getLogger("uvs")
    logger.setLevel(LEVELS.get(name, logging.WARNING))
    if not any(getattr(h, "uvs_cli", False) for h in logger.handlers):
        handler = logging.StreamHandler()
        handler.setFormatter(logging.Formatter("%(levelname)s %(name)s: %(message)s"))
        handler.uvs_cli = True
        logger.addHandler(handler)


def exit_status(exc: Exception) -> int | None:
    """Print an expected error on one line and return its exit status; None for anything else."""
    missing = missing_extra(exc)  # first: the imports below need OpenCV
    if missing is not None:
        return missing
    from uvs.errors import ConfigError, ParameterError
    from uvs.interface.gui import QuitRequested
    from uvs.ros.env import RosUnavailable
    from uvs.ros2.env import Ros2Unavailable

    expected = (
        ((ParameterError, ConfigError), "error: ", 2),
        ((RosUnavailable, Ros2Unavailable), "", 2),
        ((QuitRequested,), "quit before a task was picked: ", 1),
    )
    for classes, prefix, status in expected:
        if isinstance(exc, classes):
            print(f"uvs: {prefix}{exc}", file=sys.stderr)
            return status
    return None


def missing_extra(exc: Exception) -> int | None:
    """2 after one line naming the install, when ``exc`` is an optional module not installed."""
    module = (getattr(exc, "name", None) or "").partition(".")[0]
    if not isinstance(exc, ModuleNotFoundError) or module not in EXTRAS:
        return None
    install = " or ".join(f"pip install 'uvs-servo[{extra}]'" for extra in EXTRAS[module])
    print(f"uvs: this needs {module}, which is not installed: {install}", file=sys.stderr)
    return 2


def main(argv: list[str] | None = None) -> int:
    from uvs.cli.interrupt import EXIT_STATUS, handling_signals

    argv = sys.argv[1:] if argv is None else argv
    try:
        with handling_signals(signal.default_int_handler):  # SIGTERM as Ctrl-C
            return _run(argv)
    except KeyboardInterrupt as exc:  # outside a run, or a second interrupt within one
        print(f"uvs: {str(exc) or 'interrupted'}", file=sys.stderr)
        return EXIT_STATUS


def _run(argv: list[str]) -> int:
    try:
        try:
            args = build_parser(argv).parse_args(argv)
        except SystemExit as exc:  # --help (0) or a parse error, printed on one line (2)
            return exc.code if isinstance(exc.code, int) else 2
        use_log_level(args.log_level)
        return args.func(args)
    except Exception as exc:
        status = exit_status(exc)
        if status is None:
            raise
        return status


if __name__ == "__main__":
    sys.exit(main())
