"""Python numbers as 0-dim float32 tensors, made once, for the arithmetic of every tick.

torch wraps and casts a Python number given to an operation on every call. At the paper's problem size
(K = 250, T = 10) that costs about as much as the operation itself, about 1 µs, and a step has a few
dozen such operations; a 0-dim tensor broadcasts the same way and gives the same float32 result.
Sums over steps with a weight are products with a vector of that weight, which is cheaper than scaling
and summing.
"""

from __future__ import annotations

from functools import lru_cache

import torch


@lru_cache(maxsize=512)
def constant(value: float) -> torch.Tensor:
    """``value`` as a shared 0-dim float32 tensor: never modify it in place."""
    with torch.inference_mode(False):
        return torch.tensor(value, dtype=torch.float32)


@lru_cache(maxsize=512)
def filled(size: int, value: float) -> torch.Tensor:
    """A shared (size,) float32 tensor of ``value``, e.g. a per-step weight: never modify it in place."""
    with torch.inference_mode(False):
        return torch.full((size,), value, dtype=torch.float32)
