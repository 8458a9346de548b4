"""Pictures of a servo run: the error history and each camera's view of the task.

Figures are built with :class:`matplotlib.figure.Figure` and the Agg canvas, never pyplot,
so nothing opens a window and no figure outlives its ``savefig``.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from uvs.control.records import StepRecord
from uvs.features.layout import FeatureLayout
from uvs.interface.colormap import DEPTH_CMAP, depth_colors, depth_norm

SUCCESS_THRESHOLD_PX = 1.0


def _phase_spans(steps: np.ndarray, phases: list[str], phase: str) -> list[tuple[float, float]]:
    """Contiguous step ranges spent in ``phase``, padded half a step either side."""
    spans: list[tuple[float, float]] = []
    for step, p in zip(steps, phases, strict=True):
        if p != phase:
            continue
        if spans and spans[-1][1] == step - 0.5:
            spans[-1] = (spans[-1][0], step + 0.5)
        else:
            spans.append((step - 0.5, step + 0.5))
    return spans


def plot_errors(records: Sequence[StepRecord], path: Path) -> None:
    """Image error (px, log scale) per step, and depth error (mm) when depth was a feature."""
    steps = np.array([r.step for r in records], dtype=float)
    phases = [r.phase for r in records]
    image = np.array([r.image_error for r in records])
    with_depth = [r for r in records if r.depth_error is not None]

    fig = Figure(figsize=(8, 6 if with_depth else 4), layout="constrained")
    axes = fig.subplots(2 if with_depth else 1, 1, sharex=True, squeeze=False)[:, 0]
    fig.suptitle("Servo error per step")

    spans = _phase_spans(steps, phases, "convergence")
    for ax in axes:
        for i, (lo, hi) in enumerate(spans):
            ax.axvspan(
                lo,
                hi,
                color="tab:orange",
                alpha=0.15,
                label="convergence phase" if i == 0 else None,
            )
        ax.grid(True, which="both", alpha=0.3)

    ax = axes[0]
    ax.plot(steps, image, color="0.5", lw=1)
    for phase, marker, colour in (("waypoint", "o", "tab:blue"), ("convergence", "s", "tab:red")):
        mask = np.array([p == phase for p in phases], dtype=bool)
        if mask.any():
            ax.scatter(
                steps[mask],
                image[mask],
                marker=marker,
                color=colour,
                s=18,
                label=f"{phase} step",
                zorder=3,
            )
    ax.axhline(SUCCESS_THRESHOLD_PX, ls="--", color="k", lw=1, label="success threshold")
    ax.set_yscale("log")
    ax.set_ylabel("image error (px)")
    ax.legend(loc="upper right", fontsize="small")

    if with_depth:
        ax = axes[1]
        ax.plot(
            [r.step for r in with_depth],
            [1000.0 * r.depth_error for r in with_depth],
            marker=".",
            color="tab:green",
        )
        ax.set_ylabel("depth error (mm)")
    axes[-1].set_xlabel("step")
    fig.savefig(path)


def plot_camera_view(
    layout: FeatureLayout,
    camera: int,
    start: np.ndarray,
    goal: np.ndarray,
    waypoints: np.ndarray,
    path: np.ndarray | None,
    out: Path,
    title: str = "",
) -> None:
    """One camera's image frame with the start, waypoints, measured path and goal."""
    width, height = layout.image_sizes[camera]
    fig = Figure(figsize=(7, 5.5), layout="constrained")
    ax = fig.subplots()
    ax.add_patch(Rectangle((0, 0), width, height, fill=False, edgecolor="k", lw=1.5))

    waypoints = np.asarray(waypoints, dtype=float)
    if len(waypoints):
        uv = layout.uv(waypoints, camera).reshape(-1, 2)
        depths = layout.depths(waypoints, camera)
        if depths is not None:
            colours, mappable = depth_colors(depths), ScalarMappable(depth_norm(depths), DEPTH_CMAP)
            label = "depth (m)"
        else:
            index = np.repeat(np.arange(len(waypoints)), uv.shape[0] // len(waypoints))
            norm = Normalize(0, max(len(waypoints) - 1, 1))
            colours, mappable = DEPTH_CMAP(norm(index)), ScalarMappable(norm, DEPTH_CMAP)
            label = "waypoint"
        ax.scatter(
            uv[:, 0],
            uv[:, 1],
            c=colours,
            s=22,
            edgecolors="k",
            linewidths=0.3,
            label="waypoints",
            zorder=3,
        )
        fig.colorbar(mappable, ax=ax, label=label)

    if path is not None:
        trace = layout.uv(np.asarray(path, dtype=float), camera)  # (K, n, 2)
        for k in range(trace.shape[1]):
            ax.plot(
                trace[:, k, 0],
                trace[:, k, 1],
                color="tab:blue",
                lw=1.2,
                label="measured path" if k == 0 else None,
            )

    s = layout.uv(np.asarray(start, dtype=float), camera)
    g = layout.uv(np.asarray(goal, dtype=float), camera)
    ax.scatter(
        s[:, 0],
        s[:, 1],
        marker="o",
        s=60,
        facecolors="none",
        edgecolors="tab:green",
        linewidths=2,
        label="start",
        zorder=4,
    )
    ax.scatter(
        g[:, 0], g[:, 1], marker="x", s=80, color="red", linewidths=2, label="goal", zorder=5
    )

    margin = 0.05 * max(width, height)
    ax.set_xlim(-margin, width + margin)
    ax.set_ylim(height + margin, -margin)  # image v axis points down
    ax.set_aspect("equal")
    ax.set_xlabel("u (px)")
    ax.set_ylabel("v (px)")
    ax.set_title(title or f"camera {camera} ({width}x{height})")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    fig.savefig(out)


def plot_condition(records: Sequence[StepRecord], path: Path) -> None:
    """Condition number of the Jacobian each step solved with (log scale)."""
    fig = Figure(figsize=(8, 3), layout="constrained")
    ax = fig.subplots()
    ax.semilogy([r.step for r in records], [r.condition for r in records], "o-", ms=3)
    ax.set(xlabel="step", ylabel="condition number", title="Jacobian condition number")
    ax.grid(True, which="both", alpha=0.3)
    fig.savefig(path, dpi=100)


def plot_joints(times: np.ndarray, positions: np.ndarray, names: Sequence[str], path: Path) -> None:
    """Joint positions (rad) and velocities (rad/s, differentiated) against time."""
    velocities = np.gradient(positions, times, axis=0) if len(times) > 1 else positions * 0
    fig = Figure(figsize=(8, 6), layout="constrained")
    top, bottom = fig.subplots(2, 1, sharex=True)
    for j, name in enumerate(names):
        top.plot(times, positions[:, j], label=name)
        bottom.plot(times, velocities[:, j], label=name)
    top.set(ylabel="position (rad)", title="Active joints")
    bottom.set(xlabel="time (s)", ylabel="velocity (rad/s)")
    for ax in (top, bottom):
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize="small")
    fig.savefig(path, dpi=100)
