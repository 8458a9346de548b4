"""The progress of a servo run on the terminal, and how it ended."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import IO, Any

PHASES = {"exploring": "motion", "servo": "step"}  # phase -> what it counts


class Progress:
    """A run's progress, as an observer: the exploration (motions), then the servo (steps, up
    to ``max_steps``), one line per step.

    On a terminal (``stream``, default stderr) each phase has a bar that stays on screen; when
    ``stream`` is not a terminal (a log file, a pipe) a plain line opens each phase instead. The
    step lines go to stdout.
    """

    def __init__(self, max_steps: int, stream: IO[str] | None = None) -> None:
        self.max_steps = max_steps
        self.stream = stream or sys.stderr
        self.live = self.stream.isatty()
        self.phase: str | None = None
        self.bar: Any = None

    def _enter(self, phase: str, total: int) -> None:
        if phase == self.phase:
            return
        self.close()
        self.phase, unit = phase, PHASES[phase]
        if self.live:
            from tqdm import tqdm

            self.bar = tqdm(total=total, desc=phase, unit=unit, leave=True, file=self.stream)
        else:
            print(f"{phase}: {total} {unit}s" + (" at most" if unit == "step" else ""), flush=True)

    def _count(self, done: int, note: str) -> None:
        if self.bar is not None:
            self.bar.update(done - self.bar.n)
            self.bar.set_postfix_str(note, refresh=True)

    def on_explore(self, record: Any) -> None:
        self._enter("exploring", record.motions)
        where = "back to the start" if record.offset == 0 else f"{record.offset:+g} rad"
        self._count(record.motion, f"{record.joint} {where}")

    def on_step(self, record: Any) -> None:
        import numpy as np

        self._enter("servo", self.max_steps)
        self._count(record.step, f"{record.image_error:.2f} px")
        line = (
            f"step {record.step:3d}  {record.phase:<11} waypoint {record.waypoint_index:2d}  "
            f"error {record.image_error:7.2f} px"
            + ("" if record.depth_error is None else f"  depth {record.depth_error * 1e3:6.1f} mm")
            + f"  |dq| {np.linalg.norm(record.dq):.3f} rad  cond {record.condition:8.1f}"
        )
        if self.bar is not None:
            self.bar.write(line)  # above the bar, on stdout
        else:
            print(line, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None


def status_line(success: bool, outcome: str, reason: str) -> str:
    """How a run ended, in words: reached, stopped (a request), or FAILED and why."""
    if success:
        return "reached"
    return reason if outcome == "stopped" else f"FAILED ({reason})"


TIMES = (("sim_time_s", "simulated"), ("time_s", "on the clock"))  # summary keys, words


def report(summary: dict, folder: Path, prefix: str = "") -> None:
    """Print how a run ended (from its summary, after ``prefix``) and where its folder is."""
    status = status_line(summary["success"], summary["outcome"], summary["reason"])
    error = summary["final_error_px"]
    steps = summary["steps"]
    print(
        prefix
        + status
        + ("" if steps is None else f" in {steps} steps")
        + ("" if error is None else f", final error {error:.2f} px")
        + "".join(f", {summary[k]:.1f} s {w}" for k, w in TIMES if summary.get(k) is not None),
        flush=True,
    )
    print(f"run folder: {folder}", flush=True)
