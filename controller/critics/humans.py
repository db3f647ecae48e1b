"""Proximity to each predicted human: a soft comfort zone and a hard penalty on contact."""

from __future__ import annotations

from dataclasses import dataclass

import torch

from controller.constants import constant
from controller.critics.base import Critic, CriticData


@dataclass(frozen=True)
class HumanCritic(Critic):
    """weight * sum relu(comfort_radius - d)^2 + collision_cost per step with d < combined radius + margin.

    d is the centre-to-centre distance between the rollout's robot and each human's constant-velocity
    prediction at the same step, for every human at once (K, H, T).
    """

    name = "humans"
    weight: float = 200.0
    comfort_radius: float = 1.0
    safety_margin: float = 0.05
    collision_cost: float = 10_000.0

    def score(self, data: CriticData) -> torch.Tensor:
        if data.n_humans == 0:
            return data.zeros()
        distance = torch.hypot(*data.human_gap)
        contact = constant(data.hallway.combined_radius + self.safety_margin)
        per_step = (constant(self.comfort_radius) - distance).relu_().square_().mul_(constant(self.weight))
        return per_step.add_(distance < contact, alpha=self.collision_cost).sum(dim=(1, 2))
