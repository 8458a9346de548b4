"""Tracker speed: frames per second on 640x480 frames, one core, beside OpenCV's trackers.

Registration trackers (homography, SSD and ZNCC; the registration alone) run at sampling grids
25x25, 50x50, 100x100 (ESM with its robust weights, and at 50x50 without them); the default
tracker as make_tracker() builds it (ESM + NCC with failure detection; re-detection only runs
while lost, never here), findTransformECC, KCF, CSRT, MOSSE and pyramidal LK run on the same
frames in the same process; the ESM / ECC ratio is printed.
Rates are per second of the process's CPU time (every library runs one thread), so other jobs on
a shared machine do not count against them. The frames follow a smooth random walk of the target
(about 1 px per frame), so the iteration counts are those of real tracking.

Run: .venv/bin/python bench/tracking_speed.py [--frames 100] [--repeats 3]
Writes docs/tracking_speed.png and prints the table.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import time

import cv2
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from skimage import data

from uvs.tracking import DEFAULT_TRACKER, make_tracker
from uvs.tracking.regions import CANONICAL
from uvs.tracking.ssm import homography

GRIDS = (25, 50, 100)
OURS = (("ic", "ssd"), ("esm", "ssd"), ("fc", "ssd"), ("fa", "ssd"), ("ic", "ncc"), ("esm", "ncc"))
OPENCV = ("ecc", "kcf", "csrt", "mosse", "lk")


def frames(count: int, seed: int) -> tuple[list[np.ndarray], np.ndarray]:
    """RGB 640x480 frames of a drifting scene and the target's first corners."""
    rng = np.random.default_rng(seed)
    scene = cv2.resize(data.astronaut(), (640, 480), interpolation=cv2.INTER_AREA)
    start = np.array([320.0, 200.0]) + 150.0 * CANONICAL
    out, corners = [], start.copy()
    for _ in range(count + 1):
        K = homography(start, corners)
        out.append(cv2.warpPerspective(scene, K, (640, 480), flags=cv2.INTER_LINEAR))
        corners = corners + rng.normal(0.0, 0.5, (4, 2)) + rng.normal(0.0, 0.8, 2)
    return out, start


def fps(
    name: str, video: list[np.ndarray], start: np.ndarray, repeats: int, bare: bool, **options
) -> float:
    """Median frames per CPU second of ``update`` over the video (initialisation not timed);
    ``bare``: the registration tracker alone, without the failure detector around it."""
    rates = []
    for _ in range(repeats):
        tracker = make_tracker(name, **options)
        tracker = tracker.tracker if bare else tracker
        tracker.initialize(video[0], start)
        t0 = time.process_time()
        for frame in video[1:]:
            tracker.update(frame)
        rates.append((len(video) - 1) / (time.process_time() - t0))
    return float(np.median(rates))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=100)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default="docs/tracking_speed.png")
    args = parser.parse_args()
    cv2.setNumThreads(1)
    video, start = frames(args.frames, args.seed)
    print(f"{args.frames} frames 640x480, 150x150 px target, one core (median of {args.repeats})")
    print(f"{'tracker':<22} " + " ".join(f"{f'{g}x{g}':>9}" for g in GRIDS))
    figure, ax = plt.subplots(figsize=(9, 5))
    measured = {}
    for name, am in OURS:
        rates = [fps(name, video, start, args.repeats, True, am=am, resolution=g) for g in GRIDS]
        measured[name, am] = rates[GRIDS.index(50)]
        print(f"{name + ' homography ' + am:<22} " + " ".join(f"{r:>9.0f}" for r in rates))
        ax.plot(GRIDS, rates, marker="o", label=f"{name}+{am}")
    plain = fps("esm", video, start, args.repeats, True, robust=False)
    print(f"{'esm, robust=False':<22} {'':>9} {plain:>9.0f}")
    default = fps(DEFAULT_TRACKER, video, start, args.repeats, False)
    print(f"{'default, with detector':<22} {'':>9} {default:>9.0f}")
    ax.plot([50], [default], marker="D", linestyle="", label="default (esm+ncc, detector)")
    lmes = fps("lmes", video, start, args.repeats, True)
    print(f"{'lmes homography ncc':<22} {'':>9} {lmes:>9.0f}")
    ax.plot([50], [lmes], marker="s", linestyle="", label="lmes+ncc (50)")
    for name in OPENCV:
        rate = fps(name, video, start, args.repeats, False)
        measured[name] = rate
        print(f"{'opencv ' + name:<22} {rate:>9.0f}")
        ax.axhline(rate, linestyle="--", linewidth=1, color="grey")
        ax.text(GRIDS[-1], rate, f" {name}", va="center", fontsize=8)
    esm = measured["esm", "ncc"]
    print(
        f"ESM + NCC at 50x50 / ECC: {esm / measured['ecc']:.1f}x registration alone "
        f"({plain / measured['ecc']:.1f}x without robust weights), "
        f"{default / measured['ecc']:.1f}x with the failure detector"
    )
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xticks(GRIDS, [f"{g}x{g}" for g in GRIDS])
    ax.set_xlabel("sampling grid")
    ax.set_ylabel("frames per second (one core)")
    ax.set_title("Tracker speed on 640x480 (OpenCV trackers dashed)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    figure.tight_layout()
    figure.savefig(args.out, dpi=110)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
