"""Tests of the continuum references: each compares two independent methods (closed form
against solve_bvp, shooting or mpmath) to >= 9 digits, plus published values, global
equilibrium of the reactions, and |u'| = 1 along the shapes.

Tolerances: rtol = 1e-9 where two numerical methods meet (solve_bvp runs at tol 1e-10, the
shooting at rtol 1e-12), tighter where both sides are closed forms or mpmath.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.integrate import solve_ivp

from rodopt import references as ref

RTOL = 1e-9  # two independent numerical methods (solve_bvp tol 1e-10 vs closed form / shooting)
GL_X, GL_W = np.polynomial.legendre.leggauss(40)


def gauss(f, a, b):
    """Gauss–Legendre (40 points) of a vectorised f over [a, b]; exact for the smooth shapes."""
    x = 0.5 * (b - a) * (GL_X + 1.0) + a
    return 0.5 * (b - a) * np.tensordot(GL_W, f(x), axes=(0, 0))


def assert_unit_speed(sol, n_cells=8):
    """u(b) - u(a) = int_a^b (cos theta, sin theta): shape is the integral of a unit tangent,
    and a central difference of shape has unit length to O(h^2)."""
    edges = np.linspace(0.0, sol.L, n_cells + 1)
    for a, b in zip(edges[:-1], edges[1:]):
        du = sol.shape([b])[0] - sol.shape([a])[0]
        assert_allclose(du, gauss(sol.tangent, a, b), rtol=0, atol=1e-11 * sol.L)
    h = 1e-4 * sol.L
    s = np.linspace(h, sol.L - h, 25)
    speed = np.linalg.norm(sol.shape(s + h) - sol.shape(s - h), axis=1) / (2 * h)
    assert_allclose(speed, 1.0, rtol=0, atol=1e-6)


def assert_planar_equilibrium(sol, tip_force=(0, 0), tip_moment=0.0, q=(0, 0)):
    """Sum of reactions and loads: zero force and zero moment about the origin."""
    q3, F3 = np.array([*q, 0.0]), np.array([*tip_force, 0.0])
    total_f = F3 + q3 * sol.L
    total_m = np.cross(sol.tip, F3) + np.array([0, 0, tip_moment])
    total_m = total_m + np.cross(gauss(sol.shape, 0.0, sol.L), q3)
    points = {"start": sol.shape([0.0])[0], "end": sol.tip}
    for name, r in sol.reactions.items():
        total_f = total_f + r["force"]
        total_m = total_m + r["moment"] + np.cross(points[name], r["force"])
    scale = sol.B / sol.L**2 * (1 + np.abs(total_f).max())
    assert_allclose(total_f, 0.0, atol=1e-9 * scale)
    assert_allclose(total_m, 0.0, atol=1e-9 * scale * sol.L)


def assert_same(a, b, rtol=RTOL, s_points=17):
    """Two PlanarSolutions agree: scalars, reactions and shape."""
    L = a.L
    scale = a.B / a.L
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


# ---------------------------------------------------------------- elliptic integrals


def test_elliptic_integrals_match_mpmath_for_all_angles():
    mpmath = pytest.importorskip("mpmath")
    rng = np.random.default_rng(20240601)
    for _ in range(200):
        m, phi = rng.uniform(0.0, 1.0) ** rng.choice([0.2, 1.0, 5.0]), rng.uniform(-12, 12)
        assert_allclose(ref.ellip_f(phi, m), float(mpmath.ellipf(phi, m)), rtol=1e-13)
        assert_allclose(ref.ellip_e(phi, m), float(mpmath.ellipe(phi, m)), rtol=1e-13, atol=1e-15)
        with mpmath.workdps(40):  # F - E cancels for small m
            d = (mpmath.ellipf(phi, m) - mpmath.ellipe(phi, m)) / m
        assert_allclose(ref.ellip_d(phi, m), float(d), rtol=1e-12, atol=1e-14)


def test_elliptic_integral_at_scipy_trap():
    # scipy 1.17.1 ellipeinc returns 1.5490 here (scipy issue #19498; mpmath.ellipe gives 1.16620)
    mpmath = pytest.importorskip("mpmath")
    phi, m = 1.1872410672083598, 0.09871763252779155
    assert_allclose(ref.ellip_e(phi, m), 1.16620229195508, rtol=1e-13)
    assert_allclose(ref.ellip_f(phi, m), float(mpmath.ellipf(phi, m)), rtol=1e-14)


def test_jacobi_amplitude_inverts_f_near_m_one():
    mpmath = pytest.importorskip("mpmath")
    for mc in (0.5, 1e-3, 1e-9, 1e-14):
        m = 1.0 - mc
        K = ref.complete_k(m, mc)
        u = np.array([-2.5 * K, 0.3 * K, 0.999 * K, 3.7 * K])
        phi = ref.jacobi_amplitude(u, m, mc)
        # F(am(u)) = u up to the conditioning dF/dphi = 1/dn (huge near pi/2 as m -> 1)
        dn = np.sqrt(np.cos(phi) ** 2 + mc * np.sin(phi) ** 2)
        err = np.abs(ref.ellip_f(phi, m, mc) - u)
        assert np.all(err <= 1e-15 * np.abs(u) + 4e-16 * np.abs(phi) / dn)
        with mpmath.workdps(40):  # 1 - mc must not round
            mm = 1 - mpmath.mpf(mc)
            K_ref, E_ref = float(mpmath.ellipk(mm)), float(mpmath.ellipe(mm))
            sn = [float(mpmath.ellipfun("sn", x, m=mm)) for x in u]
        assert_allclose(K, K_ref, rtol=1e-14)
        assert_allclose(ref.complete_e(m, mc), E_ref, rtol=1e-14)
        assert_allclose(np.sin(phi), sn, rtol=0, atol=1e-13)


# ---------------------------------------------------------------- cantilever, tip force


def test_cantilever_tip_load_published_value():
    # Mattiasson 1981: alpha = 2, vertical load; deflections 0.49346 and 1 - 0.83936 = 0.16064.
    # The 12-digit tip is the Bisshopp-Drucker elliptic-integral solution evaluated with
    # mpmath at 30 digits (as in the next test).  This is the only place the literal
    # stands: the other tests take helpers.TIP_ALPHA2, computed from this closed form.
    sol = ref.cantilever_tip_load(2.0)
    assert_allclose(sol.tip[:2], [0.839358279175, -0.493457480397], rtol=1e-11)
    assert_allclose(1.0 - sol.tip[0], 0.16064, atol=5e-6)


def test_cantilever_tip_load_against_mpmath_bisshopp_drucker():
    mpmath = pytest.importorskip("mpmath")
    for alpha in (0.5, 2.0, 10.0):
        a = mpmath.sqrt(alpha)

        def g(k):
            phi0 = mpmath.asin(1 / (k * mpmath.sqrt(2)))
            return mpmath.ellipk(k**2) - mpmath.ellipf(phi0, k**2) - a

        with mpmath.workdps(30):
            k = mpmath.findroot(g, (mpmath.mpf("0.7072"), mpmath.mpf("0.99999999")),
                                solver="anderson")
            phi0 = mpmath.asin(1 / (k * mpmath.sqrt(2)))
            x = mpmath.sqrt(2 * (2 * k**2 - 1)) / a
            y = -(1 - 2 / a * (mpmath.ellipe(k**2) - mpmath.ellipe(phi0, k**2)))
        sol = ref.cantilever_tip_load(alpha)
        assert_allclose(sol.tip[:2], [float(x), float(y)], rtol=1e-13)
        assert_allclose(sol.modulus_m, float(k**2), rtol=1e-13)


@pytest.mark.parametrize("angle", [-math.pi / 2, -math.pi / 4, 3 * math.pi / 4])
@pytest.mark.parametrize("alpha", [0.5, 2.0, 10.0, 20.0])
def test_cantilever_tip_load_elliptic_vs_bvp(alpha, angle):
    el = ref.cantilever_tip_load(alpha, angle)
    bv = ref.cantilever_tip_load(alpha, angle, method="solve_bvp")
    assert el.method == "elliptic" and bv.method == "solve_bvp"
    assert_same(el, bv)
    assert_planar_equilibrium(el, tip_force=el.force[:2])
    assert_unit_speed(el)
    # bending energy of the closed form against quadrature of B theta'^2 / 2
    assert_allclose(el.bending_energy, gauss(lambda s: 0.5 * el.curvature(s) ** 2, 0, 1),
                    rtol=1e-12)


def test_cantilever_compressive_tip_load_buckles_past_pi2_over_4():
    straight = ref.cantilever_tip_load(2.0, math.pi)
    assert_allclose(straight.tip, [1.0, 0.0, 0.0], atol=1e-15)
    assert_allclose(straight.stability_eigenvalue(), math.pi**2 / 4 - 2.0, rtol=1e-9)
    bent = ref.cantilever_tip_load(10.0, math.pi)
    assert bent.tip[1] < 0 and bent.stability_eigenvalue() > 0
    assert_same(bent, ref.cantilever_tip_load(10.0, math.pi, method="solve_bvp"))
    assert_allclose(bent.critical_load, math.pi**2 / 4, rtol=1e-15)


def test_cantilever_tip_load_mirror_scaling_and_energy_derivative():
    a, b = ref.cantilever_tip_load(5.0, -0.7), ref.cantilever_tip_load(5.0, 0.7)
    assert_allclose(b.tip, a.tip * [1, -1, 1], rtol=1e-14, atol=1e-15)
    assert_allclose(b.energy, a.energy, rtol=1e-14)
    L, B = 2.0, 3.0
    c = ref.cantilever_tip_load(5.0, -0.7, L=L, B=B)
    assert_allclose(c.tip, L * a.tip, rtol=1e-13)
    assert_allclose(c.energy, B / L * a.energy, rtol=1e-13)
    assert_allclose(c.reactions["start"]["moment"], B / L * a.reactions["start"]["moment"],
                    rtol=1e-13)
    # envelope theorem: dE/dalpha = -(work)/alpha  (work is linear in the load)
    h = 1e-4
    dE = (ref.cantilever_tip_load(5.0 + h, -0.7).energy
          - ref.cantilever_tip_load(5.0 - h, -0.7).energy) / (2 * h)
    assert_allclose(dE, -a.load_work / 5.0, rtol=1e-7)


# ---------------------------------------------------------------- cantilever, end moment


def test_cantilever_end_moment_ring_and_bvp():
    ring = ref.cantilever_end_moment(2 * math.pi)
    assert_allclose(ring.tip, 0.0, atol=1e-15)
    assert_allclose(ring.tip_angle, 2 * math.pi, rtol=1e-15)
    assert_allclose(ring.energy, -2 * math.pi**2, rtol=1e-15)
    for m in (0.0, 1.3, -2.0, math.pi):
        el = ref.cantilever_end_moment(m, L=1.5, B=2.0)
        bv = ref.solve_planar_bvp(ref.ClampedEnd(), ref.FreeEnd(moment=el.moment[2]), 1.5, 2.0,
                                  theta_guess=lambda s: 0.5 * m * s)
        assert_same(el, bv)
        assert_planar_equilibrium(el, tip_moment=el.moment[2])
        assert_unit_speed(el)
    assert_allclose(ref.cantilever_end_moment(math.pi).tip[:2], [0.0, 2 / math.pi], atol=1e-15)


# ---------------------------------------------------------------- heavy cantilever


@pytest.mark.parametrize("angle", [-math.pi / 2, -math.pi / 4])
@pytest.mark.parametrize("w", [0.5, 3.0, 10.0])
def test_heavy_cantilever_bvp_vs_shooting(w, angle):
    bv = ref.heavy_cantilever(w, angle=angle)
    sh = ref.heavy_cantilever(w, angle=angle, method="shooting")
    assert bv.method == "solve_bvp" and sh.method == "shooting"
    assert_same(bv, sh)
    assert_planar_equilibrium(bv, q=bv.distributed_load[:2])
    assert_unit_speed(bv)
    assert_allclose(bv.load_work, bv.distributed_load[:2] @ gauss(bv.shape, 0, 1)[:2],
                    rtol=1e-11)


def test_heavy_cantilever_linear_limit_is_second_order():
    # tip deflection q L^4 / (8 B) with relative error O(w^2)
    err = {}
    for w in (0.01, 0.02):
        sol = ref.heavy_cantilever(w, L=2.0, B=3.0)
        err[w] = abs(sol.tip[1] / sol.linear_tip_deflection - 1.0)
    assert err[0.01] < 1e-4
    assert_allclose(err[0.02] / err[0.01], 4.0, rtol=1e-3)


# ---------------------------------------------------------------- Euler struts


def test_euler_clamped_published_values():
    sol = ref.euler_clamped(0.1)
    assert_allclose(sol.load, 41.57025579, rtol=1e-9)
    assert_allclose(sol.bending_energy, 4.050408892, rtol=1e-9)
    assert_allclose(sol.energy, sol.bending_energy, rtol=0)
    assert_allclose(sol.midspan_deflection, 0.1949243114, rtol=1e-9)
    assert_allclose(sol.critical_load, 4 * math.pi**2, rtol=1e-15)


@pytest.mark.parametrize("strut,delta", [(ref.euler_pinned, 0.1), (ref.euler_pinned, 1.3),
                                         (ref.euler_clamped, 0.1), (ref.euler_clamped, 0.5)])
def test_euler_elliptic_vs_bvp(strut, delta):
    el, bv = strut(delta), strut(delta, method="solve_bvp")
    assert_same(el, bv)
    for name in ("load", "midspan_deflection", "end_angle", "max_angle"):
        assert_allclose(getattr(el, name), getattr(bv, name), rtol=RTOL, atol=RTOL)
    assert_planar_equilibrium(el)
    assert_unit_speed(el)
    assert_allclose(el.tip, [1.0 - delta, 0.0, 0.0], atol=1e-13)
    assert_allclose(el.shape([1.0])[0], el.tip, atol=1e-13)
    assert_allclose(el.bending_energy, gauss(lambda s: 0.5 * el.curvature(s) ** 2, 0, 1),
                    rtol=1e-12)
    # stable, except the pinned strut with crossed pins (see the next test)
    assert (el.stability_eigenvalue() > 0) == (strut is ref.euler_clamped or delta < 1)


def test_euler_pinned_loses_stability_where_the_pins_coincide():
    # at delta = 1 the rigid rotation about the coincident pins is a zero mode; beyond it
    # (pins crossed) it is a negative one
    assert_allclose(ref.euler_pinned(1.0).stability_eigenvalue(), 0.0, atol=1e-9)
    assert ref.euler_pinned(0.99).stability_eigenvalue() > 0.1
    assert ref.euler_pinned(1.01).stability_eigenvalue() < -0.1


def test_euler_pinned_reactions_limits_and_castigliano():
    sol = ref.euler_pinned(0.3, L=2.0, B=5.0)
    P = sol.load
    assert_allclose(sol.reactions["start"]["force"], [P, 0, 0], atol=1e-12 * P)
    assert_allclose(sol.reactions["end"]["force"], [-P, 0, 0], atol=1e-12 * P)
    for end in ("start", "end"):
        assert_allclose(sol.reactions[end]["moment"], 0.0, atol=1e-12 * P)
    assert_allclose(sol.end_angle, sol.max_angle, rtol=1e-14)
    # dU/dDelta = P (displacement control)
    h = 1e-5
    dU = (ref.euler_pinned(0.3 + h, 2.0, 5.0).energy - ref.euler_pinned(0.3 - h, 2.0, 5.0).energy)
    assert_allclose(dU / (2 * h * 2.0), P, rtol=1e-7)
    # post-buckling: P / P_c = 1 + delta / 2 + O(delta^2)
    small = ref.euler_pinned(1e-5)
    assert_allclose((small.load / small.critical_load - 1.0) / 1e-5, 0.5, rtol=1e-4)
    crossed = ref.euler_pinned(1.5)
    assert crossed.tip[0] < 0 and crossed.end_angle > math.pi / 2


def test_euler_clamped_moments_and_self_contact():
    sol = ref.euler_clamped(0.4)
    Ms, Me = sol.reactions["start"]["moment"][2], sol.reactions["end"]["moment"][2]
    assert_allclose(Ms, -sol.B * sol.curvature([0.0])[0], rtol=1e-14)
    assert_allclose(Me, -Ms, rtol=1e-12)
    assert_allclose(-Ms, 2 * math.sqrt(sol.modulus_m) * math.sqrt(sol.load), rtol=1e-12)

    from scipy.optimize import brentq

    def lobe_gap(delta):  # x where theta first reaches pi/2, minus the symmetry axis x_L/2
        e = ref.euler_clamped(delta)
        s1 = brentq(lambda s: e.angle([s])[0] - math.pi / 2, 1e-9, 0.25, xtol=1e-15)
        return e.shape([s1])[0, 0] - e.tip[0] / 2

    assert_allclose(brentq(lobe_gap, 0.8, 0.9, xtol=1e-12), 0.8487, atol=5e-5)


def test_euler_critical_loads():
    assert_allclose(ref.euler_critical_load("pinned", 2.0, 3.0), math.pi**2 * 3 / 4, rtol=1e-15)
    assert_allclose(ref.euler_critical_load("clamped"), 4 * math.pi**2, rtol=1e-15)
    assert_allclose(ref.euler_critical_load("clamped-free"), math.pi**2 / 4, rtol=1e-15)
    assert_allclose(ref.euler_critical_load("clamped-pinned"), 20.190728556426, rtol=1e-12)


# ---------------------------------------------------------------- clamped planar elastica


def shoot_like(sol, digits=3):
    """Independent shooting, seeded with the bvp start values rounded to `digits` digits."""
    z = [sol.B * sol.curvature([0.0])[0], *sol.internal_force([0.0])[0, :2]]
    z = [float(f"{v:.{digits}g}") for v in z]
    start = ref.ClampedEnd((0.0, 0.0), float(sol.angle([0.0])[0]))
    end = ref.ClampedEnd(tuple(sol.tip[:2]), sol.tip_angle)
    return ref.shoot_planar(start, end, z, sol.L, sol.B)


@pytest.mark.parametrize("case", [ref.clamped_s_curve, ref.clamped_loop])
def test_clamped_named_cases_bvp_vs_shooting_and_stable(case):
    bv = case()
    assert_same(bv, shoot_like(bv))
    assert_same(bv, case(method="shooting"))
    assert_planar_equilibrium(bv)
    assert_unit_speed(bv)
    assert bv.stability_eigenvalue() > 1.0
    s = np.linspace(0, 1, 401)
    u = bv.shape(s)[:, :2]
    dist = np.linalg.norm(u[:, None] - u[None], axis=2)
    far = np.abs(np.arange(401)[:, None] - np.arange(401)[None]) > 40
    assert dist[far].min() > 0.04  # no self-crossing


def test_clamped_loop_turns_once_and_circle_limit():
    loop = ref.clamped_loop()
    assert_allclose(loop.tip_angle, 2 * math.pi, rtol=1e-12)
    assert_allclose(loop.tip[:2], [-0.1, 0.0], atol=1e-12)
    circle = ref.planar_elastica((0.0, 0.0), 2 * math.pi, L=2.0, B=3.0)
    R = 2.0 / (2 * math.pi)
    assert_allclose(circle.energy, 2 * math.pi**2 * 3.0 / 2.0, rtol=1e-10)
    assert_allclose(circle.reactions["start"]["force"], 0.0, atol=1e-9)
    assert_allclose(circle.reactions["start"]["moment"][2], -3.0 / R, rtol=1e-10)
    assert_allclose(circle.shape([0.5])[0, :2], [R, R], rtol=1e-10)


def test_symmetric_s_between_horizontal_clamps_at_half_half_is_a_saddle():
    sol = ref.planar_elastica((0.5, 0.5), 0.0, guess="s-curve")
    assert sol.stability_eigenvalue() < 0  # the symmetric S is a saddle: the minima are an asymmetric mirror pair


# ---------------------------------------------------------------- twisted rods


def test_greenhill_critical_twist():
    mpmath = pytest.importorskip("mpmath")
    x = ref.greenhill_critical_twist()
    assert_allclose(x, 8.9868, atol=5e-5)
    assert_allclose(x / 2, float(mpmath.findroot(lambda y: mpmath.tan(y) - y, 4.4934)),
                    rtol=1e-14)

    def det(x):  # clamped linear problem w = c0 + c1 s + c2 s^2 + c3 exp(i x s), L = 1
        e = np.exp(1j * x)
        A = np.array([[1, 0, 0, 1], [0, 1, 0, 1j * x], [1, 1, 1, e], [0, 1, 2, 1j * x * e]])
        return np.linalg.det(A)

    assert abs(det(x)) < 1e-12 * abs(det(x - 0.5))
    sol = ref.greenhill(1.0, L=2.0, B=1.5, C=0.8)
    assert_allclose(sol.critical_twist, x * 1.5 / 0.8, rtol=1e-15)
    assert_allclose(sol.critical_turns, x * 1.5 / 0.8 / (2 * math.pi), rtol=1e-15)
    assert sol.stable and not ref.greenhill(2.7, 2.0, 1.5, 0.8).stable


def test_greenhill_straight_rod_and_frames():
    sol = ref.greenhill(2.25, L=2.0, B=1.0, C=0.5)
    Th = 2 * math.pi * 2.25
    assert_allclose(sol.twist_energy, 0.5 * Th**2 / 4.0, rtol=1e-15)
    assert_allclose(sol.energy, sol.twist_energy, rtol=0)
    assert_allclose(sol.twisting_moment, 0.5 * Th / 2.0, rtol=1e-15)
    assert_allclose(sol.twist_angle, Th, rtol=1e-15)
    assert_allclose(sol.clamps["end"]["d2"], [0, math.cos(Th), math.sin(Th)], atol=1e-14)
    total = sum(r["moment"] for r in sol.reactions.values())
    assert_allclose(total, 0.0, atol=1e-14)
    F = sol.frames(np.linspace(0, 2, 9))
    assert_allclose(np.einsum("nij,nik->njk", F, F), np.broadcast_to(np.eye(3), F.shape),
                    atol=1e-14)


def kirchhoff_ivp(sol, n0, m0):
    """Isotropic Kirchhoff equations from s = 0 (u, t, d2, d3, n, m, int twist), rtol 1e-12."""
    B, C = sol.B, sol.C
    F0 = sol.frames([0.0])[0]

    def rhs(s, y):
        t, d2, d3, n, m = y[3:6], y[6:9], y[9:12], y[12:15], y[15:18]
        om = (m @ t / C) * t + (m @ d2 / B) * d2 + (m @ d3 / B) * d3
        return np.concatenate([t, np.cross(om, t), np.cross(om, d2), np.cross(om, d3),
                               np.zeros(3), -np.cross(t, n), [m @ t / C]])

    y0 = np.concatenate([sol.shape([0.0])[0], F0[:, 0], F0[:, 1], F0[:, 2], n0, m0, [0.0]])
    return solve_ivp(rhs, (0, sol.L), y0, method="DOP853", rtol=1e-12, atol=1e-12).y[:, -1]


@pytest.mark.parametrize("radius,pitch,omega,L,B,C", [(0.2, 0.3, 2.0, 1.0, 1.0, 1.0),
                                                      (0.1, -0.5, -3.0, 1.5, 2.0, 0.7),
                                                      (0.3, 0.0, 1.0, 2.0, 1.0, 1.0),
                                                      (0.15, 0.4, 7.0, 1.0, 1.0, 1.3)])
def test_helix_is_a_kirchhoff_equilibrium(radius, pitch, omega, L, B, C):
    h = ref.helix(radius, pitch, L, B, C, twist_rate=omega)
    start, end = h.reactions["start"], h.reactions["end"]
    y = kirchhoff_ivp(h, -start["force"], -start["moment"])
    FL = h.frames([L])[0]
    assert_allclose(y[0:3], h.tip, atol=1e-9)
    assert_allclose(y[3:12], np.concatenate([FL[:, 0], FL[:, 1], FL[:, 2]]), atol=1e-9)
    assert_allclose(y[12:15], end["force"], atol=1e-9)
    assert_allclose(y[15:18], end["moment"], atol=1e-9 * (B + C))
    assert_allclose(y[18], h.twist_angle, atol=1e-9)
    assert_allclose(h.twist_angle, omega * L, rtol=1e-15)
    # force magnitude, clamps, energy, global equilibrium
    kappa, tau = h.curvature, h.torsion
    assert_allclose(h.axial_force, (C * omega - B * tau) * math.hypot(kappa, tau), rtol=1e-14)
    assert_allclose(h.energy, 0.5 * L * (B * kappa**2 + C * omega**2), rtol=1e-14)
    assert_allclose(h.clamps["end"]["position"], h.tip, rtol=0, atol=0)
    assert_allclose(h.clamps["start"]["d2"], [-1.0, 0.0, 0.0], atol=1e-15)
    u0 = h.clamps["start"]["position"]
    moment = (start["moment"] + end["moment"] + np.cross(u0, start["force"])
              + np.cross(h.tip, end["force"]))
    assert_allclose(start["force"] + end["force"], 0.0, atol=1e-14)
    assert_allclose(moment, 0.0, atol=1e-12 * (B + C))
    # tangent = u', |u'| = 1, frames orthonormal and right-handed
    s, dh = np.linspace(0.01, L - 0.01, 11), 1e-5
    du = (h.shape(s + dh) - h.shape(s - dh)) / (2 * dh)
    F = h.frames(s)
    assert_allclose(du, F[:, :, 0], atol=1e-8)
    assert_allclose(np.linalg.norm(du, axis=1), 1.0, atol=1e-8)
    assert_allclose(np.einsum("nij,nik->njk", F, F), np.broadcast_to(np.eye(3), F.shape),
                    atol=1e-14)
    assert_allclose(np.linalg.det(F), 1.0, atol=1e-14)


def test_michell_ring_energy_equilibrium_and_threshold():
    r = ref.michell_ring(1.0, L=2.0, B=1.0, C=0.5)
    assert_allclose(r.energy, 2 * math.pi**2 * (1.0 + 0.5) / 2.0, rtol=1e-14)
    assert_allclose(r.twist_energy, 0.5 * 0.5 * (2 * math.pi / 2.0) ** 2 * 2.0, rtol=1e-14)
    assert_allclose(r.critical_twist, math.sqrt(3) * 1.0 / 0.5, rtol=1e-15)
    kappa = 2 * math.pi / r.L
    m0 = r.B * kappa * np.array([0, 0, 1.0]) + r.twisting_moment * np.array([1.0, 0, 0])
    y = kirchhoff_ivp(r, r.internal_force, m0)
    assert_allclose(y[0:3], 0.0, atol=1e-9)  # closes up, frame returns (integer Tw)
    assert_allclose(y[3:12], np.eye(3).T.ravel(), atol=1e-9)
    assert_allclose(y[18], r.twist_angle, atol=1e-9)
    assert r.reactions == {} and r.clamps == {}
    assert ref.michell_ring(1.7).stable and not ref.michell_ring(1.8).stable


# ---------------------------------------------------------------- input validation


@pytest.mark.parametrize("call,match", [
    (lambda: ref.cantilever_tip_load(-1.0), "alpha"),
    (lambda: ref.cantilever_tip_load(1.0, L=0.0), "L must be"),
    (lambda: ref.cantilever_tip_load(1.0, B=-2.0), "B must be"),
    (lambda: ref.cantilever_tip_load(1.0, angle=float("nan")), "angle"),
    (lambda: ref.cantilever_tip_load(1.0, method="fem"), "method"),
    (lambda: ref.heavy_cantilever(float("inf")), "w must"),
    (lambda: ref.euler_pinned(0.0), "delta"),
    (lambda: ref.euler_clamped(2.5), "delta"),
    (lambda: ref.euler_critical_load("free"), "bc must"),
    (lambda: ref.planar_elastica((2.0, 0.0), 0.0), "within distance L"),
    (lambda: ref.planar_elastica((0.5, 0.0), 0.0, guess="spiral"), "guess"),
    (lambda: ref.greenhill(1.0, C=0.0), "C must"),
    (lambda: ref.helix(-0.1, 0.2), "radius"),
    (lambda: ref.michell_ring(float("nan")), "twist_turns"),
    (lambda: ref.ClampedEnd((0.0, 0.0, 0.0)), "ClampedEnd.position"),
    (lambda: ref.cantilever_tip_load(1.0).shape([1.5]), r"s must lie in \[0, L\]"),
])
def test_bad_parameters_raise_value_error(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_failed_bvp_raises():
    with pytest.raises(RuntimeError, match="solve_bvp did not converge"):
        ref.solve_planar_bvp(ref.ClampedEnd(), ref.ClampedEnd((0.999999, 0.0), 20 * math.pi),
                             max_nodes=300)
