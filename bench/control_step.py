"""Time of one UVS control step (Broyden update + solve) beside numpy.linalg.lstsq.

Run: .venv/bin/python bench/control_step.py
Both are timed in the same process on the same matrices; the ratio is the figure to quote.
"""

from __future__ import annotations

import timeit
from functools import partial

import numpy as np

from uvs.control.broyden import broyden_update
from uvs.control.solvers import solve


def control_step(J: np.ndarray, e: np.ndarray, dq: np.ndarray, dy: np.ndarray, method: str) -> None:
    """One UVS control step: Broyden update, then solve J dq = e."""
    J1, _ = broyden_update(J, dq, dy)
    solve(J1, e, method)


def main() -> None:
    rng = np.random.default_rng(0)
    print(f"{'dof':>3}  {'solver':<6} {'uvs step (us)':>14} {'lstsq (us)':>11} {'ratio':>6}")
    for dof in (2, 3, 4, 7):
        J = rng.normal(0, 100, (4, dof))
        e = rng.normal(0, 10, 4)
        dq = rng.normal(0, 0.05, dof)
        dy = J @ dq + rng.normal(0, 0.5, 4)
        for method in ("pinv", "qr", "svd", "dls"):
            n = 2000
            step = partial(control_step, J, e, dq, dy, method)
            baseline = partial(np.linalg.lstsq, J, e, rcond=None)
            ours = np.median(timeit.repeat(step, number=n, repeat=7)) / n * 1e6
            base = np.median(timeit.repeat(baseline, number=n, repeat=7)) / n * 1e6
            print(f"{dof:>3}  {method:<6} {ours:>14.1f} {base:>11.1f} {ours / base:>6.2f}")


if __name__ == "__main__":
    main()
