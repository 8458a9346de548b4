"""Speed of the MuJoCo world: physics steps/s, RGB-D frames/s at 640x480, rendered-episode RTF.

Run: .venv/bin/python bench/sim_speed.py [--seconds S] [--frames N] [--seed K]
Each figure has a baseline measured in the same process: bare ``mj_step`` of the same model for
the controlled arm, MuJoCo's own ``mujoco.Renderer`` (RGB only) for our RGB-D frames, and the
same servo episode without rendering for the rendered one.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from uvs.clock import SENSING
from uvs.runs.build import build, build_world
from uvs.runs.config import MARKER, RunConfig
from uvs.sim.mujoco.world import MujocoWorld
from uvs.sim.scenes import scene


def physics(seconds: float) -> None:
    from uvs.sim.mujoco import mujoco

    world = MujocoWorld.build(scene("7dof"))
    model, data = world.arm.model, world.arm.data
    steps = round(seconds / model.opt.timestep)
    start = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(model, data)
    bare = steps / (time.perf_counter() - start)
    world = MujocoWorld.build(scene("7dof"))
    world.arm.command_velocity(np.full(7, 0.1))
    start = time.perf_counter()
    world.clock.sleep(seconds)
    controlled = steps / (time.perf_counter() - start)
    print(f"physics, 7-DOF WAM, {model.opt.timestep * 1e3:.0f} ms steps ({steps} steps):")
    print(f"  bare mj_step            {bare:10.0f} steps/s  (baseline)")
    print(f"  with controller (arm)   {controlled:10.0f} steps/s  ({controlled / bare:.2f}x)")


def frames(n: int) -> None:
    from uvs.sim.mujoco import mujoco

    world = MujocoWorld.build(scene("3dof"), depth=True)
    camera = world.camera("left")
    model, data = world.arm.model, world.arm.data
    baseline = mujoco.Renderer(model, camera.intrinsics.height, camera.intrinsics.width)
    baseline.update_scene(data, "left")
    baseline.render()
    start = time.perf_counter()
    for _ in range(n):
        baseline.update_scene(data, "left")
        baseline.render()
    rgb_only = n / (time.perf_counter() - start)
    baseline.close()
    period = 1.0 / camera.rate
    camera.read()
    elapsed = 0.0
    for _ in range(n):
        world.clock.sleep(period)  # a new frame period (physics not timed)
        start = time.perf_counter()
        camera.read()
        elapsed += time.perf_counter() - start
    world.close()
    k = camera.intrinsics
    print(f"frames at {k.width}x{k.height} ({n} frames):")
    print(f"  mujoco.Renderer, RGB    {rgb_only:10.1f} frames/s  (baseline)")
    print(f"  uvs RGB-D camera        {n / elapsed:10.1f} frames/s  (RGB + depth with artefacts)")


def episode(seed: int) -> None:
    config = RunConfig(
        world="mujoco",
        scene="3dof",
        seed=seed,
        tracker={"name": MARKER},
        cameras={"count": 2, "depth": True},
    )
    for rendered in (False, True):
        world = build_world(config)
        if rendered:
            cameras = [world.camera(name) for name in ("left", "right")]
            world.clock.subscribe(lambda dt, cams=cameras: [c.read() for c in cams], SENSING)
        start = time.perf_counter()
        with build(config, world) as run:
            result = run.execute().servo
        wall = time.perf_counter() - start
        sim = world.clock.now()
        label = "2 RGB-D cameras at 30 Hz" if rendered else "no rendering (baseline)"
        print(
            f"  {label:<25} {sim:5.1f} s simulated in {wall:5.1f} s: real-time factor "
            f"{sim / wall:6.1f}  ({result.reason}, {result.steps} steps)"
        )


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--seconds", type=float, default=10.0, help="simulated physics time")
    parser.add_argument("--frames", type=int, default=200)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    physics(args.seconds)
    frames(args.frames)
    print(f"servo episode, 3-DOF, velocity mode, seed {args.seed}:")
    episode(args.seed)


if __name__ == "__main__":
    main()
