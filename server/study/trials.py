"""A trial step's lifecycle: prepared with its configuration and seed, started, finished, interrupted, repeated."""

from __future__ import annotations

import secrets
from typing import Any

from sqlmodel import Session, select

from db.models import (
    ParticipantStatus,
    Trial,
    TrialStatus,
    utcnow,
)
from server.audit import add_audited, audit
from server.errors import (
    InvalidInputError,
    StepConflictError,
    found,
)
from server.study.consent import has_valid_consent
from server.study.participants import get_participant
from server.study.plan import (
    PlannedStep,
    SessionState,
    active_state,
    mark_done,
    set_status,
)


def _trial_config(state: SessionState, override: dict[str, Any] | None) -> dict[str, Any]:
    study, step = state.study, state.current
    preset = study.practice_preset if step.condition is None else study.condition(step.condition)["preset"]
    config = {**preset, "traversals": study.traversals_per_trial}
    if override is None:
        return config
    if not isinstance(override, dict):
        raise InvalidInputError("controller_config", "must be an object")
    expected = preset.get("strategy")
    if expected is not None and override.get("strategy", expected) != expected:
        raise InvalidInputError(
            "controller_config.strategy", f"{override.get('strategy')!r} does not match {step.key}", expected
        )
    return {**config, **override}


def _require_trial_step(state: SessionState, attempted: str) -> PlannedStep:
    if state.current is None or state.current.kind != "trial":
        raise StepConflictError(state.step, attempted)
    return state.current


def prepare_trial(
    session: Session,
    participant_id: int,
    *,
    actor: str,
    controller_config: dict[str, Any] | None = None,
    seed: int | None = None,
) -> Trial:
    """Create the pending trial for the current trial step with the configuration and seed it will run.

    The configuration is the condition's preset (or the practice preset) with the study's traversals,
    updated by ``controller_config``. Calling again while it is pending returns the same trial.
    """
    state = active_state(session, participant_id)
    step = _require_trial_step(state, "prepare a trial")
    if not has_valid_consent(session, state.participant, state.study):
        raise StepConflictError(state.step, "prepare a trial", "there is no valid consent")
    latest = state.trial
    if latest is not None:
        if latest.status == TrialStatus.PENDING.value:
            return latest
        raise StepConflictError(
            state.step, "prepare a trial", f"attempt {latest.attempt} is {latest.status}; repeat or skip it"
        )
    trial = Trial(
        participant_id=participant_id,
        index=step.trial_index,
        attempt=1,
        condition=step.condition,
        is_practice=step.trial_index == 0,
        controller_config=_trial_config(state, controller_config),
        seed=secrets.randbelow(2**31) if seed is None else seed,
    )
    session.add(trial)
    session.flush()
    audit(session, actor=actor, action="trial_prepare", entity="trial", entity_id=trial.id, step=step.key)
    session.commit()
    return trial


def _current_trial(session: Session, trial_id: int, attempted: str) -> tuple[SessionState, Trial]:
    trial = found(session.get(Trial, trial_id), "trial", trial_id)
    state = active_state(session, trial.participant_id)
    if state.trial is None or state.trial.id != trial.id:
        raise StepConflictError(state.step, attempted, f"trial {trial_id} is not the current step's trial")
    return state, state.trial


def start_trial(session: Session, trial_id: int, *, actor: str) -> Trial:
    """Pending -> running (the robot may move). Refused without a valid consent."""
    state, trial = _current_trial(session, trial_id, "start the trial")
    if not has_valid_consent(session, state.participant, state.study):
        raise StepConflictError(state.step, "start the trial", "there is no valid consent")
    if trial.status == TrialStatus.RUNNING.value:
        return trial
    if trial.status != TrialStatus.PENDING.value:
        raise StepConflictError(state.step, "start the trial", f"it is {trial.status}")
    trial.status = TrialStatus.RUNNING.value
    trial.started_at = utcnow()
    session.add(trial)
    if state.participant.status == ParticipantStatus.CONSENTED.value:
        set_status(session, state.participant, ParticipantStatus.IN_PROGRESS)
    audit(session, actor=actor, action="trial_start", entity="trial", entity_id=trial.id, step=state.current.key)
    session.commit()
    return trial


def end_trial(
    session: Session, trial: Trial, status: TrialStatus, *, actor: str, status_reason: str | None = None, **detail
) -> None:
    """End ``trial`` now with ``status`` (and ``status_reason``), audited as ``trial_end`` with ``detail``;
    the caller checks the step and commits."""
    trial.status = status.value
    if status_reason is not None:
        trial.status_reason = status_reason
    trial.ended_at = utcnow()
    session.add(trial)
    audit(session, actor=actor, action="trial_end", entity="trial", entity_id=trial.id, status=trial.status, **detail)


def finish_trial(session: Session, trial_id: int, *, actor: str) -> Trial:
    """Running -> completed; completes the trial step."""
    state, trial = _current_trial(session, trial_id, "finish the trial")
    if trial.status != TrialStatus.RUNNING.value:
        raise StepConflictError(state.step, "finish the trial", f"it is {trial.status}")
    end_trial(session, trial, TrialStatus.COMPLETED, actor=actor)
    mark_done(session, state, state.current.key, actor=actor)
    session.commit()
    return trial


def interrupt_trial(session: Session, trial_id: int, *, actor: str, reason: str) -> Trial:
    """Pending or running -> interrupted (e-stop, watchdog, participant stopped); the step stays open."""
    if not reason or not reason.strip():
        raise InvalidInputError("reason", "a reason is required to interrupt a trial")
    state, trial = _current_trial(session, trial_id, "interrupt the trial")
    if trial.status == TrialStatus.INTERRUPTED.value:
        return trial
    if trial.status not in (TrialStatus.PENDING.value, TrialStatus.RUNNING.value):
        raise StepConflictError(state.step, "interrupt the trial", f"it is {trial.status}")
    before = trial.status
    end_trial(
        session,
        trial,
        TrialStatus.INTERRUPTED,
        actor=actor,
        status_reason=reason,
        before={"status": before},
        after={"status": TrialStatus.INTERRUPTED.value},
        reason=reason,
    )
    session.commit()
    return trial


def repeat_trial(session: Session, participant_id: int, *, actor: str, reason: str, seed: int | None = None) -> Trial:
    """Start a new attempt of an interrupted trial; the old attempt is kept and marked superseded."""
    if not reason or not reason.strip():
        raise InvalidInputError("reason", "a reason is required to repeat a trial")
    state = active_state(session, participant_id)
    _require_trial_step(state, "repeat the trial")
    old = state.trial
    if old is None or old.status not in (TrialStatus.INTERRUPTED.value, TrialStatus.ABORTED.value):
        status = old.status if old else "not prepared"
        raise StepConflictError(state.step, "repeat the trial", f"only an interrupted trial can be repeated ({status})")
    old.superseded = True
    session.add(old)
    trial = Trial(
        participant_id=participant_id,
        index=old.index,
        attempt=old.attempt + 1,
        condition=old.condition,
        is_practice=old.is_practice,
        controller_config=dict(old.controller_config),
        seed=secrets.randbelow(2**31) if seed is None else seed,
    )
    add_audited(
        session,
        trial,
        actor=actor,
        action="trial_repeat",
        entity="trial",
        replaces=old.id,
        attempt=trial.attempt,
        reason=reason,
    )
    session.commit()
    return trial


def list_trials(session: Session, participant_id: int) -> list[Trial]:
    """Every attempt of every trial of the participant, in step order (superseded attempts included)."""
    get_participant(session, participant_id)
    query = select(Trial).where(Trial.participant_id == participant_id).order_by(Trial.index, Trial.attempt)
    return list(session.exec(query))
