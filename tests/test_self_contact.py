"""Self-contact (issue 14): node pairs held ≥ 2a apart by inequality rows, chosen by a
k-d tree broad phase and an outer active-set loop.  Checks that rodopt does not compute
for itself: no penetration (every node pair far enough along the rod), Newton's third law,
global balance, and that contact costs energy (the constrained minimum lies above the
contact-free one, which interpenetrates)."""
from __future__ import annotations

import math

import numpy as np
import pytest

import rodopt as R
from rodopt.nlp.assemble import FEASIBILITY_TOL
from rodopt.nlp.structure import structure_of
from rodopt.solve import close_pairs

A = 0.02


def _closest(X: np.ndarray, min_arc: float, h: float) -> float:
    """Smallest distance between nodes more than ``min_arc`` apart along the rod (all
    pairs: the brute-force check of the broad phase)."""
    band = int(math.ceil(min_arc / h))
    best = np.inf
    for i in range(len(X)):
        if i + band < len(X):
            best = min(best, float(np.min(np.linalg.norm(X[i + band:] - X[i], axis=1))))
    return best


@pytest.fixture(scope="module")
def twisted():
    """A clamped rod twisted by 3 turns with its ends 0.3 L apart: without contact it
    passes through itself (nodes 0.005 L apart for a rod 0.04 L thick)."""
    def scene(contact):
        return R.Scene(R.Rod(radius=A), R.Clamp(), R.Clamp(position=(0.3, 0, 0), turns=3.0),
                       self_contact=contact)
    return R.solve(scene(False), 100), R.solve(scene(True), 100)


def test_contact_free_solution_interpenetrates(twisted):
    free, _ = twisted
    assert free.success and _closest(free.positions, math.pi * A + 0.01, 0.01) < 2 * A


def test_self_contact_keeps_the_rod_apart(twisted):
    free, res = twisted
    assert res.success and res.stats.extra["self_contact"]["rounds"]
    # every pair further apart along the rod than the excluded band (π a, plus a cell),
    # to the feasibility tolerance rodopt checks every success against (1e-7 L)
    assert _closest(res.positions, math.pi * A + 0.01, 0.01) >= 2 * A - FEASIBILITY_TOL
    assert res.energy > free.energy  # contact is a constraint: it cannot lower the minimum


def test_self_contact_forces_obey_the_third_law_and_balance(twisted):
    _, res = twisted
    c = res.contact
    assert c is not None and len(c.pairs) > 0 and np.max(c.pair_forces) > 0
    assert np.all(c.pair_forces >= -1e-8)  # they push apart, never pull
    np.testing.assert_allclose(c.total, 0.0, atol=1e-10)  # internal: equal and opposite
    total = res.reactions["start"].force + res.reactions["end"].force
    np.testing.assert_allclose(total, 0.0, atol=1e-7)


def test_broad_phase_finds_the_pairs_brute_force_finds():
    """The k-d tree's pairs are exactly the brute-force close pairs outside the band."""
    rng = np.random.default_rng(5)
    X = np.cumsum(rng.standard_normal((201, 3)) * 0.01, axis=0)
    st = structure_of(R.Scene(R.Rod(radius=A), R.Clamp(), R.Free()), 200)
    s = st.node_fractions() * np.linalg.norm(np.diff(X, axis=0), axis=1).sum()
    brute = {(i, j) for i in range(201) for j in range(i + 1, 201)
             if np.linalg.norm(X[i] - X[j]) < 2 * A and abs(s[j] - s[i]) > math.pi * A}
    assert set(close_pairs(X, st, A, 1.0)) == brute


def test_self_contact_needs_resolution_and_thickness():
    with pytest.raises(ValueError, match=r"self_contact needs the rod's thickness"):
        R.Scene(R.Rod(), R.Clamp(), R.Free(), self_contact=True)
    sc = R.Scene(R.Rod(radius=A), R.Clamp(), R.Clamp(position=(0.3, 0, 0), turns=3.0), self_contact=True)
    with pytest.raises(ValueError, match=r"self_contact needs edges no longer than the rod's radius"):
        R.solve(sc, 20)
