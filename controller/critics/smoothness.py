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
        previous = torch.from_numpy(np.array([data.prev_v, data.prev_omega], dtype=np.float32))
        previous = previous.expand(u.shape[0], 1, 2)
        changes = torch.diff(u, dim=1, prepend=previous).square_()
        weights = _change_weights(u.shape[1], self.v_weight * self.weight, self.omega_weight * self.weight)
        return changes.view(u.shape[0], -1) @ weights


@lru_cache(maxsize=16)
def _change_weights(horizon: int, v_weight: float, omega_weight: float) -> torch.Tensor:
    """(2T,) weights of the (v, omega) changes of every step, flattened: the weighted sum is one product."""
    return torch.tensor([v_weight, omega_weight]).repeat(horizon)
