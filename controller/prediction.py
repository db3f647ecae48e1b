"""Human motion prediction: velocity from tracked positions, then constant-velocity propagation.

The paper estimates each person's velocity from tracked positions over a 0.05 s interval and propagates
it at constant velocity over the MPC horizon. A least-squares slope over every sample in the window
(rather than a two-point difference) keeps mocap jitter from dominating, and a window that has lost its
samples to dropped frames reaches back to the last sample older than the interval.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence

import numpy as np

from controller.types import HumanState


class VelocityEstimator:
    """World-frame velocity of one tracked point from its timestamped positions.

    Args:
        interval: the shortest time span a velocity is estimated over (paper: 0.05 s).
        max_gap: if the newest two samples are further apart than this, the track is treated as
            restarted and the velocity is zero until the window fills again.
    """

    def __init__(self, interval: float = 0.05, max_gap: float = 0.5) -> None:
        if not interval > 0.0:
            raise ValueError(f"interval must be > 0 s, got {interval!r}")
        if not max_gap > interval:
            raise ValueError(f"max_gap must be > interval ({interval} s), got {max_gap!r}")
        self.interval = interval
        self.max_gap = max_gap
        self._samples: deque[tuple[float, float, float]] = deque()

    def update(self, t: float, x: float, y: float) -> tuple[float, float]:
        """Add a sample and return the current (vx, vy). Samples not newer than the last are ignored."""
        if self._samples and t <= self._samples[-1][0]:
            return self.velocity()
        if self._samples and t - self._samples[-1][0] > self.max_gap:
            self._samples.clear()
        self._samples.append((t, x, y))
        # Keep exactly one sample at or before t - interval as the window's anchor.
        while len(self._samples) > 2 and self._samples[1][0] <= t - self.interval:
            self._samples.popleft()
        return self.velocity()

    def velocity(self) -> tuple[float, float]:
        samples = self._samples
        if len(samples) < 2 or samples[-1][0] - samples[0][0] < self.interval * 0.999:
            return (0.0, 0.0)
        n = len(samples)
        mean_t = sum(s[0] for s in samples) / n
        mean_x = sum(s[1] for s in samples) / n
        mean_y = sum(s[2] for s in samples) / n
        var_t = sum((s[0] - mean_t) ** 2 for s in samples)
        vx = sum((s[0] - mean_t) * (s[1] - mean_x) for s in samples) / var_t
        vy = sum((s[0] - mean_t) * (s[2] - mean_y) for s in samples) / var_t
        return (vx, vy)

    def reset(self) -> None:
        self._samples.clear()


def predict_constant_velocity(humans: Sequence[HumanState], horizon: int, dt: float) -> np.ndarray:
    """Positions of every human at steps 1..horizon, shape (2, H, T): x rows, then y rows.

    A handful of humans over ten steps is a few dozen numbers, so this is plain arithmetic into one float32
    array; each (H, T) row block is contiguous, and the solver takes it with ``torch.from_numpy``.
    """
    times = [k * dt for k in range(1, horizon + 1)]
    xs = [[h.x + h.vx * t for t in times] for h in humans]
    ys = [[h.y + h.vy * t for t in times] for h in humans]
    return np.array((xs, ys), dtype=np.float32).reshape(2, len(humans), horizon)
