"""Loads on rings (issue 13, item 4): UniformLoad and PointLoad on a ``Ring``, the gauge
at node 0 that keeps second order, and the named problems ``pinched-ring`` and
``ring-on-point`` against the references of ``rodopt.references.rings`` (Love §263's
closed form; solve_bvp on the half ring), never against rodopt's own output.

The fitted orders of the named problems are asserted by ``tests/test_problems.py``
(parametrized over every problem file); here: the order of the loaded diameter and of
the hanging ring, the gauge's reaction, the orientation the loads choose, the verdicts,
the validation and a plot.
"""
import math

import numpy as np
import pytest

import rodopt as R
from rodopt.nlp.constraints import gauge_reaction
from rodopt.problems.registry import load_problem
from rodopt.references import pinched_ring, ring_on_point

ROD = R.Rod(1.0, 1.0, 1.0)


def pinched(P: float, at: float = 0.5) -> R.Ring:
    return R.Ring(ROD, loads=(R.PointLoad(at=0.0, force=(0, P, 0)), R.PointLoad(at=at, force=(0, -P, 0))))


def gauge_of(res):
    s = res.solution
    return gauge_reaction(s.p, s.nlp.post_values(s.x, s.p, s.lam_g).dLdp)


def test_pinched_ring_diameter_second_order(order):
    """The loaded diameter D (node N/2 − node 0) against Love's closed form at
    P R²/B = 0.5: O(h²) (a gauge that held edge 1 gave the shape only O(h): it fixed the
    orientation h/2 away from the point where the reference fixes it)."""
    P = 0.5 * (2 * math.pi) ** 2
    ref = pinched_ring(P, kappa_hat=0.0)
    Ns = [40, 80, 160]
    errs = []
    for N in Ns:
        res = R.solve(pinched(P), N)
        assert res.success
        errs.append(abs(res.positions[N // 2, 1] - res.positions[0, 1] - ref.loaded_diameter))
    assert order(Ns, errs) == pytest.approx(2.0, abs=0.2)
    # the N = 160 error is C h² with C ≈ 0.13 (measured 4.9e-6): cap with margin
    assert errs[-1] < 1e-5


def test_hanging_ring_second_order(order):
    """A heavy ring hanging from a point force at its top (node 0, tangent −x) is the
    reference's ring clamped at its lowest point and pulled up (``ring_on_point`` with
    q < 0, solve_bvp at tol 1e-10) turned by π: ``u(s) = −u_ref(s)``, the same energy;
    and stable (also for the free ring: a turn lifts its centre of mass)."""
    q = 0.5 * (2 * math.pi) ** 3  # q R³/B = 0.5
    ref = ring_on_point(-q, kappa_hat=0.0)
    ring = R.Ring(ROD, tangent=(-1, 0, 0), loads=(R.UniformLoad((0, -q, 0)), R.PointLoad(at=0.0, force=(0, q, 0))))
    Ns = [40, 80, 160]
    shape, energy = [], []
    for N in Ns:
        res = R.solve(ring, N)
        assert res.success
        shape.append(np.max(np.linalg.norm(res.positions + np.asarray(ref.shape(res.arclengths)), axis=1)))
        energy.append(abs(res.energy - ref.energy))
    assert order(Ns, shape) == pytest.approx(2.0, abs=0.15)
    assert order(Ns, energy) == pytest.approx(2.0, abs=0.15)
    # measured 8.0e-5 and 6.5e-3 at N = 160 (C h² with C ≈ 2 and 170): caps with margin
    assert shape[-1] < 2e-4 and energy[-1] < 1.5e-2
    assert res.stability.verdict == "stable"


def test_stress_free_ring_pinched_second_order(order):
    """A naturally circular ring (κ̂2 = 2π/L about d2 = the plane normal: stress-free
    unloaded) pinched at P R²/B = 0.51: the same shape as the straight rod closed into a
    ring, the energy shifted by −2πBκ̂ + Bκ̂²L/2 (the reference with its default
    ``kappa_hat``); both O(h²)."""
    P = 20.0
    ref = pinched_ring(P)
    ring = R.Ring(R.Rod(1, 1, 1, natural_curvature=(2 * math.pi, 0.0)),
                  loads=(R.PointLoad(at=0.0, force=(0, P, 0)), R.PointLoad(at=0.5, force=(0, -P, 0))))
    Ns = [20, 40, 80]
    shape, energy = [], []
    for N in Ns:
        res = R.solve(ring, N)
        assert res.success
        shape.append(np.max(np.linalg.norm(res.positions - np.asarray(ref.shape(res.arclengths)), axis=1)))
        energy.append(abs(res.energy - ref.energy))
    assert order(Ns, shape) == pytest.approx(2.0, abs=0.15)
    assert order(Ns, energy) == pytest.approx(2.0, abs=0.15)
    # measured 6.8e-5 and 8.3e-4 at N = 80: caps with margin
    assert shape[-1] < 1.5e-4 and energy[-1] < 2e-3


@pytest.mark.parametrize("name,params", [("pinched-ring", {"load": 1.5}), ("ring-on-point", {"w": 0.5})])
def test_gauge_carries_no_reaction(name, params):
    """Balanced loads in equilibrium: the gauge's force and moment vanish to round-off
    (the rigid-motion part of ∂L/∂p; nondimensional, against loads of order 10-60 B/L²)."""
    res = load_problem(name, **params).solve(40)
    assert res.success
    force, moment = gauge_of(res)
    np.testing.assert_allclose(force, 0.0, atol=1e-9)
    np.testing.assert_allclose(moment, 0.0, atol=1e-9)


@pytest.mark.parametrize("loads", [
    # a couple on the initial circle: a free ring would turn until the forces line up
    (R.PointLoad(at=0.0, force=(0, 20, 0)), R.PointLoad(at=0.25, force=(0, -20, 0))),
    # out of the plane, balanced in force but not in moment
    (R.PointLoad(at=0.0, force=(0, 0, 2)), R.PointLoad(at=0.5, force=(0, 0, 2)),
     R.PointLoad(at=0.25, force=(0, 0, -4))),
])
def test_a_point_the_gauge_holds_is_no_success(loads):
    """Where the loads have a net moment in the gauge's orientation, the gauge holds the
    ring against it: that point is no equilibrium of the free ring and must not be
    reported as one (rodopt's stationarity check leaves the gauge's multipliers out)."""
    res = R.solve(R.Ring(ROD, loads=loads), 32)
    assert np.linalg.norm(gauge_of(res)[1]) > 0.1
    assert not res.success and res.status == "inaccurate"


def test_unloaded_ring_is_the_regular_polygon():
    """No load: the gauge at node 0 holds the regular N-gon of ``Ring.polygon`` (node 0 at
    ``position``, the tangent there along ``tangent``), twisted or not."""
    ring = R.Ring(ROD, turns=0.5, position=(0.2, -0.1, 0.3), tangent=(0, 1, 0), normal=(1, 0, 0))
    res = R.solve(ring, 24)
    assert res.success
    np.testing.assert_allclose(res.positions, ring.polygon(24)[0], atol=1e-9)


@pytest.mark.parametrize("loads,match", [
    ((R.PointLoad(at=0.3, force=(0, 1, 0)),), r"Ring\.loads: the net load on a free ring must vanish"),
    ((R.UniformLoad((0, -1, 0)),), r"Ring\.loads: the net load"),
    ((R.PointLoad(at=1.0, force=(0, 1, 0)), R.PointLoad(at=0.5, force=(0, -1, 0))), r"PointLoad\.at on a Ring"),
    ((R.PointLoad(at=0.5, force=(0, 1, 0)), R.PointLoad(at=0.5, force=(0, -1, 0))), r"same arc length"),
    ((R.Pin(),), r"Ring\.loads must contain"),
])
def test_bad_loads(loads, match):
    with pytest.raises(ValueError, match=match):
        R.Ring(ROD, loads=loads)


def test_toml_ring_loads_and_refusals(tmp_path):
    f = tmp_path / "r.toml"
    f.write_text('description = "x"\n[ring]\n[[supports]]\nat = 0.5\n')
    with pytest.raises(ValueError, match=r"r\.toml: supports: a ring takes no"):
        load_problem(str(f))
    f.write_text('description = "x"\n[ring]\n[[loads]]\ntype = "point"\nat = 0.5\nforce = [0, 1, 0]\n')
    with pytest.raises(ValueError, match=r"r\.toml: ring: Ring\.loads: the net load"):
        load_problem(str(f))
    scene = load_problem("pinched-ring", load=2.0).scene
    P = 2.0 * (2 * math.pi) ** 2
    assert [(q.at, q.force) for q in scene.loads] == [(0.0, (0.0, P, 0.0)), (0.5, (0.0, -P, 0.0))]


def test_plot_loaded_ring(tmp_path):
    pytest.importorskip("matplotlib")
    from rodopt.report.plotting import plot_result
    prob = load_problem("pinched-ring")
    res = prob.solve(40)
    out = tmp_path / "ring.png"
    fig = plot_result(res, prob, out)
    assert out.stat().st_size > 1000
    assert "pinched-ring" in fig.axes[0].get_title(loc="left")
