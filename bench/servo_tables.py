"""Every servo table the README quotes: `uvs experiment NAME --episodes 200 --seed 0` for each.

Run: .venv/bin/python bench/servo_tables.py [--episodes N] [--seed S] [--world mujoco]
The model-based servo (true Jacobian) is the baseline, run on the same targets in the same process.
"""

from __future__ import annotations

import argparse
import time

from uvs.experiments.episode import WORLDS
from uvs.experiments.tables import EXPERIMENTS, format_table, run_experiment


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--episodes", type=int, default=200)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--only", nargs="*", choices=sorted(EXPERIMENTS), default=None)
    parser.add_argument("--world", choices=WORLDS, default="geometric", help="simulator")
    args = parser.parse_args()
    for name in args.only or EXPERIMENTS:
        start = time.perf_counter()
        rows = run_experiment(name, args.episodes, args.seed, world=args.world)
        print(format_table(name, rows))
        print(
            f"({args.episodes} episodes per row, seed {args.seed}, {args.world} world, "
            f"{time.perf_counter() - start:.0f} s)\n",
            flush=True,
        )


if __name__ == "__main__":
    main()
