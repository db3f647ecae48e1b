"""Errors the study logic raises, shaped for the HTTP layer: each knows its status code and a JSON detail.

``InvalidInputError``/``InvalidAnswersError`` map to 422 and name the field or item with its allowed values;
``StepConflictError`` and the other conflicts map to 409 and name the participant's current step.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any, TypeVar

T = TypeVar("T")


class StudyToolError(Exception):
    """Base class; ``detail()`` is what an HTTP response body carries."""

    status_code = 400

    def detail(self) -> dict[str, Any]:
        return {"message": str(self)}


class NotFoundError(StudyToolError):
    status_code = 404

    def __init__(self, entity: str, key: Any):
        self.entity, self.key = entity, key
        super().__init__(f"{entity} {key!r} does not exist")

    def detail(self) -> dict[str, Any]:
        return {"message": str(self), "entity": self.entity, "key": self.key}


def found(row: T | None, entity: str, key: Any) -> T:
    """``row`` as looked up, or ``NotFoundError(entity, key)`` when the lookup found nothing."""
    if row is None:
        raise NotFoundError(entity, key)
    return row


class InvalidInputError(StudyToolError):
    """One field of a request is wrong; ``allowed`` says what would be accepted."""

    status_code = 422

    def __init__(self, field: str, message: str, allowed: Any = None):
        self.field, self.allowed = field, allowed
        text = f"{field}: {message}"
        if allowed is not None:
            text += f" (allowed: {allowed})"
        super().__init__(text)

    def detail(self) -> dict[str, Any]:
        return {"message": str(self), "field": self.field, "allowed": self.allowed}


@dataclass(frozen=True)
class AnswerProblem:
    """What is wrong with one answer: the instrument, the item (None for the instrument itself), why."""

    instrument: str
    item: str | None
    problem: str
    allowed: Any = None

    def __str__(self) -> str:
        where = f"{self.instrument}.{self.item}" if self.item else self.instrument
        suffix = f" (allowed: {self.allowed})" if self.allowed is not None else ""
        return f"{where}: {self.problem}{suffix}"


class InvalidAnswersError(StudyToolError):
    """A questionnaire page was rejected; every bad answer is listed and nothing was saved."""

    status_code = 422

    def __init__(self, problems: list[AnswerProblem]):
        self.problems = list(problems)
        super().__init__("; ".join(str(problem) for problem in self.problems))

    @property
    def items(self) -> list[str]:
        return [problem.item or problem.instrument for problem in self.problems]

    def detail(self) -> dict[str, Any]:
        return {"message": str(self), "problems": [asdict(problem) for problem in self.problems]}


class ConflictError(StudyToolError):
    status_code = 409


class StepConflictError(ConflictError):
    """The requested action does not fit the participant's current protocol step."""

    def __init__(self, current_step: str, attempted: str, why: str = ""):
        self.current_step, self.attempted = current_step, attempted
        text = f"cannot {attempted}: the current step is {current_step!r}"
        super().__init__(f"{text}; {why}" if why else text)

    def detail(self) -> dict[str, Any]:
        return {"message": str(self), "current_step": self.current_step, "attempted": self.attempted}


class ParticipantInactiveError(ConflictError):
    """The participant was withdrawn or excluded; their session cannot continue."""

    def __init__(self, code: str, status: str):
        self.code, self.status = code, status
        super().__init__(f"participant {code} is {status}; their session cannot continue")

    def detail(self) -> dict[str, Any]:
        return {"message": str(self), "current_step": self.status, "participant": self.code}


class AlreadyExistsError(ConflictError):
    def __init__(self, entity: str, key: Any):
        self.entity, self.key = entity, key
        super().__init__(f"{entity} {key!r} already exists")


class AnswerConflictError(ConflictError):
    """A page that was already submitted came back with different answers; the stored ones stay."""

    def __init__(self, step: str, items: list[str]):
        self.step, self.changed = step, items
        super().__init__(
            f"step {step!r} was already submitted with different answers for {items}; "
            "saved answers are never overwritten"
        )
