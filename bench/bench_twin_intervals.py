"""Whether twins report one beta1 interval: each twin pair's beta1 ends compared.

Usage: python bench/bench_twin_intervals.py [--truths 40]

The random truths of ``bench_fitting.py --speed`` (seed 99, measurements seeded
50 000 + i), magnitude-only and complex, default options. For every result
whose alternatives hold the twin, beta1's ``ci95`` ends of the two sets are
compared: once as reported (``fitting.twin_intervals`` shares them), once with
the sharing left out (each twin's own profile, as before it), in the same run.
An end pair "differs" where one is open and the other not, or where they are
more than 1 % apart.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from typing import Any

import numpy as np
from bench_fitting import MASS, K, measure, random_truth

from fitting import FitResult, identify
from fitting import identification as ident


def _apart(a: float | None, b: float | None) -> float:
    """Relative distance of two interval ends (inf where one only is open)."""
    if a is None or b is None:
        return 0.0 if a is b else float("inf")
    return abs(a - b) / abs(a)


def _pair_gap(r: FitResult) -> float | None:
    """The larger relative gap of beta1's ends between the reported set and its twin."""
    twin = next((a for a in r.alternatives if a.reason.startswith("twin")), None)
    if twin is None:
        return None
    own, other = r.parameters["beta1"].ci95, twin.parameters["beta1"].ci95
    return max(_apart(own[0], other[0]), _apart(own[1], other[1]))


def _gaps(n: int, share: Callable[..., Any]) -> list[tuple[str, int, float]]:
    rng = np.random.default_rng(99)
    truths = [random_truth(rng) for _ in range(n)]
    ident.share_twin_intervals = share
    out = []
    for complex_data in (False, True):
        for i, t in enumerate(truths):
            gap = _pair_gap(identify(measure(t, complex_data, 50_000 + i), mass=MASS, stiffness=K))
            if gap is not None:
                out.append(("complex" if complex_data else "magnitude-only", i, gap))
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--truths", type=int, default=40)
    n = ap.parse_args().truths
    shared = ident.share_twin_intervals
    for label, share in (
        ("each twin's own profile", lambda problem, profiled: profiled),
        ("shared (as reported)", shared),
    ):
        gaps = _gaps(n, share)
        apart = [(kind, i, g) for kind, i, g in gaps if g > 0.01]
        print(f"{label}: {len(gaps)} twin pairs, beta1 ends more than 1 % apart in {len(apart)}")
        for kind, i, g in apart:
            print(f"  {kind:14s} truth {i:3d}: {'one open' if g == float('inf') else f'{g:.2f}'}")
    ident.share_twin_intervals = shared


if __name__ == "__main__":
    main()
