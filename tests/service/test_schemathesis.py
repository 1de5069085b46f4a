"""Property-based API tests with schemathesis, against the app's own OpenAPI document.

For every operation, schemathesis generates requests from the schema (valid and
invalid ones) and checks each answer: never a server error, and status code,
content type, headers and body as the schema declares them. The app runs in
process (ASGI, its lifespan and worker pool included) with a short fit budget.
"""

from __future__ import annotations

import pytest
import schemathesis
from hypothesis import HealthCheck, settings
from schemathesis.checks import (
    content_type_conformance,
    not_a_server_error,
    response_headers_conformance,
    response_schema_conformance,
    status_code_conformance,
)

from service.app import create_app
from tests.service.conftest import settings_for

CHECKS = [
    not_a_server_error,
    status_code_conformance,
    content_type_conformance,
    response_headers_conformance,
    response_schema_conformance,
]


# Loaded at import (schemathesis.pytest.from_fixture needs a pytest internal that pytest 9
# removed); the lifespan starts with the first request and ends with each test.
schema = schemathesis.openapi.from_asgi(
    "/openapi.json",
    create_app(settings_for(workers=1, max_queued_fits=4, fit_time_budget_s=0.1, max_points=5000)),
)


@schema.parametrize()
# The app runs in this process, under pytest's warnings-as-errors; in a server numpy's
# overflow warnings for extreme inputs (a 1e300 Hz frequency) are only warnings, and the
# answer is what the checks judge.
@pytest.mark.filterwarnings("ignore::RuntimeWarning")
@settings(
    max_examples=25,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
    database=None,
)
def test_every_answer_follows_the_schema(case: schemathesis.Case) -> None:
    case.call_and_validate(checks=CHECKS)
