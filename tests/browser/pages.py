"""What the browser tests share: Chromium, a study server with its controller process, a logged-in console,
a paired tablet or distraction phone, and a participant set up to the step a test starts from."""

from __future__ import annotations

import os
import re
import shutil
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest

from server import access
from server.app import create_app
from server.routes.deps import CONSOLE_COOKIE
from server.study import participants, skip_step
from tests.server.api.conftest import make_settings, wait_for
from tests.server.factories import through_instructions
from tests.server.viewer.serving import serving

CHROMIUM = "/usr/bin/chromium"
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking"]
TIMEOUT = 20_000
CONSOLE = {"width": 1280, "height": 900}
DESKTOP = {"width": 1440, "height": 900}
TABLET = {"width": 820, "height": 1180}
PHONE = {"width": 390, "height": 844}
PAIRING_CODE = re.compile(r"^\d{6}$")


@contextmanager
def launched_chromium(*extra_args: str) -> Iterator:
    """Debian's Chromium, headless; missing, it skips the tests (and fails them under CI, which installs it)."""
    if shutil.which(CHROMIUM) is None:
        if os.environ.get("CI"):
            pytest.fail(f"{CHROMIUM} is missing under CI; .ci/run installs Debian's chromium")
        pytest.skip(f"{CHROMIUM} is not installed (.ci/run installs it)")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=CHROMIUM, args=[*ARGS, *extra_args])
        yield browser
        browser.close()


@contextmanager
def running_server(folder: Path, template: Path, *, sim_speed: float) -> Iterator[tuple]:
    """``(app, base URL)`` of a served study app whose controller process is ready."""
    app = create_app(make_settings(folder, template, controller_process=True, sim_speed=sim_speed))
    with serving(app) as address:
        services = app.state.services
        wait_for(lambda: services.supervisor.status()["process"] == "ready", 60, "the controller process")
        yield app, f"http://{address}"


def watched(page, errors: list[str], timeout: float = TIMEOUT):
    """``page`` with its script errors collected in ``errors`` and ``timeout`` (ms) as its default."""
    page.on("pageerror", lambda error: errors.append(str(error)))
    page.set_default_timeout(timeout)
    return page


def console_context(browser, base: str, app, viewport: dict = CONSOLE):
    """A console browser context logged in with a fresh session (what the password login would give)."""
    with app.state.services.session() as session:
        raw = access.open_console_session(session, experimenter=None, hours=1, how="browser test")
    context = browser.new_context(viewport=viewport)
    context.add_cookies([{"name": CONSOLE_COOKIE, "value": raw, "url": base}])
    return context


def console_page(
    browser, base: str, app, path: str, errors: list[str], *, viewport: dict = DESKTOP, timeout: float = TIMEOUT
):
    """A logged-in console page opened at ``path``."""
    page = watched(console_context(browser, base, app, viewport).new_page(), errors, timeout)
    page.goto(f"{base}{path}")
    return page


def start_and_go(console) -> None:
    """Starts the participant's current trial from the console and sounds the go once it may."""
    console.get_by_role("button", name="Start trial").click()
    console.locator("#go:not([disabled])").click()


def shown_pairing_code(console) -> str:
    """Asks the participant page for a tablet pairing code and returns it once shown."""
    console.get_by_role("button", name="Show pairing code").click()
    shown = console.locator("#pairing-code").filter(has_text=PAIRING_CODE)
    shown.wait_for()
    return shown.inner_text()


def tablet_page(browser, base: str, code: str, errors: list[str], *, viewport: dict = PHONE, is_mobile: bool = True):
    """The participant's tablet (a phone unless ``viewport`` says otherwise) paired with ``code``."""
    tablet = browser.new_context(viewport=viewport, has_touch=True, is_mobile=is_mobile).new_page()
    watched(tablet, errors)
    tablet.goto(f"{base}/tablet")
    tablet.get_by_label("Pairing code").fill(code)
    tablet.get_by_role("button", name="Start").click()
    return tablet


def phone_page(context, base: str, code: str, errors: list[str], timeout: float = TIMEOUT):
    """The participant's distraction phone in ``context``, paired with ``code`` (its sound check is next)."""
    phone = watched(context.new_page(), errors, timeout)
    phone.goto(f"{base}/phone")
    phone.get_by_label("Phone code").fill(code)
    phone.get_by_role("button", name="Pair this phone").tap()
    return phone


def phone_context(browser):
    """A browser context of a phone's 390x844 touch screen."""
    return browser.new_context(viewport=PHONE, is_mobile=True, has_touch=True)


def participant_at(app, step: str = "trial:1", study_id: int = 1, enrolment: dict | None = None) -> int:
    """A participant who consented and read the instructions; at ``practice``, or at ``trial:1`` with the
    practice skipped."""
    if step not in ("practice", "trial:1"):
        raise ValueError(f"step must be 'practice' or 'trial:1', got {step!r}")
    with app.state.services.session() as session:
        participant = participants.enrol_participant(session, study_id, enrolment, actor="test")
        study = participants.study_of(session, participant)
        through_instructions(session, study, participant.id, publish=False, actor="test")
        if step == "trial:1":
            skip_step(session, participant.id, actor="test", reason="practice done earlier")
        return participant.id
