"""Tests of the discrete geometry of a polygonal rod, ``rodopt.discrete.geometry`` (paper,
subsections "Discrete rods" and "Bishop frame"): edges, lengths, tangents, turning
angles, the perpendicular, parallel transport, the twist between two edge frames, and the
Bishop and material frames — in numpy and on CasADi symbols.

Grouping: one test per geometry function or identity; the energy built on top of them is
tested in test_energy.py.  Every random input comes from ``np.random.default_rng(seed)``
with a fixed seed.
"""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from helpers import random_polygon

from rodopt.discrete import geometry as geo


def rot_about(t, b2, b3, phi):
    return np.cos(phi)[..., None] * b2 + np.sin(phi)[..., None] * b3


# ------------------------------------------------ edges, lengths, tangents, turning angles
def test_edges_lengths_tangents_of_a_regular_helix():
    """Nodes at equal parameter steps d on the helix (a cos k, a sin k, b k): every edge
    has the closed-form chord length and turning angle."""
    a, b, d, N = 0.8, 0.35, 0.4, 12
    k = np.arange(N + 1) * d
    X = np.column_stack([a * np.cos(k), a * np.sin(k), b * k])
    e = geo.edges(X)
    assert e.shape == (N, 3)
    np.testing.assert_allclose(e, X[1:] - X[:-1], rtol=0, atol=0)
    chord = np.sqrt(4 * a**2 * np.sin(d / 2) ** 2 + (b * d) ** 2)
    # O(1) coordinates: a few ulp
    np.testing.assert_allclose(geo.lengths(X), chord, rtol=1e-14)
    t = geo.tangents(X)
    np.testing.assert_allclose(np.linalg.norm(t, axis=1), 1.0, rtol=0, atol=1e-15)
    np.testing.assert_allclose(t * chord, e, rtol=0, atol=1e-15)
    # t_i·t_{i+1} = (4a² sin²(d/2) cos d + (bd)²) / chord²
    cos_psi = (4 * a**2 * np.sin(d / 2) ** 2 * np.cos(d) + (b * d) ** 2) / chord**2
    psi = geo.turning_angles(X)
    assert psi.shape == (N - 1,)
    # ψ ≈ 0.36: arccos is well conditioned there, ~1e-15
    np.testing.assert_allclose(psi, np.arccos(cos_psi), rtol=1e-12)


@pytest.mark.parametrize("psi", [1e-9, 1e-4, 1.0, np.pi - 1e-4, np.pi - 1e-9])
def test_turning_angle_accurate_near_zero_and_pi(psi):
    """atan2(|t×t'|, t·t') keeps full relative accuracy near ψ = 0 and in π − ψ near π,
    where arccos(t·t') loses half the digits (arccos(1 − 5e-19) = 0)."""
    X = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0 + np.cos(psi), np.sin(psi), 0.0]])
    got = geo.turning_angles(X)[0]
    # the only rounding is that of cos ψ, sin ψ and one subtraction: ~eps relative in
    # ψ and in π − ψ
    assert got == pytest.approx(psi, rel=1e-12)
    assert np.pi - got == pytest.approx(np.pi - psi, rel=1e-7)


# --------------------------------------------------------------------------- perpendicular
def test_perpendicular():
    """A unit vector perpendicular to v: +z projected, or +x within ~26° of the z axis."""
    rng = np.random.default_rng(800)
    v = rng.normal(size=(500, 3))
    v /= np.linalg.norm(v, axis=1)[:, None]
    v[:3] = [[0, 0, 1.0], [0, 0, -1.0], [0.0, np.sqrt(1 - 0.9**2), 0.9]]  # on and at the switch
    w = geo.perpendicular(v)
    np.testing.assert_allclose(np.linalg.norm(w, axis=1), 1.0, rtol=0, atol=1e-15)
    np.testing.assert_allclose(np.sum(w * v, axis=1), 0.0, rtol=0, atol=1e-15)
    # which reference it projected: w lies in the plane of v and that reference
    ref = np.where(np.abs(v[:, 2:3]) < 0.9, [0.0, 0.0, 1.0], [1.0, 0.0, 0.0])
    np.testing.assert_allclose(np.einsum("ij,ij->i", np.cross(v, ref), w), 0.0, rtol=0, atol=1e-15)
    assert np.all(np.sum(w * ref, axis=1) > 0.43)  # cos 64°: never a degenerate projection
    np.testing.assert_allclose(w[0], [1.0, 0.0, 0.0], rtol=0, atol=0)
    # a single (3,) vector gives the same as the batch
    np.testing.assert_allclose(geo.perpendicular(v[7]), w[7], rtol=0, atol=0)


# ------------------------------------------------------------------------------- transport
def test_transport():
    rng = np.random.default_rng(42)
    n = 200
    ta = rng.normal(size=(n, 3))
    ta /= np.linalg.norm(ta, axis=1)[:, None]
    tb = ta + rng.normal(scale=0.8, size=(n, 3))  # angles up to ~150°
    tb /= np.linalg.norm(tb, axis=1)[:, None]
    assert np.min(np.sum(ta * tb, axis=1)) > -0.95
    v, w = rng.normal(size=(n, 3)), rng.normal(size=(n, 3))
    P = lambda x: geo.transport(x, ta, tb)  # noqa: E731
    # Rodrigues rotation with (1 + c)^{-1}, c ≥ −0.95: error ≲ 20 eps.
    tol = 1e-13
    np.testing.assert_allclose(P(ta), tb, rtol=0, atol=tol)
    np.testing.assert_allclose(np.linalg.norm(P(v), axis=1), np.linalg.norm(v, axis=1),
                               rtol=tol)
    np.testing.assert_allclose(np.sum(P(v) * P(w), axis=1), np.sum(v * w, axis=1),
                               rtol=0, atol=tol * 10)
    np.testing.assert_allclose(P(np.cross(v, w)), np.cross(P(v), P(w)), rtol=0,
                               atol=tol * 10)  # proper rotation (det +1)
    k = np.cross(ta, tb)
    np.testing.assert_allclose(P(k), k, rtol=0, atol=tol)  # axis fixed: minimal rotation
    # Identity for ta = tb.
    np.testing.assert_allclose(geo.transport(v, ta, ta), v, rtol=0, atol=1e-15)


# ----------------------------------------------------------------------------- frame twist
@pytest.mark.parametrize("seed", [0, 1])
def test_frame_twist_recovers_rotation_angle(seed):
    rng = np.random.default_rng(400 + seed)
    N = 30
    X = random_polygon(rng, N, max_turn=2.0)
    B = geo.bishop_frames(X)
    t, b2, b3 = B[:, :, 0], B[:, :, 1], B[:, :, 2]
    phis = np.linspace(-np.pi + 1e-3, np.pi - 1e-3, 41)
    for phi in phis:
        ph = np.full(N, phi)
        d = rot_about(t, b2, b3, ph)
        # same edge: Bishop frame vs itself rotated by φ (atan2 of O(1) args: ~eps)
        np.testing.assert_allclose(geo.frame_twist(t, b2, t, d), ph, rtol=0, atol=1e-14)
        # consecutive edges: Bishop b2_i vs Bishop b2_{i+1} rotated by φ
        np.testing.assert_allclose(geo.frame_twist(t[:-1], b2[:-1], t[1:], d[1:]), ph[1:],
                                   rtol=0, atol=1e-13)
    # Sign convention: positive φ is a right-handed rotation about t (b2 → b3).
    assert geo.frame_twist(t[0], b2[0], t[0], b3[0]) == pytest.approx(np.pi / 2, abs=1e-15)


# --------------------------------------------------------------- Bishop and material frames
@pytest.mark.parametrize("seed,N", [(0, 25), (1, 25), (2, 25), (3, 2000)])
def test_bishop_frames(seed, N):
    rng = np.random.default_rng(300 + seed)
    X = random_polygon(rng, N, max_turn=2.0)
    F = geo.bishop_frames(X)
    t = geo.tangents(X)
    assert F.shape == (N, 3, 3)
    # Orthonormal, right-handed, first column the tangent (re-normalised each step).
    np.testing.assert_allclose(np.einsum("nji,njk->nik", F, F),
                               np.broadcast_to(np.eye(3), (N, 3, 3)), rtol=0, atol=1e-14)
    np.testing.assert_allclose(np.linalg.det(F), 1.0, rtol=0, atol=1e-14)
    np.testing.assert_allclose(F[:, :, 0], t, rtol=0, atol=1e-15)
    # the default first director is the perpendicular of the first tangent
    np.testing.assert_allclose(F[0, :, 1], geo.perpendicular(t[0]), rtol=0, atol=1e-15)
    # Frame i is a product of i − 1 rotations: round-off grows at worst ~N·eps
    # (observed 1.4e-14 at N = 2000), hence this tolerance.
    tol = 1e-14 + 1e-16 * N
    # Defining property: b2_{i+1} is the parallel transport of b2_i.
    np.testing.assert_allclose(F[1:, :, 1], geo.transport(F[:-1, :, 1], t[:-1], t[1:]),
                               rtol=0, atol=tol)
    # ... hence zero twist between consecutive Bishop frames.
    np.testing.assert_allclose(geo.frame_twists(F), 0.0, rtol=0, atol=tol)
    # The (vectorised) frames equal a plain sequential transport b ← P_i b from edge 1.
    b = F[0, :, 1].copy()
    seq = [b]
    for i in range(1, N):
        b = geo.transport(b, t[i - 1], t[i])
        b = b - (b @ t[i]) * t[i]
        b = b / np.linalg.norm(b)
        seq.append(b)
    np.testing.assert_allclose(F[:, :, 1], np.array(seq), rtol=0, atol=tol)
    # d2_first is honoured (projected on t_1⊥ and normalised).
    ref = rng.normal(size=3)
    G = geo.bishop_frames(X, ref)
    p = ref - (ref @ t[0]) * t[0]
    np.testing.assert_allclose(G[0, :, 1], p / np.linalg.norm(p), rtol=0, atol=1e-15)
    np.testing.assert_allclose(geo.frame_twists(G), 0.0, rtol=0, atol=tol)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_material_frames_twists_equal_angle_differences(seed):
    rng = np.random.default_rng(500 + seed)
    N = 40
    X = random_polygon(rng, N, max_turn=2.0)
    angles = np.cumsum(rng.uniform(-3.0, 3.0, N))  # |Δφ| < π, total winding ≫ 2π
    for ref in (None, rng.normal(size=3)):
        M = geo.material_frames(X, angles, ref)
        np.testing.assert_allclose(np.einsum("nji,njk->nik", M, M),
                                   np.broadcast_to(np.eye(3), (N, 3, 3)), atol=1e-14)
        np.testing.assert_allclose(np.linalg.det(M), 1.0, atol=1e-14)
        # atan2 of quantities built from O(1) unit vectors; angles up to ~60 rad enter
        # through cos/sin (abs error ~|φ|·eps ≈ 1e-14).
        np.testing.assert_allclose(geo.frame_twists(M), np.diff(angles), rtol=0, atol=1e-12)
    # Large jumps are returned modulo 2π in (−π, π].
    big = np.cumsum(rng.uniform(-9.0, 9.0, N))
    tw = geo.frame_twists(geo.material_frames(X, big))
    assert np.all(tw > -np.pi) and np.all(tw <= np.pi)
    wrapped = np.angle(np.exp(1j * (tw - np.diff(big))))
    np.testing.assert_allclose(wrapped, 0.0, atol=1e-12)


# -------------------------------------------------------------------------- CasADi symbols
def test_transport_and_frame_twist_on_casadi_symbols():
    """The per-edge primitives evaluate symbolically to the numpy values."""
    rng = np.random.default_rng(600)
    ta_s, da_s, tb_s, db_s = (ca.SX.sym(n, 3) for n in ("ta", "da", "tb", "db"))
    tw = geo.frame_twist(ta_s, da_s, tb_s, db_s)
    assert isinstance(tw, ca.SX) and tw.shape == (1, 1)
    f = ca.Function("twist", [ta_s, da_s, tb_s, db_s], [tw])
    g = ca.Function("transport", [da_s, ta_s, tb_s], [geo.transport(da_s, ta_s, tb_s)])
    X = random_polygon(rng, 12, max_turn=2.0)
    M = geo.material_frames(X, rng.uniform(-3.0, 3.0, 12))
    t, d = M[:, :, 0], M[:, :, 1]
    ref = geo.frame_twists(M)
    refP = geo.transport(d[:-1], t[:-1], t[1:])
    for i in range(11):
        # Same formula in a different evaluation order: a few ulp.
        assert float(f(t[i], d[i], t[i + 1], d[i + 1])) == pytest.approx(ref[i], abs=1e-14)
        np.testing.assert_allclose(np.asarray(g(d[i], t[i], t[i + 1])).ravel(), refP[i],
                                   rtol=0, atol=1e-15)
    # Symbolic derivative is finite at the straight rod (division-free formulation).
    J = ca.Function("J", [ta_s, da_s, tb_s, db_s], [ca.jacobian(tw, ca.vertcat(tb_s, db_s))])
    e1, e2 = np.array([1.0, 0, 0]), np.array([0, 1.0, 0])
    assert np.all(np.isfinite(np.asarray(J(e1, e2, e1, e2))))


def test_writhe_counts_signed_crossings_in_the_planar_limit():
    """The Gauss integral of a nearly planar curve tends to its signed crossing number
    (the crossing seen from almost every direction): a plane circle has writhe 0, and an
    open loop whose strands cross once, one strand lifted by ε·π over the other, has
    writhe → ∓1 as ε → 0, jumping by 2 when the crossing is switched (ε → −ε)."""
    from rodopt.discrete.geometry import writhe
    s = np.linspace(0.0, 2.0 * np.pi, 201)
    assert abs(writhe(np.column_stack([np.cos(s), np.sin(s), 0.0 * s]))) < 1e-12
    t = np.linspace(-2.2, 2.2, 401)  # (sin 2t, cos t) crosses itself at t = ±π/2

    def loop(eps):
        return np.column_stack([np.sin(2 * t), np.cos(t), eps * t])
    for eps, tol in ((1e-2, 3e-2), (1e-3, 3e-3)):  # the deficit is O(ε): the crossing's edges' solid angle
        assert writhe(loop(eps)) == pytest.approx(-1.0, abs=tol)
        assert writhe(loop(-eps)) == pytest.approx(1.0, abs=tol)
