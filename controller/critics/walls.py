"""Wall clearance from the hallway's analytic geometry (no polygon library in the hot path)."""

from __future__ import annotations

from dataclasses import dataclass

import torch

from controller.constants import constant, filled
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
        # How far each step reaches into the soft zone, margin - clearance: beyond the margin it touches.
        soft_x = constant(hall.half_width - hall.robot_radius - self.margin)
        soft_y = constant(hall.half_length - hall.robot_radius - self.margin)
        excess = torch.maximum(data.traj.x.abs().sub_(soft_x), data.traj.y.abs().sub_(soft_y))
        touching = torch.gt(excess, constant(self.margin), out=torch.empty_like(excess))  # 0 or 1 as floats
        steps = excess.shape[1]
        soft = excess.relu_().square_() @ filled(steps, self.weight)
        return torch.addmv(soft, touching, filled(steps, self.collision_cost))
