"""Control effort: turning costs energy and reads as hesitation."""

from __future__ import annotations

from dataclasses import dataclass

import torch

from controller.constants import filled
from controller.critics.base import Critic, CriticData


@dataclass(frozen=True)
class EffortCritic(Critic):
    """weight * sum_k omega_k^2."""

    name = "effort"
    weight: float = 1.0

    def score(self, data: CriticData) -> torch.Tensor:
        omega = data.omega
        return omega.square() @ filled(omega.shape[1], self.weight)
