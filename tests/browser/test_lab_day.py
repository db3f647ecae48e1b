"""In Chromium, the rough edges of a first lab day: the e-stop as an incident the experimenter resolves
(resume, or end the trial as interrupted), one gong and one ``go`` event per Go (manual and automatic)
on the console and on the participant's phone, and a practice round that ends by itself."""

from __future__ import annotations

import re

from playwright.sync_api import expect
from sqlmodel import select

from db.models import Event, Participant
from server import access
from server.study import complete_step, finish_trial, participants, prepare_trial, session_state, skip_step, start_trial
from tests.browser.pages import (
    PHONE,
    console_page,
    participant_at,
    shown_pairing_code,
    start_and_go,
    tablet_page,
    watched,
)
from tests.server.api.conftest import wait_for


def _console(chromium, base, app, participant_id: int, errors: list[str]):
    return console_page(chromium, base, app, f"/console/participants/{participant_id}", errors)


def _console_at_trial_1(chromium, base, app, errors: list[str]):
    """The console's page of a new participant at ``trial:1``, once it shows that step."""
    page = _console(chromium, base, app, participant_at(app, "trial:1"), errors)
    page.locator("#current-step").filter(has_text="trial:1").wait_for()
    return page


def _phone(chromium, base, console, errors: list[str]):
    """The participant's phone paired with the code the console shows."""
    phone = tablet_page(chromium, base, shown_pairing_code(console), errors)
    phone.get_by_role("heading", name="Please wait for the experimenter").wait_for()
    return phone


def _speed(page) -> float:
    return float(page.locator('#live-status [data-field="speed"]').inner_text().split()[1])


def _go_events(app, trial_id: int) -> int:
    with app.state.services.session() as session:
        return len(session.exec(select(Event).where(Event.trial_id == trial_id, Event.kind == "go")).all())


def _trial_id(page) -> int:
    return int(
        page.evaluate("fetch(location.pathname.replace('/console', '/api')).then(r => r.json()).then(t => t.trial.id)")
    )


def test_estop_mid_trial_is_an_incident_resumed_then_ended_as_interrupted(chromium, server):
    app, base = server
    errors: list[str] = []
    page = _console_at_trial_1(chromium, base, app, errors)
    start_and_go(page)
    page.wait_for_function(
        "() => parseFloat(document.querySelector('#live-status [data-field=speed]').textContent.slice(3)) > 0.1"
    )
    page.get_by_role("button", name="STOP").click()
    incident = page.locator("#estop-incident")
    incident.wait_for()
    line = page.locator("#incident-line").inner_text()
    assert re.fullmatch(r"by the start-up link \(no account\) at .+, trial time \d+\.\d s", line), line
    assert page.locator("#go").is_disabled()
    assert "E-STOPPED" in page.locator("#trial-line").inner_text()
    page.locator("#robot-phase").filter(has_text="stopped by the emergency stop").wait_for()
    page.wait_for_function(
        "() => document.querySelector('#live-status [data-field=speed]').textContent.trim() === 'v: 0.00 m/s'"
    )

    page.get_by_role("button", name="Resume this trial").click()  # the same trial carries on
    incident.wait_for(state="hidden")
    page.locator('#live-status [data-field="estop"]').filter(has_text="off").wait_for()
    page.wait_for_function(
        "() => parseFloat(document.querySelector('#live-status [data-field=speed]').textContent.slice(3)) > 0.05"
    )
    assert "running" in page.locator("#trial-line").inner_text()

    page.get_by_role("button", name="STOP").click()  # second time: resolved from the header's Reset
    page.locator("#reset-estop").click()
    dialog = page.locator("#estop-reset-dialog")
    dialog.get_by_text(re.compile(r"was e-stopped by .+ at trial time \d+\.\d s")).wait_for()
    dialog.get_by_role("button", name="End it as interrupted (e-stop)").click()
    page.locator("#trial-line").filter(has_text="interrupted (e-stop at t = ").wait_for()
    assert page.locator("#repeat-trial").is_visible()
    assert not page.locator("#estop-incident").is_visible()
    row = page.locator("#trials tbody tr").last  # the table follows the trial line on its own refresh
    expect(row).to_have_text(re.compile(r"interrupted\s+e-stop at t = \d+\.\d s"), use_inner_text=True, timeout=20_000)
    assert errors == []


def test_one_gong_and_one_go_event_per_go_manual_and_automatic(chromium, server):
    app, base = server
    errors: list[str] = []
    page = _console_at_trial_1(chromium, base, app, errors)
    phone = _phone(chromium, base, page, errors)
    start_and_go(page)
    page.wait_for_function("() => window.hallwayGongs === 1")
    phone.wait_for_function("() => window.hallwayGongs === 1")
    trial_id = _trial_id(page)
    wait_for(lambda: _go_events(app, trial_id) == 1, 10, "the go event recorded")

    page.get_by_label("automatic go after").check()  # the robot's next "ready" sounds the gong by itself
    page.wait_for_function("() => window.hallwayGongs === 2", timeout=90_000)
    phone.wait_for_function("() => window.hallwayGongs === 2")
    wait_for(lambda: _go_events(app, trial_id) == 2, 10, "the automatic go recorded")
    page.wait_for_timeout(1000)  # nothing more arrives for the same go
    assert page.evaluate("window.hallwayGongs") == 2 and phone.evaluate("window.hallwayGongs") == 2
    assert _go_events(app, trial_id) == 2
    page.get_by_label("automatic go after").uncheck()
    page.get_by_role("button", name="End trial: completed").click()
    page.locator("#current-step").filter(has_text="questionnaire:1").wait_for()
    assert errors == []


def test_a_practice_round_ends_by_itself_and_the_console_says_how(chromium, server):
    app, base = server
    errors: list[str] = []
    participant_id = participant_at(app, "practice")
    with app.state.services.session() as session:  # a short round: one walk of 5 s
        prepare_trial(
            session, participant_id, actor="test", controller_config={"practice_walks": 1, "practice_walk_s": 5}
        )
    page = _console(chromium, base, app, participant_id, errors)
    page.locator("#current-step").filter(has_text="practice").wait_for()
    assert page.locator("#practice-end").inner_text() == (
        "The practice round ends by itself after 1 walk: each Go starts one, and the round ends 5 s after the "
        "last one's Go."
    )
    start_and_go(page)
    page.locator("#robot-phase").filter(has_text="Practice walk 1 under way").wait_for()
    page.locator("#current-step").filter(has_text="trial:1").wait_for(timeout=30_000)  # nobody pressed End
    row = page.locator("#trials tbody tr").first
    assert row.locator("td").nth(0).inner_text() == "practice" and row.locator("td").nth(3).inner_text() == "completed"
    assert errors == []


def test_declining_consent_asks_first_then_the_console_shows_declined(chromium, server):
    app, base = server
    errors: list[str] = []
    with app.state.services.session() as session:
        participant_id = participants.enrol_participant(session, 1, actor="test").id
    console = _console(chromium, base, app, participant_id, errors)
    console.locator("#current-step").filter(has_text="consent").wait_for()
    assert console.locator("#p-consent").inner_text() == "consent: not yet given"
    phone = tablet_page(chromium, base, shown_pairing_code(console), errors)
    phone.get_by_role("heading", name="Consent").wait_for()
    console.locator("#pairing-code").wait_for(state="hidden")  # a used code is no longer shown

    phone.get_by_role("button", name="I do not agree").tap()  # one tap asks, it does not decide
    confirm = phone.get_by_role("alertdialog")
    confirm.get_by_text("Do you really not want to take part?").wait_for()
    confirm.get_by_role("button", name="Back to the form").tap()
    assert confirm.is_hidden() and phone.get_by_role("button", name="I do not agree").is_visible()
    assert console.locator("#p-status").inner_text() == "enrolled"
    phone.get_by_role("button", name="I do not agree").tap()
    box = confirm.get_by_role("button", name="Yes, I do not agree").bounding_box()
    assert box["height"] >= 44 and box["x"] >= 0 and box["x"] + box["width"] <= PHONE["width"]
    confirm.get_by_role("button", name="Yes, I do not agree").tap()
    phone.get_by_text("You chose not to take part.").wait_for()

    console.locator("#p-status").filter(has_text="declined").wait_for()
    assert console.locator("#current-step").inner_text() == "declined (no trial can start)"
    assert console.locator("#p-declined").is_visible()
    assert console.locator("#p-consent").inner_text() == "consent form v1: DECLINED"
    assert console.locator("#trial-controls").is_hidden()
    phone.get_by_label("Pairing code").wait_for(timeout=15_000)  # back to pairing for the next participant
    assert errors == []


def test_consent_with_its_opt_ins_on_the_header_and_the_tablet_back_to_pairing_after_debrief(chromium, server):
    app, base = server
    errors: list[str] = []
    with app.state.services.session() as session:
        participant = participants.enrol_participant(session, 1, actor="test")
        participant_id = participant.id
    console = _console(chromium, base, app, participant_id, errors)
    phone = tablet_page(chromium, base, shown_pairing_code(console), errors)
    phone.get_by_label("I agree that my anonymised data may be published in a public data set.").check()
    phone.get_by_role("button", name="I agree to take part").tap()
    phone.get_by_role("heading", name="What you will do").wait_for()
    console.locator(".consent-badge.video").filter(has_text="VIDEO: do NOT record").wait_for()
    assert console.locator("#p-consent").inner_text().split("\n") == [
        "VIDEO: do NOT record",
        "consent form v1",
        "publishing: yes",
    ]
    video = console.locator(".consent-badge.video").bounding_box()
    other = console.locator(".consent-badge").nth(1).bounding_box()
    assert video["height"] > other["height"]  # video recording is the prominent one

    with app.state.services.session() as session:  # the rest of the session, up to the debrief
        complete_step(session, participant_id, "instructions", actor="test")
        while session_state(session, participant_id).step != "debrief":
            skip_step(session, participant_id, actor="test", reason="not part of this test")
    phone.reload()
    phone.get_by_role("heading", name="About this study").wait_for()
    phone.get_by_role("button", name="Continue").tap()
    phone.get_by_role("heading", name="Thank you").wait_for()
    console.locator("#p-status").filter(has_text="completed").wait_for()
    phone.get_by_label("Pairing code").wait_for(timeout=15_000)  # the kiosk tablet is ready for the next one
    assert phone.get_by_role("heading", name="Welcome").is_visible()
    assert errors == []


def test_the_study_dashboard_follows_a_tablet_answering_live(chromium, server):
    app, base = server
    errors: list[str] = []
    participant_id = participant_at(app, "trial:1")
    with app.state.services.session() as session:  # trial 1 recorded as run: its questionnaire is next
        trial = prepare_trial(session, participant_id, actor="test")
        start_trial(session, trial.id, actor="test")
        finish_trial(session, trial.id, actor="test")
        code = session.get(Participant, participant_id).code
        pairing, _ = access.create_pairing_code(session, participant_id=participant_id, actor="test", minutes=5)
    page = console_page(chromium, base, app, "/console/studies/1", errors)
    row = page.locator(f'#d-participants tr[data-code="{code}"]')
    row.locator(".step").filter(has_text="questionnaire:1").wait_for()
    assert row.locator(".progress").inner_text() == "4 of 15"
    assert row.locator(".questionnaire").inner_text() == "questionnaire:1: instrument 1 of 4 (rosas)"
    assert row.locator("td").nth(6).inner_text() == "none"
    page.locator("#d-filters input[name=code]").fill(code)
    assert page.locator("#d-participants tbody tr").count() == 1

    phone = tablet_page(chromium, base, pairing, errors)
    phone.get_by_text("page 1 of 4").wait_for()
    row.locator("td").nth(6).filter(has_text=re.compile(r"^(tablet|phone) #\d+$")).wait_for()  # paired, live
    items = phone.locator("#page .item")
    for index in range(items.count()):
        items.nth(index).get_by_role("radio", name="4", exact=True).tap()
    phone.get_by_role("button", name="Next").tap()
    phone.get_by_text("page 2 of 4").wait_for()
    row.locator(".questionnaire").filter(has_text="instrument 2 of 4 (nasa_tlx) · saved ").wait_for()
    trials = page.locator(f'#d-trials tr:has(a:text-is("{code}"))')
    assert trials.count() == 1 and "completed" in trials.first.inner_text()
    assert errors == []


def test_phone_layout_tlx_on_one_row_anchors_apart_and_a_calm_retry_when_offline(chromium, server):
    app, base = server
    errors: list[str] = []
    participant_id = participant_at(app, "trial:1")
    with app.state.services.session() as session:
        trial = prepare_trial(session, participant_id, actor="test")
        start_trial(session, trial.id, actor="test")
        finish_trial(session, trial.id, actor="test")
        pairing, _ = access.create_pairing_code(session, participant_id=participant_id, actor="test", minutes=5)
    phone = tablet_page(chromium, base, pairing, errors)
    context = phone.context
    phone.get_by_text("page 1 of 4").wait_for()
    first = phone.locator("#page .item").first
    left, right = (first.locator(".anchors span").nth(i).bounding_box() for i in (0, 1))
    assert left["x"] + left["width"] + 16 <= right["x"]  # the two anchors never run together
    assert first.inner_text().split("\n")[1:] == [
        "1",
        "2",
        "3",
        "4",
        "5",
        "6",
        "7",
        "8",
        "9",
        "Definitely not associated",
        "Definitely associated",
    ]
    items = phone.locator("#page .item")
    for index in range(items.count()):
        items.nth(index).get_by_role("radio", name="4", exact=True).tap()
    for button in first.get_by_role("radio").all():
        box = button.bounding_box()
        assert box["height"] >= 44, box
    context.set_offline(True)  # the connection drops as the participant moves on
    phone.get_by_role("button", name="Next").tap()
    saving = phone.get_by_role("status")
    saving.filter(has_text="Saving…").wait_for()
    assert phone.locator("#step-screen .error").count() == 0  # no raw "Failed to fetch"
    context.set_offline(False)
    phone.get_by_text("page 2 of 4").wait_for(timeout=15_000)  # sent again by itself
    assert phone.get_by_role("status").count() == 0

    tlx = phone.locator("#page .item").first
    ticks = tlx.get_by_role("radio")
    assert ticks.count() == 21
    boxes = [ticks.nth(i).bounding_box() for i in range(21)]
    assert len({round(b["y"]) for b in boxes}) == 1, "all 21 ticks on one row"
    assert boxes[0]["x"] >= 0 and boxes[-1]["x"] + boxes[-1]["width"] <= PHONE["width"]
    assert all(b["height"] >= 44 for b in boxes)
    assert all(boxes[i]["x"] + boxes[i]["width"] <= boxes[i + 1]["x"] + 0.5 for i in range(20))  # no overlap
    anchors = tlx.locator(".anchors span")
    assert anchors.nth(0).bounding_box()["y"] > boxes[0]["y"]  # "Very low"/"Very high" under the row, not wrapped in
    ticks.nth(14).tap()
    assert tlx.locator(".chosen").inner_text() == "Your answer: 15"
    assert errors == []


def test_the_trial_page_follows_the_running_trial_and_shows_its_results_when_it_ends(chromium, server):
    app, base = server
    errors: list[str] = []
    page = _console_at_trial_1(chromium, base, app, errors)
    start_and_go(page)
    trial_id = _trial_id(page)
    view = watched(page.context.new_page(), errors)
    view.goto(f"{base}/console/trials/{trial_id}")
    view.locator("#t-line").filter(has_text=re.compile(r"running · t = \d+\.\d s")).wait_for()
    first = view.locator("#t-line").inner_text()
    view.wait_for_function(f"() => document.querySelector('#t-line').textContent !== {first!r}")  # it moves
    # the summary loads after the record, so the note may arrive after the first frames have
    view.locator("#m-note").filter(has_text="measured once the trial has ended").wait_for(timeout=60_000)
    page.get_by_role("button", name="End trial: completed").click()
    view.locator("#t-status").filter(has_text="completed").wait_for(timeout=60_000)  # the end is recorded first
    assert view.locator("#downloads a").count() == 9  # poses, ticks, internals (CSV, Parquet), MCAP, 2 replays
    assert "trial.mcap" in view.locator("#downloads a").nth(6).get_attribute("href")
    # the measures table, or a note saying why there is none: whichever is shown (the other stays hidden)
    view.locator("#m-note:visible, #m-trial tbody tr:visible").first.wait_for(timeout=60_000)

    # the events list: every recorded event once, runs of one kind folded into a line with their count
    def listed_and_recorded():
        recorded = [e["kind"] for e in view.request.get(f"{base}/api/trials/{trial_id}/events").json()["data"]]
        rows = view.evaluate(
            "() => [...document.querySelectorAll('#events li')].map((n) => [n.innerText, +n.dataset.count])"
        )
        return rows, [kind for kind in recorded if kind != "trial_config"]

    def in_step():
        rows, recorded = listed_and_recorded()
        return sum(n for _, n in rows) == len(recorded)

    # the page reloads its record when the trial ends: the list may trail the database by that reload
    wait_for(in_step, 20.0, "the events list to show every recorded event")
    rows, recorded = listed_and_recorded()
    lines, counts = [line for line, _ in rows], [n for _, n in rows]
    kinds = [re.sub(r" ×\d+$", "", line).split()[-1] for line in lines]
    assert sum(counts) == len(recorded) and len(lines) < len(recorded), (lines, recorded)
    assert kinds[-1] == recorded[-1] and all(a != b for a, b in zip(kinds, kinds[1:], strict=False))
    assert all(line.endswith(f"×{n}") == (n > 1) for line, n in zip(lines, counts, strict=True))
    for shown in (view, page):  # on a phone the trial and the participant page scroll down, never sideways
        shown.set_viewport_size({"width": 390, "height": 844})
        assert shown.evaluate("() => document.documentElement.scrollWidth") <= 390, shown.url
    assert errors == []
