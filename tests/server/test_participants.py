"""Enrolment: codes, balanced rows and levels that skip dropouts, row fill view, erasure on request."""

from __future__ import annotations

import pytest
from sqlmodel import select

from db.models import AuditLog, Consent, FrameChunk, Participant, Response, Trial
from server.errors import AlreadyExistsError, ConflictError, InvalidInputError, ParticipantInactiveError
from server.robot.frame_store import append_frames
from server.study import participants as enrolment
from server.study import record_consent
from server.study.counterbalance import balanced_latin_square
from server.study.presets import STUDY_1, STUDY_2
from server.study.studies import create_study, list_studies
from tests.server.factories import consent_for, simulated_trial_frames
from tests.server.test_protocol import ACTOR, advance_to

SQUARE = balanced_latin_square(["GL", "PL", "DPL", "SM", "NL"])


def test_rows_follow_enrolment_order_and_skip_withdrawn(session):
    study = create_study(session, STUDY_1, actor=ACTOR)
    people = [enrolment.enrol_participant(session, study.id, actor=ACTOR) for _ in range(4)]
    assert [p.code for p in people] == ["P001", "P002", "P003", "P004"]
    assert [p.counterbalance_row for p in people] == [0, 1, 2, 3]
    assert [tuple(p.condition_order) for p in people] == SQUARE[:4]
    enrolment.withdraw_participant(session, people[1].id, actor=ACTOR, reason="left early")
    enrolment.exclude_participant(session, people[2].id, actor=ACTOR, reason="did not follow instructions")
    refill = [enrolment.enrol_participant(session, study.id, actor=ACTOR) for _ in range(3)]
    assert [p.counterbalance_row for p in refill] == [1, 2, 4]
    fills = {fill.row: fill for fill in enrolment.counterbalance_status(session, study.id)}
    assert len(fills) == 10
    assert fills[1].participants == ["P005"] and fills[1].dropped_out == ["P002"]
    assert fills[9].participants == [] and fills[9].order == SQUARE[9]
    assert [p.code for p in enrolment.included_participants(session, study.id)] == [
        "P001",
        "P004",
        "P005",
        "P006",
        "P007",
    ]


def test_levels_are_balanced_and_rows_counted_within_each_level(session):
    study = create_study(session, STUDY_2, actor=ACTOR)
    people = [enrolment.enrol_participant(session, study.id, actor=ACTOR) for _ in range(8)]
    levels = [p.between_level for p in people]
    for block in range(4):
        assert sorted(levels[2 * block : 2 * block + 2]) == ["distraction", "none"]
    for level in ("none", "distraction"):
        assert [p.counterbalance_row for p in people if p.between_level == level] == [0, 1, 2, 3]


def test_enrolment_errors_name_the_field(session):
    study = create_study(session, STUDY_2, actor=ACTOR)
    with pytest.raises(InvalidInputError, match="between_level") as caught:
        enrolment.enrol_participant(session, study.id, {"between_level": "loud"}, actor=ACTOR)
    assert caught.value.allowed == ["none", "distraction"]
    with pytest.raises(InvalidInputError, match="code"):
        enrolment.enrol_participant(session, study.id, {"code": "Alice"}, actor=ACTOR)
    enrolment.enrol_participant(session, study.id, {"code": "P010"}, actor=ACTOR)
    with pytest.raises(AlreadyExistsError, match="P010"):
        enrolment.enrol_participant(session, study.id, {"code": "P010"}, actor=ACTOR)
    assert enrolment.next_participant_code(session, study.id) == "P011"
    assert len(session.exec(select(Participant)).all()) == 1


def test_study_definitions_are_validated(session):
    create_study(session, STUDY_1, actor=ACTOR)
    with pytest.raises(AlreadyExistsError, match="Study 1"):
        create_study(session, STUDY_1, actor=ACTOR)
    bad = STUDY_1.model_dump() | {
        "name": "other",
        "instruments": [{"instrument": "rosas", "version": 7, "when": "end"}],
    }
    with pytest.raises(InvalidInputError, match="rosas v7"):
        create_study(session, bad, actor=ACTOR)
    twice = STUDY_1.model_dump() | {"name": "twice", "conditions": [{"code": "GL"}, {"code": "GL"}]}
    with pytest.raises(InvalidInputError, match="repeated"):
        create_study(session, twice, actor=ACTOR)
    assert list_studies(session).count == 1


def test_erasure_needs_withdrawal_and_deletes_recorded_data(session):
    study = create_study(session, STUDY_1, actor=ACTOR)
    participant = enrolment.enrol_participant(session, study.id, actor=ACTOR)
    advance_to(session, study, participant.id, "trial:2")
    trial = session.exec(select(Trial).where(Trial.index == 1)).one()
    append_frames(session, trial.id, simulated_trial_frames(2.0))
    with pytest.raises(ConflictError, match="withdraw them before erasing"):
        enrolment.erase_participant_data(session, participant.id, actor=ACTOR, confirm="P001")
    enrolment.withdraw_participant(session, participant.id, actor=ACTOR, reason="asked to stop")
    erased = enrolment.erase_participant_data(session, participant.id, actor=ACTOR, confirm="P001")
    assert erased.erased_at is not None and erased.status == "withdrawn"
    for model in (Trial, FrameChunk, Response):
        assert session.exec(select(model)).all() == []
    assert len(session.exec(select(Consent)).all()) == 1
    entry = session.exec(select(AuditLog).where(AuditLog.action == "erase")).one()
    assert entry.detail["deleted"]["frame_chunk"] == 1 and entry.detail["deleted"]["response"] == 21
    with pytest.raises(ParticipantInactiveError):
        record_consent(session, participant.id, consent_for(study), actor="tablet")
