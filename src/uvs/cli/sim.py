"""``uvs sim``: record the MuJoCo scene (the WAM reaching random targets) to PNGs or an MP4.

Headless: frames are rendered offscreen (EGL or OSMesa). ``--out`` ending in ``.mp4`` writes an
H.264 video, anything else a folder of PNGs; ``--depth`` puts the colour-mapped depth (the
package's one depth colour map) below each view.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import cv2
import numpy as np

from uvs.cli.options import SEED, HelpFormatter, Number, OutputPath
from uvs.errors import ParameterError
from uvs.interface.colormap import depth_image
from uvs.interface.media import VideoWriter
from uvs.protocols import Frame
from uvs.sim.scenes import SCENES

CAMERAS = ("left", "right", "center", "all")
HANDS = ("ball", "box")
MAX_FRAMES = 1_000_000  # about 9 hours of video
FPS = 30.0  # camera frames per simulated second, and the video's frame rate


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser(
        "sim",
        help="record the simulated WAM scene (PNG frames or MP4)",
        description="Record the MuJoCo WAM scene headless, as its cameras see it.",
        epilog="examples:\n  uvs sim --out scene.mp4\n"
        "  uvs sim --scene 3dof-near --camera center --depth --hand box --out frames/",
        formatter_class=HelpFormatter,
    )
    parser.add_argument("--scene", choices=SCENES, default="3dof", help="the scene")
    parser.add_argument("--camera", choices=CAMERAS, default="all", help="the view(s)")
    parser.add_argument(
        "--frames",
        type=Number(int, 1, MAX_FRAMES),
        default=150,
        help=f"frames to record ({FPS:g} per s)",
    )
    parser.add_argument(
        "--out",
        type=OutputPath(folder=True, file_suffix=".mp4"),
        default="runs/sim.mp4",
        help=".mp4 or a folder",
    )
    parser.add_argument("--hand", choices=HANDS, default="ball", help="tracked object")
    parser.add_argument("--depth", action="store_true", help="show depth beside colour")
    parser.add_argument("--seed", type=SEED, default=0, help="targets and sensor noise")
    parser.set_defaults(func=run)


def compose(frames: list[Frame], depth: bool) -> np.ndarray:
    """One RGB image: the views side by side, each with its depth below when asked."""
    tiles = [
        np.vstack([f.rgb, depth_image(f.depth)]) if depth and f.depth is not None else f.rgb
        for f in frames
    ]
    return np.hstack(tiles)


class FrameSink:
    """Writes RGB images to an H.264 MP4 (``.mp4`` path) or numbered PNGs in a folder."""

    def __init__(self, out: Path, fps: float) -> None:
        self.out, self.count = out, 0
        video = out.suffix.lower() == ".mp4"
        try:
            (out.parent if video else out).mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            reason = f"{exc.strerror}: {exc.filename}"
            raise ParameterError("out", str(out), f"a folder that can be made ({reason})") from exc
        self._video = VideoWriter(out, fps, name="out") if video else None

    def write(self, image: np.ndarray) -> None:
        if self._video is not None:
            self._video.write(image)
        else:
            cv2.imwrite(str(self.out / f"frame_{self.count:05d}.png"), image[..., ::-1])
        self.count += 1

    def __enter__(self) -> FrameSink:
        return self

    def __exit__(self, *_exc: object) -> None:
        if self._video is not None:
            self._video.close()


def record(args: argparse.Namespace) -> tuple[int, tuple[int, ...]]:
    """Record ``args.frames`` frames of the arm reaching random targets; (frames, image shape)."""
    from uvs.sim.mujoco.world import MujocoWorld

    which, spec = args.camera, SCENES[args.scene]
    rng = np.random.default_rng([args.seed, 0])  # targets; the world's noise has its own
    shape: tuple[int, ...] = ()
    with FrameSink(args.out, FPS) as sink:  # before the world: a bad --out fails at once
        world = MujocoWorld.build(
            spec, depth=args.depth, hand=args.hand, camera_rate=FPS,
            rng=np.random.default_rng([args.seed, 1]),
        )  # fmt: skip
        try:
            names = world.camera_names if which == "all" else (which,)
            cameras = [world.camera(name) for name in names]
            for _ in range(args.frames):
                if not world.arm.controller.moving:
                    q, _ = world.sample_target(rng)
                    world.show_target(world.sensor.point(q))
                    world.arm.move_to(q, blocking=False)
                world.clock.sleep(1.0 / FPS)
                image = compose([camera.read() for camera in cameras], args.depth)
                sink.write(image)
                shape = image.shape
        finally:
            world.close()
    return sink.count, shape


def run(args: argparse.Namespace) -> int:
    count, shape = record(args)
    print(
        f"uvs sim: wrote {count} frames ({shape[1]}x{shape[0]}) of scene {args.scene} to {args.out}"
    )
    return 0
