"""Record a servo run to disk: a JSON-lines step log, a summary and plots (errors, each camera's
view, the Jacobian's condition number, and the joints against time when a trace was taken)."""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np

from uvs.control.records import StepRecord
from uvs.features.layout import FeatureLayout
from uvs.interface.plots import plot_camera_view, plot_condition, plot_errors, plot_joints
from uvs.interface.trace import JointTrace

STEPS_FILE = "steps.jsonl"
SUMMARY_FILE = "summary.json"
ERROR_PLOT = "error.png"
CONDITION_PLOT = "condition.png"
JOINTS_PLOT = "joints.png"


class RunRecorder:
    """An :class:`~uvs.control.records.Observer` that logs every step to ``run_dir``."""

    def __init__(self, run_dir: Path, layout: FeatureLayout) -> None:
        self.run_dir = Path(run_dir)
        self.layout = layout
        self.records: list[StepRecord] = []
        self.run_dir.mkdir(parents=True, exist_ok=True)
        self._log = (self.run_dir / STEPS_FILE).open("w", encoding="utf-8")

    def on_step(self, record: StepRecord) -> None:
        """Append the step to the log (flushed at once) and keep it for the plots."""
        self._log.write(json.dumps(record.to_json()) + "\n")
        self._log.flush()
        self.records.append(record)

    def close(self) -> None:
        """Close the step log (safe to call twice)."""
        self._log.close()

    def finish(
        self,
        summary: dict[str, Any],
        waypoints: np.ndarray,
        start: np.ndarray,
        goal: np.ndarray,
        trace: JointTrace | None = None,
        extra_files: Sequence[str] = (),
    ) -> Path:
        """Close the log, write the plots and ``summary.json``; return the run directory.

        ``extra_files`` names files other observers wrote into the run folder (e.g. a video).
        """
        self.close()
        files = [STEPS_FILE, *extra_files]
        if self.records:
            plot_errors(self.records, self.run_dir / ERROR_PLOT)
            plot_condition(self.records, self.run_dir / CONDITION_PLOT)
            files += [ERROR_PLOT, CONDITION_PLOT]
        if trace is not None and len(trace.times) > 1:
            times, positions = trace.arrays()
            plot_joints(times, positions, trace.arm.joint_names, self.run_dir / JOINTS_PLOT)
            files.append(JOINTS_PLOT)
        path = np.stack([r.y for r in self.records]) if self.records else None
        for cam in range(len(self.layout.image_sizes)):
            name = f"camera_{cam}.png"
            plot_camera_view(self.layout, cam, start, goal, waypoints, path, self.run_dir / name)
            files.append(name)
        files.append(SUMMARY_FILE)
        text = json.dumps({**summary, "files": files}, indent=2)
        (self.run_dir / SUMMARY_FILE).write_text(text + "\n", encoding="utf-8")
        return self.run_dir

    def __enter__(self) -> RunRecorder:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()


def read_steps(path: Path | str) -> list[dict[str, Any]]:
    """Load a ``steps.jsonl`` log back as a list of step dicts."""
    with Path(path).open(encoding="utf-8") as f:
        return [json.loads(line) for line in f if line.strip()]
