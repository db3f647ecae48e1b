"""Smoothness: penalise changes of the controls between steps, starting from the last command sent."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import torch

from controller.critics.base import Critic, CriticData


@dataclass(frozen=True)
class SmoothnessCritic(Critic):
    """weight * sum_k (v_weight * dv_k^2 + omega_weight * domega_k^2), dv_0 taken from the previous command."""

    name = "smoothness"
    weight: float = 1.0
    v_weight: float = 20.0
    omega_weight: float = 1.0

    def score(self, data: CriticData) -> torch.Tensor:
        u = data.controls
        samples, horizon = u.shape[0], u.shape[1]
        # Every change u_k - u_{k-1} at once, as flattened controls times a difference matrix; the first
        # step's change is from the previous command, which enters as an offset.
        offset = np.zeros(2 * horizon, dtype=np.float32)
        offset[:2] = -data.prev_v, -data.prev_omega
        changes = torch.addmm(torch.from_numpy(offset), u.reshape(samples, -1), _differences(horizon)).square_()
        return changes @ _change_weights(horizon, self.v_weight * self.weight, self.omega_weight * self.weight)


@lru_cache(maxsize=16)
def _differences(horizon: int) -> torch.Tensor:
    """(2T, 2T) matrix D with (u D)_j = u_j - u_{j-2} on (v, omega)-interleaved controls, and u_j for j < 2."""
    size = 2 * horizon
    with torch.inference_mode(False):
        return torch.eye(size) - torch.diag(torch.ones(size - 2), 2)


@lru_cache(maxsize=16)
def _change_weights(horizon: int, v_weight: float, omega_weight: float) -> torch.Tensor:
    """(2T,) weights of the (v, omega) changes of every step, flattened: the weighted sum is one product."""
    return torch.tensor([v_weight, omega_weight]).repeat(horizon)
