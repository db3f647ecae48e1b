"""A recorded trial as the view needs it: frames, geometry, the database's events and encounter markers.

The timeline's closest-approach markers come from the same pipeline as the trial measures
(``analysis.pair_series`` then ``analysis.segment_encounters`` on the raw tracking samples), so the
view jumps to the instant the analysis reports; without raw samples the 20 Hz observations are used.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from sqlmodel import Session, select

from analysis import pair_series, segment_encounters
from db.models import Event, Participant, Trial
from server.errors import found
from server.robot.frame_store import read_frames, read_poses
from server.viewer.track import Track, TrialInfo, build_track

CLOSEST_APPROACH = "closest_approach"
# Kinds marked on the timeline and offered as jump targets (all events stay in ``RecordedTrial.events``).
MARK_KINDS = (
    "go",
    "traversal_start",
    CLOSEST_APPROACH,
    "estop",
    "estop_reset",
    "controller_error",
    "watchdog",
    # the distraction phone (Study 2): passage start/stall/end, each question shown and answered
    "distraction_audio_started",
    "distraction_audio_stalled",
    "distraction_audio_ended",
    "distraction_question_shown",
    "distraction_answer",
)


@dataclass(frozen=True)
class TimelineEvent:
    """One instant on the timeline; ``label`` is what the jump list shows."""

    t: float
    kind: str
    label: str
    payload: dict[str, Any] = field(default_factory=dict)


@dataclass
class RecordedTrial:
    """Everything replay and compare show of one stored trial."""

    trial_id: int
    info: TrialInfo
    track: Track
    events: list[TimelineEvent]
    go_times: np.ndarray
    closest: list[TimelineEvent]

    @property
    def marks(self) -> list[TimelineEvent]:
        """Jump targets in time order: the marked kinds, one per (t, kind), plus closest approaches."""
        seen: set[tuple[float, str]] = set()
        out = []
        for event in sorted([*self.events, *self.closest], key=lambda e: (e.t, e.kind)):
            if event.kind in MARK_KINDS and (event.t, event.kind) not in seen:
                seen.add((event.t, event.kind))
                out.append(event)
        return out


def go_times_of(events: list[TimelineEvent]) -> np.ndarray:
    """Distinct go signals in time order (the runner may log one go twice at the same instant)."""
    return np.unique(np.array([e.t for e in events if e.kind == "go"], dtype=np.float64))


def closest_approaches(track: Track, poses: dict[str, np.ndarray], go_times: np.ndarray) -> list[TimelineEvent]:
    """One marker per encounter and person at the closest approach, with the separation there."""
    out: list[TimelineEvent] = []
    if not go_times.size or not len(track):
        return out
    for k, name in enumerate(track.human_ids):
        robot, human = poses.get("robot"), poses.get(name)
        try:
            if robot is not None and human is not None and len(robot) > 3 and len(human) > 3:
                series = pair_series(robot[:, 0], robot[:, 1:3], human[:, 0], human[:, 1:3])
                t, pr, ph, sep = series["t"], series["robot_xy"], series["human_xy"], series["separation"]
            else:
                raise ValueError("no raw tracking samples")
        except ValueError:
            seen = ~np.isnan(track.humans[:, k, 0])
            t, pr, ph = track.t[seen], track.robot[seen, :2], track.humans[seen, k, :2]
            sep = np.hypot(*(pr - ph).T)
        if t.size < 2 or not np.all(np.diff(t) > 0):
            continue  # no usable time series for this person: no markers rather than no replay
        for enc in segment_encounters(t, pr, ph, go_times):
            distance = float(sep[min(int(np.searchsorted(t, enc.t_c)), sep.size - 1)])
            label = f"closest approach {enc.index + 1} ({name}, {distance:.2f} m)"
            payload = {"encounter": enc.index, "human": name, "separation_m": distance, "passed": enc.passed}
            out.append(TimelineEvent(enc.t_c, CLOSEST_APPROACH, label, payload))
    return out


def _label(kind: str, payload: dict[str, Any], ordinal: int) -> str:
    if kind in ("go", "traversal_start"):
        return f"{kind.replace('_', ' ')} {ordinal}"
    if kind.startswith("distraction_"):
        detail = " ".join(str(payload[k]) for k in ("question_id", "option") if payload.get(k) is not None)
        return f"phone: {kind.removeprefix('distraction_').replace('_', ' ')}" + (f" {detail}" if detail else "")
    reason = payload.get("reason")
    return f"{kind.replace('_', ' ')}" + (f": {reason}" if reason else "")


def load_trial(session: Session, trial_id: int) -> RecordedTrial:
    """Read one trial for replay: frames, stored geometry, events in database order, encounter markers.

    Raises:
        NotFoundError: no such trial.
    """
    trial = found(session.get(Trial, trial_id), "trial", trial_id)
    participant = session.get(Participant, trial.participant_id)
    title = f"{participant.code if participant else '?'} · trial {trial.index} · {trial.condition or 'practice'}"
    info = TrialInfo.from_config(trial.controller_config or {}, title=title)
    track = build_track(read_frames(session, trial_id))
    rows = session.exec(select(Event).where(Event.trial_id == trial_id).order_by(Event.t, Event.id)).all()
    counts: dict[str, int] = {}
    last: dict[str, float] = {}
    events = []
    for row in rows:
        if last.get(row.kind) != row.t:  # a go logged twice at one instant is still one go
            counts[row.kind] = counts.get(row.kind, 0) + 1
        last[row.kind] = row.t
        events.append(TimelineEvent(row.t, row.kind, _label(row.kind, row.payload, counts[row.kind]), row.payload))
    go_times = go_times_of(events)
    closest = closest_approaches(track, read_poses(session, trial_id), go_times)
    return RecordedTrial(trial_id, info, track, events, go_times, closest)
