"""Equilibria of the core solver against closed forms (issue 2).

Orders: the equal-edge discretisation with the node clamp is second order (midpoint
rule on each cell, central differences of the tangent), so errors must fall like N⁻²;
the fitted order is asserted within ±0.15 and the finest error is capped at C·N⁻² with
the constant taken from the coarsest level's error against the reference
(``helpers.second_order_cap``), or the error is compared with that of the discrete
equilibrium where that is known in closed form.

Grouping: solves of ordinary scenes against closed forms; hard scenes are in
test_hard_cases.py, input validation in test_errors.py, statuses in test_statuses.py.
"""
import math

import numpy as np
import pytest
from helpers import TIP_ALPHA2, second_order_cap

import rodopt as R

ROD = R.Rod(length=1.0, bending=1.0, twisting=1.0)
# α = PL²/B = 2 cantilever: tip from the elliptic-integral solution (tests/helpers.py;
# checked against Mattiasson 1981 in test_references.py)
TIP = TIP_ALPHA2[:2]


def cantilever(force=(0.0, -2.0, 0.0), **clamp):
    return R.Scene(ROD, start=R.Clamp(position=(0, 0, 0), tangent=(1, 0, 0), normal=(0, 0, 1), **clamp),
                   end=R.Free(force=force))


def test_api_example_fields():
    res = R.solve(cantilever(), N=100)
    assert res.success and res.status == "converged"
    assert res.positions.shape == (101, 3) and res.frames.shape == (100, 3, 3)
    assert res.stats.model == "planar" and res.stats.variables == 100  # one angle per edge
    F = res.frames
    assert np.allclose(np.einsum("nij,nik->njk", F, F), np.eye(3), atol=1e-12)
    assert np.allclose(F[:, :, 0], np.diff(res.positions, axis=0) * 100, atol=1e-12)
    assert res.energy == pytest.approx(res.bending_energy - np.dot((0, -2, 0), res.tip), rel=1e-12)


def test_cantilever_alpha2_second_order(order):
    Ns = [20, 40, 80, 160]
    errs = [np.linalg.norm(R.solve(cantilever(), N=N).tip[:2] - TIP) for N in Ns]
    assert order(Ns, errs) == pytest.approx(2.0, abs=0.15)
    assert errs[-1] <= second_order_cap(Ns, errs, slack=0.15)  # C from N = 20 (≈ 0.3/N²)


def test_paper_edge_clamp_is_first_order(order):
    """The paper's clamp fixes the first edge: the spline is straight up to the first edge
    midpoint, so the clamp effectively sits at h/2 and the error is O(1/N)."""
    Ns = [20, 40, 80]
    errs = [np.linalg.norm(R.solve(cantilever(), N=N, clamp="edge").tip[:2] - TIP) for N in Ns]
    assert order(Ns, errs) == pytest.approx(1.0, abs=0.15)


@pytest.mark.parametrize("m", [1.0, 2.0 * math.pi])
def test_end_moment_circular_arc(m, order):
    """Pure bending: arc of curvature M/B; at ML/B = 2π a closed ring (tip back at 0)."""
    exact = np.array([math.sin(m) / m, (1.0 - math.cos(m)) / m, 0.0])
    Ns = [20, 40, 80, 160]
    errs, eerrs, discrete = [], [], []
    for N in Ns:
        res = R.solve(R.Scene(ROD, R.Clamp(), R.Free(moment=m)), N=N)
        assert res.success
        errs.append(np.linalg.norm(res.tip - exact))
        # the discrete equilibrium in closed form (test_hard_cases.py): half cell
        # sin θ₁ = Mh/2B, then every node turns by arcsin(Mh/B)
        th = math.asin(m / (2 * N)) + np.arange(N) * math.asin(m / N)
        discrete.append(np.linalg.norm(np.array([np.cos(th).sum(), np.sin(th).sum(), 0.0]) / N - exact))
        eerrs.append(abs(res.energy - (0.5 * m * m - m * m)))  # ½BκL·κ − M·θ(L), θ(L) = m
        # discrete equilibrium: every interior turning angle equals arcsin(M h / B)
        turn = np.diff(res.tangent_angles)
        assert np.allclose(turn, math.asin(m / N), rtol=1e-9)
    assert order(Ns, errs) == pytest.approx(2.0, abs=0.15)
    # the tip error is that of the closed-form discrete equilibrium (IPOPT tol 1e-10)
    assert np.allclose(errs, discrete, rtol=1e-6, atol=1e-9)
    # the moment works on the ghost end tangent, so the energy is second order too
    assert order(Ns, eerrs) == pytest.approx(2.0, abs=0.15)
    assert eerrs[-1] <= second_order_cap(Ns, eerrs, slack=0.15)  # C from N = 20 (≈ 1.6 m²/N²)


@pytest.mark.parametrize("C,turns", [(1.0, 0.5), (2.0, 0.6), (0.5, 2.5)])
def test_twisted_straight_rod_below_greenhill(C, turns):
    """Below the Greenhill threshold (C·Θ/B < 8.9868) the rod stays straight with
    E = CΘ²/(2L) and twisting moment CΘ/L (exact also for the discrete energy: uniform twist)."""
    rod = R.Rod(length=1.0, bending=1.0, twisting=C)
    theta = 2 * math.pi * turns
    assert C * theta < 8.9868
    sc = R.Scene(rod, R.Clamp(), R.Clamp(position=(1, 0, 0), tangent=(1, 0, 0), turns=turns, slide=(1, 0, 0)))
    res = R.solve(sc, N=40)
    assert res.success and res.stats.model == "framed"
    assert res.twist_energy == pytest.approx(C * theta**2 / 2, rel=1e-9)
    assert res.bending_energy == pytest.approx(0.0, abs=1e-12)
    assert res.reactions["end"].moment[0] == pytest.approx(C * theta, rel=1e-8)
    assert res.reactions["start"].moment[0] == pytest.approx(-C * theta, rel=1e-8)
    assert np.allclose(res.positions[:, 1:], 0.0, atol=1e-12)


@pytest.mark.parametrize("force", [(0.0, -2.0, 0.0), (0.3, 1.1, 0.0), (0.2, -0.7, 1.5)])
def test_clamp_reaction_balances_load(force):
    """The reaction from IPOPT's multipliers equals minus the end load, and its moment
    about the clamp equals −(tip × load), to solver tolerance."""
    res = R.solve(cantilever(force=force), N=60)
    assert res.success
    F = np.array(force)
    assert np.allclose(res.reactions["start"].force, -F, atol=1e-8)
    assert np.allclose(res.reactions["start"].moment, -np.cross(res.tip, F), atol=1e-8)


def test_spatial_model_matches_planar():
    """The same planar scene solved with unit-tangent variables gives the same shape."""
    a = R.solve(cantilever(), N=40)
    b = R.solve(cantilever(), N=40, model="spatial")
    assert b.stats.model == "spatial"
    assert np.allclose(a.positions, b.positions, atol=1e-9)
    assert a.energy == pytest.approx(b.energy, rel=1e-8)  # IPOPT tol 1e-10 on the KKT error


def test_nlp_is_reused_for_new_numbers():
    R.solve(cantilever(force=(0, -1.0, 0)), N=37)
    res = R.solve(cantilever(force=(0, -2.0, 0)), N=37)
    assert res.stats.reused and res.stats.build_seconds == 0.0


def test_sliding_end_missed_by_the_straight_start(order):
    """Clamp at the origin, pin at x = 0.8 L sliding along y, no load: the straight start
    misses the slide line (its Jacobian is degenerate there), so the default guess aims an
    arc at the line.  By symmetry the shape is half of a pinned–pinned Euler strut of
    length 2L with shortening 0.2 (references.euler_pinned): the pin reaction is that
    strut's load, the tip deflection its mid-span deflection."""
    import rodopt.references as ref
    exact = ref.euler_pinned(0.2, L=2.0)
    sc = R.Scene(ROD, R.Clamp(), R.Pin(position=(0.8, 0, 0), slide=(0, 1, 0)))
    Ns = [50, 100, 200]
    res = [R.solve(sc, N) for N in Ns]
    assert all(r.success for r in res)
    errs = [abs(r.reactions["end"].force[0] + exact.load) for r in res]
    assert order(Ns, errs) == pytest.approx(2.0, abs=0.15)
    assert abs(res[-1].reactions["end"].force[1]) < 1e-8  # no reaction along the slide
    assert abs(abs(res[-1].tip[1]) - exact.midspan_deflection) < 1e-5


def test_a_results_reactions_are_computed_when_first_read(monkeypatch):
    """A single-level solve's reactions are a ``LazyReactions``: nothing is computed until
    they are read (a caller that never reads them does not pay for them), then
    once, giving the eager values (the clamp of the α = 2 cantilever holds the tip load:
    force (0, 2, 0), balance to round-off); it pickles as a plain dict."""
    import pickle

    import rodopt.nlp.assemble as A
    from rodopt.result import LazyReactions
    calls = []
    real = A.reactions_of
    monkeypatch.setattr(A, "reactions_of", lambda *a: calls.append(1) or real(*a))
    scene = R.Scene(R.Rod(), R.Clamp(), R.Free(force=(0, -2.0, 0)))
    res = R.solve(scene, 40)
    assert res.success and isinstance(res.reactions, LazyReactions) and calls == []
    p = res.solution.p.copy()
    res.solution.p[:] = 0.0  # a caller's change of the NLP point does not reach them
    np.testing.assert_allclose(res.reactions["start"].force, [0.0, 2.0, 0.0], atol=1e-9)
    # the clamp's moment balances the load's about the clamp: 2 x_tip, to round-off
    assert res.reactions["start"].moment[2] == pytest.approx(2.0 * res.tip[0], abs=1e-9)
    res.solution.p[:] = p
    assert list(res.reactions) == ["start"] and len(res.reactions) == 1 and res.reactions.get("end") is None
    assert calls == [1]  # computed once, on the first read
    back = pickle.loads(pickle.dumps(res.reactions))
    assert type(back) is dict and back.keys() == {"start"}
    np.testing.assert_array_equal(back["start"].moment, res.reactions["start"].moment)
    assert calls == [1]


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_non_finite_multipliers_are_never_a_success(monkeypatch, bad):
    """IPOPT's point with NaN or inf constraint multipliers (∇ₓL and ∂L/∂p then are):
    the stationarity test would compare against NaN (never true, so never refused) and
    the reactions be NaN — rodopt's own check refuses the point (``invalid_number``)."""
    import sys
    mod = sys.modules["rodopt.solve"]
    real = mod.run_solver

    def poisoned(nlp, x0, p, lam0=None):
        x, lam, stats, status = real(nlp, x0, p, lam0)
        return x, np.full_like(lam, bad), stats, status
    scene = R.Scene(R.Rod(), R.Clamp(), R.Pin((0.7, -0.3, 0.0)))
    good = R.solve(scene, 20)
    assert good.success and good.stats.constraints > 0
    monkeypatch.setattr(mod, "run_solver", poisoned)
    res = R.solve(scene, 20)
    assert not res.success and res.status == "invalid_number"
