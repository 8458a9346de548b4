"""End to end on the MuJoCo WAM: rendered RGB-D frames -> tracker -> servo, 3-DOF reaches.

Run: .venv/bin/python bench/vision_servo.py [--episodes 50] [--trackers privileged esm lmes]
Every tracker runs the same targets (seeds); "privileged" is the true projection of the same tool
point with 0.5 px noise, so the cost of real vision shows. Success: the servo reached (measured
error <= 1 px, depth <= 5 mm) and the *true* image error of the tracked point is <= 2 px.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from tqdm import tqdm

from uvs.runs.build import build
from uvs.runs.config import RunConfig


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--trackers", nargs="+", default=["privileged", "esm", "lmes"])
    args = parser.parse_args()
    print(
        f"{'source':<11} {'success':>7} {'reached':>7} {'median true px':>14} "
        f"{'p90 true px':>11} {'median steps':>12} {'s/episode':>9}  failures"
    )
    for tracker in args.trackers:
        rows, start = [], time.perf_counter()
        for seed in tqdm(range(args.seed, args.seed + args.episodes), desc=tracker, leave=False):
            # the demo's run (ESM's region inset default) with this source and seed
            with build(RunConfig(seed=seed, tracker={"name": tracker})) as run:
                result = run.execute()
            true_px, _ = result.true_errors
            rows.append((result.success, true_px, result.servo.steps, result.servo.reason, seed))
        reached = np.array([r[0] for r in rows])
        true_px = np.array([r[1] for r in rows])
        ok = reached & (true_px <= 2.0)
        steps = [r[2] for r in rows if r[0]] or [np.nan]
        failed = [r for r in rows if not (r[0] and r[1] <= 2.0)]
        reasons = sorted({r[3].split(":")[0] for r in failed})
        seeds = ", ".join(str(r[4]) for r in failed)
        print(
            f"{tracker:<11} {ok.mean():>7.2f} {reached.mean():>7.2f} {np.median(true_px):>14.2f} "
            f"{np.percentile(true_px, 90):>11.2f} {np.median(steps):>12.0f} "
            f"{(time.perf_counter() - start) / len(rows):>9.1f}  {', '.join(reasons)}"
            + (f" (seeds {seeds})" if seeds else ""),
            flush=True,
        )


if __name__ == "__main__":
    main()
