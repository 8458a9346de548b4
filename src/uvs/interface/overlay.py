"""Overlays on the live image: tracked region, target, depth-coloured waypoints, errors, warnings,
and a caption band saying what the run is doing (:func:`uvs.interface.captions.caption`).

Pure drawing with OpenCV on an RGB ``uint8`` copy of the frame; nothing here opens a window.
Waypoints follow the seed's Figure 3.1: lighter is nearer (shallower), with a legend in metres.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from uvs.control.records import ServoResult, StepRecord
from uvs.features.layout import FeatureLayout
from uvs.interface.captions import caption
from uvs.interface.colormap import depth_colors
from uvs.protocols import TrackState

CONDITION_LIMIT = 1e3  # a Jacobian condition number above this is shown as ill-conditioned

REGION_COLOR = (0, 255, 0)
TARGET_COLOR = (255, 0, 255)
ACTIVE_COLOR = (255, 255, 255)
BANNER_COLOR = (200, 0, 0)
TEXT_COLOR = (255, 255, 255)
PANEL_COLOR = (0, 0, 0)
WAYPOINT_RADIUS = 4
CAPTION_HEIGHT = 24  # px: the caption band across the bottom
BANNER_HEIGHT = 28
_FONT = cv2.FONT_HERSHEY_SIMPLEX
_LEGEND_SIZE = (12, 100)  # width, height of the colour bar (px)


@dataclass(frozen=True)
class OverlayView:
    """What to draw on one camera's image (pixels in that image; depths in metres)."""

    corners: np.ndarray | None = None  # (4, 2) tracked corners or (1, 2) tracked point
    center: np.ndarray | None = None  # (2,) centre of the tracked region
    target_uv: np.ndarray | None = None  # (2,) the goal point
    waypoints_uv: np.ndarray | None = None  # (N, 2) waypoints, start first
    waypoint_depths: np.ndarray | None = None  # (N,) their depths; None: coloured by index
    active: int | None = None  # index of the latest step's waypoint (highlighted)
    step: int | None = None
    phase: str | None = None
    image_error: float | None = None  # px
    depth_error: float | None = None  # m (shown in mm)
    warnings: tuple[str, ...] = ()
    caption: str | None = None  # what the run is doing (a band across the bottom)


def waypoint_colors(view: OverlayView) -> np.ndarray:
    """(N, 3) uint8 RGB colours of the waypoints: by depth (lighter nearer), else by index."""
    n = 0 if view.waypoints_uv is None else len(view.waypoints_uv)
    if n == 0:
        return np.zeros((0, 3), np.uint8)
    key = np.arange(n, dtype=float) if view.waypoint_depths is None else view.waypoint_depths
    return _rgb(depth_colors(key))


def _rgb(rgba: np.ndarray) -> np.ndarray:
    return np.round(np.asarray(rgba)[..., :3] * 255).astype(np.uint8)


def _pixel(point: np.ndarray, shape: tuple[int, ...]) -> tuple[int, int] | None:
    """Integer pixel for OpenCV, clamped far outside the image; None when not finite."""
    point = np.asarray(point, dtype=float).ravel()
    if point.size != 2 or not np.all(np.isfinite(point)):
        return None
    bound = 4 * max(shape[:2])
    u, v = np.clip(np.round(point), -bound, bound).astype(int)
    return int(u), int(v)


def _color(c: Sequence[int] | np.ndarray) -> tuple[int, int, int]:
    return int(c[0]), int(c[1]), int(c[2])


def draw_overlay(rgb: np.ndarray, view: OverlayView) -> np.ndarray:
    """A copy of ``rgb`` (H, W, 3 uint8) with ``view`` drawn on it."""
    out = np.ascontiguousarray(rgb, dtype=np.uint8).copy()
    _draw_waypoints(out, view)
    _draw_region(out, view)
    _draw_target(out, view.target_uv)
    _draw_status(out, view)
    if view.waypoints_uv is not None and len(view.waypoints_uv):
        _draw_legend(out, view)
    bottom = out.shape[0]
    if view.caption:
        bottom = _draw_band(out, view.caption, bottom, CAPTION_HEIGHT, PANEL_COLOR)
    if view.warnings:
        _draw_band(out, "  |  ".join(view.warnings), bottom, BANNER_HEIGHT, BANNER_COLOR)
    return out


def _draw_waypoints(img: np.ndarray, view: OverlayView) -> None:
    if view.waypoints_uv is None:
        return
    pixels = [_pixel(p, img.shape) for p in view.waypoints_uv]
    path = np.array([p for p in pixels if p is not None], dtype=np.int32)
    if len(path) > 1:
        cv2.polylines(img, [path], False, (128, 128, 128), 1, cv2.LINE_AA)
    for i, (p, c) in enumerate(zip(pixels, waypoint_colors(view), strict=True)):
        if p is None:
            continue
        if i == view.active:
            cv2.circle(img, p, WAYPOINT_RADIUS + 5, ACTIVE_COLOR, 2, cv2.LINE_AA)
        cv2.circle(img, p, WAYPOINT_RADIUS + 1, (0, 0, 0), 1, cv2.LINE_AA)
        cv2.circle(img, p, WAYPOINT_RADIUS, _color(c), -1)


def _draw_region(img: np.ndarray, view: OverlayView) -> None:
    if view.corners is not None and len(view.corners) > 1:
        pixels = [_pixel(p, img.shape) for p in view.corners]
        if all(p is not None for p in pixels):
            cv2.polylines(img, [np.array(pixels, np.int32)], True, REGION_COLOR, 2, cv2.LINE_AA)
    center = _pixel(view.center, img.shape) if view.center is not None else None
    if center is not None:
        cv2.drawMarker(img, center, REGION_COLOR, cv2.MARKER_CROSS, 14, 2)
        cv2.circle(img, center, 3, REGION_COLOR, -1)


def _draw_target(img: np.ndarray, target: np.ndarray | None) -> None:
    p = _pixel(target, img.shape) if target is not None else None
    if p is not None:
        cv2.circle(img, p, 10, TARGET_COLOR, 2, cv2.LINE_AA)
        cv2.drawMarker(img, p, TARGET_COLOR, cv2.MARKER_TILTED_CROSS, 12, 2)


def status_lines(view: OverlayView) -> list[str]:
    """The text shown in the corner: step and phase, image error (px), depth error (mm)."""
    lines = []
    if view.step is not None:
        lines.append(f"step {view.step}" + (f"  {view.phase}" if view.phase else ""))
    if view.image_error is not None:
        e = view.image_error  # sub-pixel digits where the success threshold is
        lines.append(f"image error {e:.2f} px" if e < 10 else f"image error {e:.1f} px")
    if view.depth_error is not None:
        lines.append(f"depth error {view.depth_error * 1000:.1f} mm")
    return lines


def draw_text_block(
    img: np.ndarray, lines: Sequence[str], origin: tuple[int, int], scale: float = 0.5
) -> None:
    """White text lines on a black box whose top-left corner is ``origin``."""
    if not lines:
        return
    sizes = [cv2.getTextSize(line, _FONT, scale, 1)[0] for line in lines]
    height = max(h for _, h in sizes) + 8
    x, y = origin
    width = max(w for w, _ in sizes) + 10
    cv2.rectangle(img, (x, y), (x + width, y + height * len(lines) + 4), PANEL_COLOR, -1)
    for i, line in enumerate(lines):
        baseline = y + height * (i + 1)
        cv2.putText(img, line, (x + 5, baseline), _FONT, scale, TEXT_COLOR, 1, cv2.LINE_AA)


def _draw_status(img: np.ndarray, view: OverlayView) -> None:
    draw_text_block(img, status_lines(view), (5, 5))


def _draw_legend(img: np.ndarray, view: OverlayView) -> None:
    """A vertical colour bar at the top right: the lightest (nearest) colour at the top."""
    if view.waypoint_depths is not None:
        lo, hi = float(np.min(view.waypoint_depths)), float(np.max(view.waypoint_depths))
        values, labels = np.linspace(lo, hi, _LEGEND_SIZE[1]), (f"{lo:.2f} m", f"{hi:.2f} m")
    else:
        n = len(view.waypoints_uv)
        values, labels = np.linspace(0, n - 1, _LEGEND_SIZE[1]), ("wp 0", f"wp {n - 1}")
    colors = _rgb(depth_colors(values))  # normalised like the waypoints: same range
    w, h = _LEGEND_SIZE
    x0, y0 = img.shape[1] - w - 70, 10
    bar = np.repeat(colors[:, None, :], w, axis=1)
    _paste(img, bar, x0, y0)
    cv2.rectangle(img, (x0 - 1, y0 - 1), (x0 + w, y0 + h), TEXT_COLOR, 1)
    for label, y in zip(labels, (y0 + 10, y0 + h), strict=True):
        cv2.putText(img, label, (x0 + w + 4, y), _FONT, 0.4, TEXT_COLOR, 1, cv2.LINE_AA)


def _paste(img: np.ndarray, patch: np.ndarray, x0: int, y0: int) -> None:
    """Copy ``patch`` into ``img`` at (x0, y0), cropped to the image."""
    h, w = img.shape[:2]
    xs, ys = max(0, x0), max(0, y0)
    xe, ye = min(w, x0 + patch.shape[1]), min(h, y0 + patch.shape[0])
    if xe > xs and ye > ys:
        img[ys:ye, xs:xe] = patch[ys - y0 : ye - y0, xs - x0 : xe - x0]


def draw_banner(img: np.ndarray, text: str) -> None:
    """A red warning banner across the bottom of ``img`` (in place)."""
    _draw_band(img, text, img.shape[0], BANNER_HEIGHT, BANNER_COLOR)


def _draw_band(
    img: np.ndarray, text: str, bottom: int, height: int, color: tuple[int, int, int]
) -> int:
    """A band of ``color`` across ``img`` ending at row ``bottom``, with ``text`` (shortened
    to fit the width); returns the band's top row."""
    w = img.shape[1]
    top = max(0, bottom - height)
    cv2.rectangle(img, (0, top), (w - 1, bottom - 1), color, -1)
    cv2.putText(
        img, fit_text(text, w - 16), (8, bottom - 9), _FONT, 0.5, TEXT_COLOR, 1, cv2.LINE_AA
    )
    return top


def fit_text(text: str, width: int, scale: float = 0.5) -> str:
    """``text``, cut with "..." so that it is at most ``width`` px wide in the overlay's font."""
    if cv2.getTextSize(text, _FONT, scale, 1)[0][0] <= width:
        return text
    while text and cv2.getTextSize(text + "...", _FONT, scale, 1)[0][0] > width:
        text = text[:-1]
    return text + "..."


def tracker_warnings(state: TrackState | None) -> tuple[str, ...]:
    """A warning while the tracker has lost its target (the arm holds), and on the frame it
    found it again."""
    if state is None:
        return ()
    if not state.ok:
        why = state.reason or f"score {state.score:.3g}"
        return (f"TARGET LOST ({why}): ARM HOLDS, SEARCHING",)
    if state.status == "redetected":
        return ("TARGET RE-DETECTED",)
    return ()


def view_from(
    record: StepRecord | None,
    layout: FeatureLayout,
    camera: int,
    state: TrackState | None,
    waypoints: np.ndarray,
    condition_limit: float = CONDITION_LIMIT,
    result: ServoResult | None = None,
) -> OverlayView:
    """The view of camera ``camera`` after ``record`` (None before the first step), with its
    :func:`caption`; with the run's ``result``, the end: its final step and errors.

    ``waypoints`` is the servo's (N, layout.size) path, start first and goal last. A step whose
    solve was ill-conditioned is warned of (a hold solves nothing: its condition is nan).
    """
    waypoints = np.atleast_2d(np.asarray(waypoints, dtype=float))
    goal = waypoints[-1] if record is None else record.goal
    depths = layout.depths(waypoints, camera)
    warnings = tracker_warnings(state)
    if record is not None and record.condition > condition_limit:
        warnings += (f"ILL-CONDITIONED JACOBIAN (cond {record.condition:.3g})",)
    step = phase = image_error = depth_error = None
    if result is not None:  # the end: the final step and errors
        step, phase = result.steps, result.outcome.value
        image_error, depth_error = result.final_image_error, result.final_depth_error
    elif record is not None:
        step, phase = record.step, record.phase
        image_error, depth_error = record.image_error, record.depth_error
    return OverlayView(
        corners=None if state is None else state.corners,
        center=None if state is None else state.center,
        target_uv=layout.uv(goal, camera)[0],
        waypoints_uv=layout.uv(waypoints, camera)[:, 0],
        waypoint_depths=None if depths is None else depths[:, 0],
        active=None if record is None or record.phase != "waypoint" else record.waypoint_index,
        step=step,
        phase=phase,
        image_error=image_error,
        depth_error=depth_error,
        warnings=warnings,
        caption=caption(record, len(waypoints), result),
    )
