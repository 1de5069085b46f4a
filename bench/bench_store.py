"""Stored fits: the store's cost per fit, batch throughput, and replicas on one database.

Usage: python bench/bench_store.py [--n 500] [--fits 200] [--part all|store|batch|replicas]
       (make bench runs it with the defaults)

1. ``store``: what the store itself costs one fit, on SQLite (a file on this
   disk) and on this machine's PostgreSQL (127.0.0.1:5432, a database made for
   the run): create the fit, claim it with its measurement (as the service's
   dispatcher claims), finish it, read it back; median and p90 over ``--fits``
   fits [ms]; and apart, one write of a stage of progress.
2. ``batch``: ``--n`` measurements of 200 log-spaced points 0.1-10 Hz (random
   truths of bench_fitting.py's box, 1 % magnitude and 0.5 deg phase noise,
   each as the CSV a rig uploads), fitted with default options (profile
   intervals) three ways: ``fitting.read_measurement`` then ``fitting.identify``
   in a loop in this process; ``POST /v1/batches`` to the service with its
   local pool of 2 workers (SQLite store), from the POST until the last fit is
   done; and the same batch on a Dask ``LocalCluster`` of 2 single-thread
   worker processes (``AIRSPRING_EXECUTOR=dask://``). Fits/s, and the ratio of
   each to the loop (target for the pool: >= 1.6 on 2 cores).
3. ``replicas``: ``airspring serve`` (2 workers each) on one PostgreSQL
   database: ``--fits`` stored fits of one measurement (default options)
   queued to one replica, then to two replicas sharing the machine's cores,
   after 8 fits to each replica have started and warmed its worker processes;
   fits/s from the first POST to the last fit done, the ratio two/one (target:
   within 10 %), and whether any fit was started twice (attempts > 1).
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import tempfile
import time
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import httpx
import numpy as np
from bench_fitting import measure, random_truth  # the truths and noise of the fitting bench
from sqlalchemy import create_engine, select, text
from sqlalchemy.engine import make_url

from fitting import identify, read_measurement
from model import __version__

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
MASS, K = 9600.0, 1.2e6
ADMIN = os.environ.get(
    "AIRSPRING_TEST_POSTGRES", "postgresql+psycopg://postgres@127.0.0.1:5432/test"
)


@contextmanager
def postgres_database() -> Iterator[str]:
    """A new PostgreSQL database for the run, dropped after."""
    admin = create_engine(ADMIN, isolation_level="AUTOCOMMIT")
    name = f"airspring_bench_{uuid.uuid4().hex[:12]}"
    with admin.connect() as c:
        c.execute(text(f'CREATE DATABASE "{name}"'))
    try:
        yield make_url(ADMIN).set(database=name).render_as_string(hide_password=False)
    finally:
        with admin.connect() as c:
            c.execute(text(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)'))
        admin.dispose()


def csv_of(seed: int) -> bytes:
    """One synthetic upload: frequency, magnitude, phase [deg]."""
    m = measure(random_truth(np.random.default_rng(seed)), True, seed)
    assert m.phase_rad is not None
    columns = zip(m.frequency_hz, m.magnitude, np.degrees(m.phase_rad), strict=True)
    rows = "\n".join(f"{float(f)!r},{float(a)!r},{float(p)!r}" for f, a, p in columns)
    return f"frequency_hz,magnitude,phase_deg\n{rows}\n".encode()


#: The steps of a fit that the store's cost counts, in order.
STEPS = ("create", "claim with its measurement", "finish", "read fit")


def store_costs(url: str, n: int) -> tuple[list[float], list[float], dict[str, list[float]]]:
    """Milliseconds the store takes for each of ``n`` fits as the service runs them
    (create, claim with the measurement, finish, the client's read), for each
    progress write (one a stage, for a fit longer than 0.2 s), and per step of a fit."""
    from service.store import open_store, upgrade
    from service.store.fits import claim_fits, create_fit, finish_fit, get_fit, set_progress
    from service.store.measurements import add_measurement

    engine = open_store(url)
    upgrade(engine)
    upload = (ROOT / "examples" / "measurement.csv").read_bytes()
    kept, _ = add_measurement(engine, "bench", content=upload, media_type="text/csv",
                              filename="m.csv", reading={}, summary={}, labels={})  # fmt: skip
    lifecycle, progress = [], []
    steps: dict[str, list[float]] = {name: [] for name in STEPS}
    for i in range(n):
        marks = [time.perf_counter()]
        row, _ = create_fit(engine, "bench", request={"i": i}, request_sha256=f"{i:064d}",
                            options={}, labels={"specimen": "S"}, measurement_id=kept["id"],
                            version=__version__, max_queued=10**6)  # fmt: skip
        marks.append(time.perf_counter())
        (claimed,) = claim_fits(engine, "w", 1, lease_s=60, with_measurements=True)
        assert claimed["measurement"]["content"] == upload
        marks.append(time.perf_counter())
        finish_fit(engine, claimed["id"], "w", result={"ok": True}, elapsed_s=0.07)
        marks.append(time.perf_counter())
        get_fit(engine, "bench", row["id"])
        marks.append(time.perf_counter())
        lifecycle.append((marks[-1] - marks[0]) * 1e3)
        for name, start, end in zip(STEPS, marks, marks[1:], strict=False):
            steps[name].append((end - start) * 1e3)
    for i in range(n):
        create_fit(engine, "bench", request={"p": i}, request_sha256=f"p{i:063d}", options={},
                   labels={}, measurement_id=None, version=__version__)  # fmt: skip
        (claimed,) = claim_fits(engine, "w", 1, lease_s=60)
        t = time.perf_counter()
        set_progress(engine, claimed["id"], "w", {"stage": "intervals", "starts_done": 384})
        progress.append((time.perf_counter() - t) * 1e3)
    engine.dispose()
    return lifecycle, progress, steps


def loop_rate(uploads: list[bytes]) -> float:
    """Fits/s of read_measurement + identify in a loop, in this process."""
    identify(read_measurement(uploads[0]), mass=MASS, stiffness=K)  # the kernels loaded
    t = time.perf_counter()
    for content in uploads:
        identify(read_measurement(content), mass=MASS, stiffness=K)
    return len(uploads) / (time.perf_counter() - t)


def batch_rate(uploads: list[bytes], **settings: Any) -> tuple[float, dict[str, int]]:
    """Fits/s of one POST /v1/batches of the uploads until its last fit is done."""
    from fastapi.testclient import TestClient

    from service.app import create_app
    from service.config import Settings

    folder = tempfile.mkdtemp(prefix="airspring-bench-")
    config = Settings(workers=2, max_queued_fits=8, max_queued_per_key=10**6,
                      database_url=f"sqlite:///{folder}/store.db", **settings)  # fmt: skip
    with TestClient(create_app(config)) as client:
        warm = [("file", ("warm.csv", uploads[0] + b"\n", "text/csv"))]
        form = {"mass": str(MASS), "stiffness": str(K)}
        _wait(client, client.post("/v1/batches", files=warm, data=form).json()["location"])
        files = [("file", (f"m{i}.csv", c, "text/csv")) for i, c in enumerate(uploads)]
        t = time.perf_counter()
        location = client.post("/v1/batches", files=files, data=form).json()["location"]
        batch = _wait(client, location)
        elapsed = time.perf_counter() - t
    return len(uploads) / elapsed, batch["counts"]


#: How often the batch is polled [s]: as ``airspring batch --url`` polls. Every 50 ms (as
#: before run 6) the polls took a tenth of a core from the workers in this process (each
#: GET some 6 ms); at 0.5 s the end is seen up to 0.5 s late (1 % of a 500-fit batch).
_POLL_S = 0.5


def _wait(client: Any, location: str) -> dict[str, Any]:
    while (batch := client.get(location).json())["done"] < batch["total"]:
        time.sleep(_POLL_S)
    return dict(batch)


def replica_rate(url: str, replicas: int, n: int, log_dir: Path) -> tuple[float, int]:
    """Fits/s of ``n`` stored fits on ``replicas`` servers of one database, and how many
    fits were started more than once."""
    from contextlib import ExitStack

    from tests.service.server import SERVER_KEY, running_server

    headers = {"Authorization": f"Bearer {SERVER_KEY}"}
    settings = {"AIRSPRING_DATABASE_URL": url, "AIRSPRING_WORKERS": "2",
                "AIRSPRING_MAX_UPLOAD_BYTES": str(1 << 20)}  # fmt: skip
    with ExitStack() as stack:
        servers = [stack.enter_context(running_server(log_dir / f"r{replicas}-{i}.log", settings))
                   for i in range(replicas)]  # fmt: skip
        files = {"file": ("m.csv", (ROOT / "examples" / "measurement.csv").read_bytes())}
        measurement = httpx.post(f"{servers[0].url}/v1/measurements", files=files,
                                 headers=headers, timeout=60).json()["id"]  # fmt: skip
        body = {"measurement_id": measurement, "mass": MASS, "stiffness": K}
        tag = uuid.uuid4().hex[:8]
        with httpx.Client(headers=headers, timeout=60) as c:
            for server in servers:  # every worker process started and warm before the clock
                warm = [c.post(f"{server.url}/v1/fits", json=body) for _ in range(8)]
                for answer in warm:
                    where = f"{server.url}{answer.headers['location']}"
                    while c.get(where).json()["status"] in ("queued", "running"):
                        time.sleep(0.05)
            t = time.perf_counter()
            for i in range(n):
                c.post(f"{servers[i % replicas].url}/v1/fits", json=body | {"labels": {"run": tag}})
            while True:
                page = c.get(f"{servers[0].url}/v1/fits", params={"label.run": tag, "status": [
                    "queued", "running"], "limit": 1}).json()  # fmt: skip
                if not page["items"]:
                    break
                time.sleep(0.05)
            elapsed = time.perf_counter() - t
    from service.store.tables import fits

    engine = create_engine(url)
    with engine.connect() as connection:
        twice = sum(1 for (a,) in connection.execute(select(fits.c.attempts)) if a > 1)
    engine.dispose()
    return n / elapsed, twice


def _ms(times: list[float]) -> str:
    p90 = float(np.percentile(times, 90))
    return f"median {statistics.median(times):.2f} ms, p90 {p90:.2f} ms"


def _steps(steps: dict[str, list[float]]) -> str:
    return ", ".join(f"{name} {statistics.median(t):.2f}" for name, t in steps.items()) + " ms"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=500, help="measurements in the batch")
    parser.add_argument("--fits", type=int, default=200, help="fits of the store and replicas")
    parser.add_argument("--part", choices=["all", "store", "batch", "replicas"], default="all")
    a = parser.parse_args()
    command = f"python bench/bench_store.py --n {a.n} --fits {a.fits} --part {a.part}"
    print(f"# {command}\nmachine: {platform.machine()}, {os.cpu_count()} cores, "
          f"python {platform.python_version()}")  # fmt: skip
    if a.part in ("all", "store"):
        print("\n## the store's cost per fit (create, claim with its measurement, finish, "
              "read it)\n   and per progress write")  # fmt: skip
        with tempfile.TemporaryDirectory() as folder:
            fit, stage, steps = store_costs(f"sqlite:///{folder}/s.db", a.fits)
            print(f"  SQLite:     a fit {_ms(fit)}; a progress write {_ms(stage)}")
            print(f"              steps, median: {_steps(steps)}")
        with postgres_database() as url:
            fit, stage, steps = store_costs(url, a.fits)
            print(f"  PostgreSQL: a fit {_ms(fit)}; a progress write {_ms(stage)}")
            print(f"              steps, median: {_steps(steps)}")
    if a.part in ("all", "batch"):
        from distributed import LocalCluster

        uploads = [csv_of(seed) for seed in range(a.n)]
        print(f"\n## a batch of {a.n} measurements, default options")
        loop = loop_rate(uploads)
        print(f"  identify in a loop, one process:  {loop:.2f} fits/s")
        pool, counts = batch_rate(uploads)
        print(f"  POST /v1/batches, local pool (2): {pool:.2f} fits/s  ratio {pool / loop:.2f}"
              f"  {counts}")  # fmt: skip
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                          dashboard_address=None) as cluster:  # fmt: skip
            address = cluster.scheduler_address.removeprefix("tcp://")
            dask, counts = batch_rate(uploads, executor=f"dask://{address}")
        print(f"  POST /v1/batches, Dask (2 procs): {dask:.2f} fits/s  ratio {dask / loop:.2f}"
              f"  {counts}")  # fmt: skip
    if a.part in ("all", "replicas"):
        print(f"\n## {a.fits} stored fits on replicas of one PostgreSQL database")
        with postgres_database() as url, tempfile.TemporaryDirectory() as logs:
            one, twice_one = replica_rate(url, 1, a.fits, Path(logs))
            two, twice_two = replica_rate(url, 2, a.fits, Path(logs))
        print(f"  one replica:  {one:.2f} fits/s\n  two replicas: {two:.2f} fits/s  "
              f"ratio {two / one:.2f}\n  fits started twice: {twice_one + twice_two}")  # fmt: skip


if __name__ == "__main__":
    main()
