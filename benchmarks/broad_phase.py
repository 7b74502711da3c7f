"""The self-contact broad phase's cost against N (issue 14): the k-d tree candidate
search of ``rodopt.solve.close_pairs`` on a plectoneme-like double helix of N+1 nodes,
against the all-pairs distance check it replaces.  Writes results/broad-phase.md.

Run: ``python benchmarks/broad_phase.py``.
"""
from __future__ import annotations

import platform
import statistics
import time
from pathlib import Path

import numpy as np

import rodopt as R
from rodopt.nlp.structure import structure_of
from rodopt.solve import close_pairs


def curve(N: int, a: float) -> np.ndarray:
    """Two strands wound around each other, 2a apart (every node has a contact partner)."""
    s = np.linspace(0.0, 1.0, N + 1)
    half = s < 0.5
    u = np.where(half, s, 1.0 - s) * 40.0
    side = np.where(half, 1.0, -1.0)
    return np.column_stack([u * 0.025, side * a * np.cos(u), side * a * np.sin(u)])


def timed(fn, repeat: int = 5) -> float:
    ts = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts)


def main() -> None:
    rows = []
    for N in (100, 300, 1000, 3000, 10000):
        a = 2.0 / N  # the rod's radius two cells: h/a fixed, as the resolution condition h ≤ a asks
        X = curve(N, a)
        st = structure_of(R.Scene(R.Rod(radius=a), R.Clamp(), R.Free()), N)
        tree = timed(lambda: close_pairs(X, st, a, 1.5))
        pairs = len(close_pairs(X, st, a, 1.5))
        if N <= 3000:
            brute = timed(lambda: np.linalg.norm(X[:, None, :] - X[None, :, :], axis=-1) < 3 * a, repeat=3)
        else:
            brute = float("nan")
        rows.append((N, pairs, tree, brute))
    lines = ["# Self-contact broad phase", "",
             f"Machine: {platform.processor() or platform.machine()}, Python {platform.python_version()}; "
             "`python benchmarks/broad_phase.py`.", "",
             "Candidate pairs (nodes closer than 1.5 × 2a, outside the arc-length band π a) on a "
             "double helix whose strands are 2a apart, with the radius a = 2h (the resolution "
             "h ≤ a at a fixed ratio); the k-d tree (`scipy.spatial.cKDTree`) against all N² "
             "distances.", "",
             "| N | pairs | k-d tree [ms] | per node [µs] | all pairs [ms] |", "|---|---|---|---|---|"]
    for N, pairs, tree, brute in rows:
        b = "—" if brute != brute else f"{brute * 1e3:.2f}"
        lines.append(f"| {N} | {pairs} | {tree * 1e3:.2f} | {tree / (N + 1) * 1e6:.2f} | {b} |")
    lines += ["", "At a fixed h/a every node has a bounded number of candidates, so the pairs grow "
              "like N and the k-d tree's time like N log N, while the all-pairs check grows like N². "
              "At a fixed radius and h ≪ a each node pairs with ~a/h nodes of a touching strand: "
              "the candidates (and the constraint rows) then grow like N² a/L — node–node contact "
              "is meant for h ≈ a; finer meshes would want the nearest partner per strand only "
              "(not done)."]
    out = Path(__file__).resolve().parents[1] / "results" / "broad-phase.md"
    out.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
