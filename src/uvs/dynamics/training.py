"""Training the networks of :mod:`uvs.dynamics.networks` with PyTorch (the ``dynamics`` extra).

Only training needs torch: it returns the weights as numpy arrays, which the networks use for
inference. Inputs and targets are standardised with training statistics; training stops early
when the validation loss has not improved for ``patience`` epochs and keeps the best weights.
All randomness (initialisation, batch order) comes from a ``torch.Generator`` seeded by ``seed``.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn
from tqdm import tqdm

STATISTICS = ("x_mean", "x_std", "y_mean", "y_std")


class Network(nn.Module):
    """``inputs -> hidden tanh -> outputs`` (linear output), on standardised values."""

    def __init__(self, inputs: int, hidden: int, outputs: int) -> None:
        super().__init__()
        self.hidden, self.out = nn.Linear(inputs, hidden), nn.Linear(hidden, outputs)
        for name in STATISTICS:
            self.register_buffer(name, torch.zeros(inputs if name[0] == "x" else outputs))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.out(torch.tanh(self.hidden(x)))

    def init(self, g: torch.Generator) -> None:
        """PyTorch's default uniform initialisation, drawn from ``g``."""
        for layer in (self.hidden, self.out):
            bound = 1.0 / np.sqrt(layer.in_features)
            nn.init.uniform_(layer.weight, -bound, bound, generator=g)
            nn.init.uniform_(layer.bias, -bound, bound, generator=g)

    def arrays(self) -> dict[str, np.ndarray]:
        """The weights and statistics by ``state_dict`` name, as float64 arrays."""
        return {k: v.detach().double().numpy() for k, v in self.state_dict().items()}


def train_mlp(
    x: np.ndarray,
    y: np.ndarray,
    x_val: np.ndarray,
    y_val: np.ndarray,
    *,
    hidden: int,
    lr: float,
    batch: int,
    max_epochs: int,
    patience: int,
    seed: int,
    progress: bool = False,
    label: str = "mlp",
) -> tuple[dict[str, np.ndarray], list[float]]:
    """Fit a :class:`Network` by MSE with Adam: its :meth:`Network.arrays` and the validation
    loss of every epoch."""
    g = torch.Generator().manual_seed(int(seed))
    net = Network(x.shape[1], hidden, y.shape[1])
    net.init(g)
    for name, values in (("x", x), ("y", y)):
        getattr(net, f"{name}_mean").copy_(torch.as_tensor(values.mean(0)))
        getattr(net, f"{name}_std").copy_(torch.as_tensor(np.maximum(values.std(0), 1e-6)))

    def scaled(a: np.ndarray, b: np.ndarray) -> tuple[torch.Tensor, torch.Tensor]:
        at = (torch.as_tensor(a, dtype=torch.float32) - net.x_mean) / net.x_std
        return at, (torch.as_tensor(b, dtype=torch.float32) - net.y_mean) / net.y_std

    xt, yt = scaled(x, y)
    xv, yv = scaled(x_val, y_val)
    opt = torch.optim.Adam(net.parameters(), lr=lr)
    best, best_state, waited, history = np.inf, None, 0, []
    epochs = tqdm(range(max_epochs), desc=label, disable=not progress, unit="epoch")
    for _ in epochs:
        net.train()
        for idx in torch.randperm(len(xt), generator=g).split(batch):
            opt.zero_grad()
            loss = nn.functional.mse_loss(net(xt[idx]), yt[idx])
            loss.backward()
            opt.step()
        net.eval()
        with torch.no_grad():
            v = float(nn.functional.mse_loss(net(xv), yv))
        history.append(v)
        epochs.set_postfix(val=f"{v:.4f}")
        if v < best - 1e-5:
            best, waited = v, 0
            best_state = {k: t.clone() for k, t in net.state_dict().items()}
        else:
            waited += 1
            if waited >= patience:
                break
    net.load_state_dict(best_state)
    return net.arrays(), history
