"""A small Study 1 run through the real protocol with recorded trajectories, for the report tests.

Each trial's frames carry 120 Hz human and 20 Hz robot tracking samples of hand-built encounters
(``tests.analysis.builders.back_and_forth_trial``: three traversals, both keep right or both keep left,
a little tracking noise) and a ``go`` event per traversal, so every trajectory measure is computed.
Questionnaire answers depend on the condition plus noise. ``P001``..``P00n`` complete the study; one
more participant withdraws after the first trial and another is excluded at the end.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cache

import numpy as np
from sqlmodel import Session

from controller import Command, Frame, HumanState, Observation, PoseSample, RobotState
from controller import Event as FrameEvent
from server.study import (
    complete_step,
    present_questionnaire,
    submit_questionnaire,
)
from server.study import participants as enrolment
from server.study.presets import STUDY_1, STUDY_2
from server.study.studies import create_study
from tests.analysis.builders import back_and_forth_trial
from tests.server.export_data import FINAL_PAGE, chunk_rows, store_frames
from tests.server.factories import run_trial, through_instructions

ACTOR = "experimenter"
VARIANTS = 6
_COMPETENCE = {"GL": 3, "PL": 4, "DPL": 6, "SM": 7, "NL": 4}


def _frames(variant: int) -> list[Frame]:
    trial = back_and_forth_trial(traversals=3, period=12.0, keep_right=variant % 3 != 0, noise=0.002, seed=variant)
    tr, rxy, th, hxy = trial["robot_t"], trial["robot_xy"], trial["human_t"], trial["human_xy"]
    go = list(trial["go_times"])
    frames, j = [], 0
    for i, t in enumerate(tr):
        samples = []
        while j < th.size and th[j] <= t:
            samples.append(PoseSample(float(th[j]), "human_1", float(hxy[j, 0]), float(hxy[j, 1]), 0.0))
            j += 1
        samples.append(PoseSample(float(t), "robot", float(rxy[i, 0]), float(rxy[i, 1]), 0.0))
        events = ()
        if go and t >= go[0]:
            go.pop(0)
            events = (FrameEvent(float(t), "go", {}),)
        h = hxy[max(j - 1, 0)]
        obs = Observation(
            float(t),
            RobotState(float(rxy[i, 0]), float(rxy[i, 1]), 0.0),
            (HumanState("human_1", float(h[0]), float(h[1]), 0.0),),
        )
        frames.append(Frame(i, float(t), obs, Command.zero(), None, events, tuple(samples)))
    return frames


@cache
def recorded_trial(variant: int) -> tuple[list[Frame], list[dict]]:
    """Frames and their encoded chunk rows of one trajectory variant (encoded once per test session)."""
    frames = _frames(variant)
    return frames, chunk_rows(frames)


def _page(condition: str, rng: np.random.Generator) -> dict:
    rosas = ["capable", "responsive", "interactive", "reliable", "competent", "knowledgeable"]
    discomfort = ["scary", "strange", "awkward", "dangerous", "awful", "aggressive"]
    base = _COMPETENCE[condition]
    page = {
        "rosas": {item: int(np.clip(base + rng.integers(-1, 2), 1, 9)) for item in rosas}
        | {item: int(np.clip(10 - base + rng.integers(-2, 2), 1, 9)) for item in discomfort},
        "nasa_tlx": {
            item: int(np.clip(12 - base + rng.integers(-3, 4), 1, 21))
            for item in ("mental", "physical", "temporal", "performance", "effort", "frustration")
        },
        "legibility": {"L1": int(np.clip(8 - base + rng.integers(-1, 2), 1, 7)), "L2": int(rng.integers(3, 8))},
        "comment": {"comment": "fine"},
    }
    return page


@dataclass
class ReportStudy:
    study_id: int
    completed: list[str] = field(default_factory=list)
    withdrawn: str = ""
    excluded: str = ""


def run_participant(session: Session, study, code: str, rng, *, stop_after: int | None = None) -> int:
    participant = enrolment.enrol_participant(session, study.id, {"code": code}, actor=ACTOR)
    through_instructions(session, study, participant.id)
    run_trial(session, participant.id)  # the practice round
    order = participant.condition_order[:stop_after] if stop_after else participant.condition_order
    for condition in order:
        frames, rows = recorded_trial(int(rng.integers(VARIANTS)))
        run_trial(session, participant.id, during=lambda trial, f=frames, r=rows: store_frames(session, trial.id, f, r))
        shown = present_questionnaire(session, participant.id, actor=ACTOR)
        page = _page(condition, rng)
        for presented in shown.instruments:  # the distraction quiz: the first choice of every item
            instrument = presented.instrument
            if instrument.id.startswith("distraction_quiz"):
                page[instrument.id] = {i.id: i.choices[0].value for i in instrument.items}
            elif instrument.id not in page:  # another study's own scales: anywhere on their range
                page[instrument.id] = {
                    i.id: int(rng.integers(i.min, i.max + 1)) for i in instrument.items if i.kind == "scale"
                }
        submit_questionnaire(session, participant.id, shown.step, page, actor="tablet")
    if stop_after is None:
        shown = present_questionnaire(session, participant.id, actor=ACTOR)
        submit_questionnaire(session, participant.id, shown.step, FINAL_PAGE, actor="tablet")
        complete_step(session, participant.id, "debrief", actor=ACTOR)
    return participant.id


def build_report_study(
    session: Session,
    *,
    n_completed: int = 4,
    seed: int = 0,
    name: str | None = None,
    study_2: bool = False,
    extra_post_trial: tuple[tuple[str, int], ...] = (),
    level_source: dict | None = None,
    first_code: int = 1,
) -> ReportStudy:
    """``study_2``: the Study 2 preset (DPL, SM, NL; distraction levels assigned in balanced blocks).
    ``extra_post_trial``: (instrument, version) answered after each trial as well. ``level_source``: the
    study's drawn level (``db.models.LevelSource`` as a dict). Codes run from ``P<first_code>``."""
    preset = STUDY_2 if study_2 else STUDY_1
    data = preset.model_dump()
    extra = [{"instrument": iid, "version": v, "when": "post_trial"} for iid, v in extra_post_trial]
    post = [u for u in data["instruments"] if u["when"] == "post_trial"]
    end = [u for u in data["instruments"] if u["when"] != "post_trial"]
    definition = type(preset).model_validate(
        {
            **data,
            "name": name or "Report test study",
            "traversals_per_trial": 3,
            "instruments": post + extra + end,
            "level_source": level_source,
        }
    )
    study = create_study(session, definition, actor=ACTOR)
    rng = np.random.default_rng(seed)
    out = ReportStudy(study.id)
    for k in range(first_code, first_code + n_completed):
        code = f"P{k:03d}"
        run_participant(session, study, code, rng)
        out.completed.append(code)
    out.withdrawn = f"P{first_code + n_completed:03d}"
    pid = run_participant(session, study, out.withdrawn, rng, stop_after=1)
    enrolment.withdraw_participant(session, pid, actor=ACTOR, reason="asked to stop")
    out.excluded = f"P{first_code + n_completed + 1:03d}"
    pid = run_participant(session, study, out.excluded, rng)
    enrolment.exclude_participant(session, pid, actor=ACTOR, reason="walked outside the tracked area")
    return out
