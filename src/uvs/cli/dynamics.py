"""``uvs dynamics collect|train|evaluate``: record joint states, fit a torque model, score it."""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from uvs.dynamics.samples import Samples
    from uvs.robots import RobotDescription

import argparse
import sys

import numpy as np

from uvs.cli.options import SEED, HelpFormatter, Number, OutputPath
from uvs.dynamics.registry import KINDS
from uvs.errors import Fault, ParameterError
from uvs.robots import ROBOTS

MAX_SETPOINTS = 100_000  # about a day of simulated set-points
MAX_SECONDS = 86_400.0
PLOTS = (".png", ".pdf", ".svg")  # --plot formats


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser(
        "dynamics",
        help="data-driven inverse dynamics of the WAM",
        epilog="examples:\n  uvs dynamics collect multi.json\n"
        "  uvs dynamics train multi.json --model hybrid --out hybrid.json\n"
        "  uvs dynamics evaluate hybrid.json fourier.json --plot torque.png",
        formatter_class=HelpFormatter,
    )
    commands = parser.add_subparsers(dest="dynamics_command", required=True)

    collect = commands.add_parser(
        "collect",
        help="record an excitation to a JSON dataset",
        epilog="examples:\n  uvs dynamics collect multi.json --count 1000\n"
        "  uvs dynamics collect j2.json --joint 2\n"
        "  uvs dynamics collect fourier.json --excitation fourier --seconds 60",
        formatter_class=HelpFormatter,
    )
    collect.add_argument("out", type=OutputPath(), help="dataset file (.json or .json.gz)")
    collect.add_argument(
        "--source", choices=("sim", "ros"), default="sim", help="the MuJoCo WAM or /wam over ROS"
    )
    collect.add_argument(
        "--excitation",
        choices=("setpoints", "fourier"),
        default="setpoints",
        help="normally distributed set-points (the seed's) or a Fourier trajectory",
    )
    collect.add_argument(
        "--count", type=Number(int, 1, MAX_SETPOINTS), default=1000, help="set-points"
    )
    collect.add_argument(
        "--joint", type=Number(int, 1, 7), default=None, help="move only this joint (1-7)"
    )
    collect.add_argument(
        "--spread", type=Number(float, 0, 1, low_open=True), default=0.25, help="std / half range"
    )
    collect.add_argument(
        "--seconds",
        type=Number(float, 0, MAX_SECONDS, low_open=True),
        default=120.0,
        help="Fourier duration; over ROS the recording's (s)",
    )
    collect.add_argument("--seed", type=SEED, default=0, help="the excitation's random seed")
    collect.add_argument("--robot", choices=sorted(ROBOTS), default="wam7", help="the robot")
    collect.set_defaults(func=run_collect)

    train = commands.add_parser(
        "train",
        help="fit a model on datasets (split by segment)",
        epilog="examples:\n  uvs dynamics train multi.json --model physics --out physics.json\n"
        "  uvs dynamics train multi.json --model mlp --split shuffled --out mlp.json",
        formatter_class=HelpFormatter,
    )
    train.add_argument("datasets", nargs="+", help="dataset files")
    train.add_argument("--model", choices=KINDS, default="hybrid", help="the model kind")
    train.add_argument(
        "--out",
        type=OutputPath(suffix=".json"),
        required=True,
        help="model file (.json is appended)",
    )
    train.add_argument(
        "--split",
        choices=("segment", "shuffled"),
        default="segment",
        help="validation by whole trajectory segments, or by shuffled samples (the seed's)",
    )
    train.add_argument("--seed", type=SEED, default=0, help="split and initialisation seed")
    train.add_argument("--robot", choices=sorted(ROBOTS), default="wam7", help="the robot")
    train.set_defaults(func=run_train)

    evaluate = commands.add_parser(
        "evaluate",
        help="score a saved model on datasets",
        epilog="examples:\n  uvs dynamics evaluate hybrid.json fourier.json --plot torque.png",
        formatter_class=HelpFormatter,
    )
    evaluate.add_argument("model", help="a model file saved by train")
    evaluate.add_argument("datasets", nargs="+", help="dataset files")
    evaluate.add_argument(
        "--plot", type=OutputPath(), default=None, help="PNG of predicted vs measured torque"
    )
    evaluate.add_argument("--robot", choices=sorted(ROBOTS), default="wam7", help="the robot")
    evaluate.set_defaults(func=run_evaluate)


def run_collect(args: argparse.Namespace) -> int:
    from uvs.dynamics.dataset import save_dataset
    from uvs.dynamics.excitation import fourier_trajectory, gaussian_setpoints

    robot = ROBOTS[args.robot]()
    rng = np.random.default_rng(args.seed)
    joint = None if args.joint is None else robot.joint_index(args.joint)
    points = gaussian_setpoints(robot, rng, args.count, spread=args.spread, joint=joint)
    if args.source == "ros":
        traj = fourier_trajectory(robot, rng) if args.excitation == "fourier" else None
        data = _collect_over_ros(robot, points, traj, args.seconds)
        if data is None:
            return 1
    else:
        from uvs.dynamics.plant import SimulatedWam
        from uvs.dynamics.recording import record_fourier, record_setpoints

        wam = SimulatedWam(robot)
        if args.excitation == "fourier":
            traj = fourier_trajectory(robot, rng)
            data = record_fourier(wam, traj, args.seconds, rng=rng, progress=True)
        else:
            data = record_setpoints(wam, points, rng=rng, progress=True)
    path = save_dataset(data, args.out)
    print(f"{path}: {len(data)} samples, {data.time[-1]:.1f} s")
    return 0


def _collect_over_ros(robot, points: np.ndarray, trajectory, seconds: float):  # noqa: ANN001, ANN202
    """The joint states recorded while a wam_node drives ``points`` (or follows ``trajectory``
    for ``seconds``), every command through the safety supervisor (a Dataset); None, after
    saying why, when the wam_node or the supervisor stopped it on the way."""
    from uvs.dynamics.dataset import Dataset
    from uvs.dynamics.supervised import drive_setpoints, stream_fourier
    from uvs.ros.recording import record_joint_states
    from uvs.ros.wam_client import WamClient
    from uvs.safety import SafeArm

    try:
        client = WamClient(robot, range(robot.dof))  # bounded: its connect timeout
    except Fault as exc:  # no wam_node (or no joint states): nothing moved yet
        raise ParameterError("source", "ros", f"a running wam_node ({exc})") from None
    arm = SafeArm(client)

    def drive() -> None:
        if trajectory is None:
            drive_setpoints(arm, points)
        else:
            stream_fourier(arm, trajectory, seconds)

    try:
        s = record_joint_states(robot.dof, seconds, drive=drive)
    except (Fault, TimeoutError) as exc:
        print(f"uvs dynamics collect: stopped: {exc}", file=sys.stderr)
        return None
    finally:
        client.close()
    excitation = "setpoints" if trajectory is None else "fourier"
    meta = {"excitation": excitation, "source": "ros", "namespace": "/wam"}
    return Dataset(robot.name, robot.names, s.time, s.position, s.velocity, s.effort, meta)


def _samples(paths: list[str], robot: RobotDescription) -> Samples:
    from uvs.dynamics.dataset import load_dataset
    from uvs.dynamics.samples import samples_from

    return [samples_from(load_dataset(p, robot)) for p in paths]


def run_train(args: argparse.Namespace) -> int:
    from uvs.dynamics.evaluation import run_trial, segment_split, shuffled_split
    from uvs.dynamics.networks import TorchMissing, training
    from uvs.dynamics.registry import model_class, save_model
    from uvs.dynamics.samples import Samples

    if model_class(args.model).needs_torch:
        try:
            training(args.model)
        except TorchMissing as exc:
            print(f"uvs: {exc}", file=sys.stderr)
            return 2
    robot = ROBOTS[args.robot]()
    parts = _samples(args.datasets, robot)
    samples = Samples.concat(parts)
    rng = np.random.default_rng(args.seed)
    if args.split == "segment":
        split = segment_split([len(p) for p in parts], rng)
    else:
        split = shuffled_split(len(samples), rng)
    trial, model = run_trial(args.model, robot, samples, split, args.seed, progress=True)
    path = save_model(model, args.out)
    m = trial.scores["test"]
    print(
        f"{path}: {args.model} test range-NRMSE {m.nrmse.mean():.2f} % "
        f"({args.split} split; per joint {np.round(m.nrmse, 2).tolist()})"
    )
    return 0


def run_evaluate(args: argparse.Namespace) -> int:
    from uvs.dynamics.dataset import load_dataset
    from uvs.dynamics.evaluation import Metrics, plot_prediction
    from uvs.dynamics.registry import load_model
    from uvs.dynamics.samples import samples_from

    if args.plot is not None and args.plot.suffix.lower() not in PLOTS:
        raise ParameterError("plot", str(args.plot), f"a file ending in {', '.join(PLOTS)}")
    robot = ROBOTS[args.robot]()
    model = load_model(args.model, robot)
    for i, path in enumerate(args.datasets):
        data = load_dataset(path, robot)
        s = samples_from(data)
        predicted = model.predict(s)
        m = Metrics.of(predicted, s.torques())
        print(
            f"{path}: range-NRMSE {m.nrmse.mean():.2f} % | per joint NRMSE "
            f"{np.round(m.nrmse, 2).tolist()} RMSE {np.round(m.rmse, 3).tolist()} N m "
            f"nMSE {np.round(m.nmse, 2).tolist()} %"
        )
        if args.plot and i == 0:
            plot_prediction(data.time, s.torques(), {model.kind: predicted}, args.plot)
    return 0
