import math

import numpy as np
import pytest
import torch

from controller.dynamics import plan_states, rollout


def test_straight_line_matches_v_times_t():
    v = torch.full((1, 4), 0.3)
    traj = rollout(1.0, 2.0, 0.0, v, torch.zeros(1, 4), dt=0.5)
    assert traj.x[0].tolist() == pytest.approx([1.15, 1.3, 1.45, 1.6])
    assert traj.y[0].tolist() == pytest.approx([2.0] * 4)
    assert traj.step_length[0].tolist() == pytest.approx([0.15] * 4)


def test_constant_turn_lies_on_the_exact_circle():
    # v = 0.3 m/s, omega = 0.5 rad/s: radius 0.6 m, centre at (0, 0.6) starting at the origin heading +x.
    v, omega, dt, steps = 0.3, 0.5, 0.3, 10
    traj = rollout(0.0, 0.0, 0.0, torch.full((1, steps), v), torch.full((1, steps), omega), dt)
    radius = v / omega
    for k in range(steps):
        theta = omega * dt * (k + 1)
        assert traj.x[0, k].item() == pytest.approx(radius * math.sin(theta), abs=1e-5)
        assert traj.y[0, k].item() == pytest.approx(radius * (1 - math.cos(theta)), abs=1e-5)
        assert traj.yaw[0, k].item() == pytest.approx(theta, abs=1e-6)


def test_turn_in_place_does_not_move():
    traj = rollout(0.5, -1.0, 1.0, torch.zeros(1, 5), torch.full((1, 5), -1.5), 0.3)
    assert torch.allclose(traj.x, torch.tensor(0.5))
    assert torch.allclose(traj.y, torch.tensor(-1.0))
    assert traj.yaw[0, -1].item() == pytest.approx(1.0 - 1.5 * 1.5)


def test_batched_shapes_and_independent_samples():
    k, t = 7, 12
    v = torch.rand(k, t) * 0.33
    omega = (torch.rand(k, t) - 0.5) * 3
    traj = rollout(0.0, 0.0, 0.3, v, omega, 0.1)
    for tensor in (traj.x, traj.y, traj.yaw, traj.step_length, traj.dx, traj.dy):
        assert tensor.shape == (k, t)
    single = rollout(0.0, 0.0, 0.3, v[3:4], omega[3:4], 0.1)
    assert torch.allclose(single.x[0], traj.x[3]) and torch.allclose(single.y[0], traj.y[3])
    states = traj.states((0.0, 0.0, 0.3))
    assert states.shape == (k, t + 1, 3)
    assert states[:, 0].tolist() == [[0.0, 0.0, pytest.approx(0.3)]] * k


def test_one_plan_rolls_out_like_the_batch():
    v = torch.rand(3, 8) * 0.33
    omega = (torch.rand(3, 8) - 0.5) * 3
    omega[1, 2:5] = 0.0  # straight steps take the chord's limit
    batch = rollout(0.2, -1.0, 0.7, v, omega, 0.3).states((0.2, -1.0, 0.7))
    for k in range(3):
        plan = plan_states(0.2, -1.0, 0.7, v[k].tolist(), omega[k].tolist(), 0.3)
        assert plan.dtype == np.float32 and plan.shape == (9, 3)
        assert np.allclose(plan, batch[k], atol=1e-5), k
