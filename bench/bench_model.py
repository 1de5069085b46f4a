"""Speed of the model against the obvious implementation, in one run.

Usage: python bench/bench_model.py   (or: make bench)

Baseline ("obvious implementation"): a direct complex solve of eq. (5) per
frequency with numpy.linalg.solve in a Python loop; also a batched
numpy.linalg.solve over stacked 3x3 systems, the best a direct solve can do.
"""

from __future__ import annotations

import os
import platform
import time
import timeit
from collections.abc import Callable

import numpy as np

from model import ParameterArrays, SuspensionParameters, transmissibility, unwrapped_phase


def cpu_name() -> str:
    """The processor's model name, from /proc/cpuinfo where there is one."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown processor"


def best_of(fn: Callable[[], object], repeat: int = 7) -> float:
    """Best wall time of ``repeat`` calls [s]."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def direct_loop(p: SuspensionParameters, f: np.ndarray) -> np.ndarray:
    d = p.to_dimensional()
    out = np.empty(f.size, dtype=complex)
    rhs = np.zeros(3, dtype=complex)
    for i, fi in enumerate(f):
        w = 2 * np.pi * fi
        g = d.k_aux + 1j * w * d.c1
        a = np.array(
            [
                [d.k + d.k1 - d.mass * w * w, -d.k, -d.k1],
                [-d.k, d.k + g, -g],
                [-d.k1, -g, d.k1 + g + d.k2 + 1j * w * d.c2],
            ]
        )
        rhs[2] = d.k2 + 1j * w * d.c2
        out[i] = np.linalg.solve(a, rhs)[0]
    return out


def direct_batched(p: SuspensionParameters, f: np.ndarray) -> np.ndarray:
    d = p.to_dimensional()
    w = 2 * np.pi * f
    g = d.k_aux + 1j * w * d.c1
    a = np.zeros((f.size, 3, 3), dtype=complex)
    a[:, 0, 0] = d.k + d.k1 - d.mass * w * w
    a[:, 0, 1] = a[:, 1, 0] = -d.k
    a[:, 0, 2] = a[:, 2, 0] = -d.k1
    a[:, 1, 1] = d.k + g
    a[:, 1, 2] = a[:, 2, 1] = -g
    a[:, 2, 2] = d.k1 + g + d.k2 + 1j * w * d.c2
    rhs = np.zeros((f.size, 3, 1), dtype=complex)
    rhs[:, 2, 0] = d.k2 + 1j * w * d.c2
    return np.linalg.solve(a, rhs)[:, 0, 0]


def main() -> None:
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, {cpu_name()}")
    print(f"python {platform.python_version()}, numpy {np.__version__}")
    p = SuspensionParameters()

    f = np.geomspace(0.01, 100.0, 1_000_000)
    t_ours = best_of(lambda: transmissibility(p, f))
    t_batched = best_of(lambda: direct_batched(p, f), repeat=3)
    f_loop = f[:: f.size // 20_000]
    t_loop = best_of(lambda: direct_loop(p, f_loop), repeat=2) * f.size / f_loop.size
    err = np.max(np.abs(transmissibility(p, f_loop) - direct_batched(p, f_loop)))
    print("\n1e6 frequencies, one parameter set (target <= 30 ms)")
    print(f"  transmissibility           {t_ours * 1e3:9.2f} ms")
    print(
        f"  batched linalg.solve       {t_batched * 1e3:9.2f} ms   ratio {t_batched / t_ours:7.1f}x"
    )
    print(
        f"  per-frequency solve loop   {t_loop * 1e3:9.0f} ms   ratio {t_loop / t_ours:7.0f}x"
        f"   (timed on {f_loop.size} points, scaled)"
    )
    print(f"  max |difference| vs direct solve: {err:.1e}")

    rng = np.random.default_rng(0)
    n = 10_000
    batch = ParameterArrays.from_base(
        alpha=np.exp(rng.uniform(np.log(0.05), np.log(20), (n, 1))),
        beta1=np.exp(rng.uniform(np.log(0.001), np.log(5), (n, 1))),
        beta2=np.exp(rng.uniform(np.log(0.1), np.log(100), (n, 1))),
        xi1=np.exp(rng.uniform(np.log(0.001), np.log(5), (n, 1))),
        xi2=np.exp(rng.uniform(np.log(0.001), np.log(5), (n, 1))),
    )
    f200 = np.geomspace(0.1, 10.0, 200)
    t_batch = best_of(lambda: transmissibility(batch, f200))
    sets = [batch.item((i, 0)) for i in range(50)]
    t_sets = best_of(lambda: [direct_batched(s, f200) for s in sets], repeat=3) * n / len(sets)
    print("\n1e4 parameter sets x 200 frequencies in one call (target <= 100 ms)")
    print(f"  transmissibility(ParameterArrays)  {t_batch * 1e3:9.2f} ms")
    print(
        f"  batched solve per set              {t_sets * 1e3:9.0f} ms"
        f"   ratio {t_sets / t_batch:7.0f}x"
        f"   (timed on {len(sets)} sets, scaled)"
    )

    # the request-sized case of the service: one set, 200 frequencies
    p = SuspensionParameters()
    one_set = ParameterArrays.from_sets([p])  # the same set, through the broadcasting path
    t_one = best_per_call(lambda: transmissibility(p, f200))
    t_broadcast = best_per_call(lambda: transmissibility(one_set, f200))
    h = transmissibility(p, f200)
    same = np.array_equal(h, transmissibility(one_set, f200)[0])
    t_unwrap = best_per_call(lambda: unwrapped_phase(h))
    t_np_unwrap = best_per_call(lambda: np.unwrap(np.angle(h)))
    print("\none parameter set x 200 frequencies (a predict request)")
    print(
        f"  transmissibility(SuspensionParameters) {t_one * 1e6:7.1f} us"
        f"   as a 1-set ParameterArrays {t_broadcast * 1e6:7.1f} us   bit-identical: {same}"
    )
    print(
        f"  unwrapped_phase                        {t_unwrap * 1e6:7.1f} us"
        f"   numpy.unwrap(numpy.angle(h)) {t_np_unwrap * 1e6:7.1f} us"
    )


def best_per_call(fn: Callable[[], object], number: int = 2000) -> float:
    """Best mean time of one call over 5 runs of ``number`` calls [s]."""
    return min(timeit.repeat(fn, number=number, repeat=5)) / number


if __name__ == "__main__":
    main()
