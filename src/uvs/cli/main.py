"""The ``uvs`` command line: parses, validates, wires the pieces. Bad input exits with status 2.

Each subcommand lives in its own module with ``register(subparsers)``, which adds its parser and
sets ``func`` (returns the exit status).
"""

from __future__ import annotations

import argparse
import logging
import sys

from uvs.cli import demo, dynamics, experiment, ros, servo, sim, track
from uvs.control.jacobian import DegenerateJacobianError
from uvs.errors import ConfigError, ParameterError
from uvs.ros.env import RosUnavailable

COMMANDS = (demo, experiment, servo, sim, track, ros, dynamics)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="uvs", description="Uncalibrated visual servoing.")
    parser.add_argument("-v", "--verbose", action="store_true", help="debug logging")
    sub = parser.add_subparsers(dest="command", required=True)
    for command in COMMANDS:
        command.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.WARNING)
    try:
        return args.func(args)
    except (ParameterError, ConfigError) as exc:
        print(f"uvs: error: {exc}", file=sys.stderr)
        return 2
    except RosUnavailable as exc:
        print(f"uvs: {exc}", file=sys.stderr)
        return 2
    except DegenerateJacobianError as exc:
        print(f"uvs: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
