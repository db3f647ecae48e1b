"""Social Momentum (Mavrogiannis et al. 2022): reward angular momentum that keeps the emerging passing side."""

from __future__ import annotations

from dataclasses import dataclass

import torch

from controller.constants import constant
from controller.critics.base import Critic, CriticData


def pair_momentum(dx, dy, dvx, dvy):
    """z-component of L = r_ac x v_a + r_bc x v_b about the pair's midpoint.

    With r_ac = -r_bc = (p_a - p_b)/2 this is 0.5 * (dp x dv) for dp = p_a - p_b and dv = v_a - v_b.
    L > 0 means both agents pass each other on their own right (counter-clockwise rotation of the pair).
    """
    return 0.5 * pair_cross(dx, dy, dvx, dvy)


def pair_cross(dx, dy, dvx, dvy):
    """dp x dv = 2 L: the momentum without its constant factor, for floats, numpy arrays and tensors alike."""
    return dx * dvy - dy * dvx


@dataclass(frozen=True)
class SocialMomentumCritic(Critic):
    """J_L = sum_h w_h * sum_k [-reward * |L_hk| where sign(L_hk) agrees with side_h, else flip_penalty].

    L_hk uses the rollout's own robot velocity (its mean velocity over step k) and human h's predicted position
    and velocity. ``side_h`` is the emerging side (0 = undecided, then both signs are rewarded) and
    ``w_h`` weights humans by 1/distance, zero outside the field of view; both come in ``CriticData``.
    Default reward 11 (paper, Table "Selected parameters").
    """

    name = "social_momentum"
    legibility = True
    weight: float = 1.0
    reward: float = 11.0
    flip_penalty: float = 20.0

    def score(self, data: CriticData) -> torch.Tensor:
        if data.n_humans == 0 or data.side is None or data.side_weight is None:
            return data.zeros()
        traj, dt = data.traj, data.dt
        # Relative motion over one step (displacements, not velocities): crossed with the gap it is 2 L dt.
        step_x = torch.sub(traj.dx.unsqueeze(1), data.human_vx[:, None], alpha=dt)
        step_y = torch.sub(traj.dy.unsqueeze(1), data.human_vy[:, None], alpha=dt)
        twice_momentum_dt = pair_cross(*data.human_gap, step_x, step_y)
        agree = (twice_momentum_dt * data.side[:, None]) >= constant(0.0)
        reward = twice_momentum_dt.abs_().mul_(constant(-0.5 * self.reward / dt))
        per_human = torch.where(agree, reward, constant(self.flip_penalty)).sum(dim=2)
        return per_human @ data.side_weight.mul(constant(self.weight))
