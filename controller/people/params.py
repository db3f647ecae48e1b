"""One simulated participant's parameters, each with its plausible range and where that range comes from.

The ranges are enforced (a value outside raises ``ValueError`` naming the field) and documented in
``docs/people.md``; :data:`RANGES` is the single table both read.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields

from controller.validation import check_range

ATTENTIVE_SPEED = 1.11
"""Mean walking speed without distraction (paper, Study 2: 1.11 ± 0.01 m/s)."""
DISTRACTED_SPEED = 0.96
"""Mean walking speed under the listening task (paper, Study 2: 0.960 ± 0.02 m/s)."""

RANGES: dict[str, tuple[float, float]] = {
    "speed": (0.6, 1.6),
    "reaction_delay": (0.1, 2.0),
    "perception_delay": (0.0, 0.8),
    "position_noise": (0.0, 0.15),
    "velocity_noise": (0.0, 0.3),
    "attention": (0.05, 10.0),
    "evidence_scale": (0.05, 1.0),
    "side_hazard": (0.0, 2.0),
    "keep_right": (0.5, 0.95),
    "commit_confidence": (0.55, 0.995),
    "comfort_mpd": (0.5, 1.5),
    "urgency_time": (0.3, 4.0),
    "horizon": (2.0, 10.0),
    "adapt_time": (0.2, 2.0),
    "slow_down": (0.0, 0.6),
    "max_lateral_accel": (0.3, 3.0),
    "max_accel": (0.3, 3.0),
    "max_lateral_speed": (0.2, 1.0),
    "wander": (0.0, 0.15),
    "sway": (0.0, 0.06),
    "stride_length": (0.8, 1.8),
    "dwell": (0.0, 30.0),
    "glance_interval": (0.0, 10.0),
    "glance_duration": (0.05, 3.0),
}
"""Allowed range of every numeric parameter (the documented plausible range; see docs/people.md)."""


@dataclass(frozen=True)
class PersonParams:
    """How one simulated person walks, watches the robot and keeps clear of it (SI units).

    Args:
        speed: preferred walking speed (paper Study 2: 1.11 m/s attentive, 0.96 m/s distracted).
        reaction_delay: go signal to setting off.
        perception_delay: age of what the person acts on (visuo-motor delay).
        position_noise, velocity_noise: standard deviation of the perceived robot position and velocity.
        attention: lambda_h, the inattention of the side inference; evidence is divided by it.
        evidence_scale: lateral distance (m) that counts as one unit of side evidence.
        side_hazard: rate (1/s) at which the person expects the robot to change sides (the filter forgets).
        keep_right: prior that an oncoming walker keeps to its own right (the passing convention).
        commit_confidence: posterior on one side at which the person commits to pass on the other.
        comfort_mpd: personal threshold of minimal predicted distance (centre to centre) below which the
            person adapts its velocity (Olivier et al. 2012).
        urgency_time: predicted time to closest approach below which an undecided person must pick a side.
        horizon: predicted time to closest approach within which the MPD is regulated at all.
        adapt_time: time over which the person plans to restore its comfort MPD.
        slow_down: share of the preferred speed given up while undecided and in conflict.
        max_lateral_accel, max_accel: bounds on lateral and longitudinal acceleration.
        max_lateral_speed: bound on the sidestep speed.
        wander: standard deviation (m) of the slow lateral wander of the walking line.
        sway: amplitude (m) of the tracked trunk's side-to-side swing, once per stride, about the line.
        stride_length: distance walked per stride (two steps), the period of the sway.
        dwell: time at an easel placing the sticker before turning around.
        glance_interval: mean time between glances at the robot when distracted (0 = continuous attention).
        glance_duration: how long each glance lasts.
        distracted: walks under the distraction task.
    """

    speed: float = ATTENTIVE_SPEED
    reaction_delay: float = 0.5
    perception_delay: float = 0.25
    position_noise: float = 0.03
    velocity_noise: float = 0.05
    attention: float = 1.0
    evidence_scale: float = 0.25
    side_hazard: float = 0.3
    keep_right: float = 0.69
    commit_confidence: float = 0.85
    comfort_mpd: float = 0.9
    urgency_time: float = 2.0
    horizon: float = 5.0
    adapt_time: float = 0.8
    slow_down: float = 0.15
    max_lateral_accel: float = 1.2
    max_accel: float = 1.2
    max_lateral_speed: float = 0.6
    wander: float = 0.03
    sway: float = 0.025
    stride_length: float = 1.3
    dwell: float = 1.5
    glance_interval: float = 0.0
    glance_duration: float = 0.4
    distracted: bool = False

    def __post_init__(self) -> None:
        for f in fields(self):
            if f.name not in RANGES:
                continue
            check_range(f.name, getattr(self, f.name), *RANGES[f.name])
        if not isinstance(self.distracted, bool):
            raise ValueError(f"distracted must be true or false, got {self.distracted!r}")

    def to_dict(self) -> dict:
        return asdict(self)
