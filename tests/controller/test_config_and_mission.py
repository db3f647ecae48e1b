import math

import pytest

from controller import STRATEGIES, Hallway, Observation, Phase, RobotState, make_controller
from controller.controller import step_weights


def test_paper_defaults():
    ctrl = make_controller("SM")
    cfg = ctrl.config_dict()
    assert cfg["mppi"]["samples"] == 250 and cfg["mppi"]["horizon"] == 10 and cfg["mppi"]["dt"] == 0.3
    assert cfg["mppi"]["rate_hz"] == 20.0
    assert cfg["limits"] == {"v_min": 0.0, "v_max": 0.33, "omega_max": 1.5}
    assert cfg["legibility"]["inattention"] == 1.0
    assert cfg["hallway"]["width"] == 2.0 and cfg["hallway"]["length"] == 5.8
    assert step_weights(10).tolist() == pytest.approx([(10 - k) / 15 for k in range(10)])
    assert step_weights(20)[0] == pytest.approx(20 / 30)


@pytest.mark.parametrize(
    ("overrides", "field"),
    [
        ({"samples": 1}, "mppi.samples"),
        ({"dt": 0.0}, "mppi.dt"),
        ({"v_max": -1.0}, "limits.v_max"),
        ({"inattention": 0.0}, "legibility.inattention"),
        ({"traversals": 0}, "mission.traversals"),
        ({"warp": 9}, "unknown controller setting 'warp'"),
        ({"critics": {"lasers": {}}}, "unknown critic"),
    ],
)
def test_bad_settings_name_the_field(overrides, field):
    with pytest.raises(ValueError, match=field.replace(".", r"\.")):
        make_controller("NL", **overrides)


def test_unknown_strategy():
    with pytest.raises(ValueError, match="strategy must be one of"):
        make_controller("XX")
    assert STRATEGIES == ("GL", "PL", "DPL", "SM", "NL")


def test_hallway_validation():
    assert Hallway().combined_radius == pytest.approx(0.45)
    assert Hallway().lane_subgoals(1) == ((-0.5, 1.5), (0.5, 1.5))
    with pytest.raises(ValueError, match="robot_goal_y"):
        Hallway(robot_goal_y=3.0)
    with pytest.raises(ValueError, match="width"):
        Hallway(width=-2.0)


def drive(ctrl, pose, t):
    return ctrl.step(Observation(t=t, robot=RobotState(*pose)))


def test_mission_waits_for_go_turns_around_and_counts_traversals():
    ctrl = make_controller("NL", traversals=2)
    cmd, dbg = drive(ctrl, (0.0, -1.5, math.pi / 2), 0.0)
    assert dbg.events == ("ready",) and cmd.v == 0.0 and ctrl.ready
    cmd, dbg = drive(ctrl, (0.0, -1.5, math.pi / 2), 0.05)
    assert dbg.phase is Phase.READY and cmd.v == 0.0  # no go yet: stays put
    ctrl.go()
    cmd, dbg = drive(ctrl, (0.0, -1.5, math.pi / 2), 0.1)
    assert "traversal_start" in dbg.events and dbg.traversal == 1 and cmd.v > 0.0
    ctrl.go()  # a go while driving is ignored and said so
    cmd, dbg = drive(ctrl, (0.0, 1.1, math.pi / 2), 3.0)
    assert dbg.events[:2] == ("go_ignored", "traversal_end") and dbg.phase is Phase.TURNING
    assert cmd.v == 0.0 and cmd.omega == pytest.approx(1.5)  # turning toward -y, clamped
    ctrl.go()  # a go while turning is kept until ready
    cmd, dbg = drive(ctrl, (0.0, 1.1, -math.pi / 2 + 0.05), 6.0)
    assert dbg.events == ("ready", "traversal_start") and dbg.traversal == 2
    cmd, dbg = drive(ctrl, (0.0, -1.2, -math.pi / 2), 15.0)
    assert dbg.events == ("traversal_end", "mission_done") and ctrl.done
    cmd, dbg = drive(ctrl, (0.0, -1.2, -math.pi / 2), 15.05)
    assert (cmd.v, cmd.omega) == (0.0, 0.0)


def test_invalid_robot_pose_stops():
    ctrl = make_controller("SM")
    ctrl.go()
    cmd, dbg = drive(ctrl, (float("nan"), -1.5, math.pi / 2), 0.0)
    assert (cmd.v, cmd.omega) == (0.0, 0.0) and "invalid_observation" in dbg.events


def _ranged_fields():
    from dataclasses import fields

    from controller.config import LegibilityConfig, Limits, MissionConfig, MPPIConfig, PublishedConfig
    from controller.links.ros_config import RosLinkConfig
    from controller.links.sim import SimConfig
    from controller.runner import RunnerConfig

    for cls in (MPPIConfig, Limits, MissionConfig, LegibilityConfig, PublishedConfig, RunnerConfig, SimConfig,
                RosLinkConfig, Hallway):  # fmt: skip
        for f in fields(cls):
            if "range" in f.metadata:
                yield cls, f.name, f.metadata["range"]


@pytest.mark.parametrize(("cls", "name", "bounds"), list(_ranged_fields()), ids=lambda v: getattr(v, "__name__", v))
def test_every_declared_range_is_enforced_with_the_field_named(cls, name, bounds):
    low, high, low_open = bounds
    outside = [math.nan, True, low if low_open else low - 1.0]
    if math.isfinite(high):
        outside.append(high + 1.0)
    for value in outside:
        with pytest.raises(ValueError, match=rf"\b{name} must be in [\[(]"):
            cls(**{name: value})
