"""The console's virtual study end to end: started over HTTP, run in its child process on a real local Ray,
followed to done, its report labelled VIRTUAL, its data only in the virtual database, the real study's
rows and exports untouched."""

from __future__ import annotations

import time

import pytest
from sqlmodel import Session, select

import db
from db.models import Participant, Study, Trial
from server.study.presets import STUDY_1
from server.study.virtual import is_virtual
from server.virtual import store
from tests.server.api.conftest import make_settings, run_lab
from tests.server.db_snapshot import snapshot


@pytest.fixture
def lab(tmp_path, api_template):
    yield from run_lab(make_settings(tmp_path, api_template, virtual_workers=1))


def _follow(console, url: str, timeout: float = 240.0) -> tuple[dict, list[str]]:
    """The job once finished, and the phases seen on the way."""
    phases: list[str] = []
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        job = console.get(url).json()["job"]
        if not phases or phases[-1] != job["phase"]:
            phases.append(job["phase"])
        if not job["running"]:
            return job, phases
        time.sleep(0.25)
    pytest.fail(f"the virtual study did not finish in {timeout} s (phases {phases})")


def test_a_virtual_study_started_from_the_console_runs_on_ray_and_reports_as_virtual(lab):
    console = lab.console()
    body = STUDY_1.model_dump(mode="json") | {"name": "Two strategies", "practice_trial": True}
    body["conditions"] = [c for c in body["conditions"] if c["code"] in ("NL", "GL")]
    body["instruments"] = [{"instrument": "comment", "version": 1, "when": "post_trial"}]
    study = console.post("/api/studies", json=body).json()
    real = lab.enrol(console, study["id"])
    csv_before = console.get(f"/api/studies/{study['id']}/exports/trials.csv").content
    rows_before = snapshot(lab.services.engine)

    url = f"/api/studies/{study['id']}/virtual-study"
    started = console.post(url, json={"participants": 2, "traversals": 1, "seed": 3, "figures": False})
    assert started.status_code == 202, started.text
    job, phases = _follow(console, url)
    assert job["phase"] == "done", job["error"]
    assert job["done"] == job["total"] == 4
    assert {"simulating", "report"} <= set(phases) and phases[-1] == "done", phases

    report = console.get(f"/console/virtual-runs/{job['run']}/report")
    assert report.status_code == 200
    assert "VIRTUAL STUDY: simulated participants, not real data." in report.text
    assert "Analysis report: [virtual] Two strategies (2 simulated, seed 3" in report.text
    assert [run["run"] for run in console.get(url).json()["runs"]] == [job["run"]]

    virtual = db.make_engine(store.database_url(lab.services.settings.data_dir))
    try:
        with Session(virtual) as session:
            (copy,) = session.exec(select(Study)).all()
            assert is_virtual(copy) and [c["code"] for c in copy.conditions] == ["GL", "NL"]
            assert len(session.exec(select(Participant)).all()) == 2
            trials = session.exec(select(Trial).where(Trial.is_practice == False)).all()  # noqa: E712
            assert len(trials) == 4 and {t.status for t in trials} == {"completed"}
    finally:
        virtual.dispose()

    assert snapshot(lab.services.engine) == rows_before, "the real database gained nothing"
    assert console.get(f"/api/studies/{study['id']}/exports/trials.csv").content == csv_before
    people = console.get(f"/api/studies/{study['id']}/participants").json()
    assert [p["code"] for p in people["data"]] == [real["code"]]
