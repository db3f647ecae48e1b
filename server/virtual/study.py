"""A virtual study: the study's real protocol walked with simulated participants.

Enrolment (between-subjects level and Latin-square row as for anyone), consent recorded for a simulated
person, the practice round skipped, every trial simulated (in parallel as Ray tasks, with the trial's own
seed and the participant's fixed draw from the population) and stored through the recorder, participant by
participant as soon as that participant's trials are back (so a large study never holds every trial's
frames at once), questionnaires handled by the declared response model (``RESPONSE_MODELS``: "skip" skips
every questionnaire step with that reason; "paper-ordinal" answers every item through the tablet's path,
``server.virtual.responses``), then the analysis report. The study is marked virtual
(``server.study.virtual``) so no real-data export takes it, and by default it lives in its own database
under ``data/virtual/``.
"""

from __future__ import annotations

import itertools
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from sqlmodel import Session

from controller import load_population
from db import make_session_factory
from db.models import StudyCreate
from server.robot.recorder import Recorder, TrialFrame
from server.robot.telemetry import TelemetryBus
from server.study import complete_step, finish_trial, prepare_trial, record_consent, skip_step, start_trial
from server.study import participants as enrolment
from server.study.plan import session_state
from server.study.studies import create_study
from server.study.virtual import virtual_definition
from server.virtual.evaluate import TrialSpec
from server.virtual.pool import TrialPool
from server.virtual.response_models import RESPONSE_MODELS
from server.virtual.responses import Experience, PaperOrdinal, Respondent, answer_due_questionnaires

ACTOR = "virtual-study"
DISTRACTED_LEVELS = ("distraction", "distracted")


@dataclass
class VirtualStudy:
    study_id: int
    name: str
    participants: list[str]
    results: list[dict[str, Any]] = field(default_factory=list)
    frames_recorded: int = 0
    answers_stored: int = 0


def _consent(study) -> dict:
    return {
        "form_version": study.consent_form_version,
        "form_sha256": study.consent_form_sha256,
        "agreed": True,
        "video_opt_in": False,
        "publish_opt_in": False,
    }


def plan_specs(
    definition: StudyCreate, orders: list[tuple[str, str | None, list[str]]], *, seed: int, population: str | None
) -> list[TrialSpec]:
    """One spec per (participant, condition): the participant's draw is fixed across its trials."""
    pop = load_population(population)
    rng = np.random.default_rng(seed)
    specs = []
    for p_index, (code, level, order) in enumerate(orders):
        distracted = level in DISTRACTED_LEVELS
        person = pop.sample(rng, distracted=distracted).to_dict()
        for k, condition in enumerate(order, start=1):
            preset = next(c.preset for c in definition.conditions if c.code == condition)
            specs.append(
                TrialSpec(
                    strategy=preset.get("strategy", condition),
                    participant=person,
                    seed=seed * 100_000 + p_index * 100 + k,
                    traversals=definition.traversals_per_trial,
                    profile=preset.get("profile", "paper"),
                    participant_code=code,
                    condition=condition,
                    level=level,
                    actuation_lag=pop.robot_lag,
                )
            )
    return specs


def _skip_questionnaires(session: Session, participant_id: int, response_model: str) -> None:
    """Skip the questionnaire steps now due, with the response model named as the reason."""
    reason = f"virtual participant (response model: {response_model})"
    while (step := session_state(session, participant_id).current) is not None and step.kind == "questionnaire":
        skip_step(session, participant_id, actor=ACTOR, reason=reason)


def _questionnaires(
    session: Session, participant_id: int, respondent: Respondent | None, experience: Experience | None
) -> int:
    """The questionnaire steps now due: answered by ``respondent``, or skipped ("skip"); answers stored."""
    if respondent is None:
        _skip_questionnaires(session, participant_id, "skip")
        return 0
    return answer_due_questionnaires(session, participant_id, respondent, experience, actor=ACTOR)


def run_virtual_study(
    engine,
    definition: StudyCreate,
    *,
    participants: int,
    pool: TrialPool,
    seed: int = 0,
    label: str = "run 1",
    population: str | None = None,
    response_model: str = "skip",
    traversals: int | None = None,
    level: str | None = None,
    on_progress: Callable[[int, int], None] | None = None,
) -> VirtualStudy:
    """Enrol ``participants`` simulated people in a virtual copy of ``definition`` and run its protocol.

    ``level`` enrols everyone at one between-subjects level (e.g. Study 2's "distraction" cohort); by
    default enrolment balances the levels as for real participants.
    """
    if not isinstance(participants, int) or not 1 <= participants <= 10_000:
        raise ValueError(f"participants must be an integer in [1, 10000], got {participants!r}")
    if response_model not in RESPONSE_MODELS:
        raise ValueError(f"response_model must be one of {list(RESPONSE_MODELS)}, got {response_model!r}")
    model = PaperOrdinal(seed) if response_model == PaperOrdinal.name else None
    if traversals is not None:
        definition = definition.model_copy(update={"traversals_per_trial": traversals})
    definition = virtual_definition(definition, label)
    session_factory = make_session_factory(engine)
    with session_factory() as session:
        study = create_study(session, definition, actor=ACTOR)
        people = []
        for _ in range(participants):
            data = {} if level is None else {"between_level": level}
            person = enrolment.enrol_participant(session, study.id, data, actor=ACTOR)
            people.append((person.id, person.code, person.between_level, list(person.condition_order)))
        study_id, name = study.id, study.name
        consent = _consent(study)
    specs = plan_specs(definition, [(c, lv, o) for _, c, lv, o in people], seed=seed, population=population)
    per_person = Counter(spec.participant_code for spec in specs)
    arriving = zip(specs, pool.stream(specs, on_progress, keep_frames=True), strict=True)
    out = VirtualStudy(study_id, name, [code for _, code, _, _ in people])
    bus = TelemetryBus()
    # A simulated trial reaches the recorder whole, thousands of frames at once: a backlog by design, not a
    # recorder falling behind a live robot, so no recorder_behind events (recorder.flush bounds each commit).
    recorder = Recorder(bus, session_factory, behind_threshold=None)
    recorder.start()
    try:
        for index, (pid, code, level, _) in enumerate(people):
            # this participant's trials as they arrive; later participants' trials run on meanwhile, or wait
            # in Ray's object store, so this process holds only the finished trials not yet recorded
            trials = list(itertools.islice(arriving, per_person[code]))
            assert [spec.participant_code for spec, _ in trials] == [code] * per_person[code], code
            respondent = None if model is None else model.respondent(index, distracted=level in DISTRACTED_LEVELS)
            with session_factory() as session:
                record_consent(session, pid, consent, actor=ACTOR)
                complete_step(session, pid, "instructions", actor=ACTOR)
                current = session_state(session, pid).current
                if current is not None and current.kind == "trial" and current.trial_index == 0:
                    skip_step(session, pid, actor=ACTOR, reason="virtual participant: no practice round")
                for spec, result in trials:
                    trial = prepare_trial(session, pid, actor=ACTOR, seed=spec.seed)
                    assert trial.condition == spec.condition, (trial.condition, spec.condition)
                    start_trial(session, trial.id, actor=ACTOR)
                    for frame in result.pop("frames"):
                        bus.publish(TrialFrame(trial.id, frame))
                        out.frames_recorded += 1
                    if not recorder.flush(120.0):
                        raise RuntimeError("the recorder did not commit the virtual trial's frames in time")
                    finish_trial(session, trial.id, actor=ACTOR)
                    experience = Experience.of_trial(spec.strategy, result)
                    out.answers_stored += _questionnaires(session, pid, respondent, experience)
                    result.pop("header", None)
                    out.results.append(result | {"participant": code, "condition": spec.condition, "level": spec.level})
                out.answers_stored += _questionnaires(session, pid, respondent, None)
                complete_step(session, pid, "debrief", actor=ACTOR)
    finally:
        status = recorder.stop()
    if status["errors"]:
        raise RuntimeError(f"the recorder reported {status['errors']} errors: {status['last_error']}")
    return out
