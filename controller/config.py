"""Typed controller configuration with the paper's values as defaults and range checks.

Every trial stores ``ControllerConfig.to_dict()``, so a recorded run can be re-created exactly.
Critic parameters live with their critic (``controller.critics``); this module holds the solver,
the robot's limits, the mission and the legibility model shared by the strategies, and the settings
of the "paper" profile (``PublishedConfig``, the published implementation's gating and geometry).
Which profile a controller runs is ``ControllerConfig.profile``; ``controller.profiles`` holds each
profile's defaults.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields, replace
from typing import Any

from controller.validation import check_choice, check_fields, check_range, ranged

PROFILES = ("paper", "tuned")
# "elapsed": shift the mean by the time since the last solve; "step": one whole step per solve,
# the last control repeated from the command just sent (pytorch-mppi's shift with u_init = last action).
WARM_STARTS = ("elapsed", "step")
# "zero": the first mean is all zeros; "noise": one draw of the sampling noise (pytorch-mppi's default).
INITIAL_MEANS = ("zero", "noise")


@dataclass(frozen=True)
class MPPIConfig:
    """Sampling solver settings (paper: 250 samples, 10 steps of 0.3 s, 20 Hz loop).

    ``control_cost`` adds MPPI's control cost temperature * sum_k u_k^T Sigma^-1 eps_k of each sample's
    (clamped) noise eps around the mean u, as pytorch-mppi does (Williams et al. 2017, eq. 13).
    """

    samples: int = ranged(250, 2, 100_000)
    horizon: int = ranged(10, 1, 1_000)
    dt: float = ranged(0.3, 0.0, 5.0, low_open=True)
    rate_hz: float = ranged(20.0, 0.0, 1_000.0, low_open=True)
    temperature: float = ranged(1.0, 0.0, 1e9, low_open=True)
    noise_v: float = ranged(0.12, 0.0, 10.0)
    noise_omega: float = ranged(0.8, 0.0, 100.0)
    nominal_sample: bool = True
    seed: int = ranged(0, 0, 2**63 - 1)
    top_n: int = 10
    warm_start: str = "elapsed"
    initial_mean: str = "zero"
    control_cost: bool = False

    def __post_init__(self) -> None:
        check_fields(self, "mppi.")
        check_range("mppi.top_n", self.top_n, 0, self.samples)
        if not isinstance(self.samples, int) or not isinstance(self.horizon, int):
            raise ValueError("mppi.samples and mppi.horizon must be integers")
        check_choice("mppi.warm_start", self.warm_start, WARM_STARTS)
        check_choice("mppi.initial_mean", self.initial_mean, INITIAL_MEANS)
        for name in ("nominal_sample", "control_cost"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"mppi.{name} must be true or false, got {getattr(self, name)!r}")


@dataclass(frozen=True)
class Limits:
    """Differential-drive limits (Stretch 2 as run in the paper): v in [v_min, v_max], |omega| <= omega_max."""

    v_min: float = 0.0
    v_max: float = ranged(0.33, 0.0, 3.0, low_open=True)
    omega_max: float = ranged(1.5, 0.0, 10.0, low_open=True)

    def __post_init__(self) -> None:
        check_fields(self, "limits.")
        check_range("limits.v_min", self.v_min, -self.v_max, self.v_max)


@dataclass(frozen=True)
class MissionConfig:
    """Traversal mission: cycle between the two robot goals, turn around, wait for go."""

    traversals: int = ranged(6, 1, 1_000)
    arrival_radius: float = ranged(0.5, 0.0, 5.0, low_open=True)
    turn_gain: float = ranged(2.0, 0.0, 100.0, low_open=True)
    turn_tolerance: float = ranged(0.1, 0.0, math.pi, low_open=True)
    start_end: int = -1

    def __post_init__(self) -> None:
        check_fields(self, "mission.")
        if self.start_end not in (-1, 1):
            raise ValueError(f"mission.start_end must be -1 or +1, got {self.start_end!r}")


@dataclass(frozen=True)
class LegibilityConfig:
    """The composite cost J = a_F J_F + a_L J_L and the intent model (paper, Table "Selected parameters")."""

    a_functional: float = ranged(1.0, 0.0, 1e6)
    a_legibility: float = ranged(1.0, 0.0, 1e6)
    inattention: float = ranged(1.0, 0.0, math.inf, low_open=True)
    dpl_hysteresis: float = ranged(0.05, 0.0, 1.0)
    sm_field_of_view_deg: float = ranged(120.0, 0.0, 180.0, low_open=True)
    sm_range: float = ranged(5.0, 0.0, 100.0, low_open=True)

    def __post_init__(self) -> None:
        check_fields(self, "legibility.")


Polygon = tuple[tuple[float, float], ...]

# The published configuration's static obstacles: the two side walls of a 1.4 m free corridor, 4 m long
# (fluentrobotics/Legible_MPPI, src/example_config.py and the STATIC_OBSTACLES of its study config).
PUBLISHED_OBSTACLES: tuple[Polygon, ...] = (
    ((-0.7, -2.0), (-2.0, -2.0), (-2.0, 2.0), (-0.7, 2.0)),
    ((0.7, -2.0), (2.0, -2.0), (2.0, 2.0), (0.7, 2.0)),
)


@dataclass(frozen=True)
class PublishedConfig:
    """What the "paper" profile takes from the published implementation besides its cost weights.

    Humans interact when closer than ``interaction_distance`` and within ``interaction_half_angle_deg``
    of the heading; the legibility history holds ``history_length`` past states per sample; PL and DPL
    place their side subgoals ``pl_offset`` / ``dpl_offset`` to either side (x) of the destination;
    ``obstacles`` are polygons the robot's centre must stay out of.
    Source: fluentrobotics/Legible_MPPI ``src/config.py``,
    ``pl_mppi.py``, ``legibility_mppi.py``.
    """

    interaction_distance: float = ranged(5.0, 0.0, 100.0, low_open=True)
    interaction_half_angle_deg: float = ranged(120.0, 0.0, 180.0)
    history_length: int = ranged(5, 1, 1_000)
    pl_offset: float = ranged(0.15, 0.0, 10.0)
    dpl_offset: float = ranged(0.2, 0.0, 10.0)
    obstacles: tuple[Polygon, ...] = PUBLISHED_OBSTACLES

    def __post_init__(self) -> None:
        check_fields(self, "published.")
        if not isinstance(self.history_length, int):
            raise ValueError(f"published.history_length must be an integer, got {self.history_length!r}")
        polygons = tuple(tuple(tuple(float(c) for c in vertex) for vertex in poly) for poly in self.obstacles)
        for poly in polygons:
            if len(poly) < 3 or any(len(v) != 2 or not all(math.isfinite(c) for c in v) for v in poly):
                raise ValueError(f"published.obstacles must be polygons of >= 3 finite (x, y) vertices, got {poly!r}")
        object.__setattr__(self, "obstacles", polygons)


_SECTIONS = {
    "mppi": MPPIConfig,
    "limits": Limits,
    "mission": MissionConfig,
    "legibility": LegibilityConfig,
    "published": PublishedConfig,
}


@dataclass(frozen=True)
class ControllerConfig:
    """All settings of one controller. ``critics`` maps critic name to its parameter overrides."""

    strategy: str = "NL"
    profile: str = "tuned"
    mppi: MPPIConfig = field(default_factory=MPPIConfig)
    limits: Limits = field(default_factory=Limits)
    mission: MissionConfig = field(default_factory=MissionConfig)
    legibility: LegibilityConfig = field(default_factory=LegibilityConfig)
    published: PublishedConfig = field(default_factory=PublishedConfig)
    critics: dict[str, dict[str, float]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        check_choice("controller.profile", self.profile, PROFILES)

    def with_overrides(self, **overrides: Any) -> ControllerConfig:
        """Apply flat overrides such as ``samples=2000`` or ``inattention=4.0``; unknown names raise."""
        per_section: dict[str, dict[str, Any]] = {name: {} for name in _SECTIONS}
        critics = {name: dict(params) for name, params in self.critics.items()}
        for key, value in overrides.items():
            if key == "profile":
                raise ValueError("profile is chosen when the configuration is made (make_controller(profile=...))")
            if key == "critics":
                for critic, params in value.items():
                    critics.setdefault(critic, {}).update(params)
                continue
            section = _FIELD_SECTION.get(key)
            if section is None:
                raise ValueError(f"unknown controller setting {key!r}; allowed: {sorted(_FIELD_SECTION)}")
            per_section[section][key] = value
        changed = {name: replace(getattr(self, name), **values) for name, values in per_section.items() if values}
        return replace(self, critics=critics, **changed)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


_FIELD_SECTION = {f.name: section for section, cls in _SECTIONS.items() for f in fields(cls)}
