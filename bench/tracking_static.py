"""Baker & Matthews static test: frequency of convergence vs corner perturbation sigma.

A 100x100 template is cut from a grey scikit-image picture; its 4 corners are perturbed by
N(0, sigma^2) (for affine, the perturbation is projected onto affine motions) and each tracker,
started there on the same picture, must bring the RMS corner error to <= 1 px within 15
iterations (then, continuing from there, within 30). Every search method x {SSD, ZNCC} x
{affine, homography} runs beside OpenCV's findTransformECC on the same perturbations.

Run: .venv/bin/python bench/tracking_static.py [--trials 100] [--workers 2] [--methods esm ...]
(labels of ``METHODS``; all by default)
Writes docs/tracking_static.png and prints the table.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import time
from multiprocessing import Pool

import cv2
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from skimage import data

from uvs.tracking import make_tracker
from uvs.tracking.regions import CANONICAL
from uvs.tracking.ssm import AFFINE, quad_homography

PICTURES = ("camera", "coins", "brick")
METHODS = (
    ("fa", {}),
    ("fc", {}),
    ("ic", {}),
    ("esm", {}),
    ("pf", {}),
    ("pffc", {}),
    ("lmes", {}),
    ("hierarchical", {}),
    ("esm", {"levels": 3}),
    ("ic", {"levels": 3}),
)
SIGMAS = tuple(range(1, 11))


def label(name: str, options: dict) -> str:
    return name + (f"-pyr{options['levels']}" if "levels" in options else "")


def problems(trials: int, seed: int) -> list[tuple[int, float, np.ndarray, np.ndarray]]:
    """(picture index, sigma, true corners, homography perturbation, affine perturbation)."""
    rng = np.random.default_rng(seed)
    out = []
    for sigma in SIGMAS:
        for k in range(trials):
            out.append((k % len(PICTURES), sigma, rng.normal(0.0, sigma, (4, 2))))
    return out


def template_corners(picture: np.ndarray) -> np.ndarray:
    h, w = picture.shape
    return np.array([w / 2, h / 2]) + 100.0 * CANONICAL


def start_corners(truth: np.ndarray, noise: np.ndarray, ssm: str) -> np.ndarray:
    if ssm == "homography":
        return truth + noise
    H0 = quad_homography(truth)
    M = np.linalg.inv(H0) @ quad_homography(truth + noise)
    affine = H0 @ AFFINE.matrix(AFFINE.params(M))
    z = affine @ np.vstack([CANONICAL.T, np.ones(4)])
    return (z[:2] / z[2]).T


def rms(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.sum((a - b) ** 2, axis=1))))


def run_config(job: tuple) -> tuple:
    """Errors after 15 and 30 iterations, iterations and seconds for every trial of one config."""
    cv2.setNumThreads(1)
    key, trials, seed = job
    ssm, am, name, options = key
    pictures = [getattr(data, p)() for p in PICTURES]
    if name == "ecc":
        tracker = make_tracker("ecc", max_iterations=15, ssm=ssm)
    else:
        # inset 0: the protocol's template is the whole annotated region; the registration alone
        # (no failure detection or re-detection: the protocol restarts every trial itself)
        fixed = {} if name == "pf" else {"max_iterations": 15}
        fixed |= {"seed": seed} if name in ("pf", "pffc") else {}
        tracker = make_tracker(
            name, am=am, ssm=ssm, inset=0.0, redetect=False, **fixed, **options
        ).tracker
    current = None
    rows = []
    for index, sigma, noise in problems(trials, seed):
        picture = pictures[index]
        truth = template_corners(picture)
        if current != index:
            tracker.initialize(picture, truth)
            current = index
        tracker.reinitialize(picture, start_corners(truth, noise, ssm))
        t0 = time.perf_counter()
        first = tracker.update(picture)
        seconds = time.perf_counter() - t0
        iterations = getattr(tracker, "iterations", 0)
        err15 = rms(first.corners, truth)
        if np.all(np.isfinite(first.corners)) and err15 < 50:
            tracker.reinitialize(picture, first.corners)
            err30 = rms(tracker.update(picture).corners, truth)
        else:
            err30 = err15
        rows.append((sigma, err15, err30, iterations, seconds))
    return key, np.array(rows)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=100, help="trials per sigma")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default="docs/tracking_static.png")
    parser.add_argument("--methods", nargs="+", help="labels of METHODS (default: all)")
    args = parser.parse_args()
    chosen = [m for m in METHODS if args.methods is None or label(*m) in args.methods]
    keys = []
    for ssm in ("affine", "homography"):
        keys.append((ssm, "-", "ecc", {}))
        for am in ("ssd", "ncc"):
            keys += [(ssm, am, name, options) for name, options in chosen]
    jobs = [(key, args.trials, args.seed) for key in keys]
    t0 = time.perf_counter()
    with Pool(args.workers) as pool:
        results = dict((str(k), r) for k, r in pool.imap_unordered(run_config, jobs))
    wall = time.perf_counter() - t0
    print(f"{args.trials} trials per sigma on {', '.join(PICTURES)}; wall {wall:.0f} s")
    header = " ".join(f"{s:>4d}" for s in SIGMAS)
    print(f"{'ssm':<10} {'am':<4} {'method':<10} {'budget':>6} {header}  {'iter':>5} {'ms':>6}")
    figure, axes = plt.subplots(2, 2, figsize=(11, 8), sharex=True, sharey=True)
    for key in keys:
        ssm, am, name, options = key
        rows = results[str(key)]
        for budget, column in ((15, 1), (30, 2)):
            rates = [100 * np.mean(rows[rows[:, 0] == s, column] <= 1.0) for s in SIGMAS]
            cells = " ".join(f"{r:>4.0f}" for r in rates)
            extra = (
                f"{rows[:, 3].mean():>5.1f} {1e3 * rows[:, 4].mean():>6.2f}" if budget == 15 else ""
            )
            print(f"{ssm:<10} {am:<4} {label(name, options):<10} {budget:>6} {cells}  {extra}")
            if budget != 15:
                continue
            for row, panel_am in enumerate(("ssd", "ncc")):
                if am not in (panel_am, "-"):
                    continue
                ax = axes[row, 0 if ssm == "affine" else 1]
                style = dict(color="k", linestyle="--", linewidth=2) if name == "ecc" else {}
                ax.plot(SIGMAS, rates, marker=".", label=label(name, options), **style)
                ax.set_title(f"{ssm}, {panel_am.upper()} (ECC dashed)")
    for ax in axes.ravel():
        ax.grid(alpha=0.3)
        ax.set_ylim(0, 101)
    for ax in axes[1]:
        ax.set_xlabel("corner perturbation sigma (px)")
    for ax in axes[:, 0]:
        ax.set_ylabel("converged within 15 iterations (%)")
    axes[0, 1].legend(fontsize=8, loc="lower left")
    figure.suptitle(f"Static test (Baker & Matthews), {args.trials} trials per sigma")
    figure.tight_layout()
    figure.savefig(args.out, dpi=110)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
