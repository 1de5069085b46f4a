"""Dense measurements: bins and polished ends against profiling every point.

Usage: python bench/bench_dense.py [--points 10000] [--truths 6]
       python bench/bench_dense.py --bin-error [--points 10000] [--truths 6]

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
marked with the paths it stopped: their answers depend on where it stopped them.

``--bin-error``: how far the rises of the sum of squares on the bins are from
those of every point, for the same truths and data. Points: each coordinate
held 0.05 and 0.2 (internal units) either side of the optimum, the others
fitted to every point (rises on every point below 50 kept). Printed: the
largest error of the rise, with ``fitting.binning.binned`` (two nodes per bin)
and with one node per bin at its weighted mean (the rule before it, kept here
as the baseline).
"""

from __future__ import annotations

import argparse
import copy
import math
import time
from typing import Any

import numpy as np
from bench_fitting import MASS, K, random_truth

import fitting.dense_profiles as dense
from fitting import FitOptions, FitResult, Measurement, binning, identify
from fitting.problem import Problem
from fitting.search import Budget, batched_levenberg_marquardt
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


def one_node_bins(problem: Problem, n_bins: int) -> Problem:
    """The baseline reduction: one node per bin, at the weighted means, magnitude only."""
    edges = np.unique(np.round(np.linspace(0, problem.n_points, n_bins + 1)).astype(np.intp))
    w2 = problem.w_mag**2
    total = np.add.reduceat(w2, edges[:-1])
    out = copy.copy(problem)
    log_f = np.add.reduceat(w2 * np.log(problem.frequency_hz), edges[:-1]) / total
    out.frequency_hz = np.exp(log_f)
    out.log_magnitude = np.add.reduceat(w2 * problem.log_magnitude, edges[:-1]) / total
    out.w_mag = np.sqrt(total)
    out._lam = out.frequency_hz * (problem._lam[0] / problem.frequency_hz[0])
    out.n_points = out.n_data = edges.size - 1
    out.n_residuals = out.n_data + len(problem.priors)
    out.data = out._pack()
    return out


def bin_error(truths: list[SuspensionParameters], n: int) -> None:
    """The largest error of a rise on the bins against every point (magnitude-only data)."""
    print(f"bin error: {n} points, magnitude-only, {binning.N_BINS} bins")
    for k, truth in enumerate(truths):
        m = measurement(truth, n, False, 100 + k)
        r = identify(m, mass=MASS, stiffness=K, intervals="wald")
        p = Problem(m, mass=MASS, stiffness=K, options=FitOptions(),
                    noise_scale=r.statistics["noise_sd"])  # fmt: skip
        u = p.to_internal({name: r.parameters[name].value for name in DIMENSIONLESS_NAMES})
        held = [(i, t) for i in range(p.n_free) for t in (-0.2, -0.05, 0.05, 0.2)]
        U0 = np.array([u + t * np.eye(p.n_free)[i] for i, t in held])
        mask = np.zeros(U0.shape, dtype=bool)
        mask[np.arange(len(held)), [i for i, _ in held]] = True
        U, cost, _ = batched_levenberg_marquardt(
            p, U0, Budget(10**8, 600.0), fixed_mask=mask, max_iter=400, atol=1e-6
        )
        rise = cost - p.cost(u[None, :])[0]
        keep = rise < 50.0
        errors = []
        for bins in (binning.binned(p), one_node_bins(p, binning.N_BINS)):
            on_bins = bins.cost(U) - bins.cost(u[None, :])[0]
            errors.append(float(np.max(np.abs(on_bins - rise)[keep])))
        print(
            f"  truth {k}: rises up to {rise[keep].max():5.1f}; largest error of a rise on the"
            f" bins: two nodes {errors[0]:.3f}, one node {errors[1]:.3f}"
        )


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--points", type=int, default=10_000)
    ap.add_argument("--truths", type=int, default=6, help="the nominal truth and N-1 random")
    ap.add_argument("--bin-error", action="store_true", help="rises on bins against every point")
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
    if args.bin_error:
        bin_error(truths, args.points)
        return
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
            ran_out = [path for path, (r, _) in out.items() if not r.converged]
            spent = f" (budget ran out: {', '.join(ran_out)})" if ran_out else ""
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
