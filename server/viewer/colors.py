"""Colours of the view: one palette per trial (two in compare mode), a cost ramp and trail fading.

Colours are uint8 RGB because that is what viser sends; every function here is vectorised so a live
frame with 250 rollouts is coloured in one numpy expression.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

RGB = tuple[int, int, int]

FLOOR: RGB = (236, 236, 232)
WALL: RGB = (120, 124, 130)
_RAMP = np.array([(26, 152, 80), (254, 224, 80), (215, 48, 39)], dtype=np.float64)  # cheap -> costly


@dataclass(frozen=True)
class Palette:
    """The colours of one trial's agents and decisions."""

    robot: RGB = (31, 119, 180)
    human: RGB = (255, 127, 14)
    plan: RGB = (200, 30, 200)
    g_star: RGB = (230, 171, 2)
    intent: RGB = (110, 130, 160)
    prediction: RGB = (180, 90, 20)


PRIMARY = Palette()
SECONDARY = Palette(robot=(110, 64, 170), human=(140, 86, 75), plan=(23, 190, 207), prediction=(90, 60, 50))


def cost_colors(costs: np.ndarray) -> np.ndarray:
    """(N, 3) uint8: green for the cheapest rollout of the tick, red for the costliest (min-max scaled)."""
    costs = np.asarray(costs, dtype=np.float64)
    if costs.size == 0:
        return np.zeros((0, 3), dtype=np.uint8)
    lowest = np.minimum.reduce(costs)  # costs.min() without its Python layers
    span = np.maximum.reduce(costs) - lowest
    u = (costs - lowest) / span if span > 0 else np.zeros_like(costs)
    scaled = u * (len(_RAMP) - 1)
    low = np.minimum(scaled.astype(np.int64), len(_RAMP) - 2)
    frac = (scaled - low)[:, None]
    shade = _RAMP.take(low, axis=0) * (1 - frac)
    shade += _RAMP.take(low + 1, axis=0) * frac
    return np.rint(shade, out=shade).astype(np.uint8)


@lru_cache(maxsize=64)
def _blend(color: RGB, background: RGB) -> tuple[np.ndarray, np.ndarray]:
    """``background`` and ``color - background`` as float arrays, built once per pair of colours."""
    base = np.asarray(background, dtype=np.float64)
    return base, np.asarray(color, dtype=np.float64) - base


def faded(color: RGB, ages: np.ndarray, horizon: float, *, background: RGB = FLOOR) -> np.ndarray:
    """(k, 3) uint8: ``color`` at age 0 blending linearly into the floor colour at age ``horizon``."""
    keep = 1.0 - np.asarray(ages, dtype=np.float64) / horizon
    np.minimum(np.maximum(keep, 0.0, out=keep), 1.0, out=keep)  # np.clip, minus its Python layers
    base, toward = _blend(tuple(color), tuple(background))
    shade = toward * keep[:, None]
    shade += base
    return np.rint(shade, out=shade).astype(np.uint8)
