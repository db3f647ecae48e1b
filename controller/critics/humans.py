"""Proximity to each predicted human: a soft comfort zone and a hard penalty on contact."""

from __future__ import annotations

from dataclasses import dataclass

import torch

from controller.constants import constant, filled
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
        touching = torch.lt(distance, contact, out=torch.empty_like(distance))  # 0 or 1 as floats
        k, steps = distance.shape[0], distance.shape[1] * distance.shape[2]  # every human and step of a sample
        soft = (constant(self.comfort_radius) - distance).relu_().square_().view(k, steps) @ filled(steps, self.weight)
        return torch.addmv(soft, touching.view(k, steps), filled(steps, self.collision_cost))
