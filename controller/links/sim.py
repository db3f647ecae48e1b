"""The simulated hallway: a unicycle robot and simulated pedestrians tracked by a simulated mocap.

The world advances in fixed steps at the mocap rate (120 Hz by default) up to whatever time the link's
clock says, lazily on each ``read``/``send``/``go``. With a simulated clock the runner jumps time forward
and a trial runs as fast as the CPU allows; with the wall clock the same code runs in real time for the
live console. Every random draw comes from generators spawned from one seed, so a seed fixes the trial.

Fault injection (frozen tracking, NaN poses, teleports) lets rehearsals and tests exercise the runner's
watchdog end to end.
"""

from __future__ import annotations

import math
import threading
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from controller.hallway import PAPER_HALLWAY, Hallway
from controller.links.base import Clock, RobotLink, SimClock, WallClock
from controller.people import Person, PersonParams, load_population
from controller.prediction import VelocityEstimator
from controller.types import Command, Event, HumanState, Observation, PoseSample, RobotState, wrap_angle
from controller.validation import check_choice, check_fields, check_int, check_range, ranged

MAX_HUMANS = 3
FAULT_KINDS = ("freeze", "nan", "jump")


@dataclass(frozen=True)
class SimConfig:
    """Everything that fixes a simulated trial.

    Args:
        hallway: geometry, stations and radii.
        seed: seeds tracking noise, pedestrian wander and decisions.
        participant_seed: seeds the participants' parameters (defaults to ``seed``); keep it fixed across
            a participant's trials so only the strategy changes.
        realtime: run on the wall clock instead of a simulated clock.
        mocap_hz: physics and tracking rate.
        v_max, omega_max: the base's limits (Stretch 2 defaults: 0.33 m/s, 1.5 rad/s).
        actuation_lag: first-order time constant of the base's velocity response (0 = ideal).
        pose_noise: standard deviation of tracked positions (m); yaw_noise likewise (rad).
        humans: number of simulated pedestrians (1..3), side by side at the stations.
        distracted: draw participants with the paper's distraction manipulation (Study 2).
        listening: with ``distracted``, when the passage plays: (start after the trial's first go, duration)
            in seconds; the participants walk under the task only then. None: under the task all along.
        participants: explicit parameters per pedestrian, overriding the draw.
        population: the population preset participants are drawn from ("v1", ...; default the newest).
        velocity_interval: window of the human velocity estimate (paper: 0.05 s).
    """

    hallway: Hallway = PAPER_HALLWAY
    seed: int = 0
    participant_seed: int | None = None
    realtime: bool = False
    mocap_hz: float = ranged(120.0, 20.0, 1000.0)
    v_max: float = ranged(0.33, 0.01, 2.0)
    omega_max: float = ranged(1.5, 0.01, 10.0)
    actuation_lag: float = ranged(0.0, 0.0, 2.0)
    pose_noise: float = ranged(0.0, 0.0, 0.5)
    yaw_noise: float = ranged(0.0, 0.0, 1.0)
    humans: int = 1
    distracted: bool = False
    listening: tuple[float, float] | None = None
    participants: tuple[PersonParams, ...] | None = None
    population: str | None = None
    velocity_interval: float = ranged(0.05, 0.005, 1.0)

    def __post_init__(self) -> None:
        if not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"seed must be an integer >= 0, got {self.seed!r}")
        if self.participant_seed is not None and (
            not isinstance(self.participant_seed, int) or self.participant_seed < 0
        ):
            raise ValueError(f"participant_seed must be an integer >= 0 or None, got {self.participant_seed!r}")
        check_fields(self)
        check_int("humans", self.humans, 0, MAX_HUMANS)
        if self.participants is not None and len(self.participants) != self.humans:
            raise ValueError(
                f"participants must hold one entry per human ({self.humans}), got {len(self.participants)}"
            )
        if self.listening is not None:
            if not self.distracted:
                raise ValueError("listening needs distracted participants (distracted=true)")
            if not (isinstance(self.listening, tuple | list) and len(self.listening) == 2):
                raise ValueError(f"listening must be (start after the go, duration) in s, got {self.listening!r}")
            check_range("listening start", self.listening[0], 0.0, 3600.0)
            check_range("listening duration", self.listening[1], 0.0, 3600.0)
            object.__setattr__(self, "listening", (float(self.listening[0]), float(self.listening[1])))


def station_offsets(humans: int, hallway: Hallway) -> list[float]:
    """Lateral positions of side-by-side pedestrians at a station, kept apart and inside the walls."""
    if humans <= 1:
        return [0.0] * humans
    span = min(2.0 * (hallway.half_width - hallway.human_radius - 0.05), 0.55 * (humans - 1))
    return [float(x) for x in np.linspace(-span / 2.0, span / 2.0, humans)]


@dataclass
class _Fault:
    agent: str
    kind: str
    start: float
    end: float
    magnitude: float


@dataclass
class _Robot:
    x: float
    y: float
    yaw: float
    v: float = 0.0
    omega: float = 0.0
    v_cmd: float = 0.0
    omega_cmd: float = 0.0


@dataclass
class SimWorld:
    """True state of the simulated hallway; the link only ever shows it through simulated tracking."""

    config: SimConfig
    step_index: int = 0
    robot: _Robot = field(init=False)
    pedestrians: list[Person] = field(init=False)
    min_separation: float = math.inf
    min_wall_clearance: float = math.inf

    def __post_init__(self) -> None:
        cfg = self.config
        hw = cfg.hallway
        seeds = np.random.SeedSequence(cfg.seed).spawn(2 + cfg.humans)
        self._noise_rng = np.random.default_rng(seeds[0])
        part_seed = cfg.seed if cfg.participant_seed is None else cfg.participant_seed
        part_rng = np.random.default_rng(np.random.SeedSequence(part_seed).spawn(1)[0])
        listening: tuple[PersonParams | None, ...] = (None,) * cfg.humans
        if cfg.participants is None:
            population = load_population(cfg.population)
            if cfg.listening is not None:  # the same people, under the task only while the passage plays
                params, listening = zip(
                    *(population.sample_listening(part_rng) for _ in range(cfg.humans)), strict=True
                )
            else:
                params = tuple(population.sample(part_rng, distracted=cfg.distracted) for _ in range(cfg.humans))
        else:
            params = cfg.participants
        x0, y0 = hw.robot_goal(-1)
        self.robot = _Robot(x0, y0, math.pi / 2.0)
        self.pedestrians = [
            Person(
                p, hw, id=f"human_{i + 1}", end=1, station_x=sx, rng=np.random.default_rng(seeds[2 + i]), listening=lp
            )
            for i, (p, lp, sx) in enumerate(zip(params, listening, station_offsets(cfg.humans, hw), strict=True))
        ]
        self.passage: tuple[float, float] | None = None
        self.dt = 1.0 / cfg.mocap_hz
        self.faults: list[_Fault] = []
        self.events: deque[Event] = deque(maxlen=10_000)
        self._in_contact: set[str] = set()

    @property
    def t(self) -> float:
        return self.step_index * self.dt

    def set_command(self, command: Command) -> None:
        """What the base driver does with a twist: refuse non-finite values, saturate at its limits."""
        cfg = self.config
        v, w = command.v, command.omega
        if not (math.isfinite(v) and math.isfinite(w)):
            v = w = 0.0
        self.robot.v_cmd = min(max(v, 0.0), cfg.v_max)
        self.robot.omega_cmd = min(max(w, -cfg.omega_max), cfg.omega_max)

    def go(self, t: float) -> None:
        """The gong; the trial's first one starts the passage of a listening trial."""
        listening = self.config.listening
        if listening is not None and self.passage is None:
            start = t + listening[0]
            self.passage = (start, start + listening[1])
            for ped in self.pedestrians:
                if ped.listening_params is not None:
                    ped.listen(*self.passage)
        for ped in self.pedestrians:
            ped.hear_go(t)

    def step(self) -> None:
        cfg, r, dt = self.config, self.robot, self.dt
        t = self.t
        if cfg.actuation_lag > 0.0:
            alpha = 1.0 - math.exp(-dt / cfg.actuation_lag)
            r.v += (r.v_cmd - r.v) * alpha
            r.omega += (r.omega_cmd - r.omega) * alpha
        else:
            r.v, r.omega = r.v_cmd, r.omega_cmd
        truth = RobotState(r.x, r.y, r.yaw, r.v, r.omega)
        positions = [(p.x, p.y) for p in self.pedestrians]
        for i, ped in enumerate(self.pedestrians):
            others = positions[:i] + positions[i + 1 :]
            self.events.extend(ped.step(t, dt, truth, others))
        # Exact arc integration of the unicycle over the step.
        if abs(r.omega) > 1e-9:
            yaw_next = r.yaw + r.omega * dt
            r.x += r.v / r.omega * (math.sin(yaw_next) - math.sin(r.yaw))
            r.y -= r.v / r.omega * (math.cos(yaw_next) - math.cos(r.yaw))
            r.yaw = wrap_angle(yaw_next)
        else:
            r.x += r.v * dt * math.cos(r.yaw)
            r.y += r.v * dt * math.sin(r.yaw)
        self.step_index += 1
        self._check_contacts()

    def _check_contacts(self) -> None:
        hw, r, t = self.config.hallway, self.robot, self.t
        wall = hw.wall_clearance(r.x, r.y, hw.robot_radius)
        self.min_wall_clearance = min(self.min_wall_clearance, wall)
        self._contact("wall", wall < 0.0, t, {"clearance": wall})
        for ped in self.pedestrians:
            sep = math.hypot(ped.x - r.x, ped.y - r.y)
            self.min_separation = min(self.min_separation, sep)
            self._contact(ped.id, sep <= hw.combined_radius, t, {"separation": sep})

    def _contact(self, what: str, touching: bool, t: float, payload: dict) -> None:
        if touching and what not in self._in_contact:
            self._in_contact.add(what)
            self.events.append(Event(t, "contact", {"with": what, **payload}))
        elif not touching:
            self._in_contact.discard(what)

    def samples(self) -> list[PoseSample]:
        """One tracking sample per tracked agent at the current time, with noise and injected faults."""
        cfg, t = self.config, self.t
        agents = [("robot", self.robot.x, self.robot.y, self.robot.yaw)]
        agents += [(p.id, p.x, p.y, p.yaw) for p in self.pedestrians]
        out = []
        for agent, x, y, yaw in agents:
            if cfg.pose_noise > 0.0:
                x += float(self._noise_rng.normal(0.0, cfg.pose_noise))
                y += float(self._noise_rng.normal(0.0, cfg.pose_noise))
            if cfg.yaw_noise > 0.0:
                yaw = wrap_angle(yaw + float(self._noise_rng.normal(0.0, cfg.yaw_noise)))
            fault = self._active_fault(agent, t)
            if fault is not None:
                if fault.kind == "freeze":
                    continue
                if fault.kind == "nan":
                    x = y = yaw = math.nan
                else:
                    x += fault.magnitude
            out.append(PoseSample(t, agent, x, y, yaw))
        return out

    def _active_fault(self, agent: str, t: float) -> _Fault | None:
        for fault in self.faults:
            if fault.agent == agent and fault.start <= t < fault.end:
                return fault
        return None


class SimLink(RobotLink):
    """The `sim` robot link: a :class:`SimWorld` seen through simulated mocap.

    Observations carry the newest tracking sample of every agent (with its age), the robot's body
    velocity as the base's odometry reports it, and human velocities from the paper's 0.05 s estimator.
    """

    def __init__(self, config: SimConfig | None = None) -> None:
        super().__init__()
        self.config = config or SimConfig()
        self.world = SimWorld(self.config)
        self._clock: Clock = WallClock() if self.config.realtime else SimClock()
        self._lock = threading.RLock()
        self._latest: dict[str, PoseSample] = {}
        self._estimators = {p.id: VelocityEstimator(self.config.velocity_interval) for p in self.world.pedestrians}
        agents = 1 + len(self.world.pedestrians)
        self._pending: deque[PoseSample] = deque(maxlen=int(self.config.mocap_hz * 10 * agents))
        self._record(self.world.samples())

    @property
    def clock(self) -> Clock:
        return self._clock

    @property
    def human_ids(self) -> tuple[str, ...]:
        return tuple(p.id for p in self.world.pedestrians)

    def _advance(self) -> None:
        target = self._clock.now() + 1e-9
        world = self.world
        while (world.step_index + 1) * world.dt <= target:
            world.step()
            self._record(world.samples())

    def _record(self, samples: list[PoseSample]) -> None:
        for s in samples:
            self._latest[s.agent] = s
            self._pending.append(s)
            est = self._estimators.get(s.agent)
            if est is not None and math.isfinite(s.x) and math.isfinite(s.y):
                est.update(s.t, s.x, s.y)

    def read(self) -> Observation:
        with self._lock:
            self._advance()
            now = self._clock.now()
            rs = self._latest["robot"]
            r = self.world.robot
            robot = RobotState(rs.x, rs.y, rs.yaw, r.v, r.omega)
            humans = []
            for ped in self.world.pedestrians:
                hs = self._latest[ped.id]
                vx, vy = self._estimators[ped.id].velocity()
                humans.append(HumanState(ped.id, hs.x, hs.y, hs.yaw, vx, vy, age=max(0.0, now - hs.t)))
            return Observation(t=now, robot=robot, humans=tuple(humans), robot_age=max(0.0, now - rs.t))

    def send(self, command: Command) -> None:
        with self._lock:
            self._advance()
            self.world.set_command(command)

    def _on_go(self) -> None:
        with self._lock:
            self._advance()
            self.world.go(self._clock.now())

    def drain_pose_samples(self) -> tuple[PoseSample, ...]:
        with self._lock:
            out = tuple(self._pending)
            self._pending.clear()
        return out

    def drain_events(self) -> tuple[Event, ...]:
        with self._lock:
            out = tuple(self.world.events)
            self.world.events.clear()
        return out

    def inject_fault(self, agent: str, kind: str, duration: float, magnitude: float = 1.0) -> None:
        """Corrupt ``agent``'s tracking from now for ``duration`` s: "freeze" (no samples), "nan", "jump"."""
        known = ("robot", *self.human_ids)
        check_choice("agent", agent, known)
        check_choice("kind", kind, FAULT_KINDS)
        check_range("duration", duration, 0.0, 3600.0)
        with self._lock:
            self._advance()
            start = self.world.t + self.world.dt / 2.0
            self.world.faults.append(_Fault(agent, kind, start, start + duration, float(magnitude)))

    def close(self) -> None:
        self.stop()
