"""A live camera's frames tracked as they arrive, in order, for the ROS 1 and ROS 2 nodes alike:
:class:`LiveFeatures`, the UVS node's feature source.

The camera (a :class:`LiveCamera`: ``uvs.ros.camera_topics.RosCamera``,
``uvs.ros2.camera.Ros2Camera``) hands every frame to its listeners in its subscription's thread;
the listener here only queues it, and a thread of its own tracks the queue in order, so a slow
tracker never makes the subscription drop images. Times are the camera's clock (``now()``: ROS
time, the clock its stamps are on), so a frame's age and the tracker's lag count from the instant
the frame was taken.
"""

from __future__ import annotations

import logging
import statistics
import threading
import time
from collections import deque
from collections.abc import Callable
from typing import Protocol

import numpy as np

from uvs.errors import Fault
from uvs.features.tracked import TrackedFeatures
from uvs.geometry.camera import Intrinsics
from uvs.protocols import FeatureLost, Frame, Tracker, TrackState

log = logging.getLogger(__name__)

MAX_BACKLOG = 0.25  # s of stamps a tracker may be behind the newest frame before it skips ahead
WAIT = 10.0  # s of wall time measure() waits at most (a clock that stands still)
POLL = 0.01  # s of wall time between two looks at the camera's clock while measure() waits
WARN_EVERY = 5.0  # s of wall time between two warnings of skipped frames
KEEP = 300  # frames queued at most (10 s at 30 Hz; only a starved thread gets near it)
LAGS = 100_000  # lags kept for the report (about an hour at 30 Hz)


class StaleFrames(Fault):
    """Camera frames stopped arriving (or only refused ones arrive)."""


class LiveCamera(Protocol):
    """A camera that pushes its frames: every frame to each of ``listeners``, in stamp order."""

    intrinsics: Intrinsics
    topic: str
    stale_after: float
    listeners: list[Callable[[Frame], None]]

    def now(self) -> float:
        """The time on the clock the frames are stamped on (s)."""
        ...

    def check(self) -> None:
        """:class:`StaleFrames` if the newest frame is stamped over ``stale_after`` s ago."""
        ...

    def read(self) -> Frame:
        """The newest frame (:class:`StaleFrames` if it is stale)."""
        ...


def stamp_age(camera: LiveCamera, stamp: float, refused: str = "", ahead: float = 0.0) -> float:
    """How long ago ``stamp`` was on ``camera``'s clock; :class:`StaleFrames` over its limit,
    or ``ahead`` s before it (the time an arm takes to come to rest: at rest by the limit)."""
    age = camera.now() - stamp
    if age + ahead > camera.stale_after:
        stopping = f", less the {ahead:.2f} s the arm takes to stop" if ahead else ""
        raise StaleFrames(
            f"the newest frame on {camera.topic} is {age:.2f} s old "
            f"(limit {camera.stale_after} s{stopping}){refused}"
        )
    return age


class LiveFeatures:
    """:class:`TrackedFeatures` of one live camera, every frame tracked in order in a thread.

    A tracker a little behind (a busy moment) catches up on the queued frames in order; one more
    than ``max_backlog`` s of stamps behind the newest frame (a machine too slow for the frame
    rate) skips to the newest, says so (a warning at most every :data:`WARN_EVERY` s) and counts
    the frames it left out (``skipped``). :meth:`measure` returns the features of a frame
    stamped after it was called, i.e. after the motion before it ended: it waits until one is
    tracked (catching up included) and raises :class:`StaleFrames` once the newest frame is
    ``camera.stale_after`` s old, :class:`FeatureLost` once the tracker is that far behind the
    call or after ``timeout`` s of wall time (a clock that stands still).
    """

    def __init__(
        self,
        camera: LiveCamera,
        tracker: Tracker,
        *,
        depth: bool,
        max_backlog: float = MAX_BACKLOG,
        timeout: float = WAIT,
    ) -> None:
        self.camera, self.max_backlog, self.timeout = camera, max_backlog, timeout
        self.tracked = TrackedFeatures([camera.intrinsics], [tracker], depth=depth)
        self.layout, self.size = self.tracked.layout, self.tracked.size
        self.received = self.tracked_frames = self.skipped = 0
        self._queue: deque[Frame] = deque()
        self._queued = threading.Condition()  # notified on every queued frame
        self._tracking = threading.Lock()  # held while a frame is tracked
        self._state = threading.Condition()  # notified after every tracked frame
        self._stamp = -np.inf  # of the newest frame tracked
        self._latest: tuple[Frame, TrackState] | None = None
        self._peak = 0.0  # most px the point moved between two tracked frames (peak_motion)
        self._lags: deque[float] = deque(maxlen=LAGS)
        self._warned, self._warned_count = -np.inf, 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="uvs-tracking", daemon=True)

    def start(self, region: np.ndarray) -> None:
        """Start the tracker on ``region`` (a point or 4 corners) in the newest frame, then track
        every later frame in the thread."""
        self.camera.listeners.append(self._on_frame)  # first: no frame after ``read`` missed
        try:
            frame = self.camera.read()
            with self._tracking:
                self.tracked.initialize([frame], [region])
            with self._state:
                self._stamp, self._latest = frame.stamp, self.tracked.latest(0)
        except BaseException:
            self.camera.listeners.remove(self._on_frame)
            raise
        with self._queued:  # only frames after the first count
            while self._queue and self._queue[0].stamp <= frame.stamp:
                self._queue.popleft()
            self.received = len(self._queue)
        self._thread.start()

    def _on_frame(self, frame: Frame) -> None:
        """The camera's listener (its subscription's thread): queue the frame."""
        with self._queued:
            self.received += 1
            if len(self._queue) == KEEP:
                self._queue.popleft()
                self.skipped += 1
            self._queue.append(frame)
            self._queued.notify()

    def _next(self) -> Frame | None:
        """The oldest queued frame not yet tracked, or the newest when the oldest is over
        ``max_backlog`` s behind it; None if none came within 0.1 s. A frame stamped no later
        than the last tracked one (another publisher, a clock that jumped back) is skipped."""
        with self._queued:
            if not self._queued.wait_for(lambda: self._queue or self._stop.is_set(), 0.1):
                return None
            queue = self._queue
            while queue and queue[0].stamp <= self._stamp:  # out of order: not after the last
                queue.popleft()
                self.skipped += 1
            if not queue or self._stop.is_set():
                return None
            if queue[-1].stamp - queue[0].stamp > self.max_backlog:
                self._skip(len(queue) - 1)
                while len(queue) > 1:
                    queue.popleft()
            return queue.popleft()

    def _skip(self, count: int) -> None:
        self.skipped += count
        now = time.monotonic()
        if now - self._warned >= WARN_EVERY:
            log.warning(
                "the tracker fell over %g s behind %s: skipped %d frames to newer ones (%d of %d "
                "so far)",
                self.max_backlog,
                self.camera.topic,
                self.skipped - self._warned_count,
                self.skipped,
                self.received,
            )
            self._warned, self._warned_count = now, self.skipped

    def _run(self) -> None:
        while not self._stop.is_set():
            frame = self._next()
            if frame is None:
                continue
            with self._tracking:
                try:
                    self.tracked.push(0, frame)
                except Exception as exc:  # a tracker that fails ends the run with the reason
                    log.debug("the tracker failed", exc_info=True)
                    self.tracked.fail(f"the tracker failed: {type(exc).__name__}: {exc}")
                latest = self.tracked.latest(0)
            lag = self.camera.now() - frame.stamp
            with self._state:
                if latest[1].ok and self._latest[1].ok:
                    step = float(np.linalg.norm(latest[1].center - self._latest[1].center))
                    self._peak = max(self._peak, step)
                self._stamp, self._latest = frame.stamp, latest
                self.tracked_frames += 1
                self._lags.append(lag)
                self._state.notify_all()

    def measure(self) -> np.ndarray:
        """The features of the first frame tracked that is stamped after this call."""
        camera = self.camera
        called, give_up = camera.now(), time.monotonic() + self.timeout

        def done() -> bool:
            return self._stamp > called or self.tracked.lost is not None

        while True:
            with self._state:
                if self._state.wait_for(done, POLL):
                    break
            camera.check()  # StaleFrames once the newest frame is too old
            if camera.now() - called > camera.stale_after or time.monotonic() > give_up:
                raise self._behind()
        # the next frame may be under way: its state is newer still
        if not self._tracking.acquire(timeout=max(0.0, give_up - time.monotonic())):
            raise self._behind()
        try:
            return self.tracked.measure()  # FeatureLost once the features failed
        finally:
            self._tracking.release()

    def _behind(self) -> FeatureLost:
        return FeatureLost(
            f"no frame of {self.camera.topic} stamped after the measurement was asked for was "
            f"tracked within {self.camera.stale_after} s of its clock (or {self.timeout} s of "
            f"wall time): the tracker is {self.lag():.2f} s behind"
        )

    def peak_motion(self) -> float:
        """The most pixels the tracked point moved between two tracked frames since the last
        call (what the tracker had to follow; :mod:`uvs.features.pace`)."""
        with self._state:
            peak, self._peak = self._peak, 0.0
        return peak

    def lag(self) -> float:
        """How long ago (camera clock) the newest tracked frame was taken (s)."""
        return self.camera.now() - self._stamp

    def latest(self, newer_than: float | None, timeout: float) -> tuple[Frame, TrackState] | None:
        """The newest tracked frame and state once one is stamped after ``newer_than`` (None:
        any), waiting up to ``timeout`` s; None if none came."""

        def ready() -> bool:
            latest = self._latest
            return latest is not None and (newer_than is None or latest[0].stamp > newer_than)

        with self._state:
            return self._latest if self._state.wait_for(ready, timeout) else None

    def report(self) -> dict:
        """Frames received, tracked and skipped, and the lag from a frame's stamp to its tracked
        state (median and max, s; None before any), for the run record."""
        with self._queued:
            received, skipped = self.received, self.skipped
        with self._state:
            lags, tracked = list(self._lags), self.tracked_frames
        return {
            "frames_received": received,
            "frames_tracked": tracked,
            "frames_skipped": skipped,
            "lag_median": statistics.median(lags) if lags else None,
            "lag_max": max(lags) if lags else None,
        }

    def close(self) -> None:
        """Stop tracking (the thread ends within 2 s), leave the camera's listeners and log the
        :meth:`report` (a warning if frames were skipped)."""
        if self._stop.is_set():
            return
        self._stop.set()
        with self._queued:
            self._queued.notify_all()
        if self._on_frame in self.camera.listeners:
            self.camera.listeners.remove(self._on_frame)
        if self._thread.is_alive():
            self._thread.join(timeout=2.0)
        r = self.report()
        log.log(
            logging.WARNING if r["frames_skipped"] else logging.INFO,
            "tracked %d of %d frames of %s (skipped %d), lag from the stamp median %s s, max %s s",
            r["frames_tracked"],
            r["frames_received"],
            self.camera.topic,
            r["frames_skipped"],
            _seconds(r["lag_median"]),
            _seconds(r["lag_max"]),
        )


def _seconds(value: float | None) -> str:
    return "-" if value is None else f"{value:.3f}"
