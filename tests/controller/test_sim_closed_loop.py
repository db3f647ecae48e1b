"""Closed loop: the real controller, the runner and the simulated hallway and pedestrian together."""

import math

import pytest

from controller import PAPER_HALLWAY, STRATEGIES, PersonParams
from controller.links import SimConfig
from controller.runner import COMPLETED
from controller.simulate import simulate
from tests.controller.seeded_runs import assert_reproducible, recorded


def inside_walls(x: float, y: float) -> bool:
    return PAPER_HALLWAY.contains(x, y, PAPER_HALLWAY.robot_radius)


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_every_strategy_completes_all_traversals_without_collision_inside_the_walls(strategy):
    frames = []
    trial = simulate(strategy, traversals=6, seed=1, subscribers=[frames.append])
    assert trial.result.status == COMPLETED, trial.result.reason
    kinds = [e.kind for f in frames for e in f.events]
    assert kinds.count("traversal_end") == 6 and kinds.count("mission_done") == 1
    assert kinds.count("pedestrian_depart") == 6
    assert "contact" not in kinds
    world = trial.link.world  # ground truth at the 120 Hz physics rate
    assert world.min_separation > PAPER_HALLWAY.combined_radius
    assert world.min_wall_clearance >= 0.0
    for f in frames:
        r = f.observation.robot
        assert inside_walls(r.x, r.y)
        for h in f.observation.humans:
            assert math.hypot(h.x - r.x, h.y - r.y) > PAPER_HALLWAY.combined_radius
    assert trial.result.input_faults == 0
    assert trial.header["controller"]["mppi"]["seed"] == 1 and trial.header["strategy"] == strategy


def _trial(seed: int):
    sim = SimConfig(seed=seed, pose_noise=0.003, actuation_lag=0.05)
    return recorded("DPL", traversals=2, seed=seed, sim=sim)


def test_same_seed_gives_identical_frames_and_another_seed_does_not():
    assert_reproducible(_trial, 5, 6, more_than=300)


def test_two_distracted_people_walking_side_by_side_are_passed_safely():
    trial = simulate("SM", traversals=2, seed=2, sim=SimConfig(seed=2, humans=2, distracted=True))
    assert trial.result.status == COMPLETED, trial.result.reason
    assert trial.link.world.min_separation > PAPER_HALLWAY.combined_radius
    assert trial.link.world.min_wall_clearance >= 0.0


def _commits(strategy: str, seed: int):
    frames = []
    # The literature-prior participant, so the check is the model's, independent of the calibrated preset.
    sim = SimConfig(seed=seed, participants=(PersonParams(),))
    simulate(strategy, traversals=4, seed=seed, sim=sim, subscribers=[frames.append])
    return [e.payload for f in frames for e in f.events if e.kind == "pedestrian_commit"]


def test_the_simulated_participant_tells_a_legible_strategy_from_the_baseline():
    """DPL takes the lane the person is less likely to take, early: people commit sooner and rarely have to
    be forced into a last-moment choice, unlike with the non-legible baseline (same participants)."""
    dpl = [c for seed in (1, 2, 3) for c in _commits("DPL", seed)]
    nl = [c for seed in (1, 2, 3) for c in _commits("NL", seed)]
    mean = lambda cs, key: sum(float(c[key]) for c in cs) / len(cs)  # noqa: E731
    assert mean(dpl, "since_depart") < mean(nl, "since_depart") - 0.2
    assert mean(dpl, "forced") < mean(nl, "forced")


def test_every_go_is_recorded_once():
    frames = []
    trial = simulate("NL", traversals=2, seed=3, subscribers=[frames.append])
    assert trial.result.status == COMPLETED, trial.result.reason
    kinds = [e.kind for f in frames for e in f.events]
    assert kinds.count("go") == 2 == kinds.count("traversal_start")
    go_ticks = [f.tick for f in frames for e in f.events if e.kind == "go"]
    assert len(set(go_ticks)) == len(go_ticks)
