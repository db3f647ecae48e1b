"""Read models for the console and the tablet, and the tablet's page-by-page saving.

The console sees a participant's whole timeline; the tablet sees only its participant's current step,
built here from the protocol state, so what a tablet can read is decided in one place. Questionnaire
steps are shown one instrument per page: each page is validated and saved as a draft when the
participant moves on, and the last page submits the step through ``submit_questionnaire``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from sqlalchemy import func
from sqlalchemy import select as sa_select
from sqlmodel import Session, delete, select

from db.models import (
    AnswerDraft,
    Consent,
    ConsentPublic,
    Event,
    EventPublic,
    FrameChunk,
    ParticipantPublic,
    Trial,
    TrialPublic,
    utcnow,
)
from server.errors import InvalidAnswersError, InvalidInputError, StepConflictError, found
from server.robot import practice
from server.robot.frame_store import read_poses
from server.schemas import (
    EventsPublic,
    StepPublic,
    TabletInstrument,
    TabletItem,
    TabletState,
    TimelinePublic,
    TrajectoryPublic,
    TrialDetail,
)
from server.study import tablet_texts as texts
from server.study.consent import declined
from server.study.dashboard import questionnaire_progress
from server.study.instruments import check_instrument, get_instrument
from server.study.participants import get_participant
from server.study.plan import FINAL_QUESTIONNAIRE, SessionState, session_state
from server.study.questionnaires import present_questionnaire, submit_questionnaire

# Console ------------------------------------------------------------------------------------------------


def _latest_trials(session: Session, participant_id: int) -> dict[int, Trial]:
    latest: dict[int, Trial] = {}
    for trial in session.exec(select(Trial).where(Trial.participant_id == participant_id).order_by(Trial.attempt)):
        latest[trial.index] = trial
    return latest


def participant_timeline(session: Session, participant_id: int) -> TimelinePublic:
    """Every planned step with its state, the current trial attempt and the latest consent."""
    state = session_state(session, participant_id)
    trials = _latest_trials(session, participant_id)
    steps = []
    for planned in state.plan:
        row = state.done.get(planned.key)
        if row is not None:
            kind = "skipped" if row.outcome == "skipped" else "done"
        elif state.current is not None and planned.key == state.current.key and state.participant.active:
            kind = "current"
        else:
            kind = "upcoming"
        trial = trials.get(planned.trial_index) if planned.kind == "trial" else None
        steps.append(
            StepPublic(
                key=planned.key,
                kind=planned.kind,
                trial_index=planned.trial_index,
                condition=planned.condition,
                state=kind,
                reason=row.reason if row else None,
                completed_at=row.completed_at if row else None,
                trial_status=trial.status if trial else None,
            )
        )
    consent = session.exec(
        select(Consent).where(Consent.participant_id == participant_id).order_by(Consent.id.desc())
    ).first()
    return TimelinePublic(
        participant=ParticipantPublic.model_validate(state.participant.model_dump()),
        study_id=state.study.id,
        study_name=state.study.name,
        step=state.step,
        steps=steps,
        trial=TrialPublic.model_validate(state.trial.model_dump()) if state.trial else None,
        consent=ConsentPublic.model_validate(consent.model_dump()) if consent else None,
        practice_end=_practice_end(state),
        questionnaire=questionnaire_progress(session, participant_id, state.current)
        if state.participant.active
        else None,
    )


def _practice_end(state) -> str | None:
    """How the practice round will end, from its trial's configuration (or the study's practice preset)."""
    step = state.current
    if step is None or step.kind != "trial" or step.trial_index != 0:
        return None
    config = state.trial.controller_config if state.trial else state.study.practice_preset
    return practice.describe(config)


def get_trial(session: Session, trial_id: int) -> Trial:
    return found(session.get(Trial, trial_id), "trial", trial_id)


def trial_detail(session: Session, trial_id: int) -> TrialDetail:
    """A trial with who ran it and how much of it is recorded."""
    trial = get_trial(session, trial_id)
    participant = get_participant(session, trial.participant_id)
    chunk = FrameChunk.__table__.c
    frames, last_t = session.execute(
        sa_select(func.coalesce(func.sum(chunk.n_frames), 0), func.max(chunk.t_end)).where(chunk.trial_id == trial_id)
    ).one()
    events = session.exec(select(func.count()).select_from(Event).where(Event.trial_id == trial_id)).one()
    return TrialDetail(
        **trial.model_dump(),
        participant_code=participant.code,
        study_id=participant.study_id,
        frames=int(frames),
        events=int(events),
        last_t=last_t,
    )


def trial_events(session: Session, trial_id: int, *, kinds: list[str] | None = None) -> EventsPublic:
    get_trial(session, trial_id)
    query = select(Event).where(Event.trial_id == trial_id)
    if kinds:
        query = query.where(Event.kind.in_(kinds))
    rows = list(session.exec(query.order_by(Event.t, Event.id)))
    return EventsPublic(data=[EventPublic.model_validate(row.model_dump()) for row in rows], count=len(rows))


def trial_trajectory(session: Session, trial_id: int, *, max_points: int) -> TrajectoryPublic:
    """Recorded poses per agent, evenly thinned (a top-down path plot needs hundreds, not 19,000)."""
    get_trial(session, trial_id)
    agents = {}
    for agent, samples in read_poses(session, trial_id).items():
        samples = samples[np.isfinite(samples).all(axis=1)]
        if len(samples) > max_points:
            samples = samples[np.linspace(0, len(samples) - 1, max_points).round().astype(int)]
        agents[agent] = np.round(samples, 4).tolist()
    return TrajectoryPublic(trial_id=trial_id, agents=agents)


# Tablet -------------------------------------------------------------------------------------------------


def _position(state: SessionState) -> str:
    step = state.current
    trials = sum(1 for p in state.plan if p.kind == "trial" and p.trial_index)
    if step is None:
        return ""
    if step.kind == "trial":
        return "Practice round" if step.trial_index == 0 else f"Trial {step.trial_index} of {trials}"
    if step.kind == "questionnaire" and step.trial_index:
        return f"Questions about trial {step.trial_index} of {trials}"
    return ""


def _tablet_items(instrument, order: list[str]) -> list[TabletItem]:
    items = []
    for item_id in order:
        item = instrument.item(item_id)
        items.append(
            TabletItem(
                id=item.id,
                text=item.text,
                kind=item.kind,
                min=item.min,
                max=item.max,
                anchors=dict(item.anchors),
                choices=[{"value": c.value, "label": c.label} for c in item.choices],
                required=item.required,
                max_length=item.max_length,
            )
        )
    return items


def _drafts(session: Session, participant_id: int, step: str) -> dict[str, dict[str, Any]]:
    rows = session.exec(
        select(AnswerDraft).where(AnswerDraft.participant_id == participant_id, AnswerDraft.step == step)
    )
    return {row.instrument: dict(row.answers) for row in rows}


def tablet_state(session: Session, participant_id: int, *, actor: str) -> TabletState:
    """What the participant's tablet shows now. Showing a questionnaire fixes its item order (stored)."""
    state = session_state(session, participant_id)
    code = state.participant.code
    if declined(state.participant):
        return TabletState(
            participant_code=code, step="declined", kind="declined", title=texts.DONE_TITLE, text=texts.declined()
        )
    if not state.participant.active:
        return TabletState(
            participant_code=code, step=state.step, kind="inactive", title=texts.DONE_TITLE, text=texts.inactive()
        )
    step = state.current
    if step is None:
        return TabletState(
            participant_code=code, step=state.step, kind="completed", title=texts.DONE_TITLE, text=texts.finished()
        )
    study = state.study
    position = _position(state)
    if step.kind == "consent":
        latest = session.exec(
            select(Consent).where(Consent.participant_id == participant_id).order_by(Consent.id.desc())
        ).first()
        consent = {
            "form_version": study.consent_form_version,
            "form_sha256": study.consent_form_sha256,
            "text": study.consent_form_text,
            "opt_ins": study.consent_opt_ins,
            "refused": bool(latest is not None and not latest.agreed),
        }
        return TabletState(participant_code=code, step=step.key, kind="consent", title="Consent", consent=consent)
    if step.kind == "instructions":
        return TabletState(
            participant_code=code,
            step=step.key,
            kind="instructions",
            title=texts.INSTRUCTIONS_TITLE,
            text=texts.instructions(study),
        )
    if step.kind == "debrief":
        return TabletState(
            participant_code=code, step=step.key, kind="debrief", title=texts.DEBRIEF_TITLE, text=texts.debrief(study)
        )
    if step.kind == "trial":
        return TabletState(
            participant_code=code,
            step=step.key,
            kind="trial",
            title=texts.WAIT_TITLE,
            text=texts.waiting(),
            position=position,
        )
    page = present_questionnaire(session, participant_id, actor=actor)
    drafts = _drafts(session, participant_id, step.key)
    instruments = [
        TabletInstrument(
            id=shown.instrument.id,
            version=shown.instrument.version,
            title=shown.instrument.title,
            instructions=shown.instrument.instructions,
            items=_tablet_items(shown.instrument, shown.item_order),
            saved=drafts.get(shown.instrument.id),
        )
        for shown in page.instruments
    ]
    title = "About you" if step.key == FINAL_QUESTIONNAIRE else "Questions about the trial"
    return TabletState(
        participant_code=code,
        step=step.key,
        kind="questionnaire",
        title=title,
        position=position,
        instruments=instruments,
    )


def _questionnaire_step(session: Session, participant_id: int, step: str, attempted: str):
    state = session_state(session, participant_id)
    current = state.current
    if not state.participant.active or current is None or current.key != step or current.kind != "questionnaire":
        raise StepConflictError(state.step, attempted)
    return state, current


def save_page(session: Session, participant_id: int, *, step: str, instrument: str, answers: Any) -> dict:
    """Validate one instrument's page and keep it as a draft (replacing an earlier save of that page).

    Raises:
        StepConflictError: ``step`` is not the participant's current questionnaire step.
        InvalidInputError: the instrument is not part of this step.
        InvalidAnswersError: a required answer is missing or an answer is invalid (each item named).
    """
    _, current = _questionnaire_step(session, participant_id, step, f"save a page of {step!r}")
    due = dict(current.instruments)
    if instrument not in due:
        raise InvalidInputError("instrument", f"{instrument!r} is not asked at {step}", sorted(due))
    clean, problems = check_instrument(get_instrument(instrument, due[instrument]), answers)
    if problems:
        raise InvalidAnswersError(problems)
    values = {answer.item: answer.value for answer in clean}
    row = session.exec(
        select(AnswerDraft).where(
            AnswerDraft.participant_id == participant_id, AnswerDraft.step == step, AnswerDraft.instrument == instrument
        )
    ).first()
    if row is None:
        row = AnswerDraft(participant_id=participant_id, step=step, instrument=instrument, answers=values)
    else:
        row.answers, row.saved_at = values, utcnow()
    session.add(row)
    session.commit()
    return values


def submit_step(session: Session, participant_id: int, *, step: str, extra: dict | None, actor: str) -> int:
    """Submit a questionnaire step from its saved pages (plus ``extra``); returns the answers stored."""
    _questionnaire_step(session, participant_id, step, f"submit {step!r}")
    answers = _drafts(session, participant_id, step)
    for instrument, values in (extra or {}).items():
        answers[instrument] = values
    rows = submit_questionnaire(session, participant_id, step, answers, actor=actor)
    session.exec(delete(AnswerDraft).where(AnswerDraft.participant_id == participant_id, AnswerDraft.step == step))
    session.commit()
    return len(rows)
