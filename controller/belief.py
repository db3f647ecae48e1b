"""The pedestrian's belief over the robot's intent (paper, eq. "belief"; Dragan & Srinivasa 2013).

P(g | s_{a:b}) = exp(-C(s_{a:b}, g)/lambda) / sum_g' exp(-C(s_{a:b}, g')/lambda), with the Euclidean cost
C(s_{a:b}, g) = length(s_{a:b}) + ||s_b - g|| - ||s_a - g||. lambda is the observer's inattention: as
lambda -> inf the belief is uniform, as lambda -> 0+ it is a point mass on the cheapest intent.
The same model serves the robot's legibility cost (observer = pedestrian) and DPL's estimate of the
pedestrian's own passing side (observed = pedestrian).
"""

from __future__ import annotations

import math

import torch

from controller.constants import constant


def intent_costs(
    start: torch.Tensor, current: torch.Tensor, intents: torch.Tensor, path_length: torch.Tensor | float = 0.0
) -> torch.Tensor:
    """C(s_{a:b}, g) for every intent.

    Args:
        start: s_a, shape (..., 2) broadcastable against ``current``.
        current: s_b, shape (..., 2).
        intents: candidate intents, shape (G, 2).
        path_length: length(s_{a:b}), broadcastable against ``current[..., 0]``.

    Returns:
        Costs of shape (..., G).
    """
    to_goal_now = torch.linalg.vector_norm(current.unsqueeze(-2) - intents, dim=-1)
    to_goal_start = torch.linalg.vector_norm(start.unsqueeze(-2) - intents, dim=-1)
    length = torch.as_tensor(path_length, dtype=current.dtype).unsqueeze(-1)
    return length + to_goal_now - to_goal_start


def belief_from_costs(costs: torch.Tensor, inattention: float) -> torch.Tensor:
    """Softmax of -costs/lambda over the last axis, finite for any lambda > 0 including lambda = inf.

    Costs are shifted by their minimum first, so the cheapest intent's exponent is exactly 0 and the
    others go to -inf (not NaN) as lambda -> 0+; ties share the mass equally.
    """
    shifted = costs - costs.amin(dim=-1, keepdim=True)
    return torch.softmax(shifted * -_scale(inattention), dim=-1)


def intent_belief(
    start: torch.Tensor,
    current: torch.Tensor,
    intents: torch.Tensor,
    inattention: float = 1.0,
    path_length: torch.Tensor | float = 0.0,
) -> torch.Tensor:
    """P(g | s_{a:b}) for every intent g, shape (..., G). See :func:`intent_costs` for the shapes."""
    return belief_from_costs(intent_costs(start, current, intents, path_length), inattention)


# 1/lambda is capped so that it stays finite in float32: a cost difference of 0 then gives exp(0) = 1
# (ties share the mass) instead of 0 * inf = NaN, while any difference above ~1e-28 already saturates.
_MAX_SCALE = 1e30


def _scale(inattention: float) -> float:
    check_inattention(inattention)
    return min(1.0 / inattention, _MAX_SCALE)


def point_belief(
    start: tuple[float, float],
    current: tuple[float, float],
    intents: list[tuple[float, float]] | tuple[tuple[float, float], ...],
    inattention: float = 1.0,
) -> list[float]:
    """P(g | s_{a:b}) for one observed trajectory given as plain numbers (start s_a, current s_b).

    The same equation as :func:`intent_belief`, written with ``math`` for the once-per-tick beliefs that
    strategies report and DPL decides on, where building tensors would cost more than the arithmetic.
    """
    scale = _scale(inattention)
    costs = [math.dist(current, g) - math.dist(start, g) for g in intents]
    # exponents are capped below float overflow; exp(700) already makes the probability ~1e-304
    return [1.0 / sum(math.exp(min((own - other) * scale, 700.0)) for other in costs) for own in costs]


def check_inattention(inattention: float) -> None:
    if not (isinstance(inattention, int | float) and inattention > 0.0) or math.isnan(inattention):
        raise ValueError(f"inattention (lambda) must be a number > 0 (inf allowed), got {inattention!r}")


def probability_of(costs: torch.Tensor, index: int, inattention: float) -> torch.Tensor:
    """P(g = g_index) from costs stacked intent-first, shape (G, ...), returning shape (...).

    Uses P_i = 1 / sum_j exp((C_i - C_j)/lambda): every exponent is a cost difference, so lambda -> 0+
    gives exactly 0 or 1 (ties 1/n) and lambda = inf gives 1/n, with no overflow to NaN. This is the form
    the legibility critic evaluates over (G, K, T) rollouts: reducing over a short leading axis is an
    elementwise pass, where a softmax over a short last axis is many times slower. The powers are taken
    base 2 (exp(a) = 2^(a / ln 2)): torch hands exp of a few thousand values to its thread pool, which costs
    more than it saves at this size, and exp2 stays on the calling thread. With two intents (every strategy
    of the paper) the sum has one other term and P is the logistic sigmoid of the cost difference, one
    operation fewer than three.
    """
    if not 0 <= index < costs.shape[0]:
        raise ValueError(f"index must be in [0, {costs.shape[0] - 1}], got {index!r}")
    if costs.shape[0] == 2:
        return (costs[1 - index] - costs[index]).mul_(constant(_scale(inattention))).sigmoid_()
    return (costs[index] - costs).mul_(constant(_scale(inattention) / math.log(2.0))).exp2_().sum(dim=0).reciprocal_()
