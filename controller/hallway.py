"""The hallway the study runs in: walls, robot goals and human stations.

World frame (DESIGN.md): the hallway axis is +y, x is lateral, the origin is the hallway centre.
The robot's goals sit closer to the centre than the human stations because the robot (0.33 m/s) is
slower than a walking person, so both reach their ends in comparable time (paper, Study 1 set-up).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from controller.validation import check_fields, ranged


@dataclass(frozen=True)
class Hallway:
    """A straight hallway of ``width`` (x) by ``length`` (y) centred on the origin.

    Args:
        width: wall-to-wall distance in metres (paper: 2.0).
        length: end-to-end distance in metres (paper: 5.8).
        robot_goal_y: the robot's two goals are at (0, -robot_goal_y) and (0, +robot_goal_y).
        human_station_y: the two human stations (easels) are at (0, -human_station_y), (0, +human_station_y).
        robot_radius: disc radius used for clearance (Stretch 2 footprint, 0.2 m).
        human_radius: disc radius of a person (0.25 m).
        lane_offset: lateral offset of the passing-side subgoals from the centreline.
    """

    width: float = ranged(2.0, 0.0, math.inf, low_open=True)
    length: float = ranged(5.8, 0.0, math.inf, low_open=True)
    robot_goal_y: float = ranged(1.5, 0.0, math.inf, low_open=True)
    human_station_y: float = ranged(2.5, 0.0, math.inf, low_open=True)
    robot_radius: float = ranged(0.2, 0.0, math.inf, low_open=True)
    human_radius: float = ranged(0.25, 0.0, math.inf, low_open=True)
    lane_offset: float = 0.5

    def __post_init__(self) -> None:
        check_fields(self)
        half_w, half_l = self.width / 2.0, self.length / 2.0
        if self.robot_radius >= half_w:
            raise ValueError(f"robot_radius must be < width/2 = {half_w}, got {self.robot_radius}")
        if self.human_radius >= half_w:
            raise ValueError(f"human_radius must be < width/2 = {half_w}, got {self.human_radius}")
        if not self.robot_goal_y + self.robot_radius <= half_l:
            raise ValueError(
                f"robot_goal_y must be in (0, {half_l - self.robot_radius}] so the robot fits, got {self.robot_goal_y}"
            )
        if not self.human_station_y + self.human_radius <= half_l:
            raise ValueError(
                f"human_station_y must be in (0, {half_l - self.human_radius}], got {self.human_station_y}"
            )
        if not 0.0 <= self.lane_offset <= half_w - self.robot_radius:
            raise ValueError(f"lane_offset must be in [0, {half_w - self.robot_radius}], got {self.lane_offset}")

    @property
    def combined_radius(self) -> float:
        """Centre-to-centre distance at which robot and human touch."""
        return self.robot_radius + self.human_radius

    @property
    def half_width(self) -> float:
        return self.width / 2.0

    @property
    def half_length(self) -> float:
        return self.length / 2.0

    def robot_goal(self, end: int) -> tuple[float, float]:
        """Robot goal at the +y end (``end`` = +1) or the -y end (``end`` = -1)."""
        return (0.0, _end_sign(end) * self.robot_goal_y)

    def human_station(self, end: int) -> tuple[float, float]:
        """Human station at the +y end (``end`` = +1) or the -y end (``end`` = -1)."""
        return (0.0, _end_sign(end) * self.human_station_y)

    def lane_subgoals(self, end: int) -> tuple[tuple[float, float], tuple[float, float]]:
        """The (left lane x<0, right lane x>0) passing-side subgoals at the robot goal of ``end``."""
        y = _end_sign(end) * self.robot_goal_y
        return ((-self.lane_offset, y), (self.lane_offset, y))

    def wall_clearance(self, x: float, y: float, radius: float) -> float:
        """Signed gap between a disc at (x, y) and the nearest wall (negative = overlapping)."""
        return min(self.half_width - abs(x), self.half_length - abs(y)) - radius

    def contains(self, x: float, y: float, radius: float = 0.0) -> bool:
        return self.wall_clearance(x, y, radius) >= 0.0

    def to_dict(self) -> dict[str, float]:
        return asdict(self)


def _end_sign(end: int) -> int:
    if end not in (-1, 1):
        raise ValueError(f"end must be -1 or +1, got {end!r}")
    return end


PAPER_HALLWAY = Hallway()
