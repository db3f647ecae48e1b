"""Consent: a participant's agreement to the study's current form, recorded once and audited."""

from __future__ import annotations

from pydantic import ValidationError
from sqlmodel import Session, select

from db.models import (
    Consent,
    ConsentCreate,
    Participant,
    ParticipantStatus,
    Study,
)
from server.audit import add_audited
from server.errors import (
    InvalidInputError,
    StepConflictError,
)
from server.study.participants import withdraw_participant
from server.study.plan import (
    active_state,
    mark_done,
    set_status,
)
from server.study.studies import validation_to_input_error

# A refusal on the tablet (confirmed there) ends the session: the participant is withdrawn with this reason,
# their counterbalancing row goes to the next person enrolled, and the console shows them as "declined".
DECLINED_REASON = "declined consent"


def has_valid_consent(session: Session, participant: Participant, study: Study) -> bool:
    """The latest consent given is an agreement to the study's current form (version and hash)."""
    latest = session.exec(
        select(Consent).where(Consent.participant_id == participant.id).order_by(Consent.id.desc())
    ).first()
    return bool(
        latest
        and latest.agreed
        and latest.form_version == study.consent_form_version
        and latest.form_sha256 == study.consent_form_sha256
    )


def _with_opt_ins(data: ConsentCreate, study: Study) -> ConsentCreate:
    """The answer with one entry per opt-in of the study's form (unticked when not sent, all unticked on a
    refusal); ``video_opt_in``/``publish_opt_in`` follow the form's ``video``/``publish`` opt-ins.

    A client that sends only the two legacy flags has them read as the ``video``/``publish`` answers.
    """
    keys = study.opt_in_keys
    unknown = sorted(set(data.opt_ins) - set(keys))
    if unknown:
        raise InvalidInputError("opt_ins", f"{unknown} are not opt-ins of this study's consent form", keys)
    legacy = {"video": data.video_opt_in, "publish": data.publish_opt_in}
    answers = {key: data.agreed and bool(data.opt_ins.get(key, legacy.get(key, False))) for key in keys}
    return data.model_copy(
        update={
            "opt_ins": answers,
            "video_opt_in": answers.get("video", False),
            "publish_opt_in": answers.get("publish", False),
        }
    )


def record_consent(session: Session, participant_id: int, data: ConsentCreate | dict, *, actor: str) -> Consent:
    """Record the consent page as answered; an agreement completes the consent step.

    Resubmitting the same answer returns the stored record. A refusal is stored too and leaves the
    participant at the consent step.

    Raises:
        InvalidInputError: a field is malformed, or the form version/hash is not the study's current form.
        StepConflictError: consent was already given.
    """
    state = active_state(session, participant_id)
    try:
        data = ConsentCreate.model_validate(data if isinstance(data, dict) else data.model_dump())
    except ValidationError as error:
        raise validation_to_input_error(error) from None
    study = state.study
    data = _with_opt_ins(data, study)
    if data.form_version != study.consent_form_version:
        raise InvalidInputError(
            "form_version", f"{data.form_version!r} is not the current form", study.consent_form_version
        )
    if data.form_sha256 != study.consent_form_sha256:
        raise InvalidInputError(
            "form_sha256", "does not match the current consent form text", study.consent_form_sha256
        )
    latest = session.exec(
        select(Consent).where(Consent.participant_id == participant_id).order_by(Consent.id.desc())
    ).first()
    if latest is not None and ConsentCreate.model_validate(latest.model_dump()) == data:
        return latest
    if "consent" in state.done:
        raise StepConflictError(state.step, "change consent", "consent was already given; withdraw instead")
    consent = Consent(participant_id=participant_id, **data.model_dump())
    add_audited(
        session,
        consent,
        actor=actor,
        action="consent",
        entity="consent",
        participant=state.participant.code,
        agreed=data.agreed,
        video=data.video_opt_in,
        publish=data.publish_opt_in,
        opt_ins=data.opt_ins,
    )
    if not data.agreed:
        withdraw_participant(session, participant_id, actor=actor, reason=DECLINED_REASON)
        return consent
    mark_done(session, state, "consent", actor=actor)
    set_status(session, state.participant, ParticipantStatus.CONSENTED)
    session.commit()
    return consent


def declined(participant: Participant) -> bool:
    """The participant refused the consent form (their session ended there)."""
    return participant.status == ParticipantStatus.WITHDRAWN.value and participant.status_reason == DECLINED_REASON
