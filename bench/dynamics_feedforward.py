"""Computed-torque feed-forward on the simulated WAM: tracking error and servo time.

Trains the physics baseline and the hybrid on a set-point recording of the MuJoCo WAM (drive
train and sensor noise of uvs.dynamics.plant), then

- follows a fast move_to trajectory (1.5 rad/s, 4 rad/s^2) without and with each model's
  feed-forward and prints the joint tracking error (the error the PID acts on);
- runs velocity-mode servo episodes (3-DOF scene, privileged point sensor) without and with
  feed-forward and prints success, steps and servo time.

    .venv/bin/python bench/dynamics_feedforward.py            # ~5 min on 2 cores
    .venv/bin/python bench/dynamics_feedforward.py --setpoints 100 --episodes 3
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from uvs.dynamics.evaluation import segment_split
from uvs.dynamics.excitation import gaussian_setpoints
from uvs.dynamics.feedforward import servo_time, tracking_error
from uvs.dynamics.plant import SimulatedWam
from uvs.dynamics.recording import record_setpoints
from uvs.dynamics.registry import make_model
from uvs.dynamics.samples import samples_from
from uvs.robots import wam7


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--setpoints", type=int, default=300, help="training set-points")
    p.add_argument("--moves", type=int, default=10, help="moves of the fast trajectory")
    p.add_argument("--episodes", type=int, default=10, help="servo episodes")
    p.add_argument("--threads", type=int, default=2)
    args = p.parse_args()
    torch.set_num_threads(args.threads)
    robot, rng = wam7(), np.random.default_rng(0)
    start = time.perf_counter()
    data = record_setpoints(
        SimulatedWam(robot), gaussian_setpoints(robot, rng, args.setpoints), rng=rng, progress=True
    )
    samples = samples_from(data)
    train, val, _ = segment_split([len(samples)], np.random.default_rng(1)).parts(samples)
    models = {k: make_model(k, robot).fit(train, val, seed=0) for k in ("physics", "hybrid")}
    print(f"trained on {len(train)} samples in {time.perf_counter() - start:.0f} s")

    fast = gaussian_setpoints(robot, np.random.default_rng(7), args.moves, spread=0.3)
    print("\nFast trajectory (move_to 1.5 rad/s, 4 rad/s^2), RMS joint error (mrad):")
    base = None
    for name, model in (("none", None), *models.items()):
        wam = SimulatedWam(robot, move_speed=1.5, move_accel=4.0)
        e = tracking_error(wam, fast, model)
        base = base or e.mean_rms
        cells = " ".join(f"{1000 * v:6.2f}" for v in e.rms)
        print(
            f"  {name:<8} {cells}  mean {1000 * e.mean_rms:6.2f}  "
            f"({100 * (1 - e.mean_rms / base):.0f} % lower than none)"
        )

    print(f"\nVelocity-mode servo, 3-DOF scene, {args.episodes} episodes:")
    seeds = range(args.episodes)
    for name, model in (("none", None), *models.items()):
        runs = servo_time(model, seeds)
        ok = [r for r in runs if r[0]]
        t = np.mean([r[2] for r in ok]) if ok else float("nan")
        steps = np.mean([r[1] for r in ok]) if ok else float("nan")
        print(
            f"  {name:<8} success {len(ok)}/{len(runs)}  steps {steps:5.1f}  "
            f"servo time {t:5.2f} s (successful episodes)"
        )
    print(f"total {time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    main()
