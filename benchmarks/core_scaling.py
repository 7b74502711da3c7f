"""Issue 2 benchmark: the α = 2 cantilever at N = 10 … 10⁴ (10⁵ with --large).

Reports, per N, the build time (CasADi graph + IPOPT solver creation, first call), the
median solve time of repeated solves with the NLP reused, IPOPT iterations and the tip
error against the elliptic-integral reference.  Run: ``python benchmarks/core_scaling.py``.
"""
from __future__ import annotations

import argparse
import platform
import statistics
import time

import numpy as np

import rodopt
from rodopt.nlp.cache import clear_cache

TIP = np.array([0.839358279175, -0.493457480397])


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--large", action="store_true", help="also N = 100000")
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    scene = rodopt.Scene(rodopt.Rod(), rodopt.Clamp(), rodopt.Free(force=(0, -2.0, 0)))
    Ns = [10, 100, 1000, 10000] + ([100000] if args.large else [])
    print(f"# machine: {platform.processor() or platform.machine()}, python {platform.python_version()}")
    print("| N | build s | solve s (median) | iterations | tip error |")
    print("|---|---|---|---|---|")
    for N in Ns:
        clear_cache()
        t0 = time.perf_counter()
        first = rodopt.solve(scene, N=N)
        cold = time.perf_counter() - t0
        times = []
        for _ in range(args.repeat):
            r = rodopt.solve(scene, N=N)
            times.append(r.stats.solve_seconds)
        err = float(np.linalg.norm(first.tip[:2] - TIP))
        print(f"| {N} | {first.stats.build_seconds:.4f} | {statistics.median(times):.4f} | "
              f"{first.stats.iterations} | {err:.3e} |  (cold total {cold:.3f} s, {first.status})")


if __name__ == "__main__":
    main()
