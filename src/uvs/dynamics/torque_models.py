"""Inverse-dynamics models behind one interface: ``fit(train, val, seed)``, ``predict(samples)``.

Plain baselines (training mean, linear regression) and the physics baseline (rigid-body
regressor of :mod:`uvs.dynamics.regressor` plus per-joint viscous and Coulomb friction, least
squares) live here; the networks in :mod:`uvs.dynamics.networks`; the kinds by name and the
model files in :mod:`uvs.dynamics.registry`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Iterator
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from uvs.dynamics.regressor import rigid_body_regressor
from uvs.dynamics.samples import Samples
from uvs.errors import ParameterError
from uvs.robots import RobotDescription

CHUNK = 2500  # samples per regressor block (keeps the einsums in cache)
MAX_SAMPLES = 100_000_000  # a bound for the options that size a fit


def strided(samples: Samples, limit: int) -> Samples:
    """At most ``limit`` evenly strided samples (all of them when there are fewer)."""
    stride = max(1, -(-len(samples) // limit))
    return samples if stride == 1 else samples.take(np.arange(0, len(samples), stride))


class TorqueModel(ABC):
    """Predicts joint torques (N, dof) from joint states (q, qdot[, qddot])."""

    kind: ClassVar[str]
    needs_torch: ClassVar[bool] = False  # fitting does (prediction never)

    def __init__(self, robot: RobotDescription) -> None:
        self.robot = robot

    @abstractmethod
    def fit(
        self, train: Samples, val: Samples, seed: int = 0, progress: bool = False
    ) -> TorqueModel:
        """Fit on ``train`` (``val`` for early stopping where the model has it)."""

    @abstractmethod
    def predict(self, samples: Samples) -> np.ndarray: ...

    def config(self) -> dict[str, Any]:
        """Keyword arguments that rebuild this model (before fitting)."""
        return {}

    @abstractmethod
    def parameters(self) -> dict[str, Any]:
        """Fitted parameters as plain numbers (what the model file keeps)."""

    @abstractmethod
    def load_parameters(self, params: dict[str, Any], source: Path) -> None:
        """Inverse of :meth:`parameters` (``source`` names the file in errors)."""

    def _check(self, samples: Samples) -> None:
        if samples.dof != self.robot.dof:
            raise ParameterError(
                "samples", samples.dof, f"{self.robot.dof} joints ({self.robot.name})"
            )


def option(name: str, value: Any, kind: type, low: float, high: float) -> Any:
    """A model option (from a model file too): a ``kind`` number (int or float; never a bool)
    in ``[low, high]``, else a ParameterError."""
    kinds = (int, float) if kind is float else (int,)
    if isinstance(value, bool) or not isinstance(value, kinds) or not low <= value <= high:
        raise ParameterError(
            name, value, f"{'an integer' if kind is int else 'a number'} in [{low:g}, {high:g}]"
        )
    return kind(value)


def parameter_array(params: dict, name: str, source: Path, shape: tuple[int, ...]) -> np.ndarray:
    """``params[name]`` as a finite float array of ``shape`` (else a ParameterError)."""
    try:
        value = np.asarray(params[name], float)
    except (KeyError, TypeError, ValueError):
        raise ParameterError(f"{source}: parameters.{name}", "missing", "numbers") from None
    if value.shape != shape or not np.all(np.isfinite(value)):
        raise ParameterError(f"{source}: parameters.{name}", value.shape, f"finite, {shape}")
    return value


class MeanModel(TorqueModel):
    """The training set's mean torque, whatever the state."""

    kind = "mean"

    def fit(
        self, train: Samples, val: Samples, seed: int = 0, progress: bool = False
    ) -> Any:  # the fitted model (self's kind)
        self._check(train)
        self.mean = train.torques().mean(axis=0)
        return self

    def predict(self, samples: Samples) -> np.ndarray:
        return np.broadcast_to(self.mean, (len(samples), self.robot.dof)).copy()

    def parameters(self) -> dict[str, Any]:
        return {"mean": self.mean.tolist()}

    def load_parameters(self, params: dict[str, Any], source: Path) -> None:
        self.mean = parameter_array(params, "mean", source, (self.robot.dof,))


def _linear_inputs(s: Samples) -> np.ndarray:
    return np.column_stack([s.q, s.qd, s.qdd, np.ones(len(s))])


class LinearModel(TorqueModel):
    """Least-squares affine map from (q, qdot, qddot) to torques."""

    kind = "linear"

    def fit(
        self, train: Samples, val: Samples, seed: int = 0, progress: bool = False
    ) -> Any:  # the fitted model (self's kind)
        self._check(train)
        self.weights = np.linalg.lstsq(_linear_inputs(train), train.torques(), rcond=None)[0]
        return self

    def predict(self, samples: Samples) -> np.ndarray:
        self._check(samples)
        return _linear_inputs(samples) @ self.weights

    def parameters(self) -> dict[str, Any]:
        return {"weights": self.weights.tolist()}

    def load_parameters(self, params: dict[str, Any], source: Path) -> None:
        self.weights = parameter_array(
            params, "weights", source, (3 * self.robot.dof + 1, self.robot.dof)
        )


class PhysicsModel(TorqueModel):
    """Rigid bodies plus per-joint friction ``b qdot + c tanh(qdot / coulomb_width)``.

    ``tau = [Y(q, qdot, qddot), diag(qdot), diag(tanh(qdot / w))] theta``, with theta by
    weighted least squares (each joint's rows scaled by 1/std of its training torque), solved
    from an incrementally built QR factor so any number of samples fits in memory; at most
    ``max_samples`` evenly strided training samples are used. Unidentifiable parameter
    combinations get the minimum-norm solution (only identifiable ones affect predictions).
    """

    kind = "physics"

    def __init__(
        self, robot: RobotDescription, coulomb_width: float = 0.01, max_samples: int = 100_000
    ) -> None:
        super().__init__(robot)
        self.coulomb_width = option("coulomb_width", coulomb_width, float, 1e-9, 1e3)
        self.max_samples = option("max_samples", max_samples, int, 1, MAX_SAMPLES)

    def config(self) -> dict[str, Any]:
        return {"coulomb_width": self.coulomb_width, "max_samples": self.max_samples}

    @property
    def size(self) -> int:
        return 12 * self.robot.dof

    def design(self, s: Samples) -> Iterator[np.ndarray]:
        """Blocks of the (samples, dof, parameters) design matrix, ``CHUNK`` samples each."""
        self._check(s)
        for start in range(0, len(s), CHUNK):
            q, qd, qdd = (x[start : start + CHUNK] for x in (s.q, s.qd, s.qdd))
            eye = np.eye(self.robot.dof)
            yield np.concatenate(
                [
                    rigid_body_regressor(self.robot, q, qd, qdd),
                    qd[:, :, None] * eye,
                    np.tanh(qd / self.coulomb_width)[:, :, None] * eye,
                ],
                axis=2,
            )

    def fit(
        self, train: Samples, val: Samples, seed: int = 0, progress: bool = False
    ) -> Any:  # the fitted model (self's kind)
        self._check(train)
        sub = strided(train, self.max_samples)
        tau = sub.torques()
        scale = 1.0 / np.maximum(tau.std(axis=0), 1e-9)
        R = np.zeros((0, self.size + 1))
        for k, Y in enumerate(self.design(sub)):
            rows = slice(k * CHUNK, k * CHUNK + Y.shape[0])
            block = np.concatenate([Y, tau[rows, :, None]], axis=2) * scale[None, :, None]
            R = np.linalg.qr(np.vstack([R, block.reshape(-1, self.size + 1)]), mode="r")
        A, b = R[: self.size, : self.size], R[: self.size, -1]
        norms = np.maximum(np.linalg.norm(A, axis=0), 1e-12)
        theta = np.linalg.lstsq(A / norms, b, rcond=1e-10)[0] / norms
        self.theta = theta
        return self

    def predict(self, samples: Samples) -> np.ndarray:
        return np.concatenate([Y @ self.theta for Y in self.design(samples)])

    def parameters(self) -> dict[str, Any]:
        return {"theta": self.theta.tolist()}

    def load_parameters(self, params: dict[str, Any], source: Path) -> None:
        self.theta = parameter_array(params, "theta", source, (self.size,))
