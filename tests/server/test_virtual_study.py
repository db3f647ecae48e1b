"""A 3-participant virtual Study 1 end to end through the protocol on a local Ray, its report, and the
refusal of its data by every real-data export path; the trial pool's stream in the specs' order; a virtual
study that stores each participant before it takes the next one's trials; the power computation on known
data."""

from __future__ import annotations

import json

import numpy as np
import pytest
from sqlmodel import Session, select

import db
from controller import load_population
from db.models import Event, FrameChunk, Participant, SessionStep, Study, Trial
from server.cli import main
from server.errors import ConflictError
from server.exports import (
    export_questionnaires_csv,
    export_report_html,
    export_study_bundle,
    export_trajectory,
    export_trial_mcap,
    export_trial_replay,
    export_trials_csv,
)
from server.robot.recorder import BEHIND_EVENT, CAUGHT_UP_EVENT
from server.study.virtual import is_virtual
from server.virtual.evaluate import TrialSpec, run_trial
from server.virtual.pool import TrialPool
from server.virtual.power import power


@pytest.fixture(scope="module")
def pool():
    """One local Ray for the module: the command below joins it instead of starting its own."""
    with TrialPool(workers=2) as trials:
        yield trials


@pytest.fixture(scope="module")
def virtual_run(tmp_path_factory, pool):
    folder = tmp_path_factory.mktemp("virtual")
    url = f"sqlite:///{folder / 'virtual.sqlite3'}"
    out = folder / "report"
    import contextlib
    import io

    buffer = io.StringIO()
    with contextlib.redirect_stdout(buffer):
        code = main(
            [
                "virtual-study",
                "study1",
                "--participants",
                "3",
                "--traversals",
                "1",
                "--workers",
                "2",
                "--database-url",
                url,
                "--out",
                str(out),
                "--no-figures",
            ]
        )
    assert code == 0
    summary = json.loads(buffer.getvalue().strip().splitlines()[-1])
    engine = db.make_engine(url)
    yield summary, engine, out
    engine.dispose()


def test_three_simulated_participants_walk_the_whole_protocol_and_get_a_report(virtual_run):
    summary, engine, out = virtual_run
    assert summary["virtual"] is True and summary["participants"] == 3 and summary["trials"] == 15
    with Session(engine) as session:
        study = session.exec(select(Study)).one()
        assert is_virtual(study) and study.name.startswith("[virtual] ")
        people = session.exec(select(Participant)).all()
        orders = [tuple(p.condition_order) for p in people]
        assert len(set(orders)) == 3, "counterbalanced: three different Latin-square rows"
        trials = session.exec(select(Trial).where(Trial.is_practice == False)).all()  # noqa: E712
        assert len(trials) == 15 and all(t.status == "completed" for t in trials)
        for t in trials:
            assert session.exec(select(FrameChunk).where(FrameChunk.trial_id == t.id)).first() is not None
        steps = session.exec(select(SessionStep)).all()
        skipped = [s for s in steps if s.outcome == "skipped"]
        assert any("response model: skip" in (s.reason or "") for s in skipped)
        assert any(s.step == "debrief" and s.outcome != "skipped" for s in steps)
    html = (out / "report.html").read_text() if (out / "report.html").exists() else next(out.glob("*.html")).read_text()
    assert "[virtual]" in html
    assert set(summary["cells"]["conflict_resolution_time_s"]) == {"GL", "PL", "DPL", "SM", "NL"}


def test_virtual_data_are_refused_by_every_real_data_export(virtual_run, tmp_path):
    _, engine, _ = virtual_run
    with Session(engine, expire_on_commit=False) as session:
        study_id = session.exec(select(Study)).one().id
        trial_id = session.exec(select(Trial).where(Trial.is_practice == False)).first().id  # noqa: E712
        attempts = {
            "questionnaires": lambda: export_questionnaires_csv(session, study_id, tmp_path / "q.csv", actor="x"),
            "trials": lambda: export_trials_csv(session, study_id, tmp_path / "t.csv", actor="x"),
            "bundle": lambda: export_study_bundle(session, study_id, tmp_path / "b.zip", actor="x"),
            "report": lambda: export_report_html(session, study_id, "<html></html>", tmp_path / "r.html", actor="x"),
            "trajectory": lambda: export_trajectory(session, trial_id, tmp_path / "p.parquet", actor="x"),
            "mcap": lambda: export_trial_mcap(session, trial_id, tmp_path / "m.mcap", actor="x"),
            "replay": lambda: export_trial_replay(session, trial_id, tmp_path / "r.viser", actor="x"),
        }
        for name, attempt in attempts.items():
            with pytest.raises(ConflictError, match="virtual study"):
                attempt()
            assert not any(tmp_path.iterdir()), f"{name} wrote a file"


def _rows(shift: float, participants: int, seed: int):
    rng = np.random.default_rng(seed)
    rows = []
    for p in range(participants):
        base = rng.normal(1.0, 0.3)
        for condition, effect in (("SM", shift), ("NL", 0.0)):
            value = base + effect + rng.normal(0.0, 0.1)
            rows.append(
                {
                    "participant": f"P{p:03d}",
                    "condition": condition,
                    "level": None,
                    "conflict_resolution_time_s": value,
                    "robot_responsibility": 0.2,
                }
            )
    return rows


def test_power_is_high_for_a_large_effect_and_low_without_one():
    big = power([_rows(1.0, 8, seed) for seed in range(5)], sweep=(3, 12))
    none = power([_rows(0.0, 8, seed) for seed in range(5)], sweep=(3, 12))
    assert big["measures"]["conflict_resolution_time_s"]["power"]["NL-SM"] == 1.0
    assert none["measures"]["conflict_resolution_time_s"]["power"]["NL-SM"] <= 0.4
    assert none["measures"]["robot_responsibility"]["power"]["NL-SM"] == 0.0, "a constant never differs"
    assert big["measures"]["conflict_resolution_time_s"]["n_for_80"]["NL-SM"] in (3, 12)


def test_the_stream_hands_results_over_in_spec_order_while_later_trials_still_run(pool):
    person = load_population(None).sample(np.random.default_rng(0)).to_dict()
    # two workers: the short first trial ends first; the third, short, starts then and ends before the long second
    specs = [TrialSpec("SM", person, seed=seed, traversals=n) for seed, n in ((1, 1), (2, 8), (3, 1))]
    events: list[tuple[str, int]] = []
    for result in pool.stream(specs, lambda done, total: events.append(("done", done))):
        events.append(("result", result["seed"]))
    assert [e for e in events if e[0] == "result"] == [("result", 1), ("result", 2), ("result", 3)]
    assert [e for e in events if e[0] == "done"] == [("done", 1), ("done", 2), ("done", 3)]
    assert events.index(("result", 1)) < events.index(("done", 2)), "the first result waits for no later trial"
    assert events.index(("done", 3)) < events.index(("result", 2)), "the third trial ended before the second"
    assert events.index(("result", 2)) < events.index(("result", 3)), "yet it is handed over after the second"


class WatchedPool:
    """The trials in this process, streamed: before handing over each trial it notes how many trials the
    virtual study has stored by then, and keeps what the study should report of it."""

    def __init__(self, engine) -> None:
        self.engine = engine
        self.stored_at_handover: list[int] = []
        self.expected: list[dict] = []  # each trial's measures with its participant, condition and level
        self.frames = 0

    def _stored(self) -> int:
        with Session(self.engine) as session:
            trials = session.exec(select(Trial).where(Trial.is_practice == False)).all()  # noqa: E712
            return sum(t.status == "completed" for t in trials)

    def stream(self, specs, on_done=None, *, keep_frames=False):
        for spec in specs:
            result = run_trial(spec, keep_frames)
            self.stored_at_handover.append(self._stored())
            measures = {k: v for k, v in result.items() if k not in ("frames", "header")}
            self.expected.append(
                measures | {"participant": spec.participant_code, "condition": spec.condition, "level": spec.level}
            )
            self.frames += len(result["frames"])
            yield result

    def map(self, specs, on_done=None, *, keep_frames=False):
        return list(self.stream(specs, on_done, keep_frames=keep_frames))


def test_a_virtual_study_stores_each_participant_before_it_takes_the_next_ones_trials(tmp_path):
    from server.study import presets
    from server.virtual.study import run_virtual_study

    engine = db.open_database(f"sqlite:///{tmp_path / 'v.sqlite3'}")
    definition = presets.STUDY_1.model_copy(
        update={"conditions": [c for c in presets.STUDY_1.conditions if c.code in ("SM", "GL")]}
    )
    pool = WatchedPool(engine)
    study = run_virtual_study(engine, definition, participants=3, pool=pool, seed=5, traversals=1)
    # a participant's first trial is taken only once every earlier participant's trials are stored, so the
    # study holds at most one participant's unrecorded trials (gathering every trial first stores none)
    assert pool.stored_at_handover == [0, 0, 2, 2, 4, 4]
    assert study.results == pool.expected, "every trial's measures, in the specs' order"
    with Session(engine) as session:
        orders = {p.code: p.condition_order for p in session.exec(select(Participant)).all()}
        stored = sum(chunk.n_frames for chunk in session.exec(select(FrameChunk)).all())
        kinds = {event.kind for event in session.exec(select(Event)).all()}
    engine.dispose()
    # each trial arrives whole: the recorder holds it by design and writes no "behind" notes into the record
    assert "traversal_start" in kinds and not kinds & {BEHIND_EVENT, CAUGHT_UP_EVENT}
    assert [(r["participant"], r["condition"]) for r in study.results] == [
        (code, condition) for code in study.participants for condition in orders[code]
    ]
    assert study.frames_recorded == pool.frames == stored > 0


def test_the_console_job_shows_recording_once_the_last_trial_is_simulated():
    from server.virtual.jobs import _TrackedPool

    class Pool:
        def stream(self, specs, on_done, **options):
            for i, spec in enumerate(specs):
                on_done(i + 1, len(specs))
                yield spec

    sent: list[tuple] = []
    tracked = _TrackedPool(Pool(), lambda *message: sent.append(message), lambda total: sent.append(("all", total)))
    trials = tracked.stream(["a", "b"], lambda done, total: sent.append(("progress", done, total)))
    assert sent == [("phase", "simulating"), ("progress", 0, 2)], "simulating from the call"
    assert next(trials) == "a" and sent[-1] == ("progress", 1, 2)
    assert list(trials) == ["b"]
    assert sent[2:] == [("progress", 1, 2), ("progress", 2, 2), ("phase", "recording"), ("all", 2)]
