"""``uvs experiment NAME``: run a servo experiment and print its table (or JSON rows);
``uvs experiment grid --config grid.toml``: a parameter grid. The episodes run on the sweep
executor (``--workers``, ``--ray``, ``--results``, ``--resume``).

The names are listed here so registering the parser imports no experiment code (tested to equal
``uvs.experiments``' own).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from uvs.cli.options import SEED, HelpFormatter, Number, OutputPath
from uvs.errors import ParameterError

EXPERIMENTS = ("alpha", "cameras", "model", "solvers")
GRID = "grid"
WORLDS = ("geometric", "mujoco")
MAX_EPISODES = 100_000  # per variant
MAX_WORKERS = 1024


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser(
        "experiment",
        help="run a servo experiment and print its table",
        description="Seeded servo episodes for every variant of an experiment (the same targets "
        "for every variant); one table row per variant.",
        epilog="examples:\n  uvs experiment model --episodes 200 --seed 0\n"
        "  uvs experiment cameras --episodes 100 --world mujoco --json\n"
        "  uvs experiment solvers --workers 2 --results solvers.jsonl --resume\n"
        "  uvs experiment grid --config grid_alpha_solver --plot grid.png\n"
        "  uvs experiment model --ray local",
        formatter_class=HelpFormatter,
    )
    parser.add_argument("name", choices=(*EXPERIMENTS, GRID), help="the experiment, or a grid")
    parser.add_argument(
        "--config",
        type=Path,
        help="grid: the grid file (TOML) or a shipped grid's name (uvs config list)",
    )
    parser.add_argument(
        "--episodes",
        type=Number(int, 1, MAX_EPISODES),
        default=None,
        help="episodes per variant (default: 200; grid: its [sweep] episodes)",
    )
    parser.add_argument(
        "--seed", type=SEED, default=None, help="the first episode's seed (default: 0; grid: its)"
    )
    parser.add_argument(
        "--mode",
        choices=("position", "velocity"),
        default=None,
        help="servo mode (default: each variant's)",
    )
    parser.add_argument(
        "--world", choices=WORLDS, default=None, help="simulator (default: geometric)"
    )
    parser.add_argument("--json", action="store_true", help="one JSON object per row")
    parser.add_argument("--plot", type=OutputPath(), help="grid: a plot (.png, .pdf or .svg)")
    add_sweep_flags(parser)
    parser.set_defaults(func=run)


def add_sweep_flags(parser: argparse.ArgumentParser) -> None:
    """The sweep executor's flags (see :func:`sweep_executor`)."""
    parser.add_argument(
        "--workers",
        type=Number(int, 1, MAX_WORKERS),
        default=None,
        help="processes running episodes (default: one per core; 1: this process)",
    )
    parser.add_argument(
        "--ray",
        metavar="ADDRESS",
        help="run on Ray: local (a private cluster for this sweep), auto (a running one) or a "
        "cluster address",
    )
    parser.add_argument(
        "--results", type=OutputPath(), help="append every finished episode to this JSONL file"
    )
    parser.add_argument(
        "--resume", action="store_true", help="skip the episodes already in --results"
    )


def sweep_executor(args: argparse.Namespace, progress: bool = True) -> Any:
    """The :class:`~uvs.experiments.executor.Executor` the flags ask for, its settings checked;
    its progress bar only on a terminal."""
    from uvs.experiments.executor import Executor

    progress = progress and sys.stderr.isatty()
    executor = Executor(args.workers, args.ray, args.results, args.resume, progress)
    executor.check()
    return executor


def run(args: argparse.Namespace) -> int:
    """The experiment's table; an interrupt ends the sweep at once (its finished episodes kept
    in ``--results``)."""
    try:
        return _run(args)
    except KeyboardInterrupt:
        kept = "" if args.results is None else f": the finished episodes are in {args.results}"
        raise KeyboardInterrupt(f"interrupted{kept} (--resume goes on)" if kept else "") from None


def _run(args: argparse.Namespace) -> int:
    if args.name == GRID:
        return run_grid(args)
    for flag in ("config", "plot"):
        if getattr(args, flag) is not None:
            value = str(getattr(args, flag))
            raise ParameterError(f"--{flag}", value, "nothing: only grid takes it")
    from uvs.experiments.tables import format_table, run_experiment

    if args.world == "mujoco":
        import uvs.sim.mujoco  # noqa: F401  (no sim extra: one line before any episode, not each)

    rows = run_experiment(
        args.name,
        200 if args.episodes is None else args.episodes,
        0 if args.seed is None else args.seed,
        mode=args.mode,
        world=args.world or "geometric",
        executor=sweep_executor(args, progress=not args.json),
    )
    _print(rows, args.json, lambda: format_table(args.name, rows))
    return 0


def run_grid(args: argparse.Namespace) -> int:
    from uvs.experiments import grid

    if args.config is None:
        raise ParameterError("--config", None, "a grid file (grid needs --config)")
    for flag in ("mode", "world"):
        if getattr(args, flag) is not None:
            raise ParameterError(f"--{flag}", getattr(args, flag), "nothing: the grid file sets it")
    if args.plot is not None and args.plot.suffix.lower() not in grid.PLOT_SUFFIXES:
        raise ParameterError("--plot", str(args.plot), f"a {', '.join(grid.PLOT_SUFFIXES)} file")
    spec = grid.read_grid(args.config, args.episodes, args.seed)
    rows = grid.run_grid(spec, sweep_executor(args, progress=not args.json))
    _print(rows, args.json, lambda: grid.format_grid(spec, rows))
    if args.plot is not None:
        grid.plot_grid(spec, rows, args.plot)
    return 0


def _print(rows: list[dict[str, Any]], as_json: bool, table: Any) -> None:
    if as_json:
        for row in rows:
            print(json.dumps(row))
    else:
        print(table())
