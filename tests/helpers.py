"""Shared test helpers: reference values computed once from ``rodopt.references``, the
convergence-order estimator, random polygons for the discrete-geometry and energy tests,
and the framed test scene many tests share (``twisted_clamps``).

Nothing here is a number recorded from rodopt's solver output.
"""
from __future__ import annotations

import numpy as np

import rodopt
from rodopt import references as ref
from rodopt.problems.convergence import fitted_order as _rodopt_fitted_order

#: tip (x, y, 0) of the α = PL²/B = 2 cantilever under a downward dead load, from the
#: Bisshopp–Drucker elliptic-integral closed form.  The closed form itself is checked
#: against the published value and against mpmath in test_references.py.
TIP_ALPHA2 = ref.cantilever_tip_load(2.0, -np.pi / 2).tip


def fitted_order(Ns, errors) -> float:
    """Observed convergence order: minus the least-squares log-log slope of |error|
    against N (``rodopt.problems.convergence.fitted_order``, which is not under test here).

    rodopt's estimator silently drops non-finite and zero errors, so this wrapper first
    asserts that every error is finite and nonzero: a failed solve (NaN) or a level at
    round-off must fail the order test, not shrink the fit."""
    e = np.abs(np.asarray(errors, dtype=float))
    assert len(e) == len(Ns) >= 2, (Ns, errors)
    assert np.all(np.isfinite(e)) and np.all(e > 0), f"errors must be finite and nonzero: {errors}"
    return _rodopt_fitted_order(Ns, e)


def second_order_cap(Ns, errors, order: float = 2.0, slack: float = 0.1) -> float:
    """Cap on the error at the finest N, ``C·h²`` with the constant taken from the
    coarsest level's error against the reference: ``e(N₀)·(N₀/N)^(order − slack)``.
    ``slack`` allows the pre-asymptotic drift of the constant (the order tests accept
    ``order ± slack`` as well)."""
    return float(abs(errors[0]) * (Ns[0] / Ns[-1]) ** (order - slack))


def random_polygon(rng, N, *, spread=5.0, max_turn=2.6):
    """N+1 nodes in 3D, edge lengths in [1, spread] (ratio up to ``spread``), each
    turning angle below ``max_turn`` (so no near-180° turns, which make the Bishop
    transport ill-conditioned but are irrelevant to the energy identity)."""
    r = np.exp(rng.uniform(0.0, np.log(spread), N))
    d = np.empty((N, 3))
    d[0] = rng.normal(size=3)
    d[0] /= np.linalg.norm(d[0])
    for i in range(1, N):
        while True:
            v = d[i - 1] + rng.normal(scale=1.2, size=3)
            v /= np.linalg.norm(v)
            if np.arccos(np.clip(v @ d[i - 1], -1, 1)) < max_turn:
                break
        d[i] = v
    X = np.vstack([rng.normal(size=3), np.zeros((N, 3))])
    X[1:] = X[0] + np.cumsum(r[:, None] * d, axis=0)
    return X


def twisted_clamps(turns: float) -> "rodopt.Scene":
    """A rod (B = 1, C = 0.8) between two clamps, the end moved off the axis and turned
    ``turns`` times about its tangent: a small framed scene whose shape depends on
    ``turns`` (the framed model's test case for batches, compiled NLPs and warm starts)."""
    return rodopt.Scene(rodopt.Rod(1.0, 1.0, 0.8), start=rodopt.Clamp((0, 0, 0), (1, 0, 0), (0, 1, 0)),
                        end=rodopt.Clamp((0.9, 0.1, 0.05), (1, 0, 0), (0, 1, 0), turns=turns))
