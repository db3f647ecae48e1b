"""Schema-driven requests (schemathesis) against a server on loopback, logged out and logged in: no 5xx,
and every status code, content type and body is the one the OpenAPI schema documents."""

from __future__ import annotations

import pytest
import schemathesis

try:
    from builtins import BaseExceptionGroup
except ImportError:  # Python 3.10: Hypothesis raises the backport's groups
    from exceptiongroup import BaseExceptionGroup
from hypothesis import HealthCheck, given, settings
from schemathesis.checks import not_a_server_error
from schemathesis.specs.openapi.checks import (
    content_type_conformance,
    response_schema_conformance,
    status_code_conformance,
)
from sqlmodel import select

from db.models import Experimenter
from server.access import open_console_session
from server.app import create_app
from tests.server.api.conftest import api_template, make_settings  # noqa: F401 (fixture)
from tests.server.viewer.serving import serving

CHECKS = [not_a_server_error, status_code_conformance, content_type_conformance, response_schema_conformance]
BOUNDED = settings(max_examples=5, deadline=None, derandomize=True, suppress_health_check=list(HealthCheck))


@pytest.fixture(scope="module")
def served(tmp_path_factory, api_template):  # noqa: F811
    # No virtual study is started by a fuzzed POST: it would run a whole simulation in the background.
    app = create_app(make_settings(tmp_path_factory.mktemp("fuzz"), api_template, virtual_workers=0))
    with serving(app) as address:
        yield app, f"http://{address}"


@pytest.fixture(scope="module")
def api_schema(served):
    _, base = served
    return schemathesis.openapi.from_url(f"{base}/api/openapi.json")


def _operations(api_schema) -> list:
    operations = [result.ok() for result in api_schema.get_all_operations()]
    assert len(operations) > 40, "the schema lists the API"
    return operations


def _bearer(app) -> dict[str, str]:
    """A fresh console session per case: a fuzzed logout must not log out the cases after it."""
    with app.state.services.session() as session:
        alice = session.exec(select(Experimenter).where(Experimenter.username == "alice")).one()
        raw = open_console_session(session, experimenter=alice, hours=1, how="schema test")
    return {"Authorization": f"Bearer {raw}"}


def _fuzz(operation, headers) -> None:
    @given(case=operation.as_strategy())
    @BOUNDED
    def run(case) -> None:
        case.call_and_validate(headers=headers(), checks=CHECKS)

    run()


@pytest.mark.parametrize("logged_in", [False, True], ids=["logged-out", "logged-in"])
def test_every_operation_answers_as_its_schema_says(served, api_schema, logged_in):
    app, _ = served
    failures = []
    for operation in _operations(api_schema):
        try:
            _fuzz(operation, (lambda: _bearer(app)) if logged_in else dict)
        except (Exception, BaseExceptionGroup) as error:  # noqa: BLE001 - collect every failure, report them all
            failures.append(f"{operation.method.upper()} {operation.path}: {str(error)[:600]}")
    assert failures == [], "\n\n".join(failures)
