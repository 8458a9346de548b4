"""Sensor messages as both ROS adapters receive them (ROS 1 and ROS 2 have the same fields):
checked and decoded here, refused with a reason when they do not say what their type promises.

Anyone on a ROS graph can publish anything: a refused message is counted and logged at most once
a second per topic (:class:`Refusals`), never raised in a callback.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Sequence

import numpy as np

from uvs.errors import ParameterError, finite_vector
from uvs.geometry import Intrinsics

log = logging.getLogger(__name__)

# sensor_msgs/Image encoding -> (channels, dtype); depth as 16UC1 millimetres or 32FC1 metres
ENCODINGS = {
    "rgb8": (3, np.uint8),
    "bgr8": (3, np.uint8),
    "16UC1": (1, np.uint16),
    "32FC1": (1, np.float32),
}


class Refused(ValueError):
    """A message that does not say what its type promises."""


class Refusals:
    """One topic's refused messages: counted, the last reason kept, logged once a second."""

    def __init__(self, topic: str, interval: float = 1.0) -> None:
        self.topic, self.interval = topic, interval
        self.count, self.last = 0, ""
        self._logged = -math.inf

    def __call__(self, reason: object) -> None:
        self.count, self.last = self.count + 1, str(reason)[:200]
        if (now := time.monotonic()) - self._logged >= self.interval:
            self._logged = now
            log.error("%s: refused a message (%d so far): %s", self.topic, self.count, reason)

    def note(self) -> str:
        """`` (N refused: reason)`` for an error message, or nothing."""
        return f" ({self.count} refused: {self.last})" if self.count else ""


def finite(name: str, values: Sequence[float], size: int) -> np.ndarray:
    """``values`` as ``size`` finite numbers, or :class:`Refused`."""
    try:
        return finite_vector(name, values, size)
    except ParameterError as exc:
        raise Refused(str(exc)) from None


def image(msg, encodings: Sequence[str]) -> np.ndarray:  # noqa: ANN001 (a sensor_msgs/Image)
    """sensor_msgs/Image as an (H, W, C) or (H, W) array in native byte order (padding cut)."""
    if msg.encoding not in encodings:
        raise Refused(f"encoding {msg.encoding!r}, expected one of {', '.join(encodings)}")
    channels, dtype = ENCODINGS[msg.encoding]
    h, w, step = msg.height, msg.width, msg.step
    row = w * channels * np.dtype(dtype).itemsize
    data = memoryview(msg.data).cast("B")
    if h < 1 or w < 1 or step < row or len(data) != h * step:
        raise Refused(f"{w}x{h} {msg.encoding} image with step {step} and {len(data)} bytes")
    rows = np.frombuffer(data, np.uint8).reshape(h, step)[:, :row]
    wire = np.dtype(dtype).newbyteorder(">" if msg.is_bigendian else "<")
    pixels = np.ascontiguousarray(rows).view(wire).astype(dtype)
    return pixels.reshape(h, w, channels) if channels > 1 else pixels.reshape(h, w)


def millimetres(depth: np.ndarray) -> np.ndarray:
    """Metres (NaN = none) as uint16 millimetres (0 = none), as realsense2_camera sends."""
    mm = np.nan_to_num(depth * 1000.0, nan=0.0, posinf=0.0, neginf=0.0)
    return np.clip(np.round(mm), 0, 65535).astype(np.uint16)


def depth_metres(pixels: np.ndarray) -> np.ndarray:
    """16UC1 millimetres (0 = none) or 32FC1 metres as float32 metres, NaN where invalid."""
    if pixels.dtype == np.uint16:
        depth = pixels.astype(np.float32) / np.float32(1000.0)
        depth[pixels == 0] = np.nan
        return depth
    depth = pixels.astype(np.float32, copy=True)
    depth[~np.isfinite(depth) | (depth <= 0)] = np.nan
    return depth


def intrinsics(k: Sequence[float], width: int, height: int) -> Intrinsics:
    """A camera_info's pinhole intrinsics from its 3x3 ``K`` (row-major) and size, checked."""
    k = finite("K", k, 9)
    if not (k[0] > 0 and k[4] > 0 and width > 0 and height > 0):
        raise Refused(f"camera_info with fx {k[0]}, fy {k[4]} and size {width}x{height}")
    return Intrinsics(k[0], k[4], k[2], k[5], width, height)


def same_intrinsics(first: Intrinsics | None, new: Intrinsics) -> Intrinsics:
    """``new`` if it is the first camera_info or equal to it; a changed one is :class:`Refused`."""
    if first not in (None, new):
        raise Refused(f"{new} differs from the first {first}")
    return new
