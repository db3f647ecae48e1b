"""Enrolment with counterbalancing, withdrawal and exclusion, erasure on request, and who counts.

Rows and levels are chosen from the participants who still count (``server.study.counterbalance``), so a
withdrawn participant's row goes to the next person enrolled and the design stays balanced.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field

from pydantic import ValidationError
from sqlmodel import Session, delete, func, select

from db.models import (
    INACTIVE_STATUSES,
    PARTICIPANT_CODE,
    AnswerDraft,
    DistractionEvent,
    DistractionPhone,
    DistractionPhoneCode,
    Event,
    FrameChunk,
    Note,
    Participant,
    ParticipantCreate,
    ParticipantStatus,
    Presentation,
    Response,
    SessionStep,
    SoundCheck,
    Study,
    Trial,
    TrialPassage,
    TrialStatus,
    utcnow,
)
from server.access import revoke_participant_tablets
from server.audit import add_audited, audit
from server.errors import AlreadyExistsError, ConflictError, InvalidInputError, found
from server.study.counterbalance import balanced_latin_square, choose_level, choose_row
from server.study.studies import get_study, validation_to_input_error

_INACTIVE = [status.value for status in INACTIVE_STATUSES]


def get_participant(session: Session, participant_id: int) -> Participant:
    return found(session.get(Participant, participant_id), "participant", participant_id)


def get_participant_by_code(session: Session, study_id: int, code: str) -> Participant:
    query = select(Participant).where(Participant.study_id == study_id, Participant.code == code)
    return found(session.exec(query).first(), "participant", code)


def find_participants_by_code(session: Session, code: str) -> list[Participant]:
    """Every participant with this code, in any study (codes are unique within a study only)."""
    return list(session.exec(select(Participant).where(Participant.code == code).order_by(Participant.id)))


def _participants(session: Session, study_id: int, *, active_only: bool) -> list[Participant]:
    query = select(Participant).where(Participant.study_id == study_id)
    if active_only:
        query = query.where(Participant.status.not_in(_INACTIVE))
    return list(session.exec(query.order_by(Participant.id)))


def list_participants(session: Session, study_id: int) -> list[Participant]:
    """Every participant of the study, withdrawn and excluded included, in enrolment order."""
    return _participants(session, study_id, active_only=False)


def count_participants(session: Session, study_id: int) -> int:
    """How many participants the study has enrolled (withdrawn and excluded included)."""
    query = select(func.count()).select_from(Participant).where(Participant.study_id == study_id)
    return session.exec(query).one()


def included_participants(session: Session, study_id: int) -> list[Participant]:
    """Participants whose data go into analysis and export (not withdrawn or excluded)."""
    return _participants(session, study_id, active_only=True)


def next_participant_code(session: Session, study_id: int) -> str:
    """The next free ``P###`` code across every study: a code names one person in the whole lab database,
    so P001 of Study 1 and the next participant of Study 2 are never confused (``study_id`` is kept for
    callers that enrol into one study)."""
    numbers = [int(code[1:]) for code in session.exec(select(Participant.code)) if code[1:].isdigit()]
    return f"P{max(numbers, default=0) + 1:03d}"


def enrol_participant(
    session: Session, study_id: int, data: ParticipantCreate | dict | None = None, *, actor: str
) -> Participant:
    """Enrol one participant: pseudonymous code, between-subjects level and Latin-square row.

    A level drawn from another study (``Study.level_source``) is never assigned here: balanced blocks run
    over the levels this study enrols itself.

    Raises:
        InvalidInputError: a malformed code, a level the study does not have, or the drawn level.
        AlreadyExistsError: the code is taken in this study.
    """
    study = get_study(session, study_id)
    raw = {} if data is None else (data if isinstance(data, dict) else data.model_dump(exclude_unset=True))
    raw.setdefault("code", next_participant_code(session, study_id))
    try:
        data = ParticipantCreate.model_validate(raw)
    except ValidationError as error:
        raise validation_to_input_error(error) from None
    if not PARTICIPANT_CODE.fullmatch(data.code):
        raise InvalidInputError("code", f"{data.code!r} is not a pseudonymous code", "P followed by 3-6 digits")
    if session.exec(select(Participant).where(Participant.study_id == study_id, Participant.code == data.code)).first():
        raise AlreadyExistsError("participant", data.code)
    active = _participants(session, study_id, active_only=True)
    levels = study.enrolled_levels
    level = data.between_level
    if level is not None and level == study.borrowed_level:
        source = get_study(session, study.level_source["study_id"])
        raise InvalidInputError(
            "between_level",
            f"level {level!r} is not enrolled in this study: it comes from study {source.name!r}'s participants "
            "on the conditions both studies share",
            levels,
        )
    if level is not None and level not in levels:
        raise InvalidInputError("between_level", f"{level!r} is not a level of this study", levels or None)
    if level is None and levels:
        level = choose_level(Counter(p.between_level for p in active), levels, seed=study.block_seed)
    square = balanced_latin_square(study.condition_codes)
    filled = Counter(p.counterbalance_row for p in active if p.between_level == level)
    row = choose_row(filled, len(square))
    participant = Participant(
        study_id=study_id,
        code=data.code,
        between_level=level,
        counterbalance_row=row,
        condition_order=list(square[row]),
    )
    add_audited(
        session,
        participant,
        actor=actor,
        action="enrol",
        entity="participant",
        code=participant.code,
        row=row,
        level=level,
    )
    session.commit()
    return participant


@dataclass
class RowFill:
    """One Latin-square row (within a between-subjects level) and who occupies it."""

    level: str | None
    row: int
    order: tuple[str, ...]
    participants: list[str] = field(default_factory=list)
    dropped_out: list[str] = field(default_factory=list)


def counterbalance_status(session: Session, study_id: int) -> list[RowFill]:
    """Every row of the design per level this study enrols (a level drawn from another study has no rows
    here), with the codes filling it (withdrawn/excluded listed apart)."""
    study = get_study(session, study_id)
    square = balanced_latin_square(study.condition_codes)
    fills = {
        (level, row): RowFill(level, row, order)
        for level in (study.enrolled_levels or [None])
        for row, order in enumerate(square)
    }
    for participant in _participants(session, study_id, active_only=False):
        fill = fills.get((participant.between_level, participant.counterbalance_row))
        if fill is None:
            continue
        (fill.participants if participant.active else fill.dropped_out).append(participant.code)
    return list(fills.values())


def _stop_open_trials(session: Session, participant: Participant, reason: str) -> None:
    open_statuses = [TrialStatus.PENDING.value, TrialStatus.RUNNING.value]
    query = select(Trial).where(Trial.participant_id == participant.id, Trial.status.in_(open_statuses))
    for trial in session.exec(query):
        trial.status = TrialStatus.ABORTED.value
        trial.status_reason = reason
        trial.ended_at = trial.ended_at or utcnow()
        session.add(trial)


def _deactivate(session: Session, participant_id: int, status: ParticipantStatus, *, actor: str, reason: str):
    if not reason or not reason.strip():
        raise InvalidInputError("reason", f"a reason is required to mark a participant {status.value}")
    participant = get_participant(session, participant_id)
    if participant.status == status.value:
        return participant
    if not participant.active:
        raise ConflictError(f"participant {participant.code} is already {participant.status}")
    _stop_open_trials(session, participant, f"participant {status.value}: {reason}")
    before = participant.status
    participant.status = status.value
    participant.status_reason = reason
    participant.status_changed_at = utcnow()
    session.add(participant)
    audit(
        session,
        actor=actor,
        action="withdraw" if status == ParticipantStatus.WITHDRAWN else "exclude",
        entity="participant",
        entity_id=participant.id,
        code=participant.code,
        before={"status": before},
        after={"status": participant.status},
        reason=reason,
    )
    # Their tablets are unpaired in the same transaction: nobody can answer for them any more.
    revoke_participant_tablets(session, participant_id=participant.id, actor=actor)
    session.commit()
    return participant


def withdraw_participant(session: Session, participant_id: int, *, actor: str, reason: str) -> Participant:
    """Withdraw a participant: their session stops and their data leave analysis and export."""
    return _deactivate(session, participant_id, ParticipantStatus.WITHDRAWN, actor=actor, reason=reason)


def exclude_participant(session: Session, participant_id: int, *, actor: str, reason: str) -> Participant:
    """Exclude a participant (e.g. instructions not followed): as withdrawal, decided by the experimenter."""
    return _deactivate(session, participant_id, ParticipantStatus.EXCLUDED, actor=actor, reason=reason)


def erase_participant_data(session: Session, participant_id: int, *, actor: str, confirm: str) -> Participant:
    """Delete a withdrawn or excluded participant's recorded data on their request.

    Trials, frames, events, answers (submitted and saved pages), presentations, notes and step records
    are deleted. The participant row (code, status, counterbalancing row) stays so the design's history
    is intact, and the consent record stays as evidence of what was agreed. The audit entry holds only
    the participant's pseudonymous code and how many rows of each kind went: no reason, no free text.

    Raises:
        InvalidInputError: ``confirm`` is not the participant's code (typed to confirm).
        ConflictError: the participant is still active (withdraw them first) or a trial of theirs runs.
    """
    participant = get_participant(session, participant_id)
    if not isinstance(confirm, str) or confirm.strip() != participant.code:
        raise InvalidInputError("confirm", "type the participant's code to confirm the erasure", participant.code)
    if participant.active:
        raise ConflictError(f"participant {participant.code} is {participant.status}; withdraw them before erasing")
    running = session.exec(
        select(Trial.id).where(Trial.participant_id == participant_id, Trial.status == TrialStatus.RUNNING.value)
    ).first()
    if running is not None:
        raise ConflictError(f"trial {running} of {participant.code} is running; stop it before erasing")
    trial_ids = list(session.exec(select(Trial.id).where(Trial.participant_id == participant_id)))
    counts = {}
    trial_rows = (
        (FrameChunk, FrameChunk.trial_id),
        (Event, Event.trial_id),
        (DistractionEvent, DistractionEvent.trial_id),
        (TrialPassage, TrialPassage.trial_id),
    )
    for model, column in trial_rows:
        counts[model.__tablename__] = session.exec(delete(model).where(column.in_(trial_ids))).rowcount
    per_participant = (Response, AnswerDraft, Presentation, Note, SessionStep)
    for model in (*per_participant, SoundCheck, DistractionPhone, DistractionPhoneCode):
        counts[model.__tablename__] = session.exec(delete(model).where(model.participant_id == participant_id)).rowcount
    counts["trial"] = session.exec(delete(Trial).where(Trial.participant_id == participant_id)).rowcount
    participant.erased_at = utcnow()
    session.add(participant)
    audit(
        session,
        actor=actor,
        action="erase",
        entity="participant",
        entity_id=participant_id,
        code=participant.code,
        deleted=counts,
    )
    session.commit()
    return participant


def study_of(session: Session, participant: Participant) -> Study:
    return get_study(session, participant.study_id)
