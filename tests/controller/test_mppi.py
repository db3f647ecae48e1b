import pytest
import torch

from controller.config import Limits, MPPIConfig
from controller.mppi import MPPI


def quadratic(target_v: float, target_omega: float):
    target = torch.tensor([target_v, target_omega])

    def cost(controls, traj):
        part = (controls - target).square().sum(dim=(1, 2))
        return part, ("quadratic",), part.unsqueeze(0)

    return cost


def solve_many(solver, cost, n=40):
    result = None
    for _ in range(n):
        result = solver.solve(0.0, 0.0, 0.0, cost)
    return result


def test_converges_to_the_known_optimum():
    solver = MPPI(MPPIConfig(samples=400, temperature=0.5, seed=1), Limits())
    cost = quadratic(0.2, 0.5)
    first = solver.solve(0.0, 0.0, 0.0, cost)
    late = [solver.solve(0.0, 0.0, 0.0, cost) for _ in range(80)][-30:]
    assert sum(r.v for r in late) / len(late) == pytest.approx(0.2, abs=0.03)
    assert sum(r.omega for r in late) / len(late) == pytest.approx(0.5, abs=0.08)
    assert late[-1].breakdown["quadratic"] < first.breakdown["quadratic"] / 2


def test_optimum_outside_the_limits_is_clamped():
    solver = MPPI(MPPIConfig(samples=300, temperature=0.05, seed=2), Limits())
    result = solve_many(solver, quadratic(2.0, -4.0))
    assert result.v == pytest.approx(0.33, abs=0.01) and result.v <= Limits().v_max
    assert result.omega == pytest.approx(-1.5, abs=0.02) and result.omega >= -1.5


def test_same_seed_same_command_and_different_seed_differs():
    def run(seed):
        solver = MPPI(MPPIConfig(seed=seed), Limits())
        return [(r.v, r.omega) for r in (solver.solve(0.0, 0.0, 0.0, quadratic(0.1, 0.3)) for _ in range(3))]

    assert run(7) == run(7)
    assert run(7) != run(8)


def test_nominal_sample_evaluates_the_current_plan_exactly():
    with_nominal = MPPI(MPPIConfig(nominal_sample=True, seed=3), Limits())
    without = MPPI(MPPIConfig(nominal_sample=False, seed=3), Limits())
    for solver in (with_nominal, without):
        solver.reset(torch.tensor([[0.2, 0.5]]).expand(10, 2))
    assert with_nominal.solve(0.0, 0.0, 0.0, quadratic(0.2, 0.5)).min_cost == pytest.approx(0.0, abs=1e-9)
    assert without.solve(0.0, 0.0, 0.0, quadratic(0.2, 0.5)).min_cost > 1e-4


def test_warm_start_shifts_by_elapsed_time():
    solver = MPPI(MPPIConfig(horizon=4, dt=0.3), Limits())
    plan = torch.tensor([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0], [3.0, 3.0]])
    solver.reset(plan)
    solver.shift(0.3)
    assert solver.mean[:, 0].tolist() == pytest.approx([1.0, 2.0, 3.0, 3.0])
    solver.reset(plan)
    solver.shift(0.05)  # one 20 Hz tick is a sixth of a step
    assert solver.mean[:, 0].tolist() == pytest.approx([1 / 6, 1 + 1 / 6, 2 + 1 / 6, 3.0])
    solver.reset(plan)
    solver.shift(10.0)
    assert solver.mean[:, 0].tolist() == pytest.approx([3.0] * 4)


def test_result_shapes():
    cfg = MPPIConfig(samples=50, horizon=8, top_n=5)
    result = MPPI(cfg, Limits()).solve(0.0, 0.0, 0.0, quadratic(0.1, 0.0))
    assert result.plan_controls.shape == (8, 2)
    assert result.plan_states.shape == (9, 3)
    assert result.top_states.shape == (5, 9, 3)
    assert (result.top_costs[1:] >= result.top_costs[:-1]).all()
