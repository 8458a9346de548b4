"""Overlays (pure drawing) and the task GUI driven for real under Xvfb with xdotool."""

from __future__ import annotations

import shutil
import subprocess
import threading
import time
from collections.abc import Callable, Iterator
from concurrent.futures import Future, ThreadPoolExecutor

import cv2
import numpy as np
import pytest
from conftest import missing_dependency, needs

from uvs.control.jacobian import explore_jacobian
from uvs.control.records import StepRecord
from uvs.control.servo import Servo, ServoConfig
from uvs.control.stop import RunSignal
from uvs.features.layout import FeatureLayout
from uvs.interface.gui import (
    PANEL_HEIGHT,
    PickedTask,
    QuitRequested,
    TaskGUI,
    corners_problem,
)
from uvs.interface.overlay import (
    BANNER_COLOR,
    OverlayView,
    draw_overlay,
    status_lines,
    view_from,
    waypoint_colors,
)
from uvs.interface.run_video import END_HOLD, VideoRecorder
from uvs.protocols import Frame, TrackState
from uvs.sim.mujoco._gl import render_problem
from uvs.sim.mujoco.world import MujocoWorld
from uvs.sim.scenes import scene

W, H = 640, 480
TIMEOUT = 30.0  # s for anything the GUI or X server has to do; generous on purpose
RETRY = 5.0  # s after which an automatic user presses a key again that the GUI shows no sign of
SHOT_POLL = 0.2  # s between two screenshots waited on (each costs ~0.1 s of CPU the GUI needs)
WAYPOINTS_UV = np.array([[100.0, 300.0], [200.0, 260.0], [300.0, 240.0], [420.0, 250.0]])
DEPTHS = np.array([0.9, 0.8, 0.7, 0.6])


def black() -> np.ndarray:
    return np.zeros((H, W, 3), np.uint8)


def luminance(rgb: np.ndarray) -> np.ndarray:
    return np.asarray(rgb, float) @ np.array([0.2126, 0.7152, 0.0722])


def at(img: np.ndarray, uv: np.ndarray) -> np.ndarray:
    u, v = np.round(uv).astype(int)
    return img[v, u]


# -- overlay ---------------------------------------------------------------------------------


def test_waypoints_take_their_depth_colour_nearer_is_lighter():
    view = OverlayView(waypoints_uv=WAYPOINTS_UV, waypoint_depths=DEPTHS)
    img = draw_overlay(black(), view)
    colours = np.array([at(img, uv) for uv in WAYPOINTS_UV])
    np.testing.assert_array_equal(colours, waypoint_colors(view))
    assert np.all(np.diff(luminance(colours)) > 0)  # depths fall along the path: lighter


def test_without_depth_waypoints_are_coloured_by_index():
    view = OverlayView(waypoints_uv=WAYPOINTS_UV)
    img = draw_overlay(black(), view)
    colours = np.array([at(img, uv) for uv in WAYPOINTS_UV])
    np.testing.assert_array_equal(colours, waypoint_colors(view))
    assert len({tuple(c) for c in colours}) == len(WAYPOINTS_UV)


def test_the_active_waypoint_is_ringed_and_the_legend_is_drawn():
    plain = draw_overlay(black(), OverlayView(waypoints_uv=WAYPOINTS_UV, waypoint_depths=DEPTHS))
    active = draw_overlay(
        black(), OverlayView(waypoints_uv=WAYPOINTS_UV, waypoint_depths=DEPTHS, active=2)
    )
    ring = at(active, WAYPOINTS_UV[2] + [0, -9])
    assert ring.min() > 200 and at(plain, WAYPOINTS_UV[2] + [0, -9]).max() == 0
    legend = plain[10:110, W - 82 : W - 70]
    assert luminance(legend[2, 5]) > luminance(legend[-3, 5])  # nearest (lightest) on top


def test_the_banner_appears_only_when_warned():
    quiet = draw_overlay(black(), OverlayView())
    warned = draw_overlay(black(), OverlayView(warnings=("TRACKER LOST",)))
    assert quiet.max() == 0
    np.testing.assert_array_equal(warned[H - 3, 2], BANNER_COLOR)
    np.testing.assert_array_equal(warned[H // 2, W // 2], 0)


def test_points_outside_the_image_or_not_finite_do_not_crash():
    wild = np.array([[-1e12, 5.0], [1e12, 1e12], [np.nan, 3.0], [np.inf, -np.inf], [700, -40]])
    view = OverlayView(
        corners=wild[:4],
        center=wild[2],
        target_uv=wild[1],
        waypoints_uv=wild,
        waypoint_depths=np.arange(5.0),
        active=4,
        warnings=("x" * 400,),
    )
    assert draw_overlay(black(), view).shape == (H, W, 3)
    assert draw_overlay(np.zeros((3, 2, 3), np.uint8), view).shape == (3, 2, 3)


def _record(condition: float) -> StepRecord:
    y = np.array([300.0, 240.0, 0.7])
    return StepRecord(
        step=7, time=1.0, phase="waypoint", mode="velocity", waypoint_index=2,
        q=np.zeros(3), dq=np.zeros(3), dq_requested=np.zeros(3), y=y, target=y,
        goal=np.array([420.0, 250.0, 0.6]), image_error=120.4, depth_error=0.1,
        jacobian=np.eye(3), condition=condition, updated=True,
    )  # fmt: skip


def test_view_from_a_record_maps_layout_and_warns_on_loss_and_conditioning():
    layout = FeatureLayout.points([(W, H)], 1, depth=True)
    path = np.column_stack([WAYPOINTS_UV, DEPTHS])
    lost = TrackState(np.zeros((1, 2)), np.array([5.0, 6.0]), ok=False, score=0.1)
    view = view_from(_record(1e6), layout, 0, lost, path)
    np.testing.assert_array_equal(view.waypoints_uv, WAYPOINTS_UV)
    np.testing.assert_array_equal(view.waypoint_depths, DEPTHS)
    np.testing.assert_array_equal(view.target_uv, [420.0, 250.0])
    assert (view.active, view.step) == (2, 7)
    assert any("LOST" in w for w in view.warnings)
    assert any("CONDITIONED" in w for w in view.warnings)
    lines = ["step 7  waypoint", "image error 120.4 px", "depth error 100.0 mm"]
    assert status_lines(view) == lines
    fine = TrackState(np.zeros((1, 2)), np.array([5.0, 6.0]), ok=True, score=0.9)
    assert view_from(_record(10.0), layout, 0, fine, path).warnings == ()
    before = view_from(None, layout, 0, None, path)
    assert before.step is None and before.active is None
    np.testing.assert_array_equal(before.target_uv, WAYPOINTS_UV[-1])


@pytest.mark.parametrize(
    "corners",
    [
        [[10, 10], [100, 10], [200, 10], [10, 100]],  # three collinear
        [[10, 10], [100, 100], [100, 10], [10, 100]],  # crossing (bow tie)
        [[10, 10], [10, 10], [100, 100], [10, 100]],  # repeated
    ],
)
def test_degenerate_corners_are_refused(corners):
    assert "degenerate" in corners_problem(np.array(corners, float), W, H)


def test_good_corners_are_accepted():
    assert corners_problem(np.array([[10, 10], [100, 12], [98, 90], [12, 95]], float), W, H) is None


# -- the window under Xvfb -------------------------------------------------------------------


RUN_TIMEOUT = 600.0  # s of wall time for a GUI run: generous, the machine may be loaded
needs_x = needs(
    None
    if shutil.which("xdotool") and shutil.which("import")
    else "xdotool and ImageMagick's import (Debian xdotool, imagemagick) drive and photograph it"
)
needs_render = needs(render_problem())


class Xdo:
    """Drives the X server like a user: finds the window, presses keys, clicks in it."""

    def __init__(self, display: str, window: str):
        self.env = {"DISPLAY": display, "PATH": "/usr/bin:/bin"}
        self.name = window
        self._id: str | None = None
        self._drawn = False  # the window was seen drawn

    def _run(self, *args: str) -> str:
        out = subprocess.run(
            ["xdotool", *args], env=self.env, capture_output=True, text=True, timeout=TIMEOUT
        )
        return out.stdout

    @property
    def id(self) -> str:
        """The window's id, waiting until it is mapped."""
        if self._id is None:
            ids = wait_for(lambda: self._run("search", "--onlyvisible", "--name", self.name))
            self._id = ids.split()[0]
        return self._id

    def focus(self) -> None:
        """Give the window the keyboard focus, asking until the server says it has it
        (``windowfocus --sync`` can wait forever for an event that never comes)."""

        def focused() -> bool:
            self._run("windowfocus", self.id)
            return self._run("getwindowfocus").strip() == self.id

        wait_for(focused)

    def key(self, name: str) -> None:
        self.focus()
        self._run("key", name)

    def click(self, u: float, v: float) -> None:
        """Left click at pixel (u, v) of the window's contents."""
        self._run("mousemove", "--window", self.id, str(round(u)), str(round(v)), "click", "1")

    def origin(self) -> np.ndarray:
        """The window's top-left corner on the screen; LookupError once it is gone."""
        out = self._run("getwindowgeometry", "--shell", self.id)
        geometry = dict(line.split("=") for line in out.split())
        if "X" not in geometry:
            raise LookupError(f"no window {self.name!r} any more")
        return np.array([int(geometry["X"]), int(geometry["Y"])])

    def screenshot(self) -> np.ndarray:
        """The whole screen, RGB."""
        png = subprocess.run(
            ["import", "-window", "root", "png:-"], env=self.env, capture_output=True,
            timeout=TIMEOUT, check=True,
        ).stdout  # fmt: skip
        return cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_COLOR)[..., ::-1]

    def shown(self) -> np.ndarray | None:
        """The window's image and help panel as the screen shows them (RGB), None if undrawn.

        Mapped while the machine is loaded, with no window manager, a Qt window can miss its
        first expose and stay undrawn for good (seen under Xvfb); a window all black that was
        never drawn is unmapped and mapped again, which exposes it once its GUI handles events.
        One drawn before and black now is on its way out: it is left alone.
        """
        u, v = self.origin()
        view = self.screenshot()[v : v + H + PANEL_HEIGHT, u : u + W]
        if view.any():
            self._drawn = True
            return view
        if not self._drawn:
            self._run("windowunmap", "--sync", self.id)
            self._run("windowmap", "--sync", self.id)
        return None

    def panel_changes(self) -> Callable[[], bool]:
        """A condition: the help panel no longer shows what it shows now, or the window closed
        (the GUI, in another process, took an input)."""
        before = wait_for(lambda: (view := self.shown()) is not None and (view,), poll=SHOT_POLL)
        before = before[0][H:]

        def changed() -> bool:
            try:
                now = self.shown()
            except LookupError:  # the window is gone
                return True
            if now is None:  # drawn before (``before``), black now: closing
                return True
            return not np.array_equal(now[H:], before)

        return changed

    def key_taken(self, name: str) -> None:
        """Press a key in another process's window until its help panel shows it was taken
        (pressed again as :func:`act` does)."""
        act(lambda: self.key(name), self.panel_changes(), again=True, poll=SHOT_POLL)

    def click_taken(self, u: float, v: float) -> None:
        """Click in another process's window and wait until its help panel shows the click."""
        act(lambda: self.click(u, v), self.panel_changes(), poll=SHOT_POLL)


def wait_for(
    condition: Callable[[], object], timeout: float = TIMEOUT, poll: float = 0.02
) -> object:
    """Poll ``condition`` every ``poll`` s until it is truthy; fail after ``timeout`` seconds."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(poll)
    raise TimeoutError(f"gave up waiting after {timeout:g} s")


def act(
    action: Callable[[], None], done: Callable[[], object], again: bool = False, poll: float = 0.02
) -> None:
    """``action()``, then wait until ``done()`` (polled every ``poll`` s). With ``again`` the
    action is repeated every ``RETRY`` s until then: for a key the GUI did not get (rarely, under
    load, one is lost). A toggle (space) pressed again after a press only delayed that long flips
    twice: the test then fails on what follows; it cannot pass wrongly."""
    deadline = time.monotonic() + TIMEOUT
    while True:
        action()
        try:
            wait_for(done, RETRY if again else TIMEOUT, poll)
            return
        except TimeoutError:
            if time.monotonic() > deadline:
                raise


class DeadlineCamera:
    """A camera that fails after ``TIMEOUT`` or once ``abort`` is set, so no test hangs."""

    def __init__(self, camera, abort: threading.Event):
        self.camera, self.intrinsics, self.abort = camera, camera.intrinsics, abort
        self.deadline = time.monotonic() + 2 * TIMEOUT

    def read(self) -> Frame:
        if self.abort.is_set() or time.monotonic() > self.deadline:
            raise TimeoutError("the GUI test driver gave up")
        return self.camera.read()


@pytest.fixture
def x_env(xvfb_display, monkeypatch) -> str:
    monkeypatch.setenv("DISPLAY", xvfb_display)
    monkeypatch.setenv("QT_QPA_PLATFORM", "xcb")
    return xvfb_display


@pytest.fixture(scope="module")
def world() -> Iterator[MujocoWorld]:
    if render_problem():
        missing_dependency(str(render_problem()))
    w = MujocoWorld.build(scene("3dof"), cameras=1, depth=True, hand="box")
    yield w
    w.close()


def drive(script: Callable[[], None], abort: threading.Event) -> Future:
    """Run the user's actions in a thread while the GUI runs in this one."""

    def guarded() -> None:
        try:
            script()
        except BaseException:
            abort.set()
            raise

    return ThreadPoolExecutor(1).submit(guarded)


def mark_point(x: Xdo, gui: TaskGUI, uv: np.ndarray) -> None:
    """The user presses ``p`` and clicks ``uv`` on the end effector; the GUI wants the target."""
    act(lambda: x.key("p"), lambda: gui.stage == "point", again=True)
    click(x, gui, uv, lambda: gui.stage == "target")


def click(x: Xdo, gui: TaskGUI, uv: np.ndarray, until: Callable[[], bool] | None = None) -> None:
    """Click ``uv`` and wait until ``until()``, by default until the GUI took the click (its
    prompt or message changed; the GUI thread may still be handling it)."""
    before = gui.prompt(), gui.message
    act(lambda: x.click(*uv), until or (lambda: (gui.prompt(), gui.message) != before))


def pick_while(
    script: Callable[[threading.Event], None], gui: TaskGUI, abort: threading.Event
) -> PickedTask:
    """``gui.pick()`` here while the user's ``script`` runs, told when the pick returned; the
    selection, window closed."""
    picked = threading.Event()
    done = drive(lambda: script(picked), abort)
    try:
        selection = gui.pick()
    except TimeoutError:
        done.result(timeout=TIMEOUT)  # the user's failure, if it was theirs, says more
        raise
    finally:
        picked.set()
        gui.close()
    done.result(timeout=TIMEOUT)
    return selection


def confirm(x: Xdo, picked: threading.Event) -> None:
    """Press Enter until the pick returned."""
    act(lambda: x.key("Return"), picked.is_set, again=True)


def marker_uv(world: MujocoWorld, q: np.ndarray | None = None) -> np.ndarray:
    q = world.arm.joint_positions() if q is None else q
    return world.sensor.true_features(q)[:2]


@needs_x
@needs_render
def test_pick_a_point_and_a_target_by_clicking(x_env, world):
    abort = threading.Event()
    tool = marker_uv(world)
    target = tool + np.array([-120.0, 60.0])
    gui = TaskGUI(DeadlineCamera(world.camera("center"), abort), window="uvs pick test")
    x = Xdo(x_env, gui.window)

    def user(picked: threading.Event) -> None:
        # too early: refused, nothing returned
        act(lambda: x.key("Return"), lambda: "not ready" in gui.message, again=True)
        act(lambda: x.key("p"), lambda: gui.stage == "point", again=True)
        panel = np.array([tool[0], H + PANEL_HEIGHT / 2])  # on the help panel: not the image
        click(x, gui, panel, lambda: "refused" in gui.message)
        assert gui.stage == "point"
        click(x, gui, tool, lambda: gui.stage == "target")
        click(x, gui, target, lambda: gui.stage == "confirm")
        confirm(x, picked)

    selection = pick_while(user, gui, abort)
    assert selection.task == "point-to-point"
    assert selection.region.shape == (1, 2)
    np.testing.assert_allclose(selection.region[0], tool, atol=2)
    np.testing.assert_allclose(selection.target, target, atol=2)


@needs_x
def test_pick_on_the_webcam_backend(x_env, tmp_path):
    """The same window over :class:`~uvs.hardware.Webcam` (OpenCV's VideoCapture, here reading a
    recorded clip where a device would stream): the GUI needs nothing but a Camera."""
    from uvs.hardware.webcam import Webcam

    path = tmp_path / "webcam.avi"
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 30, (W, H))
    rng = np.random.default_rng(0)
    scene_bgr = cv2.GaussianBlur(rng.integers(0, 255, (H, W, 3), dtype=np.uint8), (0, 0), 3)
    for _ in range(1500):  # 50 s at the GUI's pace: ample for the script
        writer.write(scene_bgr)
    writer.release()
    camera = Webcam(str(path))
    assert (camera.intrinsics.width, camera.intrinsics.height) == (W, H)
    abort = threading.Event()
    gui = TaskGUI(DeadlineCamera(camera, abort), window="uvs webcam test")
    x = Xdo(x_env, gui.window)
    tool, target = np.array([200.0, 150.0]), np.array([420.0, 330.0])

    def user(picked: threading.Event) -> None:
        mark_point(x, gui, tool)
        click(x, gui, target, lambda: gui.stage == "confirm")
        confirm(x, picked)

    try:
        selection = pick_while(user, gui, abort)
    finally:
        camera.close()
    np.testing.assert_allclose(selection.region[0], tool, atol=2)
    np.testing.assert_allclose(selection.target, target, atol=2)


@needs_x
@needs_render
def test_pick_a_tracked_target_region_by_its_corners(x_env, world):
    abort = threading.Event()
    tool = marker_uv(world)
    square = np.array([[-15.0, -15.0], [15.0, -15.0], [15.0, 15.0], [-15.0, 15.0]])
    corners = tool + np.array([-150.0, 80.0]) + square
    gui = TaskGUI(DeadlineCamera(world.camera("center"), abort), window="uvs target test")
    x = Xdo(x_env, gui.window)

    def user(picked: threading.Event) -> None:
        mark_point(x, gui, tool)
        act(lambda: x.key("t"), lambda: gui.stage == "target-corners", again=True)
        for corner in corners[:-1]:
            click(x, gui, corner)
        click(x, gui, corners[-1], lambda: gui.stage == "confirm")
        confirm(x, picked)

    selection = pick_while(user, gui, abort)
    np.testing.assert_allclose(selection.region[0], tool, atol=2)
    np.testing.assert_allclose(selection.target_region, corners, atol=2)
    np.testing.assert_allclose(selection.target, corners.mean(axis=0), atol=2)  # a square


@needs_x
@needs_render
def test_four_corners_degenerate_then_good(x_env, world):
    abort = threading.Event()
    gui = TaskGUI(DeadlineCamera(world.camera("center"), abort), window="uvs corners test")
    x = Xdo(x_env, gui.window)
    c = marker_uv(world)
    good = c + np.array([[-20.0, -20.0], [20.0, -20.0], [20.0, 20.0], [-20.0, 20.0]])
    collinear = c + np.array([[-20.0, 0.0], [0.0, 0.0], [20.0, 0.0], [0.0, 20.0]])

    def user(picked: threading.Event) -> None:
        act(lambda: x.key("c"), lambda: gui.stage == "corners", again=True)
        for corner in collinear[:-1]:
            click(x, gui, corner)
        click(x, gui, collinear[-1], lambda: "degenerate" in gui.message)
        assert gui.stage == "corners"
        for corner in good[:-1]:
            click(x, gui, corner)
        click(x, gui, good[-1], lambda: gui.stage == "target")
        click(x, gui, np.array([100.0, 100.0]), lambda: gui.stage == "confirm")
        act(lambda: x.key("g"), picked.is_set, again=True)

    selection = pick_while(user, gui, abort)
    np.testing.assert_allclose(selection.region, good, atol=2)
    np.testing.assert_allclose(selection.target, [100, 100], atol=2)


@needs_x
@needs_render
def test_q_while_picking_quits(x_env, world):
    abort = threading.Event()
    gui = TaskGUI(DeadlineCamera(world.camera("center"), abort), window="uvs quit test")
    quit_ = threading.Event()
    done = drive(lambda: act(lambda: Xdo(x_env, gui.window).key("q"), quit_.is_set, True), abort)
    try:
        with pytest.raises(QuitRequested, match="quit"):
            gui.pick()
    finally:
        quit_.set()
        gui.close()
    done.result(timeout=TIMEOUT)


def _projected_path(world: MujocoWorld, n: int = 5) -> np.ndarray:
    """(n, 3) features of the marker along a joint-space line to a reachable far target."""
    q0 = world.arm.joint_positions()
    q1, _ = world.sample_target(np.random.default_rng(5), min_distance=150.0)
    return np.stack([world.sensor.true_features(q0 + t * (q1 - q0)) for t in np.linspace(0, 1, n)])


@needs_x
@needs_render
def test_a_screenshot_shows_the_waypoints_where_they_project(x_env, world):
    path = _projected_path(world)
    view = view_from(None, world.sensor.layout, 0, None, path)
    assert np.all(np.linalg.norm(np.diff(view.waypoints_uv, axis=0), axis=1) > 15)
    gui = TaskGUI(world.camera("center"), window="uvs overlay test")
    x = Xdo(x_env, gui.window)
    frame = world.camera("center").read()
    expected = waypoint_colors(view)
    try:
        gui.on_frame(frame, view)

        def shown() -> bool:
            gui.on_frame(frame, view)
            shot = x.shown()
            if shot is None:
                return False
            colours = np.array([at(shot, uv) for uv in view.waypoints_uv[:-1]])
            return np.array_equal(colours, expected[:-1])  # the last one is under the target

        wait_for(shown, poll=SHOT_POLL)
    finally:
        gui.close()
    assert np.all(np.diff(luminance(expected)) != 0)
    nearer = np.argsort(path[:, 2])
    assert np.all(np.diff(luminance(expected[nearer])) < 0)  # nearer is lighter


def _run_under_keys(x_env, world, keys: Callable[[Xdo, TaskGUI], None]) -> TaskGUI:
    """Show frames in a run window (its arm moving) while ``keys`` presses keys; the GUI once
    its stop was requested."""
    abort = threading.Event()
    stop = RunSignal()
    gui = TaskGUI(world.camera("center"), window="uvs keys test", stop=stop)
    assert gui.stop is stop
    world.arm.command_velocity(np.array([0.2, 0.0, 0.0]))
    assert world.arm.controller.mode == "velocity"
    x = Xdo(x_env, gui.window)
    frame = world.camera("center").read()
    view = OverlayView(step=1, phase="waypoint", image_error=3.0)
    done = drive(lambda: keys(x, gui), abort)
    try:
        while not (stop.requested or abort.is_set()):  # on_frame returns: the keys set a flag
            gui.on_frame(frame, view)
    finally:
        gui.close()
    done.result(timeout=TIMEOUT)
    return gui


@needs_x
@needs_render
def test_run_keys_pause_resume_and_stop(x_env, world):
    def user(x: Xdo, gui: TaskGUI) -> None:
        act(lambda: x.key("space"), lambda: gui.stop.paused, again=True)
        # the window only asks the run's signal: the loop stops the arm, the GUI never does
        assert world.arm.controller.mode == "velocity"
        act(lambda: x.key("space"), lambda: not gui.stop.paused, again=True)
        act(lambda: x.key("s"), lambda: gui.stop.requested, again=True)

    gui = _run_under_keys(x_env, world, user)
    assert (gui.stop.reason, gui.paused) == ("stop key", False)


@needs_x
@needs_render
def test_quit_while_paused_ends_the_pause_and_requests_the_stop(x_env, world):
    def user(x: Xdo, gui: TaskGUI) -> None:
        act(lambda: x.key("space"), lambda: gui.paused, again=True)
        act(lambda: x.key("q"), lambda: gui.stop.requested, again=True)

    gui = _run_under_keys(x_env, world, user)
    assert (gui.stop.reason, gui.paused) == ("quit", False)


class PrivilegedView:
    """Each new frame of ``camera`` with the true marker as its track state (no tracker needed),
    given to ``listener`` as ``TrackedFeatures`` gives each tracked frame."""

    def __init__(
        self, world: MujocoWorld, camera, listener: Callable[[int, Frame, TrackState], None]
    ):
        self.world, self.camera, self.listener = world, camera, listener
        self.stamp: float | None = None
        self.shown = 0

    def poll(self, _dt: float) -> None:
        frame = self.camera.read()
        if frame.stamp != self.stamp:
            self.stamp, self.shown = frame.stamp, self.shown + 1
            uv = marker_uv(self.world)
            self.listener(0, frame, TrackState(uv[None], uv, ok=True, score=1.0))


@pytest.mark.slow
@needs_x
@needs_render
def test_pick_then_run_to_the_target_under_the_gui(x_env, tmp_path):
    """The user clicks the tool and a target; the servo (privileged point) runs under the GUI,
    which the run video shows every tracked frame it writes."""
    w = MujocoWorld.build(scene("3dof"), cameras=1, depth=True, hand="box")
    q_goal, _ = w.sample_target(np.random.default_rng(3))
    tool, goal = marker_uv(w), w.sensor.true_features(q_goal)
    abort = threading.Event()
    camera = DeadlineCamera(w.camera("center"), abort)
    gui = TaskGUI(camera, window="uvs run test")
    x = Xdo(x_env, gui.window)

    picked = threading.Event()

    def user() -> None:
        mark_point(x, gui, tool)
        click(x, gui, goal[:2], lambda: gui.stage == "confirm")
        confirm(x, picked)

    done = drive(user, abort)
    try:
        try:
            selection = gui.pick()
        finally:
            picked.set()
        done.result(timeout=TIMEOUT)
        layout = w.sensor.layout
        J0 = explore_jacobian(w.arm, w.sensor)
        config = ServoConfig(trajectory="line", waypoints=8, max_steps=60)
        target = np.append(selection.target, goal[2])  # the picked pixel at the goal's depth
        video = VideoRecorder(tmp_path / "run.mp4", layout, gui=gui)
        seen = PrivilegedView(w, camera, video)
        w.clock.subscribe(seen.poll)
        result = Servo(w.arm, w.sensor, layout, config, observers=[gui, video]).run(target, J0)
        video.close()
    finally:
        gui.close()
        w.close()
    np.testing.assert_allclose(selection.region[0], tool, atol=2)
    assert result.reason == "reached", result
    assert gui.record is not None and gui.record.step == result.steps
    held = round(video.fps * END_HOLD)  # the last frame again, with how the run ended
    assert video.waypoints is not None and video.frames_written == seen.shown + held > held
    assert not gui.stop.requested


@needs_x
@needs_render
@pytest.mark.slow
def test_uvs_demo_gui_end_to_end(xvfb_display, tmp_path):
    """``uvs demo --gui``: xdotool presses c, clicks the cube face's corners and the target,
    starts; the run finishes; a screenshot shows the target overlay where it projects."""
    import json
    import sys
    from pathlib import Path

    from uvs.interface.overlay import TARGET_COLOR
    from uvs.runs.build import demo_world

    world, task = demo_world(0)  # the pick an automatic user makes: the cube face and a goal
    corners, goal = task.regions[0], task.goal[:2]  # run without depth: the goal pixel only
    world.close()
    env = {**__import__("os").environ, "DISPLAY": xvfb_display, "QT_QPA_PLATFORM": "xcb"}
    uvs = Path(sys.executable).with_name("uvs")
    out_dir, log_path = tmp_path / "runs", tmp_path / "demo.log"
    log = log_path.open("w")  # a file, not a pipe: a full pipe would block the demo
    demo = subprocess.Popen(
        [str(uvs), "demo", "--gui", "--no-depth", "--seed", "0", "--out", str(out_dir)],
        env=env,
        stdout=log,
        stderr=subprocess.STDOUT,
        text=True,
    )
    x = Xdo(xvfb_display, ": camera center")  # the pick window of camera center
    try:
        x.key_taken("c")
        for corner in corners:
            x.click_taken(*corner)
        x.click_taken(*goal)
        x.key_taken("Return")  # the panel shows the run
        target_seen = False
        deadline = time.monotonic() + RUN_TIMEOUT
        while demo.poll() is None and time.monotonic() < deadline:  # the target overlay
            time.sleep(1.0)
            try:
                shot = x.shown()
            except LookupError:  # the window closed at the end of the run
                break
            if shot is None:
                continue
            u, v = np.round(goal).astype(int)
            ring = shot[v - 12 : v + 13, u - 12 : u + 13].reshape(-1, 3)
            if np.any(np.all(np.abs(ring.astype(int) - TARGET_COLOR) < 40, axis=1)):
                target_seen = True
                break
        demo.wait(timeout=600)
    finally:
        demo.kill()
        log.close()
    out = log_path.read_text()
    assert demo.returncode == 0, out[-2000:]
    assert target_seen, "no target overlay at the clicked goal"
    (run,) = out_dir.iterdir()
    summary = json.loads((run / "summary.json").read_text())
    assert summary["success"] and summary["cameras"] == 1 and summary["depth"] is False
    np.testing.assert_allclose(summary["goal"], goal, atol=1.5)  # the clicked pixel
