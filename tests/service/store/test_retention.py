"""``AIRSPRING_RETENTION_DAYS``: old finished rows go, what a queued fit needs stays."""

from __future__ import annotations

from datetime import UTC, datetime, timedelta

import pytest
from sqlalchemy import Engine, update
from sqlalchemy.event import listen

from service.store import retention
from service.store.batches import create_batch, get_batch
from service.store.fits import fit_row, get_fit, list_fits
from service.store.measurements import add_measurement, list_measurements
from service.store.retention import purge
from service.store.tables import batches, fits, measurements

LONG_AGO = datetime(2020, 1, 1, tzinfo=UTC)


def _measurement(engine: Engine, content: bytes) -> str:
    row, _ = add_measurement(engine, "k", content=content, media_type="text/csv", filename=None,
                             reading={}, summary={}, labels={"specimen": "S"})  # fmt: skip
    measurement_id: str = row["id"]
    return measurement_id


def _row(measurement_id: str, **more: object) -> dict[str, object]:
    return fit_row("k", request={}, request_sha256="r", options={}, labels={"a": "b"},
                   measurement_id=measurement_id, version="0", **more)  # fmt: skip


def test_old_finished_rows_are_purged_and_a_queued_fit_keeps_its_measurement(
    engine: Engine,
) -> None:
    old, waiting, recent = (_measurement(engine, c) for c in (b"old", b"waiting", b"new"))
    done = _row(old, status="succeeded", finished_at=LONG_AGO)
    queued = _row(waiting)
    batch, _ = create_batch(engine, "k", labels={}, request={}, fit_rows=[done, queued])
    with engine.begin() as connection:
        for table in (measurements, batches):
            connection.execute(update(table).values(created_at=LONG_AGO))
        connection.execute(update(measurements).where(measurements.c.id == recent)
                           .values(created_at=datetime.now(UTC)))  # fmt: skip
    gone = purge(engine, datetime.now(UTC) - timedelta(days=30))
    assert gone == {"fits": 1, "measurements": 1, "batches": 0}
    assert [r["id"] for r in list_fits(engine, "k").rows] == [queued["id"]]
    kept = {r["id"] for r in list_measurements(engine, "k", labels={}, limit=10).rows}
    assert kept == {waiting, recent}
    assert get_fit(engine, "k", queued["id"])["measurement_id"] == waiting
    assert get_batch(engine, "k", batch["id"])["total"] == 2
    with engine.begin() as connection:
        connection.execute(update(fits).values(status="failed", finished_at=LONG_AGO))
    assert purge(engine, datetime.now(UTC)) == {"fits": 1, "measurements": 2, "batches": 1}


def test_a_long_purge_goes_a_chunk_a_transaction_and_misses_nothing(
    engine: Engine, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(retention, "CHUNK", 2)
    kept = [_measurement(engine, f"m{i}".encode()) for i in range(5)]
    rows = [_row(m, status="succeeded", finished_at=LONG_AGO) for m in kept]
    create_batch(engine, "k", labels={}, request={}, fit_rows=rows)
    with engine.begin() as connection:
        connection.execute(update(measurements).values(created_at=LONG_AGO))
    commits: list[int] = []
    listen(engine, "commit", lambda connection: commits.append(1))
    gone = purge(engine, datetime.now(UTC))
    assert gone == {"fits": 5, "measurements": 5, "batches": 1}
    assert len(commits) >= 6  # 3 chunks of fits, 3 of measurements, then the batches
    assert list_fits(engine, "k").rows == []


def test_a_queued_load_case_fit_keeps_the_measurements_its_cases_name(engine: Engine) -> None:
    named, other = _measurement(engine, b"tare"), _measurement(engine, b"other")
    cases = [{"measurement_id": named, "mass": 6000.0, "gauge_pressure_pa": 2.5e5, "label": ""}]
    request = {"kind": "load_cases", "load_cases": {"cases": cases}}
    queued = fit_row("k", request=request, request_sha256="r", options={}, labels={},
                     measurement_id=None, version="0")  # fmt: skip
    create_batch(engine, "k", labels={}, request={}, fit_rows=[queued])
    with engine.begin() as connection:
        connection.execute(update(measurements).values(created_at=LONG_AGO))
    assert purge(engine, datetime.now(UTC))["measurements"] == 1  # the other one
    kept = [r["id"] for r in list_measurements(engine, "k", labels={}, limit=10).rows]
    assert kept == [named] and other not in kept
    with engine.begin() as connection:
        connection.execute(update(fits).values(status="succeeded", finished_at=LONG_AGO))
    assert purge(engine, datetime.now(UTC))["measurements"] == 1
