"""Tests of the 3D Kirchhoff references: the general solver (rodopt.references.kirchhoff3d)
and the references built on it or given in closed form (bend45, helical3d, torque).

Every reference is checked by a second, independent method: closed forms against the
solve_bvp solver (or the solver against the planar closed forms), linear theory
(Castigliano, Love) against the nonlinear solver at small loads, the clamped-guided
buckling condition against a direct 4x4 determinant and against the solver's lateral
compliance, and published finite-element values (approximate) for the 45-degree bend.

Tolerances (each justified where used): RTOL = 1e-9 where solve_bvp (tol 1e-10, residuals
relative to O(1) nondimensional states) meets a closed form; measured agreement is
1e-12 .. 1e-13.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.special import fresnel

from rodopt import references as ref

RTOL = 1e-9  # solve_bvp at tol 1e-10 against a closed form (measured: 1e-12 .. 1e-14)
GL_X, GL_W = np.polynomial.legendre.leggauss(60)


def gauss(f, a, b):
    x = 0.5 * (b - a) * (GL_X + 1.0) + a
    return 0.5 * (b - a) * np.tensordot(GL_W, f(x), axes=(0, 0))


def hat(u):
    """(m, 3) -> (m, 3, 3) cross-product matrices."""
    z = np.zeros(len(u))
    return np.stack([np.stack([z, -u[:, 2], u[:, 1]], -1), np.stack([u[:, 2], z, -u[:, 0]], -1),
                     np.stack([-u[:, 1], u[:, 0], z], -1)], -2)


def assert_kirchhoff(sol, q=(0.0, 0.0, 0.0), atol=1e-6):
    """``sol`` satisfies the rod equations pointwise, by central differences (h = 1e-4 L,
    truncation ~ h^2 |y'''| / 6 << atol): x' = t, R' = R [u_mat]x with u_mat = (tau, kappa2,
    kappa3), R^T m = (C (tau - tau^), B2 (kappa2 - kappa2^), B3 (kappa3 - kappa3^)),
    n' = -q, m' = -t x n; frames orthonormal and right-handed."""
    L = sol.L
    h = 1e-4 * L
    s = np.linspace(2 * h, L - 2 * h, 13)
    F = sol.frames(s)
    assert_allclose(np.einsum("mji,mjk->mik", F, F), np.broadcast_to(np.eye(3), F.shape), atol=1e-12)
    assert_allclose(np.linalg.det(F), 1.0, atol=1e-12)
    assert_allclose((sol.shape(s + h) - sol.shape(s - h)) / (2 * h), F[:, :, 0], atol=atol)
    k = sol.strains(s)
    u = np.column_stack([k[:, 2], k[:, 0], k[:, 1]])
    dF = (sol.frames(s + h) - sol.frames(s - h)) / (2 * h)
    scale = 1.0 + np.abs(u).max()
    assert_allclose(dF, F @ hat(u), atol=atol * scale)
    kh = sol.natural_strains(s)
    m_mat = np.einsum("mji,mj->mi", F, sol.internal_moment(s))
    expect = np.column_stack([sol.C * (k[:, 2] - kh[:, 2]), sol.B2 * (k[:, 0] - kh[:, 0]),
                              sol.B3 * (k[:, 1] - kh[:, 1])])
    mscale = 1.0 + np.abs(m_mat).max()
    assert_allclose(m_mat, expect, atol=1e-9 * mscale)
    n = sol.internal_force(s)
    dn = (sol.internal_force(s + h) - sol.internal_force(s - h)) / (2 * h)
    dm = (sol.internal_moment(s + h) - sol.internal_moment(s - h)) / (2 * h)
    nscale = 1.0 + np.abs(n).max() + np.linalg.norm(q) * L
    assert_allclose(dn, -np.broadcast_to(q, dn.shape), atol=atol * nscale)
    assert_allclose(dm, -np.cross(F[:, :, 0], n), atol=atol * nscale)


def assert_equilibrium(sol, force=(0.0, 0.0, 0.0), at=None, moment=(0.0, 0.0, 0.0), q=(0.0, 0.0, 0.0)):
    """Reactions plus dead loads: zero net force and zero net moment about the origin
    (load ``force`` applied at the point ``at``, couple ``moment``, load ``q`` per length)."""
    F, q = np.asarray(force, float), np.asarray(q, float)
    at = sol.tip if at is None else np.asarray(at)
    total_f = F + q * sol.L
    total_m = np.cross(at, F) + np.asarray(moment, float) + np.cross(gauss(sol.shape, 0.0, sol.L), q)
    points = {"start": sol.shape([0.0])[0], "end": sol.tip}
    for name, r in sol.reactions.items():
        total_f = total_f + r["force"]
        total_m = total_m + r["moment"] + np.cross(points[name], r["force"])
    scale = 1.0 + np.abs(F).max() + np.abs(q).max() * sol.L
    assert_allclose(total_f, 0.0, atol=1e-9 * scale)
    assert_allclose(total_m, 0.0, atol=1e-9 * scale * (sol.L + np.abs(sol.tip).max()))


class Geometry:
    """Only the shape and frames of a solution (sampled by the solver at its initial nodes):
    the solver must find forces and moments itself."""

    def __init__(self, sol):
        self.shape, self.frames = sol.shape, sol.frames


# --- the general solver against planar references ---------------------------------------

def test_solver_matches_planar_tip_load_cantilever():
    """In-plane tip force on a straight anisotropic rod: the bending about d3 = e_z is the
    planar elastica (B = B3), whatever B2 and C; closed form (elliptic integrals)."""
    planar = ref.cantilever_tip_load(2.0, angle=-1.2, L=1.5, B=0.8)
    F = planar.reactions["start"]["force"] * -1
    sol = ref.solve_kirchhoff3d(ref.SpatialFreeEnd(force=F), 1.5, B2=2.0, B3=0.8, C=0.5)
    assert_allclose(sol.tip, planar.tip, rtol=0, atol=RTOL * 1.5)
    assert_allclose(sol.energy, planar.energy, rtol=RTOL)
    assert_allclose(sol.reactions["start"]["moment"], planar.reactions["start"]["moment"], atol=RTOL)
    assert sol.twist_energy == 0.0 and abs(sol.twist_angle) < 1e-14
    assert_kirchhoff(sol)
    assert_equilibrium(sol, force=F)


def test_solver_matches_planar_heavy_cantilever():
    """Uniform dead load q: against the planar shooting reference (independent method)."""
    planar = ref.heavy_cantilever(3.0, L=1.2, B=0.9, method="shooting")
    q = np.asarray(planar.distributed_load)
    sol = ref.solve_kirchhoff3d(ref.SpatialFreeEnd(), 1.2, B2=1.7, B3=0.9, C=0.6, q=q)
    assert_allclose(sol.tip, planar.tip, rtol=0, atol=RTOL * 1.2)
    assert_allclose(sol.energy, planar.energy, rtol=RTOL)
    assert_allclose(sol.load_work, planar.load_work, rtol=RTOL)
    assert_kirchhoff(sol, q=q)
    assert_equilibrium(sol, q=q)


def test_callable_natural_curvature_is_a_clothoid():
    """kappa3^(s) = c s, unloaded and started straight: the equilibrium is the natural
    clothoid x + i y = sqrt(pi/c) (C + i S)(s sqrt(c/pi)) (Fresnel integrals), energy 0."""
    c, L = 3.0, 1.4
    sol = ref.solve_kirchhoff3d(ref.SpatialFreeEnd(), L, 1.0, 2.0, 0.7, kappa3=lambda s: c * s,
                                guess="straight")
    s = np.linspace(0.0, L, 15)
    S, Cf = fresnel(s * math.sqrt(c / math.pi))
    expect = math.sqrt(math.pi / c) * np.column_stack([Cf, S, 0 * s])
    assert_allclose(sol.shape(s), expect, atol=RTOL * L)
    assert sol.energy == 0.0 and np.all(sol.reactions["start"]["force"] == 0.0)
    assert_allclose(sol.strains(s)[:, 1], c * s, atol=1e-12)


def test_helix_clamped_both_ends_matches_closed_form():
    """The isotropic helix of twisted.helix (a closed form) between its own end clamps:
    the solver, started from its geometry only, finds its internal force and moments,
    hence the reactions of both clamps (the clamp-end convention)."""
    hx = ref.helix(0.4, 0.3, L=2.0, B=1.0, C=0.7, twist_rate=0.5)
    start = ref.SpatialClamp(hx.shape([0.0])[0], hx.frames([0.0])[0])
    sol = ref.solve_kirchhoff3d(ref.SpatialClamp(hx.tip, hx.frames([hx.L])[0]), hx.L, 1.0, 1.0, 0.7,
                                start=start, guess=Geometry(hx), nodes=21)
    for end in ("start", "end"):
        for k in ("force", "moment"):
            assert_allclose(sol.reactions[end][k], hx.reactions[end][k], atol=RTOL)
    assert_allclose(sol.energy, hx.energy, rtol=RTOL)
    assert_allclose(sol.twist_angle, hx.twist_angle, rtol=RTOL)
    s = np.linspace(0.0, hx.L, 9)
    assert_allclose(sol.shape(s), hx.shape(s), atol=RTOL)


# --- natural helix -----------------------------------------------------------------------

@pytest.mark.parametrize("d2", ["normal", "binormal"])
def test_natural_helix_unloaded_is_its_natural_shape(d2):
    """Anisotropic rod (B2 != B3 != C) whose natural shape is a helix, clamped and free:
    the closed form satisfies the rod equations with the natural strains; the solver,
    started from a *straight* rod, returns the helix with zero energy and reactions."""
    nh = ref.natural_helix(0.8, 0.6, 4.0, B2=1.0, B3=2.0, C=0.7, d2=d2)
    assert_kirchhoff(nh)
    k2, k3, tw = nh.natural
    assert (k2, k3) == ((0.0, nh.curvature) if d2 == "normal" else (nh.curvature, 0.0)) and tw == nh.torsion
    start = ref.SpatialClamp(nh.shape([0.0])[0], nh.frames([0.0])[0])
    sol = ref.solve_kirchhoff3d(ref.SpatialFreeEnd(), nh.L, 1.0, 2.0, 0.7, start=start, kappa2=k2, kappa3=k3,
                                tau=tw, guess="straight")
    assert abs(sol.energy) < 1e-20 and abs(sol.load_work) == 0.0
    for k in ("force", "moment"):
        assert_allclose(sol.reactions["start"][k], 0.0, atol=1e-12)
    s = np.linspace(0.0, nh.L, 11)
    assert_allclose(sol.shape(s), nh.shape(s), atol=RTOL)
    assert_allclose(sol.frames(s), nh.frames(s), atol=RTOL)
    assert_allclose(sol.twist_angle, nh.twist_angle, rtol=RTOL)


# --- the 45-degree bend -------------------------------------------------------------------

def test_bend45_small_load_matches_castigliano():
    """Linear theory of the curved cantilever (Castigliano, exact for the linearised rod).
    delta_z(P) is odd in P: delta_z / P = c1 + c3 P^2, measured relative deviation
    6e-6 at P = 1; Richardson with P = 0.5 and 1 removes c3, leaving O(P^4) ~ 1e-10 and
    the solver's ~1e-12 (rtol 1e-9). In-plane displacements are O(P^2): ratio 4."""
    a, b = ref.bend45(0.5), ref.bend45(1.0)
    c1 = (4 * a.displacement[2] / 0.5 - b.displacement[2] / 1.0) / 3.0
    assert_allclose(c1, b.linear_deflection / 1.0, rtol=1e-9)  # measured 2e-11
    assert_allclose(b.displacement[2], b.linear_deflection, rtol=2e-5)  # the raw small-load value
    assert_allclose(b.displacement[:2] / a.displacement[:2], 4.0, rtol=1e-3)
    J = ref.bend45(1.0, J=1 / 6)
    assert_allclose(J.displacement[2], ref.bend45_linear_deflection(1.0, C=0.5e7 / 6), rtol=2e-5)


@pytest.mark.parametrize("P", [300.0, 450.0, 600.0])
def test_bend45_published_tip_positions(P):
    """Large loads against published finite elements (extensible, shearable, few elements;
    APPROXIMATE: Simo & Vu-Quoc 1986 quoted from memory, Bathe & Bolourchi 1979 and
    BeamDyn 2015 as reproduced in NREL's documentation). With J = 1/6 (as the benchmark
    is run) we differ by 0.06 .. 0.11 from Simo & Vu-Quoc and by <= 0.22 from the others,
    the published values differing among themselves by up to 0.2 (1.3 % of the smallest
    component, 15.8): tested at 1 % per component against Simo & Vu-Quoc and 0.5 (0.5 %
    of R) against the 3-figure values. The default Saint-Venant J = 0.1406 softens the
    rod in torsion and moves the tip by ~0.3: tested within 1 % of R. solve_bvp at
    tol 1e-8 (tip to ~1e-6, far inside these tolerances) keeps the mesh small."""
    sol = ref.bend45(P, J=1 / 6, tol=1e-8)
    sv = np.array(ref.BEND45_PUBLISHED["Simo & Vu-Quoc 1986"][P])
    assert_allclose(sol.tip, sv, rtol=0.01)
    assert sol.published["Simo & Vu-Quoc 1986"] == tuple(sv)
    if P == 600.0:
        for src in ("Bathe & Bolourchi 1979", "Wang et al. 2015 (BeamDyn)"):
            assert np.max(np.abs(sol.tip - np.array(ref.BEND45_PUBLISHED[src][P]))) < 0.5
        assert_equilibrium(sol, force=(0.0, 0.0, P))
        default = ref.bend45(P, tol=1e-8)
        assert default.torsion_constant == 0.1406
        assert np.max(np.abs(default.tip - sv)) < 0.01 * default.radius
        assert_kirchhoff(default, atol=1e-5)


def test_bend45_energy_is_stationary():
    """dE/dP = -(tip . e_z) for a dead load (the energy includes the natural-shape terms;
    envelope theorem). Central difference with dP = 0.5 at P = 300: truncation
    dP^2 |z'''| / 6 ~ 3e-7 relative (measured 1.2e-6 with dP = 1); the solver's energy
    error ~1e-10 |E| / dP ~ 2e-8 relative: rtol 1e-6."""
    dP, P = 0.5, 300.0
    lo, hi, mid = ref.bend45(P - dP), ref.bend45(P + dP), ref.bend45(P)
    assert_allclose((hi.energy - lo.energy) / (2 * dP), -mid.tip[2], rtol=1e-6)
    assert_allclose(mid.energy, mid.bending_energy + mid.twist_energy - P * mid.tip[2], rtol=1e-12)


# --- helical spring ------------------------------------------------------------------------

@pytest.mark.parametrize("d2", ["normal", "binormal"])
def test_helical_spring_small_load_matches_love(d2):
    """Love's axial deflection and end rotation (Castigliano on the linearised rod, exact
    for the rigid-arm load of helical_spring). delta(F) = c1 F + c2 F^2 + c3 F^3: the
    central difference (delta(F) - delta(-F)) / 2 leaves c3 F^3, relative O(F^2). Measured
    at F = 3e-4 (half a turn): one-sided deviations 2.5e-4 (delta) and 3.6e-3 (rotation),
    central ones 2.5e-7 and 4e-7 (9 times those at F = 1e-4: the F^2 law), the solver's
    ~1e-11 absolute on phi ~ 1e-4 adding 1e-7: rtol 1e-5. The osculating-plane bending
    stiffness is B3 (d2 = normal) or B2 (d2 = binormal)."""
    F, B2, B3, C = 3e-4, 1.0, 1.5, 0.8
    kw = dict(radius=1.0, pitch=1.0, L=3.0, B2=B2, B3=B3, C=C, d2=d2)
    p, m = ref.helical_spring(F, **kw), ref.helical_spring(-F, **kw)
    delta = 0.5 * (p.axial_deflection - m.axial_deflection)
    phi = 0.5 * (p.end_rotation - m.end_rotation)
    Bb = B3 if d2 == "normal" else B2
    alpha = math.atan2(1.0 / (2 * math.pi), 1.0)
    love_d, love_phi = ref.love_spring_deflection(F, 1.0, alpha, 3.0, Bb, C)
    assert_allclose(delta, love_d, rtol=1e-5)
    assert_allclose(phi, love_phi, rtol=1e-5)
    assert_allclose(p.love_deflection, love_d, rtol=1e-14)
    assert_allclose(p.love_stiffness * p.love_deflection, F, rtol=1e-14)
    # the load acts on the axis, through the arm: global equilibrium about the origin
    assert_allclose(p.load_point[:2], 0.0, atol=2 * abs(love_d) + 1e-3)  # near the axis
    assert_equilibrium(p, force=(0.0, 0.0, F), at=p.load_point)


def test_helical_spring_large_load_equilibrium_and_energy():
    """At a finite load (delta = 0.28 r, 5 % below Love's linear value) the solution is a
    rod equilibrium, loads and reactions balance, and dE/dF = -(load point . e_z)
    (central difference, truncation dF^2 |z'''| / 6: measured 7e-7 at dF = 1e-3, so
    2e-7 at the dF = 5e-4 used)."""
    kw = dict(radius=1.0, pitch=1.0, L=3.0)
    F, dF = 0.1, 5e-4
    sol = ref.helical_spring(F, **kw)
    assert_kirchhoff(sol)
    assert_equilibrium(sol, force=(0.0, 0.0, F), at=sol.load_point)
    lo, hi = ref.helical_spring(F - dF, **kw), ref.helical_spring(F + dF, **kw)
    assert_allclose((hi.energy - lo.energy) / (2 * dF), -sol.load_point[2], rtol=1e-6)
    assert sol.axial_deflection < sol.love_deflection  # the spring stiffens as it opens


# --- terminal couple ---------------------------------------------------------------------

def test_end_moment_helix_closed_form_vs_bvp():
    """B2 = B3 = C: a couple M makes a helix about M. The solver, clamped at the closed
    form's end (position and frame) and started from its geometry at 11 nodes only, finds
    n = 0 and m = M: reactions, shape, frames and energies to 1e-9 (measured 1e-13)."""
    M, L, B = np.array([1.0, 1.5, -0.8]), 1.3, 0.9
    em = ref.end_moment_helix(M, L=L, B=B)
    assert_kirchhoff(em)
    assert_equilibrium(em, moment=M)
    w = np.linalg.norm(M) / B
    assert_allclose(em.energy, -np.dot(M, M) * L / (2 * B), rtol=1e-14)
    assert_allclose(em.rotation_vector, w * L * M / np.linalg.norm(M), rtol=1e-14)
    # the helix: constant distance helix_radius from its axis through axis_point along M
    k = M / np.linalg.norm(M)
    rel = em.shape(np.linspace(0, L, 7)) - em.axis_point
    assert_allclose(np.linalg.norm(rel - np.outer(rel @ k, k), axis=1), em.helix_radius, rtol=1e-12)
    sol = ref.solve_kirchhoff3d(ref.SpatialClamp(em.tip, em.frames([L])[0]), L, B, B, B,
                                guess=Geometry(em), nodes=11)
    assert_allclose(sol.reactions["end"]["moment"], M, atol=1e-8)
    assert_allclose(sol.reactions["end"]["force"], 0.0, atol=1e-8)
    assert_allclose(sol.reactions["start"]["moment"], -M, atol=1e-8)
    s = np.linspace(0.0, L, 11)
    assert_allclose(sol.shape(s), em.shape(s), atol=1e-8)
    assert_allclose(sol.frames(s), em.frames(s), atol=1e-8)
    assert_allclose(sol.bending_energy + sol.twist_energy, em.bending_energy + em.twist_energy, rtol=1e-8)
    assert_allclose(sol.bending_energy, em.bending_energy, rtol=1e-8)


# --- twisted rod under torque -----------------------------------------------------------

def _det4(M, T, L=1.0, B=1.0):
    """The clamped-guided determinant of w = a + b s + c e^{l1 s} + d e^{l2 s},
    B l^2 - i M l - T = 0 (independent of the module's reduction to a real condition)."""
    lam = np.roots([B, -1j * M, -T])
    A = np.zeros((4, 4), complex)
    for r, (s, der) in enumerate([(0.0, 0), (0.0, 1), (L, 0), (L, 1)]):
        A[r, 0] = 1.0 if der == 0 else 0.0
        A[r, 1] = s if der == 0 else 1.0
        A[r, 2:] = lam**der * np.exp(lam * s)
    return np.linalg.det(A)


def test_critical_torque_limits_and_determinant():
    """M_c(0) is Greenhill's 8.98682 B/L; M_c -> 0 at the clamped Euler load
    -T = 4 pi^2 B/L^2 (M_c ~ (2/sqrt 3) sqrt(eps), 0.0 beyond); and at every M_c the
    direct 4x4 determinant vanishes (|det| < 1e-10 |det(1.001 M_c)|, the determinant
    being O(1) there)."""
    assert_allclose(ref.critical_torque(0.0), ref.greenhill_critical_twist(), rtol=1e-14)
    assert_allclose(ref.critical_torque(0.0, L=2.0, B=3.0), ref.greenhill_critical_twist() * 3.0 / 2.0, rtol=1e-14)
    assert_allclose(ref.critical_torque(-4 * math.pi**2 + 1e-6), 2 / math.sqrt(3) * 1e-3, rtol=1e-5)
    assert ref.critical_torque(-4 * math.pi**2 - 1.0) == 0.0
    for T in (-30.0, -10.0, 5.0, 30.0, 100.0):
        Mc = ref.critical_torque(T)
        assert abs(_det4(Mc, T)) < 1e-10 * abs(_det4(1.001 * Mc, T))
        assert abs(ref.torque_tension_condition(Mc, T)) < 1e-12
    assert ref.critical_torque(5.0) > ref.critical_torque(0.0) > ref.critical_torque(-10.0)  # tension stiffens


def test_twisted_under_torque_straight_branch_vs_bvp():
    """The straight twisted rod under a dead torque and tension: the solver (guided end,
    started from the untwisted straight rod) finds the twist M s / C, the clamp reaction
    and the energy -M^2 L / 2C - T L with the torque's work M phi."""
    M, T, L, B, C = 4.0, 2.0, 1.3, 1.1, 0.8
    tw = ref.twisted_under_torque(M, T, L, B, C)
    assert_kirchhoff(tw)
    assert_equilibrium(tw, force=(T, 0.0, 0.0), moment=(M, 0.0, 0.0))
    sol = ref.solve_kirchhoff3d(ref.SpatialGuidedEnd(axis=(1, 0, 0), tension=T, torque=M), L, B, B, C,
                                guess="straight")
    assert_allclose(tw.energy, -M**2 * L / (2 * C) - T * L, rtol=1e-14)
    assert_allclose(sol.energy, tw.energy, rtol=RTOL)
    assert_allclose(sol.loads["end_rotation"], tw.end_rotation, rtol=RTOL)
    for end in ("start", "end"):
        for k in ("force", "moment"):
            assert_allclose(sol.reactions[end][k], tw.reactions[end][k], atol=RTOL * M)
    s = np.linspace(0.0, L, 9)
    assert_allclose(sol.frames(s), tw.frames(s), atol=RTOL)
    assert tw.stable and tw.critical_torque == ref.critical_torque(T, L, B)


@pytest.mark.parametrize("T", [0.0, 6.0])
def test_critical_torque_vs_bvp_lateral_compliance(T):
    """Second method for M_c: the nonlinear solver's lateral compliance of the straight
    rod. Offsetting the guide by d e_y (d = 1e-6 L) needs a lateral guide force f e_y
    (exactly parallel: the system is conservative and axisymmetric); the compliance d/f
    passes through 0 exactly where the linearised clamped-guided problem has a nontrivial
    solution, its sign changing as the straight rod passes the conjugate point: just
    above M_c the straight rod is unstable (it buckles). A cubic through d/f at
    M_c (1 -+ 0.5 %, 1 -+ 1 %) has its root at M_c to 6e-8 (T = 0) and 3e-7 (T = 6)
    relative, errors of the fit itself (they drop 16-fold from the -+1 %, -+2 % points:
    h^4); the offset's nonlinearity (d x amplification 200 / L)^2 ~ 4e-8 and the solver's
    force error are smaller: tested at 1e-6. C = 3 keeps the twist, hence the mesh, small."""
    L, B, C, d = 1.0, 1.0, 3.0, 1e-6
    Mc = ref.critical_torque(T, L, B)
    Ms = Mc * np.array([0.99, 0.995, 1.005, 1.01])
    comp = []
    for M in Ms:
        straight = ref.twisted_under_torque(M, T, L, B, C)
        sol = ref.solve_kirchhoff3d(ref.SpatialGuidedEnd(axis=(1, 0, 0), point=(0, d, 0), tension=T, torque=M),
                                    L, B, B, C, guess=straight, nodes=41)
        f = sol.reactions["end"]["force"]
        assert abs(f[2]) < 1e-9 * abs(f[1])
        comp.append(d / f[1])
    comp = np.array(comp)
    assert np.all(comp[:2] < 0) and np.all(comp[2:] > 0)
    roots = np.roots(np.polyfit(Ms / Mc - 1.0, comp, 3))
    root = roots[np.argmin(np.abs(roots))]
    assert abs(root.imag) < 1e-12 and abs(root.real) < 1e-6
    assert ref.twisted_under_torque(0.99 * Mc, T, L, B, C).stable
    assert not ref.twisted_under_torque(1.01 * Mc, T, L, B, C).stable


# --- input validation ----------------------------------------------------------------------

@pytest.mark.parametrize("call, field", [
    (lambda: ref.solve_kirchhoff3d(ref.SpatialFreeEnd(), L=-1.0), "L must"),
    (lambda: ref.solve_kirchhoff3d(ref.SpatialFreeEnd(), B3=0.0), "B3 must"),
    (lambda: ref.solve_kirchhoff3d("free"), "end must"),
    (lambda: ref.solve_kirchhoff3d(ref.SpatialFreeEnd(), q=(1.0, 2.0)), "q must"),
    (lambda: ref.solve_kirchhoff3d(ref.SpatialFreeEnd(), load_steps=0), "load_steps must"),
    (lambda: ref.solve_kirchhoff3d(ref.SpatialFreeEnd(), guess="bent"), "guess must"),
    (lambda: ref.solve_kirchhoff3d(ref.SpatialFreeEnd(), kappa3=lambda s: np.nan * s), "kappa3"),
    (lambda: ref.solve_kirchhoff3d(ref.SpatialFreeEnd(), kappa2=lambda s: np.ones(2)), "kappa2"),
    (lambda: ref.solve_kirchhoff3d(ref.SpatialFreeEnd(), tau=math.nan), "tau must"),
    (lambda: ref.solve_kirchhoff3d(ref.SpatialClamp((1, 0, 0)), load_steps=2), "load_steps must"),
    (lambda: ref.SpatialClamp(frame=2 * np.eye(3)), "SpatialClamp.frame"),
    (lambda: ref.SpatialClamp(frame=np.diag([1.0, 1.0, -1.0])), "SpatialClamp.frame"),
    (lambda: ref.SpatialClamp(position=(0, math.inf, 0)), "SpatialClamp.position"),
    (lambda: ref.SpatialFreeEnd(force=(1, 2)), "SpatialFreeEnd.force"),
    (lambda: ref.SpatialGuidedEnd(axis=(0, 0, 0)), "SpatialGuidedEnd.axis"),
    (lambda: ref.SpatialGuidedEnd(torque=math.nan), "SpatialGuidedEnd.torque"),
    (lambda: ref.bend45(math.nan), "P must"),
    (lambda: ref.bend45(300.0, J=-1.0), "J must"),
    (lambda: ref.bend45(300.0, nu=0.7), "nu must"),
    (lambda: ref.natural_helix(radius=0.0), "radius must"),
    (lambda: ref.natural_helix(d2="tangent"), "d2 must"),
    (lambda: ref.helical_spring(math.inf), "F must"),
    (lambda: ref.end_moment_helix((1.0, 2.0)), "M must"),
    (lambda: ref.end_moment_helix((1.0, 2.0, 0.0), B=-1.0), "B must"),
    (lambda: ref.twisted_under_torque(1.0, C=0.0), "C must"),
    (lambda: ref.critical_torque(math.inf), "T must"),
])
def test_invalid_input_names_the_field(call, field):
    with pytest.raises(ValueError, match=field):
        call()


def test_straight_guess_between_clamps_is_explained():
    with pytest.raises(RuntimeError, match="straight guess between two clamps"):
        ref.solve_kirchhoff3d(ref.SpatialClamp((0.9, 0.1, 0.0)), guess="straight")
