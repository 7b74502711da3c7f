"""Tests of the planar references added on top of the elastica basics: natural curvature,
interior point loads and sliding ends in the BVP; precurved cantilevers; the post-buckled
cantilever column; the pin–roller beam and three-point bending; the pinched ring and the
heavy ring on a clamp. Every reference is compared with a second, independent method
(closed form vs solve_bvp vs shooting vs small-load linear theory), plus global
equilibrium of the reactions and |u'| = 1.

Tolerances (stated once, used throughout):
* RTOL = 1e-9 where two numerical methods meet: solve_bvp runs at tol 1e-10 (relative
  collocation residual, bc_tol 1e-12) and shooting at DOP853 rtol 1e-12; the observed
  differences are 1e-11 .. 1e-13, so 1e-9 leaves a margin of ~100 without hiding a
  modelling error (those show up at 1e-3 and above).
* Small-load limits: the nonlinear correction is O(load) relative, so the relative
  deviation from linear theory is checked to be small *and* to halve when the load halves
  (ratio 2 within 2%): a first-order term, not a wrong coefficient.
* Published 5-6 digit values: half a unit in the last digit given.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.optimize import brentq

from rodopt import references as ref
from rodopt.references.rings import PINCHED_STABILITY_LIMIT, RING_STABILITY_LIMIT
from rodopt.references.three_point import PHI_MAX, THETA_MAX

RTOL = 1e-9
GL_X, GL_W = np.polynomial.legendre.leggauss(40)


def gauss(f, a, b, cells=1):
    """Composite Gauss–Legendre (40 points per cell) of a vectorised f over [a, b]."""
    edges = np.linspace(a, b, cells + 1)
    total = 0.0
    for lo, hi in zip(edges[:-1], edges[1:]):
        x = 0.5 * (hi - lo) * (GL_X + 1.0) + lo
        total = total + 0.5 * (hi - lo) * np.tensordot(GL_W, f(x), axes=(0, 0))
    return total


def assert_unit_speed(sol, n_cells=8, breaks=()):
    """u(b) - u(a) = int_a^b (cos theta, sin theta) on cells (split at kinks in `breaks`)."""
    edges = np.unique(np.concatenate([np.linspace(0.0, sol.L, n_cells + 1), breaks]))
    for a, b in zip(edges[:-1], edges[1:]):
        du = sol.shape([b])[0] - sol.shape([a])[0]
        assert_allclose(du, gauss(sol.tangent, a, b), rtol=0, atol=1e-11 * sol.L)


def assert_equilibrium(sol, points, loads=(), q=(0.0, 0.0)):
    """Reactions (at `points`) + point loads [(position, force, moment)] + q: no net force
    and no net moment about the origin."""
    q3 = np.array([*q, 0.0])
    total_f = q3 * sol.L
    total_m = np.cross(gauss(sol.shape, 0.0, sol.L, cells=8), q3)
    for pos, F, M in loads:
        F3 = np.array([*F[:2], 0.0])
        total_f = total_f + F3
        total_m = total_m + np.cross(np.array([*pos[:2], 0.0]), F3) + np.array([0, 0, M])
    for name, r in sol.reactions.items():
        total_f = total_f + r["force"]
        total_m = total_m + r["moment"] + np.cross(np.array([*points[name][:2], 0.0]), r["force"])
    scale = sol.B / sol.L**2 * (1 + np.abs(total_f).max() + np.abs(q3).max() * sol.L)
    assert_allclose(total_f, 0.0, atol=1e-9 * scale)
    assert_allclose(total_m, 0.0, atol=1e-9 * scale * sol.L)


def assert_same(a, b, rtol=RTOL, s_points=33, moments=True):
    """Two planar solutions agree: energies, tip, reactions, shape, angle, curvature, force."""
    L, scale = a.L, a.B / a.L
    for name in ("energy", "bending_energy", "load_work"):
        assert_allclose(getattr(a, name), getattr(b, name), rtol=rtol, atol=rtol * scale)
    assert_allclose(a.tip, b.tip, rtol=rtol, atol=rtol * L)
    assert_allclose(a.tip_angle, b.tip_angle, rtol=rtol, atol=rtol)
    assert set(a.reactions) == set(b.reactions)
    for k in a.reactions:
        for kind in ("force", "moment"):
            assert_allclose(a.reactions[k][kind], b.reactions[k][kind], rtol=rtol,
                            atol=rtol * scale * (1 + np.abs(a.reactions[k][kind]).max()))
    s = np.linspace(0.0, L, s_points)
    assert_allclose(a.shape(s), b.shape(s), rtol=0, atol=rtol * L)
    assert_allclose(a.angle(s), b.angle(s), rtol=0, atol=rtol)
    fs = a.B / L**2 * (1 + np.abs(a.internal_force(s)).max())
    assert_allclose(a.internal_force(s), b.internal_force(s), rtol=0, atol=rtol * fs)
    if moments:
        ms = scale * (1 + np.abs(a.internal_moment(s)).max())
        assert_allclose(a.internal_moment(s), b.internal_moment(s), rtol=0, atol=10 * rtol * ms)


def assert_first_order(errors):
    """Relative deviations from linear theory at loads (x, x/2): small and halving."""
    (big, small) = errors
    assert small < 1e-3
    assert_allclose(big / small, 2.0, rtol=0.02)


# ---------------------------------------------------------------- the extended BVP


def test_general_path_reduces_to_the_original_solver():
    # kappa_hat = 0 takes the extended (stacked, segmented) code path: same answer
    F = (0.3, -2.0)
    old = ref.solve_planar_bvp(ref.ClampedEnd(), ref.FreeEnd(force=F), 1.3, 0.7, force_guess=F)
    new = ref.solve_planar_bvp(ref.ClampedEnd(), ref.FreeEnd(force=F), 1.3, 0.7, force_guess=F, kappa_hat=0.0)
    assert type(old) is ref.PlanarSolution and isinstance(new, ref.ExtendedPlanarSolution)
    assert_same(old, new, rtol=1e-11)
    assert_allclose(new.stability_eigenvalue(), old.stability_eigenvalue(), rtol=1e-10)


def test_interior_point_force_and_moment_on_a_cantilever():
    # a force at s = a on a cantilever: [0, a] is the tip-loaded cantilever of length a
    # (closed form), the rest is straight and unloaded
    a, F = 0.6, np.array([0.5, -2.0])
    load = ref.PointLoad(a, tuple(F))
    bv = ref.solve_planar_bvp(ref.ClampedEnd(), ref.FreeEnd(), point_loads=[load], force_guess=F)
    sh = ref.shoot_planar(ref.ClampedEnd(), ref.FreeEnd(), (1.0, *F), point_loads=[load])
    assert_same(bv, sh)
    el = ref.cantilever_tip_load(float(np.hypot(*F)) * a**2, math.atan2(F[1], F[0]), L=a)
    s = np.linspace(0.0, a, 17)
    assert_allclose(bv.shape(s), el.shape(s), rtol=0, atol=RTOL)
    assert_allclose(bv.bending_energy, el.bending_energy, rtol=RTOL)
    assert_allclose(bv.load_work, el.load_work, rtol=RTOL)
    assert_allclose(bv.angle([0.7, 1.0]), el.tip_angle, atol=RTOL)
    assert_allclose(bv.internal_force([0.8])[0], 0.0, atol=1e-12)
    assert_equilibrium(bv, {"start": (0, 0)}, [(bv.shape([a])[0], F, 0.0)])
    assert_unit_speed(bv, breaks=[a])
    # a point moment M at s = a (no force): an arc of curvature M/B on [0, a], then straight
    M, B = 0.9, 2.0
    arc = ref.solve_planar_bvp(ref.ClampedEnd(), ref.FreeEnd(), 1.0, B, point_loads=[ref.PointLoad(a, moment=M)])
    closed = ref.cantilever_end_moment(M * a / B, L=a, B=B)
    assert_allclose(arc.shape(s), closed.shape(s), rtol=0, atol=RTOL)
    assert_allclose(arc.energy, closed.energy, rtol=RTOL)
    assert_allclose(arc.internal_moment([0.3, 0.7])[:, 2], [M, 0.0], atol=RTOL)


def test_point_loads_at_one_arclength_are_added():
    loads = [ref.PointLoad(0.4, (0.0, -1.0)), ref.PointLoad(0.4, (0.0, -0.5), 0.2)]
    a = ref.solve_planar_bvp(ref.ClampedEnd(), ref.FreeEnd(), point_loads=loads)
    b = ref.solve_planar_bvp(ref.ClampedEnd(), ref.FreeEnd(), point_loads=[ref.PointLoad(0.4, (0.0, -1.5), 0.2)])
    assert_same(a, b, rtol=1e-12)
    assert len(a.point_loads) == 1 and a.diagnostics["segments"] == 2


@pytest.mark.parametrize("call,match", [
    (lambda: ref.solve_planar_bvp(ref.ClampedEnd(), ref.FreeEnd(), point_loads=[ref.PointLoad(1.0)]),
     "strictly inside"),
    (lambda: ref.solve_planar_bvp(ref.ClampedEnd(), ref.FreeEnd(), point_loads=[(0.5, (0, 1))]), "PointLoad"),
    (lambda: ref.solve_planar_bvp(ref.SlidingEnd(), ref.FreeEnd()), "start must be"),
    (lambda: ref.SlidingEnd(angle=float("nan")), "SlidingEnd.angle"),
    (lambda: ref.PointLoad(0.5, (1.0, 2.0, 3.0)), "PointLoad.force"),
    (lambda: ref.solve_planar_bvp(ref.ClampedEnd(), ref.FreeEnd(), kappa_hat="x"), "kappa_hat"),
    (lambda: ref.solve_planar_bvp(ref.ClampedEnd(), ref.FreeEnd(), kappa_hat=lambda s: np.full_like(s, np.inf)),
     "kappa_hat"),
])
def test_extension_inputs_are_validated(call, match):
    with pytest.raises(ValueError, match=match):
        call()


# ---------------------------------------------------------------- precurved cantilevers


@pytest.mark.parametrize("kappa_hat,M,L,B", [(1.3, 0.7, 1.5, 2.0), (-2.0, 0.5, 1.0, 1.0),
                                             (2 * math.pi, 0.0, 1.0, 1.0), (1.0, -1.0, 1.0, 1.0)])
def test_precurved_end_moment_closed_form_vs_bvp(kappa_hat, M, L, B):
    el = ref.precurved_end_moment(kappa_hat, M, L, B)
    bv = ref.solve_planar_bvp(ref.ClampedEnd(), ref.FreeEnd(moment=M), L, B, kappa_hat=kappa_hat)
    assert_same(el, bv)
    kappa = kappa_hat + M / B
    assert_allclose(el.energy, -M**2 * L / (2 * B) - M * kappa_hat * L, rtol=1e-14, atol=1e-15)
    assert_allclose(el.internal_moment([0.2 * L, L])[:, 2], M, rtol=1e-14, atol=1e-15)
    assert_allclose(el.natural_curvature([0.5 * L]), kappa_hat, rtol=0)
    assert_allclose(el.curvature([0.5 * L]), kappa, rtol=1e-15)
    assert_equilibrium(el, {"start": (0, 0)}, [(el.tip, (0, 0), M)])
    assert_unit_speed(el)


def test_precurved_ring_closes_unloaded():
    ring = ref.precurved_end_moment(2 * math.pi, 0.0)
    assert_allclose(ring.tip, 0.0, atol=1e-15)
    assert ring.energy == 0.0 and ring.bending_energy == 0.0


def test_precurved_cantilever_without_curvature_is_bisshopp_drucker():
    # angle in degrees here (radians in cantilever_tip_load)
    for alpha, deg in ((2.0, -90.0), (10.0, -45.0), (5.0, 135.0)):
        pc = ref.precurved_cantilever(0.0, alpha, deg)
        el = ref.cantilever_tip_load(alpha, math.radians(deg))
        assert_same(pc, el)


@pytest.mark.parametrize("kappa_hat,alpha,deg", [(2.0, 3.0, -90.0), (-3.0, 8.0, -90.0),
                                                 (math.pi, 10.0, -45.0), (lambda s: 6.0 * s**2, 6.0, 180.0)])
def test_precurved_cantilever_bvp_vs_shooting(kappa_hat, alpha, deg):
    L, B = 1.2, 0.8
    bv = ref.precurved_cantilever(kappa_hat, alpha, deg, L, B)
    sh = ref.precurved_cantilever(kappa_hat, alpha, deg, L, B, method="shooting")
    assert bv.method == "solve_bvp" and sh.method == "shooting"
    assert_same(bv, sh)
    F = bv.force[:2]
    assert_allclose(F, alpha * B / L**2 * np.array([math.cos(math.radians(deg)), math.sin(math.radians(deg))]),
                    rtol=1e-15, atol=1e-15)
    assert_equilibrium(bv, {"start": (0, 0)}, [(bv.tip, F, 0.0)])
    assert_unit_speed(bv)
    # moment m = B (theta' - kappa_hat) vanishes at the free end; bending energy by quadrature
    assert_allclose(bv.internal_moment([L])[0, 2], 0.0, atol=1e-9)
    m = lambda s: bv.internal_moment(s)[:, 2]  # noqa: E731
    assert_allclose(bv.bending_energy, gauss(lambda s: 0.5 * m(s) ** 2 / B, 0.0, L, cells=8), rtol=1e-10)
    assert bv.stability_eigenvalue() > 0


def test_precurved_cantilever_unloaded_and_small_load_limits():
    L, B, kh = 1.5, 2.0, 2.0
    # alpha = 0: the natural arc (closed form)
    rest = ref.precurved_cantilever(kh, 0.0, -60.0, L, B)
    arc = ref.precurved_end_moment(kh, 0.0, L, B)
    s = np.linspace(0.0, L, 17)
    assert_allclose(rest.shape(s), arc.shape(s), rtol=0, atol=1e-12)
    assert_allclose(rest.natural_tip, arc.tip, atol=1e-12)
    assert abs(rest.energy) < 1e-14
    # small loads: tip displacement vs the unit-load (Castigliano) linear theory on the arc
    errors = []
    for alpha in (2e-3, 1e-3):
        sol = ref.precurved_cantilever(kh, alpha, -60.0, L, B)
        d, lin = sol.tip - sol.natural_tip, sol.linear_tip_displacement
        errors.append(np.abs(d - lin).max() / np.abs(lin).max())
    assert_first_order(errors)
    # the linear theory itself against the closed form for a straight cantilever, P L^3 / 3B
    straight = ref.precurved_cantilever(0.0, 1.0, -90.0, L, B)
    assert_allclose(straight.linear_tip_displacement, [0.0, -(B / L**2) * L**3 / (3 * B), 0.0], atol=1e-14)


# ---------------------------------------------------------------- post-buckled column


def test_buckled_column_published_load_ratios():
    # Timoshenko & Gere §2.7: P/P_cr for the tip angles 20, 60, 120, 160 degrees
    for deg, ratio in ((20, 1.01540), (60, 1.15172), (120, 1.88480), (160, 4.03009)):
        col = ref.buckled_column(deg)
        assert abs(col.load_ratio - ratio) <= 5e-6
        assert_allclose(col.load, col.load_ratio * col.critical_load, rtol=1e-15)
        assert_allclose(col.critical_load, math.pi**2 / 4, rtol=1e-15)
        assert_allclose(col.tip_angle, math.radians(deg), rtol=1e-14)


def test_buckled_column_load_ratio_against_mpmath():
    mpmath = pytest.importorskip("mpmath")
    for deg in (20, 120, 179):
        with mpmath.workdps(30):
            k = mpmath.sin(mpmath.radians(deg) / 2)
            ratio = float((2 * mpmath.ellipk(k**2) / mpmath.pi) ** 2)
            tipx = float(2 * mpmath.ellipe(k**2) / mpmath.ellipk(k**2) - 1)
        col = ref.buckled_column(deg, L=2.0, B=3.0)
        assert_allclose(col.load_ratio, ratio, rtol=1e-13)
        assert_allclose(col.tip[0], 2.0 * tipx, rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("deg", [20, 60, 120, 160])
def test_buckled_column_shape_vs_bvp(deg):
    el = ref.buckled_column(deg, L=1.3, B=0.7)
    bv = ref.buckled_column(deg, L=1.3, B=0.7, method="solve_bvp")
    assert_same(el, bv, rtol=1e-8)  # the brief asks 1e-8; observed < 1e-12
    assert_allclose(el.tip[1], el.tip_deflection, rtol=1e-13)
    assert_allclose(1.3 - el.tip[0], el.axial_shortening, rtol=1e-12)
    assert_allclose(el.bending_energy, gauss(lambda s: 0.5 * 0.7 * el.curvature(s) ** 2, 0, 1.3, 4), rtol=1e-12)
    assert_equilibrium(el, {"start": (0, 0)}, [(el.tip, (-el.load, 0.0), 0.0)])
    assert_unit_speed(el)
    assert el.stability_eigenvalue() > 0


def test_buckled_column_mirror_and_the_cantilever_reference():
    up, down = ref.buckled_column(60), ref.buckled_column(-60)
    assert_allclose(down.tip, up.tip * [1, -1, 1], rtol=1e-14)
    # cantilever_tip_load under the same compressive load buckles towards -y
    ct = ref.cantilever_tip_load(up.load, math.pi)
    assert_same(down, ct, rtol=1e-11)
    straight = ref.buckled_column(0.0)
    assert_allclose(straight.tip, [1, 0, 0], atol=1e-15)
    assert straight.load == straight.critical_load
    with pytest.raises(ValueError, match="alpha_deg"):
        ref.buckled_column(180.0)


# ---------------------------------------------------------------- pin–roller beam


@pytest.mark.parametrize("P,at", [(2.0, 0.5), (15.0, 0.5), (10.0, 0.3), (40.0, 0.7), (-6.0, 0.4)])
def test_simply_supported_elliptic_vs_bvp_vs_shooting(P, at):
    L, B = 1.2, 0.8
    el = ref.simply_supported_point_load(P, L, B, at, method="elliptic")
    bv = ref.simply_supported_point_load(P, L, B, at)
    sh = ref.simply_supported_point_load(P, L, B, at, method="shooting")
    assert_same(el, bv)
    assert_same(sh, bv)
    assert el.supports == bv.supports == ("pin", "roller")
    a = at * L
    assert_allclose(el.load_point, bv.shape([a])[0], atol=RTOL)
    assert_allclose(bv.tip[1], 0.0, atol=1e-12)  # the roller stays on its guide
    for r in bv.reactions.values():  # frictionless guide, vertical load: vertical reactions
        assert_allclose(r["force"][0], 0.0, atol=1e-10)
    assert_equilibrium(el, {"start": (0, 0), "end": el.tip}, [(el.load_point, (0.0, -P), 0.0)])
    assert_unit_speed(el, breaks=[a])
    assert_allclose(el.load_work, -P * el.load_point[1], rtol=1e-14)
    assert bv.stability_eigenvalue() > 0


def test_simply_supported_small_load_limit():
    errors = []
    for P in (2e-3, 1e-3):
        sol = ref.simply_supported_point_load(P, 1.0, 1.0, at=0.3)
        errors.append(abs(sol.deflection / sol.linear_deflection - 1.0))
    assert errors[1] < 1e-4
    assert_allclose(errors[0] / errors[1], 4.0, rtol=0.02)  # the correction is O(P^2) here (odd in P)


# ---------------------------------------------------------------- three-point bending


@pytest.mark.parametrize("P", [1.0, 4.0, 6.5])
def test_three_point_bending_elliptic_vs_free_boundary_bvp(P):
    span, L, B = 1.0, 2.0, 1.0
    el = ref.three_point_bending(P, span, L, B)
    bv = ref.three_point_bending(P, span, L, B, method="solve_bvp")
    assert_same(el, bv)
    for name in ("deflection", "contact_arclength", "contact_angle", "contact_force"):
        assert_allclose(getattr(el, name), getattr(bv, name), rtol=RTOL)
    assert el.contact_arclength > span / 2  # drawn in over the rollers
    rollers = {"left_roller": (-span / 2, 0.0), "right_roller": (span / 2, 0.0)}
    for k, x in rollers.items():  # contacts sit on the rollers
        s_c = el.contact_arclengths[0 if k.startswith("left") else 1]
        assert_allclose(el.shape([s_c])[0, :2], x, atol=1e-12)
        # frictionless: the roller force is normal to the rod
        assert_allclose(el.reactions[k]["force"] @ el.tangent([s_c])[0], 0.0, atol=1e-12)
    assert_equilibrium(el, rollers, [(el.shape([L / 2])[0], (0.0, -P), 0.0)])
    assert_unit_speed(el, breaks=list(el.contact_arclengths))
    assert_allclose(el.shape([L / 2])[0, :2], [0.0, -el.deflection], atol=1e-13)
    assert_allclose(el.curvature(np.array([0.1, L - 0.1])), 0.0, atol=1e-14)  # straight overhangs
    with pytest.raises(NotImplementedError, match="sliding contacts"):
        el.stability_eigenvalue()


def test_three_point_bending_half_is_a_cantilever_with_normal_tip_force():
    # the half rod from the midpoint is a cantilever of length s_c whose tip force R is
    # normal to its tip: Bisshopp–Drucker closed form at the load angle theta_c + pi/2
    el = ref.three_point_bending(4.0, 1.0, 2.0, 1.5)
    s_c, th, R = el.contact_arclength, el.contact_angle, el.contact_force
    ct = ref.cantilever_tip_load(R * s_c**2 / 1.5, th + math.pi / 2, L=s_c, B=1.5)
    assert_allclose(ct.tip_angle, th, rtol=1e-12)
    assert_allclose(ct.tip[:2], [0.5, el.deflection], rtol=1e-12)
    assert_allclose(2 * ct.bending_energy, el.bending_energy, rtol=1e-12)


def test_three_point_bending_small_load_and_maximum_load():
    errors = []
    for P in (2e-3, 1e-3):
        sol = ref.three_point_bending(P, 1.0, 2.0)
        errors.append(abs(sol.deflection / sol.linear_deflection - 1.0))
    assert errors[1] < 1e-4
    assert_allclose(errors[0] / errors[1], 4.0, rtol=0.02)  # O(P^2) relative correction
    # the largest load, independently: P span^2 / B = 8 alpha cos(theta_c) x_c^2 from the
    # Bisshopp–Drucker cantilever (unit length) whose tip angle is theta_c under a tip
    # force normal to it, is stationary at THETA_MAX with the value 2 (2 PHI_MAX)^2
    def load(theta_c):
        a = brentq(lambda a: ref.cantilever_tip_load(a, theta_c + math.pi / 2).tip_angle - theta_c, 1e-3, 10.0,
                   xtol=1e-14)
        x_c = ref.cantilever_tip_load(a, theta_c + math.pi / 2).tip[0]
        return 8 * a * math.cos(theta_c) * x_c**2

    p_max = ref.three_point_bending(0.0, 1.0, 2.0).max_load
    assert_allclose(p_max, 2 * (2 * PHI_MAX) ** 2, rtol=1e-15)
    assert_allclose(p_max, 6.6718, atol=5e-5)
    assert_allclose(math.degrees(THETA_MAX), 38.30, atol=5e-3)
    assert_allclose(load(THETA_MAX), p_max, rtol=1e-10)
    assert load(THETA_MAX - 0.02) < p_max and load(THETA_MAX + 0.02) < p_max
    with pytest.raises(ValueError, match="max_load"):
        ref.three_point_bending(1.001 * p_max, 1.0, 2.0)
    with pytest.raises(ValueError, match="too short"):
        ref.three_point_bending(6.0, 1.0, 1.05)


# ---------------------------------------------------------------- pinched ring


@pytest.mark.parametrize("PR2", [0.3, 1.5, 3.5, -2.0])  # rotating, oscillating, dimpled, pulled
def test_pinched_ring_elliptic_vs_half_ring_bvp(PR2):
    L, B = 2.0, 1.5
    R = L / (2 * math.pi)
    P = PR2 * B / R**2
    el = ref.pinched_ring(P, L, B)
    bv = ref.pinched_ring(P, L, B, method="solve_bvp")
    assert el.branch == {0.3: "rotating", 1.5: "oscillating", 3.5: "dimpled", -2.0: "rotating"}[PR2]
    assert_same(el, bv)
    for name in ("loaded_diameter", "transverse_diameter", "load_point_moment", "side_moment"):
        assert_allclose(getattr(el, name), getattr(bv, name), rtol=RTOL, atol=RTOL * B / L)
    top = el.shape([L / 2])[0]
    assert_allclose(top[:2], [0.0, el.loaded_diameter], atol=1e-13)
    assert_allclose(el.tip, 0.0, atol=0)
    assert_allclose(el.shape([L])[0], 0.0, atol=1e-13)
    assert_allclose(el.angle([L / 4, L / 2, L]), [math.pi / 2, math.pi, 2 * math.pi], atol=1e-13)
    assert_equilibrium(el, {"start": (0, 0), "end": (0, 0)}, [(top, (0.0, -P), 0.0)])
    assert_unit_speed(el, breaks=[L / 2])
    assert_allclose(el.load_work, -P * el.loaded_diameter, rtol=1e-15)
    # the clamp at the lower load point carries the load and no net moment
    assert_allclose(el.reactions["start"]["force"] + el.reactions["end"]["force"], [0, P, 0], atol=1e-12 * abs(P))
    assert_allclose(el.reactions["start"]["moment"] + el.reactions["end"]["moment"], 0.0, atol=1e-14)


def test_pinched_ring_without_assuming_symmetry():
    # the whole ring: clamp-clamp at the origin (angles 0 and 2 pi), point load at the top
    L, B = 2 * math.pi, 1.0
    el = ref.pinched_ring(1.5, L, B)
    full = ref.solve_planar_bvp(ref.ClampedEnd(), ref.ClampedEnd((0.0, 0.0), 2 * math.pi), L, B,
                                theta_guess=lambda s: s, kappa_hat=1.0,
                                point_loads=[ref.PointLoad(L / 2, (0.0, -1.5))])
    assert_same(el, full)
    assert_allclose(full.stability_eigenvalue(), el.stability_eigenvalue(), rtol=1e-8)
    assert_same(el, ref.pinched_ring(1.5, L, B, method="shooting"))  # the half ring by shooting


def test_pinched_ring_small_load_limit_and_thresholds():
    L, B = 2 * math.pi, 1.0  # R = 1
    dec, inc = [], []
    for P in (2e-3, 1e-3):
        r = ref.pinched_ring(P, L, B)
        assert_allclose(r.linear_loaded_decrease, (math.pi / 4 - 2 / math.pi) * P, rtol=1e-15)
        dec.append(abs(r.loaded_diameter_decrease / r.linear_loaded_decrease - 1))
        inc.append(abs(r.transverse_diameter_increase / r.linear_transverse_increase - 1))
    assert_first_order(dec)
    assert_first_order(inc)
    # linear load-point moment -P R / pi (Timoshenko), side moment P R (1/2 - 1/pi)
    r = ref.pinched_ring(1e-6, L, B)
    assert_allclose([r.load_point_moment, r.side_moment], [-1e-6 / math.pi, 1e-6 * (0.5 - 1 / math.pi)], rtol=1e-5)
    # the branches join continuously at their thresholds (P R^2 / B)
    for t, below, above in ((0.6296660885900995, "rotating", "oscillating"),
                            (2.7864078593713537, "oscillating", "dimpled")):
        lo, hi = ref.pinched_ring(t * (1 - 1e-9), L, B), ref.pinched_ring(t * (1 + 1e-9), L, B)
        assert (lo.branch, hi.branch) == (below, above)
        assert_allclose(hi.loaded_diameter, lo.loaded_diameter, rtol=1e-8)
    dimple = ref.pinched_ring(2.7864078593713537, L, B)
    assert_allclose(dimple.curvature([0.0]), 0.0, atol=1e-7)  # zero curvature at the load point
    # in-plane stability (clamped gauge) is lost at P R^2 / B = 1.9464
    assert ref.pinched_ring(0.995 * PINCHED_STABILITY_LIMIT, L, B).stability_eigenvalue() > 0
    assert ref.pinched_ring(1.005 * PINCHED_STABILITY_LIMIT, L, B).stability_eigenvalue() < 0
    assert ref.pinched_ring(-20.0, L, B).stability_eigenvalue() > 0
    # the loaded points meet at P R^2 / B = 8.0349
    assert abs(ref.pinched_ring(8.0349, L, B).loaded_diameter) < 1e-4


def test_ring_natural_curvature_changes_moments_not_shapes():
    L, B = 2.0, 1.5
    kh = 2 * math.pi / L
    a, b = ref.pinched_ring(3.0, L, B), ref.pinched_ring(3.0, L, B, kappa_hat=0.0)
    s = np.linspace(0, L, 17)
    assert_allclose(a.shape(s), b.shape(s), atol=1e-14)
    assert_allclose(a.internal_moment(s)[:, 2], b.internal_moment(s)[:, 2] - B * kh, atol=1e-12)
    assert_allclose(a.bending_energy, b.bending_energy - 2 * math.pi * B * kh + 0.5 * B * kh**2 * L, rtol=1e-12)
    unloaded = ref.pinched_ring(0.0, L, B)
    assert_allclose(unloaded.shape(s)[:, :2],
                    L / (2 * math.pi) * np.column_stack([np.sin(kh * s), 1 - np.cos(kh * s)]), atol=1e-15)
    assert abs(unloaded.energy) < 1e-13  # 2 pi^2 B / L - 2 pi B kappa_hat + B kappa_hat^2 L / 2 cancels


# ---------------------------------------------------------------- heavy ring on a clamp


def test_ring_on_point_bvp_vs_shooting_vs_full_ring():
    L, B = 2.0, 1.5
    R = L / (2 * math.pi)
    q = 0.3 * B / R**3
    bv = ref.ring_on_point(q, L, B)
    sh = ref.ring_on_point(q, L, B, method="shooting")
    assert_same(bv, sh)
    # the whole ring as a rod clamped twice at the origin (no symmetry assumed)
    full = ref.solve_planar_bvp(ref.ClampedEnd(), ref.ClampedEnd((0.0, 0.0), 2 * math.pi), L, B, q=(0.0, -q),
                                theta_guess=lambda s: 2 * math.pi * s / L, kappa_hat=2 * math.pi / L)
    assert_same(bv, full)
    assert_equilibrium(bv, {"start": (0, 0), "end": (0, 0)}, q=(0.0, -q))
    assert_allclose(bv.reactions["start"]["force"] + bv.reactions["end"]["force"], [0, q * L, 0], rtol=1e-12)
    assert_allclose(bv.load_work, -q * gauss(bv.shape, 0, L, cells=8)[1], rtol=1e-11)
    assert_unit_speed(bv)
    assert bv.stability_eigenvalue() > 0


def test_ring_on_point_small_load_limit_and_stability_limit():
    L, B = 2 * math.pi, 1.0  # R = 1
    top, side_x, side_y, clamp = [], [], [], []
    for q in (2e-3, 1e-3):
        r = ref.ring_on_point(q, L, B)
        top.append(abs(r.top_deflection / r.linear_top_deflection - 1))
        side_x.append(abs(r.side_displacement[0] / r.linear_side_displacement[0] - 1))
        side_y.append(abs(r.side_displacement[1] / r.linear_side_displacement[1] - 1))
        clamp.append(abs(r.internal_moment([0.0])[0, 2] / r.linear_clamp_moment - 1))
    for errs in (top, side_x, side_y, clamp):
        assert_first_order(errs)
    assert_allclose(r.linear_top_deflection, -(math.pi**2 / 4 - 2) * 1e-3, rtol=1e-15)
    # symmetric shape stable below q R^3 / B = 0.59299, a saddle above
    assert ref.ring_on_point(0.99 * RING_STABILITY_LIMIT, L, B).stability_eigenvalue() > 0
    assert ref.ring_on_point(1.01 * RING_STABILITY_LIMIT, L, B).stability_eigenvalue() < 0
    with pytest.raises(ValueError, match="contact"):
        ref.ring_on_point(2.0, L, B)
