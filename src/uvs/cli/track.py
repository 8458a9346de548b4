"""``uvs track``: run a tracker on a video, image folder or webcam; write an annotated video."""

from __future__ import annotations

import argparse
from pathlib import Path

import cv2
import numpy as np

from uvs.errors import ParameterError
from uvs.tracking import DEFAULT_TRACKER, OPENCV_TRACKERS, TRACKERS, make_tracker
from uvs.tracking.video import draw_state, folder_frames, track_frames, video_frames, webcam_frames


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser("track", help="track a region through a video and draw it")
    parser.add_argument("source", help="a video file, an image folder, or webcam:N")
    where = parser.add_mutually_exclusive_group(required=True)
    where.add_argument("--corners", help="x0,y0,x1,y1,x2,y2,x3,y3 of the region, in order")
    where.add_argument("--box", help="x,y,width,height of an axis-aligned region")
    where.add_argument("--point", help="x,y of a point")
    parser.add_argument("--tracker", choices=TRACKERS, default=DEFAULT_TRACKER["name"])
    parser.add_argument("--am", default=DEFAULT_TRACKER["am"], help="ssd or ncc")
    parser.add_argument("--ssm", default=DEFAULT_TRACKER["ssm"], help="translation ... homography")
    parser.add_argument("--resolution", type=int, default=50, help="sampling grid")
    parser.add_argument("--levels", type=int, default=1, help="pyramid levels")
    parser.add_argument("--output", default="track.mp4", help="annotated video to write")
    parser.add_argument("--max-frames", type=int, default=0, help="stop after N frames (0: all)")
    parser.set_defaults(func=run)


def _numbers(name: str, text: str, count: int) -> np.ndarray:
    try:
        values = np.array([float(v) for v in text.split(",")])
    except ValueError:
        values = np.empty(0)
    if values.size != count:
        raise ParameterError(name, text, f"{count} comma-separated numbers")
    return values


def parse_region(args: argparse.Namespace) -> np.ndarray:
    """The region from --corners, --box or --point."""
    if args.corners:
        return _numbers("corners", args.corners, 8).reshape(4, 2)
    if args.box:
        x, y, w, h = _numbers("box", args.box, 4)
        return np.array([[x, y], [x + w, y], [x + w, y + h], [x, y + h]])
    return _numbers("point", args.point, 2)


def open_source(source: str):
    """Frames from ``webcam:N``, an image folder or a video file."""
    if source.startswith("webcam:"):
        device = source.split(":", 1)[1]
        if not device.isdigit():
            raise ParameterError("source", source, "webcam:N with N a device index")
        return webcam_frames(int(device))
    if Path(source).is_dir():
        return folder_frames(source)
    return video_frames(source)


def run(args: argparse.Namespace) -> int:
    if args.max_frames < 0:
        raise ParameterError("max-frames", args.max_frames, "an integer >= 0")
    options = {"resolution": args.resolution, "levels": args.levels}
    tracker = (
        make_tracker(args.tracker)
        if args.tracker in OPENCV_TRACKERS
        else make_tracker(args.tracker, am=args.am, ssm=args.ssm, **options)
    )
    writer, lost, count = None, 0, 0
    try:
        for frame, state in track_frames(open_source(args.source), tracker, parse_region(args)):
            if writer is None:
                h, w = frame.rgb.shape[:2]
                writer = cv2.VideoWriter(args.output, cv2.VideoWriter_fourcc(*"mp4v"), 30.0, (w, h))
                if not writer.isOpened():
                    raise ParameterError("output", args.output, "a writable .mp4/.avi path")
            writer.write(cv2.cvtColor(draw_state(frame.rgb, state), cv2.COLOR_RGB2BGR))
            lost += not state.ok
            count += 1
            if args.max_frames and count >= args.max_frames:
                break
    finally:
        if writer is not None:
            writer.release()
    print(f"tracked {count} frames with {args.tracker} ({lost} lost); wrote {args.output}")
    return 0
