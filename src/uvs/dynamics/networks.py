"""PyTorch inverse-dynamics networks: the seed's MLP, with acceleration input, and the hybrid.

- ``mlp``: the seed's network, (q, qdot) 14 -> 100 tanh -> 7 (linear output), MSE, Adam;
- ``mlp_acc``: the same with qddot as input too (21 inputs);
- ``hybrid``: the physics baseline plus an ``mlp_acc`` trained on its residual.

Training uses at most ``max_samples`` evenly strided training samples (400 Hz neighbours are
nearly duplicates; striding keeps every part of the trajectories). Inputs and targets are
standardised with training statistics; training stops early when the
validation loss has not improved for ``patience`` epochs and keeps the best weights. All
randomness (initialisation, batch order) comes from a ``torch.Generator`` seeded by ``fit``.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn
from tqdm import tqdm

from uvs.dynamics.models import PhysicsModel, TorqueModel, strided
from uvs.dynamics.samples import Samples
from uvs.errors import ParameterError, positive
from uvs.robots import RobotDescription

INPUTS = {"mlp": ("q", "qd"), "mlp_acc": ("q", "qd", "qdd"), "hybrid": ("q", "qd", "qdd")}


def _inputs(s: Samples, names: tuple[str, ...]) -> np.ndarray:
    return np.concatenate([getattr(s, n) for n in names], axis=1)


class _Net(nn.Module):
    def __init__(self, inputs: int, hidden: int, outputs: int):
        super().__init__()
        self.hidden, self.out = nn.Linear(inputs, hidden), nn.Linear(hidden, outputs)
        for name in ("x_mean", "x_std", "y_mean", "y_std"):
            self.register_buffer(name, torch.zeros(inputs if name[0] == "x" else outputs))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.out(torch.tanh(self.hidden(x)))

    def init(self, g: torch.Generator) -> None:
        for layer in (self.hidden, self.out):
            bound = 1.0 / np.sqrt(layer.in_features)
            nn.init.uniform_(layer.weight, -bound, bound, generator=g)
            nn.init.uniform_(layer.bias, -bound, bound, generator=g)


class MLPModel(TorqueModel):
    """One tanh hidden layer on (q, qdot[, qddot]); ``kind`` picks the inputs."""

    kind = "mlp"

    def __init__(
        self,
        robot: RobotDescription,
        hidden: int = 100,
        lr: float = 3e-3,
        batch: int = 1024,
        max_epochs: int = 150,
        patience: int = 10,
        max_samples: int = 300_000,
    ):
        super().__init__(robot)
        sizes = (("hidden", hidden), ("batch", batch), ("max_epochs", max_epochs))
        for name, value in (*sizes, ("patience", patience), ("max_samples", max_samples)):
            if not isinstance(value, int) or value < 1:
                raise ParameterError(name, value, "an integer >= 1")
        self.hidden, self.batch, self.max_epochs = hidden, batch, max_epochs
        self.patience, self.max_samples = patience, max_samples
        self.lr = positive("lr", lr)
        self.inputs = INPUTS[self.kind]
        self.net = _Net(len(self.inputs) * robot.dof, hidden, robot.dof)
        self.history: list[float] = []

    def config(self) -> dict[str, Any]:
        keys = ("hidden", "lr", "batch", "max_epochs", "patience", "max_samples")
        return {k: getattr(self, k) for k in keys}

    def fit(self, train: Samples, val: Samples, seed: int = 0, progress: bool = False):
        self._check(train)
        train = strided(train, self.max_samples)
        g = torch.Generator().manual_seed(int(seed))
        self.net.init(g)
        x, y = _inputs(train, self.inputs), train.torques()
        net = self.net
        for name, values in (("x", x), ("y", y)):
            getattr(net, f"{name}_mean").copy_(torch.as_tensor(values.mean(0)))
            getattr(net, f"{name}_std").copy_(torch.as_tensor(np.maximum(values.std(0), 1e-6)))
        xt, yt = self._scaled(x, y)
        xv, yv = self._scaled(_inputs(val, self.inputs), val.torques())
        opt = torch.optim.Adam(net.parameters(), lr=self.lr)
        best, best_state, waited = np.inf, None, 0
        epochs = tqdm(range(self.max_epochs), desc=self.kind, disable=not progress, unit="epoch")
        for _ in epochs:
            net.train()
            for idx in torch.randperm(len(xt), generator=g).split(self.batch):
                opt.zero_grad()
                loss = nn.functional.mse_loss(net(xt[idx]), yt[idx])
                loss.backward()
                opt.step()
            net.eval()
            with torch.no_grad():
                v = float(nn.functional.mse_loss(net(xv), yv))
            self.history.append(v)
            epochs.set_postfix(val=f"{v:.4f}")
            if v < best - 1e-5:
                best, waited = v, 0
                best_state = {k: t.clone() for k, t in net.state_dict().items()}
            else:
                waited += 1
                if waited >= self.patience:
                    break
        net.load_state_dict(best_state)
        return self

    def _scaled(self, x: np.ndarray, y: np.ndarray) -> tuple[torch.Tensor, torch.Tensor]:
        n = self.net
        xt = (torch.as_tensor(x, dtype=torch.float32) - n.x_mean) / n.x_std
        return xt, (torch.as_tensor(y, dtype=torch.float32) - n.y_mean) / n.y_std

    def _network(self, s: Samples) -> np.ndarray:
        self._check(s)
        n = self.net
        x = (torch.as_tensor(_inputs(s, self.inputs), dtype=torch.float32) - n.x_mean) / n.x_std
        with torch.no_grad():
            return (n(x) * n.y_std + n.y_mean).numpy().astype(float)

    def predict(self, samples: Samples) -> np.ndarray:
        return self._network(samples)

    def parameters(self) -> dict[str, Any]:
        return {}

    def load_parameters(self, params: dict[str, Any], source: Path) -> None:
        return None

    def save_weights(self, path: Path) -> None:
        torch.save(self.net.state_dict(), path)

    def load_weights(self, path: Path) -> None:
        try:
            state = torch.load(path, weights_only=True)
            self.net.load_state_dict(state)
        except FileNotFoundError:
            raise ParameterError("weights", str(path), "an existing .pt file") from None
        except Exception as exc:  # torch raises UnpicklingError, RuntimeError, KeyError ...
            raise ParameterError(
                f"{path}", "refused", f"a weights-only state_dict of this network ({exc})"
            ) from None


class AccelerationMLPModel(MLPModel):
    """The seed's network with qddot as input too."""

    kind = "mlp_acc"


class HybridModel(MLPModel):
    """The physics baseline plus a network (q, qdot, qddot) trained on what physics misses."""

    kind = "hybrid"

    def __init__(
        self, robot: RobotDescription, physics: dict[str, Any] | None = None, **network: Any
    ):
        self.physics = PhysicsModel(robot, **(physics or {}))
        super().__init__(robot, **network)

    def config(self) -> dict[str, Any]:
        return super().config() | {"physics": self.physics.config()}

    def fit(self, train: Samples, val: Samples, seed: int = 0, progress: bool = False):
        train = strided(train, self.max_samples)
        self.physics.fit(train, val, seed)

        def residual(s: Samples) -> Samples:
            return replace(s, tau=s.torques() - self.physics.predict(s))

        return super().fit(residual(train), residual(val), seed, progress)

    def predict(self, samples: Samples) -> np.ndarray:
        return self.physics.predict(samples) + self._network(samples)

    def parameters(self) -> dict[str, Any]:
        return self.physics.parameters()

    def load_parameters(self, params: dict[str, Any], source: Path) -> None:
        self.physics.load_parameters(params, source)


NETWORKS: dict[str, type[TorqueModel]] = {
    m.kind: m for m in (MLPModel, AccelerationMLPModel, HybridModel)
}
