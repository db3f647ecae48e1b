"""Wall clearance from the hallway's analytic geometry (no polygon library in the hot path)."""

from __future__ import annotations

from dataclasses import dataclass

import torch

from controller.critics.base import Critic, CriticData


@dataclass(frozen=True)
class WallCritic(Critic):
    """Soft quadratic cost inside ``margin`` of a wall plus ``collision_cost`` per step that touches one.

    Clearance is the smaller gap to the side walls (|x|) and the end walls (|y|), for a disc of the robot's
    radius inside the hallway rectangle.
    """

    name = "walls"
    weight: float = 300.0
    margin: float = 0.15
    collision_cost: float = 10_000.0

    def score(self, data: CriticData) -> torch.Tensor:
        hall = data.hallway
        side = torch.rsub(data.traj.x.abs(), hall.half_width - hall.robot_radius)
        ends = torch.rsub(data.traj.y.abs(), hall.half_length - hall.robot_radius)
        clearance = torch.minimum(side, ends)
        per_step = torch.rsub(clearance, self.margin).clamp_(min=0.0).square_().mul_(self.weight)
        return per_step.add_(clearance < 0.0, alpha=self.collision_cost).sum(dim=1)
