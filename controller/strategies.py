"""The five strategies of the paper: one solver, differing only in the intent set and how g* is chosen.

GL  intents = the two robot goals (hallway endpoints); g* = the current destination.
PL  intents = left/right lane subgoals at the destination end; g* from a seeded sequence balanced
    left/right across the trial, fixed for each encounter.
DPL intents as PL; g* re-chosen every tick as the lane the human is *less* likely to take, inferred with
    the same Bayesian model applied to the human's trajectory (traversal start -> CV prediction at the
    horizon) over left/right subgoals at the human's destination end, with hysteresis.
SM  intents = the passing sides; g* = the emerging side, the sign of the robot-human angular momentum.
NL  no legibility term.
World lanes: "left" = x < 0, "right" = x > 0 (DESIGN.md).
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from controller.belief import point_belief
from controller.config import LegibilityConfig
from controller.critics import pair_momentum
from controller.hallway import Hallway
from controller.types import HumanState, RobotState
from controller.validation import check_choice

LANES = ("left", "right")


@dataclass
class Scene:
    """What a strategy may look at when it chooses its intent for this tick."""

    robot: RobotState
    humans: tuple[HumanState, ...]
    hallway: Hallway
    dest_end: int
    traversal: int
    robot_start: tuple[float, float]
    human_starts: dict[str, tuple[float, float]]
    prediction_time: float
    inattention: float

    @cached_property
    def encounter(self) -> HumanState | None:
        """The nearest human ahead of the robot along the hallway (the one this traversal meets head-on)."""
        robot, ahead_of = self.robot, -self.hallway.combined_radius
        ahead = [h for h in self.humans if (h.y - robot.y) * self.dest_end > ahead_of]
        if not ahead:
            return None
        return min(ahead, key=lambda h: math.hypot(h.x - robot.x, h.y - robot.y))


@dataclass
class IntentChoice:
    """A strategy's decision for one tick; ``side``/``side_weight`` are per human, for Social Momentum."""

    names: tuple[str, ...] = ()
    positions: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    g_star: int | None = None
    belief: np.ndarray = field(default_factory=lambda: np.zeros(0))
    lane: str | None = None
    side: np.ndarray | None = None
    side_weight: np.ndarray | None = None


def lane_of_side(side: int, dest_end: int) -> str:
    """World lane of a robot passing on its right (+1) or left (-1) while heading toward ``dest_end``."""
    return "right" if side * dest_end > 0 else "left"


def observer_belief(scene: Scene, positions: np.ndarray) -> np.ndarray:
    """The pedestrian's current belief over the robot's intents, from s_a to the robot's position now."""
    now = (scene.robot.x, scene.robot.y)
    return np.array(point_belief(scene.robot_start, now, positions.tolist(), scene.inattention))


class Strategy:
    """Base: no intents, no legibility term (this is NL)."""

    name = "NL"
    critic: str | None = None

    def __init__(self, traversals: int, seed: int, hysteresis: float = 0.05) -> None:
        self.traversals = traversals
        self.seed = seed
        self.hysteresis = hysteresis

    @classmethod
    def from_config(cls, traversals: int, seed: int, legibility: LegibilityConfig) -> Strategy:
        """The strategy with the settings it reads from the legibility section of the configuration."""
        return cls(traversals, seed, legibility.dpl_hysteresis)

    def begin_traversal(self, scene: Scene) -> None:
        """Called once when a traversal starts."""

    def choose(self, scene: Scene) -> IntentChoice:
        return IntentChoice()


class GoalLegibility(Strategy):
    name = "GL"
    critic = "intent"

    def choose(self, scene: Scene) -> IntentChoice:
        positions = np.array([scene.hallway.robot_goal(-1), scene.hallway.robot_goal(1)])
        g_star = 0 if scene.dest_end < 0 else 1
        return IntentChoice(("-y end", "+y end"), positions, g_star, observer_belief(scene, positions))


def balanced_lanes(traversals: int, seed: int) -> list[int]:
    """Lane index per encounter, half left and half right (odd counts: one extra drawn), shuffled by seed."""
    rng = random.Random(seed)
    lanes = [0, 1] * (traversals // 2)
    if traversals % 2:
        lanes.append(rng.randrange(2))
    rng.shuffle(lanes)
    return lanes


class PassingSideLegibility(Strategy):
    name = "PL"
    critic = "intent"

    def __init__(self, traversals: int, seed: int, hysteresis: float = 0.05) -> None:
        super().__init__(traversals, seed, hysteresis)
        self.sequence = balanced_lanes(traversals, seed)

    def current_lane(self, scene: Scene) -> int:
        return self.sequence[(max(scene.traversal, 1) - 1) % len(self.sequence)]

    def choose(self, scene: Scene) -> IntentChoice:
        positions = np.array(scene.hallway.lane_subgoals(scene.dest_end))
        g_star = self.current_lane(scene)
        return IntentChoice(LANES, positions, g_star, observer_belief(scene, positions), LANES[g_star])


class DynamicPassingSideLegibility(PassingSideLegibility):
    name = "DPL"

    def __init__(self, traversals: int, seed: int, hysteresis: float = 0.05) -> None:
        super().__init__(traversals, seed, hysteresis)
        self.lane: int | None = None
        self.human_belief = np.full(2, 0.5)

    def begin_traversal(self, scene: Scene) -> None:
        keep_right = lane_of_side(1, scene.dest_end)
        self.lane = LANES.index(keep_right)
        self.human_belief = np.full(2, 0.5)

    def current_lane(self, scene: Scene) -> int:
        if self.lane is None:
            self.begin_traversal(scene)
        human = scene.encounter
        if human is not None:
            self.human_belief = self.human_lane_belief(scene, human)
            # The robot takes the lane the human is less likely to take; switch only past the hysteresis.
            other = 1 - self.lane
            if self.human_belief[self.lane] > self.human_belief[other] + self.hysteresis:
                self.lane = other
        return self.lane

    @staticmethod
    def human_lane_belief(scene: Scene, human: HumanState) -> np.ndarray:
        """P(human heads to the left / right lane subgoal at its destination end), from its CV prediction."""
        y = -scene.dest_end * scene.hallway.human_station_y
        goals = [(-scene.hallway.lane_offset, y), (scene.hallway.lane_offset, y)]
        start = scene.human_starts.get(human.id, (human.x, human.y))
        t = scene.prediction_time
        predicted = (human.x + human.vx * t, human.y + human.vy * t)
        return np.array(point_belief(start, predicted, goals, scene.inattention))


class SocialMomentum(Strategy):
    """g* is the emerging passing side per human; humans weighted by 1/distance inside the field of view."""

    name = "SM"
    critic = "social_momentum"

    def __init__(
        self,
        traversals: int,
        seed: int,
        hysteresis: float = 0.05,
        field_of_view: float = math.radians(120.0),
        view_range: float = 5.0,
        undecided: float = 0.02,
    ) -> None:
        super().__init__(traversals, seed, hysteresis)
        self.field_of_view = field_of_view
        self.view_range = view_range
        self.undecided = undecided
        self.memory: dict[str, float] = {}

    @classmethod
    def from_config(cls, traversals: int, seed: int, legibility: LegibilityConfig) -> SocialMomentum:
        return cls(
            traversals,
            seed,
            legibility.dpl_hysteresis,
            field_of_view=math.radians(legibility.sm_field_of_view_deg),
            view_range=legibility.sm_range,
        )

    def begin_traversal(self, scene: Scene) -> None:
        self.memory.clear()

    def choose(self, scene: Scene) -> IntentChoice:
        robot = scene.robot
        sides, weights = [], []
        rvx, rvy = robot.v * math.cos(robot.yaw), robot.v * math.sin(robot.yaw)
        for human in scene.humans:
            dx, dy = robot.x - human.x, robot.y - human.y
            distance = math.hypot(dx, dy)
            bearing = math.atan2(-dy, -dx) - robot.yaw
            bearing = math.atan2(math.sin(bearing), math.cos(bearing))
            visible = distance <= self.view_range and abs(bearing) <= self.field_of_view
            weights.append(1.0 / max(distance, 1e-3) if visible else 0.0)
            momentum = pair_momentum(dx, dy, rvx - human.vx, rvy - human.vy)
            if abs(momentum) > self.undecided:
                self.memory[human.id] = math.copysign(1.0, momentum)
            sides.append(self.memory.get(human.id, 0.0))
        # A few humans, so plain Python picks the lead one; the arrays are for the record and the critic.
        side_arr, weight_arr = np.array(sides), np.array(weights)
        lead = max(range(len(weights)), key=weights.__getitem__) if weights and max(weights) > 0 else None
        lead_side = sides[lead] if lead is not None else 0.0
        if lead_side == 0.0:
            return IntentChoice(LANES, _NO_POSITIONS, None, np.array((0.5, 0.5)), None, side_arr, weight_arr)
        g_star = 1 if lead_side > 0 else 0
        belief = np.array((0.0, 1.0) if g_star else (1.0, 0.0))
        return IntentChoice(
            LANES, _NO_POSITIONS, g_star, belief, lane_of_side(int(lead_side), scene.dest_end), side_arr, weight_arr
        )


_NO_POSITIONS = np.zeros((0, 2))


# The strategy table, in the paper's order: every name, its validation and its construction come from it.
STRATEGY_CLASSES: dict[str, type[Strategy]] = {
    cls.name: cls
    for cls in (GoalLegibility, PassingSideLegibility, DynamicPassingSideLegibility, SocialMomentum, Strategy)
}
STRATEGIES: tuple[str, ...] = tuple(STRATEGY_CLASSES)


def make_strategy(name: str, traversals: int, seed: int, legibility: LegibilityConfig) -> Strategy:
    check_choice("strategy", name, STRATEGIES)
    return STRATEGY_CLASSES[name].from_config(traversals, seed, legibility)
