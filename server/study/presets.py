"""The paper's two studies as ready-made definitions, created by ``hallway db seed-demo``.

Study 1: five within-subject conditions (GL, PL, DPL, SM, NL), no distraction, six traversals per
trial, a stationary practice round, RoSAS + NASA-TLX + L1/L2 + comment after each trial and the
demographics at the end. Study 2: DPL, SM and NL with distraction as a between-subjects factor. As in
the paper, its ``none`` level is Study 1's cohort on DPL, SM and NL (``study_2_definition``: the
``level_source`` names Study 1 whenever a Study 1 is stored) and only the distraction cohort is
enrolled in Study 2; with no Study 1 in the database, Study 2 enrols both levels itself
(``STUDY_2``, and its report says every level was enrolled there). Participants at the
``distraction`` level do the listening task *during* each trial, as the paper ran
it: a passage narrated at 90 wpm on their phone with its questions as the passage reaches them
(``server.study.distraction``; the server narrates the three passages when it seeds the demo). The
post-trial quiz on the same passages stays an optional instrument: ``with_post_trial_quiz`` adds it.
Every condition runs the controllers as the paper's authors published them (profile "paper"); a condition
whose preset says ``"profile": "tuned"`` runs this project's tuned critics instead.
"""

from __future__ import annotations

from pathlib import Path

from sqlmodel import Session, select

from db.models import Study, StudyCreate
from server.study.studies import create_study

CONSENT_FORM_V1 = """Consent to take part in a study of robot navigation (form version 1)

You are invited to take part in a research study about how people experience a mobile robot that
moves through a hallway. In each trial you will walk back and forth along a hallway to place stickers
on easel pads while the robot moves in the opposite direction. A session lasts at most 40 minutes.

What is recorded: your position and heading from the motion-capture helmet, the robot's motion, and
your answers to short questionnaires after each trial. You are identified only by a participant code.
If you agree below, an overhead camera also records video of the hallway.

Taking part is voluntary. You may stop at any time without giving a reason, and you may ask for your
recorded data to be deleted. The robot moves slowly and stops automatically when tracking is lost;
an experimenter can stop it at any moment.

Please choose whether the video may be recorded and whether your anonymised data may be published
in a public data set. Both choices are optional and do not affect your participation."""

_POST_TRIAL = [
    {"instrument": "rosas", "version": 1, "when": "post_trial"},
    {"instrument": "nasa_tlx", "version": 1, "when": "post_trial"},
    {"instrument": "legibility", "version": 1, "when": "post_trial"},
    {"instrument": "comment", "version": 1, "when": "post_trial"},
]
_END = [{"instrument": "demographics", "version": 1, "when": "end"}]
_LABELS = {
    "GL": "Goal-based legibility",
    "PL": "Passing-side legibility",
    "DPL": "Dynamic passing-side legibility",
    "SM": "Social Momentum",
    "NL": "No legibility",
}


def _conditions(codes: list[str]) -> list[dict]:
    return [{"code": code, "label": _LABELS[code], "preset": {"strategy": code, "profile": "paper"}} for code in codes]


# What both of the paper's studies run alike: six traversals a trial after a stationary practice round,
# the same questionnaires and the same consent form.
_PAPER_PROTOCOL = {
    "traversals_per_trial": 6,
    "practice_trial": True,
    "practice_preset": {"strategy": "NL", "stationary": True},
    "instruments": _POST_TRIAL + _END,
    "consent_form_version": "1",
    "consent_form_text": CONSENT_FORM_V1,
}

STUDY_1 = StudyCreate(
    name="Study 1: intent representation",
    description="How the intent representation of legible motion shapes hallway passing (paper, Study 1).",
    conditions=_conditions(["GL", "PL", "DPL", "SM", "NL"]),
    **_PAPER_PROTOCOL,
)

STUDY_2 = StudyCreate(
    name="Study 2: legibility under distraction",
    description="Legible motion when the participant is distracted by a listening task (paper, Study 2).",
    conditions=_conditions(["DPL", "SM", "NL"]),
    between_factor={"name": "distraction", "levels": ["none", "distraction"]},
    **_PAPER_PROTOCOL,
)

#: Study 2's ``none`` level drawn from Study 1's participants (the paper's design).
STUDY_2_LEVEL_SOURCE = {"factor": "distraction", "level": "none", "study": STUDY_1.name}


def study_2_definition(session: Session, *, study_1_name: str = STUDY_1.name) -> StudyCreate:
    """The paper's Study 2: its ``none`` level drawn from the study named ``study_1_name`` when the
    database holds one, otherwise ``STUDY_2`` as is (both levels enrolled in Study 2)."""
    if session.exec(select(Study.id).where(Study.name == study_1_name)).first() is None:
        return STUDY_2
    return StudyCreate.model_validate(
        {**STUDY_2.model_dump(), "level_source": {**STUDY_2_LEVEL_SOURCE, "study": study_1_name}}
    )


DEMO_STUDIES = (STUDY_1, STUDY_2)

POST_TRIAL_QUIZ = [
    {
        "instrument": f"distraction_quiz_{letter}",
        "version": 1,
        "when": "post_trial",
        "levels": ["distraction"],
        "trials": [number],
    }
    for number, letter in enumerate("abc", start=1)
]
"""One listening-comprehension quiz after each trial at the distraction level (passages A, B, C)."""


def with_post_trial_quiz(definition: StudyCreate, *, name: str | None = None) -> StudyCreate:
    """``definition`` with the post-trial quiz added before the end-of-session instruments."""
    data = definition.model_dump()
    post = [use for use in data["instruments"] if use["when"] == "post_trial"]
    end = [use for use in data["instruments"] if use["when"] == "end"]
    return StudyCreate.model_validate(
        {**data, "name": name or data["name"], "instruments": post + POST_TRIAL_QUIZ + end}
    )


def seed_demo_studies(session: Session, *, actor: str, data_dir: Path | None = None) -> dict[str, bool]:
    """Create the demo studies that do not exist yet; returns name -> whether it was created now.

    With ``data_dir`` (where the server keeps audio) Study 2 also gets its in-trial listening task.
    """
    created = {}
    for definition in DEMO_STUDIES:
        study = session.exec(select(Study).where(Study.name == definition.name)).first()
        created[definition.name] = study is None
        if study is None:
            chosen = study_2_definition(session) if definition is STUDY_2 else definition
            study = create_study(session, chosen, actor=actor)
        if data_dir is not None and definition is STUDY_2:
            from server.study.distraction.demo import seed_materials

            seed_materials(session, study.id, data_dir=data_dir, actor=actor)
    return created
