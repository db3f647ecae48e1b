"""Unicycle dynamics of a differential-drive base, rolled out for every sample and step at once.

Each step integrates the arc exactly: with heading change d = omega*dt, the chord of the arc has length
v*dt*sinc(d/2) and points along the mid-step heading, which reduces to the straight segment v*dt when
omega = 0 and needs no special case. Headings come from a cumulative sum of omega*dt and positions from a
cumulative sum of the chords, so there is no Python loop over samples or steps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch


@dataclass(frozen=True)
class Trajectories:
    """States after each step, shape (K, T) each.

    ``step_length`` is the arc length of each step; ``dx``/``dy`` its displacement, so ``dx / dt`` is the
    robot's mean world-frame velocity over the step.
    """

    x: torch.Tensor
    y: torch.Tensor
    yaw: torch.Tensor
    step_length: torch.Tensor
    dx: torch.Tensor
    dy: torch.Tensor

    def states(self, start: tuple[float, float, float], index: np.ndarray | None = None) -> np.ndarray:
        """(K, T+1, 3) states after ``start`` (x0, y0, yaw0), only the samples in ``index`` if given.

        A numpy array: it is for display and recording, and a few samples are cheaper to gather there.
        """
        x, y, yaw = self.x.numpy(), self.y.numpy(), self.yaw.numpy()
        if index is not None:
            x, y, yaw = x[index], y[index], yaw[index]
        out = np.empty((x.shape[0], x.shape[1] + 1, 3), dtype=x.dtype)
        out[:, 0] = start
        out[:, 1:, 0], out[:, 1:, 1], out[:, 1:, 2] = x, y, yaw
        return out


def rollout(
    x0: float, y0: float, yaw0: float, v: torch.Tensor, omega: torch.Tensor, dt: float
) -> Trajectories:
    """Integrate controls ``v``, ``omega`` of shape (K, T) from the state (x0, y0, yaw0)."""
    turn = omega * dt
    yaw = torch.cumsum(turn, dim=1).add_(yaw0)
    mid_heading = torch.sub(yaw, turn, alpha=0.5)
    step_length = v * dt
    chord = torch.sinc(turn * (0.5 / math.pi)).mul_(step_length)
    dx = torch.cos(mid_heading).mul_(chord)
    dy = mid_heading.sin_().mul_(chord)
    x = torch.cumsum(dx, dim=1).add_(x0)
    y = torch.cumsum(dy, dim=1).add_(y0)
    return Trajectories(x=x, y=y, yaw=yaw, step_length=step_length.abs_(), dx=dx, dy=dy)

