"""Legibility over an intent set (GL, PL, DPL): reward rollouts that raise the observer's belief in g*."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import torch

from controller.belief import probability_of
from controller.critics.base import Critic, CriticData


@dataclass(frozen=True)
class IntentCritic(Critic):
    """J_L = multiplier * sum_k w_k * (-reward * P(g* | s_{a:t+k+1}) + regularization * l_k).

    P is the pedestrian's belief (paper, eq. "belief") evaluated at every rollout step, with s_a the robot's
    position when the traversal began; l_k is the rollout's path length up to step k; w_k decays linearly
    (``CriticData.step_weights``). The path-length term of C(s_{a:b}, g) is common to every intent and
    cancels in the normalisation, so only ||s_b - g|| - ||s_a - g|| is evaluated, for all intents at once
    as a (G, K, T) tensor.
    Defaults are the paper's Table "Selected parameters": reward 100, regularization 0.1, multiplier 10.
    """

    name = "intent"
    legibility = True
    weight: float = 1.0
    reward: float = 100.0
    regularization: float = 0.1
    multiplier: float = 10.0

    def score(self, data: CriticData) -> torch.Tensor:
        if data.intents is None or data.g_star is None:
            return data.zeros()
        gx, gy, from_start = _intent_tensors(tuple(map(tuple, data.intents.tolist())), tuple(data.intent_start))
        traj = data.traj
        costs = torch.hypot(traj.x - gx, traj.y - gy)
        costs.sub_(from_start)
        probability = probability_of(costs, data.g_star, data.inattention)
        on_length, on_belief = _term_vectors(tuple(data.step_weights.tolist()), *self._scales)
        return torch.addmv(traj.step_length @ on_length, probability, on_belief)

    @property
    def _scales(self) -> tuple[float, float]:
        scale = self.multiplier * self.weight
        return scale * self.regularization, -scale * self.reward


@lru_cache(maxsize=16)
def _term_vectors(weights: tuple[float, ...], on_length: float, on_belief: float) -> tuple[torch.Tensor, torch.Tensor]:
    """J_L as two products with per-step vectors: l_k is a running sum of step lengths s_j, so
    sum_k w_k l_k = sum_j s_j W_j with W_j = sum_{k >= j} w_k, and the belief term is weighted by w_k."""
    w = torch.tensor(weights)
    tail = w.flip(0).cumsum(0).flip(0)
    return tail * on_length, w * on_belief


@lru_cache(maxsize=64)
def _intent_tensors(
    intents: tuple[tuple[float, float], ...], start: tuple[float, float]
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Intent x, intent y and ||s_a - g|| as (G, 1, 1) tensors against (K, T) rollouts.

    A traversal keeps its intents and its start, so these are made once per traversal, not every tick.
    """
    goals = np.array(intents, dtype=np.float32).reshape(-1, 2)
    gx, gy = (np.ascontiguousarray(c)[:, None, None] for c in goals.T)
    from_start = np.hypot(gx - np.float32(start[0]), gy - np.float32(start[1]))
    with torch.inference_mode(False):
        return torch.from_numpy(gx), torch.from_numpy(gy), torch.from_numpy(from_start)
