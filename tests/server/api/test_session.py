"""A whole simulated session through the API: enrol, pair, consent, instructions, practice, five trials
run by the controller process on the sim link with their questionnaires, demographics, debrief."""

from __future__ import annotations

from sqlmodel import func, select

from db.models import Event, FrameChunk, Response, SessionStep, Trial
from tests.server.api.conftest import answers_for, consent_body, wait_for


def _run_to_completion(console, trial_id: int) -> dict:
    return wait_for(
        lambda: (t := console.get(f"/api/trials/{trial_id}").json())["status"] != "running" and t,
        120,
        f"trial {trial_id} to end",
    )


def test_a_full_session_leaves_five_completed_trials_with_frames_events_and_every_answer(robot_lab):
    lab = robot_lab
    console = lab.console()
    participant = lab.enrol(console)
    pid = participant["id"]
    tablet = lab.tablet(console, pid)
    assert tablet.post("/api/tablet/consent", json=consent_body(tablet)).json()["kind"] == "instructions"
    assert tablet.post("/api/tablet/steps/instructions/complete").json()["kind"] == "trial"

    practice = console.post(f"/api/participants/{pid}/trials", json={}).json()
    assert console.post(f"/api/trials/{practice['id']}/start").json()["status"] == "running"
    wait_for(lambda: console.get("/api/robot").json()["last"].get("tick", 0) > 20, 30, "practice frames")
    assert console.post(f"/api/trials/{practice['id']}/stop", json={"outcome": "completed"}).json()["status"] == (
        "completed"
    )
    assert console.put("/api/robot/auto-go", json={"enabled": True, "delay_s": 0.5}).json()["auto_go"]

    submitted = {}
    for number, condition in enumerate(participant["condition_order"], start=1):
        assert tablet.get("/api/tablet/state").json()["position"] == f"Trial {number} of 5"
        trial = console.post(f"/api/participants/{pid}/trials", json={}).json()
        assert trial["condition"] == condition and trial["controller_config"]["strategy"] == condition
        # as the console does: Start is offered once the robot reports ready with no trial on it
        wait_for(lambda: (s := console.get("/api/robot").json())["process"] == "ready" and s["trial_id"] is None,
                 30, "the robot ready for the next trial")
        started = console.post(f"/api/trials/{trial['id']}/start")
        assert started.status_code == 200, started.text
        ended = _run_to_completion(console, trial["id"])
        assert ended["status"] == "completed", ended["status_reason"]
        state = tablet.get("/api/tablet/state").json()
        assert state["step"] == f"questionnaire:{number}"
        pages = answers_for(state)
        for name, answers in pages.items():
            saved = tablet.put(f"/api/tablet/questionnaires/{state['step']}/pages/{name}", json={"answers": answers})
            assert saved.status_code == 200, saved.text
        assert tablet.post(f"/api/tablet/questionnaires/{state['step']}", json={}).status_code == 200
        submitted[state["step"]] = pages

    state = tablet.get("/api/tablet/state").json()
    assert state["step"] == "final_questionnaire"
    submitted["final_questionnaire"] = answers_for(state)
    tablet.post("/api/tablet/questionnaires/final_questionnaire", json={"answers": submitted["final_questionnaire"]})
    assert tablet.post("/api/tablet/steps/debrief/complete").json()["kind"] == "completed"
    timeline = console.get(f"/api/participants/{pid}").json()
    assert timeline["step"] == "completed" and {s["state"] for s in timeline["steps"]} == {"done"}

    with lab.services.session() as session:
        trials = session.exec(select(Trial).where(Trial.participant_id == pid, Trial.is_practice == False)).all()  # noqa: E712
        assert [t.status for t in trials] == ["completed"] * 5
        assert [t.condition for t in sorted(trials, key=lambda t: t.index)] == participant["condition_order"]
        for trial in trials:
            chunks = session.exec(select(func.sum(FrameChunk.n_frames)).where(FrameChunk.trial_id == trial.id)).one()
            assert chunks > 100
            kinds = list(session.exec(select(Event.kind).where(Event.trial_id == trial.id)))
            assert kinds.count("traversal_end") == 6 and kinds.count("go") >= 6 and "trial_config" in kinds
            assert kinds.count("trial_end") == 1
        rows = session.exec(select(Response).where(Response.participant_id == pid)).all()
        stored = {
            (r.step, r.instrument, r.item): r.value_int if r.value_int is not None else r.value_text for r in rows
        }
        expected = {
            (step, name, item): value
            for step, pages in submitted.items()
            for name, items in pages.items()
            for item, value in items.items()
        }
        assert stored == expected
        steps = session.exec(select(func.count()).select_from(SessionStep).where(SessionStep.participant_id == pid))
        assert steps.one() == len(timeline["steps"])
