"""The real-time loop: read the link, step the controller, make the command safe, send it, emit a Frame.

Safety lives here, not in the strategies, so every controller gets the same guarantees (issue #3):
clamping, a watchdog on stale / non-finite / implausible poses, a stop on controller exceptions, a
latched emergency stop callable from any thread, and a minimum-separation guard. The loop paces itself
on the link's clock, so the same code runs a batch simulation as fast as possible and drives the real
robot at 20 Hz.
"""

from __future__ import annotations

import gc
import math
import threading
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from controller.hallway import PAPER_HALLWAY, Hallway
from controller.links.base import RobotLink
from controller.safety import InputWatchdog, clamp_command, predicted_min_separation
from controller.types import Command, Event, Frame, Observation, Phase
from controller.validation import check_fields, check_range, ranged

Subscriber = Callable[[Frame], None]

COMPLETED, INTERRUPTED, STOPPED, TIMEOUT = "completed", "interrupted", "stopped", "timeout"


@dataclass(frozen=True)
class RunnerConfig:
    """How the loop runs and what the watchdog tolerates.

    Args:
        rate_hz: control rate (paper: 20 Hz).
        staleness: oldest pose the robot may act on (s).
        resume_after: how long inputs must be good again before motion resumes after a fault (s).
        v_max, omega_max: the robot's own limits; the controller's are used when tighter.
        robot_speed_limit, human_speed_limit: fastest plausible motion of the tracked bodies (m/s).
        jump_slack: tracking-noise allowance in the jump check (m).
        guard_horizon: look-ahead of the minimum-separation guard (s).
        auto_go: sound the go signal by itself whenever the robot reports ready (batch runs, demos).
        auto_go_delay: time from "ready" to the automatic go (s).
        max_duration: end the trial as timed out after this much trial time (s), not counting time with the
            e-stop latched (an e-stop is an incident the experimenter resolves, not a timeout); None = no limit.
    """

    rate_hz: float = ranged(20.0, 1.0, 1000.0)
    staleness: float = ranged(0.25, 0.001, 5.0)
    resume_after: float = ranged(0.1, 0.0, 10.0)
    v_max: float = ranged(0.33, 0.0, 5.0)
    omega_max: float = ranged(1.5, 0.0, 20.0)
    robot_speed_limit: float = ranged(1.5, 0.01, 20.0)
    human_speed_limit: float = ranged(4.0, 0.01, 20.0)
    jump_slack: float = ranged(0.05, 0.0, 5.0)
    guard_horizon: float = ranged(0.5, 0.0, 5.0)
    auto_go: bool = False
    auto_go_delay: float = ranged(1.0, 0.0, 60.0)
    max_duration: float | None = None

    def __post_init__(self) -> None:
        check_fields(self)
        if self.max_duration is not None:
            check_range("max_duration", self.max_duration, 0.0, 86_400.0)


@dataclass
class TickStats:
    """Loop timing: per-tick latency from the scheduled tick time to the command leaving, and misses."""

    ticks: int = 0
    deadline_misses: int = 0
    latencies_ms: list[float] = field(default_factory=list)

    def summary(self) -> dict[str, float | int]:
        lat = np.asarray(self.latencies_ms) if self.latencies_ms else np.zeros(1)
        return {
            "ticks": self.ticks,
            "p50_ms": float(np.percentile(lat, 50)),
            "p99_ms": float(np.percentile(lat, 99)),
            "max_ms": float(lat.max()),
            "deadline_misses": self.deadline_misses,
        }


@dataclass
class RunResult:
    """How a trial ended: ``status`` is completed, interrupted (controller error), stopped or timeout."""

    status: str
    reason: str
    ticks: int
    t_end: float
    stats: dict
    interventions: int
    input_faults: int


class Runner:
    """Drives one trial of ``controller`` over ``link``; :meth:`run` blocks until the trial ends.

    ``estop``, ``reset_estop``, ``request_stop`` and ``go`` may be called from any thread. Subscribers get
    every Frame on the loop's thread, in order; one that raises is dropped and the error is recorded as
    an event, so a broken viewer cannot stop the robot loop.
    """

    def __init__(
        self,
        controller,
        link: RobotLink,
        config: RunnerConfig | None = None,
        *,
        hallway: Hallway = PAPER_HALLWAY,
        subscribers: list[Subscriber] | None = None,
    ) -> None:
        self.controller = controller
        self.link = link
        self.config = config or RunnerConfig()
        self.hallway = hallway
        self._subscribers: list[Subscriber] = list(subscribers or [])
        self._send_lock = threading.Lock()
        self._estop = threading.Event()
        self._estop_reason = ""
        self._stop_requested = threading.Event()
        self._pending_events: list[Event] = []
        self._events_lock = threading.Lock()
        self.watchdog = InputWatchdog(
            self.config.staleness,
            self.config.robot_speed_limit,
            self.config.human_speed_limit,
            self.config.jump_slack,
        )
        self.stats = TickStats()
        self.v_max, self.omega_max = self._limits()
        self._faulted: str | None = None
        self._good_since: float | None = None
        self._auto_go_at: float | None = None
        self._ready_seen = False
        self.interventions = 0
        self.input_faults = 0
        self._last_obs: Observation | None = None

    # ------------------------------------------------------------------------------ thread-safe controls
    def subscribe(self, fn: Subscriber) -> Callable[[], None]:
        self._subscribers.append(fn)
        return lambda: self._subscribers.remove(fn) if fn in self._subscribers else None

    def estop(self, reason: str = "operator") -> None:
        """Stop the robot now and keep it stopped until :meth:`reset_estop`."""
        self._estop_reason = reason
        self._estop.set()
        with self._send_lock:
            self.link.stop()
        self._post(Event(self._now(), "estop", {"reason": reason}))

    def reset_estop(self) -> None:
        if self._estop.is_set():
            self._estop.clear()
            self._post(Event(self._now(), "estop_reset", {}))

    @property
    def estopped(self) -> bool:
        return self._estop.is_set()

    def request_stop(self, reason: str = "operator") -> None:
        """End the trial: the robot stops and does not move again in this run."""
        self._post(Event(self._now(), "stop_requested", {"reason": reason}))
        self._stop_requested.set()
        with self._send_lock:
            self.link.stop()

    def go(self) -> None:
        self.link.go()

    # ------------------------------------------------------------------------------ the loop
    def run(self) -> RunResult:
        cfg = self.config
        clock = self.link.clock
        # Everything built so far (torch, the controller) lives for the whole trial: freezing it keeps the
        # cyclic garbage collector from walking those objects mid-tick, which is what causes latency spikes.
        gc.collect()
        gc.freeze()
        period = 1.0 / cfg.rate_hz
        deadline = clock.now()
        tick = 0
        status, reason = TIMEOUT, ""
        t_obs = deadline
        latched_s = 0.0  # trial time spent with the e-stop latched: it does not count towards max_duration
        try:
            while True:
                if self._stop_requested.is_set():
                    status, reason = STOPPED, "stop requested"
                    break
                clock.sleep_until(deadline)
                wall0 = time.perf_counter()
                lateness = 0.0 if clock.simulated else max(0.0, clock.now() - deadline)
                try:
                    frame, outcome = self._tick(tick)
                except Exception as exc:  # a failing link: stop (in finally) and end the trial as interrupted
                    self._post(Event(t_obs, "link_error", {"error": repr(exc), "traceback": traceback.format_exc()}))
                    status, reason = INTERRUPTED, f"link raised {type(exc).__name__}: {exc}"
                    break
                if self._estop.is_set() and tick > 0:
                    latched_s += max(0.0, frame.t - t_obs)
                t_obs = frame.t
                latency = lateness + (time.perf_counter() - wall0)
                frame.latency_ms = latency * 1000.0
                self.stats.ticks += 1
                self.stats.latencies_ms.append(frame.latency_ms)
                self._emit(frame)
                tick += 1
                if outcome is not None:
                    status, reason = outcome
                    break
                if cfg.max_duration is not None and t_obs - latched_s >= cfg.max_duration:
                    status, reason = TIMEOUT, f"trial time reached {cfg.max_duration} s"
                    break
                deadline += period
                if not clock.simulated and latency > period:
                    self.stats.deadline_misses += 1
                    deadline = max(deadline, clock.now())  # skip missed ticks instead of bursting
        finally:
            with self._send_lock:
                self.link.stop()
        end = Event(t_obs, "trial_end", {"status": status, "reason": reason})
        self._emit_final(tick, end)
        return RunResult(status, reason, tick, t_obs, self.stats.summary(), self.interventions, self.input_faults)

    def _tick(self, tick: int) -> tuple[Frame, tuple[str, str] | None]:
        events = self._take_posted()
        obs = self.link.read()
        self._last_obs = obs
        events.extend(self.link.drain_events())
        samples = self.link.drain_pose_samples()
        self._auto_go(obs.t)
        if self.link.take_go():
            self.controller.go()
            events.append(Event(obs.t, "go", {}))
        command, debug, outcome = Command.zero(), None, None
        inputs_ok = self._inputs_ok(obs, events)
        if self._stop_requested.is_set():
            pass
        elif inputs_ok:
            try:
                raw, debug = self.controller.step(obs)
            except Exception as exc:  # the controller failing must never leave the robot moving
                events.append(
                    Event(obs.t, "controller_error", {"error": repr(exc), "traceback": traceback.format_exc()})
                )
                outcome = (INTERRUPTED, f"controller raised {type(exc).__name__}: {exc}")
            else:
                command = self._make_safe(raw, obs, events)
                events.extend(Event(obs.t, name, {}) for name in (debug.events if debug else ()))
                self._note_phase(obs.t)
                if getattr(self.controller, "done", False):
                    outcome = (COMPLETED, "mission done")
        if self._estop.is_set():
            command = Command.zero()
        with self._send_lock:
            if self._estop.is_set() or self._stop_requested.is_set():
                command = Command.zero()
            self.link.send(command)
        frame = Frame(tick, obs.t, obs, command, debug, tuple(events), samples)
        return frame, outcome

    # ------------------------------------------------------------------------------ safety pieces
    def _inputs_ok(self, obs: Observation, events: list[Event]) -> bool:
        fault = self.watchdog.check(obs)
        if fault is not None:
            if self._faulted != fault.reason + fault.agent:
                events.append(Event(obs.t, "input_fault", fault.to_payload()))
            self._faulted = fault.reason + fault.agent
            self._good_since = None
            self.input_faults += 1
            return False
        if self._faulted is None:
            return True
        if self._good_since is None:
            self._good_since = obs.t
        if obs.t - self._good_since + 1e-9 >= self.config.resume_after:
            self._faulted = None
            events.append(Event(obs.t, "inputs_ok", {}))
            return True
        return False

    def _make_safe(self, raw, obs: Observation, events: list[Event]) -> Command:
        if not isinstance(raw, Command):
            try:
                raw = Command(float(raw[0]), float(raw[1]))
            except (TypeError, ValueError, IndexError):
                events.append(Event(obs.t, "invalid_command", {"command": repr(raw)[:200]}))
                return Command.zero()
        command, changed = clamp_command(raw, self.v_max, self.omega_max)
        if changed:
            events.append(Event(obs.t, "clamped", {"v": _num(raw.v), "omega": _num(raw.omega)}))
        if command.v > 0.0 and obs.humans:
            sep, who = predicted_min_separation(obs.robot, command, obs.humans, self.config.guard_horizon)
            if sep < self.hallway.combined_radius:
                self.interventions += 1
                events.append(
                    Event(obs.t, "separation_guard", {"human": who, "predicted_separation": sep, "v": command.v})
                )
                command = Command(0.0, command.omega)
        return command

    def _limits(self) -> tuple[float, float]:
        v_max, omega_max = self.config.v_max, self.config.omega_max
        limits = getattr(self.controller, "limits", None)
        try:
            cv, cw = float(limits[0]), float(limits[1])
        except (TypeError, ValueError, IndexError):
            return v_max, omega_max
        if math.isfinite(cv) and cv >= 0.0:
            v_max = min(v_max, cv)
        if math.isfinite(cw) and cw >= 0.0:
            omega_max = min(omega_max, cw)
        return v_max, omega_max

    # ------------------------------------------------------------------------------ go, frames, events
    def _note_phase(self, t: float) -> None:
        ready = getattr(self.controller, "phase", None) == Phase.READY and not getattr(self.controller, "done", False)
        if ready and not self._ready_seen and self.config.auto_go:
            self._auto_go_at = t + self.config.auto_go_delay
        self._ready_seen = ready

    def _auto_go(self, t: float) -> None:
        if self._auto_go_at is not None and t + 1e-9 >= self._auto_go_at:
            self._auto_go_at = None
            self.link.go()

    def _post(self, event: Event) -> None:
        with self._events_lock:
            self._pending_events.append(event)

    def _take_posted(self) -> list[Event]:
        with self._events_lock:
            events, self._pending_events = self._pending_events, []
        return events

    def _now(self) -> float:
        return self.link.clock.now()

    def _emit(self, frame: Frame) -> None:
        for fn in list(self._subscribers):
            try:
                fn(frame)
            except Exception as exc:  # noqa: BLE001 - a subscriber must not take the loop down
                self._subscribers.remove(fn)
                self._post(Event(frame.t, "subscriber_error", {"error": repr(exc)}))

    def _emit_final(self, tick: int, end: Event) -> None:
        """One last frame carrying the trial's end (and anything posted meanwhile), with the robot stopped."""
        samples: tuple = ()
        try:
            obs = self.link.read()
            samples = self.link.drain_pose_samples()
        except Exception:  # noqa: BLE001 - the link may already be gone; the end event still goes out
            obs = self._last_obs
        events = (*self._take_posted(), end)
        if obs is not None:
            self._emit(Frame(tick, obs.t, obs, Command.zero(), None, events, samples))


def _num(value) -> float | str:
    try:
        return float(value)
    except (TypeError, ValueError):
        return repr(value)[:50]
