"""Service benchmark: request rates of the HTTP API and what the fits allow, on loopback.

Usage: python bench/bench_service.py [--duration 10] [--workers 2]
       (make bench runs it with the defaults, after the model and fitting benchmarks)

What it does, printing every number with the command that produced it:

1. The median wall time of one ``fitting.identify`` on ``examples/measurement.csv``
   (200 points, default options), 20 calls in this process, and the fits per
   second that allows on ``--workers`` cores (workers / median): the ceiling of
   the service's fit rate.
2. Starts ``airspring serve --workers N`` on 127.0.0.1 (a free port), then, with
   wrk (``apt-get install -y wrk``; without it, a multi-process Python client of
   the same closed-loop kind, said so in the output):

   * ``GET /healthz`` requests/s: the framework's ceiling on this machine;
   * ``POST /v1/predict`` (200 points) requests/s;
   * ``POST /v1/identify`` (the example's 200 points as arrays, default options)
     fits/s, with 4 connections (inside workers + queue, so none is refused);
   * ``GET /healthz`` latency (p50, p99, max) while the identify load runs,
     probed by one paced client (20 requests/s) so that the probe itself does
     not load the server; target p99 < 50 ms.

Loopback only; every load runs for ``--duration`` seconds and then stops.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import platform
import re
import shutil
import socket
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import httpx
import numpy as np

from fitting import identify, read_measurement

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "measurement.csv"
MASS, STIFFNESS = 9600.0, 1.2e6


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port: int = s.getsockname()[1]
        return port


def processor() -> str:
    """The CPU's model name (from /proc/cpuinfo where there is one)."""
    with contextlib.suppress(OSError):
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    return platform.processor() or "unknown CPU"


def median_fit_time(calls: int = 20) -> float:
    """Median wall time [s] of ``identify`` on the example, default options."""
    m = read_measurement(EXAMPLE)
    identify(m, mass=MASS, stiffness=STIFFNESS)  # warm caches, imports
    times = []
    for _ in range(calls):
        t0 = time.perf_counter()
        identify(m, mass=MASS, stiffness=STIFFNESS)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


@contextmanager
def server(workers: int, log: Path) -> Iterator[str]:
    """``airspring serve`` on a free loopback port; its base URL."""
    port = free_port()
    airspring = shutil.which("airspring", path=str(Path(sys.executable).parent)) or "airspring"
    env = dict(os.environ, AIRSPRING_API_KEYS="", AIRSPRING_LOG_LEVEL="WARNING")
    command = [airspring, "serve", "--host", "127.0.0.1", "--port", str(port)]
    command += ["--workers", str(workers)]
    with log.open("wb") as out:
        proc = subprocess.Popen(command, stdout=out, stderr=subprocess.STDOUT, env=env)
    url = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 60
        while True:
            if proc.poll() is not None:
                raise SystemExit(f"the server exited:\n{log.read_text()}")
            try:
                if httpx.get(f"{url}/healthz", timeout=1).status_code == 200:
                    break
            except httpx.TransportError:
                pass
            if time.monotonic() > deadline:
                raise SystemExit("the server did not start in 60 s")
            time.sleep(0.2)
        print(f"server: {' '.join(command)}  (pid {proc.pid})")
        yield url
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=15)


def identify_body() -> dict[str, Any]:
    m = read_measurement(EXAMPLE)
    assert m.phase_rad is not None
    measurement = {
        "frequency_hz": m.frequency_hz.tolist(),
        "magnitude": m.magnitude.tolist(),
        "phase_rad": m.phase_rad.tolist(),
    }
    return {"measurement": measurement, "mass": MASS, "stiffness": STIFFNESS}


# --- load generators -------------------------------------------------------------------


def _wrk_script(body: dict[str, Any] | None, directory: Path, name: str) -> Path | None:
    if body is None:
        return None
    data = directory / f"{name}.json"
    data.write_text(json.dumps(body))
    script = directory / f"{name}.lua"
    script.write_text(
        'wrk.method = "POST"\n'
        'wrk.headers["Content-Type"] = "application/json"\n'
        f'local f = io.open("{data}", "rb")\n'
        "wrk.body = f:read('*a')\n"
        "f:close()\n"
    )
    return script


def wrk(
    url: str, connections: int, duration: float, script: Path | None
) -> tuple[dict[str, float], str]:
    """Run wrk; requests/s, latency percentiles [ms], errors, and the command line."""
    command = ["wrk", "-t", "1", "-c", str(connections), "-d", f"{duration:g}s", "--latency"]
    if script is not None:
        command += ["-s", str(script)]
    command.append(url)
    out = subprocess.run(
        command, capture_output=True, text=True, timeout=duration + 60, check=True
    ).stdout
    found: dict[str, float] = {"rps": float(re.search(r"Requests/sec:\s+([\d.]+)", out)[1])}  # type: ignore[index]
    for pct in ("50", "99"):
        match = re.search(rf"^\s+{pct}%\s+([\d.]+)(us|ms|s)\s*$", out, flags=re.M)
        if match:
            scale = {"us": 1e-3, "ms": 1.0, "s": 1e3}[match[2]]
            found[f"p{pct}_ms"] = float(match[1]) * scale
    non2xx = re.search(r"Non-2xx or 3xx responses:\s+(\d+)", out)
    found["non_2xx"] = float(non2xx[1]) if non2xx else 0.0
    errors = re.search(r"Socket errors:(.*)", out)
    counts = [] if errors is None else [int(n) for n in re.findall(r"\d+", errors[1])]
    found["socket_errors"] = float(sum(counts))
    return found, " ".join(command)


def _python_worker(args: tuple[str, dict[str, Any] | None, float]) -> tuple[int, int]:
    url, body, duration = args
    done = bad = 0
    end = time.monotonic() + duration
    with httpx.Client(timeout=60) as client:
        while time.monotonic() < end:
            r = client.post(url, json=body) if body is not None else client.get(url)
            done += 1
            bad += r.status_code >= 300
    return done, bad


def python_load(
    url: str, connections: int, duration: float, body: dict[str, Any] | None
) -> tuple[dict[str, float], str]:
    """The fallback without wrk: ``connections`` processes, each one closed-loop client."""
    import multiprocessing as mp

    with mp.get_context("spawn").Pool(connections) as pool:
        t0 = time.perf_counter()
        results = pool.map(_python_worker, [(url, body, duration)] * connections)
        elapsed = time.perf_counter() - t0
    done = sum(r[0] for r in results)
    bad = sum(r[1] for r in results)
    return {"rps": done / elapsed, "non_2xx": float(bad), "socket_errors": 0.0}, (
        f"python bench/bench_service.py (Python client: {connections} processes, {duration:g} s)"
    )


def paced_latency(url: str, duration: float, rate: float = 20.0) -> list[float]:
    """Latencies [ms] of GET requests sent ``rate`` times a second by one client."""
    latencies = []
    period = 1.0 / rate
    with httpx.Client(timeout=10) as client:
        client.get(url)
        end = time.monotonic() + duration
        next_at = time.monotonic()
        while time.monotonic() < end:
            t0 = time.perf_counter()
            client.get(url).raise_for_status()
            latencies.append((time.perf_counter() - t0) * 1e3)
            next_at += period
            time.sleep(max(0.0, next_at - time.monotonic()))
    return latencies


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--duration", type=float, default=10.0, help="seconds per load")
    ap.add_argument("--workers", type=int, default=2, help="fit worker processes")
    args = ap.parse_args()
    duration, workers = args.duration, args.workers

    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, {processor()}")
    print(f"python {platform.python_version()}, numpy {np.__version__}")
    median = median_fit_time()
    print("\n## single fit")
    print(
        f"median fitting.identify, example data (200 points, default options), 20 calls: "
        f"{median * 1e3:.1f} ms -> at most {workers / median:.1f} fits/s on {workers} cores"
    )
    print("   command: python bench/bench_service.py (median_fit_time)")

    have_wrk = shutil.which("wrk") is not None
    if not have_wrk:
        print("\nwrk is not installed (apt-get install -y wrk): using the Python client")
    with tempfile.TemporaryDirectory() as tmp, server(workers, Path(tmp) / "server.log") as url:
        directory = Path(tmp)

        def load(path: str, connections: int, body: dict[str, Any] | None, name: str) -> Any:
            if have_wrk:
                return wrk(url + path, connections, duration, _wrk_script(body, directory, name))
            return python_load(url + path, connections, duration, body)

        predict_body = {"grid": {"points": 200}}
        fit_body = identify_body()
        check = httpx.post(url + "/v1/identify", json=fit_body, timeout=60)
        check.raise_for_status()
        print(f"\none fit over HTTP: {check.json()['message']}")

        print("\n## requests/s")
        for label, path, conns, body, name in (
            ("GET /healthz (framework ceiling)", "/healthz", 16, None, "healthz"),
            ("POST /v1/predict, 200 points", "/v1/predict", 16, predict_body, "predict"),
        ):
            found, command = load(path, conns, body, name)
            p99 = found.get("p99_ms", float("nan"))
            print(
                f"{label}: {found['rps']:.0f} requests/s, p99 {p99:.1f} ms, "
                f"non-2xx {found['non_2xx']:.0f}, socket errors {found['socket_errors']:.0f}\n"
                f"   command: {command}"
            )

        print("\n## identifications")
        probe: dict[str, list[float]] = {}

        def run_probe() -> None:
            time.sleep(1.0)  # let the fit load reach its steady state
            probe["ms"] = paced_latency(url + "/healthz", duration - 2.0)

        prober = threading.Thread(target=run_probe)
        prober.start()
        found, command = load("/v1/identify", 4, fit_body, "identify")
        prober.join()
        print(
            f"POST /v1/identify, 200 points, default options: {found['rps']:.2f} fits/s "
            f"(single-fit median allows {workers / median:.2f} on {workers} cores: "
            f"{found['rps'] / (workers / median):.0%}), non-2xx {found['non_2xx']:.0f}\n"
            f"   command: {command}"
        )
        ms = np.asarray(probe["ms"])
        p50, p99 = np.percentile(ms, [50, 99])
        verdict = "meets" if p99 < 50 else "misses"
        print(
            f"GET /healthz during the identify load: p50 {p50:.1f} ms, p99 {p99:.1f} ms, "
            f"max {ms.max():.1f} ms over {ms.size} requests ({verdict} the 50 ms target)\n"
            "   command: python bench/bench_service.py (paced_latency: one client, 20 "
            "requests/s, while the identify load above runs)"
        )


if __name__ == "__main__":
    main()
