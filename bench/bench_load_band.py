"""The 95 % band of a load-case fit's curve at a new load: does it hold the truth?

Usage: python bench/bench_load_band.py [--campaigns 200] [--seed 0]
       (make bench runs it with the defaults)

Random campaigns as in ``bench_load_cases.py`` (truths log-uniform in the box
there, 3 cases at gauge pressures uniform in 2-6 bar, masses from one effective
area, 1 % magnitude and 0.5 deg phase noise, complex data), fitted with Wald
intervals. At two new loads, 3.5 bar (inside the measured pressures) and 7 bar
(beyond them), the band of ``fitting.load_case_band.curve_band`` (delta method)
is compared with the true curve at 40 log-spaced frequencies 0.1-10 Hz: the
share of (campaign, frequency) pairs where the truth lies inside, for ln|H| and
for the phase, the lowest share at any one frequency, and the binomial 95 %
half-width of a share over the campaigns.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
from bench_load_cases import AREA, _case, _random_constants

from fitting.load_case_band import Z95, curve_band
from fitting.load_cases import G, identify_load_cases
from model import transmissibility
from model.load_constants import parameters_at_load

FQ = np.geomspace(0.1, 10.0, 40)
NEW_LOADS = {"3.5 bar (inside)": 3.5e5, "7 bar (beyond)": 7e5}


def _hits(result, truth, gauge_pa):  # type: ignore[no-untyped-def]
    load = {"mass": gauge_pa * AREA / G, "gauge_pressure_pa": gauge_pa}
    true = transmissibility(parameters_at_load(truth, **load), FQ)
    fitted = transmissibility(parameters_at_load(result.values(), **load), FQ)
    sd_mod, sd_arg = curve_band(result.values(), result.log_covariance(), frequency_hz=FQ, **load)
    error = np.log(true / fitted)
    return np.abs(error.real) <= Z95 * sd_mod, np.abs(error.imag) <= Z95 * sd_arg


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--campaigns", type=int, default=200)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    hits: dict[str, list[tuple[np.ndarray, np.ndarray]]] = {k: [] for k in NEW_LOADS}
    t0 = time.perf_counter()
    for i in range(args.campaigns):
        truth = _random_constants(rng)
        pressures = rng.uniform(2e5, 6e5, 3)
        cases = [_case(truth, p, rng, complex_data=True) for p in pressures]
        result = identify_load_cases(cases, intervals="wald", seed=i)
        for label, gauge_pa in NEW_LOADS.items():
            hits[label].append(_hits(result, truth, gauge_pa))
    n = args.campaigns
    half = 1.96 * math.sqrt(0.95 * 0.05 / n)
    print(f"## band coverage at a new load ({n} campaigns, 40 frequencies each, "
          f"binomial 95 % half-width of one frequency's share {100 * half:.1f} %)")  # fmt: skip
    heads = ("ln|H| all", "ln|H| min", "phase all", "phase min")
    print(f"{'new load':20} " + " ".join(f"{h:>10}" for h in heads))
    for label, rows in hits.items():
        mod = np.array([r[0] for r in rows])
        arg = np.array([r[1] for r in rows])
        print(f"{label:20} {100 * mod.mean():9.1f}% {100 * mod.mean(0).min():9.1f}% "
              f"{100 * arg.mean():9.1f}% {100 * arg.mean(0).min():9.1f}%")  # fmt: skip
    print(f"elapsed {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
