"""A twisted clamped rod brought into self-contact (issue 14, "a plectoneme").

The scene: a rod (L = B = C = 1, radius a = 0.02 L) clamped at both ends along +x, the
far clamp moved to 0.3 L (end shortening 0.7 L) and turned by ``turns``, with
``self_contact=True``, followed by ``rodopt.continuation`` in ``turns`` from 0 at N = 60
(h = L/60 < a, as self-contact needs).  The reference values of van der Heijden,
Neukirch, Goss & Thompson (2003) are not available here, so nothing is compared with
them; the checks are ones rodopt's solver does not make for itself:

- no penetration, by brute force over all node pairs outside the excluded band;
- the pair forces push apart and only where the gap is closed (complementarity);
- global force and moment balance of the clamp reactions (the pair forces are internal
  and central: they add no force and no moment, checked from their own geometry);
- the clamp torque is the derivative of the energy in the end rotation,
  dE/dφ = M·t (frictionless contact does no work), integrated along the branch;
- the stability verdict: "degenerate" from the scene's symmetry (a rigid rotation about
  the clamps' common axis with the material frame counter-rotated), stable otherwise.

The planar start at 0 turns is unstable (out of plane); the first step slides off it onto
the stable spatial branch, which the rest follows.  Measured and not asserted: first
contact at ≈ 0.896 turns (the brute-force gap closes between 0.895 and 0.8975); after it the
axial torque keeps rising almost linearly (≈ 0.17 → 6.2 B/L from 0.95 to 2.0 turns),
i.e. no plateau at this N and a: the contact is a point (1–3 node pairs), not yet a
plectoneme's line of contact.  Further on (≈ 2.3 turns) the discrete rod passes through
itself between two continuation points (node-pair rows only exist for pairs already
close at the start of a solve), so the plateau is not reached on a valid branch.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

import rodopt as R
from rodopt.nlp.assemble import FEASIBILITY_TOL

A = 0.02      # radius, units of L
GAP = 0.3     # end-to-end distance, units of L
N = 60
TURNS = np.round(np.arange(0.0, 2.0 + 1e-9, 0.05), 10)
#: a pair force below this (B/L², the barrier's residue on open pairs) counts as zero
F_ZERO = 1e-6


def _scene(turns: float) -> R.Scene:
    return R.Scene(R.Rod(radius=A), R.Clamp(), R.Clamp(position=(GAP, 0, 0), turns=turns), self_contact=True)


def _closest(X: np.ndarray) -> float:
    """Smallest distance between nodes farther apart along the rod than π a plus one
    cell (all pairs: brute force, not the solver's k-d tree)."""
    band = int(math.ceil((math.pi * A + 1.0 / N) * N))
    return min(float(np.min(np.linalg.norm(X[i + band:] - X[i], axis=1))) for i in range(len(X) - band))


@pytest.fixture(scope="module")
def branch():
    br = R.continuation(_scene, TURNS, N, stability=False)
    assert br.complete, br.message
    return br


def _active(res) -> np.ndarray:
    return res.contact.pair_forces > F_ZERO


def test_twisting_brings_the_rod_into_self_contact(branch):
    assert np.array_equal(branch.parameter, TURNS)  # no step halved: every value reached
    for t, res in zip(branch.parameter, branch.results):
        if t <= 0.5:  # little twist: the rod is far from touching itself
            assert not _active(res).any() and _closest(res.positions) > 3 * A
        if t >= 1.0:  # past first contact: pairs pressed together, at distance 2a
            assert _active(res).any()
            assert _closest(res.positions) == pytest.approx(2 * A, abs=FEASIBILITY_TOL)


def test_no_penetration_anywhere_along_the_branch(branch):
    # every pair outside the band, to the feasibility tolerance rodopt checks (1e-7 L)
    for res in branch.results:
        assert res.success and _closest(res.positions) >= 2 * A - FEASIBILITY_TOL


def test_pair_forces_push_apart_where_the_rod_touches_only(branch):
    for res in branch.results:
        X, c = res.positions, res.contact
        assert np.all(c.pair_forces >= -1e-8)  # frictionless contact never pulls
        d = np.linalg.norm(X[c.pairs[:, 0]] - X[c.pairs[:, 1]], axis=1)
        # complementarity: a pair held apart by a force is at distance 2a (1e-7 L)
        assert np.all(np.abs(d[_active(res)] - 2 * A) <= FEASIBILITY_TOL)


def test_third_law_and_global_balance(branch):
    for res in [r for r in branch.results if _active(r).any()]:
        X, c = res.positions, res.contact
        # node forces from the pair forces along their lines of centres (third law):
        # they sum to zero and, being central, have no moment about the origin
        i, j = c.pairs[:, 0], c.pairs[:, 1]
        u = (X[i] - X[j]) / np.linalg.norm(X[i] - X[j], axis=1)[:, None]
        F = np.zeros_like(X)
        np.add.at(F, i, c.pair_forces[:, None] * u)
        np.add.at(F, j, -c.pair_forces[:, None] * u)
        scale = max(1.0, float(np.max(c.pair_forces)))
        np.testing.assert_allclose(F.sum(axis=0), 0.0, atol=1e-12 * scale)
        np.testing.assert_allclose(np.cross(X, F).sum(axis=0), 0.0, atol=1e-12 * scale)
        # so the clamps alone balance: forces, and moments about the origin (the start
        # clamp sits there; each reaction's moment is about its own support point)
        s, e = res.reactions["start"], res.reactions["end"]
        Fscale = max(1.0, float(np.abs(s.force).max()))
        np.testing.assert_allclose(s.force + e.force + F.sum(axis=0), 0.0, atol=1e-9 * Fscale)
        np.testing.assert_allclose(s.moment + e.moment + np.cross(X[-1], e.force) + np.cross(X, F).sum(axis=0),
                                   0.0, atol=1e-9 * Fscale)


def test_clamp_torque_is_the_energy_derivative_along_the_branch(branch):
    """dE/dφ = T (φ = 2π turns, T = M_end·t): frictionless contact is workless, so the
    identity holds through contact.  Integrated by the trapezoid rule over each step
    Δ = 0.05 turns, whose error is 2π Δ³ |T''| / 12, bounded here by the step's second
    differences of T (twice the larger of the two around it, for their own error), plus
    1e-3 of the step's ΔE for the O(h) jumps where a node pair enters or leaves the
    contact set.  The first step (off the symmetric start at 0 turns) is left out.  A
    self-passage of the rod (a jump of the branch) breaks this by orders of magnitude."""
    P, E = branch.parameter, branch.energy
    T = np.array([r.reactions["end"].moment @ np.array([1.0, 0, 0]) for r in branch.results])
    np.testing.assert_allclose(T, [-r.reactions["start"].moment[0] for r in branch.results], atol=1e-9)
    h = float(np.diff(P)[0])
    dE = np.diff(E)
    err = np.abs(dE - 2 * math.pi * 0.5 * (T[1:] + T[:-1]) * np.diff(P))
    T2 = np.abs(np.diff(T, 2)) / h**2  # |T''| at the interior points 1 … n-2
    T2 = np.concatenate([[T2[0]], T2, [T2[-1]]])
    bound = 2 * 2 * math.pi * h**3 * np.maximum(T2[:-1], T2[1:]) / 12 + 1e-3 * np.abs(dE)
    assert np.all(err[1:] <= bound[1:]), (err[1:] / bound[1:]).max()
    assert np.max(err[1:]) < 1e-2  # and small in B/L units (ΔE per step 0.007–1.9)


def test_the_contact_point_is_stable_but_for_the_axial_symmetry(branch):
    res = branch.results[-1]
    assert _active(res).any()
    st = res.stability
    # the one zero mode is the symmetry: the whole rod turned about the clamps' axis
    assert str(st.verdict) == "degenerate" and abs(st.eigenvalues[0]) < 1e-8
    rot = np.cross([1.0, 0.0, 0.0], res.positions)
    m = st.modes[0]
    assert abs(float(np.sum(m * rot))) / (np.linalg.norm(m) * np.linalg.norm(rot)) > 1 - 1e-6
    assert st.eigenvalues[1] > 1.0  # every other direction raises the energy
    assert str(branch.results[0].stability.verdict) == "unstable"  # the planar start


def test_a_step_that_carries_the_rod_through_itself_is_refused(branch):
    """Past ≈ 2.27 turns the branch ends (a fold): the next solve lands on a state with two
    turns less of twist + writhe, reached by a strand passing through another between
    the two points (node-pair rows hold only the pairs close at the start of a solve).
    ``continuation`` checks twist + writhe from step to step (continuous but for ±2 at a
    passage, ``LINK_JUMP``), halves the step, and stops there: the branch is not
    reported complete, and every point it keeps changes twist + writhe by about the
    turns added (ΔLk = Δturns to 0.02 per 0.05-turn step; measured up to 0.015)."""
    from rodopt.analysis.continuation import linking
    values = np.round(np.arange(2.05, 2.4 + 1e-9, 0.05), 10)
    br = R.continuation(_scene, values, N, initial=branch.results[-1], stability=False, max_halvings=3)
    assert not br.complete and "passed through itself" in br.message
    lk = [linking(branch.results[-1])] + [linking(r) for r in br.results]
    turns = [2.0] + list(br.parameter)
    for a, b, ta, tb in zip(lk[:-1], lk[1:], turns[:-1], turns[1:]):
        assert abs((b - a) - (tb - ta)) < 0.02 * max(1.0, (tb - ta) / 0.05), (ta, tb, a, b)
