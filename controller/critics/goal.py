"""Goal progress: distance from each rollout step to the traversal's destination."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import torch

from controller.constants import constant
from controller.critics.base import Critic, CriticData


@dataclass(frozen=True)
class GoalCritic(Critic):
    """weight * sum_k ||p_k - d|| + terminal_weight * ||p_T - d||  (metres, summed over steps)."""

    name = "goal"
    weight: float = 30.0
    terminal_weight: float = 30.0

    def score(self, data: CriticData) -> torch.Tensor:
        gx, gy = data.goal  # a few goals per trial, so their 0-dim tensors are made once
        distance = torch.hypot(data.traj.x - constant(gx), data.traj.y - constant(gy))
        return distance @ _step_weights(distance.shape[1], self.weight, self.terminal_weight)


@lru_cache(maxsize=16)
def _step_weights(horizon: int, weight: float, terminal_weight: float) -> torch.Tensor:
    """(T,) weights that sum the distances and add the terminal one, as a single product."""
    weights = torch.full((horizon,), weight)
    weights[-1] += terminal_weight
    return weights
