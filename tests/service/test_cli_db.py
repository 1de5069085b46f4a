"""``airspring db``: the store's schema from the command line, and ``serve`` refusing a store
it cannot reach."""

from __future__ import annotations

from pathlib import Path

import pytest
import uvicorn

from service.store.database import head_revision
from tests.service.databases import BACKENDS, fresh_database
from tests.service.test_cli import assert_error, run


@pytest.mark.parametrize("backend", BACKENDS)
def test_upgrade_then_current_names_the_revision(backend: str, tmp_path: Path) -> None:
    with fresh_database(backend, tmp_path) as url:
        before = run("db", "current", "--url", url)
        assert before.exit_code == 0 and "revision none (empty)" in before.stdout
        done = run("db", "upgrade", env={"AIRSPRING_DATABASE_URL": url})
        assert done.exit_code == 0, done.stderr
        assert done.stdout.strip().endswith(f"schema at revision {head_revision()}")
        after = run("db", "current", "--url", url)
        assert f"revision {head_revision()}, this version expects {head_revision()}" in after.stdout


def test_a_password_in_the_url_is_not_printed(tmp_path: Path) -> None:
    url = "postgresql+psycopg://user:s3cret@127.0.0.1:1/none"
    result = run("db", "upgrade", "--url", url)
    assert_error(result, 1, "the store did not answer")
    assert "s3cret" not in result.stderr + result.stdout


@pytest.mark.parametrize(
    ("url", "message"), [("mysql://u@h/db", "'mysql' database"), ("sqlite://", "needs a file")]
)
def test_an_unusable_url_is_one_error_line(url: str, message: str) -> None:
    assert_error(run("db", "upgrade", "--url", url), 1, message)


def test_serve_stops_with_one_line_when_the_store_cannot_be_reached(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setattr(uvicorn, "run", lambda app, **kw: pytest.fail("must not start"))
    env = {"AIRSPRING_DATABASE_URL": "postgresql+psycopg://postgres@127.0.0.1:1/none"}
    assert_error(run("serve", env=env), 1, "the store did not answer")
