"""In Chromium: the study page's virtual-study panel names a bad field, shows a running job's phase and
progress and, when it is done, links its VIRTUAL report; the real participants' table stays empty.
The job is scripted (no Ray): the end-to-end run is ``tests/server/api/test_virtual_study_console.py``."""

from __future__ import annotations

import threading

import pytest

from server.app import create_app
from server.routes.virtual_studies import KEY
from server.virtual.jobs import VirtualJobs
from tests.browser.pages import DESKTOP, PHONE, console_page
from tests.server.api.conftest import make_settings
from tests.server.viewer.serving import serving


class SteppedWork:
    """A job that moves on one step each time ``step`` is set."""

    def __init__(self) -> None:
        self.step = threading.Event()

    def _next(self, stopping) -> None:
        while not self.step.wait(0.02):
            if stopping.is_set():
                raise RuntimeError("stopped")
        self.step.clear()

    def __call__(self, payload, report, stopping):
        report("phase", "simulating")
        report("progress", 3, 10)
        self._next(stopping)
        return {"trials": 10, "study": "[virtual] Study 1", "report": "/x/4-virtual-study-1/report.html"}


@pytest.fixture(scope="module")
def served(tmp_path_factory, api_template):
    app = create_app(make_settings(tmp_path_factory.mktemp("virtual-panel"), api_template))
    work = SteppedWork()
    with serving(app) as address:
        app.state.services.extras[KEY] = VirtualJobs(app.state.services.settings.data_dir, work=work)
        yield app, f"http://{address}", work
        work.step.set()


@pytest.mark.parametrize("viewport", [DESKTOP, PHONE], ids=["desktop", "phone"])
def test_the_panel_runs_a_virtual_study_and_links_its_report(chromium, served, viewport):
    app, base, work = served
    errors: list[str] = []
    page = console_page(chromium, base, app, "/console/studies/1", errors, viewport=viewport)
    page.locator("#v-notes li").first.wait_for()
    assert page.locator("[name=traversals]").input_value() == "6", "the study's own traversals"
    page.locator("[name=participants]").fill("201")
    page.get_by_role("button", name="Run virtual study").click()
    page.locator("#v-problem").filter(has_text="participants: Input should be less than or equal to 200").wait_for()
    assert "has-problem" in page.locator("[name=participants]").get_attribute("class")
    page.locator("[name=participants]").fill("2")
    page.get_by_role("button", name="Run virtual study").click()
    page.locator("#v-phase").filter(has_text="VIRTUAL · Simulating trials").wait_for()
    page.locator("#v-count").filter(has_text="3 of 10 trials").wait_for()
    assert page.locator("#v-progress").get_attribute("value") == "3"
    assert page.get_by_role("button", name="Run virtual study").is_disabled(), "one at a time"
    work.step.set()
    link = page.get_by_role("link", name="VIRTUAL report").first
    link.wait_for()
    assert link.get_attribute("href") == "/console/virtual-runs/4-virtual-study-1/report"
    assert page.locator("#v-phase").inner_text() == "VIRTUAL · Done"
    assert page.locator("#d-participants tbody tr").count() == 0, "no simulated person among the participants"
    width = page.evaluate("document.documentElement.scrollWidth")
    assert width <= page.viewport_size["width"], "nothing sticks out of the page"
    assert errors == []
