"""Richardson extrapolation over N, 2N (and 4N).  The equal-edge discretisation has an
error expansion ``a₂h² + a₃h³ + O(h⁴)`` in h = L/N — the h³ term comes from the end
half cells (e.g. a free end, where the spline is straight over the last half edge
while κ vanishes only linearly) — so two levels leave O(h³) and three levels O(h⁴)
(measured on the α = 2 cantilever: orders 3.0 and 4.0).

Node i of the N mesh is node 2i of the 2N mesh (and 4i of the 4N mesh), so node
positions are extrapolated at the common nodes; energies and reactions are scalars.
Frames are recomputed: tangents from the extrapolated nodes, directors from the base
level projected onto them.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from .result import Reaction, Result


def _combine(values: list):
    """Romberg table for an error ``a₂h² + a₃h³ + …``: two levels cancel h², three
    levels h² and h³.  Returns (estimate, size of the last correction)."""
    if len(values) == 2:
        a, b = values
        r = b + (b - a) / 3.0
        return r, np.abs(r - b)
    a, b, c = values
    r1 = b + (b - a) / 3.0
    r2 = c + (c - b) / 3.0
    r = r2 + (r2 - r1) / 7.0
    return r, np.abs(r - r2)


def extrapolate(results: list[Result]) -> Result:
    """Combine equilibria at N, 2N (, 4N) into one extrapolated ``Result``."""
    base = results[0]
    N = base.N
    for k, r in enumerate(results):
        if r.N != N * 2**k:
            raise ValueError(f"richardson levels must be N, 2N, 4N; got {[x.N for x in results]}")
    if not all(r.success for r in results):
        bad = next(r for r in results if not r.success)
        return replace(bad, message=f"richardson level N={bad.N} failed: {bad.message}")
    pos = [r.positions[:: 2**k] for k, r in enumerate(results)]
    X, Xerr = _combine(pos)
    E, Eerr = _combine([r.energy for r in results])
    Eb, _ = _combine([r.bending_energy for r in results])
    Et, _ = _combine([r.twist_energy for r in results])
    reactions, rerr = {}, {}
    for name in base.reactions:
        F, dF = _combine([r.reactions[name].force for r in results])
        M, dM = _combine([r.reactions[name].moment for r in results])
        reactions[name] = Reaction(force=F, moment=M)
        rerr[name] = float(max(np.max(dF), np.max(dM)))
    t = np.diff(X, axis=0)
    t /= np.linalg.norm(t, axis=1)[:, None]
    d2 = base.frames[:, :, 1] - np.sum(base.frames[:, :, 1] * t, axis=1)[:, None] * t
    d2 /= np.linalg.norm(d2, axis=1)[:, None]
    frames = np.stack([t, d2, np.cross(t, d2)], axis=2)
    stats = replace(base.stats,
                    iterations=max(r.stats.iterations for r in results),
                    build_seconds=sum(r.stats.build_seconds for r in results),
                    solve_seconds=sum(r.stats.solve_seconds for r in results),
                    extra={**base.stats.extra, "richardson": {
                        "levels": [r.N for r in results],
                        "energy_error_estimate": float(Eerr),
                        "position_error_estimate": float(np.max(np.linalg.norm(Xerr, axis=-1))),
                        "reaction_error_estimate": rerr}})
    return replace(base, positions=X, frames=frames, energy=float(E), bending_energy=float(Eb),
                   twist_energy=float(Et), reactions=reactions, stats=stats,
                   message=base.message + f" (Richardson over N = {[r.N for r in results]})",
                   _raw={**base._raw, "richardson": results})
