"""Model inputs and targets from recordings: (q, qdot, qddot) -> effort, qddot by filtering."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.signal import savgol_filter

from uvs.dynamics.dataset import Dataset
from uvs.errors import ParameterError, positive


def estimate_acceleration(
    time: np.ndarray, velocity: np.ndarray, window: float = 0.05, order: int = 2
) -> np.ndarray:
    """Joint accelerations by Savitzky-Golay differentiation of the velocity.

    Samples need not be evenly spaced (a 400 Hz listener on a 500 Hz loop is not): the velocity
    is interpolated onto an even grid at the median step, differentiated there over a ``window``
    (s) long local polynomial of ``order``, and interpolated back. Zero-phase (non-causal), which
    is right for identification from a finished recording.
    """
    positive("window", window)
    step = float(np.median(np.diff(time)))
    grid = np.arange(time[0], time[-1] + 0.5 * step, step)
    length = max(order + 2, int(round(window / step)) | 1)
    if grid.size < length:
        raise ParameterError("window", window, f"at most the recording's length ({time[-1]} s)")
    even = np.column_stack([np.interp(grid, time, v) for v in velocity.T])
    accel = savgol_filter(even, length, order, deriv=1, delta=step, axis=0, mode="interp")
    return np.column_stack([np.interp(time, grid, a) for a in accel.T])


@dataclass(frozen=True)
class Samples:
    """Rows of (q, qdot, qddot) and, for training/testing, the measured torques; (N, dof) each."""

    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray | None = None

    @property
    def dof(self) -> int:
        return self.q.shape[1]

    def __len__(self) -> int:
        return self.q.shape[0]

    def take(self, index: np.ndarray) -> Samples:
        tau = None if self.tau is None else self.tau[index]
        return Samples(self.q[index], self.qd[index], self.qdd[index], tau)

    def torques(self) -> np.ndarray:
        if self.tau is None:
            raise ParameterError("samples", "no torques", "samples with measured torques")
        return self.tau

    @classmethod
    def concat(cls, parts: Sequence[Samples]) -> Samples:
        tau = None if any(p.tau is None for p in parts) else np.concatenate([p.tau for p in parts])
        q, qd, qdd = (np.concatenate([getattr(p, n) for p in parts]) for n in ("q", "qd", "qdd"))
        return cls(q, qd, qdd, tau)


def samples_from(data: Dataset, window: float = 0.05) -> Samples:
    """A recording's samples, accelerations estimated over the whole recording."""
    qdd = estimate_acceleration(data.time, data.velocity, window)
    return Samples(data.position, data.velocity, qdd, data.effort)
