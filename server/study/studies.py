"""Creating and looking up studies; a study's instruments must exist and its name must be new."""

from __future__ import annotations

import hashlib
import secrets
from typing import Any

from pydantic import ValidationError
from sqlmodel import Session, func, select

from db.models import StudiesPublic, Study, StudyCreate, StudyPublic
from server.audit import audit
from server.errors import AlreadyExistsError, InvalidInputError, found
from server.study.instruments import get_instrument
from server.study.level_source import resolve_level_source


def consent_form_sha256(text: str) -> str:
    """SHA-256 of the consent form text as shown (UTF-8), which consent records must match."""
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def validation_to_input_error(error: ValidationError) -> InvalidInputError:
    """The first problem of a Pydantic error as an ``InvalidInputError`` naming its field."""
    first = error.errors()[0]
    field = ".".join(str(part) for part in first["loc"]) or "body"
    return InvalidInputError(field, first["msg"])


def create_study(session: Session, data: StudyCreate | dict[str, Any], *, actor: str, commit: bool = True) -> Study:
    """Validate and store a study definition (``commit=False`` leaves it in the session's transaction).

    Raises:
        InvalidInputError: a field is invalid, an instrument/version is not defined, or the level source
            names no suitable study (``server.study.level_source``).
        AlreadyExistsError: a study of that name exists.
    """
    try:
        data = StudyCreate.model_validate(data if isinstance(data, dict) else data.model_dump())
    except ValidationError as error:
        raise validation_to_input_error(error) from None
    for use in data.instruments:
        get_instrument(use.instrument, use.version)
    if session.exec(select(Study).where(Study.name == data.name)).first() is not None:
        raise AlreadyExistsError("study", data.name)
    level_source = resolve_level_source(session, data)
    study = Study(
        **data.model_dump(exclude={"conditions", "between_factor", "level_source", "instruments"}),
        conditions=[condition.model_dump() for condition in data.conditions],
        between_factor=data.between_factor.model_dump() if data.between_factor else None,
        level_source=level_source,
        instruments=[use.model_dump() for use in data.instruments],
        consent_form_sha256=consent_form_sha256(data.consent_form_text),
        block_seed=secrets.randbelow(2**31),
    )
    session.add(study)
    session.flush()
    audit(session, actor=actor, action="create_study", entity="study", entity_id=study.id, name=study.name)
    if commit:
        session.commit()
    return study


def get_study(session: Session, study_id: int) -> Study:
    return found(session.get(Study, study_id), "study", study_id)


def get_study_by_name(session: Session, name: str) -> Study:
    return found(session.exec(select(Study).where(Study.name == name)).first(), "study", name)


def find_study(session: Session, value: str) -> Study:
    """A study given on a command line: by id when ``value`` is all digits, otherwise by exact name."""
    return get_study(session, int(value)) if value.isdigit() else get_study_by_name(session, value)


def list_studies(session: Session, *, skip: int = 0, limit: int = 100) -> StudiesPublic:
    count = session.exec(select(func.count()).select_from(Study)).one()
    studies = session.exec(select(Study).order_by(Study.id).offset(skip).limit(limit)).all()
    return StudiesPublic(data=[StudyPublic.model_validate(study.model_dump()) for study in studies], count=count)
