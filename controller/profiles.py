"""The controller profiles: "tuned" (this project's critics) and "paper" (the published implementation).

A profile is a set of defaults for the solver, the limits and the mission, plus the cost terms each
strategy adds up. "tuned" is every default of ``controller.config`` and ``controller.critics``.
"paper" follows fluentrobotics/Legible_MPPI (``src/config.py``, ``base_mppi.py`` and one file per
strategy), which is what the paper's studies ran; ``docs/controller.md`` lists where that code and the
paper's text disagree. Settings given to :func:`controller.make_controller` apply on top of the profile.
"""

from __future__ import annotations

import math
from typing import Any

from controller.config import PROFILES, ControllerConfig
from controller.validation import check_choice

# pytorch-mppi's noise_sigma is a covariance: the published diag(2.0, 2.0) is a standard deviation of sqrt(2).
_PUBLISHED_NOISE_STD = math.sqrt(2.0)

_PAPER_SETTINGS: dict[str, Any] = {
    "samples": 250,
    "horizon": 10,
    "dt": 0.3,
    "rate_hz": 20.0,
    "temperature": 1.0,
    "noise_v": _PUBLISHED_NOISE_STD,
    "noise_omega": _PUBLISHED_NOISE_STD,
    "nominal_sample": False,
    "warm_start": "step",
    "initial_mean": "noise",
    "control_cost": True,
    "v_min": 0.0,
    "v_max": 0.4,
    "omega_max": 1.0,
    "arrival_radius": 0.4,
}
# Social Momentum's own default configuration widens the turn rate (sm_mppi.py).
_PAPER_STRATEGY_SETTINGS: dict[str, dict[str, Any]] = {"SM": {"omega_max": 1.5}}

# The cost terms of each strategy under the paper profile: critic name -> parameters (the critics'
# docstrings give each formula). "per_human" terms of PL and DPL alternate per person: the legibility
# term for a person in interaction, the goal term for one who is not (pl_mppi.py, dpl_mppi.py).
PAPER_TERMS: dict[str, dict[str, dict[str, float]]] = {
    # nl_mppi.py: goal + 3 * dynamic obstacles + 5 * static obstacles
    "NL": {"goal": {"weight": 1.0, "terminal_weight": 0.0}, "proximity": {"weight": 3.0}, "obstacles": {"weight": 5.0}},
    # gl_mppi.py: 10 * legibility + 5 * static obstacles; no human term
    "GL": {"legibility": {"weight": 10.0}, "obstacles": {"weight": 5.0}},
    # pl_mppi.py: per person 10 * legibility or 5 * goal / 5.6; + dynamic obstacles + 5 * static obstacles
    "PL": {
        "legibility": {"weight": 10.0},
        "goal": {"weight": 5.0 / 5.6, "terminal_weight": 0.0},
        "proximity": {"weight": 1.0},
        "obstacles": {"weight": 5.0},
    },
    "DPL": {
        "legibility": {"weight": 10.0},
        "goal": {"weight": 5.0 / 5.6, "terminal_weight": 0.0},
        "proximity": {"weight": 1.0},
        "obstacles": {"weight": 5.0},
    },
    # sm_mppi.py: 2 * goal + momentum + dynamic obstacles + 5 * static obstacles
    "SM": {
        "goal": {"weight": 2.0, "terminal_weight": 0.0},
        "momentum_consistency": {"weight": 1.0},
        "proximity": {"weight": 1.0},
        "obstacles": {"weight": 5.0},
    },
}


def check_profile(profile: Any) -> str:
    check_choice("profile", profile, PROFILES)
    return profile


def profile_config(strategy: str, profile: str = "tuned", **overrides: Any) -> ControllerConfig:
    """The configuration of ``strategy`` under ``profile`` with ``overrides`` (flat names) on top."""
    check_profile(profile)
    base = ControllerConfig(strategy=strategy, profile=profile)
    if profile == "paper":
        overrides = {**_PAPER_SETTINGS, **_PAPER_STRATEGY_SETTINGS.get(strategy, {}), **overrides}
    return base.with_overrides(**overrides)
