"""How often the diagnosis of a misfit names the right mistake, and never a wrong one.

Usage: python bench/bench_diagnosis.py [--cases 100] [--clean 500] [--workers 2]
       (make bench runs it with the defaults)

Data: random truths log-uniform in the box of bench_fitting.py, m = 9600 kg,
k = 1.2e6 N/m, 200 log-spaced points 0.1-10 Hz, ln|H| plus a normal deviate of
sd 0.01 and the phase plus one of sd 0.5 deg, no weights given (the noise is
estimated, the default for a CSV without a sigma column). Every measurement is
written as the CSV a user would upload with the mistake in it, and read by
``fitting.read_measurement`` before ``fitting.identify`` (default options):

* ``conjugate_phase``: the phase negated;
* ``phase_degrees_as_radians``: degrees under the header ``phase [rad]``;
* ``phase_radians_as_degrees``: radians under ``phase [deg]``;
* ``frequency_rad_per_s_as_hz``: 2 pi f under ``frequency [Hz]``;
* ``frequency_hz_as_rad_per_s``: f under ``frequency [rad/s]``;
* ``time_delay``: the phase minus 2 pi f tau, tau log-uniform in 5-50 ms;
* ``acceleration_over_displacement``: H times -(2 pi f)^2;
* ``displacement_over_acceleration``: H over -(2 pi f)^2;
* ``magnitude_db_as_linear``: 20 log10 |H| under ``magnitude``, on 0.4 times
  the natural frequency up to the isolation frequency, where the values are
  positive (with a negative one the reader refuses them, saying they look like
  dB: counted as named at reading).

The mistakes that need no phase are tried on magnitude-only data as well
(``<cause> (magnitude)``). Clean: the same measurements without a mistake,
complex and magnitude-only alternately, in three sets (:data:`CLEAN`): as
above, with ``sigma`` and ``sigma_phase`` columns (the noise given), and with
1 deg of phase noise beside 0.3 % of magnitude noise; a diagnosis there is a
false one, and each set's misfit warnings are counted.
Reported per mistake: named right, named wrong, not named, with the binomial
half-width of the rate.
"""

from __future__ import annotations

import argparse
import io
import math
import multiprocessing as mp
import os
import sys
import time
from collections import Counter
from typing import Any

import numpy as np
from bench_fitting import MASS, K, random_truth

from fitting import MeasurementError, identify, read_measurement
from model import SuspensionParameters, derived_figures, transmissibility

F = np.geomspace(0.1, 10.0, 200)
NOISE, PHASE_NOISE_DEG = 0.01, 0.5
PHASE_MISTAKES = ("conjugate_phase", "phase_degrees_as_radians", "phase_radians_as_degrees",
                  "time_delay")  # fmt: skip
OTHER_MISTAKES = ("frequency_rad_per_s_as_hz", "frequency_hz_as_rad_per_s",
                  "acceleration_over_displacement", "displacement_over_acceleration",
                  "magnitude_db_as_linear")  # fmt: skip


MISFIT_STARTS = (
    "the residuals are structured",
    "the phase residuals are structured",
    "reduced chi-square is",
    "the phase residuals (",
    "the phase residuals are ",
)


#: The clean sets: as the mistakes' data; with sigma columns (the noise given); and with a
#: phase noise of 1 deg beside 0.3 % in the magnitude (the phase residuals 6 times ln|H|'s).
CLEAN = ("clean", "clean_weighted", "clean_phase_noisier")


def _truth(rng: np.random.Generator) -> SuspensionParameters:
    return random_truth(rng).with_values(mass=MASS, stiffness=K)


def _csv(mistake: str, seed: int, with_phase: bool) -> str:
    """The CSV text of one measurement with ``mistake`` in it ("clean": none)."""
    rng = np.random.default_rng(seed)
    truth = _truth(rng)
    f = F
    if mistake == "magnitude_db_as_linear":
        figures = derived_figures(truth)  # where |H| > 1: every dB value positive
        f = np.geomspace(0.4 * figures.natural_frequency_hz, figures.isolation_frequency_hz, 200)
    h = transmissibility(truth, f)
    noise, phase_noise = (
        (0.003, 1.0) if mistake == "clean_phase_noisier" else (NOISE, PHASE_NOISE_DEG)
    )
    mag = np.abs(h) * np.exp(rng.normal(0.0, noise, f.size))
    deg = np.degrees(np.unwrap(np.angle(h))) + rng.normal(0.0, phase_noise, f.size)
    f_head, mag_head, ph_head = "frequency [Hz]", "magnitude", "phase [deg]"
    omega2 = (2 * math.pi * f) ** 2
    if mistake == "conjugate_phase":
        deg = -deg
    elif mistake == "phase_degrees_as_radians":
        ph_head = "phase [rad]"
    elif mistake == "phase_radians_as_degrees":
        deg = np.radians(deg)
    elif mistake == "time_delay":
        tau = math.exp(rng.uniform(math.log(0.005), math.log(0.05)))
        deg = deg - 360.0 * f * tau
    elif mistake == "frequency_rad_per_s_as_hz":
        f = 2 * math.pi * f
    elif mistake == "frequency_hz_as_rad_per_s":
        f_head = "frequency [rad/s]"
    elif mistake == "acceleration_over_displacement":
        mag, deg = mag * omega2, deg + 180.0
    elif mistake == "displacement_over_acceleration":
        mag, deg = mag / omega2, deg - 180.0
    elif mistake == "magnitude_db_as_linear":
        mag = 20 * np.log10(mag)
    out = io.StringIO()
    cols = [f, mag, deg] if with_phase else [f, mag]
    heads = [f_head, mag_head, ph_head][: len(cols)]
    if mistake == "clean_weighted":  # the noise given: weights, the chi-square test
        cols.append(np.full(f.size, NOISE))
        heads.append("sigma")
        if with_phase:
            cols.append(np.full(f.size, PHASE_NOISE_DEG))
            heads.append("sigma_phase [deg]")
    out.write(", ".join(heads) + "\n")
    np.savetxt(out, np.column_stack(cols), fmt="%.10g", delimiter=", ")
    return out.getvalue()


def one(task: tuple[str, int, bool]) -> dict[str, Any]:
    mistake, seed, with_phase = task
    text = _csv(mistake, seed, with_phase)
    t0 = time.perf_counter()
    try:
        r = identify(read_measurement(text), mass=MASS, stiffness=K)
    except MeasurementError as exc:
        named = "magnitude_db_as_linear" if "look like dB" in str(exc) else f"refused: {exc}"
        return {"mistake": mistake, "phase": with_phase, "named": named, "reading": True,
                "s": time.perf_counter() - t0}  # fmt: skip
    named = None if r.diagnosis is None else r.diagnosis["cause"]
    misfit = any(w.startswith(MISFIT) for w in r.warnings for MISFIT in MISFIT_STARTS)
    return {"mistake": mistake, "phase": with_phase, "named": named, "reading": False,
            "misfit": misfit, "s": time.perf_counter() - t0}  # fmt: skip


def _report(label: str, rows: list[dict[str, Any]], expected: str | None) -> None:
    n = len(rows)
    right = sum(r["named"] == expected for r in rows) if expected else 0
    wrong = sum(r["named"] is not None and r["named"] != expected for r in rows)
    missed = n - right - wrong
    at_reading = sum(r["reading"] and r["named"] == expected for r in rows)
    times = sorted(r["s"] for r in rows)
    rate = right / n if expected else wrong / n
    half = 1.96 * math.sqrt(max(rate * (1 - rate), 1.0 / n) / n)
    what = "right" if expected else "false"
    print(
        f"{label:44s} n={n:4d} {what} {100 * rate:5.1f} % (±{100 * half:.1f}) "
        f"wrong={wrong:3d} not named={missed:3d} at reading={at_reading:3d} "
        f"median {1000 * times[n // 2]:.0f} ms, max {1000 * times[-1]:.0f} ms"
    )
    for r in rows:
        if r["named"] != expected and r["named"] is not None:
            print(f"    named {r['named']!r}")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cases", type=int, default=100)
    ap.add_argument("--clean", type=int, default=500)
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    args = ap.parse_args()
    tasks = [(m, 1000 * i + k, True) for k, m in enumerate(PHASE_MISTAKES + OTHER_MISTAKES)
             for i in range(args.cases)]  # fmt: skip
    tasks += [(m, 1000 * i + k, False) for k, m in enumerate(OTHER_MISTAKES, 50)
              for i in range(args.cases)]  # fmt: skip
    tasks += [(kind, 7 + 1000 * i, i % 2 == 0) for i in range(args.clean) for kind in CLEAN]
    t0 = time.perf_counter()
    with mp.get_context("fork").Pool(args.workers) as pool:
        rows = pool.map(one, tasks, chunksize=4)
    print(
        f"{len(rows)} identifications in {time.perf_counter() - t0:.0f} s, {args.workers} workers"
    )
    for mistake in PHASE_MISTAKES + OTHER_MISTAKES:
        for with_phase in (True, False):
            chosen = [r for r in rows if r["mistake"] == mistake and r["phase"] == with_phase]
            if chosen:
                _report(mistake + ("" if with_phase else " (magnitude)"), chosen, mistake)
    for kind in CLEAN:
        clean = [r for r in rows if r["mistake"] == kind]
        _report(f"{kind} (no mistake)", clean, None)
        print(f"{kind} with a misfit warning: {sum(r['misfit'] for r in clean)} of {len(clean)}")
        print(Counter(str(r["named"]) for r in clean))
    sys.stdout.flush()


if __name__ == "__main__":
    main()
