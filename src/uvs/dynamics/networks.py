"""Inverse-dynamics networks: the seed's MLP, with acceleration input, and the hybrid.

- ``mlp``: the seed's network, (q, qdot) 14 -> 100 tanh -> 7 (linear output), MSE, Adam;
- ``mlp_acc``: the same with qddot as input too (21 inputs);
- ``hybrid``: the physics baseline plus an ``mlp_acc`` trained on its residual.

Training uses PyTorch (:mod:`uvs.dynamics.training`, the ``dynamics`` extra) on at most
``max_samples`` evenly strided training samples (400 Hz neighbours are nearly duplicates;
striding keeps every part of the trajectories). Prediction does not need torch: the weights
are plain arrays and the forward pass (standardise, tanh layer, linear layer, unscale) is numpy.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

from uvs.dynamics.samples import Samples
from uvs.dynamics.torque_models import (
    MAX_SAMPLES,
    PhysicsModel,
    TorqueModel,
    option,
    parameter_array,
    strided,
)
from uvs.robots import RobotDescription

INPUTS = {"mlp": ("q", "qd"), "mlp_acc": ("q", "qd", "qdd"), "hybrid": ("q", "qd", "qdd")}
INSTALL = "pip install 'uvs-servo[dynamics]'"
MAX_HIDDEN = 10_000  # units of the hidden layer (a model file cannot ask for more)
MAX_EPOCHS = 100_000


class TorchMissing(ImportError):
    """Training a network needs PyTorch, which is not installed."""

    def __init__(self, kind: str) -> None:
        super().__init__(
            f"training {kind} needs PyTorch, which is not installed: {INSTALL} "
            "(in a checkout, ./dev.sh uvs dynamics ... installs it)"
        )


def training(kind: str) -> ModuleType:
    """:mod:`uvs.dynamics.training`; :class:`TorchMissing` when torch is not installed."""
    try:
        from uvs.dynamics import training as module
    except ModuleNotFoundError as exc:
        if exc.name != "torch":
            raise
        raise TorchMissing(kind) from None
    return module


def _inputs(s: Samples, names: tuple[str, ...]) -> np.ndarray:
    return np.concatenate([getattr(s, n) for n in names], axis=1)


def forward(w: dict[str, np.ndarray], x: np.ndarray) -> np.ndarray:
    """The network on raw inputs ``x`` (N, inputs): standardise, tanh layer, linear, unscale."""
    h = np.tanh(((x - w["x_mean"]) / w["x_std"]) @ w["hidden.weight"].T + w["hidden.bias"])
    return (h @ w["out.weight"].T + w["out.bias"]) * w["y_std"] + w["y_mean"]


class MLPModel(TorqueModel):
    """One tanh hidden layer on (q, qdot[, qddot]); ``kind`` picks the inputs."""

    kind = "mlp"
    needs_torch = True

    def __init__(
        self,
        robot: RobotDescription,
        hidden: int = 100,
        lr: float = 3e-3,
        batch: int = 1024,
        max_epochs: int = 150,
        patience: int = 10,
        max_samples: int = 300_000,
    ) -> None:
        super().__init__(robot)
        self.hidden = option("hidden", hidden, int, 1, MAX_HIDDEN)
        self.batch = option("batch", batch, int, 1, MAX_SAMPLES)
        self.max_epochs = option("max_epochs", max_epochs, int, 1, MAX_EPOCHS)
        self.patience = option("patience", patience, int, 1, MAX_EPOCHS)
        self.max_samples = option("max_samples", max_samples, int, 1, MAX_SAMPLES)
        self.lr = option("lr", lr, float, 1e-12, 10.0)
        self.inputs = INPUTS[self.kind]
        self.history: list[float] = []

    def config(self) -> dict[str, Any]:
        keys = ("hidden", "lr", "batch", "max_epochs", "patience", "max_samples")
        return {k: getattr(self, k) for k in keys}

    def fit(
        self, train: Samples, val: Samples, seed: int = 0, progress: bool = False
    ) -> Any:  # the fitted model (self's kind)
        self._check(train)
        trainer = training(self.kind)
        train = strided(train, self.max_samples)
        self.weights, self.history = trainer.train_mlp(
            _inputs(train, self.inputs),
            train.torques(),
            _inputs(val, self.inputs),
            val.torques(),
            hidden=self.hidden,
            lr=self.lr,
            batch=self.batch,
            max_epochs=self.max_epochs,
            patience=self.patience,
            seed=seed,
            progress=progress,
            label=self.kind,
        )
        return self

    def _network(self, s: Samples) -> np.ndarray:
        self._check(s)
        return forward(self.weights, _inputs(s, self.inputs))

    def predict(self, samples: Samples) -> np.ndarray:
        return self._network(samples)

    def _shapes(self) -> dict[str, tuple[int, ...]]:
        n, h, dof = len(self.inputs) * self.robot.dof, self.hidden, self.robot.dof
        return {
            "hidden.weight": (h, n),
            "hidden.bias": (h,),
            "out.weight": (dof, h),
            "out.bias": (dof,),
            "x_mean": (n,),
            "x_std": (n,),
            "y_mean": (dof,),
            "y_std": (dof,),
        }

    def parameters(self) -> dict[str, Any]:
        return {k: self.weights[k].tolist() for k in self._shapes()}

    def load_parameters(self, params: dict[str, Any], source: Path) -> None:
        self.weights = {
            k: parameter_array(params, k, source, shape) for k, shape in self._shapes().items()
        }


class AccelerationMLPModel(MLPModel):
    """The seed's network with qddot as input too."""

    kind = "mlp_acc"


class HybridModel(MLPModel):
    """The physics baseline plus a network (q, qdot, qddot) trained on what physics misses."""

    kind = "hybrid"

    def __init__(
        self, robot: RobotDescription, physics: dict[str, Any] | None = None, **network: Any
    ) -> None:
        self.physics = PhysicsModel(robot, **(physics or {}))
        super().__init__(robot, **network)

    def config(self) -> dict[str, Any]:
        return super().config() | {"physics": self.physics.config()}

    def fit(
        self, train: Samples, val: Samples, seed: int = 0, progress: bool = False
    ) -> Any:  # the fitted model (self's kind)
        training(self.kind)  # before the physics fit: say at once that torch is missing
        train = strided(train, self.max_samples)
        self.physics.fit(train, val, seed)

        def residual(s: Samples) -> Samples:
            return replace(s, tau=s.torques() - self.physics.predict(s))

        return super().fit(residual(train), residual(val), seed, progress)

    def predict(self, samples: Samples) -> np.ndarray:
        return self.physics.predict(samples) + self._network(samples)

    def parameters(self) -> dict[str, Any]:
        return super().parameters() | self.physics.parameters()

    def load_parameters(self, params: dict[str, Any], source: Path) -> None:
        super().load_parameters(params, source)
        self.physics.load_parameters(params, source)
