import math

import pytest
import torch

from controller.belief import belief_from_costs, intent_belief, intent_costs, probability_of

LANES = torch.tensor([[-0.5, 1.5], [0.5, 1.5]])
START = torch.tensor([0.0, -1.5])


def test_cost_is_path_length_plus_remaining_minus_initial_distance():
    costs = intent_costs(START, torch.tensor([0.0, -0.5]), LANES, path_length=1.0)
    d0 = math.hypot(0.5, 3.0)
    d1 = math.hypot(0.5, 2.0)
    assert costs.tolist() == pytest.approx([1.0 + d1 - d0] * 2, abs=1e-6)


def test_uniform_as_inattention_grows():
    now = torch.tensor([-0.4, -0.5])
    assert intent_belief(START, now, LANES, math.inf).tolist() == [0.5, 0.5]
    spread = intent_belief(START, now, LANES, 1e6)
    assert spread.tolist() == pytest.approx([0.5, 0.5], abs=1e-6)


def test_point_mass_on_cheapest_as_inattention_vanishes_and_stays_finite():
    now = torch.tensor([-0.4, -0.5])
    for lam in (1e-3, 1e-12, 1e-300):
        belief = intent_belief(START, now, LANES, lam)
        assert torch.isfinite(belief).all()
        assert belief.tolist() == [1.0, 0.0]


def test_symmetry_and_ties():
    left = intent_belief(START, torch.tensor([-0.3, -0.8]), LANES)
    right = intent_belief(START, torch.tensor([0.3, -0.8]), LANES)
    assert left.tolist() == pytest.approx(right.flip(0).tolist())
    assert intent_belief(START, torch.tensor([0.0, -0.8]), LANES, 1e-300).tolist() == [0.5, 0.5]


def test_steering_left_raises_p_left_along_a_rollout():
    steps = torch.linspace(0, 1, 10)
    rollout = torch.stack([-0.4 * steps, -1.5 + steps], dim=-1)
    p_left = intent_belief(START, rollout, LANES)[:, 0]
    assert (p_left[1:] > p_left[:-1]).all()
    assert p_left[-1] > 0.5


@pytest.mark.parametrize("intents", [2, 3])
def test_intent_first_form_matches_softmax(intents):
    costs = torch.randn(intents, 50, 10)
    costs[:, 0, 0] = 0.5  # a tie: the mass is shared at every lambda
    for lam in (0.1, 1.0, 7.0, math.inf, 1e-30):
        reference = belief_from_costs(costs.permute(1, 2, 0), lam)
        for g in range(intents):
            got = probability_of(costs, g, lam)
            assert torch.allclose(got, reference[..., g], atol=1e-6)
            assert got[0, 0] == pytest.approx(1.0 / intents)
    with pytest.raises(ValueError, match="index"):
        probability_of(costs, intents, 1.0)


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), "1"])
def test_inattention_must_be_positive(bad):
    with pytest.raises(ValueError, match="inattention"):
        intent_belief(START, START, LANES, bad)


def test_point_belief_matches_the_tensor_form():
    from controller.belief import point_belief

    goals = [(-0.5, 1.5), (0.5, 1.5), (0.0, -2.9)]
    for lam in (0.3, 1.0, 5.0, math.inf, 1e-300):
        fast = point_belief((0.0, -1.5), (-0.25, -0.7), goals, lam)
        reference = intent_belief(torch.tensor([0.0, -1.5]), torch.tensor([-0.25, -0.7]), torch.tensor(goals), lam)
        assert fast == pytest.approx(reference.tolist(), abs=1e-6)
