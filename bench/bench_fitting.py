"""Identification benchmarks: global search, coverage, efficiency, speed, against a baseline.

Usage: python bench/bench_fitting.py [--truths 500] [--replicates 1000] [--workers 2]
       (make bench runs it with the defaults)
       python bench/bench_fitting.py --speed 50        (serial timings against the naive fit)
       python bench/bench_fitting.py --points          (time and memory against points)
       python bench/bench_fitting.py --efficiency 1000 (where the ML scatter exceeds the bound)
       python bench/bench_fitting.py --soft-xi1 300    (the over-covering xi1 intervals)
       python bench/bench_fitting.py --calibration 100 (bootstrap-calibrated thresholds there)
       python bench/bench_fitting.py --bound-test-cost 50 (what the bound-set end test costs)
       python bench/bench_fitting.py --polish-cost 50 (the final polish, compiled or lmfit)
       python bench/bench_fitting.py --robust-cap 30 (robust fits against the final fit's cap)

Data: 200 log-spaced points 0.1-10 Hz; noise is ln|H| plus a normal deviate of
sd 0.01 and, for complex data, phase plus one of sd 0.5 deg. The noise level is
not given to the identification (no sigma column): it is estimated from the
residuals, the default path for a CSV without weights.

Random truths: log-uniform in alpha [0.2, 5], beta1 [0.02, 0.5], beta2 [1, 20],
xi1 [0.05, 1], xi2 [0.05, 1]; m = 9600 kg, k = 1.2e6 N/m.

Baselines: the frozen naive fit of ``naive_baseline.py`` (what a user writes from
the paper: eq. (8) in complex numpy, ``lmfit.minimize`` with its defaults, bounds
[1e-4, 100], magnitude residual only), and a tuned lmfit fit (leastsq,
numerical Jacobian) of this project's residual from the nominal values, default
bounds.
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
from fitting.search import Budget, batched_levenberg_marquardt
from fitting.uncertainty import CHI2_95, curvature, profile_intervals
from model import DIMENSIONLESS_NAMES, SuspensionParameters, transmissibility

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import naive_baseline

FloatArray = np.ndarray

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


def _timed(fn: Any, *args: Any, **kwargs: Any) -> float:
    t0 = time.perf_counter()
    fn(*args, **kwargs)
    return time.perf_counter() - t0


#: What --speed times on each measurement, in this order, interleaved.
_SPEED_METHODS = ("profile", "wald", "naive", "tuned")


def _speed_times(sets: list[Measurement]) -> dict[str, FloatArray]:
    """Per method, the wall time [s] of each measurement's identification, interleaved."""
    times: dict[str, list[float]] = {k: [] for k in _SPEED_METHODS}
    for m in sets:
        times["profile"].append(_timed(identify, m, mass=MASS, stiffness=K))
        times["wald"].append(_timed(identify, m, mass=MASS, stiffness=K, intervals="wald"))
        times["naive"].append(_timed(naive_baseline.fit, m.frequency_hz, m.magnitude, MASS, K))
        times["tuned"].append(baseline(m)[1])
    return {k: np.array(v) for k, v in times.items()}


def speed(n: int) -> None:
    """Median and p90 wall time per identification against the naive fit, one process.

    Each measurement is identified four ways in turn (default profile
    intervals, Wald intervals, the frozen naive lmfit fit of
    ``naive_baseline.py``, the tuned lmfit fit of :func:`baseline`), so drifts
    of the machine's speed fall on all four alike. Ratio: our median over the
    naive median; p90 ratio: our p90 over the naive p90.
    """
    rng = np.random.default_rng(99)
    truths = [random_truth(rng) for _ in range(n)]
    print(f"speed: {n} random truths and {n} replicates of the nominal truth, one process")
    print(
        f"  {'data':14s} {'truths':7s} {'method':8s} {'median ms':>9s} {'p90 ms':>8s}"
        f" {'ratio':>6s} {'p90 ratio':>9s}"
    )
    for complex_data in (False, True):
        data = [measure(t, complex_data, 50_000 + i) for i, t in enumerate(truths)]
        nominal = [measure(SuspensionParameters(), complex_data, 60_000 + i) for i in range(n)]
        _speed_times(data[:2])  # warm-up
        kind = "complex" if complex_data else "magnitude-only"
        for label, sets in (("random", data), ("nominal", nominal)):
            t = _speed_times(sets)
            med_n, p90_n = np.median(t["naive"]), np.quantile(t["naive"], 0.9)
            for method in _SPEED_METHODS:
                med, p90 = np.median(t[method]), np.quantile(t[method], 0.9)
                print(
                    f"  {kind:14s} {label:7s} {method:8s} {med * 1e3:9.1f} {p90 * 1e3:8.1f}"
                    f" {med / med_n:6.2f} {p90 / p90_n:9.2f}"
                )


#: Point counts of the scaling table (--points).
_POINT_COUNTS = (200, 1000, 3000, 10_000, 30_000, 100_000)


def points_one(n: int, complex_data: bool, every_point: bool, repeats: int) -> None:
    """One row of the scaling table, in this process (its peak memory is the row's)."""
    import json
    import resource

    import fitting.binning

    if every_point:
        fitting.binning.BIN_ABOVE = 10**12
    f = np.geomspace(0.1, 10.0, n)
    rng = np.random.default_rng(5)
    h = transmissibility(SuspensionParameters(), f)
    m = Measurement.from_arrays(
        f,
        magnitude=np.abs(h) * np.exp(rng.normal(0.0, NOISE, n)),
        phase_rad=np.angle(h) + rng.normal(0.0, PHASE_NOISE, n) if complex_data else None,
    )
    identify(measure(SuspensionParameters(), complex_data, 1), mass=MASS, stiffness=K)
    times, r = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        r = identify(m, mass=MASS, stiffness=K)
        times.append(time.perf_counter() - t0)
    assert r is not None
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    row = {"median_s": float(np.median(times)), "peak_mb": peak_mb, "converged": r.converged}
    print(json.dumps(row))


def points() -> None:
    """Time and peak memory against the number of points, nominal truth, default options.

    Each row runs in its own process (peak resident memory of that process,
    imports included); ``binned`` is the default path, ``every point`` the
    search and profiles on all points (``fitting.binning.BIN_ABOVE`` off).
    """
    import json
    import subprocess

    print("points: nominal truth, 0.1-10 Hz log-spaced, default options, one process per row")
    print(f"  {'points':>7s} {'data':14s} {'path':12s} {'median s':>9s} {'peak MB':>8s} converged")
    for n in _POINT_COUNTS:
        for complex_data in (False, True):
            for every in (False, True):
                reps = 3 if n <= 30_000 else 1
                out = subprocess.run(
                    [sys.executable, __file__, "--points-one", str(n),
                     "c" if complex_data else "m", "every" if every else "binned", str(reps)],
                    check=True, capture_output=True, text=True,
                ).stdout  # fmt: skip
                row = json.loads(out.strip().splitlines()[-1])
                print(
                    f"  {n:7d} {'complex' if complex_data else 'magnitude-only':14s}"
                    f" {'every point' if every else 'binned':12s} {row['median_s']:9.3f}"
                    f" {row['peak_mb']:8.0f} {row['converged']}"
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
    magnitude = Measurement.from_arrays(m.frequency_hz, magnitude=m.magnitude)
    for data, label in ((magnitude, "magnitude-only"), (m, "complex")):
        for held in (False, True):
            per_eval = _lm_evaluation_cost(data, held)
            what = "one coordinate held" if held else "all free"
            print(f"  LM evaluation, {label:14s} {what:19s} {per_eval * 1e6:6.2f} us")


def _lm_evaluation_cost(m: Measurement, held: bool) -> float:
    """Wall time [s] per model evaluation inside the compiled Levenberg-Marquardt loop:
    40 iterations without the geodesic step from 256 Sobol starts, all free or with
    ``beta2`` held (a profile's constrained fits), best of five."""
    from fitting.search import sobol_starts

    pr = Problem(m, mass=MASS, stiffness=K, options=FitOptions())
    U0 = sobol_starts(pr, 256, 7)
    mask = np.zeros(U0.shape, dtype=bool)
    mask[:, pr.free.index("beta2")] = held
    best = math.inf
    for _ in range(5):
        budget = Budget(10**9, 1e9)
        t0 = time.perf_counter()
        batched_levenberg_marquardt(pr, U0, budget, fixed_mask=mask, max_iter=40, geodesic=False)
        best = min(best, (time.perf_counter() - t0) / budget.nfev)
    return best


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
            # the ratio's own sampling error: resample the replicates
            rs = np.random.default_rng(1).integers(0, x.size, (2000, x.size))
            lo, hi = np.quantile(np.std(x[rs], axis=1, ddof=1), [0.025, 0.975]) / bound[name]
            print(
                f"  {name:6s} sd/CRB {sd / bound[name]:.3f} (95% {lo:.3f}-{hi:.3f})"
                f"  robust sd/CRB {robust / bound[name]:.3f}"
                f"  kurtosis {np.mean(z**4):.2f}  skewness {np.mean(z**3):+.2f}"
            )


def _problem_of(m: Measurement, r: FitResult) -> Problem:
    """The identification's weighted problem (its estimated noise levels) for data ``m``."""
    st = r.statistics
    return Problem(
        m,
        mass=MASS,
        stiffness=K,
        options=FitOptions(),
        noise_scale=st["noise_sd"],
        phase_noise_scale=st["phase_noise_sd_rad"],
    )


def _rise_at(pr: Problem, u: FloatArray, i: int, x: float, starts: list[FloatArray]) -> float:
    """Profile rise [chi-square] with internal coordinate ``i`` held at ``x``, best of starts."""
    U0 = np.array(starts, dtype=np.float64)
    U0[:, i] = x
    mask = np.zeros(U0.shape, dtype=bool)
    mask[:, i] = True
    _, cost, _ = batched_levenberg_marquardt(
        pr, pr.clip(U0), Budget(10**8, 600.0), fixed_mask=mask, max_iter=400, atol=1e-6
    )
    return float(cost.min() - pr.cost(u[None, :])[0])


def _linear_lr_quantile(jac: FloatArray, i: int, on_bound: list[int], draws: int = 20_000) -> float:
    """95 % quantile of the likelihood ratio for coordinate ``i`` in the linearised model.

    The truth is put on the bounds of the coordinates ``on_bound`` (each held to
    the inside, ``delta >= 0`` towards the interior): the chi-bar-square case
    of an optimum on a bound. Every active set is tried; the feasible minimum wins.
    """
    _, R = np.linalg.qr(jac)
    z = np.random.default_rng(0).standard_normal((draws, R.shape[1]))

    def fit(free: list[int]) -> FloatArray:
        best = np.full(draws, np.inf)
        cons = [free.index(c) for c in on_bound if c in free]
        for k in range(2 ** len(cons)):
            held = [c for b, c in enumerate(cons) if k >> b & 1]
            keep = [c for c in range(len(free)) if c not in held]
            d = np.zeros((draws, len(free)))
            d[:, keep] = np.linalg.lstsq(R[:, free][:, keep], z.T, rcond=None)[0].T
            ok = np.all(d[:, cons] >= -1e-12, axis=1) if cons else np.ones(draws, dtype=bool)
            cost = np.sum((z - d @ R[:, free].T) ** 2, axis=1)
            best = np.minimum(best, np.where(ok, cost, np.inf))
        return best

    all_free = list(range(R.shape[1]))
    lr = fit([c for c in all_free if c != i]) - fit(all_free)
    return float(np.quantile(lr, 0.95))


def soft_xi1(n: int) -> None:
    """The finite and narrow xi1 intervals at the soft truth, magnitude-only: why they over-cover.

    The replicates of the full run (seeds 20 000 + j), default options, the
    reported solution nearest the truth. Prints how often beta1 sits on its
    lower bound, the likelihood-ratio statistic at the true xi1 (the profile's
    rise there, best of two starts: the solution and the truth), against the
    chi-square(1) quantiles the intervals assume, and, where beta1 is on its
    bound, the 95 % quantile the linearised model with that bound gives.
    """
    truth = FIXED_TRUTHS["soft"]
    tv = truth.dimensionless()
    beta1_floor = FitOptions().bounds_of("beta1", K)[0]
    narrow: list[tuple[int, float, float, float, bool]] = []
    others = others_on_bound = bound_set = 0
    lr_all: list[float] = []
    lr_narrow: list[float] = []
    linear_q: list[float] = []
    for j in range(n):
        m = measure(truth, False, 20_000 + j)
        r = identify(m, mass=MASS, stiffness=K)
        est = nearest(r, tv)
        lo, hi = est["xi1"].ci95
        bound_set += est["xi1"].ci95 != est["xi1"].ci95_within_bounds
        on_bound = est["beta1"].value <= 1.1 * beta1_floor
        pr = _problem_of(m, r)
        u = pr.to_internal({k: est[k].value for k in DIMENSIONLESS_NAMES})
        i = pr.free.index("xi1")
        lr = _rise_at(pr, u, i, math.log(tv["xi1"]), [u, pr.to_internal(tv)])
        lr_all.append(lr)
        if lo is not None and hi is not None and hi - lo < est["xi1"].value:
            narrow.append((j, est["xi1"].value, lo, hi, on_bound))
            lr_narrow.append(lr)
        else:
            others += 1
            others_on_bound += on_bound
        if on_bound and len(linear_q) < 40:
            _, jac = pr.residuals_and_jacobian(u[None, :])
            linear_q.append(_linear_lr_quantile(jac[0], i, [pr.free.index("beta1")]))
    print(f"soft truth, magnitude-only, {n} replicates; true xi1 = {tv['xi1']}")
    print(
        f"  finite and narrow xi1 intervals: {len(narrow)}, beta1 on its bound "
        f"({beta1_floor:g}) in {sum(b for *_, b in narrow)} of them; other fits: {others}, "
        f"beta1 on its bound in {others_on_bound}; xi1 ends set by another bound: {bound_set}"
    )
    for label, x in (("all fits", lr_all), ("finite and narrow", lr_narrow)):
        if x:
            q = np.quantile(x, [0.5, 0.9, 0.95])
            print(
                f"  likelihood ratio at the true xi1, {label} ({len(x)}): median {q[0]:.2f}, "
                f"90% {q[1]:.2f}, 95% {q[2]:.2f}, max {max(x):.2f}, "
                f"below 3.84 in {np.mean(np.array(x) < CHI2_95) * 100:.1f}%"
            )
    print("  chi-square(1), which the intervals assume: median 0.45, 90% 2.71, 95% 3.84")
    if linear_q:
        print(
            f"  linearised model with beta1 on its bound ({len(linear_q)} fits): 95% quantile "
            f"of the ratio for xi1 {min(linear_q):.2f}-{max(linear_q):.2f}"
        )
    for j, v, lo, hi, on_bound in narrow[:10]:
        where = (math.log(tv["xi1"]) - math.log(v)) / ((math.log(hi) - math.log(lo)) / 2)
        print(
            f"  replicate {j:4d}: xi1 {v:.4f} in [{lo:.4f}, {hi:.4f}], truth at {where:+.2f} "
            f"half-widths (log scale){'; beta1 on its bound' if on_bound else ''}"
        )


def bound_test_cost(n: int) -> None:
    """What the test of interval ends set by other bounds costs: with and without, paired.

    The speed run's random truths (seeds 50 000 + i), one process, each
    identification run twice with the test and twice without, interleaved.
    """
    import fitting.uncertainty as unc

    test = unc._bound_limited_ends
    rng = np.random.default_rng(99)
    truths = [random_truth(rng) for _ in range(n)]
    print(f"cost of the bound-set end test: {n} random truths, one process, 2 x 2 runs each")
    for complex_data in (False, True):
        data = [measure(t, complex_data, 50_000 + i) for i, t in enumerate(truths)]
        identify(data[0], mass=MASS, stiffness=K)  # warm-up
        times: dict[bool, list[float]] = {True: [], False: []}
        try:
            for _ in range(2):
                for m in data:
                    for on in (True, False):
                        unc._bound_limited_ends = test if on else (lambda *a, **k: {})
                        t0 = time.perf_counter()
                        identify(m, mass=MASS, stiffness=K)
                        times[on].append(time.perf_counter() - t0)
        finally:
            unc._bound_limited_ends = test
        with_, without = np.array(times[True]), np.array(times[False])
        print(
            f"  {'complex' if complex_data else 'magnitude-only':14s} median with "
            f"{np.median(with_) * 1e3:6.1f} ms, without {np.median(without) * 1e3:6.1f} ms; "
            f"paired ratio: median {np.median(with_ / without):.3f}, of the totals "
            f"{with_.sum() / without.sum():.3f}"
        )


def polish_cost(n: int) -> None:
    """The best candidate unconverged after the search: more compiled iterations against
    lmfit's ``least_squares`` straight away (``_MORE_ITERATIONS`` 0), paired.

    The speed run's random truths (seeds 50 000 + i), one process, each
    identification run both ways in turn, with Wald and with profile intervals.
    """
    import fitting.identification as ident

    more = ident._MORE_ITERATIONS
    rng = np.random.default_rng(99)
    truths = [random_truth(rng) for _ in range(n)]
    print(f"cost of the final polish: {n} random truths, one process, both ways in turn")
    for complex_data in (False, True):
        data = [measure(t, complex_data, 50_000 + i) for i, t in enumerate(truths)]
        identify(data[0], mass=MASS, stiffness=K)  # warm-up
        for intervals in ("wald", "profile"):
            times: dict[int, list[float]] = {more: [], 0: []}
            chi2: dict[int, list[float]] = {more: [], 0: []}
            polished = 0  # identifications the extra iterations finished
            try:
                for m in data:
                    for iterations in (more, 0):
                        ident._MORE_ITERATIONS = iterations
                        t0 = time.perf_counter()
                        r = identify(m, mass=MASS, stiffness=K, intervals=intervals)
                        times[iterations].append(time.perf_counter() - t0)
                        chi2[iterations].append(r.statistics["chi2"])
                        polished += iterations > 0 and "more Levenberg" in r.report
            finally:
                ident._MORE_ITERATIONS = more
            new, old = np.array(times[more]), np.array(times[0])
            rel = np.array(chi2[more]) / np.array(chi2[0]) - 1.0
            print(
                f"  {'complex' if complex_data else 'magnitude-only':14s} {intervals:7s} "
                f"median {np.median(new) * 1e3:6.1f} ms (lmfit straight away "
                f"{np.median(old) * 1e3:6.1f}), p90 {np.quantile(new, 0.9) * 1e3:6.1f} "
                f"({np.quantile(old, 0.9) * 1e3:6.1f}), ratio of the totals "
                f"{new.sum() / old.sum():.3f}; {polished} ran the extra iterations, "
                f"chi2 changed in {int(np.sum(rel != 0))}, "
                f"relative {rel.min():.1e} to {rel.max():.1e}"
            )


def robust_cap(n: int) -> None:
    """Robust fits (Wald intervals) against the final lmfit fit's cap of evaluations.

    The speed run's random truths (seeds 50 000 + i), magnitude-only, one
    process, each identified with the cap at 200 and at ``_FINAL_FIT_NFEV`` in
    turn: how many converge, and their times.
    """
    import fitting.identification as ident

    cap = ident._FINAL_FIT_NFEV
    rng = np.random.default_rng(99)
    data = [measure(random_truth(rng), False, 50_000 + i) for i in range(n)]
    identify(data[0], mass=MASS, stiffness=K, robust=True, intervals="wald")  # warm-up
    times: dict[int, list[float]] = {200: [], cap: []}
    converged = {200: 0, cap: 0}
    try:
        for m in data:
            for limit in (200, cap):
                ident._FINAL_FIT_NFEV = limit
                t0 = time.perf_counter()
                r = identify(m, mass=MASS, stiffness=K, robust=True, intervals="wald")
                times[limit].append(time.perf_counter() - t0)
                converged[limit] += r.converged
    finally:
        ident._FINAL_FIT_NFEV = cap
    print(f"robust fits, {n} random magnitude-only truths, Wald intervals, one process")
    for limit in (200, cap):
        t = np.array(times[limit])
        print(
            f"  cap {limit:5d}: {converged[limit]} of {n} converged; median "
            f"{np.median(t) * 1e3:.1f} ms, max {t.max():.3f} s, total {t.sum():.2f} s"
        )


def calibration(n: int, draws: int = 100) -> None:
    """Thresholds calibrated by a parametric bootstrap at the solution: what they cost and give.

    Soft truth, magnitude-only, the replicates of the full run. For each, data
    are simulated ``draws`` times from the reported solution nearest the truth
    (its estimated noise level); each is fitted locally from that solution,
    freely and with one parameter held at the solution's value (two starts), and
    the 95 % quantile of the rises is that parameter's threshold. The profile
    is then traced with it; an end the identification leaves open stays open.
    """
    truth = FIXED_TRUTHS["soft"]
    tv = truth.dimensionless()
    names = list(DIMENSIONLESS_NAMES)
    counts = {k: [0, 0, 0, 0] for k in names}  # narrow and covered: default, calibrated
    thresholds: list[FloatArray] = []
    extra: list[float] = []
    for j in range(n):
        m = measure(truth, False, 20_000 + j)
        r = identify(m, mass=MASS, stiffness=K)
        est = nearest(r, tv)
        pr = _problem_of(m, r)
        vals = {k: est[k].value for k in names}
        u = pr.to_internal(vals)
        t0 = time.perf_counter()
        h = np.abs(transmissibility(SuspensionParameters(**vals), F))
        rng = np.random.default_rng(j)
        rises = np.zeros((draws, len(names)))
        for b in range(draws):
            mb = Measurement.from_arrays(
                F, magnitude=h * np.exp(rng.normal(0.0, r.statistics["noise_sd"], F.size))
            )
            pb = _problem_of(mb, r)
            budget = Budget(10**8, 600.0)
            uf, cf, _ = batched_levenberg_marquardt(pb, u[None, :], budget, max_iter=200)
            starts = np.vstack([np.repeat(u[None, :], 5, axis=0), np.repeat(uf, 5, axis=0)])
            mask = np.vstack([np.eye(5, dtype=bool)] * 2)
            starts[mask] = np.tile(u, 2)
            _, cc, _ = batched_levenberg_marquardt(
                pb, starts, budget, fixed_mask=mask, max_iter=200
            )
            held = np.minimum(cc[:5], cc[5:])
            rises[b] = np.maximum(held - min(float(cf[0]), float(held.min())), 0.0)
        q = np.quantile(rises, 0.95, axis=0)
        thresholds.append(q)
        cost = float(pr.cost(u[None, :])[0])
        curv = curvature(pr, u)
        for i, k in enumerate(names):
            iv = profile_intervals(
                pr, u, cost, curv, Budget(10**8, 600.0), threshold=float(q[i])
            ).intervals[i]
            old = est[k].ci95
            new = (None if old[0] is None else iv[0], None if old[1] is None else iv[1])
            for slot, (lo, hi) in ((0, old), (2, new)):
                if lo is not None and hi is not None and hi - lo < est[k].value:
                    counts[k][slot] += 1
                    counts[k][slot + 1] += lo <= tv[k] <= hi
        extra.append(time.perf_counter() - t0)
    t = np.array(thresholds)
    print(f"soft truth, magnitude-only, {n} replicates, {draws} bootstrap draws each")
    print(f"  extra time per identification: median {np.median(extra):.2f} s")
    for i, k in enumerate(names):
        a, b, c, d = counts[k]
        print(
            f"  {k:6s} threshold {t[:, i].min():.2f}-{t[:, i].max():.2f} "
            f"(median {np.median(t[:, i]):.2f}); finite and narrow: default {a} "
            f"({b / max(a, 1) * 100:.0f}% cover), calibrated {c} ({d / max(c, 1) * 100:.0f}% cover)"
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
    ap.add_argument(
        "--calibration",
        type=int,
        default=0,
        help="only the bootstrap-calibrated thresholds at the soft truth, on N replicates",
    )
    ap.add_argument(
        "--bound-test-cost",
        type=int,
        default=0,
        help="only the cost of the bound-set end test, on N random truths",
    )
    ap.add_argument(
        "--polish-cost",
        type=int,
        default=0,
        help="only the cost of the final polish (compiled against lmfit), on N random truths",
    )
    ap.add_argument(
        "--robust-cap",
        type=int,
        default=0,
        help="only robust fits against the final fit's cap of evaluations, on N random truths",
    )
    ap.add_argument(
        "--points", action="store_true", help="only the table of time and memory against points"
    )
    ap.add_argument("--points-one", nargs=4, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.points_one:
        n, kind, path, reps = args.points_one
        points_one(int(n), kind == "c", path == "every", int(reps))
        return
    if args.points:
        points()
        return
    if args.bound_test_cost:
        bound_test_cost(args.bound_test_cost)
        return
    if args.polish_cost:
        polish_cost(args.polish_cost)
        return
    if args.robust_cap:
        robust_cap(args.robust_cap)
        return
    if args.calibration:
        calibration(args.calibration)
        return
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
