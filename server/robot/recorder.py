"""The recorder: every frame published on the telemetry bus ends up in the database, in batches.

How the server uses it::

    recover_interrupted_trials(session)            # at server start, before any trial runs
    recorder = Recorder(bus, session_factory)
    recorder.start()                                # subscribes to the bus (mode="all") and starts writing
    ...
    bus.publish(TrialFrame(trial_id, frame))        # the controller-process manager, once per tick
    bus.publish(TrialEvent(trial_id, event))        # an operator event (go, e-stop) outside any frame
    recorder.flush()                                # before finishing a trial: everything so far committed
    ...
    recorder.stop()                                 # at shutdown: drains and commits what is left

What it guarantees:

- **Lossless.** It subscribes with ``mode="all"`` so the bus keeps every item for it. Frames that
  cannot be written yet (database busy or down) stay buffered in memory and are retried; nothing is
  discarded except frames for a trial that no longer exists (erased on request), which are logged and
  counted in ``status()["rejected"]``.
- **Batched, at most half a second lost.** Frames are written per trial with
  ``server.robot.frame_store.append_frames`` (chunks never span a whole-second boundary) in one transaction
  per trial per batch. A batch is committed once its oldest frame has waited ``commit_interval``
  (0.25 s by default), so with commits taking milliseconds a crash loses at most the last 0.5 s.
- **Never blocks the control loop.** ``bus.publish`` only appends to the recorder's queue; all
  database work happens on the recorder's own thread.
- **Says when it falls behind.** When more than ``behind_threshold`` frames are waiting, it writes a
  ``recorder_behind`` event into each affected trial (payload: backlog, threshold), writes everything
  it holds in one go, and writes ``recorder_caught_up`` once the backlog is below half the threshold.

Items on the bus that are neither ``TrialFrame`` nor ``TrialEvent`` (console status messages and the
like) are not the recorder's business and are skipped; a bare ``controller.types.Frame`` cannot be
attributed to a trial, so it is counted in ``status()["unattributed"]`` and logged as an error.

On restart, :func:`recover_interrupted_trials` marks every trial still ``running`` as ``interrupted``
(its frames are kept; the reason names the last recorded trial time), so the experimenter can repeat it.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

from sqlalchemy import func
from sqlalchemy import select as sa_select
from sqlmodel import Session, select

from controller import Event as FrameEvent
from controller import Frame, jsonable
from db.models import Event, FrameChunk, Trial, TrialStatus
from server.errors import NotFoundError
from server.robot.frame_store import append_frames
from server.robot.telemetry import Subscription, TelemetryBus
from server.study import end_trial

log = logging.getLogger(__name__)

SUBSCRIPTION_NAME = "recorder"
BEHIND_EVENT = "recorder_behind"
CAUGHT_UP_EVENT = "recorder_caught_up"


@dataclass(frozen=True)
class TrialFrame:
    """What the controller-process manager publishes each tick: one frame of one trial."""

    trial_id: int
    frame: Frame


@dataclass(frozen=True)
class TrialEvent:
    """An event of one trial that did not come inside a frame (operator go, e-stop, note)."""

    trial_id: int
    event: FrameEvent


@dataclass(frozen=True)
class CommitInfo:
    """One committed batch of one trial, as passed to ``on_commit``."""

    trial_id: int
    frames: int
    events: int
    frames_total: int
    last_t: float | None
    at: float


@dataclass
class _Pending:
    frames: list[Frame] = field(default_factory=list)
    events: list[FrameEvent] = field(default_factory=list)
    since: float | None = None  # monotonic time the oldest pending item arrived
    behind: bool = False
    behind_since: float = 0.0

    def last_t(self) -> float:
        times = [f.t for f in self.frames[-1:]] + [e.t for e in self.events[-1:]]
        return max(times) if times else 0.0


def _clean(event: FrameEvent) -> FrameEvent:
    """The event with a strict-JSON payload (numpy values, tuples, NaN -> null), so no payload can make
    a batch unwritable (PostgreSQL's JSON refuses NaN; the database would refuse it on every retry)."""
    payload = jsonable(event.payload)
    return FrameEvent(float(event.t), str(event.kind), payload if isinstance(payload, dict) else {"value": payload})


def _clean_frame(frame: Frame) -> Frame:
    return replace(frame, events=tuple(_clean(e) for e in frame.events)) if frame.events else frame


def _check_positive(name: str, value: float) -> float:
    if not isinstance(value, int | float) or not value > 0:
        raise ValueError(f"{name} must be > 0, got {value!r}")
    return float(value)


class Recorder:
    """Writes the trials' frames and events from a :class:`TelemetryBus` to the database.

    Args:
        bus: the server's telemetry bus.
        session_factory: a callable returning a new SQLModel ``Session`` (``db.make_session_factory``).
        commit_interval: longest time (s) a received frame waits before its batch is committed.
        behind_threshold: frames waiting beyond which a ``recorder_behind`` event is written; None for a
            producer that publishes whole trials at once (a virtual study), whose backlog is by design.
        retry_interval: first wait (s) before retrying after a database error; doubles up to 5 s.
        on_commit: called on the recorder's thread after each committed batch with a ``CommitInfo``
            (for the console's status panel and tests); an exception in it is logged and ignored.
        clock: monotonic clock (tests may pass their own).
    """

    def __init__(
        self,
        bus: TelemetryBus,
        session_factory: Callable[[], Session],
        *,
        commit_interval: float = 0.25,
        behind_threshold: int | None = 100,
        retry_interval: float = 0.2,
        on_commit: Callable[[CommitInfo], None] | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.bus = bus
        self.session_factory = session_factory
        self.commit_interval = _check_positive("commit_interval", commit_interval)
        if behind_threshold is not None and (
            isinstance(behind_threshold, bool) or not isinstance(behind_threshold, int) or behind_threshold < 1
        ):
            raise ValueError(f"behind_threshold must be an integer >= 1 or None, got {behind_threshold!r}")
        self.behind_threshold = behind_threshold
        self.retry_interval = _check_positive("retry_interval", retry_interval)
        self.on_commit = on_commit
        self.clock = clock
        self._subscription: Subscription | None = None
        self._thread: threading.Thread | None = None
        self._stopping = threading.Event()
        self._lock = threading.Lock()
        self._flush_waiters: list[threading.Event] = []
        self._pending: dict[int, _Pending] = {}
        self._retry_at = 0.0
        self._retry_wait = self.retry_interval
        self._stats: dict[str, Any] = {
            "frames_committed": 0,
            "events_committed": 0,
            "batches": 0,
            "errors": 0,
            "last_error": None,
            "rejected": 0,
            "unattributed": 0,
            "skipped": 0,
            "behind_events": 0,
            "last_commit_at": None,
        }
        self._frames_total: dict[int, int] = {}

    # Lifecycle ------------------------------------------------------------------------------------------

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def start(self) -> None:
        """Subscribe to the bus (lossless) and start the writer thread. Frames published before are not seen.

        At server start, call :func:`recover_interrupted_trials` first.
        """
        if self.running:
            raise RuntimeError("the recorder is already running")
        self._stopping.clear()
        self._subscription = self.bus.subscribe(SUBSCRIPTION_NAME, mode="all")
        self._thread = threading.Thread(target=self._run, name="recorder", daemon=True)
        self._thread.start()

    def stop(self, timeout: float = 10.0) -> dict[str, Any]:
        """Stop taking new items, commit everything received, and return :meth:`status`.

        If the database still refuses the writes after ``timeout`` seconds the thread is left retrying
        (it is a daemon thread) and the returned status shows the frames still ``pending``.
        """
        if self._thread is None:
            return self.status()
        self._stopping.set()
        self._thread.join(timeout)
        if self._thread.is_alive():
            log.error("recorder: %d frames still not committed after %.1f s", self.status()["pending"], timeout)
        else:
            self._thread = None
        return self.status()

    def flush(self, timeout: float = 5.0) -> bool:
        """Block until every item published before this call is committed; False on timeout.

        The manager calls it after the last frame of a trial and before marking the trial completed.
        """
        if not self.running:
            return not self._pending_count()
        waiter = threading.Event()
        with self._lock:
            self._flush_waiters.append(waiter)
        return waiter.wait(timeout)

    def status(self) -> dict[str, Any]:
        """Health for the console: backlog on the bus, frames pending, totals, errors, behind trials."""
        with self._lock:
            stats = dict(self._stats)
            stats["pending"] = sum(len(p.frames) for p in self._pending.values())
            stats["behind_trials"] = sorted(tid for tid, p in self._pending.items() if p.behind)
        stats["backlog"] = self._subscription.backlog if self._subscription is not None else 0
        stats["running"] = self.running
        return stats

    # Writer thread --------------------------------------------------------------------------------------

    def _pending_count(self) -> int:
        with self._lock:
            return sum(len(p.frames) + len(p.events) for p in self._pending.values())

    def _run(self) -> None:
        subscription = self._subscription
        assert subscription is not None
        try:
            while not self._stopping.is_set():
                waiters = self._take_waiters()
                self._take(subscription.get(timeout=0 if waiters else self._wait_time()))
                now = self.clock()
                if (waiters or self._oldest_age(now) >= self.commit_interval) and now >= self._retry_at:
                    self._commit_all()
                self._release(waiters)
            subscription.close()  # nothing new arrives from here on; write what is left
            self._take(subscription.get(timeout=0))
            while True:
                waiters = self._take_waiters()
                if self.clock() >= self._retry_at:
                    self._commit_all()
                if not self._pending_count():
                    self._release(waiters)
                    return
                self._release(waiters)
                time.sleep(0.05)
        except Exception:  # a bug here must be loud, never silent
            log.exception("recorder: writer thread failed")
            raise

    def _take_waiters(self) -> list[threading.Event]:
        with self._lock:
            waiters, self._flush_waiters = self._flush_waiters, []
        return waiters

    def _release(self, waiters: list[threading.Event]) -> None:
        """Wake flush() callers once nothing is pending; otherwise keep them waiting a little longer."""
        if not waiters:
            return
        if not self._pending_count():
            for waiter in waiters:
                waiter.set()
            return
        with self._lock:
            self._flush_waiters.extend(waiters)
        time.sleep(0.02)

    def _wait_time(self) -> float:
        now = self.clock()
        age = self._oldest_age(now)
        wait = self.commit_interval - age if age > 0 else self.commit_interval
        if self._retry_at > now:
            wait = max(wait, self._retry_at - now)
        return min(max(wait, 0.005), 0.1)

    def _oldest_age(self, now: float) -> float:
        with self._lock:
            starts = [p.since for p in self._pending.values() if p.since is not None]
        return now - min(starts) if starts else 0.0

    def _take(self, items: list[Any]) -> None:
        if not items:
            return
        now = self.clock()
        with self._lock:
            for item in items:
                if isinstance(item, TrialFrame):
                    pending = self._pending.setdefault(item.trial_id, _Pending())
                    pending.frames.append(item.frame)
                elif isinstance(item, TrialEvent):
                    pending = self._pending.setdefault(item.trial_id, _Pending())
                    pending.events.append(item.event)
                elif isinstance(item, Frame):
                    self._stats["unattributed"] += 1
                    if self._stats["unattributed"] == 1 or self._stats["unattributed"] % 1000 == 0:
                        log.error(
                            "recorder: %d frames published without a trial id (publish TrialFrame)",
                            self._stats["unattributed"],
                        )
                    continue
                else:
                    self._stats["skipped"] += 1
                    continue
                if pending.since is None:
                    pending.since = now
            self._note_backlog(now)

    def _note_backlog(self, now: float) -> None:
        """Mark trials behind / caught up (called with the lock held)."""
        if self.behind_threshold is None:
            return
        waiting = sum(len(p.frames) for p in self._pending.values())
        if self._subscription is not None:
            waiting += self._subscription.backlog
        for pending in self._pending.values():
            if not pending.behind and waiting > self.behind_threshold and pending.frames:
                pending.behind, pending.behind_since = True, now
                pending.events.append(
                    FrameEvent(
                        pending.last_t(),
                        BEHIND_EVENT,
                        {"backlog": waiting, "threshold": self.behind_threshold},
                    )
                )
                self._stats["behind_events"] += 1
                log.warning("recorder: %d frames waiting (threshold %d); catching up", waiting, self.behind_threshold)

    def _commit_all(self) -> None:
        with self._lock:
            trial_ids = [tid for tid, p in self._pending.items() if p.frames or p.events]
        failed = False
        for trial_id in trial_ids:
            failed |= not self._commit_trial(trial_id)
        if failed:
            self._retry_at = self.clock() + self._retry_wait
            self._retry_wait = min(self._retry_wait * 2, 5.0)
        else:
            self._retry_wait = self.retry_interval
            self._retry_at = 0.0
            self._check_caught_up()

    def _check_caught_up(self) -> None:
        backlog = self._subscription.backlog if self._subscription is not None else 0
        if self.behind_threshold is None or backlog >= self.behind_threshold / 2:
            return
        now = self.clock()
        with self._lock:
            for pending in self._pending.values():
                if pending.behind:
                    pending.behind = False
                    pending.events.append(
                        FrameEvent(
                            pending.last_t(),
                            CAUGHT_UP_EVENT,
                            {"backlog": backlog, "behind_for_s": round(now - pending.behind_since, 3)},
                        )
                    )
                    if pending.since is None:
                        pending.since = now

    def _commit_trial(self, trial_id: int) -> bool:
        with self._lock:
            pending = self._pending[trial_id]
            frames, events = list(pending.frames), list(pending.events)
        try:
            frames = [_clean_frame(frame) for frame in frames]
            events = [_clean(event) for event in events]
            with self.session_factory() as session:
                for event in events:
                    session.add(Event(trial_id=trial_id, t=float(event.t), kind=event.kind, payload=event.payload))
                if frames:
                    append_frames(session, trial_id, frames, chunk_seconds=1.0)  # commits the events too
                else:
                    if session.get(Trial, trial_id) is None:
                        raise NotFoundError("trial", trial_id)
                    session.commit()
        except NotFoundError:
            with self._lock:
                self._stats["rejected"] += len(frames) + len(events)
                self._drop(trial_id, len(frames), len(events))
            log.error(
                "recorder: trial %s does not exist (erased?); %d frames and %d events not recorded",
                trial_id,
                len(frames),
                len(events),
            )
            return True
        except Exception as error:
            with self._lock:
                self._stats["errors"] += 1
                self._stats["last_error"] = f"{type(error).__name__}: {error}"[:500]
            log.exception("recorder: writing trial %s failed; %d frames kept for retry", trial_id, len(frames))
            return False
        now = self.clock()
        with self._lock:
            self._drop(trial_id, len(frames), len(events))
            total = self._frames_total.get(trial_id, 0) + len(frames)
            self._frames_total[trial_id] = total
            self._stats["frames_committed"] += len(frames)
            self._stats["events_committed"] += len(events)
            self._stats["batches"] += 1
            self._stats["last_commit_at"] = now
        if self.on_commit is not None:
            info = CommitInfo(trial_id, len(frames), len(events), total, frames[-1].t if frames else None, now)
            try:
                self.on_commit(info)
            except Exception:
                log.exception("recorder: on_commit callback failed")
        return True

    def _drop(self, trial_id: int, n_frames: int, n_events: int) -> None:
        """Forget the first items of a trial's pending batch once they are handled (lock held)."""
        pending = self._pending[trial_id]
        del pending.frames[:n_frames]
        del pending.events[:n_events]
        if not pending.frames and not pending.events:
            pending.since = None
            if not pending.behind:
                del self._pending[trial_id]
        else:
            pending.since = self.clock()


@dataclass(frozen=True)
class RecoveredTrial:
    """A trial found ``running`` at start-up and marked ``interrupted``."""

    trial_id: int
    frames: int
    last_t: float | None


def recover_interrupted_trials(session: Session, *, actor: str = "recorder") -> list[RecoveredTrial]:
    """Mark every trial left ``running`` (the server or recorder died) as ``interrupted``; frames are kept.

    Call once at server start, before the recorder starts. Each change is audited (``trial_end`` with
    ``status="interrupted"`` and ``recovered=True``). Returns what was recovered, oldest trial first.
    """
    chunk = FrameChunk.__table__.c
    running = list(session.exec(select(Trial).where(Trial.status == TrialStatus.RUNNING.value).order_by(Trial.id)))
    recovered = []
    for trial in running:
        frames, last_t = session.execute(
            sa_select(func.coalesce(func.sum(chunk.n_frames), 0), func.max(chunk.t_end)).where(
                chunk.trial_id == trial.id
            )
        ).one()
        where = f"up to t = {last_t:.2f} s" if last_t is not None else "none"
        end_trial(
            session,
            trial,
            TrialStatus.INTERRUPTED,
            actor=actor,
            status_reason=f"server stopped while the trial was running; recorded frames kept ({where})",
            recovered=True,
            frames=int(frames),
            last_t=last_t,
        )
        recovered.append(RecoveredTrial(trial.id, int(frames), last_t))
    session.commit()
    for item in recovered:
        log.warning(
            "recorder: trial %s was left running; marked interrupted (%d frames kept)", item.trial_id, item.frames
        )
    return recovered


__all__ = [
    "BEHIND_EVENT",
    "CAUGHT_UP_EVENT",
    "CommitInfo",
    "RecoveredTrial",
    "Recorder",
    "TrialEvent",
    "TrialFrame",
    "recover_interrupted_trials",
]
