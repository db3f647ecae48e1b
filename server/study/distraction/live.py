"""The task's live side: the trial clock the phone stamps its events with, and the simulated phone.

One subscriber on the telemetry bus sees every frame. For each trial it keeps the newest frame's trial
time with the wall time it was emitted and the time of the go signal, so ``now(trial_id)`` is the
trial's clock (the frames' ``t``) extrapolated to this moment; the phone aligns its own clock to it.
When ``HALLWAY_SIM_PHONE`` is set, the robot is simulated and the participant has no real phone
paired, the simulated phone's events (``simulated_phone.schedule``) are recorded as the trial's frames
pass their times, through the same ``record_events`` a real phone's requests go through.
"""

from __future__ import annotations

import logging
import threading
import time
from dataclasses import dataclass, field

from db.models import Participant, Trial
from server.robot.telemetry import BusReader
from server.study.distraction import phone
from server.study.distraction.assignment import trial_task
from server.study.distraction.events import PhoneEventIn, record_events
from server.study.distraction.simulated_phone import SimPhoneConfig, schedule

log = logging.getLogger("hallway.distraction")
EXTRAS_KEY = "distraction_live"
KEEP_TRIALS = 32


@dataclass
class _TrialClock:
    t: float
    wall: float
    go_t: float | None = None
    pending: list[PhoneEventIn] = field(default_factory=list)


class DistractionLive:
    """Owns the bus subscription; ``now`` and ``go_time`` are safe to call from any thread."""

    def __init__(self, services) -> None:
        self.services = services
        settings = services.settings
        self.rate = float(settings.sim_speed) if settings.robot_link == "sim" else 1.0
        raw = getattr(settings, "sim_phone", None)
        self.sim_phone = SimPhoneConfig.model_validate(raw) if raw and settings.robot_link == "sim" else None
        self._clocks: dict[int, _TrialClock] = {}
        self._lock = threading.Lock()
        self._reader = BusReader(self._take, thread_name="distraction-live", join_s=5.0)

    def start(self) -> None:
        self._reader.start(self.services.bus, "distraction", mode="all")

    def stop(self) -> None:
        self._reader.stop()

    # ------------------------------------------------------------------ clock
    def now(self, trial_id: int) -> float | None:
        """The trial's time now (s on the frames' clock), or None before its first frame."""
        with self._lock:
            clock = self._clocks.get(trial_id)
            if clock is None:
                return None
            rate = self.rate if self.rate > 0 else 1.0
            return clock.t + max(0.0, time.time() - clock.wall) * rate

    def go_time(self, trial_id: int) -> float | None:
        with self._lock:
            clock = self._clocks.get(trial_id)
            return None if clock is None else clock.go_t

    # ------------------------------------------------------------------ thread
    def _take(self, items: list) -> None:
        touched = set()
        for item in items:
            frame = getattr(item, "frame", None)
            trial_id = getattr(item, "trial_id", None)
            if frame is None or trial_id is None:
                continue
            touched.add(trial_id)
            went = any(event.kind == "go" for event in frame.events)
            first_go = False
            with self._lock:
                clock = self._clocks.get(trial_id)
                if clock is None:
                    clock = self._clocks[trial_id] = _TrialClock(frame.t, getattr(item, "emitted_at", 0) or time.time())
                    while len(self._clocks) > KEEP_TRIALS:
                        self._clocks.pop(next(iter(self._clocks)))
                clock.t, clock.wall = frame.t, getattr(item, "emitted_at", 0) or time.time()
                if went and clock.go_t is None:  # the trial's go: later gos start later traversals
                    clock.go_t, first_go = frame.t, True
            if first_go and self.sim_phone is not None:
                self._plan_simulated(trial_id, frame.t)
        for trial_id in touched:
            self._send_due(trial_id)

    def _plan_simulated(self, trial_id: int, go_t: float) -> None:
        try:
            with self.services.session() as session:
                trial = session.get(Trial, trial_id)
                task = trial_task(session, trial_id)
                if trial is None or task is None or phone.live_phones(session, trial.participant_id):
                    return
                participant = session.get(Participant, trial.participant_id)
                events = schedule(
                    task.passage,
                    trial_id=trial_id,
                    start_t=go_t + task.start_offset_s,
                    config=self.sim_phone,
                    seed=trial.seed,
                )
            with self._lock:
                self._clocks[trial_id].pending = events
            log.info("simulated phone of %s: %d events planned for trial %s", participant.code, len(events), trial_id)
        except Exception:  # noqa: BLE001 - the simulated phone must never stop the live thread
            log.exception("simulated phone: planning trial %s failed", trial_id)

    def _send_due(self, trial_id: int) -> None:
        with self._lock:
            clock = self._clocks.get(trial_id)
            if clock is None or not clock.pending:
                return
            due = [e for e in clock.pending if e.t <= clock.t]
            clock.pending = [e for e in clock.pending if e.t > clock.t]
        if not due:
            return
        try:
            with self.services.session() as session:
                trial = session.get(Trial, trial_id)
                record_events(
                    session, participant_id=trial.participant_id, trial_id=trial_id, events=due, source="simulated"
                )
        except Exception:  # noqa: BLE001
            log.exception("simulated phone: recording events of trial %s failed", trial_id)


def start(services) -> DistractionLive:
    live = DistractionLive(services)
    live.start()
    services.extras[EXTRAS_KEY] = live
    return live


def stop(services) -> None:
    live = services.extras.pop(EXTRAS_KEY, None)
    if live is not None:
        live.stop()


def of(services) -> DistractionLive | None:
    return services.extras.get(EXTRAS_KEY)


def simulated_phone_on(services) -> bool:
    """Whether the simulated phone stands in for participants without a paired phone on this server."""
    running = of(services)
    return running is not None and running.sim_phone is not None
