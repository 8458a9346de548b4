"""The one supervisor between uvs's control code and any arm driver (simulated, ROS 1, ROS 2).

:class:`SafeArm` is an :class:`~uvs.protocols.Arm` around a driver (any object with the Arm
methods). Every reading and every command passes it:

- joint readings: finite, inside the joint limits (``reading_tolerance``), no farther than
  ``reading_tolerance`` from where the commands since the last reading can have taken the arm,
  and not frozen (bit for bit the same while the commands since it last changed should have
  moved a joint more than :data:`FROZEN_TRAVEL`); after a blocking move, within
  ``reading_tolerance`` of its target (a late reading is refused);
- position targets: finite, inside the joint limits, within ``max_step`` of the *measured*
  position; a blocking move must end within ``move_timeout`` of the arm's clock (off a ticked
  simulation the driver's call runs on a worker thread, so a hung driver cannot hang the run);
- velocity commands: finite, under every joint's speed limit, not leaving the joint limits within
  their duration ``T``, and each one expires ``T + command_grace`` after it was sent: the
  supervisor then stops the driver itself (on the simulated clock's ticks, or a timer thread
  that waits on the arm's clock: the wall clock, or a followed simulation's time, which may run
  far slower), so a stalled servo thread cannot keep the arm moving.

A refused reading or command raises :class:`SafetyFault` (a :class:`~uvs.errors.Fault`: the loop
ends the run with its message and the arm stopped); nothing refused reaches the driver. The loop
wraps whatever arm it is given (:meth:`SafeArm.around`), so no caller can bypass it.

Long because the supervisor's checks share its state (the last reading, the reachable box, the
running command and its expiry) under one lock; split, they would have to hand it around.
"""

from __future__ import annotations

import logging
import threading
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from uvs.errors import Fault
from uvs.protocols import Arm, ArmDriver
from uvs.safety.config import SafetyConfig

log = logging.getLogger(__name__)


# A joint reading must change once the commands since it last changed moved a joint this far (rad):
# far above any encoder's resolution.
FROZEN_TRAVEL = 0.01
EXPIRY_POLL = 0.005  # s of wall time between two looks of an expiry timer at the arm's clock


class SafetyFault(Fault):
    """A joint reading or a command that the safety layer refused."""


@dataclass(frozen=True)
class Command:
    """One entry of the supervisor's log: what was asked of the arm, and when (clock time)."""

    time: float
    kind: str  # "move", "velocity", "stop", "expired" or "refused"
    value: np.ndarray | None = None  # the target or the velocity
    until: float | None = None  # a velocity command's expiry
    reason: str = ""  # why a command was refused


class SafeArm:
    """The supervised :class:`~uvs.protocols.Arm` around ``driver`` (see the module docstring).

    ``commands`` logs every command (checked, refused, stopped, expired); ``checked`` counts the
    commands checked and ``refused`` those refused; ``travel`` adds up each joint's commanded
    motion (rad).
    """

    def __init__(self, driver: ArmDriver, config: SafetyConfig | None = None) -> None:
        if isinstance(driver, SafeArm):
            raise TypeError("the arm is supervised already: use SafeArm.around")
        self._driver = driver
        self.config = config or SafetyConfig()
        self.dof, self.active_joints = driver.dof, tuple(driver.active_joints)
        self._n = len(self.active_joints)  # vectors are in active-joint space
        self.joint_names, self.limits, self.clock = driver.joint_names, driver.limits, driver.clock
        self.commands: deque[Command] = deque(maxlen=100_000)
        self.checked = self.refused = 0
        self.travel = np.zeros(self._n)
        self._lock = threading.RLock()
        self._reach: tuple[np.ndarray, np.ndarray] | None = None
        self._reading: np.ndarray | None = None
        self._target: np.ndarray | None = None  # the last position target
        self._velocity: tuple[np.ndarray, float] | None = None  # (qdot, expiry) while it runs
        self._travel_at_change = self.travel.copy()  # ``travel`` when the reading last changed
        self._generation = 0
        self._timer: _Expiry | None = None
        self._simulated = hasattr(self.clock, "tick")  # the clock advances on this thread
        if self._simulated and hasattr(self.clock, "subscribe"):
            self.clock.subscribe(self._on_tick)

    @classmethod
    def around(cls, arm: Arm | ArmDriver, config: SafetyConfig | None = None) -> SafeArm:
        """``arm`` if it is supervised already, else ``arm`` supervised with ``config``."""
        return arm if isinstance(arm, SafeArm) else cls(arm, config)

    @property
    def driver(self) -> ArmDriver:
        """The driver, for reading backend state; commands go through this supervisor."""
        return self._driver

    @property
    def violations(self) -> int:
        """The limit events the driver counted (velocity clipped, braking before a limit)."""
        return int(getattr(self._driver, "violations", 0))

    # --- readings -------------------------------------------------------------------------

    def joint_positions(self) -> np.ndarray:
        """The driver's reading, checked (:class:`SafetyFault` when it cannot be true)."""
        q = np.asarray(self._driver.joint_positions(), dtype=float)
        with self._lock:
            if q.shape != (self._n,) or not np.all(np.isfinite(q)):
                raise SafetyFault(f"joint reading {q.tolist()} is not {self._n} finite numbers")
            tol = self.config.reading_tolerance
            lower, upper = self.limits.lower - tol, self.limits.upper + tol
            outside = np.flatnonzero((q < lower) | (q > upper))
            if outside.size:
                j = int(outside[0])
                raise SafetyFault(
                    f"joint reading {self.joint_names[j]}={q[j]:.3f} rad is outside its limits "
                    f"{self.limits.lower[j]:.3f} .. {self.limits.upper[j]:.3f}"
                )
            if self._reach is not None:
                lo, hi = self._reach
                jumped = np.flatnonzero((q < lo) | (q > hi))
                if jumped.size:
                    j = int(jumped[0])
                    raise SafetyFault(
                        f"joint reading jumped: {self.joint_names[j]}={q[j]:.3f} rad, but the "
                        f"commands since the last reading allow {lo[j]:.3f} .. {hi[j]:.3f}"
                    )
            if self._reading is not None and np.array_equal(q, self._reading):
                commanded = float(np.max(self.travel - self._travel_at_change, initial=0.0))
                if commanded > FROZEN_TRAVEL:
                    raise SafetyFault(
                        f"joint readings frozen: unchanged while the commands since moved a "
                        f"joint {commanded:.3f} rad"
                    )
            else:
                self._travel_at_change = self.travel.copy()
            self._reading = q
            self._reach = (q - tol, q + tol)
            self._extend_reach()
            return q.copy()

    def _extend_reach(self) -> None:
        """Widen the reachable box by the running commands (a move's target, a velocity's
        remaining travel)."""
        lo, hi = self._reach
        tol = self.config.reading_tolerance
        if self._target is not None:
            lo, hi = np.minimum(lo, self._target - tol), np.maximum(hi, self._target + tol)
        if self._velocity is not None:
            qdot, expiry = self._velocity
            travel = qdot * max(0.0, expiry - self.clock.now())
            lo, hi = lo + np.minimum(travel, 0.0), hi + np.maximum(travel, 0.0)
        self._reach = (lo, hi)

    def _last_reading(self) -> np.ndarray:
        return self._reading if self._reading is not None else self.joint_positions()

    # --- commands -------------------------------------------------------------------------

    def move_to(self, q: np.ndarray, blocking: bool = True) -> np.ndarray:
        """Move to ``q``: inside the limits, within ``max_step`` of the measured position.
        Returns the target passed to the driver."""
        self.checked += 1
        q = self._vector("position target", q)
        self._inside_limits("position target", q)
        measured = self.joint_positions()
        step = float(np.linalg.norm(q - measured))
        if step > self.config.max_step + 1e-9:
            self._refuse(
                f"position target {step:.3f} rad from the measured position "
                f"(limit {self.config.max_step} rad)"
            )
        with self._lock:
            self._cancel_velocity()
            self._target = q
            self.travel += np.abs(q - measured)
            self._extend_reach()
            self._log(Command(self.clock.now(), "move", q.copy()))
        self._call("move_to", lambda: self._driver.move_to(q, blocking=blocking))
        if blocking:  # the driver says the arm is there now
            with self._lock:
                tol = self.config.reading_tolerance
                self._target, self._reach = None, (q - tol, q + tol)
        return q.copy()

    def command_velocity(self, qdot: np.ndarray, duration: float) -> np.ndarray:
        """Run ``qdot`` for ``duration`` s; the supervisor stops the arm when it expires.
        Returns the velocity passed to the driver."""
        self.checked += 1
        qdot = self._vector("velocity", qdot)
        if not (np.isfinite(duration) and 0 < duration <= self.config.move_timeout):
            self._refuse(f"velocity duration {duration} s (expected 0 < T <= move_timeout)")
        fast = np.flatnonzero(np.abs(qdot) > self.limits.velocity * (1 + 1e-9))
        if fast.size:
            j = int(fast[0])
            self._refuse(
                f"velocity {self.joint_names[j]}={qdot[j]:.3f} rad/s is above its limit "
                f"{self.limits.velocity[j]:.3f} rad/s"
            )
        self._inside_limits("velocity end point", self._last_reading() + qdot * duration)
        with self._lock:
            now = self.clock.now()
            expiry = now + duration + self.config.command_grace
            self._cancel_velocity()
            self._target = None
            self._velocity = (qdot, expiry)
            self.travel += np.abs(qdot) * duration
            self._extend_reach()
            self._log(Command(now, "velocity", qdot.copy(), expiry))
            self._driver.command_velocity(qdot)
            if not self._simulated:
                generation = self._generation
                self._timer = _Expiry(self.clock, expiry, lambda: self._expire(generation))
        return qdot.copy()

    def stop(self) -> None:
        """Stop the arm now (always passed on)."""
        with self._lock:
            self._cancel_velocity()
            self._target = None
            self._log(Command(self.clock.now(), "stop"))
            self._driver.stop()

    # --- expiry ---------------------------------------------------------------------------

    def _cancel_velocity(self) -> None:
        self._generation += 1
        self._velocity = None
        if self._timer is not None:
            self._timer.cancel()
            self._timer = None

    def _on_tick(self, _dt: float) -> None:
        if self._velocity is not None and self.clock.now() >= self._velocity[1]:
            self._expire(self._generation)

    def _expire(self, generation: int) -> None:
        with self._lock:
            if generation != self._generation or self._velocity is None:
                return  # a newer command or a stop came first
            self._cancel_velocity()
            self._log(Command(self.clock.now(), "expired"))
            log.debug("velocity command expired: stopping the arm")
            self._driver.stop()

    # --- checks ---------------------------------------------------------------------------

    def _vector(self, what: str, value: np.ndarray) -> np.ndarray:
        try:
            v = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            self._refuse(f"{what} {value!r} is not a vector of numbers")
        if v.shape != (self._n,) or not np.all(np.isfinite(v)):
            self._refuse(f"{what} {v.tolist()} is not {self._n} finite numbers")
        return v

    def _inside_limits(self, what: str, q: np.ndarray) -> None:
        outside = np.flatnonzero((q < self.limits.lower - 1e-9) | (q > self.limits.upper + 1e-9))
        if outside.size:
            j = int(outside[0])
            self._refuse(
                f"{what} {self.joint_names[j]}={q[j]:.3f} rad is outside its limits "
                f"{self.limits.lower[j]:.3f} .. {self.limits.upper[j]:.3f}"
            )

    def _refuse(self, reason: str) -> None:
        self.refused += 1
        self._log(Command(self.clock.now(), "refused", reason=reason))
        raise SafetyFault(f"refused: {reason}")

    def _log(self, command: Command) -> None:
        self.commands.append(command)

    def _call(self, what: str, call: Callable[[], None]) -> None:
        """Run a blocking driver call within ``move_timeout`` of the arm's clock."""
        timeout = self.config.move_timeout
        if self._simulated:  # the call advances the clock itself: check the time it took
            start = self.clock.now()
            call()
            if self.clock.now() - start > timeout:
                self.stop()
                raise SafetyFault(f"the arm's {what} took longer than {timeout} s")
            return
        done, failure = threading.Event(), []

        def work() -> None:
            try:
                call()
            except BaseException as exc:  # handed to the caller's thread
                failure.append(exc)
            finally:
                done.set()

        threading.Thread(target=work, name=f"uvs-arm-{what}", daemon=True).start()
        # on the arm's clock: a followed simulation's time may run far slower than the wall
        # clock (its own watchdogs catch one that hangs), a GUI's keeps its window live
        deadline = self.clock.now() + timeout
        while not done.wait(0.0):
            remaining = deadline - self.clock.now()
            if remaining <= 0:
                self.stop()
                raise SafetyFault(f"the arm's {what} did not return within {timeout} s")
            try:
                self.clock.sleep(min(0.01, remaining))
            except BaseException:
                self.stop()
                raise
        if failure:
            raise failure[0]


class _Expiry(threading.Thread):
    """Calls ``expire`` once ``clock`` reaches ``at`` unless cancelled first; a clock that fails
    (a followed simulation's ``check``: dead or hung) expires it at once."""

    def __init__(self, clock: Any, at: float, expire: Callable[[], None]) -> None:
        super().__init__(name="uvs-expiry", daemon=True)
        self._now = getattr(clock, "check", clock.now)
        self._at, self._expire = at, expire
        self._cancelled = threading.Event()
        self.start()

    def cancel(self) -> None:
        self._cancelled.set()

    def run(self) -> None:
        try:
            while not self._cancelled.is_set() and self._now() < self._at:
                self._cancelled.wait(EXPIRY_POLL)
        except Exception:  # the clock failed: stop the arm now
            log.debug("the arm's clock failed while a velocity command ran", exc_info=True)
        if not self._cancelled.is_set():
            self._expire()
