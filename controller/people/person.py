"""A simulated participant who reads the robot's passing side from its motion and keeps clear of it.

The model is built from what is known about walkers, not from any robot strategy's cost:

* **Perception.** The person sees the robot's position and velocity with a visuo-motor delay and Gaussian
  noise; a distracted person sees it only during glances and dead-reckons it in between.
* **Side inference.** A two-state Bayesian filter over {robot passes on my right, on my left}. The
  evidence is the robot's predicted lateral offset from the person's own path at the moment of closest
  approach (lateral offset plus lateral velocity times the time to meet), in units of ``evidence_scale``
  and divided by the attention lambda_h; the prior is the keep-right convention and the filter forgets
  at ``side_hazard`` so a robot can still change its mind. The person commits once the posterior on one
  side reaches ``commit_confidence``, or, still undecided, when the meeting is less than ``urgency_time``
  away with the predicted clearance too small.
* **Clearance regulation.** Within ``horizon`` seconds of the meeting, a committed person steps over to the
  walking line that keeps its comfort clearance from where the robot will be when they meet, within
  ``adapt_time``, and then walks straight along it; while undecided in conflict it slows down (Olivier et al.
  2012: the minimal predicted distance, MPD, is raised early and then held; Vassallo et al. 2017: walkers
  avoid a robot early and mostly laterally, the one giving way slows). Accelerations and sidestep speed are
  bounded.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np

from controller.hallway import PAPER_HALLWAY, Hallway
from controller.people.params import PersonParams
from controller.types import Event, RobotState, wrap_angle

PERCEPTION_PERIOD = 0.05
"""s between the person's updates of what it sees (20 Hz)."""
_MIN_LOOK = 0.25  # s of looking before a confident (not urgency-driven) commitment
_LATERAL_TAU = 0.3  # s, time constant of lateral velocity tracking (before the acceleration bound)
_LONG_TAU = 0.5
_PERSON_RANGE = 0.8  # m, other people closer than this push the person aside
PERIPHERAL_RANGE = 1.5
"""m (centre to centre): a robot this close is seen in peripheral vision even between glances."""


@dataclass(frozen=True)
class Commit:
    """The moment the person decided which side to pass on in one encounter."""

    t: float
    encounter: int
    lane: str  # world lane the person heads for: "left" (x < 0) or "right" (x > 0)
    side: str  # the side of the robot the person passes on, in the person's own heading frame
    belief_robot_right: float  # posterior that the robot passes in the world right lane (x > 0)
    forced: bool  # decided by urgency rather than by confidence
    since_depart: float
    switched: bool = False


@dataclass
class _Seen:
    t: float
    x: float
    y: float
    vx: float
    vy: float


class Person:
    """One simulated participant, stepped by the world at its physics rate.

    Args:
        params: the participant's parameters.
        hallway: geometry (stations, radii, walls).
        id: tracking id, e.g. "human_1".
        end: the station it starts at (+1 = +y end, -1 = -y end), facing the other end.
        station_x: lateral position of its stations.
        rng: generator for perception noise, wander and glances.
        listening: the same person doing the listening task (Study 2's distraction level); they walk as
            ``listening`` while the passage plays (``listen``) and as ``params`` otherwise.
    """

    def __init__(
        self,
        params: PersonParams,
        hallway: Hallway = PAPER_HALLWAY,
        *,
        id: str = "human_1",
        end: int = 1,
        station_x: float = 0.0,
        rng: np.random.Generator | None = None,
        listening: PersonParams | None = None,
    ) -> None:
        if end not in (-1, 1):
            raise ValueError(f"end must be -1 or +1, got {end!r}")
        limit = hallway.half_width - hallway.human_radius
        if abs(station_x) > limit:
            raise ValueError(f"station_x must be in [{-limit}, {limit}], got {station_x!r}")
        self.params = self.own_params = params
        self.listening_params = listening
        self._passage: tuple[float, float] | None = None
        self.hallway = hallway
        self.id = id
        self.station_x = station_x
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.end = end
        self.line_x, self.y = station_x, end * hallway.human_station_y
        self.x = self.line_x  # tracked trunk: the walking line plus gait sway
        self._sway_phase = 0.0
        self.vx = self.vy = 0.0
        self.yaw = wrap_angle(-end * math.pi / 2.0)
        self.mode = "waiting"
        self.encounter = 0
        self.commits: list[Commit] = []
        self.first_lateral_move: list[float | None] = []  # per encounter, s after setting off
        self._go_time: float | None = None
        self._watching = False
        self._ready_time = 0.0
        self._depart_time = 0.0
        self._dwell_until = 0.0
        self._wander = 0.0
        self._history: deque[_Seen] = deque()
        self._next_perception = 0.0
        self._glance_start = self._glance_end = 0.0
        self._reset_encounter()

    # ------------------------------------------------------------------------------------------- state
    @property
    def speed(self) -> float:
        return math.hypot(self.vx, self.vy)

    @property
    def direction(self) -> int:
        """+1 when heading to the +y end, -1 otherwise."""
        return -self.end

    @property
    def belief_robot_right(self) -> float:
        """Posterior that the robot passes in the world right lane (x > 0)."""
        p_mine = self._p_right
        return p_mine if self.direction > 0 else 1.0 - p_mine

    @property
    def lane(self) -> str | None:
        return self._lane

    def listen(self, start: float, end: float) -> None:
        """The passage plays from ``start`` to ``end`` (trial time): the person walks under the task then."""
        if self.listening_params is None:
            raise ValueError(f"{self.id} has no listening parameters; give Person(listening=...)")
        if not end >= start:
            raise ValueError(f"the passage must end after it starts, got {start!r} .. {end!r}")
        self._passage = (start, end)

    def describe(self) -> dict:
        """The parameters the person walks with, those while the passage plays first when it has a task."""
        if self.listening_params is None:
            return self.own_params.to_dict()
        return {**self.listening_params.to_dict(), "when_not_listening": self.own_params.to_dict()}

    def is_listening(self, t: float) -> bool:
        return self._passage is not None and self._passage[0] <= t < self._passage[1]

    def hear_go(self, t: float) -> None:
        """The gong: latched until the person is back at a station and has placed its sticker."""
        if self._go_time is None:
            self._go_time = t
            if self.mode != "walking":  # the next encounter begins: watch the robot while getting going
                self._reset_encounter()
                self._watching = True

    def _reset_encounter(self) -> None:
        self._lane: str | None = None
        self._passed = False
        self._looked = 0.0
        self._seen: _Seen | None = None
        p = self.params
        # The convention: an oncoming walker keeping its own right passes on my left.
        self._p_right = 1.0 - p.keep_right
        self._moved_laterally = False

    # ------------------------------------------------------------------------------------------- stepping
    def step(self, t: float, dt: float, robot: RobotState, others: Sequence[tuple[float, float]] = ()) -> list[Event]:
        """Advance by ``dt`` to ``t + dt`` given the robot's true state; returns what happened."""
        events: list[Event] = []
        if self.listening_params is not None:
            self.params = self.listening_params if self.is_listening(t) else self.own_params
        self._remember(t, robot)
        if self.mode == "dwelling" and t >= self._dwell_until:
            self.end, self.yaw, self.mode = -self.end, wrap_angle(self.yaw + math.pi), "waiting"
            self._ready_time = t
        go = self._go_time
        if self.mode == "waiting" and go is not None and t >= max(go + self.params.reaction_delay, self._ready_time):
            self._depart(t)
            events.append(Event(t, "pedestrian_depart", {"human": self.id, "encounter": self.encounter}))
        if self.mode != "walking":
            if self.mode == "waiting" and self._watching and t >= self._next_perception:
                self._next_perception = t + PERCEPTION_PERIOD
                self._observe(t)  # sizing the robot up before setting off; the decision waits for the first step
            self._brake(dt)
            return events
        if t >= self._next_perception:
            self._next_perception = t + PERCEPTION_PERIOD
            commit = self._perceive(t)
            if commit is not None:
                kind = "pedestrian_switch" if commit.switched else "pedestrian_commit"
                events.append(Event(t, kind, {"human": self.id, **asdict(commit)}))
        self._move(t, dt, others)
        if self._arrived():
            self.mode, self._dwell_until = "dwelling", t + dt + self.params.dwell
            events.append(Event(t + dt, "pedestrian_arrive", {"human": self.id, "encounter": self.encounter}))
        return events

    def _remember(self, t: float, robot: RobotState) -> None:
        """Keep the robot's true recent states so perception can lag by ``perception_delay``."""
        self._history.append(_Seen(t, robot.x, robot.y, robot.v * math.cos(robot.yaw), robot.v * math.sin(robot.yaw)))
        keep = self.params.perception_delay + 0.1
        while len(self._history) > 1 and self._history[1].t <= t - keep:
            self._history.popleft()

    def _depart(self, t: float) -> None:
        self.mode = "walking"
        self._go_time = None
        self._depart_time = t
        self.encounter += 1
        if not self._watching:
            self._reset_encounter()
        self._watching = False
        self.first_lateral_move.append(None)
        self._next_perception = t
        self._glance_start, self._glance_end = t, t + self.params.glance_duration  # a glance when setting off

    # ------------------------------------------------------------------------------------------- perception
    def _attending(self, t: float) -> bool:
        p = self.params
        if p.glance_interval <= 0.0:
            return True
        if t >= self._glance_end:
            gap = float(self.rng.uniform(0.5, 1.5)) * p.glance_interval
            self._glance_start = t + gap
            self._glance_end = self._glance_start + p.glance_duration
        return self._glance_start <= t < self._glance_end

    def _look(self, t: float) -> None:
        """Take in the robot as it was ``perception_delay`` ago, with noise."""
        p = self.params
        target = t - p.perception_delay
        seen = self._history[0]
        for s in self._history:
            if s.t > target:
                break
            seen = s
        n = self.rng.standard_normal(4)
        self._seen = _Seen(
            t,
            seen.x + p.position_noise * float(n[0]),
            seen.y + p.position_noise * float(n[1]),
            seen.vx + p.velocity_noise * float(n[2]),
            seen.vy + p.velocity_noise * float(n[3]),
        )

    def robot_estimate(self, t: float) -> tuple[float, float, float, float] | None:
        """Where the person believes the robot is now: the last look, dead-reckoned."""
        s = self._seen
        if s is None:
            return None
        age = t - s.t
        return s.x + s.vx * age, s.y + s.vy * age, s.vx, s.vy

    def _meeting(self, t: float) -> tuple[float, float, float] | None:
        """(time to closest approach, MPD, robot's predicted lateral offset from my path in my frame)."""
        est = self.robot_estimate(t)
        if est is None:
            return None
        rx, ry, rvx, rvy = est
        dpx, dpy = rx - self.line_x, ry - self.y
        dvx, dvy = rvx - self.vx, rvy - self.vy
        if self.speed < 0.2:  # still setting off: the person expects to walk at its own pace
            dvy = rvy - self.direction * self.params.speed
        dv2 = dvx * dvx + dvy * dvy
        tau = 0.0 if dv2 < 1e-9 else max(0.0, -(dpx * dvx + dpy * dvy) / dv2)
        mpd = math.hypot(dpx + tau * dvx, dpy + tau * dvy)
        lateral = self.direction * (dpx + min(tau, self.params.horizon) * rvx)
        return tau, mpd, lateral

    def _perceive(self, t: float) -> Commit | None:
        p = self.params
        meeting = self._observe(t)
        if meeting is None:
            return None
        tau, mpd, _ = meeting
        pr = self._p_right
        if self._lane is None:
            if self._looked >= _MIN_LOOK and max(pr, 1.0 - pr) >= p.commit_confidence:
                return self._commit(t, robot_on_my_right=pr >= 0.5, forced=False)
            if tau < p.urgency_time and mpd < p.comfort_mpd:
                return self._commit(t, robot_on_my_right=pr >= 0.5, forced=True)
            return None
        robot_on_my_right = self._robot_on_my_right
        p_other = 1.0 - pr if robot_on_my_right else pr
        if p_other >= 0.5 + 0.5 * p.commit_confidence:
            return self._commit(t, robot_on_my_right=not robot_on_my_right, forced=False, switched=True)
        return None

    def _observe(self, t: float) -> tuple[float, float, float] | None:
        """Look (when attending) and update the side belief; the predicted meeting, or None once passed."""
        p = self.params
        ahead = (self._robot_now_y() - self.y) * self.direction
        if self._passed or ahead < -self.hallway.combined_radius:
            self._passed = True
            return None
        now = self._history[-1]
        near = math.hypot(now.x - self.line_x, now.y - self.y) < PERIPHERAL_RANGE
        attending = self._attending(t) or near
        if attending:
            self._look(t)
            self._looked += PERCEPTION_PERIOD
        meeting = self._meeting(t)
        if meeting is None:
            return None
        _, _, lateral = meeting
        # Forgetting: the robot may change sides at rate side_hazard.
        h = min(0.5, p.side_hazard * PERCEPTION_PERIOD)
        self._p_right = self._p_right * (1.0 - h) + (1.0 - self._p_right) * h
        if attending:
            evidence = 2.0 * (lateral / p.evidence_scale) * PERCEPTION_PERIOD / p.attention
            logit = math.log(self._p_right / (1.0 - self._p_right)) + evidence
            self._p_right = 1.0 / (1.0 + math.exp(-max(-30.0, min(30.0, logit))))
        return meeting

    def _robot_now_y(self) -> float:
        return self._history[-1].y

    def _commit(self, t: float, *, robot_on_my_right: bool, forced: bool, switched: bool = False) -> Commit:
        self._robot_on_my_right = robot_on_my_right
        my_side = "left" if robot_on_my_right else "right"  # the lane of my own frame I walk in
        # My right, in the world, is +x when I head to +y.
        head_my_right = not robot_on_my_right
        world_right = head_my_right == (self.direction > 0)
        self._lane = "right" if world_right else "left"
        commit = Commit(
            t=t,
            encounter=self.encounter,
            lane=self._lane,
            side=my_side,
            belief_robot_right=self.belief_robot_right,
            forced=forced,
            since_depart=t - self._depart_time,
            switched=switched,
        )
        self.commits.append(commit)
        return commit

    # ------------------------------------------------------------------------------------------- motion
    def _lateral_velocity_wanted(self, t: float) -> float:
        """World-frame lateral velocity the person wants: step over to the line that keeps its comfort clearance,
        else hold it or return to its own line."""
        p = self.params
        line = self.station_x + self._wander
        if self._passed:
            return max(-0.3, min(0.3, 0.8 * (line - self.line_x)))
        meeting = self._meeting(t)
        if self._lane is None or meeting is None:
            return max(-0.3, min(0.3, 0.8 * (line - self.line_x))) if self._lane is None else 0.0
        tau = meeting[0]
        if tau > p.horizon:
            return 0.0
        est = self.robot_estimate(t)
        assert est is not None
        rx, _, rvx, _ = est
        away = -1.0 if (self._robot_on_my_right == (self.direction > 0)) else 1.0  # world sign to move toward
        # The line that keeps the comfort gap from where the robot will be at the meeting; short of it, step
        # over within adapt_time, on or beyond it, walk straight.
        short = away * (rx + rvx * tau + away * p.comfort_mpd - self.line_x)
        return away * short / p.adapt_time if short > 0.0 else 0.0

    def _speed_share(self, t: float) -> float:
        """Share of the preferred speed kept: less while undecided in conflict, and less the more the
        sidestep falls short of the comfort clearance as the meeting nears."""
        p = self.params
        meeting = None if self._passed else self._meeting(t)
        if meeting is None or meeting[0] > p.horizon or meeting[1] >= p.comfort_mpd:
            return 1.0
        tau, mpd, _ = meeting
        share = 1.0 - p.slow_down if self._lane is None else 1.0
        if tau < p.urgency_time:
            share = min(share, max(0.2, mpd / p.comfort_mpd))
        return share

    def _move(self, t: float, dt: float, others: Sequence[tuple[float, float]]) -> None:
        p, hw = self.params, self.hallway
        if p.wander > 0.0:
            tau_w = 2.0
            self._wander += -self._wander / tau_w * dt + p.wander * math.sqrt(2.0 * dt / tau_w) * float(
                self.rng.standard_normal()
            )
        vx_des = self._lateral_velocity_wanted(t)
        for ox, oy in others:
            d = math.hypot(self.line_x - ox, self.y - oy)
            if 1e-9 < d < _PERSON_RANGE:
                vx_des += 0.6 * (self.line_x - ox) / d * (_PERSON_RANGE - d) / _PERSON_RANGE
        vx_des = max(-p.max_lateral_speed, min(p.max_lateral_speed, vx_des))
        limit = hw.half_width - hw.human_radius - 0.02
        if (self.line_x >= limit and vx_des > 0.0) or (self.line_x <= -limit and vx_des < 0.0):
            vx_des = 0.0
        ax = max(-p.max_lateral_accel, min(p.max_lateral_accel, (vx_des - self.vx) / _LATERAL_TAU))
        # Longitudinal: the preferred speed, given up in part while undecided in conflict, stopping at the station.
        speed = p.speed * self._speed_share(t)
        remaining = max(0.0, self.direction * (self.direction * hw.human_station_y - self.y))
        tau_y = 0.25 if remaining < 1.5 else _LONG_TAU
        lead = max(0.0, remaining - abs(self.vy) * tau_y)
        v_des = min(speed, math.sqrt(2.0 * p.max_accel * lead))
        ay = max(-p.max_accel, min(p.max_accel, (self.direction * v_des - self.vy) / tau_y))
        self.vx += ax * dt
        self.vy += ay * dt
        if self.vy * self.direction < 0.0:
            self.vy = 0.0
        self.line_x += self.vx * dt
        self.y += self.vy * dt
        if abs(self.line_x) > limit + 0.02:
            self.line_x = math.copysign(limit + 0.02, self.line_x)
            self.vx = 0.0
        end = hw.half_length - hw.human_radius
        if abs(self.y) > end:
            self.y = math.copysign(end, self.y)
            self.vy = 0.0
        if not self._moved_laterally and abs(self.vx) > 0.1 and self.first_lateral_move:
            self._moved_laterally = True
            self.first_lateral_move[-1] = t - self._depart_time
        if self.speed > 0.1:
            self.yaw = math.atan2(self.vy, self.vx)
        self._sway(dt)

    def _sway(self, dt: float) -> None:
        """The tracked trunk swings side to side once per stride about the walking line, in proportion to
        the walking speed up to the preferred one (none while standing)."""
        p = self.params
        if p.sway <= 0.0:
            self.x = self.line_x
            return
        self._sway_phase = (self._sway_phase + 2.0 * math.pi * abs(self.vy) * dt / p.stride_length) % (2.0 * math.pi)
        self.x = self.line_x + p.sway * min(1.0, abs(self.vy) / p.speed) * math.sin(self._sway_phase)

    def _arrived(self) -> bool:
        remaining = self.direction * (self.direction * self.hallway.human_station_y - self.y)
        return remaining <= 0.03 and abs(self.vy) <= 0.1

    def _brake(self, dt: float) -> None:
        speed = self.speed
        if speed == 0.0:
            return
        scale = max(0.0, speed - self.params.max_accel * dt) / speed
        self.vx, self.vy = self.vx * scale, self.vy * scale
        self.line_x += self.vx * dt
        self.y += self.vy * dt
        self._sway(dt)
