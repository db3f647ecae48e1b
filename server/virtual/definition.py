"""A stored study as the definition its virtual study runs, or the reason it cannot be simulated.

The definition is the study's own document (``server.study.study_files.study_document``, the one the
builder and ``hallway study export`` write): its conditions, levels, traversals, instruments and consent.
What the simulator cannot honour is said, never silently changed: a condition whose controller preset
sets more than its strategy and profile refuses the study (the simulated trial runs only those two), and
each adaptation of the protocol (no practice round, questionnaires by the response model, a level drawn
from another study simulated here, levels the simulated person does not tell apart) is listed as a note.
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass, field

from pydantic import ValidationError
from sqlmodel import Session

from controller import make_controller
from db.models import StudyCreate
from server.study.studies import get_study
from server.study.study_files import DISTRACTION, study_document
from server.study.virtual import is_virtual
from server.virtual.response_models import DESCRIPTIONS
from server.virtual.study import DISTRACTED_LEVELS

SIMULATED_PRESET_KEYS = ("strategy", "profile")
"""Controller preset settings a simulated trial applies (``server.virtual.evaluate.TrialSpec``)."""
ROBOT_PROFILE = inspect.signature(make_controller).parameters["profile"].default
"""The profile a real trial runs when its preset names none (the simulator's own default differs)."""


@dataclass(frozen=True)
class VirtualSource:
    """What a study's virtual study runs: ``definition`` (None with ``reason`` when it cannot) and ``notes``."""

    study_id: int
    name: str
    definition: StudyCreate | None
    reason: str | None = None
    notes: list[str] = field(default_factory=list)


def virtual_source(session: Session, study_id: int) -> VirtualSource:
    """The definition the virtual study of stored study ``study_id`` runs (404 for an unknown study)."""
    study = get_study(session, study_id)
    if is_virtual(study):
        return VirtualSource(study.id, study.name, None, "this is itself a virtual study")
    try:
        document = study_document(session, study)
        document.pop("schema", None)
        document.pop(DISTRACTION, None)
        drawn = document.pop("level_source", None)
        definition = StudyCreate.model_validate(document)
    except ValidationError as error:  # a study stored before a rule it now breaks
        problems = "; ".join(f"{'.'.join(map(str, e['loc']))}: {e['msg']}" for e in error.errors())
        return VirtualSource(study.id, study.name, None, f"its stored definition no longer validates ({problems})")
    for condition in definition.conditions:
        extra = sorted(set(condition.preset) - set(SIMULATED_PRESET_KEYS))
        if extra:
            reason = (
                f"condition {condition.code} sets controller settings the simulator does not apply yet "
                f"({', '.join(extra)}); a simulated trial runs only {' and '.join(SIMULATED_PRESET_KEYS)}"
            )
            return VirtualSource(study.id, study.name, None, reason)
    # A preset without a profile runs the controller's default on the robot: the virtual copy says so outright.
    conditions = [
        c.model_copy(update={"preset": {"profile": ROBOT_PROFILE, **c.preset}}) for c in definition.conditions
    ]
    definition = definition.model_copy(update={"conditions": conditions})
    notes = ["no practice round: simulated participants start with the first trial"] if study.practice_trial else []
    if definition.instruments:
        notes.append(
            "questionnaires are answered or skipped by the chosen response model: "
            + "; ".join(f"{name}: {text}" for name, text in DESCRIPTIONS.items())
        )
    if drawn:
        notes.append(
            f"level {drawn['level']} of {drawn['factor']} comes from {drawn['study']} in the real study; "
            "the virtual study enrols and simulates every level itself"
        )
    if definition.between_factor:
        alike = [level for level in definition.between_factor.levels if level not in DISTRACTED_LEVELS]
        distracted = [level for level in definition.between_factor.levels if level in DISTRACTED_LEVELS]
        if distracted:
            notes.append(
                f"participants at {', '.join(distracted)} walk as the paper's distracted people (slower, glancing "
                "at the phone); the listening task's phone events are not simulated"
            )
        if len(alike) > 1:
            notes.append(
                f"levels {', '.join(alike)} are simulated alike: only a level named "
                f"{' or '.join(DISTRACTED_LEVELS)} changes the simulated person"
            )
    return VirtualSource(study.id, study.name, definition, None, notes)
