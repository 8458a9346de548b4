"""``uvs track``: run a tracker on a video, image folder or webcam; write an annotated video."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from uvs.cli.options import HelpFormatter
from uvs.errors import ParameterError
from uvs.hardware import HardwareUnavailable
from uvs.hardware.webcam import Webcam
from uvs.interface.media import VideoWriter
from uvs.interface.overlay import OverlayView, draw_overlay, tracker_warnings
from uvs.protocols import TrackState
from uvs.tracking import (
    DEFAULT_AM,
    DEFAULT_SSM,
    DEFAULT_TRACKER,
    OPENCV_TRACKERS,
    TRACKERS,
    RegistrationParams,
    make_tracker,
)
from uvs.tracking.streams import folder_frames, track_frames, video_frames


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser(
        "track",
        help="track a region through a video and draw it",
        description="Run a tracker on a video, an image folder or a webcam; write the annotated "
        "video (H.264 MP4).",
        epilog="examples:\n  uvs track clip.mp4 --box 300,200,60,60\n"
        "  uvs track frames/ --tracker lmes --corners 10,10,60,12,58,70,8,66 --output out.mp4\n"
        "  uvs track clip.mp4 --box 300,200,60,60 --tracker hierarchical --hierarchy translation\n"
        "  uvs track webcam:0 --point 320,240 --tracker lk",
        formatter_class=HelpFormatter,
    )
    parser.add_argument("source", help="a video file, an image folder, or webcam:N")
    where = parser.add_mutually_exclusive_group(required=True)
    where.add_argument("--corners", help="x0,y0,x1,y1,x2,y2,x3,y3 of the region, in order")
    where.add_argument("--box", help="x,y,width,height of an axis-aligned region")
    where.add_argument("--point", help="x,y of a point")
    defaults = RegistrationParams()
    parser.add_argument(
        "--tracker",
        choices=TRACKERS,
        default=DEFAULT_TRACKER,
        help="tracker (uvs.tracking.DEFAULT_TRACKER, every command's default)",
    )
    # Registration options are passed only when given: one a tracker does not use is an error.
    # Their help states the default itself ("%(default).0s" prints nothing: no "default: None").
    unset = "%(default).0s"
    parser.add_argument("--am", help=f"ssd or ncc (default: {DEFAULT_AM}){unset}")
    parser.add_argument(
        "--ssm",
        help="translation, similarity, affine or homography; ecc: affine or homography "
        f"(default: {DEFAULT_SSM}){unset}",
    )
    parser.add_argument(
        "--resolution", type=int, help=f"sampling grid (default: {defaults.resolution}){unset}"
    )
    parser.add_argument(
        "--levels", type=int, help=f"pyramid levels (default: {defaults.levels}){unset}"
    )
    parser.add_argument(
        "--hierarchy",
        help="hierarchical: the SSMs searched before --ssm, rising DOF, comma-separated "
        f"(default: {','.join(defaults.hierarchy)}){unset}",
    )
    parser.add_argument(
        "--redetect",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="re-detect the target after a loss (default: on for registration trackers, off "
        f"for OpenCV's; --no-redetect keeps the failure detection){unset}",
    )
    parser.add_argument("--output", default="track.mp4", help="annotated H.264 video to write")
    parser.add_argument("--max-frames", type=int, default=0, help="stop after N frames (0: all)")
    parser.set_defaults(func=run)


def _numbers(name: str, text: str, count: int) -> np.ndarray:
    try:
        values = np.array([float(v) for v in text.split(",")])
    except ValueError:
        values = np.empty(0)
    if values.size != count or not np.all(np.isfinite(values)):
        raise ParameterError(name, text, f"{count} comma-separated finite numbers")
    return values


def parse_region(args: argparse.Namespace) -> np.ndarray:
    """The region from --corners, --box or --point."""
    if args.corners:
        return _numbers("corners", args.corners, 8).reshape(4, 2)
    if args.box:
        x, y, w, h = _numbers("box", args.box, 4)
        if not (w > 0 and h > 0):
            raise ParameterError("box", args.box, "x,y,width,height with width and height > 0")
        return np.array([[x, y], [x + w, y], [x + w, y + h], [x, y + h]])
    return _numbers("point", args.point, 2)


def open_source(source: str) -> Any:  # a frame stream (webcam, RealSense, video, images)
    """Frames from ``webcam:N``, an image folder or a video file."""
    if source.startswith("webcam:"):
        index = source.split(":", 1)[1]
        if not index.isdigit():
            raise ParameterError("source", source, "webcam:N with N a device index")
        device = int(index)
        try:
            return Webcam(device).frames()
        except HardwareUnavailable as exc:
            raise ParameterError(
                "webcam", device, f"the index of a connected camera ({exc})"
            ) from exc
    if Path(source).is_dir():
        return folder_frames(source)
    return video_frames(source)


def annotate(rgb: np.ndarray, state: TrackState) -> np.ndarray:
    """``rgb`` with the tracked region and its centre drawn; a banner when the tracker is lost."""
    view = OverlayView(corners=state.corners, center=state.center, warnings=tracker_warnings(state))
    return draw_overlay(rgb, view)


def run(args: argparse.Namespace) -> int:
    if args.max_frames < 0:
        raise ParameterError("max-frames", args.max_frames, "an integer >= 0")
    hierarchy = None if args.hierarchy is None else tuple(args.hierarchy.split(","))
    options = {"resolution": args.resolution, "levels": args.levels, "hierarchy": hierarchy}
    given = {key: value for key, value in options.items() if value is not None}
    if args.tracker in OPENCV_TRACKERS and given:
        key = sorted(given)[0]
        raise ParameterError(key, given[key], f"no --{key} for {args.tracker} (an OpenCV tracker)")
    region = parse_region(args)
    tracker = make_tracker(args.tracker, am=args.am, ssm=args.ssm, redetect=args.redetect, **given)
    writer, lost, redetected, count = None, 0, 0, 0
    try:
        for frame, state in track_frames(open_source(args.source), tracker, region):
            writer = writer or VideoWriter(args.output, 30.0, name="output")
            writer.write(annotate(frame.rgb, state))
            lost += not state.ok
            redetected += state.status == "redetected"
            count += 1
            if args.max_frames and count >= args.max_frames:
                break
    finally:
        if writer is not None:
            writer.close()
    print(
        f"tracked {count} frames with {args.tracker} ({lost} lost, {redetected} re-detected); "
        f"wrote {args.output}"
    )
    return 0
