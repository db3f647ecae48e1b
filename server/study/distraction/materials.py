"""A study's distraction materials: its set-up (levels, rate, offset, gain) and its versioned passages.

Saving a passage validates everything first (text, questions, and the audio: uploaded and inspected, or
synthesized at the study's rate) and only then writes the audio file and the row, so a refused request
leaves nothing behind. Audio files are named by their SHA-256 under ``<data_dir>/distraction/``.
"""

from __future__ import annotations

import base64
import binascii
import hashlib
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator
from sqlmodel import Session, func, select

from db.models import DEFAULT_WPM, DistractionPassage, DistractionSetup, utcnow
from server.audit import add_audited, audit
from server.errors import InvalidInputError, found
from server.study.distraction.audio import MEDIA_TYPES, inspect_audio
from server.study.distraction.synth import check_wpm, count_words, synthesize
from server.study.studies import get_study, validation_to_input_error

KEY_PATTERN = r"^[a-z][a-z0-9_-]{0,31}$"


class SetupIn(BaseModel):
    """What the experimenter sets for the study's task."""

    model_config = ConfigDict(extra="forbid")

    levels: list[str] = Field(min_length=1, description="between-subjects levels that do the task")
    wpm: float = Field(default=DEFAULT_WPM, ge=40.0, le=300.0)
    start_offset_s: float = Field(default=0.0, ge=0.0, le=120.0, description="passage start after the go")
    gain: float = Field(default=0.8, ge=0.05, le=1.0, description="fixed playback gain on the phone")
    language: str = Field(default="en", pattern=r"^[a-z]{2,3}(-[a-z0-9]{2,8})*$")


class QuestionIn(BaseModel):
    """One multiple-choice question, asked once the narration has passed ``after_word`` words."""

    model_config = ConfigDict(extra="forbid")

    id: str = Field(pattern=r"^[a-z0-9_-]{1,32}$")
    stem: str = Field(min_length=1, max_length=300)
    options: list[str] = Field(min_length=2, max_length=6)
    key: int = Field(ge=0, description="index of the correct option")
    after_word: int = Field(ge=0)

    @field_validator("options")
    @classmethod
    def _options(cls, value: list[str]) -> list[str]:
        if any(not option.strip() or len(option) > 120 for option in value):
            raise ValueError("every option needs 1-120 characters")
        return value

    @model_validator(mode="after")
    def _key(self) -> QuestionIn:
        if self.key >= len(self.options):
            raise ValueError(f"key must index one of the {len(self.options)} options (0-{len(self.options) - 1})")
        return self


class PassageIn(BaseModel):
    """A passage version; without ``audio_base64`` the server narrates the text at the study's rate."""

    model_config = ConfigDict(extra="forbid")

    key: str = Field(pattern=KEY_PATTERN)
    title: str = Field(min_length=1, max_length=200)
    text: str = Field(min_length=1, max_length=20_000)
    language: str | None = Field(default=None, pattern=r"^[a-z]{2,3}(-[a-z0-9]{2,8})*$")
    questions: list[QuestionIn] = Field(min_length=1, max_length=12)
    audio_base64: str | None = Field(default=None, description="a WAV, OGG or MP3 file, base64")

    @model_validator(mode="after")
    def _questions(self) -> PassageIn:
        ids = [q.id for q in self.questions]
        if len(set(ids)) != len(ids):
            raise ValueError(f"questions: ids must be distinct, got {ids}")
        words = count_words(self.text)
        if words == 0:
            raise ValueError("text: the passage holds no words")
        for question in self.questions:
            if question.after_word > words:
                raise ValueError(f"questions: {question.id}.after_word must be 0-{words} (the passage's words)")
        return self


def _validated(model: type[BaseModel], data: Any) -> Any:
    try:
        return model.model_validate(data if isinstance(data, dict) else data.model_dump())
    except ValidationError as error:
        raise validation_to_input_error(error) from None


# Set-up ------------------------------------------------------------------------------------------------


def get_setup(session: Session, study_id: int) -> DistractionSetup | None:
    """The study's task set-up, or None when the study has no in-trial distraction task."""
    get_study(session, study_id)
    return session.get(DistractionSetup, study_id)


def require_setup(session: Session, study_id: int) -> DistractionSetup:
    return found(get_setup(session, study_id), "distraction set-up of study", study_id)


def apply_setup(
    session: Session, study_id: int, levels: list[str], data: SetupIn | dict, *, actor: str
) -> DistractionSetup:
    """Create or replace the set-up in the session without committing; every level must be in ``levels``."""
    data = _validated(SetupIn, data)
    for level in data.levels:
        if level not in levels:
            raise InvalidInputError("levels", f"{level!r} is not a level of this study", levels)
    setup = session.get(DistractionSetup, study_id) or DistractionSetup(study_id=study_id, levels=[])
    for name, value in data.model_dump().items():
        setattr(setup, name, value)
    setup.updated_at = utcnow()
    session.add(setup)
    audit(session, actor=actor, action="edit", entity="distraction_setup", entity_id=study_id, wpm=setup.wpm)
    return setup


def save_setup(session: Session, study_id: int, data: SetupIn | dict, *, actor: str) -> DistractionSetup:
    """Create or replace the study's set-up; every level must be one of the study's between levels."""
    study = get_study(session, study_id)
    setup = apply_setup(session, study_id, study.between_levels, data, actor=actor)
    session.commit()
    return setup


# Passages ----------------------------------------------------------------------------------------------


def audio_dir(data_dir: Path) -> Path:
    return Path(data_dir) / "distraction"


def audio_path(data_dir: Path, passage: DistractionPassage) -> Path:
    return audio_dir(data_dir) / f"{passage.audio_sha256}.{passage.audio_format}"


def media_type(passage: DistractionPassage) -> str:
    return MEDIA_TYPES[passage.audio_format]


def _write_once(path: Path, data: bytes) -> None:
    if path.exists():
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_suffix(path.suffix + ".part")
    partial.write_bytes(data)
    os.replace(partial, path)


def _decode_upload(value: str) -> bytes:
    try:
        return base64.b64decode(value, validate=True)
    except (binascii.Error, ValueError):
        raise InvalidInputError("audio_base64", "is not base64", "a base64-encoded WAV, OGG or MP3 file") from None


@dataclass(frozen=True)
class PassageAudio:
    """A passage's recording, checked or narrated, before anything is stored."""

    data: bytes
    format: str
    duration_s: float
    sample_rate: int
    source: str  # "uploaded" or "synthesized"
    synth_rate: float | None = None


def uploaded_audio(data: bytes, *, source: str = "uploaded", synth_rate: float | None = None) -> PassageAudio:
    """An uploaded recording, inspected (a bad file raises ``InvalidInputError`` on ``audio``)."""
    info = inspect_audio(data)
    return PassageAudio(data, info.format, info.duration_s, info.sample_rate, source, synth_rate)


def passage_audio(data: PassageIn, *, wpm: float, language: str) -> PassageAudio:
    """The upload in ``data`` checked, or the text narrated at ``wpm``."""
    if data.audio_base64 is not None:
        return uploaded_audio(_decode_upload(data.audio_base64))
    narration = synthesize(data.text, wpm=check_wpm(wpm), language=language)
    return PassageAudio(
        narration.wav, "wav", narration.duration_s, narration.sample_rate, "synthesized", narration.speed
    )


def add_passage(
    session: Session,
    study_id: int,
    data: PassageIn,
    audio: PassageAudio,
    *,
    language: str,
    data_dir: Path,
    actor: str,
) -> DistractionPassage:
    """Write the audio file and add the next version of passage ``data.key`` to the session (no commit)."""
    latest = session.exec(
        select(func.max(DistractionPassage.version)).where(
            DistractionPassage.study_id == study_id, DistractionPassage.key == data.key
        )
    ).one()
    words = count_words(data.text)
    passage = DistractionPassage(
        study_id=study_id,
        key=data.key,
        version=(latest or 0) + 1,
        title=data.title,
        text=data.text,
        language=language,
        questions=[q.model_dump() for q in data.questions],
        audio_sha256=hashlib.sha256(audio.data).hexdigest(),
        audio_format=audio.format,
        audio_source=audio.source,
        audio_bytes=len(audio.data),
        duration_s=audio.duration_s,
        sample_rate=audio.sample_rate,
        words=words,
        wpm=round(words / audio.duration_s * 60.0, 2),
        synth_rate=audio.synth_rate,
        created_by=actor[:64],
    )
    _write_once(audio_path(data_dir, passage), audio.data)
    add_audited(
        session,
        passage,
        actor=actor,
        action="edit",
        entity="distraction_passage",
        key=passage.key,
        version=passage.version,
        source=audio.source,
    )
    return passage


def save_passage(
    session: Session, study_id: int, data: PassageIn | dict, *, data_dir: Path, actor: str
) -> DistractionPassage:
    """Add the next version of passage ``key`` with uploaded or synthesized audio.

    Raises:
        InvalidInputError: a field, a question or the audio is invalid (nothing is stored).
        NotFoundError: the study or its distraction set-up does not exist.
    """
    setup = require_setup(session, study_id)
    data = _validated(PassageIn, data)
    language = data.language or setup.language
    audio = passage_audio(data, wpm=setup.wpm, language=language)
    passage = add_passage(session, study_id, data, audio, language=language, data_dir=data_dir, actor=actor)
    session.commit()
    return passage


def latest_passages(session: Session, study_id: int) -> list[DistractionPassage]:
    """The newest version of every passage of the study, ordered by key (the counterbalancing order)."""
    rows = session.exec(
        select(DistractionPassage)
        .where(DistractionPassage.study_id == study_id)
        .order_by(DistractionPassage.key, DistractionPassage.version.desc())
    )
    latest: dict[str, DistractionPassage] = {}
    for row in rows:
        latest.setdefault(row.key, row)
    return list(latest.values())


def all_passage_versions(session: Session, study_id: int) -> list[DistractionPassage]:
    """Every version of every passage of the study, by key then version."""
    query = select(DistractionPassage).where(DistractionPassage.study_id == study_id)
    return list(session.exec(query.order_by(DistractionPassage.key, DistractionPassage.version)))


def get_passage(session: Session, passage_id: int) -> DistractionPassage:
    return found(session.get(DistractionPassage, passage_id), "distraction passage", passage_id)


def question_times(passage: DistractionPassage) -> dict[str, float]:
    """When each question may be asked, in seconds into the audio (its word's share of the duration)."""
    return {
        q["id"]: round(passage.duration_s * min(q["after_word"], passage.words) / passage.words, 3)
        for q in passage.questions
    }


def passage_public(passage: DistractionPassage, *, with_keys: bool = True) -> dict[str, Any]:
    """The passage as the console (``with_keys``) or the phone (no answer keys, no text) sees it."""
    at = question_times(passage)
    questions = [
        {"id": q["id"], "stem": q["stem"], "options": q["options"], "at_s": at[q["id"]]}
        | ({"key": q["key"], "after_word": q["after_word"]} if with_keys else {})
        for q in sorted(passage.questions, key=lambda q: (at[q["id"]], q["id"]))
    ]
    public = {
        "id": passage.id,
        "key": passage.key,
        "version": passage.version,
        "title": passage.title,
        "language": passage.language,
        "duration_s": passage.duration_s,
        "questions": questions,
    }
    if with_keys:
        public |= {
            "text": passage.text,
            "words": passage.words,
            "wpm": passage.wpm,
            "sample_rate": passage.sample_rate,
            "audio_format": passage.audio_format,
            "audio_source": passage.audio_source,
            "audio_bytes": passage.audio_bytes,
            "synth_rate": passage.synth_rate,
            "created_at": passage.created_at,
            "created_by": passage.created_by,
        }
    return public
