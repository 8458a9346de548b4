"""The ``uvs`` command line: parses, validates, wires the pieces. Bad input exits with status 2."""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path

from uvs.control.jacobian import DegenerateJacobianError
from uvs.control.servo import ServoConfig
from uvs.errors import ConfigError, ParameterError, validated

WORLDS = ("geometric",)  # mujoco and ros come with their issues


def _servo_args(parser: argparse.ArgumentParser) -> None:
    g = parser.add_argument_group("servo")
    g.add_argument("--mode", default="velocity", help="position or velocity")
    g.add_argument("--solver", default="pinv", help="pinv, qr, svd or dls")
    g.add_argument("--trajectory", default="bezier", help="line or bezier")
    g.add_argument("--waypoints", type=int, default=15)
    g.add_argument("--alpha", type=float, default=0.5, help="Broyden update scale, (0, 1]")
    g.add_argument("--step-duration", type=float, default=0.3, help="T of a velocity step (s)")
    g.add_argument("--max-joint-speed", type=float, default=0.5, help="velocity norm (rad/s)")
    g.add_argument("--max-steps", type=int, default=100)


def _servo_config(args: argparse.Namespace) -> ServoConfig:
    return validated(
        ServoConfig,
        mode=args.mode,
        solver=args.solver,
        trajectory=args.trajectory,
        waypoints=args.waypoints,
        alpha=args.alpha,
        step_duration=args.step_duration,
        max_joint_speed=args.max_joint_speed,
        max_steps=args.max_steps,
    )


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="uvs", description=__doc__)
    parser.add_argument("-v", "--verbose", action="store_true", help="debug logging")
    sub = parser.add_subparsers(dest="command", required=True)

    demo = sub.add_parser("demo", help="reach a target with the simulated 3-DOF WAM")
    demo.add_argument("--seed", type=int, default=0, help="same seed, same run")
    demo.add_argument("--out", type=Path, default=Path("runs"), help="where the run folder goes")
    demo.add_argument("--world", choices=WORLDS, default="geometric")
    demo.add_argument("--cameras", type=int, choices=(1, 2), default=2)
    demo.add_argument("--depth", action="store_true", help="add depth features (u, v, z)")
    demo.add_argument(
        "--target",
        type=float,
        nargs="+",
        metavar="Y",
        help="goal features (u v per camera [z]); default: a random reachable one",
    )
    _servo_args(demo)

    exp = sub.add_parser("experiment", help="run a servo experiment and print its table")
    from uvs.experiments.tables import EXPERIMENTS

    exp.add_argument("name", choices=sorted(EXPERIMENTS))
    exp.add_argument("--episodes", type=int, default=200)
    exp.add_argument("--seed", type=int, default=0)
    exp.add_argument("--mode", choices=("position", "velocity"), default=None)
    exp.add_argument("--json", action="store_true", help="one JSON object per row")
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.WARNING)
    try:
        if args.command == "demo":
            from uvs.cli.demo import run_demo

            summary = run_demo(
                args.seed,
                args.out,
                _servo_config(args),
                cameras=args.cameras,
                depth=args.depth,
                target=args.target,
            )
            return 0 if summary["success"] else 1
        from uvs.experiments.tables import format_table, run_experiment

        if args.episodes < 1:
            raise ParameterError("episodes", args.episodes, "an integer >= 1")
        rows = run_experiment(
            args.name, args.episodes, args.seed, mode=args.mode, progress=not args.json
        )
        if args.json:
            for row in rows:
                print(json.dumps(row))
        else:
            print(format_table(args.name, rows))
        return 0
    except (ParameterError, ConfigError) as exc:
        print(f"uvs: error: {exc}", file=sys.stderr)
        return 2
    except DegenerateJacobianError as exc:
        print(f"uvs: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
