"""Sequence test (MTF protocol) on synthetic 640x480 videos with ground truth.

A textured plane (a scikit-image picture) moves over a textured background: its corners random-walk
1-3 px per frame, jump 10-20 px now and then, and the whole frame's gain and bias drift and step.
Success rate SR(t) = fraction of frames whose mean corner error < t, t = 0.1..20 px, for our
registration trackers and OpenCV's, twice: tracking straight through, and reinitialising on the
ground truth whenever the error exceeds 20 px (counting those failures).

Run: .venv/bin/python bench/tracking_sequence.py [--frames 300] [--sequences 3] [--workers 2]
Writes docs/tracking_sequence.png and prints the table.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import time
from collections.abc import Iterator
from multiprocessing import Pool

import cv2
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from skimage import data

from uvs.tracking import make_tracker
from uvs.tracking.regions import CANONICAL, quad_problem
from uvs.tracking.ssm import quad_homography

TARGETS = ("coffee", "chelsea", "astronaut")
BACKGROUNDS = ("gravel", "grass", "brick")
# inset 0: the ground-truth region is all target (the trackers' default stays off its border)
TRACKERS = (
    ("ic", {"am": "ssd", "inset": 0.0}),
    ("esm", {"am": "ssd", "inset": 0.0}),
    ("esm", {"am": "ncc", "inset": 0.0}),
    ("esm", {"am": "ncc", "levels": 3, "inset": 0.0}),
    ("pffc", {"am": "ncc", "inset": 0.0}),
    ("lmes", {"am": "ncc", "inset": 0.0}),
    ("lk", {}),
    ("ecc", {}),
    ("csrt", {}),
    ("kcf", {}),
    ("mosse", {}),
)
THRESHOLDS = np.linspace(0.1, 20.0, 200)
FAILURE = 20.0  # px: reinitialise above this mean corner error


def label(name: str, options: dict) -> str:
    text = name + (f"+{options['am']}" if "am" in options else "")
    return text + (f"-pyr{options['levels']}" if "levels" in options else "")


def sequence(index: int, frames: int, seed: int) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    """Frames (640x480 RGB uint8) and the target's true corners, deterministic per index."""
    rng = np.random.default_rng([seed, index])
    w, h = 640, 480
    background = cv2.resize(getattr(data, BACKGROUNDS[index % 3])(), (w, h))
    background = cv2.cvtColor(background, cv2.COLOR_GRAY2RGB).astype(np.float32)
    target = getattr(data, TARGETS[index % 3])()
    side = min(target.shape[:2])
    texture = cv2.resize(target[:side, :side], (200, 200), interpolation=cv2.INTER_AREA)
    square = np.array([[0.0, 0.0], [199, 0], [199, 199], [0, 199]])
    home = np.array([w / 2, h / 2]) + 160.0 * CANONICAL
    corners, step = home.copy(), rng.uniform(1.0, 3.0)
    gain, bias = 1.0, 0.0
    for _ in range(frames):
        K = quad_homography(corners) @ np.linalg.inv(quad_homography(square))
        plane = cv2.warpPerspective(texture, K, (w, h), flags=cv2.INTER_LINEAR).astype(np.float32)
        mask = cv2.warpPerspective(np.ones((200, 200), np.float32), K, (w, h))[..., None]
        frame = (mask * plane + (1 - mask) * background) * gain + 255.0 * bias
        yield np.clip(frame, 0, 255).astype(np.uint8), corners.copy()
        move = rng.normal(0, step / 2, 2) + rng.normal(0, step / 4, (4, 2))
        if rng.random() < 0.02:  # an occasional jump of 10-20 px
            angle = rng.uniform(0, 2 * np.pi)
            move += rng.uniform(10, 20) * np.array([np.cos(angle), np.sin(angle)])
        proposal = corners + move + 0.03 * (home - corners)  # stays near home, not degenerate
        if quad_problem(proposal, w, h) is None:
            corners = proposal
        gain = float(np.clip(gain + rng.normal(0, 0.01), 0.6, 1.4))
        bias = float(np.clip(bias + rng.normal(0, 0.005), -0.15, 0.15))
        if rng.random() < 0.02:  # a sudden global illumination change
            gain, bias = rng.uniform(0.7, 1.3), rng.uniform(-0.1, 0.1)


def run(job: tuple) -> tuple:
    """Per-frame errors without and with reinitialisation, failures and FPS for one tracker."""
    cv2.setNumThreads(1)
    (name, options), frames, sequences, seed = job
    straight, reinit, failures, seconds, count = [], [], 0, 0.0, 0
    for index in range(sequences):
        trackers = [make_tracker(name, **options), make_tracker(name, **options)]
        for k, (frame, truth) in enumerate(sequence(index, frames, seed)):
            if k == 0:
                for tracker in trackers:
                    tracker.initialize(frame, truth)
                continue
            t0 = time.perf_counter()
            state = trackers[0].update(frame)
            seconds += time.perf_counter() - t0
            count += 1
            straight.append(np.mean(np.linalg.norm(state.corners - truth, axis=1)))
            error = np.mean(np.linalg.norm(trackers[1].update(frame).corners - truth, axis=1))
            if not error <= FAILURE:  # NaN counts as a failure too
                failures += 1
                trackers[1].initialize(frame, truth)
                error = np.inf
            reinit.append(error)
    return (name, options), np.array(straight), np.array(reinit), failures, count / seconds


def success_rate(errors: np.ndarray) -> np.ndarray:
    return np.array([np.mean(np.nan_to_num(errors, nan=np.inf) < t) for t in THRESHOLDS])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=300)
    parser.add_argument("--sequences", type=int, default=3)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default="docs/tracking_sequence.png")
    args = parser.parse_args()
    jobs = [(tracker, args.frames, args.sequences, args.seed) for tracker in TRACKERS]
    t0 = time.perf_counter()
    with Pool(args.workers) as pool:
        results = pool.map(run, jobs)
    print(
        f"{args.sequences} sequences x {args.frames} frames (640x480); "
        f"wall {time.perf_counter() - t0:.0f} s"
    )
    marks = (1.0, 2.0, 5.0, 10.0, 20.0)
    head = " ".join(f"{f'SR({m:g})':>7}" for m in marks)
    print(f"{'tracker':<16} {'run':<8} {head} {'fails':>6} {'fps':>6}")
    figure, axes = plt.subplots(1, 2, figsize=(12, 5), sharey=True)
    for (name, options), straight, reinit, failures, rate in results:
        for run_name, errors, ax in (("straight", straight, axes[0]), ("reinit", reinit, axes[1])):
            curve = success_rate(errors)
            cells = " ".join(
                f"{np.mean(np.nan_to_num(errors, nan=np.inf) < m):>7.3f}" for m in marks
            )
            fails = f"{failures:>6d}" if run_name == "reinit" else f"{'':>6}"
            print(f"{label(name, options):<16} {run_name:<8} {cells} {fails} {rate:>6.0f}")
            style = "--" if not options else "-"
            ax.plot(THRESHOLDS, curve, style, label=label(name, options))
    axes[0].set_title("tracking straight through")
    axes[1].set_title(f"reinitialised when error > {FAILURE:g} px")
    for ax in axes:
        ax.set_xlabel("threshold t (px)")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("success rate SR(t)")
    axes[1].legend(fontsize=8, loc="lower right")
    figure.suptitle("Synthetic sequences: random walk, jumps, gain/bias (OpenCV dashed)")
    figure.tight_layout()
    figure.savefig(args.out, dpi=110)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
