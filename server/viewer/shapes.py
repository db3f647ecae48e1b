"""Array builders for the line-segment nodes: polylines, rollout bundles and CV predictions.

viser draws line segments as an (N, 2, 3) array of start/end points; these turn the controller's
(T+1, 3) and (N, T+1, 3) state arrays into that layout without Python loops.
"""

from __future__ import annotations

import math

import numpy as np


def yaw_wxyz(yaw: float) -> tuple[float, float, float, float]:
    """Quaternion (w, x, y, z) of a rotation by ``yaw`` about +z."""
    return (math.cos(yaw / 2.0), 0.0, 0.0, math.sin(yaw / 2.0))


def polyline(xy: np.ndarray, z: float) -> np.ndarray:
    """(k-1, 2, 3) segments joining consecutive (x, y) points at height ``z``."""
    xy = np.asarray(xy)
    out = np.empty((max(len(xy) - 1, 0), 2, 3), dtype=np.float32)
    out[:, 0, :2], out[:, 1, :2] = xy[:-1, :2], xy[1:, :2]  # cast to float32 while copying
    out[:, :, 2] = z
    return out


def bundle(states: np.ndarray, z: float) -> np.ndarray:
    """(N*T, 2, 3) segments of N rollouts given as (N, T+1, >=2) states; rollout-major order."""
    states = np.asarray(states)
    n, steps = states.shape[0], max(states.shape[1] - 1, 0)
    out = np.empty((n, steps, 2, 3), dtype=np.float32)
    out[:, :, 0, :2], out[:, :, 1, :2] = states[:, :-1, :2], states[:, 1:, :2]  # cast while copying
    out[..., 2] = z
    return out.reshape(n * steps, 2, 3)


def constant_velocity(x: float, y: float, vx: float, vy: float, *, dt: float, horizon: int) -> np.ndarray:
    """(horizon+1, 2) positions of the controller's constant-velocity human model over its horizon."""
    k = np.arange(horizon + 1, dtype=np.float64) * dt
    return np.column_stack([x + vx * k, y + vy * k])


class DashedPrediction:
    """``dashed(polyline(constant_velocity(...), z))`` for one time step and horizon, with the segment times
    built once: a tick then costs one multiply-add per person instead of building the arrays again."""

    def __init__(self, *, dt: float, horizon: int, z: float) -> None:
        k = np.arange(horizon + 1, dtype=np.float64) * dt
        self.times = np.stack([k[:-1], k[1:]], axis=1)[::2, :, None]  # (m, 2, 1): every other segment
        self.z = z

    def __call__(self, x: float, y: float, vx: float, vy: float) -> np.ndarray:
        out = np.empty((len(self.times), 2, 3), dtype=np.float32)
        out[:, :, :2] = self.times * (vx, vy) + (x, y)  # x + vx * k, as constant_velocity computes it
        out[:, :, 2] = self.z
        return out


def dashed(segments: np.ndarray) -> np.ndarray:
    """Every other segment, so a prediction reads as a dashed line next to the solid plan."""
    return segments[::2]
