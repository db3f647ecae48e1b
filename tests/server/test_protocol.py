"""The session protocol: the full Study 1 path, refused jumps, restarts, withdrawal, repeats and skips."""

from __future__ import annotations

import pytest
from sqlmodel import Session, func, select

import db
from db.models import Consent, Participant, Response, SessionStep, Trial
from server.audit import audit_trail
from server.errors import (
    AnswerConflictError,
    InvalidAnswersError,
    InvalidInputError,
    ParticipantInactiveError,
    StepConflictError,
)
from server.study import (
    COMPLETED,
    add_note,
    complete_step,
    finish_trial,
    interrupt_trial,
    prepare_trial,
    present_questionnaire,
    record_consent,
    repeat_trial,
    session_plan,
    session_state,
    skip_step,
    start_trial,
    step_scores,
    submit_questionnaire,
)
from server.study import participants as enrolment
from server.study.consent import declined
from server.study.presets import STUDY_1, STUDY_2, with_post_trial_quiz
from server.study.studies import create_study
from tests.server.factories import consent_for, run_trial

ACTOR = "experimenter"


def rosas_answers(value: int = 5) -> dict[str, int]:
    items = ["capable", "responsive", "interactive", "reliable", "competent", "knowledgeable"]
    items += ["scary", "strange", "awkward", "dangerous", "awful", "aggressive"]
    return dict.fromkeys(items, value)


def post_trial_page(value: int = 5) -> dict:
    tlx = dict.fromkeys(["mental", "physical", "temporal", "performance", "effort", "frustration"], 2 * value)
    return {
        "rosas": rosas_answers(value),
        "nasa_tlx": tlx,
        "legibility": {"L1": 2, "L2": 6},
        "comment": {"comment": "it gave me space"},
    }


FINAL_PAGE = {"demographics": {"age": 24, "gender": "prefer_not_to_say", "robotics_familiarity": 3}}


@pytest.fixture
def study1(session):
    return create_study(session, STUDY_1, actor=ACTOR)


@pytest.fixture
def participant(session, study1):
    return enrolment.enrol_participant(session, study1.id, actor=ACTOR)


def answer_questionnaire(session, participant_id: int, page: dict) -> list[Response]:
    shown = present_questionnaire(session, participant_id, actor=ACTOR)
    return submit_questionnaire(session, participant_id, shown.step, page, actor="tablet")


def advance_to(session, study, participant_id: int, target: str) -> None:
    """Walk the legal path until the current step is ``target``."""
    while (state := session_state(session, participant_id)).step != target:
        step = state.current
        if step.kind == "consent":
            record_consent(session, participant_id, consent_for(study), actor="tablet")
        elif step.kind in ("instructions", "debrief"):
            complete_step(session, participant_id, step.key, actor=ACTOR)
        elif step.kind == "trial":
            run_trial(session, participant_id)
        else:
            answer_questionnaire(session, participant_id, FINAL_PAGE if step.trial_index is None else post_trial_page())


def _count(session, model) -> int:
    return session.exec(select(func.count()).select_from(model)).one()


def test_full_study_1_path(session, study1, participant):
    plan = [step.key for step in session_plan(study1, participant)]
    trials = [f"{kind}:{k}" for k in range(1, 6) for kind in ("trial", "questionnaire")]
    assert plan == ["consent", "instructions", "practice", *trials, "final_questionnaire", "debrief"]
    assert participant.condition_order == ["GL", "PL", "NL", "DPL", "SM"]
    advance_to(session, study1, participant.id, "instructions")
    assert session.get(Participant, participant.id).status == "consented"
    advance_to(session, study1, participant.id, "trial:1")
    practice = session.exec(select(Trial).where(Trial.index == 0)).one()
    assert practice.is_practice and practice.controller_config["stationary"] is True
    assert session.get(Participant, participant.id).status == "in_progress"
    advance_to(session, study1, participant.id, COMPLETED)
    assert session.get(Participant, participant.id).status == "completed"
    trials = session.exec(select(Trial).where(Trial.index > 0).order_by(Trial.index)).all()
    assert [t.condition for t in trials] == participant.condition_order
    assert [t.controller_config for t in trials] == [
        {"strategy": c, "profile": "paper", "traversals": 6} for c in participant.condition_order
    ]
    assert all(t.status == "completed" and t.started_at and t.ended_at for t in trials)
    assert _count(session, Response) == 5 * (12 + 6 + 2 + 1) + 3
    rosas = session.exec(
        select(Response).where(Response.step == "questionnaire:3", Response.instrument == "rosas")
    ).all()
    assert sorted(r.position for r in rosas) == list(range(12))
    assert {r.trial_id for r in rosas} == {trials[2].id}
    scores = step_scores(session, participant.id, "questionnaire:1")
    assert scores["rosas"] == {"competence": 5.0, "discomfort": 5.0}
    assert scores["nasa_tlx"] == {"raw_tlx": 45.0}
    actions = [entry.action for entry in audit_trail(session, entity="participant", entity_id=participant.id)]
    assert actions.count("step") == len(plan) and "enrol" in actions


def _attempts(session, study, participant_id: int):
    """Every protocol action, each aimed at a definite step; those for steps other than the current fail."""

    def consent():
        record_consent(session, participant_id, consent_for(study), actor="tablet")

    def trial():
        prepare_trial(session, participant_id, actor=ACTOR)

    def show():
        present_questionnaire(session, participant_id, actor=ACTOR)

    return {
        "consent": consent,
        "instructions": lambda: complete_step(session, participant_id, "instructions", actor=ACTOR),
        "trial": trial,
        "questionnaire": show,
        "submit:2": lambda: submit_questionnaire(
            session, participant_id, "questionnaire:2", post_trial_page(), actor="tablet"
        ),
        "final": lambda: submit_questionnaire(
            session, participant_id, "final_questionnaire", FINAL_PAGE, actor="tablet"
        ),
        "debrief": lambda: complete_step(session, participant_id, "debrief", actor=ACTOR),
    }


LEGAL = {
    "consent": {"consent"},
    "instructions": {"instructions"},
    "practice": {"trial"},
    "trial:1": {"trial"},
    "questionnaire:1": {"questionnaire"},
    "trial:2": {"trial"},
    "questionnaire:2": {"questionnaire", "submit:2"},
    "final_questionnaire": {"questionnaire", "final"},
    "debrief": {"debrief"},
}


@pytest.mark.parametrize("current", list(LEGAL))
def test_every_illegal_jump_is_refused_naming_the_current_step(session, study1, participant, current):
    advance_to(session, study1, participant.id, current)
    before = (_count(session, SessionStep), _count(session, Response), _count(session, Trial))
    order = list(LEGAL)
    refused = 0
    for name, attempt in _attempts(session, study1, participant.id).items():
        if name in LEGAL[current]:
            continue
        target = {"submit:2": "questionnaire:2", "final": "final_questionnaire"}.get(name, name)
        if target in order and order.index(target) < order.index(current) and name != "trial":
            continue  # a completed step: repeating it is idempotent, tested separately
        if name == "questionnaire" and current in ("questionnaire:1", "questionnaire:2"):
            continue
        with pytest.raises(StepConflictError) as caught:
            attempt()
        assert caught.value.current_step == current, name
        assert current in str(caught.value)
        refused += 1
    assert refused >= 2
    assert (_count(session, SessionStep), _count(session, Response), _count(session, Trial)) == before


def test_restart_mid_session_resumes_at_the_right_step(engine, session, study1, participant):
    advance_to(session, study1, participant.id, "trial:2")
    trial = prepare_trial(session, participant.id, actor=ACTOR)
    start_trial(session, trial.id, actor=ACTOR)
    session.close()
    engine.dispose()
    with Session(db.make_engine(engine.url), expire_on_commit=False) as fresh:
        state = session_state(fresh, participant.id)
        assert state.step == "trial:2" and state.trial.id == trial.id and state.trial.status == "running"
        finish_trial(fresh, trial.id, actor=ACTOR)
        assert session_state(fresh, participant.id).step == "questionnaire:2"


def test_withdrawn_participant_cannot_continue(session, study1, participant):
    advance_to(session, study1, participant.id, "trial:1")
    trial = prepare_trial(session, participant.id, actor=ACTOR)
    start_trial(session, trial.id, actor=ACTOR)
    with pytest.raises(InvalidInputError, match="reason"):
        enrolment.withdraw_participant(session, participant.id, actor=ACTOR, reason=" ")
    enrolment.withdraw_participant(session, participant.id, actor=ACTOR, reason="felt unwell")
    assert session.get(Trial, trial.id).status == "aborted"
    assert session_state(session, participant.id).step == "withdrawn"
    for attempt in _attempts(session, study1, participant.id).values():
        with pytest.raises(ParticipantInactiveError, match="withdrawn"):
            attempt()
    with pytest.raises(ParticipantInactiveError):
        finish_trial(session, trial.id, actor=ACTOR)
    assert enrolment.included_participants(session, study1.id) == []


def test_no_valid_consent_no_trial(session, study1, participant):
    with pytest.raises(InvalidInputError, match="form_sha256") as caught:
        record_consent(session, participant.id, consent_for(study1) | {"form_sha256": "a" * 64}, actor="t")
    assert caught.value.allowed == study1.consent_form_sha256
    with pytest.raises(InvalidInputError, match="form_version"):
        record_consent(session, participant.id, consent_for(study1) | {"form_version": "0"}, actor="t")
    first = record_consent(session, participant.id, consent_for(study1), actor="tablet")
    again = record_consent(session, participant.id, consent_for(study1), actor="tablet")
    assert again.id == first.id and _count(session, Consent) == 1
    with pytest.raises(StepConflictError, match="already given"):
        record_consent(session, participant.id, consent_for(study1) | {"video_opt_in": True}, actor="t")


def test_declining_consent_ends_the_session_and_no_trial_can_start(session, study1, participant):
    record_consent(session, participant.id, consent_for(study1, agreed=False), actor="tablet")
    assert session_state(session, participant.id).step == "withdrawn"
    assert declined(session.get(Participant, participant.id))
    with pytest.raises(ParticipantInactiveError):
        prepare_trial(session, participant.id, actor=ACTOR)
    with pytest.raises(ParticipantInactiveError):
        record_consent(session, participant.id, consent_for(study1), actor="tablet")


def test_trial_start_rechecks_consent(session, study1, participant):
    advance_to(session, study1, participant.id, "practice")
    trial = prepare_trial(session, participant.id, actor=ACTOR)
    session.add(Consent(participant_id=participant.id, **(consent_for(study1, agreed=False))))
    session.commit()
    with pytest.raises(StepConflictError, match="no valid consent"):
        start_trial(session, trial.id, actor=ACTOR)
    assert session.get(Trial, trial.id).status == "pending"


@pytest.mark.parametrize(
    ("change", "item"),
    [
        (lambda page: page["rosas"].update(capable=10), "capable"),
        (lambda page: page["nasa_tlx"].update(effort="high"), "effort"),
        (lambda page: page["legibility"].update(L3=4), "L3"),
        (lambda page: page["legibility"].pop("L2"), "L2"),
        (lambda page: page.update(demographics={"age": 30}), "demographics"),
    ],
)
def test_bad_answers_are_rejected_and_nothing_is_saved(session, study1, participant, change, item):
    advance_to(session, study1, participant.id, "questionnaire:1")
    present_questionnaire(session, participant.id, actor=ACTOR)
    page = post_trial_page()
    change(page)
    with pytest.raises(InvalidAnswersError) as caught:
        submit_questionnaire(session, participant.id, "questionnaire:1", page, actor="tablet")
    assert item in caught.value.items
    assert _count(session, Response) == 0
    assert session_state(session, participant.id).step == "questionnaire:1"


def test_resubmission_is_idempotent_and_changes_are_refused(session, study1, participant):
    advance_to(session, study1, participant.id, "questionnaire:1")
    first = answer_questionnaire(session, participant.id, post_trial_page(4))
    again = submit_questionnaire(session, participant.id, "questionnaire:1", post_trial_page(4), actor="t")
    assert [r.id for r in again] == sorted(r.id for r in first)
    with pytest.raises(AnswerConflictError, match="rosas.capable"):
        submit_questionnaire(session, participant.id, "questionnaire:1", post_trial_page(6), actor="t")
    stored = session.exec(select(Response.value_int).where(Response.item == "capable")).all()
    assert stored == [4]


def test_shown_order_is_stored_and_reused(session, study1, participant):
    advance_to(session, study1, participant.id, "questionnaire:1")
    first = present_questionnaire(session, participant.id, actor=ACTOR)
    second = present_questionnaire(session, participant.id, actor=ACTOR)
    assert [p.item_order for p in first.instruments] == [p.item_order for p in second.instruments]
    answers = submit_questionnaire(session, participant.id, "questionnaire:1", post_trial_page(), actor="t")
    order = first.instruments[0].item_order
    assert {r.item: r.position for r in answers if r.instrument == "rosas"} == {i: order.index(i) for i in order}


def test_submit_without_showing_the_page_is_refused(session, study1, participant):
    advance_to(session, study1, participant.id, "questionnaire:1")
    with pytest.raises(StepConflictError, match="not shown"):
        submit_questionnaire(session, participant.id, "questionnaire:1", post_trial_page(), actor="t")


def test_interrupted_trial_is_repeated_and_kept(session, study1, participant):
    advance_to(session, study1, participant.id, "trial:1")
    first = prepare_trial(session, participant.id, actor=ACTOR, seed=11)
    start_trial(session, first.id, actor=ACTOR)
    interrupt_trial(session, first.id, actor=ACTOR, reason="e-stop")
    with pytest.raises(StepConflictError, match="repeat or skip"):
        prepare_trial(session, participant.id, actor=ACTOR)
    second = repeat_trial(session, participant.id, actor=ACTOR, reason="e-stop pressed", seed=12)
    assert (second.attempt, second.condition, second.controller_config) == (2, "GL", first.controller_config)
    old = session.get(Trial, first.id)
    assert old.superseded and old.status == "interrupted" and old.status_reason == "e-stop"
    with pytest.raises(StepConflictError, match="not the current step's trial"):
        start_trial(session, first.id, actor=ACTOR)
    start_trial(session, second.id, actor=ACTOR)
    finish_trial(session, second.id, actor=ACTOR)
    assert session_state(session, participant.id).step == "questionnaire:1"


def test_skipping_a_trial_skips_its_questionnaire(session, study1, participant):
    advance_to(session, study1, participant.id, "trial:1")
    with pytest.raises(InvalidInputError, match="reason"):
        skip_step(session, participant.id, actor=ACTOR, reason="")
    pending = prepare_trial(session, participant.id, actor=ACTOR)
    state = skip_step(session, participant.id, actor=ACTOR, reason="robot battery empty")
    assert state.step == "trial:2"
    assert session.get(Trial, pending.id).status == "aborted"
    steps = {s.step: s for s in session.exec(select(SessionStep))}
    assert steps["trial:1"].outcome == steps["questionnaire:1"].outcome == "skipped"
    assert steps["trial:1"].reason == "robot battery empty"


def test_consent_cannot_be_skipped(session, participant):
    with pytest.raises(StepConflictError, match="consent cannot be skipped"):
        skip_step(session, participant.id, actor=ACTOR, reason="hurry")


def test_controller_config_must_match_the_condition(session, study1, participant):
    advance_to(session, study1, participant.id, "trial:1")
    with pytest.raises(InvalidInputError, match="controller_config.strategy") as caught:
        prepare_trial(session, participant.id, actor=ACTOR, controller_config={"strategy": "SM"})
    assert caught.value.allowed == "GL"
    trial = prepare_trial(session, participant.id, actor=ACTOR, controller_config={"strategy": "GL", "samples": 250})
    assert trial.controller_config == {"strategy": "GL", "profile": "paper", "traversals": 6, "samples": 250}


def test_study_presets_run_the_paper_profile_and_a_condition_can_choose_tuned(session, study1, participant):
    from server.robot.controller_process import build_controller

    assert all(c.preset["profile"] == "paper" for study in (STUDY_1, STUDY_2) for c in study.conditions)
    advance_to(session, study1, participant.id, "trial:1")
    trial = prepare_trial(
        session, participant.id, actor=ACTOR, controller_config={"strategy": "GL", "profile": "tuned"}
    )
    assert trial.controller_config["profile"] == "tuned"
    paper = build_controller({"strategy": "GL", "profile": "paper", "traversals": 6}, 1, {})
    tuned = build_controller(trial.controller_config, 1, {})
    assert paper.config_dict()["profile"] == "paper" and tuned.config_dict()["profile"] == "tuned"


def test_notes_attach_to_own_trials_only(session, study1, participant):
    advance_to(session, study1, participant.id, "trial:1")
    note = add_note(session, participant.id, "walked very fast", actor=ACTOR)
    assert note.author == ACTOR and note.trial_id is None
    with pytest.raises(InvalidInputError, match="trial_id"):
        add_note(session, participant.id, "x", actor=ACTOR, trial_id=999)
    with pytest.raises(InvalidInputError, match="text"):
        add_note(session, participant.id, "", actor=ACTOR)


def test_optional_post_trial_quiz_is_due_only_for_distraction_and_per_trial(session):
    study = create_study(session, with_post_trial_quiz(STUDY_2), actor=ACTOR)
    distracted = enrolment.enrol_participant(session, study.id, {"between_level": "distraction"}, actor=ACTOR)
    calm = enrolment.enrol_participant(session, study.id, {"between_level": "none"}, actor=ACTOR)
    plan = {step.key: step.instruments for step in session_plan(study, distracted)}
    assert ("distraction_quiz_b", 1) in plan["questionnaire:2"]
    assert ("distraction_quiz_a", 1) not in plan["questionnaire:2"]
    calm_plan = session_plan(study, calm)
    assert not any("quiz" in name for step in calm_plan for name, _ in step.instruments)
    advance_to(session, study, calm.id, "questionnaire:1")
    present_questionnaire(session, calm.id, actor=ACTOR)
    page = post_trial_page() | {"distraction_quiz_a": {"q1": "clock", "q2": "horn", "q3": "month"}}
    with pytest.raises(InvalidAnswersError, match="distraction_quiz_a: is not due"):
        submit_questionnaire(session, calm.id, "questionnaire:1", page, actor="tablet")
    advance_to(session, study, distracted.id, "questionnaire:1")
    answer_questionnaire(session, distracted.id, page)
    assert step_scores(session, distracted.id, "questionnaire:1")["distraction_quiz_a"] == {"correct": 3.0}


def test_study_2_preset_runs_the_listening_task_in_the_trial_not_after_it(session):
    study = create_study(session, STUDY_2, actor=ACTOR)
    distracted = enrolment.enrol_participant(session, study.id, {"between_level": "distraction"}, actor=ACTOR)
    plan = session_plan(study, distracted)
    assert not any(name.startswith("distraction_quiz") for step in plan for name, _ in step.instruments)
