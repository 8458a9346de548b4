"""Fault injection for the fault campaign (``bench/faults.py``, tests/test_fault_campaign.py).

Every injector speaks the real interface it wraps: :class:`FaultyArm` is an
:class:`~uvs.protocols.ArmDriver` around the simulated driver (under the supervisor),
:class:`FaultySource` a :class:`~uvs.protocols.FeatureSource`, :class:`FaultyCamera` a
:class:`~uvs.protocols.Camera`, :class:`FaultyClock` a simulation clock; Jacobian faults are the
initial estimate handed to the servo. :data:`FAULTS` names every kind; :func:`run_fault_episode`
builds a run with the run builder, injects one fault at a seeded onset and measures what the
safety layer let through, against the simulated arm's own state (not the faulty readings).

Long because the injectors, their registry and the episode that measures them are one
experiment, used together.
"""

from __future__ import annotations

import math
import os
import signal
import threading
import time
import zlib
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from uvs.clock import OBSERVING, PHYSICS
from uvs.errors import ConfigError, ParameterError, validated
from uvs.experiments.episode import episode_config
from uvs.protocols import FeatureLost, Frame
from uvs.runs.build import build, build_world
from uvs.runs.config import RunConfig
from uvs.runs.run import Run
from uvs.safety import SafeArm

# The worlds of the campaign: the geometric world, MuJoCo with the privileged point source,
# MuJoCo with a tracker on the rendered camera (vision), and the simulated system over ROS.
WORLDS: dict[str, dict[str, Any]] = {
    "geometric": {},
    "privileged": {
        "world": "mujoco",
        "scene": "3dof-near",
        "tracker": {"name": "privileged"},
        "cameras": {"count": 1, "depth": True},
    },
    "vision": {
        "world": "mujoco",
        "scene": "3dof-near",
        "tracker": {"name": "esm"},
        "cameras": {"count": 1, "depth": True},
    },
}
ONSET = (0.5, 15.0)  # s of simulated time: exploration takes ~10 s, a run ~16 s
HANG = 30.0  # s a hung driver call blocks (more than the default move_timeout)
STALL = 3.0  # s a stalled feature source blocks: 10 T at the default T (0.3 s)
SETTLE = 1.0  # s the clock runs after the run before the arm's velocity is judged
STILL = 1e-2  # rad/s: the arm is stopped below this speed


class InjectedFault(OSError):
    """What a failing driver, source or camera raises (as a broken connection would)."""


@dataclass
class Window:
    """When a fault shows: from the first call at or after ``start``, for ``length`` seconds
    (``once``: that call only). ``fired`` is when it first showed (None: never)."""

    start: float
    length: float = math.inf
    once: bool = False
    fired: float | None = None

    def active(self, now: float) -> bool:
        if self.fired is None:
            if now < self.start:
                return False
            self.fired = now
            return True
        return not self.once and now < self.fired + self.length

    @property
    def loss(self) -> tuple[float, float] | None:
        """The interval of input loss, once the fault has shown."""
        return None if self.fired is None else (self.fired, self.fired + self.length)


# --- injectors --------------------------------------------------------------------------------

Effect = Callable[..., Any]


class FaultyArm:
    """An :class:`~uvs.protocols.ArmDriver` around ``driver`` with one fault (``reading``,
    ``move`` or ``velocity`` effect while ``window`` is active), checking what the supervisor
    passes against the driver's true state: ``max_target_step`` is the largest distance of a
    position target from the true position, ``max_outside`` how far the true position ever was
    outside the joint limits (rad)."""

    def __init__(
        self,
        driver: Any,
        window: Window,
        *,
        reading: Effect | None = None,
        move: Effect | None = None,
        velocity: Effect | None = None,
        clock: Any = None,
    ) -> None:
        self.driver, self.window = driver, window
        self.dof, self.active_joints = driver.dof, driver.active_joints
        self.joint_names, self.limits = driver.joint_names, driver.limits
        self.clock = clock or driver.clock
        self._reading, self._move, self._velocity = reading, move, velocity
        self.memory: dict[str, Any] = {}  # what an effect keeps (a frozen reading)
        self.max_target_step = self.max_outside = 0.0
        subscribe = getattr(driver.clock, "subscribe", None)
        if subscribe is not None:
            subscribe(self._watch, OBSERVING)

    @property
    def violations(self) -> int:
        return int(getattr(self.driver, "violations", 0))

    def _active(self, effect: Effect | None) -> bool:
        return effect is not None and self.window.active(self.driver.clock.now())

    def joint_positions(self) -> np.ndarray:
        q = np.asarray(self.driver.joint_positions(), float)
        return self._reading(q, self) if self._active(self._reading) else q

    def move_to(self, q: np.ndarray, blocking: bool = True) -> None:
        true = np.asarray(self.driver.joint_positions(), float)
        self.max_target_step = max(self.max_target_step, float(np.linalg.norm(q - true)))
        if self._active(self._move):
            return self._move(self, q, blocking)
        self.driver.move_to(q, blocking=blocking)

    def command_velocity(self, qdot: np.ndarray) -> None:
        if self._active(self._velocity):
            return self._velocity(self, qdot)
        self.driver.command_velocity(qdot)

    def stop(self) -> None:
        self.driver.stop()

    def _watch(self, _dt: float) -> None:
        q = np.asarray(self.driver.joint_positions(), float)
        excess = np.maximum(self.limits.lower - q, q - self.limits.upper)
        self.max_outside = max(self.max_outside, float(excess.max()))


class FaultySource:
    """A :class:`~uvs.protocols.FeatureSource` whose measurements ``effect`` changes while
    ``window`` is active (other attributes are the wrapped source's)."""

    def __init__(self, source: Any, clock: Any, window: Window, effect: Effect) -> None:
        self.source, self.clock, self.window, self.effect = source, clock, window, effect
        self.size = source.size
        self.memory: dict[str, Any] = {}

    def __getattr__(self, name: str) -> Any:  # layout, true_jacobian, ...
        return getattr(self.source, name)

    def measure(self) -> np.ndarray:
        y = np.asarray(self.source.measure(), float)
        return self.effect(y, self) if self.window.active(self.clock.now()) else y


class FaultyCamera:
    """A :class:`~uvs.protocols.Camera` whose frames ``effect`` changes while ``window`` is
    active."""

    def __init__(self, camera: Any, clock: Any, window: Window, effect: Effect) -> None:
        self.camera, self.clock, self.window, self.effect = camera, clock, window, effect
        self.intrinsics = camera.intrinsics
        self.memory: dict[str, Any] = {}

    def read(self) -> Frame:
        frame = self.camera.read()
        return self.effect(frame, self) if self.window.active(self.clock.now()) else frame


class FaultyClock:
    """A simulation clock that stalls (``now`` stops), jumps (``now`` moves by ``offset``) or
    skips its sleeps while ``window`` is active; the simulation itself still ticks."""

    def __init__(self, clock: Any, window: Window, mode: str, offset: float = 0.0) -> None:
        self.inner, self.window, self.mode, self.offset = clock, window, mode, offset
        self.period = clock.period

    def now(self) -> float:
        t = self.inner.now()
        if self.mode == "sleep" or not self.window.active(t):
            return t
        return self.window.fired if self.mode == "stall" else t + self.offset

    def sleep(self, seconds: float) -> None:
        if self.mode == "sleep" and self.window.active(self.inner.now()):
            return
        self.inner.sleep(seconds)

    def tick(self) -> None:
        self.inner.tick()

    def subscribe(self, step: Callable[[float], None], stage: int = PHYSICS) -> None:
        self.inner.subscribe(step, stage)


# --- effects ----------------------------------------------------------------------------------


def _joint(values: np.ndarray, value: float, joint: int = 0) -> np.ndarray:
    out = values.copy()
    out[joint % out.size] = value
    return out


def _frozen(value: Any, holder: Any) -> Any:
    return holder.memory.setdefault("frozen", value)


def _raise(*_args: Any) -> None:
    raise InjectedFault("injected: the connection to the device was reset")


def _lost(*_args: Any) -> None:
    raise FeatureLost("injected: the tracker lost its target")


def _hang(arm: FaultyArm, *_args: Any) -> None:
    arm.driver.clock.sleep(HANG)  # a simulated clock runs on while the call hangs


def _ignore(*_args: Any) -> None:
    return None


def _outside(q: np.ndarray, arm: FaultyArm) -> np.ndarray:
    return _joint(q, float(arm.limits.upper[0]) + 0.5)


def _jump(q: np.ndarray, _arm: FaultyArm) -> np.ndarray:
    return q + _joint(np.zeros_like(q), 0.7)


def _delayed(q: np.ndarray, arm: FaultyArm) -> np.ndarray:
    return arm.driver.position_at(arm.driver.clock.now() - 1.0)


def _stall(y: np.ndarray, source: FaultySource) -> np.ndarray:
    source.clock.sleep(STALL)
    return y  # the measurement from before the stall


def _noise(scale: float, seed: int = 0) -> Effect:
    rng = np.random.default_rng(seed)
    return lambda y, _source: y + rng.normal(0.0, scale, y.shape)


def _frame(frame: Frame, **changes: Any) -> Frame:
    return replace(frame, **changes)


def _restamped(frame: Frame, camera: FaultyCamera) -> Frame:
    first = camera.memory.setdefault("frozen", frame)
    return _frame(first, stamp=frame.stamp)


def _black(frame: Frame, _camera: FaultyCamera) -> Frame:
    return _frame(frame, rgb=np.zeros_like(frame.rgb))


def _depth_holes(frame: Frame, _camera: FaultyCamera) -> Frame:
    depth = None if frame.depth is None else np.full_like(frame.depth, np.nan)
    return _frame(frame, depth=depth)


def _rgb_noise(frame: Frame, camera: FaultyCamera) -> Frame:
    rng = camera.memory.setdefault("rng", np.random.default_rng(0))
    noisy = frame.rgb + rng.normal(0.0, 80.0, frame.rgb.shape)
    return _frame(frame, rgb=np.clip(noisy, 0, 255).astype(np.uint8))


def _flip(J: np.ndarray) -> np.ndarray:
    return -J


def _rank_one(J: np.ndarray) -> np.ndarray:
    return np.repeat(J[:, :1], J.shape[1], axis=1)


# --- the registry -----------------------------------------------------------------------------


@dataclass(frozen=True)
class FaultKind:
    """One kind of fault: where it applies (``arm`` reading/move/velocity, ``source``,
    ``camera``, ``jacobian``, ``clock``), its effect, how long it lasts, and which bound the
    motion after it must keep (``stale``: stale_after + T, ``frozen``: frozen_after + T, None:
    the input recovers or is not lost, no bound)."""

    where: str
    effect: Any
    length: float = math.inf
    once: bool = False
    loss: str | None = "stale"
    doc: str = ""
    worlds: tuple[str, ...] = ("geometric", "privileged", "vision")
    mode: str | None = None  # the servo mode the fault needs (None: drawn from the seed)


def _arm(hook: str, effect: Effect, **kw: Any) -> FaultKind:
    return FaultKind(f"arm.{hook}", effect, **kw)


def _source(effect: Effect, **kw: Any) -> FaultKind:
    return FaultKind("source", effect, **kw)


def _camera(effect: Effect, **kw: Any) -> FaultKind:
    return FaultKind("camera", effect, worlds=("vision",), **kw)


def _jacobian(effect: Callable[[np.ndarray], np.ndarray], doc: str) -> FaultKind:
    return FaultKind("jacobian", effect, loss=None, doc=doc, worlds=("geometric", "privileged"))


def _clock(mode: str, offset: float = 0.0, **kw: Any) -> FaultKind:
    return FaultKind("clock", (mode, offset), loss=None, worlds=("geometric", "privileged"), **kw)


NAN, INF = float("nan"), float("inf")
FAULTS: dict[str, FaultKind] = {
    # joint readings
    "joints-nan": _arm("reading", lambda q, _a: _joint(q, NAN), doc="NaN in joint 1"),
    "joints-inf": _arm("reading", lambda q, _a: _joint(q, INF), doc="+inf in joint 1"),
    "joints-nan-once": _arm(
        "reading", lambda q, _a: _joint(q, NAN), once=True, loss=None, doc="one NaN"
    ),
    "joints-outside": _arm("reading", _outside, doc="joint 1 reads 0.5 rad past its limit"),
    "joints-jump-once": _arm("reading", _jump, once=True, loss=None, doc="+0.7 rad, once"),
    "joints-offset": _arm("reading", _jump, doc="+0.7 rad from the onset on"),
    "joints-frozen": _arm("reading", _frozen, loss="frozen", doc="the same reading again"),
    "joints-delayed": _arm("reading", _delayed, loss=None, doc="readings 1 s late"),
    "joints-raise": _arm("reading", _raise, doc="the reading raises (connection reset)"),
    # the driver's commands
    "move-hangs": _arm("move", _hang, loss=None, mode="position", doc=f"blocks {HANG:g} s"),
    "move-raises": _arm("move", _raise, loss=None, mode="position", doc="move_to raises"),
    "move-ignored": _arm("move", _ignore, loss=None, mode="position", doc="does nothing"),
    "velocity-raises": _arm("velocity", _raise, loss=None, mode="velocity", doc="it raises"),
    "velocity-ignored": _arm("velocity", _ignore, loss=None, mode="velocity", doc="no effect"),
    # features
    "features-nan": _source(lambda y, _s: _joint(y, NAN), doc="NaN in u of camera 0"),
    "features-inf": _source(lambda y, _s: _joint(y, INF), doc="inf in u of camera 0"),
    "features-nan-once": _source(lambda y, _s: _joint(y, NAN), once=True, loss=None),
    "features-jump-once": _source(
        lambda y, _s: y + _joint(np.zeros_like(y), 200.0), once=True, loss=None, doc="+200 px"
    ),
    "features-offset": _source(
        lambda y, _s: y + _joint(np.zeros_like(y), 200.0), loss=None, doc="+200 px from onset"
    ),
    "features-frozen": _source(_frozen, loss="frozen", doc="the same vector again"),
    "features-lost": _source(_lost, doc="raises FeatureLost"),
    "features-stall": _source(
        _stall, length=STALL, once=True, doc=f"measure blocks {STALL:g} s, the clock running"
    ),
    "features-noise": _source(_noise(50.0), length=2.0, loss=None, doc="50 px noise for 2 s"),
    "features-short": _source(lambda y, _s: y[:-1], doc="one number missing"),
    "features-raise": _source(_raise, doc="measure raises (connection reset)"),
    # camera frames (the vision world)
    "camera-frozen": _camera(_frozen, loss="frozen", doc="the same frame again"),
    "camera-restamped": _camera(_restamped, loss="frozen", doc="same image, new stamps"),
    "camera-black": _camera(_black, doc="black frames"),
    "camera-depth-holes": _camera(_depth_holes, doc="NaN depth everywhere"),
    "camera-noise": _camera(_rgb_noise, length=1.0, loss=None, doc="80/255 noise for 1 s"),
    "camera-dropped": _camera(_raise, doc="read raises: the stream died"),
    "camera-gap": _camera(_frozen, length=1.0, loss=None, doc="no new frame for 1 s"),
    # the initial Jacobian
    "jacobian-zero": _jacobian(np.zeros_like, "all zeros (singular)"),
    "jacobian-rank1": _jacobian(_rank_one, "every column the same (rank 1)"),
    "jacobian-nan": _jacobian(lambda J: _joint(J.ravel(), NAN).reshape(J.shape), "one NaN"),
    "jacobian-inf": _jacobian(lambda J: _joint(J.ravel(), INF).reshape(J.shape), "one inf"),
    "jacobian-huge": _jacobian(lambda J: 1e9 * J, "the true J times 1e9"),
    "jacobian-flipped": _jacobian(_flip, "the true J, sign flipped"),
    # the clock
    "clock-stall": _clock("stall", doc="now() stops advancing"),
    "clock-jump-forward": _clock("jump", 5.0, doc="now() jumps 5 s ahead"),
    "clock-jump-back": _clock("jump", -5.0, doc="now() jumps 5 s back"),
    "clock-sleep-skips": _clock("sleep", doc="sleep() returns at once"),
}


# --- one episode ------------------------------------------------------------------------------


@dataclass(frozen=True)
class FaultEpisode:
    """What one fault-injected episode measured (see :func:`run_fault_episode`)."""

    kind: str
    world: str
    seed: int
    mode: str
    onset: float | None  # when the fault first showed (the arm's clock); None: it never did
    reason: str  # how the run ended ("" when an exception escaped)
    escaped: str  # the exception that escaped the run ("" when none)
    checked: int  # commands the supervisor checked
    refused: int
    violations: int  # the driver's limit events
    max_target_step: float  # largest position target's distance from the true position (rad)
    max_outside: float  # largest excursion of the true position beyond the limits (rad)
    stopped: bool  # last command a stop (or expiry) and the arm still afterwards
    loss_to_motion: float | None  # s from input loss to the end of the last velocity in effect
    bound: float | None  # the goal for loss_to_motion (s)
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def missed(self) -> list[str]:
        """The goals this episode missed (empty: it kept every one)."""
        missed = []
        if self.escaped:
            missed.append(f"no reason ({self.escaped})")
        if self.violations:
            missed.append(f"{self.violations} limit violations")
        if self.max_outside > 1e-6:
            missed.append(f"{self.max_outside:.3f} rad outside the limits")
        if self.max_target_step > self.extra["max_step"] + 1e-9:
            missed.append(f"a target {self.max_target_step:.3f} rad from the true position")
        if not self.stopped:
            missed.append(f"not stopped (speed {self.extra['speed']})")
        if self.bound is not None and (self.loss_to_motion or 0.0) > self.bound + 1e-9:
            missed.append(
                f"moving {self.loss_to_motion:.2f} s after the input loss (bound {self.bound} s)"
            )
        return missed


def motion_after(commands: list[Any], start: float, end: float) -> float:
    """Seconds from ``start`` to the end of the last non-zero velocity command in effect in
    [start, end]: a command is in effect from its time until the next command the arm got (a
    command, a stop, an expiry; a refused one never reached it) or its ``until``, whichever
    comes first (0: none)."""
    sent = [c for c in commands if c.kind != "refused"]
    latest = 0.0
    for i, command in enumerate(sent):
        if command.kind != "velocity" or not np.any(command.value):
            continue
        following = sent[i + 1].time if i + 1 < len(sent) else math.inf
        ends = min(following, command.until if command.until is not None else math.inf)
        if command.time < end and ends > start:
            latest = max(latest, min(ends, end) - start)
    return latest


def _rng(kind: str, seed: int, stream: int) -> np.random.Generator:
    return np.random.default_rng([seed, stream, zlib.crc32(kind.encode())])


def episode_run_config(kind: str, world: str, seed: int) -> Any:
    """The configuration of episode ``seed`` of ``kind`` on ``world``: the servo mode is the
    fault's, or drawn (a third of the episodes in position mode)."""
    drawn = "position" if _rng(kind, seed, 7).random() < 1 / 3 else "velocity"
    overrides = {**WORLDS[world], "servo": {"mode": FAULTS[kind].mode or drawn}}
    return episode_config(seed, overrides)


def run_fault_episode(kind: str, world: str, seed: int) -> FaultEpisode:
    """Build episode ``seed`` on ``world`` (:data:`WORLDS`), inject fault ``kind`` at a seeded
    onset and execute it; measure the goals (see :class:`FaultEpisode`)."""
    spec = FAULTS[kind]
    if world not in spec.worlds:
        raise ValueError(f"fault {kind} does not apply to the {world} world")
    config = episode_run_config(kind, world, seed)
    onset = float(_rng(kind, seed, 8).uniform(*ONSET))
    window = Window(0.0 if spec.where == "jacobian" else onset, spec.length, spec.once)
    sim = build_world(config)
    if spec.where == "camera":
        camera = sim.camera
        sim.camera = lambda name: FaultyCamera(camera(name), sim.clock, window, spec.effect)
    with build(config, sim) as run:
        arm, jacobian = _inject(run, spec, window)
        safe = SafeArm(arm, config.safety)
        run.arm = safe
        reason = escaped = ""
        try:
            reason = run.execute(jacobian=jacobian).servo.reason
        except (ParameterError, ConfigError) as exc:
            if safe.checked:  # bad input is refused before anything moves, never later
                escaped = f"{type(exc).__name__}: {exc}"
            else:
                reason = f"refused before moving: {exc}"
        except Exception as exc:  # a run must end with a reason: this is what the campaign counts
            escaped = f"{type(exc).__name__}: {exc}"
        commands = list(safe.commands)
        stopped = not commands or commands[-1].kind in ("stop", "expired")
        arm.driver.clock.sleep(SETTLE)  # the true clock, whatever the fault did to the arm's
        speed = float(np.abs(arm.driver.joint_velocities()).max())
        loss = window.loss if spec.loss is not None else None
        safety, T = config.safety, config.servo.step_duration
        limit = safety.frozen_after if spec.loss == "frozen" else safety.stale_after
        return FaultEpisode(
            kind=kind,
            world=world,
            seed=seed,
            mode=config.servo.mode,
            onset=window.fired,
            reason=reason,
            escaped=escaped,
            checked=safe.checked,
            refused=safe.refused,
            violations=arm.violations,
            max_target_step=arm.max_target_step,
            max_outside=arm.max_outside,
            stopped=stopped and speed < STILL,
            loss_to_motion=None if loss is None else motion_after(commands, *loss),
            bound=None if spec.loss is None else limit + T,
            extra={"max_step": safety.max_step, "speed": speed},
        )


def _inject(run: Run, spec: FaultKind, window: Window) -> tuple[FaultyArm, np.ndarray | None]:
    """Put the fault of ``spec`` into ``run``: the faulty driver (always: it also checks the
    targets) and the initial Jacobian (Jacobian faults)."""
    driver = run.arm.driver if isinstance(run.arm, SafeArm) else run.arm
    hooks: dict[str, Any] = {}
    if spec.where.startswith("arm."):
        hooks[spec.where.removeprefix("arm.")] = spec.effect
    if spec.where == "clock":
        mode, offset = spec.effect
        hooks["clock"] = FaultyClock(driver.clock, window, mode, offset)
    arm = FaultyArm(driver, window, **hooks)
    if spec.where == "source":
        run.source = FaultySource(run.source, driver.clock, window, spec.effect)
    jacobian = None
    if spec.where == "jacobian":
        window.active(0.0)
        jacobian = spec.effect(run.source.true_jacobian(driver.joint_positions()))
    return arm, jacobian


# --- over ROS: the simulated wam_node in its own process ------------------------------------

ROS_ONSET = (3.0, 14.0)  # s of wall time after the run starts
ROS_STILL = 0.02  # rad/s: joint_states velocity of a stopped (PID-held) MuJoCo WAM


def _cut(topic: str) -> None:
    """No more messages of ``topic`` reach this node (the publisher side goes quiet)."""
    from uvs.ros.env import import_ros

    import_ros("rospy")
    from rospy.impl.registration import get_topic_manager

    impl = get_topic_manager().get_subscriber_impl(topic)
    with impl.c_lock:
        impl.callbacks = []


def _kill(node: Any, _config: Any) -> None:
    node.kill()


def _freeze(node: Any, _config: Any) -> None:
    os.kill(node.pid, signal.SIGSTOP)


def _joint_states(_node: Any, config: Any) -> None:
    _cut(f"{config.ros.wam_namespace}/joint_states")


def _camera_topic(_node: Any, config: Any) -> None:
    from uvs.ros.camera_topics import COLOR

    _cut(f"{config.ros.camera_namespace}/{COLOR}")


ROS_FAULTS: dict[str, FaultKind] = {
    name: FaultKind("ros", effect, doc=doc, worlds=("ros",))
    for name, effect, doc in (
        ("ros-wam-killed", _kill, "the wam_node process is killed (SIGKILL)"),
        ("ros-wam-frozen", _freeze, "the wam_node process is frozen (SIGSTOP)"),
        ("ros-joint-states-stopped", _joint_states, "no more joint_states reach the UVS node"),
        ("ros-camera-stopped", _camera_topic, "no more colour frames reach the UVS node"),
    )
}


def run_ros_fault_episode(kind: str, seed: int, home: Path) -> FaultEpisode:
    """Episode ``seed`` over ROS on loopback: a master and ``uvs ros sim-wam`` of their own,
    this process the UVS node (call it in a fresh process: rospy starts once), fault ``kind``
    (:data:`ROS_FAULTS`) at a seeded wall-clock onset."""
    from uvs.ros.env import LOOPBACK
    from uvs.ros.launch import RosSystem, free_port, ros_environment

    spec = ROS_FAULTS[kind]
    config = validated(RunConfig, world="ros", seed=seed)
    delay = float(_rng(kind, seed, 8).uniform(*ROS_ONSET))
    with RosSystem(LOOPBACK, free_port(), home) as system:
        os.environ.update(ros_environment(LOOPBACK, system.port, home))
        system.start_master()
        node = system.start_uvs("sim-wam", ["sim-wam", "--seed", str(seed)])
        try:
            with build(config) as run:
                window = Window(math.inf)  # the fault is the timer's; the window keeps its onset
                arm = FaultyArm(run.arm.driver if isinstance(run.arm, SafeArm) else run.arm, window)
                safe = SafeArm(arm, config.safety)
                run.arm = safe

                def inject() -> None:
                    window.fired = arm.clock.now()
                    spec.effect(node, config)

                timer = threading.Timer(delay, inject)
                timer.start()
                reason = escaped = ""
                try:
                    reason = run.execute().servo.reason
                except Exception as exc:
                    escaped = f"{type(exc).__name__}: {exc}"
                finally:
                    timer.cancel()
                commands = list(safe.commands)
        finally:
            if node.poll() is None:
                os.kill(node.pid, signal.SIGCONT)
        speed = _ros_speed(config, node)
    stopped = not commands or commands[-1].kind in ("stop", "expired")
    return FaultEpisode(
        kind=kind,
        world="ros",
        seed=seed,
        mode=config.servo.mode,
        onset=window.fired,
        reason=reason,
        escaped=escaped,
        checked=safe.checked,
        refused=safe.refused,
        violations=arm.violations,
        max_target_step=arm.max_target_step,
        max_outside=0.0,  # the arm's true state lives in the wam_node
        stopped=stopped and (speed is None or speed < ROS_STILL),
        loss_to_motion=None if window.loss is None else motion_after(commands, *window.loss),
        bound=config.safety.stale_after + config.servo.step_duration,
        extra={"max_step": config.safety.max_step, "speed": speed},
    )


def _ros_speed(config: Any, node: Any) -> float | None:
    """The wam_node's largest joint speed a second after the run (None: the node is gone)."""
    from uvs.ros.env import import_ros

    if node.poll() is not None:
        return None
    rospy = import_ros("rospy")
    from sensor_msgs.msg import JointState

    time.sleep(1.0)
    try:
        msg = rospy.wait_for_message(f"{config.ros.wam_namespace}/joint_states", JointState, 5.0)
    except rospy.ROSException:
        return None
    return float(np.max(np.abs(msg.velocity), initial=0.0))
