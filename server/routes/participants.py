"""Participants: enrol (code and counterbalanced order assigned), the protocol timeline, withdraw,
exclude, skip a step, complete a text step on the participant's behalf, and notes."""

from __future__ import annotations

from fastapi import APIRouter, status

from db.models import NotePublic, Participant, ParticipantPublic, ParticipantsPublic
from server.errors import ConflictError
from server.robot.trial_control import stop_participant_trial
from server.routes.deps import CurrentExperimenter, ServicesDep, SessionDep
from server.schemas import DbId, EnrolIn, EraseIn, NoteIn, NotesPublic, ReasonIn, TimelinePublic
from server.study import add_note as save_note
from server.study import complete_step, participants, skip_step, studies, views
from server.study import list_notes as notes_of

router = APIRouter(tags=["participants"])


def _public(participant: Participant) -> ParticipantPublic:
    return ParticipantPublic.model_validate(participant.model_dump())


@router.get("/api/studies/{study_id}/participants", response_model=ParticipantsPublic)
def list_participants(study_id: DbId, _: CurrentExperimenter, session: SessionDep) -> ParticipantsPublic:
    """A study's participants in enrolment order."""
    studies.get_study(session, study_id)
    rows = participants.list_participants(session, study_id)
    return ParticipantsPublic(data=[_public(row) for row in rows], count=len(rows))


@router.post(
    "/api/studies/{study_id}/participants", response_model=ParticipantPublic, status_code=status.HTTP_201_CREATED
)
def enrol(
    study_id: DbId, body: EnrolIn, who: CurrentExperimenter, session: SessionDep, services: ServicesDep
) -> ParticipantPublic:
    """Enrol the next participant: pseudonymous code, between-subjects level, Latin-square row."""
    data = body.model_dump(exclude_none=True)
    participant = participants.enrol_participant(session, study_id, data, actor=who.actor)
    services.participant_changed(participant.id)  # open dashboards show the new row
    return _public(participant)


@router.get("/api/participants/{participant_id}", response_model=TimelinePublic)
def timeline(participant_id: DbId, _: CurrentExperimenter, session: SessionDep) -> TimelinePublic:
    """The participant's protocol: every step with its state, the current step and trial, the consent."""
    return views.participant_timeline(session, participant_id)


def _changed(services, session, participant_id: int) -> TimelinePublic:
    """Tell the open consoles and tablets the participant changed; answer with their new timeline."""
    services.participant_changed(participant_id)
    return views.participant_timeline(session, participant_id)


def _end_participation(services, session, participant_id: int, how: str, actor: str, reason: str) -> TimelinePublic:
    """Stop their running trial first, then end the session; their tablets are unpaired at once."""
    participants.get_participant(session, participant_id)
    stop_participant_trial(services.supervisor, participant_id, f"participant {how}")
    end = participants.withdraw_participant if how == "withdrawn" else participants.exclude_participant
    end(session, participant_id, actor=actor, reason=reason)
    return _changed(services, session, participant_id)  # their tablets' sockets closed with the revocation


@router.post("/api/participants/{participant_id}/withdraw", response_model=TimelinePublic)
def withdraw(
    participant_id: DbId, body: ReasonIn, who: CurrentExperimenter, session: SessionDep, services: ServicesDep
) -> TimelinePublic:
    """Withdraw: a running trial is stopped first, then the session ends and the data leave analysis."""
    return _end_participation(services, session, participant_id, "withdrawn", who.actor, body.reason)


@router.post("/api/participants/{participant_id}/exclude", response_model=TimelinePublic)
def exclude(
    participant_id: DbId, body: ReasonIn, who: CurrentExperimenter, session: SessionDep, services: ServicesDep
) -> TimelinePublic:
    """Exclude (e.g. instructions not followed): as withdrawal, decided by the experimenter."""
    return _end_participation(services, session, participant_id, "excluded", who.actor, body.reason)


@router.post("/api/participants/{participant_id}/erase", response_model=TimelinePublic)
def erase(
    participant_id: DbId, body: EraseIn, who: CurrentExperimenter, session: SessionDep, services: ServicesDep
) -> TimelinePublic:
    """Delete a withdrawn or excluded participant's recorded data on their request (type their code)."""
    participant = participants.get_participant(session, participant_id)
    status_now = services.supervisor.status() if services.supervisor is not None else {}
    if status_now.get("participant_id") == participant_id and status_now.get("trial_id") is not None:
        raise ConflictError(f"a trial of {participant.code} is running on the robot; stop it before erasing")
    participants.erase_participant_data(session, participant_id, actor=who.actor, confirm=body.confirm)
    return _changed(services, session, participant_id)


@router.post("/api/participants/{participant_id}/skip", response_model=TimelinePublic)
def skip(
    participant_id: DbId, body: ReasonIn, who: CurrentExperimenter, session: SessionDep, services: ServicesDep
) -> TimelinePublic:
    """Skip the current step with a reason (never consent; a running trial must be stopped first)."""
    skip_step(session, participant_id, actor=who.actor, reason=body.reason)
    return _changed(services, session, participant_id)


@router.post("/api/participants/{participant_id}/steps/{step}/complete", response_model=TimelinePublic)
def complete(
    participant_id: DbId, step: str, who: CurrentExperimenter, session: SessionDep, services: ServicesDep
) -> TimelinePublic:
    """Mark the instructions or debrief as done for the participant (e.g. read aloud, no tablet)."""
    complete_step(session, participant_id, step, actor=who.actor)
    return _changed(services, session, participant_id)  # a completed session's tablets were unpaired, sockets closed


@router.get("/api/participants/{participant_id}/notes", response_model=NotesPublic)
def list_notes(participant_id: DbId, _: CurrentExperimenter, session: SessionDep) -> NotesPublic:
    rows = notes_of(session, participant_id)
    return NotesPublic(data=[NotePublic.model_validate(row.model_dump()) for row in rows], count=len(rows))


@router.post("/api/participants/{participant_id}/notes", response_model=NotePublic, status_code=status.HTTP_201_CREATED)
def add_note(participant_id: DbId, body: NoteIn, who: CurrentExperimenter, session: SessionDep) -> NotePublic:
    """An experimenter's note on the participant or one of their trials (stored, never logged)."""
    note = save_note(session, participant_id, body.text, actor=who.actor, trial_id=body.trial_id)
    return NotePublic.model_validate(note.model_dump())
