"""The population simulated participants are drawn from, and its versioned presets.

A :class:`Population` holds, per parameter of :class:`~controller.people.params.PersonParams`, a median
and a between-participant spread (log-normal for the positive scales, normal for speed and the
convention prior), plus the distraction manipulation of the paper's Study 2 (slower walking, glances,
larger lambda_h). Presets live as JSON in ``controller/people/presets/population-vN.json``; the simulator
draws from the newest one unless told otherwise. ``hallway calibrate`` writes new versions.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from controller.people.params import ATTENTIVE_SPEED, DISTRACTED_SPEED, RANGES, PersonParams
from controller.validation import check_range

PRESET_DIR = Path(__file__).resolve().parent / "presets"
_PRESET_NAME = re.compile(r"^population-v(\d+)\.json$")

NORMAL_PARAMS = ("speed", "keep_right")
"""Parameters drawn from a normal distribution (spread = standard deviation); the rest are log-normal
(spread = standard deviation of the log)."""

DISTRACTION_KEYS = {
    "speed": (0.6, 1.6),
    "attention_factor": (1.0, 20.0),
    "glance_interval": (0.2, 10.0),
    "glance_duration": (0.05, 3.0),
    "reaction_delay_add": (0.0, 1.0),
}
"""What distraction changes: the mean walking speed, a factor on lambda_h, glances, a later start."""
ROBOT_LAG_RANGE = (0.0, 0.6)
"""s: from an ideal base to a sluggish one (a first-order response reaching 63 % of a command in 0.6 s)."""


def _frozen(mapping: Mapping[str, float]) -> Mapping[str, float]:
    return MappingProxyType({k: float(v) for k, v in mapping.items()})


@dataclass(frozen=True)
class Population:
    """Medians and spreads of the participants' parameters, and the distraction manipulation."""

    version: str = "v0"
    median: Mapping[str, float] = field(default_factory=dict)
    spread: Mapping[str, float] = field(default_factory=dict)
    distraction: Mapping[str, float] = field(default_factory=dict)
    speed_spread: float = 0.07
    robot_lag: float = 0.0
    """Velocity-response lag (s) of the simulated base these people were fitted with: the fit's one robot-side
    parameter, since an ideal base turns aside sooner than any real one (``SimConfig.actuation_lag``)."""

    def __post_init__(self) -> None:
        check_range("robot_lag", self.robot_lag, *ROBOT_LAG_RANGE)
        defaults = PersonParams()
        median = {name: getattr(defaults, name) for name in RANGES} | dict(self.median)
        for name, value in median.items():
            if name not in RANGES:
                raise ValueError(f"median: unknown parameter {name!r}; allowed: {sorted(RANGES)}")
            check_range(f"median.{name}", value, *RANGES[name])
        for name, value in self.spread.items():
            if name not in RANGES or not 0.0 <= float(value) <= 2.0:
                raise ValueError(f"spread.{name} must name a parameter and lie in [0, 2], got {value!r}")
        distraction = {
            "speed": DISTRACTED_SPEED,
            "attention_factor": 3.0,
            "glance_interval": 1.4,
            "glance_duration": 0.4,
            "reaction_delay_add": 0.2,
        } | dict(self.distraction)
        for name, value in distraction.items():
            if name not in DISTRACTION_KEYS:
                raise ValueError(f"distraction: unknown key {name!r}; allowed: {sorted(DISTRACTION_KEYS)}")
            check_range(f"distraction.{name}", value, *DISTRACTION_KEYS[name])
        object.__setattr__(self, "median", _frozen(median))
        object.__setattr__(self, "spread", _frozen(self.spread))
        object.__setattr__(self, "distraction", _frozen(distraction))

    def with_median(self, **values: float) -> Population:
        return replace(self, median={**self.median, **values})

    def sample(self, rng: np.random.Generator, *, distracted: bool = False) -> PersonParams:
        """One participant, drawn with ``rng``; distracted participants get Study 2's manipulation."""
        own, listening = self._draw(rng, distracted)
        return listening if listening is not None else own

    def sample_listening(self, rng: np.random.Generator) -> tuple[PersonParams, PersonParams]:
        """One participant at the distraction level, from one draw: (as they walk when no passage plays,
        as they walk while it plays). ``rng`` is used exactly as ``sample(rng, distracted=True)`` uses it."""
        own, listening = self._draw(rng, True)
        assert listening is not None
        return own, listening

    def _draw(self, rng: np.random.Generator, distracted: bool) -> tuple[PersonParams, PersonParams | None]:
        values: dict[str, Any] = {}
        speed_z = 0.0
        for name in RANGES:
            low, high = RANGES[name]
            centre = self.median[name]
            sd = self.spread.get(name, 0.0)
            if name == "speed":
                speed_z = float(rng.standard_normal())
                value = centre + self.speed_spread * speed_z
            elif name in NORMAL_PARAMS:
                value = centre + sd * float(rng.standard_normal())
            elif centre > 0.0:
                value = centre * math.exp(sd * float(rng.standard_normal()))
            else:
                value = centre
            values[name] = min(high, max(low, value))
        own = PersonParams(**{**values, "glance_interval": 0.0}, distracted=False)
        if not distracted:
            return own, None
        d = self.distraction
        low, high = RANGES["speed"]
        values["speed"] = min(high, max(low, d["speed"] + self.speed_spread * speed_z))
        values["attention"] = min(RANGES["attention"][1], values["attention"] * d["attention_factor"])
        values["glance_interval"] = d["glance_interval"] * math.exp(0.2 * float(rng.standard_normal()))
        values["glance_duration"] = d["glance_duration"]
        later = values["reaction_delay"] + d["reaction_delay_add"]
        values["reaction_delay"] = min(RANGES["reaction_delay"][1], later)
        return own, PersonParams(**values, distracted=True)

    def to_dict(self) -> dict:
        return {
            "version": self.version,
            "median": dict(self.median),
            "spread": dict(self.spread),
            "distraction": dict(self.distraction),
            "speed_spread": self.speed_spread,
            "robot_lag": self.robot_lag,
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Population:
        return cls(
            version=str(data["version"]),
            median=data.get("median", {}),
            spread=data.get("spread", {}),
            distraction=data.get("distraction", {}),
            speed_spread=float(data.get("speed_spread", 0.07)),
            robot_lag=float(data.get("robot_lag", 0.0)),
        )


PRIOR = Population(
    version="v0",
    median={"speed": ATTENTIVE_SPEED},
    spread={
        "reaction_delay": 0.3,
        "perception_delay": 0.2,
        "attention": 0.4,
        "keep_right": 0.08,
        "commit_confidence": 0.03,
        "comfort_mpd": 0.12,
        "urgency_time": 0.25,
        "adapt_time": 0.25,
        "max_lateral_accel": 0.2,
        "wander": 0.3,
        "dwell": 0.2,
    },
)
"""The literature prior, before calibration (docs/people.md)."""


def preset_versions(directory: Path = PRESET_DIR) -> list[int]:
    return sorted(int(m.group(1)) for p in directory.glob("population-v*.json") if (m := _PRESET_NAME.match(p.name)))


def load_population(version: str | None = None, directory: Path = PRESET_DIR) -> Population:
    """The stored preset ``version`` ("v3"), or the newest one; the literature prior if none is stored."""
    versions = preset_versions(directory)
    if version is None:
        if not versions:
            return PRIOR
        version = f"v{versions[-1]}"
    if version == PRIOR.version and not (directory / "population-v0.json").exists():
        return PRIOR
    path = directory / f"population-{version}.json"
    if not path.exists():
        raise ValueError(f"population must be one of {[f'v{v}' for v in versions] or ['v0']}, got {version!r}")
    return Population.from_dict(json.loads(path.read_text())["population"])


def save_population(population: Population, report: Mapping[str, Any], directory: Path = PRESET_DIR) -> Path:
    """Store ``population`` as the next version with its fit report; returns the file written."""
    directory.mkdir(parents=True, exist_ok=True)
    versions = preset_versions(directory)
    number = (versions[-1] + 1) if versions else 1
    version = f"v{number}"
    stored = Population.from_dict({**population.to_dict(), "version": version})
    path = directory / f"population-{version}.json"
    path.write_text(json.dumps({"population": stored.to_dict(), "fit": dict(report)}, indent=1) + "\n")
    return path
