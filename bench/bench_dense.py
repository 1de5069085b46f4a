"""Dense measurements: bins and polished ends against profiling every point.

Usage: python bench/bench_dense.py [--points 10000] [--truths 6]

For the nominal truth and random truths (the box of ``bench_fitting.py``,
seed 7), 1 % magnitude and 0.5 deg phase noise on log-spaced points
0.1-10 Hz, magnitude-only and complex, each measurement is identified three
ways with default options:

* ``binned``: the default (search and profiles on 400 bins above 2000 points,
  minima converged and ends polished on every point);
* ``traced``: no bins (``fitting.binning.BIN_ABOVE`` off), the profiles traced on
  every point and their ends interpolated within a quarter of the threshold;
* ``exact``: the reference, every point traced and each end polished on every
  point (no bins, ``BIN_ABOVE`` 0 and ``N_BINS`` unbounded).

Printed per measurement: the largest relative difference of any interval end
from the reference (``inf`` where one is open and the other not), the relative
difference of the chi-square, the times, and how often the binned path fell
back to tracing every point. Runs where the time budget ran out (10 s) are
marked: their answers depend on where the budget stopped them.
"""

from __future__ import annotations

import argparse
import math
import time
from typing import Any

import numpy as np
from bench_fitting import MASS, K, random_truth

import fitting.dense_profiles as dense
from fitting import FitResult, Measurement, binning, identify
from model import DIMENSIONLESS_NAMES, SuspensionParameters, transmissibility

PATHS = {"binned": (2000, 400), "traced": (10**12, 400), "exact": (0, 10**12)}


def measurement(truth: SuspensionParameters, n: int, complex_data: bool, seed: int) -> Measurement:
    f = np.geomspace(0.1, 10.0, n)
    rng = np.random.default_rng(seed)
    h = transmissibility(truth, f)
    mag = np.abs(h) * np.exp(rng.normal(0.0, 0.01, n))
    phase = np.angle(h) + rng.normal(0.0, math.radians(0.5), n) if complex_data else None
    return Measurement.from_arrays(f, magnitude=mag, phase_rad=phase)


def ends(r: FitResult) -> list[tuple[Any, Any]]:
    sols = [r.parameters] + [a.parameters for a in r.alternatives]
    return [s[n].ci95 for s in sols for n in DIMENSIONLESS_NAMES]


def worst(a: list[tuple[Any, Any]], b: list[tuple[Any, Any]]) -> float:
    if len(a) != len(b):
        return math.inf
    out = 0.0
    for (l1, h1), (l2, h2) in zip(a, b, strict=True):
        for p, q in ((l1, l2), (h1, h2)):
            if (p is None) != (q is None):
                return math.inf
            if p is not None:
                out = max(out, abs(p / q - 1.0))
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--points", type=int, default=10_000)
    ap.add_argument("--truths", type=int, default=6, help="the nominal truth and N-1 random")
    args = ap.parse_args()
    calls = {"profiles": 0, "fell back": 0}
    current = {"path": ""}
    first = dense._binned_then_polished

    def counted(*a: Any, **k: Any) -> Any:
        out = first(*a, **k)
        if current["path"] == "binned":
            calls["profiles"] += 1
            calls["fell back"] += out is None
        return out

    dense._binned_then_polished = counted  # type: ignore[assignment]
    rng = np.random.default_rng(7)
    truths = [SuspensionParameters()]
    for _ in range(args.truths - 1):
        truths.append(random_truth(rng))
    identify(measurement(truths[0], 300, True, 1), mass=MASS, stiffness=K)  # warm-up
    print(f"dense: {args.points} points, default options; ends against the exact reference")
    for complex_data in (False, True):
        for k, truth in enumerate(truths):
            m = measurement(truth, args.points, complex_data, 100 + k)
            out: dict[str, tuple[FitResult, float]] = {}
            for path, (above, bins) in PATHS.items():
                binning.BIN_ABOVE, binning.N_BINS = above, bins
                current["path"] = path
                before = calls["fell back"]
                t0 = time.perf_counter()
                r = identify(m, mass=MASS, stiffness=K)
                out[path] = (r, time.perf_counter() - t0)
                if path == "binned":
                    fell = calls["fell back"] - before
            current["path"] = ""
            ref = out["exact"][0]
            chi2 = abs(out["binned"][0].statistics["chi2"] / ref.statistics["chi2"] - 1.0)
            spent = " (budget ran out)" if any(not r.converged for r, _ in out.values()) else ""
            print(
                f"  {'complex' if complex_data else 'magnitude-only':14s} truth {k}: "
                f"binned {worst(ends(out['binned'][0]), ends(ref)):.1e}, "
                f"traced {worst(ends(out['traced'][0]), ends(ref)):.1e} from exact; "
                f"chi2 {chi2:.0e}; time binned {out['binned'][1]:.2f} s (fell back {fell}), "
                f"traced {out['traced'][1]:.2f} s, exact {out['exact'][1]:.2f} s{spent}"
            )
    binning.BIN_ABOVE, binning.N_BINS = PATHS["binned"]
    print(
        f"binned path: {calls['profiles']} profiles, "
        f"{calls['fell back']} fell back to tracing every point"
    )


if __name__ == "__main__":
    main()
