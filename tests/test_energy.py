"""Tests of the paper's discrete energy and framed spline (``rodopt.discrete.energy`` and
``rodopt.discrete.spline``); the discrete geometry they are built on (edges, tangents,
transport, Bishop and material frames, frame twists) is tested in test_geometry.py.

References are to /work/shared/paper/discrete-kirchhoff-rod.tex: subsections "Cubic
function determined by a triple", "Assigning a framed spline to a set of points and
angles", "An energy depending only on nearest neighbors" (the Proposition) and
Example ex:spacing.

Every random input comes from ``np.random.default_rng(seed)`` with a fixed seed.
"""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from helpers import random_polygon

from rodopt.discrete import geometry as geo
from rodopt.discrete.energy import bend_node, discrete_energy, twist_node
from rodopt.discrete.spline import FramedSpline

EPS = np.finfo(float).eps


# --------------------------------------------------------------------------- helpers
def random_length(rng, X):
    """A rod length L with λ = ℓ/L in [1/2, 1/1.1] ∪ [1.1, 2] (never close to 1)."""
    lam = rng.uniform(1.1, 2.0) ** rng.choice([-1.0, 1.0])
    return geo.lengths(X).sum() / lam


def knots(X, L):
    """The paper's partition t_0..t_{N+1} of [0, L] (eq. def-tau, t_i = τ_i / λ),
    computed here independently of FramedSpline."""
    r = np.linalg.norm(np.diff(X, axis=0), axis=1)
    ell = r.sum()
    lam = ell / L
    tau = np.concatenate([[0.0], np.cumsum(r) - 0.5 * r, [ell]])
    return tau / lam, lam


def gauss_integrate(f, edges, npts=8):
    """∫ f over the union of the intervals [edges[k], edges[k+1]] with npts-point
    Gauss–Legendre per interval (f maps (m,) → (m,) or (m, d))."""
    xg, wg = np.polynomial.legendre.leggauss(npts)
    a, b = edges[:-1], edges[1:]
    t = (0.5 * (b - a)[:, None] * xg[None, :] + 0.5 * (a + b)[:, None]).ravel()
    w = (0.5 * (b - a)[:, None] * wg[None, :]).ravel()
    vals = f(t)
    return np.tensordot(w, vals, axes=(0, 0)), t, w


CASES = [(seed, N) for seed, N in
         [(0, 3), (1, 3), (2, 4), (3, 5), (4, 7), (5, 10), (6, 13), (7, 20), (8, 31),
          (9, 50), (10, 50)]]


# ----------------------------------------------------------- 1. the Proposition
@pytest.mark.parametrize("seed,N", CASES)
def test_proposition_local_equals_spline(seed, N):
    rng = np.random.default_rng(seed)
    X = random_polygon(rng, N)
    phi = rng.uniform(-3.0, 3.0, N)
    r = geo.lengths(X)
    assert r.max() / r.min() > 1.5  # genuinely non-uniform
    L = random_length(rng, X)
    loc = discrete_energy(X, phi, length=L, form="local")
    spl = discrete_energy(X, phi, length=L, form="spline")
    assert abs(loc.lam - 1.0) > 0.05
    # Both sides are sums of N−1 positive terms of ~10 flops each: a few ulp relative.
    np.testing.assert_allclose(loc.F_bend, spl.F_bend, rtol=1e-12, atol=0)
    np.testing.assert_allclose(loc.F_tor, spl.F_tor, rtol=1e-12, atol=0)
    np.testing.assert_allclose(loc.total, spl.total, rtol=1e-12, atol=0)

    # Independent closed form of the local form: λ³ Σ 2 sin²(ψ/2)(r_i³+r_{i+1}³)/T⁴ with
    # ψ from the (atan2-based) turning angles and λ Σ Δφ²/T.
    psi = geo.turning_angles(X)
    T = 0.5 * (r[:-1] + r[1:])
    lam = r.sum() / L
    Fb = lam**3 * np.sum(2 * np.sin(psi / 2) ** 2 * (r[:-1] ** 3 + r[1:] ** 3) / T**4)
    Ft = lam * np.sum(np.diff(phi) ** 2 / T)
    # 1 − t·t vs 2 sin²(ψ/2) from atan2: absolute ~eps per node, turning angles here are
    # O(1) so this is ~1e-15 relative.
    np.testing.assert_allclose(loc.F_bend, Fb, rtol=1e-12, atol=0)
    np.testing.assert_allclose(loc.F_tor, Ft, rtol=1e-12, atol=0)
    np.testing.assert_allclose(loc.lam, lam, rtol=1e-14, atol=0)


@pytest.mark.parametrize("seed,N", CASES)
def test_bending_integral_by_quadrature(seed, N):
    """∫|y''|² by Gauss quadrature of the evaluated second derivative, piece by piece
    on the knots t_i = τ_i/λ (y'' is affine per piece so |y''|² is quadratic and 8
    Gauss points are exact); guards against the closed form and the local form sharing
    an error."""
    rng = np.random.default_rng(100 + seed)
    X = random_polygon(rng, N)
    phi = rng.uniform(-3.0, 3.0, N)
    L = random_length(rng, X)
    sp = FramedSpline(X, phi, L)
    t, lam = knots(X, L)
    Ib, tq, wq = gauss_integrate(lambda s: np.sum(sp(s, 2) ** 2, axis=1), t)
    loc = discrete_energy(X, phi, length=L)
    # Exact quadrature of a piecewise quadratic; round-off only (~N·eps relative).
    np.testing.assert_allclose(Ib, loc.F_bend, rtol=1e-12, atol=0)
    np.testing.assert_allclose(sp.bending_integral(), loc.F_bend, rtol=1e-12, atol=0)
    # The straight end pieces carry no curvature (exactly zero in the code).
    ends = (tq < t[1]) | (tq > t[-2])
    assert np.all(sp(tq[ends], 2) == 0.0)

    # Twist: z is piecewise linear with z(t_i) = φ_i; ∫|z'|² from the evaluated angle.
    z = sp.angle(t)
    slope = np.diff(z) / np.diff(t)
    It = np.sum(slope**2 * np.diff(t))
    # Slopes from differences of O(1) numbers over O(1) intervals: ~1e-15 relative.
    np.testing.assert_allclose(It, loc.F_tor, rtol=1e-11, atol=0)
    np.testing.assert_allclose(sp.twist_integral(), loc.F_tor, rtol=1e-12, atol=0)


def test_bending_quadrature_is_not_vacuous():
    """The quadrature check detects a wrong y'': perturbing one node changes the
    integral by O(1) relative (sanity check that the two sides are not trivially
    equal)."""
    rng = np.random.default_rng(7)
    X = random_polygon(rng, 6)
    L = geo.lengths(X).sum()
    sp = FramedSpline(X, np.zeros(6), L)
    t, _ = knots(X, L)
    Ib, _, _ = gauss_integrate(lambda s: np.sum(sp(s, 2) ** 2, axis=1), t)
    Y = X.copy()
    Y[3] += 0.3
    assert abs(discrete_energy(Y, length=L).F_bend - Ib) > 1e-3 * Ib


# ------------------------------------------------ 2. uniform edges: (4/r) sin²(ψ/2)
@pytest.mark.parametrize("alpha", [0.05, 0.3, 1.0, 2.0, 2.8])
def test_uniform_planar_polygon(alpha):
    R, N = 1.7, 9
    k = np.arange(N + 1)
    X = np.column_stack([R * np.cos(k * alpha), R * np.sin(k * alpha), np.zeros(N + 1)])
    r = 2 * R * np.sin(alpha / 2)
    # Node coordinates carry ~eps·R errors; turning angles are then exact to ~eps/alpha.
    np.testing.assert_allclose(geo.lengths(X), r, rtol=1e-13)
    np.testing.assert_allclose(geo.turning_angles(X), alpha, rtol=1e-12)
    sin_node = 4 / r * np.sin(alpha / 2) ** 2
    tan_node = 4 / r * np.tan(alpha / 2) ** 2
    # 1 − cos ψ from a dot product: absolute error ~eps, relative eps/(α²/2) ≤ 1e-13
    # for α ≥ 0.05.
    rtol = 1e-11
    np.testing.assert_allclose(bend_node(np.cos(alpha), r, r), sin_node, rtol=rtol)
    np.testing.assert_allclose(bend_node(np.cos(alpha), r, r, "tan"), tan_node, rtol=rtol)
    E = discrete_energy(X)  # λ = 1
    Et = discrete_energy(X, variant="tan")
    np.testing.assert_allclose(E.F_bend, (N - 1) * sin_node, rtol=rtol)
    np.testing.assert_allclose(Et.F_bend, (N - 1) * tan_node, rtol=rtol)
    # B = C = 2 normalisation: bending = F_bend, total = F_bend + F_tor.
    assert E.lam == pytest.approx(1.0, rel=1e-14)
    np.testing.assert_allclose(E.bending, E.F_bend, rtol=1e-15)
    assert E.F_tor == 0.0
    # Planar 2-column input gives the same energy.
    np.testing.assert_allclose(discrete_energy(X[:, :2]).F_bend, E.F_bend, rtol=1e-15)


def test_uniform_helical_polygon():
    """3D regular polygon: nodes at equal parameter steps on a helix have equal edges
    and equal, analytically known turning angles."""
    a, b, d, N = 0.8, 0.35, 0.4, 12
    k = np.arange(N + 1) * d
    X = np.column_stack([a * np.cos(k), a * np.sin(k), b * k])
    ee = 4 * a**2 * np.sin(d / 2) ** 2
    cos_psi = (ee * np.cos(d) + (b * d) ** 2) / (ee + (b * d) ** 2)
    r = np.sqrt(ee + (b * d) ** 2)
    node = 4 / r * (1 - cos_psi) / 2            # (4/r) sin²(ψ/2)
    node_tan = 4 / r * (1 - cos_psi) / (1 + cos_psi)  # (4/r) tan²(ψ/2)
    L = 1.3 * N * r
    E = discrete_energy(X, length=L)
    Et = discrete_energy(X, length=L, variant="tan")
    # ψ ≈ 0.36 here, so 1 − cos ψ ≈ 0.07: relative round-off ~1e-14.
    np.testing.assert_allclose(E.F_bend, (N - 1) * node / 1.3**3, rtol=1e-11)
    np.testing.assert_allclose(Et.F_bend, (N - 1) * node_tan / 1.3**3, rtol=1e-11)
    np.testing.assert_allclose(E.lam, 1 / 1.3, rtol=1e-14)


# ------------------------------------------------------------- 3. Example ex:spacing
def spacing_polygon(N):
    X = np.zeros((N + 1, 3))
    for i in range(1, N):
        X[i, 0] = 4.0 / 2 ** (N - i)
    X[N, :2] = (2.0, 1.0)
    return X


def spacing_closed_form(t):
    t = np.asarray(t, dtype=float)
    y = np.zeros((len(t), 3))
    a, b, c = t <= 1.5, (t > 1.5) & (t < 2.5), t >= 2.5
    y[a, 0] = t[a]
    y[b, 0] = t[b] - 0.5 * (t[b] - 1.5) ** 2
    y[b, 1] = 0.5 * (t[b] - 1.5) ** 2
    y[c, 0] = 2.0
    y[c, 1] = t[c] - 2.0
    return y


def test_example_spacing():
    L = 3.0
    t = np.linspace(0.0, L, 3001)
    y3 = FramedSpline(spacing_polygon(3), np.zeros(3), L)(t)
    # Polynomial evaluation of O(1) quantities: a few ulp.
    np.testing.assert_allclose(y3, spacing_closed_form(t), rtol=0, atol=1e-14)
    for N in range(3, 9):
        X = spacing_polygon(N)
        sp = FramedSpline(X, np.zeros(N), L)
        assert sp.lam == pytest.approx(1.0, rel=1e-15)  # ℓ = 3 = L exactly
        np.testing.assert_allclose(sp(t), y3, rtol=0, atol=1e-14)  # same function ∀N
        # y' and y'' as stated in the example: (1,0) + (t − 3/2)(−1,1) on the middle piece.
        dy = np.zeros((len(t), 3))
        d2y = np.zeros((len(t), 3))
        mid = (t > 1.5) & (t < 2.5)
        dy[:, 0] = np.where(t <= 1.5, 1.0, np.where(mid, 1.0 - (t - 1.5), 0.0))
        dy[:, 1] = np.where(t <= 1.5, 0.0, np.where(mid, t - 1.5, 1.0))
        d2y[mid, :2] = (-1.0, 1.0)
        np.testing.assert_allclose(sp(t, 1), dy, rtol=0, atol=1e-14)
        np.testing.assert_allclose(sp(t[~np.isin(t, [1.5, 2.5])], 2),
                                   d2y[~np.isin(t, [1.5, 2.5])], rtol=0, atol=1e-13)
        # |y'(2)| = 1/√2, y'(2) = (1/2, 1/2)
        np.testing.assert_allclose(sp(np.array([2.0]), 1)[0], [0.5, 0.5, 0.0], atol=1e-15)
        assert np.linalg.norm(sp(np.array([2.0]), 1)) == pytest.approx(2**-0.5, rel=1e-15)
        # The only bent piece has y'' = (−1, 1): ∫|y''|² = 2 = Bend at x_{N−1} = 4 sin²(π/4).
        E = discrete_energy(X, length=L)
        assert E.lam == pytest.approx(1.0, rel=1e-15)
        np.testing.assert_allclose(E.F_bend, 2.0, rtol=1e-14)
        np.testing.assert_allclose(discrete_energy(X, length=L, form="spline").F_bend, 2.0,
                                   rtol=1e-14)


# ----------------------------------------------------------- 4. spline properties
@pytest.mark.parametrize("seed,N", CASES[::2])
def test_spline_properties(seed, N):
    rng = np.random.default_rng(200 + seed)
    X = random_polygon(rng, N)
    phi = rng.uniform(-3.0, 3.0, N)
    L = random_length(rng, X)
    sp = FramedSpline(X, phi, L)
    t, lam = knots(X, L)
    np.testing.assert_allclose(sp.lam, lam, rtol=1e-14)
    tv, mid, tan = geo.tangents(X), 0.5 * (X[:-1] + X[1:]), t[1:-1]
    scale = np.abs(X).max()
    # Knot values: coordinates of size ~scale, a few ulp of it (×10 for λ rounding).
    np.testing.assert_allclose(sp(tan), mid, rtol=0, atol=1e-13 * scale)
    np.testing.assert_allclose(sp(tan, 1), lam * tv, rtol=0, atol=1e-13)
    np.testing.assert_allclose(sp(np.array([0.0]))[0], X[0], rtol=0, atol=1e-14 * scale)
    np.testing.assert_allclose(sp(np.array([L]))[0], X[-1], rtol=0, atol=1e-13 * scale)
    np.testing.assert_allclose(sp.angle(tan), phi, rtol=0, atol=1e-13)

    # C¹ across the interior knots: one-sided limits by a Taylor step of size δ from
    # each side; δ = 1e-7 of the shortest piece T, so the neglected δ²|y'''| ~ δ²/T² is
    # ~1e-14 while a genuine jump would be O(1).
    d = 1e-7 * np.diff(t).min()
    ti = t[1:-1]
    left0 = sp(ti - d) + d * sp(ti - d, 1) + 0.5 * d**2 * sp(ti - d, 2)
    right0 = sp(ti + d) - d * sp(ti + d, 1) + 0.5 * d**2 * sp(ti + d, 2)
    left1 = sp(ti - d, 1) + d * sp(ti - d, 2)
    right1 = sp(ti + d, 1) - d * sp(ti + d, 2)
    np.testing.assert_allclose(left0, right0, rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(left1, right1, rtol=0, atol=1e-9)
    # y'' genuinely jumps at knots for a generic polygon (C¹, not C²) — the Taylor test
    # above is therefore not trivially satisfied by a C² check in disguise.
    jump2 = np.linalg.norm(sp(ti[1:-1] + d, 2) - sp(ti[1:-1] - d, 2), axis=1)
    if N > 3:
        assert jump2.max() > 1e-3

    # Straight end pieces: y(t) = x_0 + λ t t_1 on [0, t_1], x_N − λ(L − t) t_N on [t_N, L].
    s0 = np.linspace(0.0, t[1], 7)
    s1 = np.linspace(t[-2], L, 7)
    np.testing.assert_allclose(sp(s0), X[0] + lam * s0[:, None] * tv[0], rtol=0,
                               atol=1e-13 * scale)
    np.testing.assert_allclose(sp(s1), X[-1] - lam * (L - s1)[:, None] * tv[-1], rtol=0,
                               atol=1e-13 * scale)
    np.testing.assert_allclose(sp(s0, 1), np.broadcast_to(lam * tv[0], (7, 3)), atol=1e-15)
    np.testing.assert_allclose(sp.angle(s0), phi[0], atol=1e-15)
    np.testing.assert_allclose(sp.angle(s1), phi[-1], atol=1e-15)

    # Derivatives are consistent with values: Gauss quadrature (exact for the cubic's
    # derivative) of y' over each piece equals the increment of y, and of y'' that of y'.
    for k in range(len(t) - 1):
        a, b = t[k] + 1e-12 * L, t[k + 1] - 1e-12 * L  # stay inside piece k
        I1, _, _ = gauss_integrate(lambda s: sp(s, 1), np.array([a, b]), 4)
        I2, _, _ = gauss_integrate(lambda s: sp(s, 2), np.array([a, b]), 4)
        ya, yb = sp(np.array([a, b])), sp(np.array([a, b]), 1)
        np.testing.assert_allclose(I1, ya[1] - ya[0], rtol=0, atol=1e-12 * scale)
        np.testing.assert_allclose(I2, yb[1] - yb[0], rtol=0, atol=1e-12)


def test_equal_edges_give_quadratic_pieces():
    """Subsection "Cubic function determined by a triple", eq. spline-3: for equal edges
    (r = σT) the pieces are quadratic with η'' = (x_{i+1} − 2x_i + x_{i−1})/r²."""
    rng = np.random.default_rng(11)
    N, r = 9, 0.7
    d = rng.normal(size=(N, 3))
    d /= np.linalg.norm(d, axis=1)[:, None]
    X = np.vstack([np.zeros(3), np.cumsum(r * d, axis=0)])
    L = 1.4 * N * r
    sp = FramedSpline(X, np.zeros(N), L)
    t, lam = knots(X, L)
    for i in range(1, N):
        s = np.linspace(t[i], t[i + 1], 5)[1:-1]
        expect = lam**2 * (X[i + 1] - 2 * X[i] + X[i - 1]) / r**2
        # Cubic coefficient vanishes up to round-off of (P1−P0)/T − (m0+m1)/2 ~ eps/r.
        np.testing.assert_allclose(sp(s, 2), np.broadcast_to(expect, (3, 3)), rtol=0,
                                   atol=1e-12)


# -------------------------------------------------------------- 5. CasADi symbols
def test_node_terms_on_casadi_symbols():
    """The per-node bending and twist terms evaluate symbolically to the numpy values."""
    rng = np.random.default_rng(600)
    c_s, ra, rb = ca.SX.sym("c"), ca.SX.sym("ra"), ca.SX.sym("rb")
    h = ca.Function("bend", [c_s, ra, rb], [bend_node(c_s, ra, rb), bend_node(c_s, ra, rb, "tan"),
                                            twist_node(c_s, ra, rb)])
    X = random_polygon(rng, 12, max_turn=2.0)
    t = geo.tangents(X)
    r = geo.lengths(X)
    cs = np.sum(t[:-1] * t[1:], axis=1)
    for i in range(11):
        b, bt, tr = (float(v) for v in h(cs[i], r[i], r[i + 1]))
        # Same formula in a different evaluation order: a few ulp.
        np.testing.assert_allclose(
            [b, bt, tr],
            [bend_node(cs[i], r[i], r[i + 1]), bend_node(cs[i], r[i], r[i + 1], "tan"),
             twist_node(cs[i], r[i], r[i + 1])], rtol=1e-14)


# ------------------------------------------------------------ 6. input validation
def test_discrete_energy_validation():
    rng = np.random.default_rng(700)
    X = random_polygon(rng, 5)
    phi = np.zeros(5)
    with pytest.raises(ValueError, match=r"positions must have shape"):
        discrete_energy(X[:, :1])
    with pytest.raises(ValueError, match=r"positions must have shape"):
        discrete_energy(X.ravel())
    with pytest.raises(ValueError, match=r"positions must have shape"):
        discrete_energy(np.hstack([X, X]))
    with pytest.raises(ValueError, match=r"positions must have shape"):
        discrete_energy(X[:1])
    bad = X.copy()
    bad[2, 1] = np.nan
    with pytest.raises(ValueError, match=r"positions must be finite"):
        discrete_energy(bad)
    bad[2, 1] = np.inf
    with pytest.raises(ValueError, match=r"positions must be finite"):
        discrete_energy(bad)
    rep = X.copy()
    rep[3] = rep[2]
    with pytest.raises(ValueError, match=r"positions must not repeat"):
        discrete_energy(rep)
    with pytest.raises(ValueError, match=r"angles must have shape \(N,\) = \(5,\)"):
        discrete_energy(X, np.zeros(4))
    with pytest.raises(ValueError, match=r"angles must have shape"):
        discrete_energy(X, np.zeros(6))
    with pytest.raises(ValueError, match=r"form must be one of"):
        discrete_energy(X, phi, form="global")
    with pytest.raises(ValueError, match=r"variant must be one of"):
        discrete_energy(X, phi, variant="cos")
    with pytest.raises(ValueError, match=r"form='spline' exists only for variant='sin'"):
        discrete_energy(X, phi, form="spline", variant="tan")
    for name, kw in [("length", dict(length=-1.0)), ("length", dict(length=0.0)),
                     ("length", dict(length=np.nan)), ("bending", dict(bending=0.0)),
                     ("twisting", dict(twisting=-2.0)), ("bending", dict(bending="x"))]:
        with pytest.raises(ValueError, match=rf"^{name} must"):
            discrete_energy(X, phi, **kw)
    # Valid calls still work, and B, C scale the physical parts only.
    E = discrete_energy(X, rng.uniform(-1, 1, 5), bending=3.0, twisting=0.5)
    np.testing.assert_allclose([E.bending, E.twist], [1.5 * E.F_bend, 0.25 * E.F_tor],
                               rtol=1e-15)
    np.testing.assert_allclose(E.total, E.bending + E.twist, rtol=1e-15)


def test_discrete_energy_rejects_nonfinite_angles():
    X = random_polygon(np.random.default_rng(701), 5)
    for bad in (np.nan, np.inf):
        phi = np.zeros(5)
        phi[2] = bad
        try:
            discrete_energy(X, phi)
        except ValueError as exc:
            assert "angles" in str(exc)
        else:
            raise AssertionError("non-finite angles were accepted")
