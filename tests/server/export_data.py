"""A small Study 1 run through the real protocol with simulated trials, for the export tests.

Participants (all Study 1, five conditions, six traversals per trial):

- ``P001`` opts in to publishing; its first trial is recorded through the ``Recorder`` and carries a
  ``note`` event with free text; its second trial is interrupted (free-text reason) and repeated.
- ``P002`` does not opt in to publishing.
- ``P003`` opts in, then withdraws after its first trial.

Every post-trial page has a free-text comment ``COMMENT-<code>-<k>``; markers of free text are in
``FREE_TEXT``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from sqlalchemy import insert
from sqlmodel import Session

from controller import Event as FrameEvent
from controller import Frame
from db import make_session_factory
from db.models import Event, FrameChunk
from server.robot.frame_store import encode_chunk, record_event, split_by_second
from server.robot.recorder import Recorder, TrialFrame
from server.robot.telemetry import TelemetryBus
from server.study import (
    complete_step,
    finish_trial,
    interrupt_trial,
    prepare_trial,
    present_questionnaire,
    repeat_trial,
    start_trial,
    submit_questionnaire,
)
from server.study import participants as enrolment
from server.study.presets import STUDY_1
from server.study.studies import create_study
from tests.server.factories import run_trial, through_instructions

ACTOR = "experimenter"
NOTE_TEXT = "NOTE-SECRET-the participant mentioned their knee"
REASON_TEXT = "REASON-SECRET-participant tripped over the cable"
FREE_TEXT = ("COMMENT-", "NOTE-SECRET", "REASON-SECRET")


def post_trial_page(code: str, k: int, value: int) -> dict:
    rosas = ["capable", "responsive", "interactive", "reliable", "competent", "knowledgeable"]
    rosas += ["scary", "strange", "awkward", "dangerous", "awful", "aggressive"]
    tlx = ["mental", "physical", "temporal", "performance", "effort", "frustration"]
    return {
        "rosas": {item: value if i < 6 else 10 - value for i, item in enumerate(rosas)},
        "nasa_tlx": {item: 2 * value + i for i, item in enumerate(tlx)},
        "legibility": {"L1": 1 + k % 7, "L2": 7 - k % 7},
        "comment": {"comment": f"COMMENT-{code}-{k} it gave me space"},
    }


FINAL_PAGE = {"demographics": {"age": 24, "gender": "prefer_not_to_say", "robotics_familiarity": 3}}


@dataclass
class StudyData:
    study_id: int
    codes: dict[str, int]  # code -> participant id
    trials: dict[str, list[int]] = field(default_factory=dict)  # code -> trial ids in creation order
    recorded: dict[int, int] = field(default_factory=dict)  # trial id -> frames recorded
    scores: dict[tuple[str, int], int] = field(default_factory=dict)  # (code, k) -> answer value used


def chunk_rows(frames: list[Frame]) -> list[dict]:
    return [{"seq": i, **encode_chunk(group)} for i, group in enumerate(split_by_second(frames))]


def store_frames(session: Session, trial_id: int, frames: list[Frame], rows: list[dict]) -> None:
    """What ``append_frames`` writes, from chunk rows encoded once (the same trial reused is fast)."""
    session.execute(insert(FrameChunk.__table__), [{**row, "trial_id": trial_id} for row in rows])
    events = [{"trial_id": trial_id, "t": e.t, "kind": e.kind, "payload": e.payload} for f in frames for e in f.events]
    if events:
        session.execute(insert(Event.__table__), events)
    session.commit()


def build_study(engine, session: Session, frames: list[Frame], *, name: str | None = None) -> StudyData:
    definition = STUDY_1 if name is None else STUDY_1.model_copy(update={"name": name})
    study = create_study(session, definition, actor=ACTOR)
    rows = chunk_rows(frames)
    practice_frames = frames[:100]
    practice_rows = chunk_rows(practice_frames)
    data = StudyData(study.id, {})
    for code, publish in (("P001", True), ("P002", False), ("P003", True)):
        participant = enrolment.enrol_participant(session, study.id, {"code": code}, actor=ACTOR)
        data.codes[code] = participant.id
        data.trials[code] = []
        through_instructions(session, study, participant.id, publish=publish)
        practice = run_trial(
            session, participant.id, during=lambda t: store_frames(session, t.id, practice_frames, practice_rows)
        )
        data.trials[code].append(practice.id)
        data.recorded[practice.id] = len(practice_frames)
        n_trials = 1 if code == "P003" else len(participant.condition_order)
        for k in range(1, n_trials + 1):
            trial = prepare_trial(session, participant.id, actor=ACTOR)
            start_trial(session, trial.id, actor=ACTOR)
            if code == "P001" and k == 2:  # interrupted half-way, then repeated
                store_frames(session, trial.id, frames[:200], rows[:10])
                interrupt_trial(session, trial.id, actor=ACTOR, reason=REASON_TEXT)
                data.trials[code].append(trial.id)
                data.recorded[trial.id] = 200
                trial = repeat_trial(session, participant.id, actor=ACTOR, reason=REASON_TEXT)
                start_trial(session, trial.id, actor=ACTOR)
            if code == "P001" and k == 1:
                _record_with_recorder(engine, trial.id, frames)
                record_event(session, trial.id, FrameEvent(30.0, "note", {"text": NOTE_TEXT}))
            else:
                store_frames(session, trial.id, frames, rows)
            finish_trial(session, trial.id, actor=ACTOR)
            data.trials[code].append(trial.id)
            data.recorded[trial.id] = len(frames)
            value = 2 + (k + len(data.codes)) % 6
            data.scores[(code, k)] = value
            page = present_questionnaire(session, participant.id, actor=ACTOR)
            submit_questionnaire(session, participant.id, page.step, post_trial_page(code, k, value), actor="tablet")
        if code == "P003":
            enrolment.withdraw_participant(session, participant.id, actor=ACTOR, reason="asked to stop")
            continue
        page = present_questionnaire(session, participant.id, actor=ACTOR)
        submit_questionnaire(session, participant.id, page.step, FINAL_PAGE, actor="tablet")
        complete_step(session, participant.id, "debrief", actor=ACTOR)
    return data


def _record_with_recorder(engine, trial_id: int, frames: list[Frame]) -> None:
    bus = TelemetryBus()
    recorder = Recorder(bus, make_session_factory(engine))
    recorder.start()
    for frame in frames:
        bus.publish(TrialFrame(trial_id, frame))
    assert recorder.flush(30.0)
    status = recorder.stop()
    assert status["frames_committed"] == len(frames) and status["errors"] == 0
