"""The paper profile in closed loop: six traversals in the simulated hallway, and a walker who does not react."""

import math

import pytest

from controller import PAPER_HALLWAY, STRATEGIES, make_controller
from controller.links.base import RobotLink, SimClock
from controller.runner import COMPLETED, Runner, RunnerConfig
from controller.simulate import simulate
from controller.types import Command, HumanState, Observation, RobotState
from tests.controller.seeded_runs import assert_reproducible, recorded


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_every_paper_strategy_completes_six_traversals_without_contact(strategy):
    frames = []
    trial = simulate(strategy, traversals=6, seed=1, profile="paper", subscribers=[frames.append])
    assert trial.result.status == COMPLETED, trial.result.reason
    kinds = [e.kind for f in frames for e in f.events]
    assert kinds.count("traversal_end") == 6 and "contact" not in kinds
    world = trial.link.world  # ground truth at the 120 Hz physics rate
    assert world.min_separation > PAPER_HALLWAY.combined_radius
    assert world.min_wall_clearance >= 0.0
    assert trial.header["controller"]["profile"] == "paper"
    assert set(trial.header["controller"]["terms"]) >= {"obstacles"}


class StandingWalker(RobotLink):
    """A robot integrated from the commands it is sent, and one person who ignores it: on go they walk
    down the centreline at 1.1 m/s from the far station and stop in the middle of the hallway."""

    HZ = 120.0

    def __init__(self, stop_y: float = 0.0) -> None:
        super().__init__()
        self._clock = SimClock()
        self.robot = RobotState(*PAPER_HALLWAY.robot_goal(-1), math.pi / 2)
        self.human = (0.0, PAPER_HALLWAY.human_station_y)
        self.stop_y = stop_y
        self.walking = False
        self.command = Command.zero()
        self.t = 0.0
        self.min_separation = math.inf

    @property
    def clock(self):
        return self._clock

    def _on_go(self) -> None:
        self.walking = True

    def _advance(self) -> None:
        dt = 1.0 / self.HZ
        while self.t + dt <= self._clock.now() + 1e-12:
            r, (v, w) = self.robot, (self.command.v, self.command.omega)
            yaw = r.yaw + w * dt
            x = r.x + v * dt * math.cos(r.yaw + 0.5 * w * dt)
            y = r.y + v * dt * math.sin(r.yaw + 0.5 * w * dt)
            self.robot = RobotState(x, y, yaw, v, w)
            hx, hy = self.human
            if self.walking and hy > self.stop_y:
                self.human = (hx, max(self.stop_y, hy - 1.1 * dt))
            self.t += dt
            self.min_separation = min(self.min_separation, math.dist((x, y), self.human))

    def read(self) -> Observation:
        self._advance()
        moving = self.walking and self.human[1] > self.stop_y
        person = HumanState("human_1", *self.human, -math.pi / 2, 0.0, -1.1 if moving else 0.0)
        return Observation(self._clock.now(), self.robot, (person,))

    def send(self, command: Command) -> None:
        self._advance()
        self.command = command


def _walker_trial(strategy: str, guard_horizon: float = 0.5):
    link = StandingWalker()
    controller = make_controller(strategy, profile="paper", traversals=1, seed=1)
    runner = Runner(controller, link, RunnerConfig(auto_go=True, max_duration=12.0, guard_horizon=guard_horizon))
    frames = []
    runner.subscribe(frames.append)
    runner.run()
    return link, [e for f in frames for e in f.events if e.kind == "separation_guard"]


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_the_guards_keep_every_paper_strategy_short_of_a_walker_who_does_not_react(strategy):
    """GL has no human term and NL's is weak: both head for the person standing in the middle and the
    runner's separation guard stops them; PL, DPL and SM steer around on their own."""
    link, guarded = _walker_trial(strategy)
    assert link.min_separation > PAPER_HALLWAY.combined_radius
    if strategy in ("GL", "NL"):
        assert guarded, "the guard never had to act"
        assert min(e.payload["predicted_separation"] for e in guarded) < PAPER_HALLWAY.combined_radius


def test_without_the_guards_look_ahead_the_published_gl_reaches_contact_distance():
    link, _ = _walker_trial("GL", guard_horizon=0.0)
    assert link.min_separation < PAPER_HALLWAY.combined_radius + 0.01


def test_the_paper_profile_is_reproducible_from_its_seed():
    assert_reproducible(lambda seed: recorded("DPL", traversals=1, seed=seed, profile="paper"), 3, 4, more_than=100)
