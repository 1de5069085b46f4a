"""Load-case benchmarks: identifiability against pressure spread, random campaigns, a baseline.

Usage: python bench/bench_load_cases.py [--campaigns 200] [--seed 0]
       (make bench runs it with the defaults)
       python bench/bench_load_cases.py --speed 60   (only the speed, item 5)

1. Identifiability: the Cramer-Rao relative standard deviation of each constant
   (the inverse Fisher information in log-constants, 1 % magnitude and 0.5 deg
   phase noise, 200 log-spaced points 0.1-10 Hz) for the nominal suspension
   (k = 1.2e6 N/m, m = 9600 kg at 4 bar) measured at 4 bar and at a second
   pressure, for a third case, and magnitude-only; with the ratio of the
   smallest to the largest singular value of the Jacobian (unit weights).
2. The twin: 150 local fits of noise-free cases at 4.0 and 2.5 bar from starts
   uniform in the log-box of the default bounds; how many reach zero residual,
   and how many of those the truth.
3. Random campaigns (``--campaigns`` each, complex and magnitude-only): truths
   log-uniform in alpha [0.2, 5], beta1 [0.02, 0.5], beta2 [1, 20], xi1 and xi2
   [0.05, 1] at 4 bar (k = 1.2e6 N/m, m = 9600 kg) turned into constants; 2 or
   3 cases at gauge pressures uniform in 2-6 bar, masses from one effective area
   (m = p_g A_ef / g); noise as above, not given to the fit. Reported: the share
   whose optimum is at least as good as the truth (chi-square, relative 1e-6),
   the coverage of the 95 % intervals of each constant and of each case's k
   with the binomial 95 % half-width, the share where the reported case
   parameters are nearer the truth than its twin, and the median and p90 time.
4. Baseline in the same run, on the same campaigns: one ``lmfit.Minimizer``
   (leastsq, numerical Jacobian) over the cases' concatenated residuals in
   log-constants from the nominal constants, what lmfit users are told to
   write for a shared-parameter fit: its success share and time.
5. ``--speed N``: N three-case campaigns (as in 3), complex and magnitude-only,
   each fitted with Wald intervals, with profile intervals and by the baseline
   in turn; the median and p90 times and each median over the baseline's.
"""

from __future__ import annotations

import argparse
import math
import platform
import statistics
import sys
import time

import lmfit
import numpy as np

from fitting import Measurement
from fitting.load_case_problem import JointProblem
from fitting.load_cases import G, LoadCase, identify_load_cases
from model import SuspensionParameters, transmissibility, twin
from model.load_constants import CONSTANT_NAMES, constants_from_parameters, parameters_at_load
from service.load_case_example import nominal_constants

F = np.geomspace(0.1, 10.0, 200)
NOISE, PHASE_NOISE = 0.01, math.radians(0.5)
BOX = {"alpha": (0.2, 5.0), "beta1": (0.02, 0.5), "beta2": (1.0, 20.0),
       "xi1": (0.05, 1.0), "xi2": (0.05, 1.0)}  # fmt: skip
P_REF, M_REF = 4e5, 9600.0
AREA = M_REF * G / P_REF


def _case(constants, gauge_pa, rng, *, complex_data, noise=True):  # type: ignore[no-untyped-def]
    mass = gauge_pa * AREA / G
    h = transmissibility(parameters_at_load(constants, mass=mass, gauge_pressure_pa=gauge_pa), F)
    mag = np.abs(h) * (np.exp(NOISE * rng.standard_normal(F.size)) if noise else 1.0)
    phase = np.angle(h) + (PHASE_NOISE * rng.standard_normal(F.size) if noise else 0.0)
    m = Measurement.from_arrays(F, magnitude=mag, phase_rad=phase if complex_data else None)
    return LoadCase(m, mass, gauge_pa, f"{gauge_pa / 1e5:.2f} bar")


def identifiability() -> None:
    nominal = nominal_constants()
    theta = np.log([getattr(nominal, n) for n in CONSTANT_NAMES])
    rng = np.random.default_rng(0)
    print("## identifiability (Cramer-Rao relative sd of each constant; 1 % / 0.5 deg noise)")
    print(
        "cases [bar]        data       sv ratio   "
        + " ".join(f"{n[:14]:>14}" for n in CONSTANT_NAMES)
    )
    for bars in ([4.0, 3.5], [4.0, 3.0], [4.0, 2.5], [4.0, 2.0], [4.0, 3.0, 2.0], [6.0, 2.0]):
        for complex_data in (True, False):
            cases = [_case(nominal, b * 1e5, rng, complex_data=complex_data, noise=False)
                     for b in bars]  # fmt: skip
            J = JointProblem(cases, 101325.0, weighting=False).jacobian(theta)
            s = np.linalg.svd(J, compute_uv=False)
            crb = np.sqrt(np.diag(np.linalg.inv(J.T @ J))) * NOISE
            label = "complex" if complex_data else "magnitude"
            print(f"{bars!s:18} {label:10} {s[-1] / s[0]:9.4f}   "
                  + " ".join(f"{100 * c:13.2f}%" for c in crb))  # fmt: skip


def twin_check(starts: int = 150) -> None:
    """Local fits from starts uniform in the log-box: do any end at the twin?"""
    from scipy.optimize import least_squares

    from fitting.load_cases import CONSTANT_BOUNDS

    nominal = nominal_constants()
    rng = np.random.default_rng(0)
    cases = [_case(nominal, p, rng, complex_data=True, noise=False) for p in (4e5, 2.5e5)]
    joint = JointProblem(cases, 101325.0, weighting=False)
    lo = np.log([CONSTANT_BOUNDS[n][0] for n in CONSTANT_NAMES])
    hi = np.log([CONSTANT_BOUNDS[n][1] for n in CONSTANT_NAMES])
    truth = np.log([getattr(nominal, n) for n in CONSTANT_NAMES])
    zero = at_truth = 0
    for _ in range(starts):
        fit = least_squares(
            joint.residuals, lo + rng.random(6) * (hi - lo), jac=joint.jacobian,
            bounds=(lo, hi), method="trf", x_scale="jac", xtol=1e-15, ftol=1e-15,
            gtol=1e-15, max_nfev=2000,
        )  # fmt: skip
        if 2 * fit.cost < 1e-18:
            zero += 1
            at_truth += bool(np.max(np.abs(fit.x - truth)) < 1e-6)
    print(f"\n## the twin, noise-free cases at 4.0 and 2.5 bar: of {starts} local fits")
    print(f"from uniform starts, {zero} reached zero residual, {at_truth} of them at the truth")


def _random_constants(rng):  # type: ignore[no-untyped-def]
    values = {n: math.exp(rng.uniform(math.log(lo), math.log(hi))) for n, (lo, hi) in BOX.items()}
    params = SuspensionParameters(**values, mass=M_REF, stiffness=1.2e6)
    return constants_from_parameters(params, gauge_pressure_pa=P_REF)


def _baseline(cases, joint):  # type: ignore[no-untyped-def]
    nominal = nominal_constants()
    params = lmfit.Parameters()
    for n in CONSTANT_NAMES:
        params.add(n, value=math.log(getattr(nominal, n)))

    def residual(p):  # type: ignore[no-untyped-def]
        return joint.residuals(np.array([p[n].value for n in CONSTANT_NAMES]))

    try:
        out = lmfit.minimize(residual, params, method="leastsq")
    except ValueError:  # lmfit refuses NaN residuals: the model overflowed on its path
        return None
    return np.array([out.params[n].value for n in CONSTANT_NAMES])


def _covers(ci, truth: float) -> bool:  # type: ignore[no-untyped-def]
    """Whether the interval holds the truth; an open end (None) reaches the bound."""
    lo, hi = ci
    return (lo is None or lo <= truth) and (hi is None or truth <= hi)


def campaigns(n: int, seed: int) -> None:
    for complex_data in (True, False):
        rng = np.random.default_rng(seed)
        label = "complex" if complex_data else "magnitude-only"
        ok = base_ok = nearer = 0
        covered = {name: 0 for name in (*CONSTANT_NAMES, "k of each case")}
        k_total, times, base_times, open_ends = 0, [], [], 0
        by_size: dict[str, list[float]] = {"profile 3": [], "wald 2": [], "wald 3": []}
        for _ in range(n):
            truth = _random_constants(rng)
            pressures = rng.uniform(2e5, 6e5, size=int(rng.integers(2, 4)))
            cases = [_case(truth, p, rng, complex_data=complex_data) for p in pressures]
            joint = JointProblem(cases, 101325.0, weighting=True)
            theta_true = np.log([getattr(truth, c) for c in CONSTANT_NAMES])
            cost_true = float(np.sum(joint.residuals(theta_true) ** 2))
            t0 = time.perf_counter()
            result = identify_load_cases(cases)
            times.append(time.perf_counter() - t0)
            if len(cases) == 3:
                by_size["profile 3"].append(times[-1])
            t0 = time.perf_counter()
            identify_load_cases(cases, intervals="wald")
            by_size[f"wald {len(cases)}"].append(time.perf_counter() - t0)
            theta = np.log([result.constants[c].value for c in CONSTANT_NAMES])
            open_ends += sum(None in result.constants[c].ci95 for c in CONSTANT_NAMES)
            ok += float(np.sum(joint.residuals(theta) ** 2)) <= cost_true * (1 + 1e-6)
            for name in CONSTANT_NAMES:
                covered[name] += _covers(result.constants[name].ci95, getattr(truth, name))
            for c, case in enumerate(cases):
                true_k = parameters_at_load(
                    truth, mass=case.mass, gauge_pressure_pa=case.gauge_pressure_pa
                ).stiffness
                covered["k of each case"] += _covers(result.cases[c]["stiffness"]["ci95"], true_k)
                k_total += 1
            first = parameters_at_load(
                truth, mass=cases[0].mass, gauge_pressure_pa=cases[0].gauge_pressure_pa
            )
            got = result.cases[0]["parameters"]["beta2"]["value"]
            nearer += abs(math.log(got / first.beta2)) <= abs(math.log(got / twin(first).beta2))
            t0 = time.perf_counter()
            base = _baseline(cases, joint)
            base_times.append(time.perf_counter() - t0)
            if base is not None:
                base_ok += float(np.sum(joint.residuals(base) ** 2)) <= cost_true * (1 + 1e-6)
        half = 100 * 1.96 * math.sqrt(0.95 * 0.05 / n)
        print(f"\n## random campaigns, {label}: {n} campaigns of 2-3 cases")
        print(f"optimum at least as good as the truth: {100 * ok / n:.1f}%   "
              f"baseline (lmfit leastsq from nominal): {100 * base_ok / n:.1f}%")  # fmt: skip
        for name, hits in covered.items():
            total = k_total if name.startswith("k of") else n
            width = 100 * 1.96 * math.sqrt(0.95 * 0.05 / total)
            print(f"  coverage {name:30} {100 * hits / total:6.2f}%  (n = {total}, +-{width:.2f})")
        print(f"  binomial 95% half-width at n={n}: +-{half:.2f} points")
        print(f"reported case parameters nearer the truth than its twin: {100 * nearer / n:.1f}%")
        print(f"constants with an open interval (not determined within the bounds): {open_ends}")
        p90 = statistics.quantiles(times, n=10)[-1]
        ours, theirs = 1e3 * statistics.median(times), 1e3 * statistics.median(base_times)
        print(f"time per campaign: median {ours:.0f} ms, p90 {1e3 * p90:.0f} ms; ", end="")
        print(f"baseline median {theirs:.0f} ms")
        for key, spent in by_size.items():
            if len(spent) < 2:
                continue
            kind, size = key.split()
            print(f"  {kind} intervals, {size} cases ({len(spent)} campaigns): median "
                  f"{1e3 * statistics.median(spent):.0f} ms, p90 "
                  f"{1e3 * statistics.quantiles(spent, n=10)[-1]:.0f} ms")  # fmt: skip


def speed(n: int, seed: int) -> None:
    """Three-case campaigns only: Wald, profile and the baseline in turn on each, so that
    a machine whose speed drifts during the run slows all three alike."""
    for complex_data in (True, False):
        rng = np.random.default_rng(seed)
        spent: dict[str, list[float]] = {"wald": [], "profile": [], "baseline": []}
        for _ in range(n):
            truth = _random_constants(rng)
            cases = [_case(truth, p, rng, complex_data=complex_data)
                     for p in rng.uniform(2e5, 6e5, size=3)]  # fmt: skip
            joint = JointProblem(cases, 101325.0, weighting=True)
            for kind in spent:
                t0 = time.perf_counter()
                if kind == "baseline":
                    _baseline(cases, joint)
                else:
                    identify_load_cases(cases, intervals=kind)  # type: ignore[arg-type]
                spent[kind].append(time.perf_counter() - t0)
        label = "complex" if complex_data else "magnitude-only"
        print(f"\n## speed, {label}: {n} three-case campaigns, each run in turn")
        base = statistics.median(spent["baseline"])
        for kind, times in spent.items():
            median, p90 = statistics.median(times), statistics.quantiles(times, n=10)[-1]
            print(
                f"  {kind:9} median {1e3 * median:7.1f} ms  p90 {1e3 * p90:7.1f} ms  "
                f"median over the baseline's {median / base:5.2f}"
            )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--campaigns", type=int, default=200)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--speed", type=int, default=0, metavar="N",
                        help="only the speed of N three-case campaigns")  # fmt: skip
    args = parser.parse_args()
    print(f"machine: {platform.machine()}, python {sys.version.split()[0]}, numpy {np.__version__}")
    if args.speed:
        identify_load_cases([_case(nominal_constants(), p, np.random.default_rng(0),
                                   complex_data=True) for p in (4e5, 2.5e5)])  # fmt: skip
        speed(args.speed, args.seed)
        return
    identifiability()
    twin_check()
    campaigns(args.campaigns, args.seed)


if __name__ == "__main__":
    main()
