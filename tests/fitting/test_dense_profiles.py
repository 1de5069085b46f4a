"""Dense measurements: ends polished on every point, and the intervals of every point."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import fitting.dense_profiles as dense
from fitting import FitOptions, Measurement, binning, identify
from fitting.problem import Problem
from fitting.profile_ends import polish_ends
from fitting.search import Budget, batched_levenberg_marquardt
from fitting.uncertainty import CHI2_95
from model import DIMENSIONLESS_NAMES, SuspensionParameters, transmissibility

MASS, K = 9600.0, 1.2e6


def _measurement(n: int, complex_data: bool, seed: int = 3) -> Measurement:
    f = np.geomspace(0.1, 10.0, n)
    rng = np.random.default_rng(seed)
    h = transmissibility(SuspensionParameters(), f)
    mag = np.abs(h) * np.exp(rng.normal(0.0, 0.01, n))
    phase = np.angle(h) + rng.normal(0.0, np.radians(0.5), n) if complex_data else None
    return Measurement.from_arrays(f, magnitude=mag, phase_rad=phase)


def _problem(m: Measurement) -> tuple[Problem, np.ndarray, float]:
    """The weighted problem (noise 0.01 and 0.5 deg) and its optimum from the truth."""
    p = Problem(
        m, mass=MASS, stiffness=K, options=FitOptions(),
        noise_scale=0.01, phase_noise_scale=np.radians(0.5),
    )  # fmt: skip
    u0 = p.to_internal(SuspensionParameters().dimensionless())
    U, c, _ = batched_levenberg_marquardt(p, u0[None, :], Budget(10**6, 60), tol=1e-12)
    return p, U[0], float(c[0])


def test_a_polished_end_is_where_the_constrained_minimum_has_risen_by_the_threshold() -> None:
    p, u, best = _problem(_measurement(3000, True))
    se = np.sqrt(np.diag(np.linalg.inv(_information(p, u))))
    chains = [(i, s) for i in range(p.n_free) for s in (-1, 1)]
    starts = np.array([u + s * 1.9 * se[i] * np.eye(p.n_free)[i] for i, s in chains])
    ends = polish_ends(p, u, chains, starts, best + CHI2_95, Budget(10**6, 60))
    assert all(e is not None for e in ends)
    # independent check: the held coordinate at the end, the others re-fitted by the
    # search's own least squares from the optimum
    E = np.array(ends)
    mask = np.zeros(E.shape, dtype=bool)
    mask[np.arange(len(chains)), [i for i, _ in chains]] = True
    U0 = np.where(mask, E, u[None, :])
    _, cost, conv = batched_levenberg_marquardt(
        p, U0, Budget(10**7, 60), fixed_mask=mask, max_iter=400, tol=1e-12
    )
    assert conv.all()
    np.testing.assert_allclose(cost - best, CHI2_95, atol=0.02)
    for (i, side), e in zip(chains, E, strict=True):
        assert side * (e[i] - u[i]) > 0


def _information(p: Problem, u: np.ndarray) -> np.ndarray:
    _, J = p.residuals_and_jacobian(u[None, :])
    return np.asarray(J[0].T @ J[0])


def _intervals(m: Measurement) -> list[tuple[float, float]]:
    r = identify(m, mass=MASS, stiffness=K)
    ends = [r.parameters[n].ci95 for n in DIMENSIONLESS_NAMES]
    assert all(lo is not None and hi is not None for lo, hi in ends)
    return [(float(lo), float(hi)) for lo, hi in ends]  # type: ignore[arg-type]


@pytest.mark.parametrize("complex_data", [False, True])
def test_dense_data_give_the_intervals_of_profiling_every_point(
    complex_data: bool, monkeypatch: pytest.MonkeyPatch
) -> None:
    m = _measurement(5000, complex_data)
    outcomes: list[object] = []
    traced_on_bins = dense._binned_then_polished

    def recorded(*args: Any, **kwargs: Any) -> Any:
        outcomes.append(traced_on_bins(*args, **kwargs))
        return outcomes[-1]

    monkeypatch.setattr(dense, "_binned_then_polished", recorded)
    fast = _intervals(m)
    # the bins served: every profile polished, none traced on every point
    assert outcomes and all(o is not None for o in outcomes)
    monkeypatch.setattr(binning, "BIN_ABOVE", 10**9)
    every = _intervals(m)
    for (lo_f, hi_f), (lo_e, hi_e) in zip(fast, every, strict=True):
        for a, b in ((lo_f, lo_e), (hi_f, hi_e)):
            assert (a is None) == (b is None)
            if a is not None and b is not None:
                # the traced ends are interpolated within a quarter of the threshold; the
                # polished ones are exact
                assert a == pytest.approx(b, rel=0.01)


def test_where_every_polish_gives_up_each_end_is_traced_on_every_point(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    m = _measurement(5000, False)
    monkeypatch.setattr(dense, "polish_ends", lambda *a, **k: [None] * len(a[2]))
    fallback = _intervals(m)
    monkeypatch.setattr(binning, "BIN_ABOVE", 10**9)
    # the same intervals as with no bins at all (whose search ends a hair apart)
    every = _intervals(m)
    assert [e for end in fallback for e in end] == pytest.approx(
        [e for end in every for e in end], rel=1e-5
    )


def test_an_end_whose_polish_gives_up_alone_is_traced_on_every_point_alone(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    m = _measurement(5000, False)
    polished = dense.polish_ends
    lost = (0, -1)  # alpha's low end: its polish gives up, from every start

    def one_given_up(problem: Problem, u: np.ndarray, chains: list[tuple[int, int]],
                     *args: Any) -> list[np.ndarray | None]:  # fmt: skip
        ends = polished(problem, u, chains, *args)
        return [None if c == lost else e for c, e in zip(chains, ends, strict=True)]

    traced: list[object] = []
    profile = dense.ProfileLikelihood

    def recorded(*args: Any, **kwargs: Any) -> Any:
        traced.append(profile(*args, **kwargs))
        return traced[-1]

    monkeypatch.setattr(dense, "polish_ends", one_given_up)
    monkeypatch.setattr(dense, "ProfileLikelihood", recorded)
    fast = _intervals(m)
    # per solution profiled: the bins' trace, then one on every point of that end alone
    every_point = [t for t in traced if t.problem.n_points == m.frequency_hz.size]  # type: ignore[attr-defined]
    assert every_point
    for t in every_point:
        assert [t.chains[c] for c, pts in enumerate(t.trace) if len(pts) > 1] == [lost]  # type: ignore[attr-defined]
    monkeypatch.setattr(binning, "BIN_ABOVE", 10**9)
    every = _intervals(m)
    assert [e for end in fast for e in end] == pytest.approx(
        [e for end in every for e in end], rel=0.01
    )
    # that end is the one of profiling every point (the same chain, the same fits)
    assert fast[0][0] == pytest.approx(every[0][0], rel=1e-5)


def test_an_end_whose_first_polish_gives_up_is_polished_from_the_valley_floor(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    m = _measurement(5000, False)
    polished = dense.polish_ends
    lost = (0, -1)
    calls: list[list[tuple[int, int]]] = []

    def first_gives_up(problem: Problem, u: np.ndarray, chains: list[tuple[int, int]],
                       starts: np.ndarray, *args: Any) -> list[np.ndarray | None]:  # fmt: skip
        calls.append(list(chains))
        ends = polished(problem, u, chains, starts, *args)
        if len(calls) % 2 == 1:  # each profile's first call: every closed end
            return [None if c == lost else e for c, e in zip(chains, ends, strict=True)]
        return ends

    traced: list[str] = []
    every_point, alone = dense.profile_every_point, dense._traced_here

    def whole(*args: Any, **kwargs: Any) -> Any:
        traced.append("whole")
        return every_point(*args, **kwargs)

    def each(*args: Any) -> Any:
        if args[6]:  # the chains to trace
            traced.append("alone")
        return alone(*args)

    monkeypatch.setattr(dense, "polish_ends", first_gives_up)
    monkeypatch.setattr(dense, "_traced_here", each)
    monkeypatch.setattr(dense, "profile_every_point", whole)
    fast = _intervals(m)
    assert calls and all(c == [lost] for c in calls[1::2])  # retried alone, from the floor
    assert not traced  # and settled there: nothing traced on every point
    monkeypatch.setattr(binning, "BIN_ABOVE", 10**9)
    every = _intervals(m)
    assert [e for end in fast for e in end] == pytest.approx(
        [e for end in every for e in end], rel=0.01
    )


def _meeting(monkeypatch: pytest.MonkeyPatch, better: np.ndarray) -> list[str]:
    """The bins' traces meet ``better``; every point's profile is recorded, not run."""
    traced = dense.ProfileLikelihood.trace_all

    def meets(self: dense.ProfileLikelihood, chains: Any = None) -> None:
        traced(self, chains)
        self.better = better.copy()

    ran: list[str] = []

    def every_point(*args: Any, **kwargs: Any) -> dense.ProfileOutcome:
        ran.append("every point")
        return dense.ProfileOutcome(intervals=[], better_point=None)

    monkeypatch.setattr(dense.ProfileLikelihood, "trace_all", meets)
    monkeypatch.setattr(dense, "profile_every_point", every_point)
    return ran


def test_a_better_point_the_bins_meet_goes_to_the_caller_where_every_point_agrees(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    p, u, best = _problem(_measurement(5000, False))
    v = u.copy()
    v[2] += 0.05  # beta2 off the optimum, the others not refitted: a worse "solution"
    cost_v = float(p.cost(v[None, :])[0])
    assert cost_v > best + 1.0
    ran = _meeting(monkeypatch, u)
    out = dense.profile_intervals(
        p, v, cost_v, dense.curvature(p, v), Budget(10**7, 60), reprofile_if_better=True
    )
    assert not ran  # no profile of every point
    assert out.better_point is not None
    assert p.cost(out.better_point[None, :])[0] == pytest.approx(best, abs=1e-3)
    # the caller's second profile does not move again: every point is profiled instead
    dense.profile_intervals(p, v, cost_v, dense.curvature(p, v), Budget(10**7, 60))
    assert ran == ["every point"]


def test_a_better_point_of_the_bins_alone_leaves_every_point_to_be_profiled(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    p, u, best = _problem(_measurement(5000, False))
    v = u.copy()
    v[2] += 0.05
    ran = _meeting(monkeypatch, v)  # no better than the optimum on every point
    dense.profile_intervals(
        p, u, best, dense.curvature(p, u), Budget(10**7, 60), reprofile_if_better=True
    )
    assert ran == ["every point"]
