"""Identification benchmarks: global search, coverage, efficiency, speed, against a baseline.

Usage: python bench/bench_fitting.py [--truths 500] [--replicates 1000] [--workers 2]
       (make bench runs it with the defaults)
       python bench/bench_fitting.py --speed 50        (serial timings only)
       python bench/bench_fitting.py --efficiency 1000 (where the ML scatter exceeds the bound)
       python bench/bench_fitting.py --soft-xi1 300    (the over-covering xi1 intervals)

Data: 200 log-spaced points 0.1-10 Hz; noise is ln|H| plus a normal deviate of
sd 0.01 and, for complex data, phase plus one of sd 0.5 deg. The noise level is
not given to the identification (no sigma column): it is estimated from the
residuals, the default path for a CSV without weights.

Random truths: log-uniform in alpha [0.2, 5], beta1 [0.02, 0.5], beta2 [1, 20],
xi1 [0.05, 1], xi2 [0.05, 1]; m = 9600 kg, k = 1.2e6 N/m.

Baseline (what a user would do by hand): one lmfit fit (leastsq, numerical
Jacobian) of the same residual from the paper's nominal values, default bounds.
"""

from __future__ import annotations

import argparse
import math
import multiprocessing as mp
import os
import platform
import sys
import time
import timeit
from typing import Any

import lmfit
import numpy as np

from fitting import FitOptions, FitResult, Measurement, ParameterEstimate, identify
from fitting.problem import Problem
from fitting.uncertainty import curvature
from model import DIMENSIONLESS_NAMES, SuspensionParameters, transmissibility

F = np.geomspace(0.1, 10.0, 200)
NOISE = 0.01
PHASE_NOISE = math.radians(0.5)
MASS, K = 9600.0, 1.2e6
BOX = {
    "alpha": (0.2, 5.0),
    "beta1": (0.02, 0.5),
    "beta2": (1.0, 20.0),
    "xi1": (0.05, 1.0),
    "xi2": (0.05, 1.0),
}
FIXED_TRUTHS = {
    "nominal": SuspensionParameters(),
    "soft": SuspensionParameters(alpha=0.3, beta1=0.05, beta2=8.0, xi1=0.1, xi2=0.15),
    "stiff": SuspensionParameters(alpha=1.5, beta1=0.3, beta2=2.5, xi1=0.4, xi2=0.5),
}


def random_truth(rng: np.random.Generator) -> SuspensionParameters:
    v = {n: math.exp(rng.uniform(math.log(lo), math.log(hi))) for n, (lo, hi) in BOX.items()}
    return SuspensionParameters(**v)


def measure(truth: SuspensionParameters, complex_data: bool, seed: int) -> Measurement:
    rng = np.random.default_rng(seed)
    h = transmissibility(truth, F)
    mag = np.abs(h) * np.exp(rng.normal(0.0, NOISE, F.size))
    phase = np.angle(h) + rng.normal(0.0, PHASE_NOISE, F.size) if complex_data else None
    return Measurement.from_arrays(F, magnitude=mag, phase_rad=phase)


def nearest(r: FitResult, truth: dict[str, float]) -> dict[str, ParameterEstimate]:
    """The estimates of the reported solution nearest the truth (in log-parameters)."""
    candidates = [r.parameters] + [a.parameters for a in r.alternatives]
    return min(
        candidates,
        key=lambda est: sum(math.log(est[n].value / truth[n]) ** 2 for n in DIMENSIONLESS_NAMES),
    )


def unit_cost(m: Measurement, values: dict[str, float]) -> float:
    """Sum of squares of the unweighted log residuals at a parameter set."""
    pr = Problem(m, mass=MASS, stiffness=K, options=FitOptions())
    return float(pr.cost(pr.to_internal(values)[None, :])[0])


def baseline(m: Measurement) -> tuple[dict[str, float], float]:
    pr = Problem(m, mass=MASS, stiffness=K, options=FitOptions())
    params = lmfit.Parameters()
    nominal = SuspensionParameters()
    for name in DIMENSIONLESS_NAMES:
        lo, hi = FitOptions().bounds_of(name, K)
        params.add(name, value=getattr(nominal, name), min=lo, max=hi)

    def resid(p: lmfit.Parameters) -> np.ndarray:
        u = np.log([p[n].value for n in DIMENSIONLESS_NAMES])
        return pr.residuals(u[None, :])[0]

    t0 = time.perf_counter()
    out = lmfit.minimize(resid, params, method="leastsq")
    dt = time.perf_counter() - t0
    return {n: out.params[n].value for n in DIMENSIONLESS_NAMES}, dt


def one(task: tuple[str, int, bool, SuspensionParameters, int]) -> dict[str, Any]:
    kind, index, complex_data, truth, seed = task
    m = measure(truth, complex_data, seed)
    t0 = time.perf_counter()
    r = identify(m, mass=MASS, stiffness=K)
    dt = time.perf_counter() - t0
    tv = truth.dimensionless()
    sols = r.solutions()
    c_true = unit_cost(m, tv)
    c_top = min(unit_cost(m, s) for s in sols)
    est = nearest(r, tv)
    cover, finite_narrow = {}, {}
    for n in DIMENSIONLESS_NAMES:
        lo, hi = est[n].ci95
        cover[n] = (lo is None or lo <= tv[n]) and (hi is None or tv[n] <= hi)
        finite_narrow[n] = lo is not None and hi is not None and (hi - lo) < est[n].value
    out: dict[str, Any] = {
        "kind": kind,
        "index": index,
        "complex": complex_data,
        "time": dt,
        "success": c_top <= c_true * (1 + 1e-6),
        "cover": cover,
        "finite_narrow": finite_narrow,
        "log_est": {n: math.log(est[n].value) for n in DIMENSIONLESS_NAMES},
        "converged": r.converged,
    }
    if kind == "random":
        b, bt = baseline(m)
        out["baseline_success"] = unit_cost(m, b) <= c_true * (1 + 1e-6)
        out["baseline_time"] = bt
    return out


def crb(truth: SuspensionParameters, complex_data: bool) -> dict[str, float]:
    """Cramer-Rao bound of the log-parameters at the truth, with the known noise."""
    m = measure(truth, complex_data, 0)
    sig = np.full(F.size, NOISE)
    m = Measurement.from_arrays(
        F,
        magnitude=np.abs(transmissibility(truth, F)),
        phase_rad=np.angle(transmissibility(truth, F)) if complex_data else None,
        sigma=sig,
        sigma_phase=np.full(F.size, PHASE_NOISE) if complex_data else None,
    )
    pr = Problem(m, mass=MASS, stiffness=K, options=FitOptions())
    cv = curvature(pr, pr.to_internal(truth.dimensionless()))
    return {n: float(cv.se_internal[i]) for i, n in enumerate(pr.free)}


def binomial_band(n: int, p: float = 0.95) -> float:
    return 1.96 * math.sqrt(p * (1 - p) / n)


def summarise(rows: list[dict[str, Any]], label: str) -> None:
    n = len(rows)
    if not n:
        return
    print(f"\n{label}: {n} fits")
    for name in DIMENSIONLESS_NAMES:
        cov = np.mean([r["cover"][name] for r in rows])
        narrow = [r for r in rows if r["finite_narrow"][name]]
        cov_n = np.mean([r["cover"][name] for r in narrow]) if narrow else float("nan")
        print(
            f"  {name:6s} coverage {cov * 100:6.2f}%   "
            f"finite&narrow: {len(narrow):5d} fits, coverage {cov_n * 100:6.2f}%"
        )
    print(f"  binomial 95% half-width at n={n}: +-{binomial_band(n) * 100:.2f} points")


def speed(n: int) -> None:
    """Median wall time per identification, one process, nothing else running in it."""
    rng = np.random.default_rng(99)
    truths = [random_truth(rng) for _ in range(n)]
    print(f"speed: {n} random truths, one process")
    for complex_data in (False, True):
        data = [measure(t, complex_data, 50_000 + i) for i, t in enumerate(truths)]
        nominal = [measure(SuspensionParameters(), complex_data, 60_000 + i) for i in range(n)]
        identify(data[0], mass=MASS, stiffness=K)  # warm-up
        for label, sets in (("random truths", data), ("nominal truth", nominal)):
            for intervals in ("profile", "wald"):
                times = []
                for m in sets:
                    t0 = time.perf_counter()
                    identify(m, mass=MASS, stiffness=K, intervals=intervals)
                    times.append(time.perf_counter() - t0)
                print(
                    f"  {'complex' if complex_data else 'magnitude-only':14s} {label:13s} "
                    f"intervals={intervals:7s} median {np.median(times) * 1e3:7.1f} ms"
                    f"   p90 {np.quantile(times, 0.9) * 1e3:7.1f} ms"
                )
            btimes = [baseline(m)[1] for m in sets]
            print(
                f"  {'complex' if complex_data else 'magnitude-only':14s} {label:13s} "
                f"baseline (one lmfit fit) median {np.median(btimes) * 1e3:7.1f} ms"
            )


def kernel_timings() -> None:
    """Cost of one compiled model evaluation, per candidate, on the example's 200 points."""
    from fitting import read_measurement
    from fitting.search import sobol_starts

    m = read_measurement(
        os.path.join(os.path.dirname(__file__), "..", "examples", "measurement.csv")
    )
    pr = Problem(m, mass=MASS, stiffness=K, options=FitOptions())
    U = sobol_starts(pr, 256, 0)
    for label, fn in (
        ("residuals", lambda: pr.residuals(U)),
        ("residuals and Jacobian", lambda: pr.residuals_and_jacobian(U)),
    ):
        fn()
        best = min(timeit.repeat(fn, number=20, repeat=5)) / 20 / U.shape[0]
        print(f"  {label:24s} {best * 1e6:6.2f} us per candidate ({m.n_points} complex points)")


def efficiency(n: int) -> None:
    """Scatter of the nominal complex estimates against the bound: sd, robust sd, tails.

    The replicates of the full run (seeds 20 000 + j), Wald intervals (the
    estimates are the same), the reported solution nearest the truth; once with
    the noise estimated (the default) and once with the true noise levels given.
    """
    truth = SuspensionParameters()
    tv = truth.dimensionless()
    bound = crb(truth, True)
    for known in (False, True):
        est = []
        for j in range(n):
            m = measure(truth, True, 20_000 + j)
            if known:
                assert m.phase_rad is not None
                m = Measurement.from_arrays(
                    F,
                    magnitude=m.magnitude,
                    phase_rad=m.phase_rad,
                    sigma=np.full(F.size, NOISE),
                    sigma_phase=np.full(F.size, PHASE_NOISE),
                )
            near = nearest(identify(m, mass=MASS, stiffness=K, intervals="wald"), tv)
            est.append([math.log(near[k].value) for k in DIMENSIONLESS_NAMES])
        e = np.array(est)
        print(f"nominal complex, {n} replicates, noise {'given' if known else 'estimated'}:")
        for i, name in enumerate(DIMENSIONLESS_NAMES):
            x = e[:, i]
            sd = float(np.std(x, ddof=1))
            robust = 1.4826 * float(np.median(np.abs(x - np.median(x))))
            z = (x - x.mean()) / sd
            print(
                f"  {name:6s} sd/CRB {sd / bound[name]:.3f}"
                f"  robust sd/CRB {robust / bound[name]:.3f}"
                f"  kurtosis {np.mean(z**4):.2f}  skewness {np.mean(z**3):+.2f}"
            )


def soft_xi1(n: int) -> None:
    """The finite and narrow xi1 intervals at the soft truth, magnitude-only: where do they lie?

    The replicates of the full run (seeds 20 000 + j), default options, the
    reported solution nearest the truth. Prints how often beta1 sits on its
    lower bound, in those fits and in the others, and the first intervals.
    """
    truth = FIXED_TRUTHS["soft"]
    tv = truth.dimensionless()
    beta1_floor = FitOptions().bounds_of("beta1", K)[0]
    narrow: list[tuple[int, float, float, float, bool]] = []
    others = others_on_bound = 0
    for j in range(n):
        est = nearest(identify(measure(truth, False, 20_000 + j), mass=MASS, stiffness=K), tv)
        lo, hi = est["xi1"].ci95
        on_bound = est["beta1"].value <= 1.1 * beta1_floor
        if lo is not None and hi is not None and hi - lo < est["xi1"].value:
            narrow.append((j, est["xi1"].value, lo, hi, on_bound))
        else:
            others += 1
            others_on_bound += on_bound
    print(f"soft truth, magnitude-only, {n} replicates; true xi1 = {tv['xi1']}")
    print(
        f"  finite and narrow xi1 intervals: {len(narrow)}, beta1 on its bound "
        f"({beta1_floor:g}) in {sum(b for *_, b in narrow)} of them; other fits: {others}, "
        f"beta1 on its bound in {others_on_bound}"
    )
    for j, v, lo, hi, on_bound in narrow[:25]:
        where = (math.log(tv["xi1"]) - math.log(v)) / ((math.log(hi) - math.log(lo)) / 2)
        print(
            f"  replicate {j:4d}: xi1 {v:.4f} in [{lo:.4f}, {hi:.4f}], truth at {where:+.2f} "
            f"half-widths (log scale){'; beta1 on its bound' if on_bound else ''}"
        )


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--truths", type=int, default=500)
    ap.add_argument("--replicates", type=int, default=1000)
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument(
        "--speed", type=int, default=0, help="only time N identifications serially, then stop"
    )
    ap.add_argument(
        "--efficiency", type=int, default=0, help="only the scatter diagnostics on N replicates"
    )
    ap.add_argument(
        "--soft-xi1", type=int, default=0, help="only the soft-truth xi1 diagnostic on N replicates"
    )
    args = ap.parse_args()
    if args.soft_xi1:
        soft_xi1(args.soft_xi1)
        return
    if args.speed:
        speed(args.speed)
        kernel_timings()
        return
    if args.efficiency:
        efficiency(args.efficiency)
        return
    print(
        f"machine: {platform.machine()}, {os.cpu_count()} cores; python {platform.python_version()}"
    )
    print(f"numpy {np.__version__}, lmfit {lmfit.__version__}; workers {args.workers}")
    rng = np.random.default_rng(2026)
    tasks: list[tuple[str, int, bool, SuspensionParameters, int]] = []
    truths = [random_truth(rng) for _ in range(args.truths)]
    for complex_data in (False, True):
        for i, t in enumerate(truths):
            tasks.append(("random", i, complex_data, t, 10_000 + i))
        for name, t in FIXED_TRUTHS.items():
            for j in range(args.replicates):
                tasks.append((name, j, complex_data, t, 20_000 + j))
    t0 = time.perf_counter()
    rows = []
    with mp.get_context("fork").Pool(args.workers) as pool:
        for k, row in enumerate(pool.imap(one, tasks, chunksize=4), 1):
            rows.append(row)
            if k % 500 == 0:
                print(f"  {k}/{len(tasks)} done, {time.perf_counter() - t0:.0f} s", file=sys.stderr)
    wall = time.perf_counter() - t0
    print(f"{len(rows)} identifications in {wall:.0f} s")
    for complex_data in (False, True):
        kind = "complex" if complex_data else "magnitude-only"
        rnd = [r for r in rows if r["kind"] == "random" and r["complex"] == complex_data]
        ok = np.mean([r["success"] for r in rnd])
        base = np.mean([r["baseline_success"] for r in rnd])
        conv = np.mean([r["converged"] for r in rnd])
        print(f"\n=== {kind} ===")
        print(
            f"global search success (chi2 <= chi2 at truth, rel 1e-6): {ok * 100:.1f}% "
            f"of {len(rnd)}   baseline (one lmfit fit from nominal): {base * 100:.1f}%"
        )
        print(f"converged flag: {conv * 100:.1f}%")
        times = [r["time"] for r in rnd]
        btimes = [r["baseline_time"] for r in rnd]
        print(
            f"median wall time per identification: {np.median(times) * 1e3:.1f} ms "
            f"(baseline fit {np.median(btimes) * 1e3:.1f} ms)"
            f"   [timed inside a {args.workers}-process pool]"
        )
        summarise(rnd, f"coverage over random truths ({kind})")
        for name, t in FIXED_TRUTHS.items():
            rep = [r for r in rows if r["kind"] == name and r["complex"] == complex_data]
            summarise(rep, f"coverage at the {name} truth {t.dimensionless()} ({kind})")
            bound = crb(t, complex_data)
            for n in DIMENSIONLESS_NAMES:
                est = np.array([r["log_est"][n] for r in rep])
                sd = float(np.std(est, ddof=1)) if est.size > 1 else float("nan")
                flag = (
                    ""
                    if bound[n] >= 0.2
                    else ("  within 15%" if abs(sd / bound[n] - 1) <= 0.15 else "  OUTSIDE 15%")
                )
                print(
                    f"    {n:6s} sd(ln est) {sd:.4f}  CRB {bound[n]:.4f}"
                    f"  ratio {sd / bound[n]:.3f}{flag}"
                )


if __name__ == "__main__":
    main()
