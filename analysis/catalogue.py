"""The paper's trajectory measures as registry entries (:data:`MEASURES`), in table column order.

Each entry's compute function reads an :class:`~analysis.trial.EncounterContext` (per encounter) or a
:class:`~analysis.trial.TrialContext` (per trial); intermediate results several entries share (the
responsibility attribution, the traversals, the passing sides) are computed once per encounter by the
context.
"""

from __future__ import annotations

import numpy as np

from analysis.kinematics import path_length
from analysis.params import D0_SENSITIVITY, DC_SENSITIVITY
from analysis.registry import Measure, MeasureRegistry

__all__ = ["MEASURES", "crt_column", "d0_column", "default_registry"]

PAPER = "Seed paper, 'Exploratory Analysis' (Study 1)"
GUZZI = "Guzzi, Giusti & Gambardella (2013), ICRA, 423-430"
OLIVIER = "Olivier et al. (2012), Gait & Posture 36(3), 399-404"
PROBST = "Probst, Wenzel & Dasi (2025), arXiv:2509.12890; Wenzel & Probst (2025), arXiv:2509.12912"


def crt_column(d_c: float) -> str:
    """Column of the conflict-resolution time at comfort threshold ``d_c`` (m)."""
    return f"conflict_resolution_time_dc{round(d_c * 100):03d}_s"


def d0_column(offset: float) -> str:
    """Column of R_robot at the combined radius ``d0 + offset``, e.g. ``robot_responsibility_d0_minus010``."""
    sign = "plus" if offset > 0 else "minus"
    return f"robot_responsibility_d0_{sign}{round(abs(offset) * 100):03d}"


def _crt_text(d: str) -> str:
    return (
        f"t_c - t*, t* the earliest common-grid step from which MPD >= {d} m up to t_c, searched from t_start; "
        f"0 when MPD < {d} m at t_c; censored at t_c - t_start"
    )


def _responsibility_text(p, who: str, what: str = "Responsibility") -> str:
    norm = (
        f"x max(0, 1 - tau/{p.responsibility_horizon_s} s)" if p.responsibility_time_normalization == "linear" else ""
    )
    sign = "lowered" if what == "Responsibility" else "raised"
    return (
        f"{what} share of the {who} over [t_start, t_end]: its summed {sign} conflict over the summed {sign} "
        f"conflict of robot, human and time; conflict C = max(0, 1 - MPD/{p.d0} m) {norm}, steps of "
        f"{p.responsibility_step_s} s, counterfactual '{p.responsibility_counterfactual}' (the agent keeps its "
        "previous-step velocity); 'time' is the change with both agents' velocities kept; NaN when the "
        "conflict never changed that way (see no_conflict)"
    )


def _side(ctx, key):
    return ctx.sides[key]


def _traversal_measure(ctx, agent: str, which: str) -> float:
    """``which`` ("pi", "time" or "length") of the ``agent``'s ("human" or "robot") traversal after the go."""
    trav = getattr(ctx, f"{agent}_traversal")
    if trav is None:
        return float("nan")
    j0, j_arr = trav
    k = getattr(ctx, f"{agent}_path")
    pos = k.position[j0 : j_arr + 1]
    if which == "pi":
        from analysis.measures import _path_irregularity

        goal = pos[-1] if ctx.goals is None else ctx.goals[ctx.encounter.index]
        return _path_irregularity(pos, k.velocity[j0 : j_arr + 1], goal, ctx.params.min_speed)
    if which == "time":
        return float(k.t[j_arr] - ctx.encounter.t_go)
    return path_length(pos)


def _walking_speed(ctx) -> float:
    speed = ctx.human_path.speed
    walking = speed[speed >= ctx.params.min_speed]
    return float(walking.mean()) if walking.size else float("nan")


def _aa(k) -> float:
    return float(np.hypot(k.acceleration[:, 0], k.acceleration[:, 1]).mean())


def _passed_values(ctx, name):
    return ctx.encounters[name][ctx.encounters["passed"]]


def default_registry() -> MeasureRegistry:
    """A fresh registry holding the paper's measures (copy it before adding your own, or use this)."""
    e = []
    add = e.append
    add(
        Measure(
            "encounter",
            "",
            "0-based index of the encounter's go signal in go_times",
            lambda c: c.encounter.index,
            kind="int",
        )
    )
    add(
        Measure(
            "t_go",
            "s",
            "go signal (trial time), an event; the encounter starts when the human walks",
            lambda c: c.encounter.t_go,
            trial_mean=False,
        )
    )
    add(
        Measure(
            "t_walk",
            "s",
            lambda p: (
                f"human walk onset: the first common-grid sample after t_go from which the human's speed stays >= "
                f"{p.walk_speed} m/s for {p.walk_hold_s} s; NaN if never"
            ),
            lambda c: c.encounter.t_walk,
            trial_mean=False,
        )
    )
    add(
        Measure(
            "t_start",
            "s",
            "start of the encounter: t_walk, else t_go (or the first common sample if later)",
            lambda c: c.encounter.t_start,
            trial_mean=False,
        )
    )
    add(
        Measure(
            "t_end",
            "s",
            lambda p: (
                f"first common sample with s*(y_robot - y_human) <= -{p.pass_margin} m (s = the human's direction of "
                "travel along +y), else the end of the traversal window"
            ),
            lambda c: c.encounter.t_end,
            trial_mean=False,
        )
    )
    add(
        Measure(
            "t_c",
            "s",
            "closest approach: time of minimum separation in [t_start, t_end]",
            lambda c: c.encounter.t_c,
            trial_mean=False,
        )
    )
    add(
        Measure(
            "passed",
            "bool",
            "the robot started ahead of the human and the two passed each other",
            lambda c: c.encounter.passed,
            kind="bool",
        )
    )
    add(
        Measure(
            "human_direction",
            "",
            "the human's direction of travel along the hallway axis, +1 (+y) or -1",
            lambda c: c.encounter.direction,
            kind="int",
        )
    )
    add(
        Measure(
            "human_pi_rad_m",
            "rad/m",
            lambda p: (
                "Human path irregularity over the traversal [t_go, human arrival]: (total |heading change| of the "
                f"direction of motion over samples with speed >= {p.min_speed} m/s minus |heading change needed to "
                "face the goal from the first such sample|, clipped at 0) / path length; goal = human_goals row "
                "if given, else the human's position at arrival"
            ),
            lambda c: _traversal_measure(c, "human", "pi"),
            reference=GUZZI,
            may_be_undefined=True,
            outcome="Human PI",
            outcome_rank=1,
        )
    )
    add(
        Measure(
            "mpd_min_m",
            "m",
            "minimum of MPD_t over [t_start, t_c]",
            lambda c: float(c.s.mpd[c.i0 : c.i_c + 1].min()),
            reference=OLIVIER,
        )
    )
    add(
        Measure(
            "t_star_s",
            "s",
            lambda p: f"t* of the headline conflict-resolution time (d_c = {p.d_c} m), trial time",
            lambda c: c.encounter.t_c - c.crt(c.params.d_c),
            trial_mean=False,
        )
    )
    add(
        Measure(
            "conflict_resolution_time_s",
            "s",
            lambda p: _crt_text(f"{p.d_c}"),
            lambda c: c.crt(c.params.d_c),
            reference=PAPER + "; " + OLIVIER,
            outcome="Conflict-resolution time",
            outcome_rank=3,
        )
    )
    for d in DC_SENSITIVITY:
        add(Measure(crt_column(d), "s", _crt_text(f"{d}"), lambda c, d=d: c.crt(d), reference=PAPER + "; " + OLIVIER))
    for who in ("robot", "human", "time"):
        add(
            Measure(
                f"{who}_responsibility",
                "",
                lambda p, who=who: _responsibility_text(p, who),
                lambda c, who=who: c.responsibility["responsibility"][who],
                reference=PROBST,
                may_be_undefined=who == "robot",
                outcome="Robot responsibility R_robot" if who == "robot" else "",
                outcome_rank=4,
            )
        )
    for who in ("robot", "human", "time"):
        add(
            Measure(
                f"{who}_engagement",
                "",
                lambda p, who=who: _responsibility_text(p, who, "Engagement"),
                lambda c, who=who: c.responsibility["engagement"][who],
                reference=PROBST,
                may_be_undefined=who == "robot",
            )
        )
    add(
        Measure(
            "no_conflict",
            "bool",
            lambda p: (
                f"the conflict was 0 at every step of [t_start, t_end] (MPD >= {p.d0} m throughout): "
                "responsibility and engagement are undefined"
            ),
            lambda c: c.responsibility["no_conflict"],
            kind="bool",
        )
    )
    for off in D0_SENSITIVITY:
        add(
            Measure(
                d0_column(off),
                "",
                lambda p, off=off: (
                    f"robot_responsibility with d0 = {p.d0 + off:.2f} m (sensitivity check, d0 {off:+.1f} m)"
                ),
                lambda c, off=off: c.responsibility_at(c.params.d0 + off)["responsibility"]["robot"],
                reference=PROBST,
                may_be_undefined=True,
            )
        )
    add(
        Measure(
            "min_separation_m",
            "m",
            "centre-to-centre distance at t_c (the minimum over the encounter)",
            lambda c: float(c.s.sep[c.i_c]),
            outcome="Minimum separation",
            outcome_rank=5,
        )
    )
    add(
        Measure(
            "human_side",
            "",
            lambda p: (
                "side of its own path ('left'/'right') on which the human went by the robot at t_c, in the human's "
                f"frame (side_frame = '{p.side_frame}')"
            ),
            lambda c: _side(c, "human_side"),
            kind="string",
        )
    )
    add(
        Measure(
            "robot_side",
            "",
            "the same for the robot, in the robot's frame",
            lambda c: _side(c, "robot_side"),
            kind="string",
        )
    )
    add(
        Measure(
            "human_lane",
            "",
            "world lane of the human at t_c: 'left' = smaller x of the two, 'right' = larger x",
            lambda c: _side(c, "human_lane"),
            kind="string",
        )
    )
    add(Measure("robot_lane", "", "world lane of the robot at t_c", lambda c: _side(c, "robot_lane"), kind="string"))
    add(
        Measure(
            "follows_convention",
            "bool",
            lambda p: f"both agents passed on their {p.convention} (keep-{p.convention} convention)",
            lambda c: _side(c, "follows_convention"),
            kind="bool",
        )
    )
    onset = (
        "first common-grid sample in [t_go, t_c] at which the {who}'s lateral position x is at least "
        "{m} m from its x at t_go; NaN if none"
    )
    add(
        Measure(
            "t_robot_lateral_onset",
            "s",
            lambda p: onset.format(who="robot", m=p.lateral_onset_m),
            lambda c: c.lateral["robot"],
            trial_mean=False,
        )
    )
    add(
        Measure(
            "t_human_lateral_onset",
            "s",
            lambda p: onset.format(who="human", m=p.lateral_onset_m) + " (human lateral-deviation onset)",
            lambda c: c.lateral["human"],
            trial_mean=False,
        )
    )
    add(
        Measure(
            "human_lateral_onset_s",
            "s",
            "t_human_lateral_onset - t_start: how long after starting to walk the human began to deviate "
            "(negative: before)",
            lambda c: c.lateral["human"] - c.encounter.t_start,
            may_be_undefined=True,
        )
    )
    add(
        Measure(
            "first_lateral_mover",
            "",
            "'robot' or 'human': whose lateral onset came first ('both' within one grid step, 'none' if neither moved)",
            lambda c: c.lateral["first"],
            kind="string",
        )
    )
    add(
        Measure(
            "lateral_lead_s",
            "s",
            "t_human_lateral_onset - t_robot_lateral_onset: > 0 when the robot moved laterally first",
            lambda c: c.lateral["human"] - c.lateral["robot"],
            may_be_undefined=True,
        )
    )
    add(
        Measure(
            "human_time_to_traverse_s",
            "s",
            lambda p: (
                f"human arrival - t_go; arrival = first sample within {p.arrive_tol} m of the largest along-axis "
                "progress before the next go signal"
            ),
            lambda c: _traversal_measure(c, "human", "time"),
            may_be_undefined=True,
        )
    )
    add(
        Measure(
            "robot_time_to_traverse_s",
            "s",
            "robot arrival - t_go, arrival defined as for the human",
            lambda c: _traversal_measure(c, "robot", "time"),
            may_be_undefined=True,
        )
    )
    add(
        Measure(
            "human_path_length_m",
            "m",
            "length of the human's smoothed path over [t_go, human arrival]",
            lambda c: _traversal_measure(c, "human", "length"),
            may_be_undefined=True,
        )
    )
    add(
        Measure(
            "robot_path_length_m",
            "m",
            "length of the robot's smoothed path over [t_go, robot arrival]",
            lambda c: _traversal_measure(c, "robot", "length"),
            may_be_undefined=True,
        )
    )

    # ---------------------------------------------------------------------------- whole-trial entries
    def trial(name, unit, definition, compute, reference="", outcome="", outcome_rank=float("inf")):
        add(
            Measure(
                name,
                unit,
                definition,
                compute,
                level="trial",
                reference=reference,
                outcome=outcome,
                outcome_rank=outcome_rank,
            )
        )

    trial("n_encounters", "", "number of encounters (traversal windows)", lambda t: float(t.encounters["passed"].size))
    trial(
        "n_passed",
        "",
        "number of encounters in which the agents passed each other",
        lambda t: float(t.encounters["passed"].sum()),
    )
    trial(
        "n_no_conflict",
        "",
        "number of passed encounters flagged no_conflict (their responsibility and engagement are undefined)",
        lambda t: float(_passed_values(t, "no_conflict").sum()) if "no_conflict" in t.encounters else float("nan"),
    )
    trial(
        "human_aa_m_s2",
        "m/s^2",
        lambda p: (
            "Human AA: mean ||acceleration|| over the whole human stream of the trial, acceleration from a "
            f"Savitzky-Golay filter (window {p.smoothing_window_s} s, order {p.smoothing_polyorder})"
        ),
        lambda t: _aa(t.human_path),
        "Seed paper, 'Measures' (Study 1)",
        outcome="Human AA",
        outcome_rank=2,
    )
    trial("robot_aa_m_s2", "m/s^2", "the same for the robot stream", lambda t: _aa(t.robot_path), "Seed paper, Study 2")
    trial(
        "human_mean_speed_m_s",
        "m/s",
        lambda p: f"mean human speed over samples with speed >= {p.min_speed} m/s (walking, not standing)",
        _walking_speed,
        "Seed paper, 'Exploratory Analysis' (Study 2)",
    )
    trial(
        "robot_path_length_total_m",
        "m",
        "length of the robot's smoothed path over the whole trial",
        lambda t: path_length(t.robot_path.position),
    )
    trial(
        "min_separation_overall_m",
        "m",
        "minimum over all encounters of min_separation_m",
        lambda t: float(t.encounters["min_separation_m"].min()) if t.encounters["passed"].size else float("nan"),
    )
    trial(
        "follows_convention_rate",
        "",
        "fraction of passed encounters with follows_convention",
        lambda t: (
            float(_passed_values(t, "follows_convention").mean()) if t.encounters["passed"].any() else float("nan")
        ),
    )
    return MeasureRegistry(e)


#: The default registry: every measure of the encounter and trial tables.
MEASURES = default_registry()
