"""The task GUI (seed 2.2.1): an OpenCV window to pick the task, then watch and control the run.

It works over any :class:`~uvs.protocols.Camera` (it only calls ``read``). :meth:`TaskGUI.pick`
asks for the kind of task, what to track on the end effector (``p`` and one click, or ``c`` and
four corners) and the target point, and returns only a valid :class:`PickedTask`. During the run it
is an observer: :meth:`TaskGUI.on_step` keeps the latest record, :meth:`TaskGUI.on_frame` shows the
overlay and reads the keys. It steers only through the run's :class:`~uvs.control.stop.RunSignal`
(stop and quit keys, closing the window: a stop; space: pause and resume), which the servo loop
checks; it never blocks the run.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import cv2
import numpy as np

from uvs.control.records import StepRecord
from uvs.control.stop import RunSignal
from uvs.interface.overlay import (
    OverlayView,
    draw_banner,
    draw_overlay,
    draw_text_block,
)
from uvs.protocols import Camera, Frame
from uvs.tracking.regions import point_problem, quad_problem, region_center

PANEL_HEIGHT = 100  # px of help text below the image (clicks there are outside the image)
ENTER_KEYS = (10, 13)
SPACE_KEY = 32
KEY_HELP = (
    "p point  c 4 corners  t tracked target  r redo  Enter/g start  space pause  s stop  q quit"
)


@dataclass(frozen=True)
class TaskKind:
    """A kind of visual task the user can choose."""

    name: str
    description: str


TASK_KINDS: dict[str, TaskKind] = {
    "point-to-point": TaskKind(
        "point-to-point", "bring the tracked point onto a clicked image point"
    ),
}


@dataclass(frozen=True)
class PickedTask:
    """What the user picked: the kind of task, the region to track and the target pixel (with
    ``target_region``, the centre of a second region to track: a target that may move)."""

    task: str
    region: np.ndarray  # (1, 2) point or (4, 2) corners, pixels
    target: np.ndarray  # (2,) pixels
    target_region: np.ndarray | None = None  # (4, 2) corners, pixels


class QuitRequested(Exception):
    """The user quit while picking (``q`` or closed the window): there is no task to run."""


def click_problem(point: np.ndarray, width: int, height: int) -> str | None:
    """Why a clicked pixel cannot be used, or None."""
    problem = point_problem(point, width, height)
    return None if problem is None else f"({point[0]:.0f}, {point[1]:.0f}) is not {problem}"


def corners_problem(corners: np.ndarray, width: int, height: int) -> str | None:
    """Why four clicked corners are not a trackable region, or None."""
    problem = quad_problem(corners, width, height)
    return None if problem is None else f"these corners are degenerate: need {problem}"


class TaskGUI:
    """An OpenCV window over ``camera``: :meth:`pick` the task, then watch the run.

    During the run, ``s``, ``q`` and closing the window request the stop of ``stop`` and space
    pauses or resumes it (a new :class:`~uvs.control.stop.RunSignal` unless one is given: pass
    the run's).
    """

    def __init__(
        self,
        camera: Camera,
        window: str = "uvs task",
        tasks: Mapping[str, TaskKind] = TASK_KINDS,
        poll_ms: int = 30,
        stop: RunSignal | None = None,
    ) -> None:
        if not tasks:
            raise ValueError("at least one task")
        self.camera, self.window, self.tasks, self.poll_ms = camera, window, dict(tasks), poll_ms
        self.stop = RunSignal() if stop is None else stop
        self.task = next(iter(self.tasks))
        self.record: StepRecord | None = None
        self.message = ""  # the latest refusal, shown until the next valid input
        self._clicks: list[tuple[float, float]] = []
        self._opened = False
        self._reset()

    # -- the window ------------------------------------------------------------------------

    def _open(self) -> None:
        if not self._opened:
            cv2.namedWindow(self.window, cv2.WINDOW_AUTOSIZE | cv2.WINDOW_GUI_NORMAL)
            cv2.setMouseCallback(self.window, self._on_mouse)
            self._opened = True

    def _on_mouse(self, event: int, x: int, y: int, _flags: int, _param: object) -> None:
        if event == cv2.EVENT_LBUTTONDOWN:
            self._clicks.append((float(x), float(y)))

    def _show(self, image: np.ndarray, lines: list[str]) -> None:
        """Show ``image`` (RGB) above the help panel."""
        panel = np.zeros((PANEL_HEIGHT, image.shape[1], 3), np.uint8)
        draw_text_block(panel, lines, (0, 0), scale=0.45)
        if self.message:
            draw_banner(panel, self.message)
        self._open()
        cv2.imshow(self.window, np.vstack([image, panel])[..., ::-1])

    def _key(self, wait_ms: int) -> str | None:
        """Wait up to ``wait_ms`` for a key: a lower-case letter, "enter", "space", "closed" (the
        user closed the window) or None."""
        key = cv2.waitKeyEx(wait_ms)
        if self._opened and cv2.getWindowProperty(self.window, cv2.WND_PROP_VISIBLE) < 1:
            return "closed"
        if key in ENTER_KEYS:
            return "enter"
        if key == SPACE_KEY:
            return "space"
        return chr(key).lower() if 0 <= key < 128 else None

    def close(self) -> None:
        """Close the window (safe to call twice)."""
        if self._opened:
            cv2.destroyWindow(self.window)
            cv2.waitKey(1)
            self._opened = False

    # -- picking the task ------------------------------------------------------------------

    @property
    def stage(self) -> str:
        """``region`` (waiting for p/c), ``point``, ``corners``, ``target``, ``target-corners``
        or ``confirm``."""
        return self._stage

    def _reset(self) -> None:
        self._stage = "region"
        self._points: list[np.ndarray] = []
        self.region: np.ndarray | None = None
        self.target: np.ndarray | None = None
        self.target_region: np.ndarray | None = None

    def prompt(self) -> str:
        """What the user should do now."""
        return {
            "region": "press p (one point) or c (4 corners) to mark the end effector",
            "point": "click the point to track on the end effector",
            "corners": f"click corner {len(self._points) + 1}/4, clockwise from top-left",
            "target": "click the target point, or press t to track a target region",
            "target-corners": f"click target corner {len(self._points) + 1}/4, clockwise",
            "confirm": "press Enter or g to start (r to pick again)",
        }[self._stage]

    def pick(self) -> PickedTask:
        """Block until the user picked a valid task, region and target and pressed Enter/g.

        Raises :class:`QuitRequested` on ``q`` or when the window is closed.
        """
        self._reset()
        self._clicks.clear()
        while True:
            frame = self.camera.read()
            self._show(self._pick_image(frame), self._pick_lines())
            key = self._key(self.poll_ms)
            if key is not None and self._pick_key(key):
                return PickedTask(self.task, self.region, self.target, self.target_region)
            height, width = frame.rgb.shape[:2]
            while self._clicks:
                self._pick_click(np.array(self._clicks.pop(0)), width, height)

    def _pick_lines(self) -> list[str]:
        names = "  ".join(f"[{i}] {name}" for i, name in enumerate(self.tasks, 1))
        return [f"task: {self.task}   (choose: {names})", self.prompt(), KEY_HELP]

    def _pick_image(self, frame: Frame) -> np.ndarray:
        clicked = np.array(self._points).reshape(-1, 2)
        region = self.region if self.region is not None else clicked
        center = region_center(region) if len(region) else None
        view = OverlayView(corners=region, center=center, target_uv=self.target)
        image = draw_overlay(frame.rgb, view)
        target = clicked if self._stage == "target-corners" else self.target_region
        if target is not None and len(target):
            image = draw_overlay(image, OverlayView(corners=target))
        return image

    def _pick_key(self, key: str) -> bool:
        """Handle a key while picking; True when the selection is complete and confirmed."""
        if key in ("q", "closed"):
            raise QuitRequested("quit" if key == "q" else "window closed")
        if key.isdigit() and 1 <= int(key) <= len(self.tasks):
            self.task = list(self.tasks)[int(key) - 1]
            self._reset()
        elif key in ("p", "c"):
            self._reset()
            self._stage = "point" if key == "p" else "corners"
        elif key == "t" and self._stage == "target":
            self._stage = "target-corners"
        elif key == "r":
            self._reset()
        elif key in ("enter", "g"):
            if self._stage == "confirm":
                return True
            self.message = f"not ready: {self.prompt()}"
            return False
        else:
            return False
        self.message = ""
        return False

    def _pick_click(self, point: np.ndarray, width: int, height: int) -> None:
        """Handle one click while picking; refused clicks leave a message and change nothing."""
        if self._stage in ("region", "confirm"):
            self.message = f"click ignored: {self.prompt()}"
            return
        problem = click_problem(point, width, height)
        if problem is not None:
            self.message = f"refused: {problem}; click again"
            return
        self.message = ""
        if self._stage == "target":
            self.target, self._stage = point, "confirm"
            return
        self._points.append(point)
        if self._stage == "point" or len(self._points) == 4:
            self._finish_region(np.array(self._points), width, height)

    def _finish_region(self, region: np.ndarray, width: int, height: int) -> None:
        problem = corners_problem(region, width, height) if len(region) == 4 else None
        self._points = []
        if problem is not None:
            self.message = f"refused: {problem}; click 4 corners again"
        elif self._stage == "target-corners":
            self.target_region, self.target = region, region_center(region)
            self._stage = "confirm"
        else:
            self.region, self._stage = region, "target"

    # -- watching the run ------------------------------------------------------------------

    def on_step(self, record: StepRecord) -> None:
        """Observer hook: keep the latest step for the overlay."""
        self.record = record

    @property
    def paused(self) -> bool:
        """Whether the run's pause is asked (the loop holds the arm)."""
        return self.stop.paused

    def on_frame(self, frame: Frame, view: OverlayView) -> None:
        """Show ``frame`` with ``view`` and handle the keys (never blocks).

        ``s`` and ``q`` request :attr:`stop` (and end a pause); closing the window does too, and
        then nothing more is shown. Space pauses or resumes the run.
        """
        if self.stop.requested and not self._opened:
            return
        self._show(draw_overlay(frame.rgb, view), self._run_lines())
        self._run_key(self._key(1))

    def _run_lines(self) -> list[str]:
        state = "PAUSED (the arm holds) - space to resume" if self.paused else "running"
        if self.stop.requested:
            state = f"stopping ({self.stop.reason})"
        return [f"task: {self.task}   {state}", "space pause/resume   s stop now   q quit"]

    def _run_key(self, key: str | None) -> None:
        reasons = {"s": "stop key", "q": "quit", "closed": "window closed"}
        if key in reasons:
            self.stop.request(reasons[key])
            if key == "closed":
                self._opened = False  # the user closed it: do not show it again
        elif key == "space":  # refused by a stopping run
            self.stop.pause(not self.paused)
