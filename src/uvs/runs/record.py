"""A run recorded to its folder: the step log, the summary, the plots and the annotated video,
the same for simulated and real runs. The summary says what ran: the uvs version and commit,
the start time, the configuration with its derived defaults filled in."""

from __future__ import annotations

import json
import math
import time
from collections.abc import Sequence
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from uvs.control.records import Observer
from uvs.interface.recorder import RunRecorder
from uvs.interface.trace import JointTrace
from uvs.runs.config import MARKER, PRIVILEGED, RunConfig
from uvs.runs.provenance import provenance
from uvs.runs.run import Run, RunResult

VIDEO, GIF = "run.mp4", "run.gif"


def run_folder(run: Run, name: str) -> Path:
    """A new folder for the run under the configured ``recording.out``."""
    stamp = time.strftime("%Y%m%d-%H%M%S")
    folder = run.config.recording.out / f"{name}-seed{run.config.seed}-{stamp}"
    folder.mkdir(parents=True, exist_ok=True)
    return folder


def now_utc() -> str:
    """The time now, ISO 8601 in UTC (a run's ``started_at``)."""
    return datetime.now(UTC).isoformat(timespec="milliseconds")


def resolved_config(run: Run) -> dict[str, Any]:
    """``run``'s configuration as ``--config`` reads it, with the defaults derived from the
    scene and the world filled in: the active joints that ran, the simulated start position,
    the camera count and depth, the registration trackers' re-detection. A null left means a
    choice (e.g. ``target``: the automatic pick), not an unknown default."""
    cfg = run.config
    data = cfg.model_dump(mode="json")
    data["arm"]["active_joints"] = [j + 1 for j in run.arm.active_joints]
    if run.world is not None:
        data["arm"]["start"] = list(cfg.servo_scene().start)
    data["cameras"]["count"], data["cameras"]["depth"] = cfg.camera_count, cfg.depth
    tracker = cfg.tracker.name
    if cfg.tracker.redetect is None and run.tracked is not None and _registration(tracker):
        data["tracker"]["redetect"] = True
    return data


def _registration(tracker: str) -> bool:
    from uvs.tracking.factory import ALIASES, OPENCV_TRACKERS

    return (
        tracker not in (PRIVILEGED, MARKER) and ALIASES.get(tracker, tracker) not in OPENCV_TRACKERS
    )


def summary_of(run: Run, result: RunResult, started: str) -> dict[str, Any]:
    """The run's ``summary.json``: outcome, errors, what ran (uvs version, commit, the start
    time ``started``) and the configuration it ran with (:func:`resolved_config`)."""
    servo, cfg = result.servo, run.config
    summary = {
        "success": result.success,
        "outcome": result.outcome.name.lower(),
        "reason": servo.reason,
        "steps": servo.steps,
        "final_error_px": _number(servo.final_image_error),
        "final_depth_error_m": _number(servo.final_depth_error),
        "limit_violations": result.violations,
        "commands_checked": result.commands_checked,
        "commands_refused": result.commands_refused,
        "excluded_joints": list(servo.excluded_joints),
        "warnings": list(servo.warnings),
        "sim_time_s" if run.world is not None else "time_s": result.clock_time,
        "seed": cfg.seed,
        "world": cfg.world,
        "scene": run.world.scene.name if run.world is not None else cfg.scene,
        "cameras": cfg.camera_count,
        "depth": cfg.depth,
        "tracker": cfg.tracker.name if cfg.world != "geometric" else "projected points",
        "goal": servo.goal.tolist(),
        "final_jacobian": servo.jacobian.tolist() if servo.steps else None,
        **provenance(),
        "started_at": started,
        "config": resolved_config(run),
    }
    if result.true_errors is not None:
        summary["true_final_error_px"], summary["true_final_depth_error_m"] = result.true_errors
    frames = getattr(run.source, "report", None)  # live features: frames tracked, skipped, lag
    if frames is not None:
        summary["frames"] = frames()
    return summary


def _number(value: float | None) -> float | None:
    return None if value is None or not math.isfinite(value) else float(value)


def record(run: Run, folder: Path, observers: Sequence[Observer] = ()) -> dict[str, Any]:
    """Execute ``run`` writing its folder (log, plots, video, summary); returns the summary."""
    trace = JointTrace(run.arm)
    if not run.on_tick(trace):
        trace = None
    video = None
    if run.tracked is not None and (run.config.recording.video or run.gui is not None):
        from uvs.interface.run_video import VideoRecorder

        video = VideoRecorder(folder / VIDEO, run.layout, gui=run.gui, goal=run.goal)
        run.tracked.subscribe(video)
        observers = [*observers, video]
    with RunRecorder(folder, run.layout) as recorder:
        started = now_utc()
        result = run.execute([recorder, *observers])
        summary = summary_of(run, result, started)
        extra = []
        if video is not None:
            video.close(folder / GIF)
            extra = [VIDEO, GIF] if video.frames_written else []
        servo = result.servo
        recorder.finish(summary, servo.waypoints, servo.start, servo.goal, trace, extra)
    return summary


def record_failure(folder: Path, config: RunConfig, reason: str) -> dict[str, Any]:
    """The summary of a run that raised instead of ending with an outcome (written to
    ``folder``): a fault, with the exception as its reason, and what ran (as configured)."""
    summary = {
        "success": False,
        "outcome": "fault",
        "reason": reason,
        "steps": None,
        "final_error_px": None,
        "seed": config.seed,
        "world": config.world,
        **provenance(),
        "config": config.model_dump(mode="json"),
    }
    (folder / "summary.json").write_text(json.dumps(summary, indent=2), encoding="utf-8")
    return summary
