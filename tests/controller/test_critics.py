import math

import pytest
import torch

from controller import Hallway
from controller.critics import CRITICS, CriticData, build_critic, pair_momentum
from controller.dynamics import rollout

HALL = Hallway()


def data_for(x_paths, y_paths=None, humans=(), **extra):
    """CriticData for hand-made straight rollouts along +y at the given lateral offsets."""
    k, t = len(x_paths), 10
    v = torch.full((k, t), 0.3)
    x0 = torch.tensor(x_paths, dtype=torch.float32)
    traj = rollout(0.0, -1.5, math.pi / 2, v, torch.zeros(k, t), 0.3)
    traj = type(traj)(traj.x + x0[:, None], traj.y, traj.yaw, traj.step_length, traj.dx, traj.dy)
    hx = torch.tensor([[h[0] + h[2] * 0.3 * (i + 1) for i in range(t)] for h in humans]).reshape(-1, t)
    hy = torch.tensor([[h[1] + h[3] * 0.3 * (i + 1) for i in range(t)] for h in humans]).reshape(-1, t)
    hv = torch.tensor([[h[2], h[3]] for h in humans]).reshape(-1, 2)
    defaults = dict(
        controls=torch.stack([v, torch.zeros(k, t)], dim=-1), traj=traj, dt=0.3, goal=(0.0, 1.5), hallway=HALL,
        prev_v=0.3, prev_omega=0.0, step_weights=(10 - torch.arange(10.0)) / 15,
        human_x=hx, human_y=hy, human_vx=hv[:, 0], human_vy=hv[:, 1],
    )
    defaults.update(extra)
    return CriticData(**defaults)


def test_goal_prefers_paths_that_end_nearer():
    costs = build_critic("goal").score(data_for([0.0, 0.6]))
    assert costs[0] < costs[1]


def test_walls_soft_near_and_hard_through():
    costs = build_critic("walls").score(data_for([0.0, 0.7, 0.9]))
    assert costs[0] == 0.0
    assert 0.0 < costs[1] < 10_000.0
    assert costs[2] >= 10 * 10_000.0  # every step overlaps the wall


def test_humans_soft_inside_comfort_hard_below_combined_radius():
    humans = [(-0.2, 2.0, 0.0, -1.1)]
    costs = build_critic("humans").score(data_for([-0.2, 0.4, 0.95], humans=humans))
    assert costs[0] > 10_000.0  # head-on on the centreline collides
    assert 0.0 < costs[1] < 10_000.0  # passes inside the comfort radius
    assert costs[2] == 0.0
    assert build_critic("humans").score(data_for([0.0])).tolist() == [0.0]  # nobody there


def test_humans_cost_adds_up_over_several_humans():
    near, far = (-0.2, 2.0, 0.0, -1.1), (0.9, -0.9, 0.0, 0.0)
    critic = build_critic("humans")
    paths = [-0.2, 0.4, 0.95]
    each = [critic.score(data_for(paths, humans=[h])) for h in (near, far)]
    both = critic.score(data_for(paths, humans=[near, far]))
    assert torch.allclose(both, each[0] + each[1])
    assert (each[1] > 0).any() and (each[1] != each[0]).any()  # the second person costs on their own


def test_effort_and_smoothness():
    data = data_for([0.0, 0.0])
    data.controls[1, :, 1] = torch.tensor([0.5, -0.5] * 5)
    assert build_critic("effort").score(data).tolist() == pytest.approx([0.0, 2.5])
    smooth = build_critic("smoothness").score(data)
    assert smooth[0] == 0.0 and smooth[1] > 0.0
    data.prev_v = 0.0  # a jump from standstill to 0.3 costs
    assert build_critic("smoothness").score(data)[0] == pytest.approx(20.0 * 0.09)


def test_intent_rewards_the_side_of_g_star():
    lanes = torch.tensor([[-0.5, 1.5], [0.5, 1.5]])
    for g_star, better in ((0, 0), (1, 1)):
        data = data_for([-0.3, 0.3], intents=lanes, g_star=g_star, intent_start=(0.0, -1.5))
        costs = build_critic("intent").score(data)
        assert costs[better] < costs[1 - better]
    assert build_critic("intent").score(data_for([0.0])).tolist() == [0.0]


def test_intent_matches_the_paper_formula_for_one_rollout():
    lanes = torch.tensor([[-0.5, 1.5], [0.5, 1.5]])
    data = data_for([-0.2], intents=lanes, g_star=0, intent_start=(0.0, -1.5))
    xs, ys = data.traj.x[0].tolist(), data.traj.y[0].tolist()
    total = 0.0
    for k in range(10):
        c = [math.hypot(xs[k] - gx, ys[k] - gy) - math.hypot(0 - gx, -1.5 - gy) for gx, gy in lanes.tolist()]
        p = 1 / (1 + math.exp(c[0] - c[1]))
        total += (10 - k) / 15 * (-100 * p + 0.1 * 0.09 * (k + 1))
    assert build_critic("intent").score(data).item() == pytest.approx(10 * total, rel=1e-5)


def test_social_momentum_rewards_the_emerging_side_and_penalises_a_flip():
    humans = [(0.0, 2.0, 0.0, -1.1)]
    side = torch.tensor([1.0])  # both keep right: robot in x > 0 heading +y
    data = data_for([0.4, -0.4], humans=humans, side=side, side_weight=torch.tensor([0.3]))
    costs = build_critic("social_momentum").score(data)
    assert costs[0] < 0.0 < costs[1]
    undecided = data_for([0.4, -0.4], humans=humans, side=torch.tensor([0.0]), side_weight=torch.tensor([0.3]))
    both = build_critic("social_momentum").score(undecided)
    assert both[0] == pytest.approx(both[1].item()) and both[0] < 0.0


def test_pair_momentum_sign_is_positive_when_both_keep_right():
    # robot at x=+0.3 heading +y, human at x=-0.3 heading -y
    assert pair_momentum(0.6, -3.0, 0.0, 0.3 + 1.1) > 0
    assert pair_momentum(-0.6, -3.0, 0.0, 1.4) < 0


def test_registry_and_validation():
    assert set(CRITICS) == {"goal", "walls", "humans", "effort", "smoothness", "intent", "social_momentum"}
    assert build_critic("goal", {"weight": 3.0}).weight == 3.0
    with pytest.raises(ValueError, match="unknown critic"):
        build_critic("speed")
    with pytest.raises(ValueError, match="allowed"):
        build_critic("goal", {"wieght": 1.0})
    with pytest.raises(ValueError, match=r"critics\.humans\.comfort_radius"):
        build_critic("humans", {"comfort_radius": -1.0})
    assert not build_critic("walls", {"enabled": False}).enabled
