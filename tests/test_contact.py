"""Contact with rigid, frictionless obstacles (issue 14): inequality rows on the nodes,
contact forces from IPOPT's multipliers.  References that rodopt's discrete solver does
not produce: the elliptic cantilever whose tip is held on the floor (Bisshopp–Drucker,
the tip load reduced by the floor's reaction), the small-deflection heavy rod lifted
from a table (lift-off at ℓ = (24 B d / q)^¼, lifting force qℓ/2 — the lifted span is
y'''' = −q/B with y = y' = y'' = 0 at lift-off and zero moment at the lifted end), global
balance, and non-penetration."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

import rodopt as R
import rodopt.references as ref

A = 0.01  # rod radius


def _order(errors, Ns) -> float:
    return float(-np.polyfit(np.log(Ns), np.log(errors), 1)[0])


def _floor_scene(P=5.0, d=0.3):
    return R.Scene(R.Rod(radius=A), R.Clamp(), R.Free(force=(0, -P, 0)),
                   obstacles=(R.Plane(point=(0, -d, 0), normal=(0, 1, 0)),))


def test_cantilever_pushed_onto_a_floor():
    """The tip load would take the tip below the floor: the tip rests on it (centreline
    at −d + a), the floor carries R, and the rest is the elliptic cantilever under P − R
    whose tip is at that height (brentq on the reference).  Contact force and tip are
    second order."""
    P, d = 5.0, 0.3
    alpha = brentq(lambda al: ref.cantilever_tip_load(al, -math.pi / 2).tip[1] + (d - A), 0.01, P)
    floor, tip = P - alpha, ref.cantilever_tip_load(alpha, -math.pi / 2).tip
    Ns, ef, ex = (20, 40, 80), [], []
    for N in Ns:
        res = R.solve(_floor_scene(P, d), N)
        assert res.success and res.contact is not None
        assert res.tip[1] == pytest.approx(-(d - A), abs=1e-8)
        assert res.contact.active[0, -1]
        ef.append(abs(res.contact.total[1] - floor))
        ex.append(abs(res.tip[0] - tip[0]))
        # global balance: reactions + contact + loads = 0 (KKT, to solver accuracy)
        np.testing.assert_allclose(res.reactions["start"].force + res.contact.total + [0, -P, 0], 0, atol=1e-8)
        assert np.nanmin(res.contact.gaps) > -1e-8  # no penetration
    assert _order(ef, Ns) == pytest.approx(2.0, abs=0.15)
    assert _order(ex, Ns) == pytest.approx(2.0, abs=0.15)


def test_rod_resting_on_a_floor_is_stable():
    res = R.solve(_floor_scene(), 40)
    assert res.stability.verdict == "stable"


def test_heavy_rod_lifted_from_a_table():
    """A rod of weight q lying on a table, its end pinned at height d: the lifted length
    ℓ = (24 B d/q)^¼ and the lifting force qℓ/2 (small deflection: d/ℓ = 0.024, the
    nonlinear correction ~(d/ℓ)² ≈ 6e-4 relative).  The lift-off point is a node: it is
    resolved to O(h) (the contact boundary moves by a cell), the force to 1e-3."""
    q, d = 1.0, 0.02
    sc = R.Scene(R.Rod(radius=A), R.Pin(position=(0, d, 0)), R.Free(), loads=(R.UniformLoad((0, -q, 0)),),
                 obstacles=(R.Plane(point=(0, -A, 0), normal=(0, 1, 0)),))
    ell = (24 * d / q) ** 0.25
    for N in (80, 160):
        res = R.solve(sc, N)
        assert res.success and res.stability.verdict == "stable"
        first = np.flatnonzero(res.contact.active[0])[0]
        assert abs(res.arclengths[first] - ell) <= 1.5 / N
        assert res.reactions["start"].force[1] == pytest.approx(q * ell / 2, rel=1e-3)
        np.testing.assert_allclose(res.reactions["start"].force + res.contact.total + [0, -q, 0], 0, atol=1e-8)


def test_rod_in_a_tube_stays_inside():
    """A clamped rod on the axis of a tube of radius 0.1 under a sideways tip load: the
    tip meets the wall (clearance 0 there, never negative) and the wall's force balances
    the rest."""
    tube = R.Cylinder(point=(0, 0, 0), axis=(1, 0, 0), radius=0.1, inside=True)
    sc = R.Scene(R.Rod(radius=A), R.Clamp(), R.Free(force=(0, -3, 0.5)), obstacles=(tube,))
    res = R.solve(sc, 40)
    assert res.success and res.stats.model == "spatial"
    r_tip = math.hypot(res.tip[1], res.tip[2])
    assert r_tip == pytest.approx(0.1 - A, abs=1e-7)
    assert np.nanmin(res.contact.gaps) > -1e-8
    np.testing.assert_allclose(res.reactions["start"].force + res.contact.total + [0, -3, 0.5], 0, atol=1e-8)


def test_contact_needs_a_radius_and_refuses_supports_inside():
    with pytest.raises(ValueError, match=r"Scene\.obstacles need the rod's thickness"):
        R.Scene(R.Rod(), R.Clamp(), R.Free(), obstacles=(R.Plane(),))
    with pytest.raises(ValueError, match=r"Scene\.start at .* lies inside the obstacle Plane"):
        R.Scene(R.Rod(radius=A), R.Clamp(), R.Free(), obstacles=(R.Plane(point=(0, 0.5, 0)),))


def test_a_scene_without_obstacles_builds_todays_nlp():
    from rodopt.nlp.structure import structure_of
    st = structure_of(R.Scene(R.Rod(radius=A), R.Clamp(), R.Free(force=(0, -1, 0))), 20)
    assert st.contact == () and not st.spans
