"""The virtual-study routes' HTTP layer: validation naming the field and its range, login and forgery
refusals, one job at a time, studies that cannot be simulated, and the report routes. The simulation itself
is replaced by a scripted job (``work``) so these run without Ray; the end-to-end run is in
``test_virtual_study_console.py``."""

from __future__ import annotations

import json
import threading

import pytest

from server.routes.deps import CONSOLE_COOKIE
from server.routes.virtual_studies import KEY
from server.security import CSRF_HEADER
from server.study.presets import STUDY_1 as STUDY_1_DEFINITION
from server.virtual import store
from server.virtual.jobs import JobStoppedError, VirtualJobs
from server.virtual.response_models import RESPONSE_MODELS
from tests.server.api.conftest import STUDY_1, STUDY_2, make_settings, run_lab, wait_for

URL = "/api/studies/{}/virtual-study"


class ScriptedWork:
    """Stands in for the child process: reports progress, then waits to be released or stopped."""

    def __init__(self) -> None:
        self.release = threading.Event()
        self.payloads: list[dict] = []
        self.fail: str | None = None

    def __call__(self, payload, report, stopping):
        self.payloads.append(payload)
        report("phase", "simulating")
        report("progress", 1, 10)
        while not self.release.wait(0.02):
            if stopping.is_set():
                raise JobStoppedError()
        if self.fail:
            raise ValueError(self.fail)
        return {"trials": 10, "study": "[virtual] x", "report": "/nowhere/7-virtual-x/report.html"}


@pytest.fixture
def work(lab):
    scripted = ScriptedWork()
    lab.services.extras[KEY] = VirtualJobs(lab.services.settings.data_dir, work=scripted)
    yield scripted
    scripted.release.set()


def _status(console, study_id=STUDY_1) -> dict:
    response = console.get(URL.format(study_id))
    assert response.status_code == 200, response.text
    return response.json()


@pytest.mark.parametrize(
    ("body", "field", "words"),
    [
        ({"participants": 0}, "participants", "greater than or equal to 1"),
        ({"participants": 201}, "participants", "less than or equal to 200"),
        ({"participants": "many"}, "participants", "integer"),
        ({}, "participants", "required"),
        ({"participants": 2, "traversals": 0}, "traversals", "greater than or equal to 1"),
        ({"participants": 2, "traversals": 101}, "traversals", "less than or equal to 100"),
        ({"participants": 2, "seed": -1}, "seed", "greater than or equal to 0"),
        ({"participants": 2, "response_model": "guess"}, "response_model", f"must be one of {list(RESPONSE_MODELS)}"),
        ({"participants": 2, "workers": 8}, "workers", "Extra inputs"),
    ],
)
def test_bad_input_names_the_field_and_what_is_allowed(lab, console, work, body, field, words):
    response = console.post(URL.format(STUDY_1), json=body)
    assert response.status_code == 422, response.text
    detail = response.json()["detail"]
    assert detail["field"] == field and words in detail["message"], detail
    assert work.payloads == [] and _status(console)["job"] is None


def test_the_panel_reads_the_declared_response_models_and_the_studys_own_definition(console, work):
    panel = _status(console)
    assert panel["supported"] is True and panel["reason"] is None
    assert panel["response_models"] == list(RESPONSE_MODELS)
    assert panel["limits"] == {"participants": [1, 200], "traversals": [1, 100], "seed": [0, 2**31 - 1]}
    assert panel["defaults"]["traversals"] == STUDY_1_DEFINITION.traversals_per_trial
    assert any("no practice round" in note for note in panel["notes"])
    drawn = _status(console, STUDY_2)["notes"]
    assert any("comes from Study 1" in note and "simulates every level" in note for note in drawn), drawn


def test_a_job_runs_in_the_background_and_a_second_one_is_refused(console, work):
    started = console.post(URL.format(STUDY_1), json={"participants": 2, "traversals": 1, "seed": 5})
    assert started.status_code == 202, started.text
    job = started.json()
    assert job["virtual"] is True and job["running"] is True and job["total"] == 10
    payload = work.payloads[0]
    assert [c["code"] for c in payload["definition"]["conditions"]] == ["GL", "PL", "DPL", "SM", "NL"]
    assert payload["traversals"] == 1 and payload["seed"] == 5 and payload["participants"] == 2
    wait_for(lambda: _status(console)["job"]["phase"] == "simulating", 5, "the simulating phase")
    assert _status(console)["job"]["done"] == 1
    for study_id in (STUDY_1, STUDY_2):
        again = console.post(URL.format(study_id), json={"participants": 1})
        assert again.status_code == 409 and "already running" in again.json()["detail"]["message"], again.text
    assert _status(console, STUDY_2)["busy"]["study_id"] == STUDY_1
    work.release.set()
    done = wait_for(lambda: (j := _status(console)["job"])["phase"] == "done" and j, 5, "the job to finish")
    assert done["run"] == "7-virtual-x" and done["done"] == 10 and done["running"] is False
    assert console.post(URL.format(STUDY_2), json={"participants": 1}).status_code == 202, "free again"


def test_a_failed_job_shows_its_error(console, work):
    work.fail = "participants must be an integer in [1, 10000], got 0"
    work.release.set()
    assert console.post(URL.format(STUDY_1), json={"participants": 1}).status_code == 202
    job = wait_for(lambda: (j := _status(console)["job"])["phase"] == "failed" and j, 5, "the failure")
    assert job["error"] == work.fail and job["finished_at"]


def test_shutting_the_server_down_stops_the_job(tmp_path, api_template):
    for lab in run_lab(make_settings(tmp_path, api_template)):
        work = ScriptedWork()
        runner = lab.services.extras[KEY] = VirtualJobs(tmp_path, work=work)
        assert lab.console().post(URL.format(STUDY_1), json={"participants": 1}).status_code == 202
        job = runner.running()
    assert job.phase == "failed" and "server shut down" in job.error
    assert runner.running() is None and not runner._thread.is_alive()


def test_only_a_logged_in_console_with_the_sessions_token_may_start_one(lab, console, work):
    assert lab.anonymous.post(URL.format(STUDY_1), json={"participants": 1}).status_code == 401
    assert lab.anonymous.get(URL.format(STUDY_1)).status_code == 401
    forged = lab.raw_client()
    forged.cookies.set(CONSOLE_COOKIE, console.cookies.get(CONSOLE_COOKIE))
    for headers in ({"origin": "http://127.0.0.1:9999"}, {"origin": "http://testserver"}, {CSRF_HEADER: "0" * 64}):
        refused = forged.post(URL.format(STUDY_1), json={"participants": 1}, headers=headers)
        assert refused.status_code == 403 and refused.json()["detail"]["csrf"] is True, refused.text
    participant = lab.enrol(console)
    tablet = lab.tablet(console, participant["id"])
    assert tablet.post(URL.format(STUDY_1), json={"participants": 1}).status_code == 403
    assert work.payloads == []


def test_a_study_the_simulator_cannot_run_says_why(lab, console, work):
    body = STUDY_1_DEFINITION.model_dump(mode="json") | {"name": "Sampled harder"}
    body["conditions"] = [{"code": "NL", "preset": {"strategy": "NL", "profile": "paper", "samples": 500}}]
    study = console.post("/api/studies", json=body)
    assert study.status_code == 201, study.text
    panel = _status(console, study.json()["id"])
    assert panel["supported"] is False and "condition NL" in panel["reason"] and "samples" in panel["reason"]
    refused = console.post(URL.format(study.json()["id"]), json={"participants": 1})
    assert refused.status_code == 409 and "cannot be simulated" in refused.json()["detail"]["message"]
    assert console.post(URL.format(999_999), json={"participants": 1}).status_code == 404
    assert work.payloads == []


def test_a_preset_without_a_profile_is_simulated_with_the_robots_profile(console, work):
    body = STUDY_1_DEFINITION.model_dump(mode="json") | {"name": "Builder default"}
    body["conditions"] = [{"code": "NL", "preset": {"strategy": "NL"}}, {"code": "SM", "preset": {"strategy": "SM"}}]
    study = console.post("/api/studies", json=body).json()
    work.release.set()
    assert console.post(URL.format(study["id"]), json={"participants": 1}).status_code == 202
    presets = [c["preset"] for c in work.payloads[0]["definition"]["conditions"]]
    assert presets == [{"profile": "tuned", "strategy": "NL"}, {"profile": "tuned", "strategy": "SM"}]


def test_a_server_with_virtual_studies_off_refuses_them(tmp_path, api_template):
    for lab in run_lab(make_settings(tmp_path, api_template, virtual_workers=0)):
        console = lab.console()
        assert "HALLWAY_VIRTUAL_WORKERS=0" in _status(console)["reason"]
        refused = console.post(URL.format(STUDY_1), json={"participants": 1})
        assert refused.status_code == 409 and "turned off" in refused.json()["detail"]["message"]


def test_a_virtual_runs_report_is_served_only_to_the_console(lab, console, tmp_path):
    folder = store.reports_dir(lab.services.settings.data_dir) / "3-virtual-study-1"
    folder.mkdir(parents=True)
    (folder / "report.html").write_text("<html><p>VIRTUAL STUDY: simulated participants</p></html>")
    manifest = {
        "virtual": True,
        "source_study_id": STUDY_1,
        "source_study": "Study 1: intent representation",
        "study": "[virtual] Study 1",
        "participants": 2,
        "finished_at": "2026-01-01T00:00:00+00:00",
    }
    (folder / store.MANIFEST).write_text(json.dumps(manifest))
    page = console.get("/console/virtual-runs/3-virtual-study-1/report")
    assert page.status_code == 200 and "VIRTUAL STUDY" in page.text
    download = console.get("/console/virtual-runs/3-virtual-study-1/report.html")
    assert download.status_code == 200 and "attachment" in download.headers["content-disposition"]
    runs = _status(console)["runs"]
    assert [r["run"] for r in runs] == ["3-virtual-study-1"] and _status(console, STUDY_2)["runs"] == []
    for run in ("..", "3-virtual-study-2", "x/../../etc"):
        assert console.get(f"/console/virtual-runs/{run}/report").status_code == 404
    assert lab.anonymous.get("/console/virtual-runs/3-virtual-study-1/report.html").status_code == 401
    assert (
        lab.anonymous.get("/console/virtual-runs/3-virtual-study-1/report", follow_redirects=False).status_code == 303
    )


def test_a_stored_study_that_no_longer_validates_is_not_simulated(lab, console, work):
    from db.models import Study

    with lab.services.session() as session:
        study = session.get(Study, STUDY_1)
        study.conditions = [study.conditions[0], study.conditions[0]]  # two conditions with one code
        session.add(study)
        session.commit()
    panel = _status(console)
    assert panel["supported"] is False and "no longer validates" in panel["reason"] and "distinct" in panel["reason"]
    assert console.post(URL.format(STUDY_1), json={"participants": 1}).status_code == 409
    assert work.payloads == []
