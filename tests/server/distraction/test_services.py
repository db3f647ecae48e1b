"""The distraction services on SQLite and PostgreSQL: uploaded audio is stored once and versioned,
passages rotate across participants (a cyclic Latin square), phone events are stored once each."""

from __future__ import annotations

import io

import numpy as np
import pytest
import soundfile
from sqlmodel import select

from db.models import DistractionEvent, Event
from server.study import participants as enrolment
from server.study import prepare_trial, skip_step, start_trial
from server.study.distraction import PassageIn, assign, record_events, save_passage, save_setup
from server.study.distraction.events import PhoneEventIn
from server.study.presets import STUDY_2
from server.study.studies import create_study
from tests.server.distraction.materials import passage_body
from tests.server.factories import through_instructions

ACTOR = "test"


def _wav(seconds: float) -> str:
    import base64

    out = io.BytesIO()
    samples = (0.1 * np.sin(np.arange(int(16_000 * seconds)) / 16_000 * 2 * np.pi * 330)).astype("float32")
    soundfile.write(out, samples, 16_000, format="WAV", subtype="PCM_16")
    return base64.b64encode(out.getvalue()).decode()


@pytest.fixture
def study(session, tmp_path):
    study = create_study(session, STUDY_2, actor=ACTOR)
    save_setup(session, study.id, {"levels": ["distraction"], "start_offset_s": 1.5}, actor=ACTOR)
    for key in ("a", "b", "c"):
        save_passage(session, study.id, passage_body(key, audio_base64=_wav(10.0)), data_dir=tmp_path, actor=ACTOR)
    return study


def _start_trial_one(session, study, participant):
    through_instructions(session, study, participant.id, publish=False, actor=ACTOR)
    skip_step(session, participant.id, actor=ACTOR, reason="no practice in this test")
    trial = prepare_trial(session, participant.id, actor=ACTOR)
    start_trial(session, trial.id, actor=ACTOR)
    return trial


def test_passages_rotate_across_participants_and_versions_are_kept(session, study, tmp_path):
    revised = save_passage(
        session,
        study.id,
        passage_body("a", title="A, revised", audio_base64=_wav(10.0)),
        data_dir=tmp_path,
        actor=ACTOR,
    )
    assert revised.version == 2 and len(list(tmp_path.joinpath("distraction").glob("*.wav"))) == 1  # same audio
    keys = []
    for _ in range(4):
        participant = enrolment.enrol_participant(session, study.id, {"between_level": "distraction"}, actor=ACTOR)
        task = assign(session, _start_trial_one(session, study, participant))
        keys.append((task.passage.key, task.passage.version, task.position, task.start_offset_s))
    assert keys == [("a", 2, 0, 1.5), ("b", 1, 1, 1.5), ("c", 1, 2, 1.5), ("a", 2, 0, 1.5)]
    calm = enrolment.enrol_participant(session, study.id, {"between_level": "none"}, actor=ACTOR)
    assert assign(session, _start_trial_one(session, study, calm)) is None
    with pytest.raises(ValueError, match="key must index one of the 2 options"):
        PassageIn.model_validate(passage_body("d", questions=[{**passage_body()["questions"][1], "key": 2}]))


def test_each_phone_event_is_stored_once_with_its_event_list_entry(session, study):
    participant = enrolment.enrol_participant(session, study.id, {"between_level": "distraction"}, actor=ACTOR)
    trial = _start_trial_one(session, study, participant)
    assign(session, trial)
    events = [
        PhoneEventIn(event_id="s0", seq=0, kind="question_shown", t=4.0, question_id="q2", position_s=2.5),
        PhoneEventIn(event_id="s1", seq=1, kind="answer", t=5.5, question_id="q2", option=1),
    ]
    for _ in range(2):
        record_events(session, participant_id=participant.id, trial_id=trial.id, events=events)
    rows = session.exec(select(DistractionEvent).where(DistractionEvent.trial_id == trial.id)).all()
    assert [(r.kind, r.correct, r.latency_s) for r in rows] == [("question_shown", None, None), ("answer", True, 1.5)]
    listed = session.exec(select(Event).where(Event.trial_id == trial.id, Event.kind.startswith("distraction_"))).all()
    assert sorted(e.kind for e in listed) == ["distraction_answer", "distraction_question_shown"]
