"""Control effort: turning costs energy and reads as hesitation."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import torch

from controller.critics.base import Critic, CriticData


@dataclass(frozen=True)
class EffortCritic(Critic):
    """weight * sum_k omega_k^2."""

    name = "effort"
    weight: float = 1.0

    def score(self, data: CriticData) -> torch.Tensor:
        return data.omega.square() @ _step_weights(data.omega.shape[1], self.weight)


@lru_cache(maxsize=16)
def _step_weights(horizon: int, weight: float) -> torch.Tensor:
    """(T,) copies of ``weight``: the weighted sum over steps as one product, cheaper than sum and scale."""
    return torch.full((horizon,), weight)
