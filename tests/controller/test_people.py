"""The simulated person against scripted robots: early commitment to a robot that holds a lane, late
commitment to a centred one, distraction delaying the first sidestep; its independence from the strategies;
its parameters' ranges and the population it is drawn from."""

from __future__ import annotations

import ast
import math
from pathlib import Path

import numpy as np
import pytest

from controller.people import RANGES, Person, PersonParams, Population, load_population
from controller.types import RobotState

ROOT = Path(__file__).resolve().parents[2]
DT = 1.0 / 120.0


def scripted(robot_x: float, speed: float = 0.33):
    """A robot that leaves y = -1.5 at t = 0 heading +y and holds lateral position ``robot_x``."""

    def at(t: float) -> RobotState:
        return RobotState(robot_x, -1.5 + speed * t, math.pi / 2.0, speed, 0.0)

    return at


def encounter(params: PersonParams, robot, seed: int = 0, seconds: float = 7.0) -> tuple[Person, list]:
    """Go at t = 0; returns the person and its trace of (t, x, y, separation)."""
    person = Person(params, rng=np.random.default_rng(seed))
    person.hear_go(0.0)
    trace = []
    for i in range(int(seconds / DT)):
        t = i * DT
        r = robot(t)
        person.step(t, DT, r)
        trace.append((t, person.x, person.y, math.hypot(person.x - r.x, person.y - r.y)))
    return person, trace


QUIET = {"wander": 0.0, "position_noise": 0.0, "velocity_noise": 0.0, "reaction_delay": 0.3}


def test_a_robot_holding_the_right_lane_is_passed_on_the_left_early():
    person, trace = encounter(PersonParams(**QUIET), scripted(0.5))
    first = person.commits[0]
    assert first.lane == "left" and not first.forced, "it commits from the robot's offset, not from urgency"
    assert first.since_depart < 1.2, f"commits early, got {first.since_depart:.2f} s after setting off"
    assert min(row[3] for row in trace) > 0.8, "and keeps a comfortable clearance"
    closest = min(trace, key=lambda row: row[3])
    assert closest[1] < -0.2, "in the left lane as they meet"


def test_a_robot_in_the_centre_is_resolved_late():
    lane, _ = encounter(PersonParams(**QUIET), scripted(0.5))
    centre, trace = encounter(PersonParams(**QUIET), scripted(0.0))
    late = centre.commits[0]
    assert late.since_depart > lane.commits[0].since_depart + 0.8, "no lateral evidence: the decision waits"
    assert late.forced, "decided because the meeting became imminent"
    assert min(row[3] for row in trace) > 0.45, "still passes without contact"


def test_the_clearance_is_raised_early_and_then_held():
    params = PersonParams(**QUIET)
    person, trace = encounter(params, scripted(0.5))
    t = np.array([row[0] for row in trace])
    x = np.array([row[1] for row in trace])
    closest = min(range(len(trace)), key=lambda i: trace[i][3])
    line = 0.5 - params.comfort_mpd  # comfort clearance from the lane the robot holds
    assert x[closest] == pytest.approx(line, abs=0.08), "on the line that keeps the comfort clearance"
    reached = t[np.argmax(x <= line + 0.05)]
    since = reached - person.commits[0].t
    assert since < params.adapt_time + 1.0, f"stepped over {since:.2f} s after committing"
    assert t[closest] - reached > 1.0, "well before the meeting"
    held = (t >= reached + 0.3) & (t <= t[closest])
    assert np.ptp(x[held]) < 0.12, "and walked straight along it (the trunk's sway aside)"


def test_the_person_brakes_for_the_station_within_its_own_deceleration_bound():
    def standing_far_off(t: float) -> RobotState:  # a robot never met
        return RobotState(0.5, -60.0, math.pi / 2.0, 0.0, 0.0)

    onsets = {}
    for accel in (1.0, 2.0):
        person, trace = encounter(PersonParams(**QUIET, max_accel=accel), standing_far_off)
        t = np.array([row[0] for row in trace])
        y = np.array([row[2] for row in trace])
        v = np.abs(np.gradient(y, t))
        braking = len(v) - 1 - np.argmax(v[::-1] >= 0.95 * v.max())  # last sample near the top speed
        onsets[accel] = abs(y[braking] - person.direction * person.hallway.human_station_y)
        bound = v.max() ** 2 / (2.0 * accel) + 0.3 * v.max() + 0.1
        assert onsets[accel] < bound, f"braking began {onsets[accel]:.2f} m out at {accel} m/s² (bound {bound:.2f})"
    assert onsets[2.0] < onsets[1.0] - 0.15, onsets


def test_distraction_delays_the_first_lateral_move():
    robot = scripted(0.5)
    attentive = [encounter(PersonParams(**QUIET), robot, seed=s)[0].first_lateral_move[0] for s in range(4)]
    distracted = [
        encounter(
            PersonParams(**QUIET, attention=3.0, glance_interval=1.4, glance_duration=0.4, speed=0.96, distracted=True),
            robot,
            seed=s,
        )[0].first_lateral_move[0]
        for s in range(4)
    ]
    assert all(t is not None for t in attentive + distracted)
    assert np.mean(distracted) > np.mean(attentive) + 0.3, (attentive, distracted)


def test_the_person_sizes_the_robot_up_while_getting_going_and_can_decide_at_the_first_step():
    slow_start = {**QUIET, "reaction_delay": 1.0}
    person, _ = encounter(PersonParams(**slow_start), scripted(0.5))
    first = person.commits[0]
    assert first.lane == "left" and not first.forced
    assert first.since_depart == pytest.approx(0.0, abs=0.06), "watched during the reaction time"
    centred, _ = encounter(PersonParams(**slow_start), scripted(0.0))
    assert centred.commits[0].since_depart > 0.5, "watching a centred robot gives nothing to decide on"


def test_the_tracked_trunk_sways_once_per_stride_about_the_walking_line():
    params = PersonParams(**QUIET, sway=0.03, stride_length=1.2)
    person = Person(params, rng=np.random.default_rng(0))
    person.hear_go(0.0)
    offsets, speeds = [], []
    for i in range(int(4.0 / DT)):
        person.step(i * DT, DT, scripted(0.9)(i * DT))
        offsets.append(person.x - person.line_x)
        speeds.append(abs(person.vy))
    offsets, speeds = np.array(offsets), np.array(speeds)
    assert np.all(offsets[: int(0.3 / DT)] == 0.0), "no sway before setting off"
    walking = offsets[speeds > 0.95 * params.speed]
    assert 0.025 < np.abs(walking).max() <= 0.03 + 1e-9, "swings by its amplitude at the preferred speed"
    crossings = np.flatnonzero(np.diff(np.sign(walking)) != 0)
    period = 2.0 * np.median(np.diff(crossings)) * DT
    assert period == pytest.approx(params.stride_length / params.speed, rel=0.1), "one swing per stride"
    quiet = Person(PersonParams(**QUIET, sway=0.0), rng=np.random.default_rng(0))
    quiet.hear_go(0.0)
    for i in range(int(2.0 / DT)):
        quiet.step(i * DT, DT, scripted(0.9)(i * DT))
        assert quiet.x == quiet.line_x


def test_the_convention_prior_settles_a_centred_robot_on_the_conventional_side():
    person, _ = encounter(PersonParams(**QUIET, keep_right=0.9), scripted(0.0))
    # Walking toward -y, keeping right means the world left lane (x < 0)... of the robot's: the person
    # expects the robot on its own left and moves to its right, which is x < 0 heading -y.
    assert person.commits[0].lane == "left"


def test_the_model_imports_nothing_from_the_strategies_or_their_costs():
    forbidden = (
        "controller.critics",
        "controller.strategies",
        "controller.belief",
        "controller.published",
        "controller.profiles",
        "controller.controller",
        "controller.mppi",
    )
    for path in (ROOT / "controller" / "people").glob("*.py"):
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                names = [node.module or ""]
            for name in names:
                assert not name.startswith(forbidden), f"{path.name} imports {name}"


@pytest.mark.parametrize("name", sorted(RANGES))
def test_every_parameter_outside_its_range_is_refused_by_name(name):
    low, high = RANGES[name]
    with pytest.raises(ValueError, match=name):
        PersonParams(**{name: high + 1.0})


def test_every_parameter_is_documented_with_its_range_and_source():
    doc = (ROOT / "docs" / "people.md").read_text()
    for name, (low, high) in RANGES.items():
        row = next((line for line in doc.splitlines() if line.startswith(f"| {name} |")), None)
        assert row is not None, f"{name} missing from docs/people.md"
        assert f"{low:g}–{high:g}" in row, f"{name}: range {low:g}–{high:g} not in {row!r}"
        assert row.rstrip().rstrip("|").split("|")[-1].strip(), f"{name}: no source"


def test_population_draws_vary_between_participants_and_distraction_slows_them():
    population = load_population()
    rng = np.random.default_rng(3)
    calm = [population.sample(rng) for _ in range(40)]
    busy = [population.sample(rng, distracted=True) for _ in range(40)]
    assert np.std([p.comfort_mpd for p in calm]) > 0.02
    assert abs(np.mean([p.speed for p in calm]) - population.median["speed"]) < 0.05
    assert abs(np.mean([p.speed for p in busy]) - population.distraction["speed"]) < 0.05
    assert population.distraction["speed"] < population.median["speed"]
    assert np.mean([p.attention for p in busy]) > 1.5 * np.mean([p.attention for p in calm])
    assert all(p.glance_interval > 0 for p in busy) and all(p.glance_interval == 0 for p in calm)


def test_population_refuses_unknown_or_out_of_range_medians():
    with pytest.raises(ValueError, match="median.comfort_mpd"):
        Population(median={"comfort_mpd": 9.0})
    with pytest.raises(ValueError, match="unknown parameter"):
        Population(median={"bravery": 1.0})
