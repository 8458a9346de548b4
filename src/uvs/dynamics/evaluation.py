"""Honest evaluation: splits by trajectory segment, metrics per joint, seeds, the seed's table.

A shuffled split (the seed's) puts neighbouring 400 Hz samples on both sides, so a model that
memorises scores well; :func:`segment_split` cuts each recording into contiguous segments and
deals whole segments to train/validation/test, dropping ``guard`` samples at every cut so the
acceleration filter's window does not reach across it.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from uvs.dynamics.registry import make_model
from uvs.dynamics.samples import Samples
from uvs.dynamics.torque_models import TorqueModel
from uvs.errors import ParameterError
from uvs.robots import RobotDescription

log = logging.getLogger(__name__)
FRACTIONS = (0.7, 0.15, 0.15)


@dataclass(frozen=True)
class Split:
    """Sample indices of the three parts (into the concatenated recordings)."""

    train: np.ndarray
    val: np.ndarray
    test: np.ndarray

    def parts(self, samples: Samples) -> tuple[Samples, Samples, Samples]:
        return samples.take(self.train), samples.take(self.val), samples.take(self.test)


def _counts(total: int, fractions: Sequence[float]) -> list[int]:
    f = np.asarray(fractions, float)
    if f.size != 3 or np.any(f <= 0) or abs(f.sum() - 1) > 1e-9:
        raise ParameterError("fractions", fractions, "three positive numbers summing to 1")
    counts = np.maximum(1, np.round(f * total).astype(int))
    counts[0] = total - counts[1:].sum()
    if counts[0] < 1:
        raise ParameterError("segments", total, "enough segments for three parts")
    return counts.tolist()


def segment_split(
    lengths: Sequence[int],
    rng: np.random.Generator,
    segments: int = 20,
    fractions: Sequence[float] = FRACTIONS,
    guard: int = 40,
) -> Split:
    """Cut each recording (``lengths`` samples each) into ``segments`` contiguous pieces and
    deal whole pieces at random to train/val/test in ``fractions``; ``guard`` samples are
    dropped on each side of every cut."""
    pieces = []  # (start, stop) into the concatenation
    offset = 0
    for n in lengths:
        edges = np.linspace(0, n, segments + 1).round().astype(int)
        if np.diff(edges).min() <= 2 * guard:
            raise ParameterError("segments", segments, f"fewer, recordings of {n} samples")
        for a, b in zip(edges[:-1], edges[1:], strict=True):
            pieces.append((offset + a + (guard if a else 0), offset + b - (guard if b < n else 0)))
        offset += n
    order = rng.permutation(len(pieces))
    n_train, n_val, _ = _counts(len(pieces), fractions)
    groups = order[:n_train], order[n_train : n_train + n_val], order[n_train + n_val :]
    parts = [np.concatenate([np.arange(*pieces[i]) for i in sorted(g)]) for g in groups]
    return Split(*parts)


def shuffled_split(
    n: int, rng: np.random.Generator, fractions: Sequence[float] = FRACTIONS
) -> Split:
    """The seed's split: samples shuffled, then cut in ``fractions`` (leaks: see module doc)."""
    order = rng.permutation(n)
    n_train, n_val, _ = _counts(n, fractions)
    return Split(
        np.sort(order[:n_train]),
        np.sort(order[n_train : n_train + n_val]),
        np.sort(order[n_train + n_val :]),
    )


@dataclass(frozen=True)
class Metrics:
    """Per-joint errors of predicted torques: RMSE (N m), range-NRMSE (%), nMSE (%)."""

    rmse: np.ndarray
    nrmse: np.ndarray
    nmse: np.ndarray

    @classmethod
    def of(cls, predicted: np.ndarray, measured: np.ndarray) -> Metrics:
        err = predicted - measured
        mse = (err**2).mean(axis=0)
        spread = np.maximum(np.ptp(measured, axis=0), 1e-12)
        var = np.maximum(measured.var(axis=0), 1e-24)
        return cls(np.sqrt(mse), 100 * np.sqrt(mse) / spread, 100 * mse / var)


@dataclass(frozen=True)
class Trial:
    """One model trained with one seed on one split, scored on its test part (and extras)."""

    dataset: str
    split: str
    model: str
    seed: int
    scores: dict[str, Metrics]  # by test set name ("test", "fourier", ...)
    fit_seconds: float


def run_trial(
    kind: str,
    robot: RobotDescription,
    samples: Samples,
    split: Split,
    seed: int,
    *,
    extra: dict[str, Samples] | None = None,
    config: dict | None = None,
    labels: tuple[str, str] = ("", ""),
    progress: bool = False,
) -> tuple[Trial, TorqueModel]:
    """Fit ``kind`` on the split's train part (validation for early stopping) and score it."""
    train, val, test = split.parts(samples)
    model = make_model(kind, robot, **(config or {}))
    start = time.perf_counter()
    model.fit(train, val, seed=seed, progress=progress)
    seconds = time.perf_counter() - start
    scores = {"test": Metrics.of(model.predict(test), test.torques())}
    for name, s in (extra or {}).items():
        scores[name] = Metrics.of(model.predict(s), s.torques())
    log.info("%s seed %d: test NRMSE %.2f %%", kind, seed, scores["test"].nrmse.mean())
    return Trial(labels[0], labels[1], kind, seed, scores, seconds), model


def table_41(trials: Sequence[Trial], score: str = "test", title: str = "") -> str:
    """The seed's Table 4.1 layout: one row per dataset (and model), mean range-NRMSE (%) of
    each attempt (seed), their average and spread (sample standard deviation)."""
    keys = sorted({(t.dataset, t.split, t.model) for t in trials if score in t.scores})
    seeds = sorted({t.seed for t in trials})
    head = ["dataset", "split", "model", *(f"attempt {i + 1}" for i in range(len(seeds)))]
    lines = [title] if title else []
    lines.append(f"{head[0]:<14}{head[1]:<10}{head[2]:<10}" + "".join(f"{h:>11}" for h in head[3:]))
    lines[-1] += f"{'Avg':>8}{'sd':>7}"
    for key in keys:
        values = [
            t.scores[score].nrmse.mean()
            for s in seeds
            for t in trials
            if (t.dataset, t.split, t.model) == key and t.seed == s
        ]
        cells = "".join(f"{v:>11.2f}" for v in values)
        sd = np.std(values, ddof=1) if len(values) > 1 else 0.0
        lines.append(
            f"{key[0]:<14}{key[1]:<10}{key[2]:<10}{cells}{np.mean(values):>8.2f}{sd:>7.2f}"
        )
    return "\n".join(lines)


def joint_table(trials: Sequence[Trial], score: str = "test") -> str:
    """Per-joint RMSE (N m), range-NRMSE (%) and nMSE (%), mean over seeds, one row per model."""
    keys = sorted({(t.dataset, t.split, t.model) for t in trials if score in t.scores})
    lines = []
    for metric, fmt in (("rmse", "{:>7.3f}"), ("nrmse", "{:>7.2f}"), ("nmse", "{:>7.2f}")):
        dof = next(iter(trials)).scores[score].rmse.size
        lines.append(f"{metric:<36}" + "".join(f"{'J' + str(j + 1):>7}" for j in range(dof)))
        for key in keys:
            rows = [
                getattr(t.scores[score], metric)
                for t in trials
                if key == (t.dataset, t.split, t.model)
            ]
            mean = np.mean(rows, axis=0)
            lines.append(f"  {' / '.join(key):<34}" + "".join(fmt.format(v) for v in mean))
    return "\n".join(lines)


def plot_prediction(
    time: np.ndarray,
    measured: np.ndarray,
    predicted: dict[str, np.ndarray],
    path: str,
    joints: Sequence[int] = (0, 1, 2, 3),
) -> None:
    """Predicted vs measured torque of some joints over time, one panel per joint (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(joints), 1, figsize=(9, 2.0 * len(joints)), sharex=True)
    for ax, j in zip(np.atleast_1d(axes), joints, strict=True):
        ax.plot(time, measured[:, j], "k", lw=1.2, label="measured")
        for name, tau in predicted.items():
            ax.plot(time, tau[:, j], lw=0.9, label=name)
        ax.set_ylabel(f"J{j + 1} (N m)")
    np.atleast_1d(axes)[0].legend(ncol=len(predicted) + 1, fontsize=8, loc="upper right")
    np.atleast_1d(axes)[-1].set_xlabel("time (s)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
