"""What an export may contain and the recorded data it is built from.

Who is exported: the study's included participants (``server.study.participants.included_participants``:
not withdrawn, not excluded). In *publishable* mode, additionally only those whose latest consent
agrees to publishing (``Consent.publish_opt_in``), and no free text at all: answers to ``text`` items,
trial status reasons and ``note`` events are left out.

Trial data are read straight from the frame chunks' packed arrays (``server.robot.frame_store``), never by
rebuilding ``Frame`` objects: the raw tracking samples per agent (``read_poses``), the 20 Hz robot
state and commands (the ``state`` container) and the event table.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from sqlalchemy import select as sa_select
from sqlmodel import Session, select

from db.models import Consent, Event, FrameChunk, Participant, Study, Trial
from server.errors import ConflictError, found
from server.robot.frame_store import read_poses, unpack_arrays
from server.study.participants import included_participants
from server.study.studies import get_study
from server.study.virtual import is_virtual

#: Event kinds whose payload may hold an experimenter's free text; left out of publishable exports.
FREE_TEXT_EVENT_KINDS = ("note",)
ROBOT = "robot"


@dataclass(frozen=True)
class ExportScope:
    """The participants an export covers and why the others are not in it."""

    study: Study
    publishable: bool
    participants: list[Participant]
    left_out: dict[str, int] = field(default_factory=dict)

    @property
    def codes(self) -> list[str]:
        return [p.code for p in self.participants]


def latest_consents(session: Session, participant_ids: list[int]) -> dict[int, Consent]:
    """The most recent consent row of each participant (consent rows are append-only)."""
    if not participant_ids:
        return {}
    rows = session.exec(select(Consent).where(Consent.participant_id.in_(participant_ids)).order_by(Consent.id))
    return {row.participant_id: row for row in rows}


def publish_opt_in(consent: Consent | None) -> bool:
    return bool(consent is not None and consent.agreed and consent.publish_opt_in)


def refuse_virtual(study: Study) -> None:
    """Virtual (simulated) studies never leave through a real-data export."""
    if is_virtual(study):
        raise ConflictError(
            f"study {study.name!r} is a virtual study (simulated participants); its data never leave as real data"
        )


def export_scope(session: Session, study_id: int, *, publishable: bool, allow_virtual: bool = False) -> ExportScope:
    """The participants of ``study_id`` an export includes (see the module docstring).

    A virtual study is refused unless ``allow_virtual`` (only the virtual study's own report asks for it).
    """
    study = get_study(session, study_id)
    if not allow_virtual:
        refuse_virtual(study)
    everyone = list(session.exec(select(Participant).where(Participant.study_id == study_id)))
    included = included_participants(session, study_id)
    left_out = {"withdrawn_or_excluded": len(everyone) - len(included)}
    if publishable:
        consents = latest_consents(session, [p.id for p in included])
        opted_in = [p for p in included if publish_opt_in(consents.get(p.id))]
        left_out["not_opted_in_to_publishing"] = len(included) - len(opted_in)
        included = opted_in
    return ExportScope(study, publishable, included, left_out)


def check_trial_exportable(session: Session, trial_id: int, *, publishable: bool) -> tuple[Trial, Participant]:
    """The trial and its participant, if the participant's data may be exported.

    Raises:
        NotFoundError: no such trial.
        ConflictError: the participant is withdrawn or excluded, or (publishable) did not opt in.
    """
    trial = found(session.get(Trial, trial_id), "trial", trial_id)
    participant = session.get(Participant, trial.participant_id)
    refuse_virtual(session.get(Study, participant.study_id))
    if not participant.active:
        raise ConflictError(f"participant {participant.code} is {participant.status}; their data are not exported")
    if publishable and not publish_opt_in(latest_consents(session, [participant.id]).get(participant.id)):
        raise ConflictError(
            f"participant {participant.code} did not opt in to data publishing; no publishable export of their trials"
        )
    return trial, participant


def participant_trials(session: Session, participant_ids: list[int]) -> dict[int, list[Trial]]:
    """Every trial attempt of each participant, ordered by index then attempt."""
    found: dict[int, list[Trial]] = {pid: [] for pid in participant_ids}
    if not participant_ids:
        return found
    query = select(Trial).where(Trial.participant_id.in_(participant_ids)).order_by(Trial.index, Trial.attempt)
    for trial in session.exec(query):
        found[trial.participant_id].append(trial)
    return found


def analysis_trials(trials: list[Trial]) -> list[Trial]:
    """The trial per condition slot that counts: the latest attempt not superseded (practice excluded)."""
    latest: dict[int, Trial] = {}
    for trial in trials:
        counts = trial.index >= 1 and not trial.superseded
        if counts and (trial.index not in latest or trial.attempt > latest[trial.index].attempt):
            latest[trial.index] = trial
    return [latest[index] for index in sorted(latest)]


@dataclass
class TrialData:
    """The recorded data of one trial, as arrays.

    ``poses``: agent -> ``(n, 4)`` of t, x, y, yaw (raw tracking samples, e.g. 120 Hz).
    ``ticks``: ``tick``, ``t``, ``robot`` ``(n, 6)`` x, y, yaw, v, omega, age, ``command`` ``(n, 2)``,
    ``latency_ms`` (one row per control tick, e.g. 20 Hz). ``events``: event rows ordered by time.
    """

    trial: Trial
    participant: Participant
    poses: dict[str, np.ndarray]
    ticks: dict[str, np.ndarray]
    events: list[Event]

    @property
    def n_frames(self) -> int:
        return int(self.ticks["t"].shape[0])

    def human_agents(self) -> list[str]:
        return sorted(agent for agent in self.poses if agent != ROBOT)


_TICK_KEYS = ("tick", "t", "robot", "command", "latency_ms")


def read_ticks(session: Session, trial_id: int) -> dict[str, np.ndarray]:
    """The per-tick robot state and commands of a trial, without decoding debug or poses."""
    chunk = FrameChunk.__table__.c
    query = sa_select(chunk.state).where(chunk.trial_id == trial_id).order_by(chunk.seq)
    parts: dict[str, list[np.ndarray]] = {key: [] for key in _TICK_KEYS}
    for (blob,) in session.execute(query):
        arrays = unpack_arrays(blob)
        for key in _TICK_KEYS:
            parts[key].append(arrays[key])
    empty = {"tick": (0,), "t": (0,), "robot": (0, 6), "command": (0, 2), "latency_ms": (0,)}
    return {
        key: np.concatenate(values) if values else np.zeros(empty[key], dtype=np.int64 if key == "tick" else float)
        for key, values in parts.items()
    }


def read_events(session: Session, trial_id: int, *, publishable: bool = False) -> list[Event]:
    query = select(Event).where(Event.trial_id == trial_id).order_by(Event.t, Event.id)
    events = list(session.exec(query))
    if publishable:
        events = [e for e in events if e.kind not in FREE_TEXT_EVENT_KINDS]
    return events


def load_trial_data(session: Session, trial: Trial, participant: Participant, *, publishable: bool) -> TrialData:
    return TrialData(
        trial=trial,
        participant=participant,
        poses=read_poses(session, trial.id),
        ticks=read_ticks(session, trial.id),
        events=read_events(session, trial.id, publishable=publishable),
    )


def go_times(events: list[Event]) -> np.ndarray:
    """Times of the go signals (``go`` events), sorted, repeated times once."""
    return np.unique(np.array([e.t for e in events if e.kind == "go"], dtype=float))


def increasing(samples: np.ndarray) -> np.ndarray:
    """Rows of a ``(n, k)`` sample array (time first) whose time is finite and strictly increasing.

    Motion-capture streams can repeat a timestamp at a packet boundary; the first sample is kept.
    """
    if samples.shape[0] == 0:
        return samples
    t = samples[:, 0]
    keep = np.isfinite(t)
    running = np.maximum.accumulate(np.where(keep, t, -np.inf))
    previous = np.concatenate([[-np.inf], running[:-1]])
    return samples[keep & (t > previous)]
