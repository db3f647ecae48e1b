"""Unicycle dynamics of a differential-drive base, rolled out for every sample and step at once.

Each step integrates the arc exactly: with heading change d = omega*dt, the chord of the arc has length
v*dt*sin(d/2)/(d/2) and points along the mid-step heading, which reduces to the straight segment v*dt when
omega = 0 and needs no special case. Headings come from a cumulative sum of omega*dt and positions from a
cumulative sum of the chords, so there is no Python loop over samples or steps.

Each chord is the complex number ``polar(length, heading)``: one operation where cos and sin would be
two, and one that stays on the calling thread, where torch hands cos and sin of a few thousand values
to its thread pool at a cost above the saving. The same function rolls out torch tensors (the K samples
of a solve) and numpy arrays (the one plan kept for display, where tiny numpy operations cost less).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch

Array = torch.Tensor | np.ndarray


@dataclass(frozen=True)
class Trajectories:
    """States after each step, shape (K, T) each, torch tensors or numpy arrays as rolled out.

    ``step_length`` is the arc length of each step; ``dx``/``dy`` its displacement, so ``dx / dt`` is the
    robot's mean world-frame velocity over the step.
    """

    x: Array
    y: Array
    yaw: Array
    step_length: Array
    dx: Array
    dy: Array

    def states(self, start: tuple[float, float, float], index: np.ndarray | None = None) -> np.ndarray:
        """(K, T+1, 3) states after ``start`` (x0, y0, yaw0), only the samples in ``index`` if given.

        A numpy array: it is for display and recording, and a few samples are cheaper to gather there.
        """
        x, y, yaw = _numpy(self.x), _numpy(self.y), _numpy(self.yaw)
        if index is not None:
            x, y, yaw = x[index], y[index], yaw[index]
        out = np.empty((x.shape[0], x.shape[1] + 1, 3), dtype=x.dtype)
        out[:, 0] = start
        out[:, 1:, 0], out[:, 1:, 1], out[:, 1:, 2] = x, y, yaw
        return out


def rollout(x0: float, y0: float, yaw0: float, v: Array, omega: Array, dt: float) -> Trajectories:
    """Integrate controls ``v``, ``omega`` of shape (K, T) from the state (x0, y0, yaw0).

    ``v`` and ``omega`` are both torch tensors or both numpy arrays; the result is of the same kind.
    """
    is_tensor = isinstance(v, torch.Tensor)
    xp = torch if is_tensor else np
    turn = omega * dt
    yaw = xp.cumsum(turn, 1)
    yaw += yaw0
    half_turn = 0.5 * turn
    mid_heading = yaw - half_turn
    step_length = v * dt
    if is_tensor:  # j0(x) = sin(x)/x, 1 at 0: the same as torch's sinc(x/pi) at half its cost
        chord = torch.special.spherical_bessel_j0(half_turn)
        chord *= step_length
        step = torch.polar(chord, mid_heading)
    else:
        chord = np.sinc(half_turn / math.pi) * step_length
        step = chord * np.exp(1j * mid_heading)
    dx, dy = step.real, step.imag
    x = xp.cumsum(dx, 1)  # contiguous again, unlike the interleaved real and imaginary parts
    x += x0
    y = xp.cumsum(dy, 1)
    y += y0
    return Trajectories(x=x, y=y, yaw=yaw, step_length=abs(step_length), dx=dx, dy=dy)


def _numpy(values: Array) -> np.ndarray:
    return values.numpy() if isinstance(values, torch.Tensor) else values
