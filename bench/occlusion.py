"""Occlusion sequence benchmark: accuracy, recovery and the loss flag on labelled sequences.

Every tracker runs on the same held-out sequences (:mod:`uvs.tracking.sequences`: kinds clean,
occlusion, scale, turn, mixed; seed k's target is a procedural texture drawn from the seed, the
scikit-image ``immunohistochemistry`` picture or the ``motorcycle`` one, for k % 3 = 0, 1, 2:
pictures the project's other tests and benches do not use), started on the true corners of frame
0. Per tracker and kind, over the frames after the first:

- SR(t): the share of *scored* frames (at least half of the target visible) reported ok with a
  mean corner error <= t px. A frame reported lost (ok False) is a failure whatever its corners.
- recovery: for each dip of the visible fraction below 0.7, the frames from the first frame with
  >= 0.7 visible again until the tracker is ok within 5 px (0 if it never lost the target);
  ``rec<=5`` is the share of dips recovered within 5 frames, ``median`` their median (dips not
  recovered before the next dip or the end count as never).
- the loss flag (flagged = ok False) on scored frames: recall = flagged share of frames with an
  error > 20 px, precision = share of flagged frames with an error > 20 px, false alarms =
  flagged share of frames with an error < 5 px; ``hidden`` = flagged share of frames with less
  than half of the target visible (an honest tracker says lost there).

Run: .venv/bin/python bench/occlusion.py [--seeds 0 1] [--length 300] [--workers 2] [--quick]
[--trackers default ic ...] (labels of ``TRACKERS``; all by default)
Prints a markdown table.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import time
from dataclasses import dataclass
from functools import lru_cache
from multiprocessing import Pool

import cv2
import numpy as np
from tqdm import tqdm

from uvs.tracking import make_tracker
from uvs.tracking.sequences import KINDS, Sequence, make_sequence

# (label, make_tracker name or None for the default, options); make_tracker's registration
# trackers re-detect a lost target unless redetect=False; OpenCV's come bare
TRACKERS = (
    ("default", None, {}),
    ("default, redetect=False", None, {"redetect": False}),
    ("esm-pyr3", "esm", {"levels": 3}),
    ("ic", "ic", {}),
    ("lmes", "lmes", {}),
    ("hierarchical", "hierarchical", {}),
    ("pffc", "pffc", {}),
    ("ecc (OpenCV)", "ecc", {}),
    ("csrt (OpenCV)", "csrt", {}),
    ("kcf (OpenCV)", "kcf", {}),
)
SCORED = 0.5  # frames with at least this visible fraction are scored
RETURNED = 0.7  # visibility back to this starts the recovery count
LOST, GOOD = 20.0, 5.0  # px: an error above LOST should be flagged, below GOOD should not


@dataclass(frozen=True)
class Result:
    errors: np.ndarray  # (N-1,) mean corner error (inf for non-finite corners)
    ok: np.ndarray  # (N-1,) bool
    visible: np.ndarray  # (N-1,)
    seconds: float


def target(seed: int) -> np.ndarray | None:
    """Seed k's target texture: procedural (None), or a held-out scikit-image picture."""
    from skimage import data

    if seed % 3 == 0:
        return None
    picture = data.immunohistochemistry() if seed % 3 == 1 else data.stereo_motorcycle()[0]
    h, w = picture.shape[:2]
    side = min(h, w)
    square = picture[(h - side) // 2 : (h + side) // 2, (w - side) // 2 : (w + side) // 2]
    return cv2.resize(square, (256, 256), interpolation=cv2.INTER_AREA)


@lru_cache(maxsize=1)
def sequence(kind: str, seed: int, length: int) -> Sequence:
    return make_sequence(kind, seed, length, target(seed))


def build(name: str | None, options: dict):
    return make_tracker(**options) if name is None else make_tracker(name, **options)


def run(job: tuple) -> tuple:
    """One tracker on one sequence."""
    cv2.setNumThreads(1)
    (label, name, options), kind, seed, length = job
    seq = sequence(kind, seed, length)
    tracker = build(name, options)
    tracker.initialize(seq.frames[0], seq.corners[0])
    errors, ok, seconds = [], [], 0.0
    for frame, truth in zip(seq.frames[1:], seq.corners[1:], strict=True):
        t0 = time.perf_counter()
        state = tracker.update(frame)
        seconds += time.perf_counter() - t0
        error = float(np.mean(np.linalg.norm(state.corners - truth, axis=1)))
        errors.append(error if np.isfinite(error) else np.inf)
        ok.append(bool(state.ok))
    result = Result(np.array(errors), np.array(ok), seq.visible[1:], seconds)
    return label, kind, seed, result


def recoveries(result: Result) -> list[float]:
    """Frames to recover after each dip of visibility below RETURNED (inf: never)."""
    good = result.ok & (result.errors <= GOOD)
    low = result.visible < RETURNED
    returns = [k for k in range(1, len(low)) if low[k - 1] and not low[k]]
    out = []
    for r in returns:
        end = next((k for k in range(r, len(low)) if low[k]), len(low))
        hit = np.flatnonzero(good[r:end])
        out.append(float(hit[0]) if len(hit) else np.inf)
    return out


def share(mask: np.ndarray, of: np.ndarray) -> float:
    return float(np.sum(mask & of) / np.sum(of)) if np.any(of) else np.nan


def metrics(results: list[Result]) -> dict[str, float]:
    errors = np.concatenate([r.errors for r in results])
    ok = np.concatenate([r.ok for r in results])
    visible = np.concatenate([r.visible for r in results])
    scored, flagged = visible >= SCORED, ~ok
    row = {f"SR({t})": share(ok & (errors <= t), scored) for t in (2, 5, 10)}
    dips = [d for r in results for d in recoveries(r)]
    row["rec<=5"] = float(np.mean(np.array(dips) <= 5)) if dips else np.nan
    row["median"] = float(np.median(dips)) if dips else np.nan
    row["recall"] = share(flagged, scored & (errors > LOST))
    row["precision"] = share(errors > LOST, scored & flagged)
    row["false al."] = share(flagged, scored & (errors < GOOD))
    row["hidden"] = share(flagged, ~scored)
    frames, seconds = sum(len(r.errors) for r in results), sum(r.seconds for r in results)
    row["fps"] = frames / seconds
    return row


def cell(value: float, key: str) -> str:
    if np.isnan(value):
        return "-"
    if key == "fps":
        return f"{value:.0f}"
    if key == "median":
        return "never" if np.isinf(value) else f"{value:g}"
    return f"{value:.3f}"


def table(results: list[tuple], kinds: list[str], labels: list[str]) -> str:
    """Markdown, one block per kind (and one for all kinds together), one row per label."""
    by: dict[tuple[str, str], list[Result]] = {}
    for label, kind, _, result in results:
        by.setdefault((label, kind), []).append(result)
        by.setdefault((label, "all kinds"), []).append(result)
    lines = []
    for kind in [*kinds, "all kinds"] if len(kinds) > 1 else kinds:
        rows = [(label, metrics(by[label, kind])) for label in labels]
        keys = list(rows[0][1])
        lines += [f"| {kind} | " + " | ".join(keys) + " |", "|---" * (len(keys) + 1) + "|"]
        lines += [
            f"| {label} | " + " | ".join(cell(m[k], k) for k in keys) + " |" for label, m in rows
        ]
        lines.append("")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
    parser.add_argument("--kinds", nargs="+", default=list(KINDS), choices=KINDS)
    parser.add_argument("--length", type=int, default=300, help="frames per sequence")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--quick", action="store_true", help="one seed, 120 frames")
    labels = [label for label, _, _ in TRACKERS]
    parser.add_argument("--trackers", nargs="+", default=labels, choices=labels, metavar="LABEL")
    args = parser.parse_args()
    trackers = [t for t in TRACKERS if t[0] in args.trackers]
    if args.quick:
        args.seeds, args.length = args.seeds[:1], 120
    jobs = [
        (tracker, kind, seed, args.length)
        for kind in args.kinds
        for seed in args.seeds
        for tracker in trackers
    ]
    t0 = time.perf_counter()
    with Pool(args.workers) as pool:
        results = list(tqdm(pool.imap(run, jobs), total=len(jobs), desc="tracker x sequence"))
    print(
        f"\n{len(args.seeds)} seed(s) {args.seeds} x {args.length} frames (640x480) per kind; "
        f"wall {time.perf_counter() - t0:.0f} s\n"
    )
    print(table(results, args.kinds, [label for label, _, _ in trackers]))


if __name__ == "__main__":
    main()
