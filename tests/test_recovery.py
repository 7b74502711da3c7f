"""The recovery sequence of the paper (sections "Approximation of a smooth arc-length
parametrized curve by a polygonal line" and "Construction of the sequence"):
equal-chord polygons X_N inscribed in a smooth arc-length parametrised curve u, with
edge angles φ_i = θ(midpoint of the arc between x_{i−1} and x_i), and the convergence
F_N(X_N, Φ_N) → F(u, θ) = ∫|u''|² + θ'² ds.

Angles and frames.  The discrete angles Φ_N are measured against the *discrete* Bishop
frame of X_N while θ is measured against the *continuum* Bishop frame of u.  Both
energies only involve differences of consecutive angles (λ Σ Δφ²/T, resp. ∫θ'²), and
Bishop frames of one curve differ by a constant rotation, so using the samples of θ as
the discrete angles is consistent — exactly as the paper does for its recovery
sequence.

Convergence order (derived, and checked below).  With h = L/N, the knots of the framed
spline of X_N are t_i = (i − ½)h, and the spline is *straight with constant angle* on
the two end half cells [0, h/2] and [L − h/2, L].  On the interior the discrete sums
are second-order accurate quadratures of the integrands (e.g. for the helix, where the
equal-chord nodes sit exactly at s_i = i h, F_N^bend = h Σ_{i=1}^{N−1} |Δ_h u(ih)|² is
the trapezoidal rule without its two end terms).  Hence

    F_N − F = −(h/2) (|u''(0)|² + |u''(L)|² + θ'(0)² + θ'(L)²) + O(h²),

i.e. the error is FIRST order in 1/N unless curvature and twist rate vanish at both
ends (as for the curves with straight, constantly framed ends of the paper's Remark
rem:straight_ends), in which case it is second order.  The paper proves convergence
only, without a rate, so there is no contradiction.  The test checks the order 1, the
exact leading coefficient, the O(h²) remainder, and order 2 for a curve with straight
untwisted ends.  Also 1 − λ_N = O(N⁻²) (paper, eq. lambda-bound) with the leading
coefficient (h²/24)·(1/L)∫|u''|², and y_N → u uniformly (observed O(N⁻²); the paper's
bound is O(N⁻¹)).
"""
from __future__ import annotations

import numpy as np
import pytest
from helpers import fitted_order as order  # of |error|
from numpy.polynomial import Chebyshev
from scipy.optimize import brentq

from rodopt.discrete import geometry as geo
from rodopt.discrete.energy import discrete_energy
from rodopt.discrete.spline import FramedSpline

NS = (16, 32, 64, 128)
EPS = np.finfo(float).eps
XG, WG = np.polynomial.legendre.leggauss(200)


def gl(f, a, b):
    """200-point Gauss–Legendre on [a, b]: machine precision for the analytic,
    moderately oscillating integrands used here."""
    x = 0.5 * (b - a) * XG + 0.5 * (a + b)
    return 0.5 * (b - a) * float(np.sum(WG * f(x)))


# ----------------------------------------------------------------------- curves
class Curve:
    """An arc-length parametrised curve u on [0, L] with |u''|² and a twist θ."""

    name: str
    L: float

    def u(self, s):  # (…,) -> (…, 3)
        raise NotImplementedError

    def kappa2(self, s):
        raise NotImplementedError

    def theta(self, s):
        raise NotImplementedError

    def dtheta(self, s):
        raise NotImplementedError

    def F(self):
        return gl(self.kappa2, 0.0, self.L) + gl(lambda s: self.dtheta(s) ** 2, 0.0, self.L)

    def kappa_max(self):
        s = np.linspace(0.0, self.L, 2001)
        return float(np.sqrt(self.kappa2(s).max()))


class Helix(Curve):
    """u(s) = (a cos(s/c), a sin(s/c), b s/c), c = √(a²+b²): curvature a/c² = 3,
    torsion b/c² = 1, one full turn over L = 2; θ(s) = 2s + 0.5 sin 3s."""

    name, L = "helix", 2.0
    a, b = 0.3, 0.1
    c = float(np.hypot(a, b))

    def u(self, s):
        s = np.asarray(s, float)
        return np.stack([self.a * np.cos(s / self.c), self.a * np.sin(s / self.c),
                         self.b * s / self.c], axis=-1)

    def kappa2(self, s):
        return np.full_like(np.asarray(s, float), (self.a / self.c**2) ** 2)

    def theta(self, s):
        return 2 * s + 0.5 * np.sin(3 * s)

    def dtheta(self, s):
        return 2 + 1.5 * np.cos(3 * s)

    def F_closed(self):
        """κ²L + ∫θ'² with θ'² = 4 + 6 cos 3s + 9/8 (1 + cos 6s)."""
        L = self.L
        return ((self.a / self.c**2) ** 2 * L + 5.125 * L + 2 * np.sin(3 * L)
                + 1.125 * np.sin(6 * L) / 6)


class TangentCurve(Curve):
    """u' = (cos α cos β, cos α sin β, sin α) (unit by construction), so
    |u''|² = α'² + cos²α β'²; u = ∫u' via a degree-80 Chebyshev interpolant of u'
    integrated exactly (|u'| = 1 to ~1e-14, checked)."""

    def __init__(self, name, L, al, dal, be, dbe, th, dth):
        self.name, self.L = name, L
        self.al, self.dal, self.be, self.dbe, self._th, self._dth = al, dal, be, dbe, th, dth
        comps = [lambda s: np.cos(al(s)) * np.cos(be(s)),
                 lambda s: np.cos(al(s)) * np.sin(be(s)),
                 lambda s: np.sin(al(s))]
        dom = [-0.1 * L, 1.3 * L]
        self._P = [Chebyshev.interpolate(f, 80, domain=dom).integ(lbnd=0.0) for f in comps]

    def u(self, s):
        return np.stack([p(np.asarray(s, float)) for p in self._P], axis=-1)

    def du(self, s):
        return np.stack([p.deriv()(np.asarray(s, float)) for p in self._P], axis=-1)

    def kappa2(self, s):
        return self.dal(s) ** 2 + np.cos(self.al(s)) ** 2 * self.dbe(s) ** 2

    def theta(self, s):
        return self._th(s)

    def dtheta(self, s):
        return self._dth(s)


VARIABLE = TangentCurve(
    "variable", 1.0,
    al=lambda s: 0.4 * np.sin(2 * s), dal=lambda s: 0.8 * np.cos(2 * s),
    be=lambda s: 2 * s + s**2, dbe=lambda s: 2 + 2 * s,
    th=lambda s: 2 * s + 0.5 * np.sin(3 * s), dth=lambda s: 2 + 1.5 * np.cos(3 * s))

_P = np.pi
STRAIGHT_ENDS = TangentCurve(
    "straight_ends", 1.0,  # u'' = 0 and θ' = 0 at s = 0 and s = L
    al=lambda s: 0.5 * np.sin(_P * s) ** 2, dal=lambda s: 0.5 * _P * np.sin(2 * _P * s),
    be=lambda s: 2.5 * np.sin(_P * s) ** 2, dbe=lambda s: 2.5 * _P * np.sin(2 * _P * s),
    th=lambda s: 3 * (s - np.sin(2 * _P * s) / (2 * _P)),
    dth=lambda s: 3 * (1 - np.cos(2 * _P * s)))

CURVES = {c.name: c for c in (Helix(), VARIABLE, STRAIGHT_ENDS)}


# ------------------------------------------------------- equal-chord construction
def march(u, r, N):
    """Arc-length positions s_0 = 0 < s_1 < … < s_N with |u(s_i) − u(s_{i−1})| = r,
    each s_i the first such point after s_{i−1} (subsection app-equi).

    The chord l ↦ |u(s_0 + l) − u(s_0)| is increasing while l κ_max < 2 (paper,
    eq. ass-r-l-s0-1: ∂_l r ≥ 1 − l‖u''‖/2), and lies in [l − κ²l³/6, l]; so the root
    in [r/2, 1.1 r] is unique and is the first one."""
    s = np.zeros(N + 1)
    for i in range(N):
        x0 = u(s[i])
        s[i + 1] = brentq(lambda s1: np.linalg.norm(u(s1) - x0) - r, s[i] + 0.5 * r,
                          s[i] + 1.1 * r, xtol=1e-15, rtol=4 * EPS)
    return s


def equal_chord_polygon(curve, N):
    """r_N = max{r : N(r) = N}: the chord for which the N-th node lands on u(L)
    (eq. def-rN).  s_N(r) is continuous and increasing in r, s_N(L/N) ≥ L (chords are
    shorter than arcs) and s_N(0.9 L/N) < L, so brentq over r brackets it."""
    L = curve.L
    assert 1.1 * L / N * curve.kappa_max() < 1.0  # monotone-chord regime of march()
    rN = brentq(lambda r: march(curve.u, r, N)[-1] - L, 0.9 * L / N, L / N,
                xtol=1e-17, rtol=4 * EPS)
    s = march(curve.u, rN, N)
    return rN, s


@pytest.fixture(scope="module", params=list(CURVES))
def sequence(request):
    """The recovery sequence for one curve, for N in NS."""
    curve = CURVES[request.param]
    out = []
    for N in NS:
        rN, s = equal_chord_polygon(curve, N)
        X = curve.u(s)
        phi = curve.theta(0.5 * (s[:-1] + s[1:]))  # φ_i = θ((s_{i−1} + s_i)/2)
        E = discrete_energy(X, phi, length=curve.L)  # B = C = 2: total = F_bend + F_tor
        out.append(dict(N=N, rN=rN, s=s, X=X, phi=phi, E=E))
    return curve, out


# ---------------------------------------------------------------------- tests
def test_curve_is_arc_length_parametrised():
    """Precondition for the reference curves: |u'| = 1 and |u''|² as stated."""
    s = np.linspace(0.0, 1.0, 1001)
    for c in (VARIABLE, STRAIGHT_ENDS):
        # Degree-80 Chebyshev interpolation of an analytic u': ~1e-14.
        np.testing.assert_allclose(np.linalg.norm(c.du(s), axis=1), 1.0, rtol=0, atol=1e-13)
        d2 = np.stack([p.deriv(2)(s) for p in c._P], axis=-1)
        np.testing.assert_allclose(np.sum(d2**2, axis=1), c.kappa2(s), rtol=1e-10, atol=1e-10)
    h = Helix()
    np.testing.assert_allclose(h.F(), h.F_closed(), rtol=1e-13)  # quadrature vs closed form
    np.testing.assert_allclose(STRAIGHT_ENDS.kappa2(np.array([0.0, 1.0])), 0.0, atol=1e-28)
    np.testing.assert_allclose(STRAIGHT_ENDS.dtheta(np.array([0.0, 1.0])), 0.0, atol=1e-14)


def test_construction(sequence):
    curve, seq = sequence
    L = curve.L
    for d in seq:
        N, s, X, rN = d["N"], d["s"], d["X"], d["rN"]
        # The N-th node lands on u(L): brentq on r to ~1e-17, amplified by ds_N/dr ≈ N.
        assert abs(s[-1] - L) <= 1e-13
        np.testing.assert_allclose(X[-1], curve.u(L), rtol=0, atol=1e-13)
        np.testing.assert_allclose(X[0], curve.u(0.0), rtol=0, atol=0)
        # All N chords equal r_N (inner brentq to xtol 1e-15 in s).
        np.testing.assert_allclose(geo.lengths(X), rN, rtol=1e-12)
        assert np.all(np.diff(s) > 0)
        # eq. r-N-bound: L/N − C(L/N)³ ≤ r_N ≤ L/N, and eq. l-i-bound |l_i − L/N| ≤ C r³;
        # for a chord of arc l, l − r ≤ κ_max² l³/24 (to leading order), so C = κ²/24·1.1.
        C = 1.1 * curve.kappa_max() ** 2 / 24
        h = L / N
        assert h - C * h**3 <= rN <= h
        assert np.max(np.abs(np.diff(s) - h)) <= C * h**3
    if curve.name == "helix":
        # A helix is homogeneous: equal chords ⇔ equal arcs, s_i = iL/N.
        for d in seq:
            np.testing.assert_allclose(d["s"], np.linspace(0, L, d["N"] + 1), rtol=0,
                                       atol=1e-13)
    else:
        # Non-homogeneous: s_i genuinely deviates from iL/N, by O(N⁻²) (eq. t-i-N).
        dev = [np.max(np.abs(d["s"] - np.linspace(0, L, d["N"] + 1))) for d in seq]
        assert dev[0] > 1e-5
        assert 1.9 <= order(NS, dev) <= 2.1


def test_lambda(sequence):
    """Conclusion of the paper: 1 ≥ λ_N ≥ 1 − C(L/N)², with λ_N = N r_N / L."""
    curve, seq = sequence
    L = curve.L
    lam = np.array([d["E"].lam for d in seq])
    np.testing.assert_allclose(lam, [d["N"] * d["rN"] / L for d in seq], rtol=1e-14)
    assert np.all(lam < 1.0)
    defect = 1.0 - lam
    # Each chord is r = l(1 − κ(s)² l²/24 + O(l⁴)) ⇒ 1 − λ_N = (h²/24)(1/L)∫|u''|² + O(h⁴).
    Ik = gl(curve.kappa2, 0.0, L)
    pred = (L / np.array(NS)) ** 2 / 24 * Ik / L
    np.testing.assert_allclose(defect / pred, 1.0, rtol=2e-2)  # O(h²) relative correction
    assert 1.95 <= order(NS, defect) <= 2.05
    if curve.name == "helix":
        a, b, c = curve.a, curve.b, curve.c
        h = L / np.array(NS)
        chord = np.sqrt(4 * a**2 * np.sin(h / (2 * c)) ** 2 + (b * h / c) ** 2)
        # Closed-form chord of a helix arc; the defect 1 − λ is ~1e-4 so compare λ.
        np.testing.assert_allclose(lam, np.array(NS) * chord / L, rtol=1e-13)


def test_energy_convergence(sequence):
    curve, seq = sequence
    L = curve.L
    F = curve.F()
    Ns = np.array(NS, float)
    h = L / Ns
    FN = np.array([d["E"].total for d in seq])
    Fb = np.array([d["E"].F_bend for d in seq])
    Ft = np.array([d["E"].F_tor for d in seq])
    np.testing.assert_allclose(FN, Fb + Ft, rtol=1e-15)  # B = C = 2 normalisation
    err = FN - F
    # Leading term: the straight, untwisted end half cells miss (h/2)·(end densities).
    end_b = curve.kappa2(0.0) + curve.kappa2(L)
    end_t = curve.dtheta(0.0) ** 2 + curve.dtheta(L) ** 2
    lead_b, lead_t = -0.5 * h * end_b, -0.5 * h * end_t
    rem = err - lead_b - lead_t
    pair = np.log2(np.abs(err[:-1] / err[1:]))  # order from each doubling of N
    # The remainder is O(h²) in all cases.
    assert 1.8 <= order(NS, rem) <= 2.2, (err, rem)
    if curve.name == "straight_ends":
        assert end_b + end_t < 1e-20
        # No end defect: the energy converges at second order.
        assert 1.8 <= order(NS, err) <= 2.2, err
        assert np.all((1.8 <= pair) & (pair <= 2.2)), pair
        # Cap on the finest error: relative 6e-4 at N = 128 (observed 5.6e-4, i.e.
        # |F_N − F| ≈ 400/N² for F ≈ 43.3).
        assert abs(err[-1]) <= 6e-4 * F
    else:
        # err = c1 h + c2 h²: the 4-point fit over N = 16..128 is biased upwards by
        # ~(c2/c1) h̄ (≈ 0.06 for the helix, whose length scale c ≈ 0.32 is short), so the
        # band is [0.95, 1.1]; the last doubling alone must be within [0.95, 1.05].
        assert 0.95 <= order(NS, err) <= 1.1, err
        assert 0.95 <= pair[-1] <= 1.05, pair
        # The predicted leading coefficient, per N, with an O(h/c) relative correction
        # (observed ≤ 3/N for the total and ≤ 7/N for the bending part of the helix).
        np.testing.assert_array_less(np.abs(err / (lead_b + lead_t) - 1.0), 4.0 / Ns)
        np.testing.assert_array_less(
            np.abs((Fb - gl(curve.kappa2, 0, L)) / lead_b - 1.0), 8.0 / Ns)
        np.testing.assert_array_less(
            np.abs((Ft - gl(lambda s: curve.dtheta(s) ** 2, 0, L)) / lead_t - 1.0), 8.0 / Ns)
        # Cap on the finest error: within 5 % of the predicted end defect at N = 128.
        assert abs(err[-1]) <= 1.05 * abs(lead_b[-1] + lead_t[-1])
        # ... and the O(h²) remainder is below 1e-3 relative there (observed 3e-4, 6e-5).
        assert abs(rem[-1]) <= 1e-3 * F


def test_helix_discrete_energy_closed_form():
    """For the helix s_i = ih exactly, so F_N^bend = (N−1)|Δ_h u|²/h³ with
    |u(s+h) − 2u(s) + u(s−h)| = 4a sin²(h/2c), and F_N^tor = Σ (θ(m_{i+1}) − θ(m_i))²/h,
    m_i = (i − ½)h: the energy of the recovery sequence is known to round-off."""
    curve = CURVES["helix"]
    a, c, L = curve.a, curve.c, curve.L
    for N in (16, 64):
        rN, s = equal_chord_polygon(curve, N)
        X = curve.u(s)
        E = discrete_energy(X, curve.theta(0.5 * (s[:-1] + s[1:])), length=L)
        h = L / N
        m = (np.arange(1, N + 1) - 0.5) * h
        Fb = (N - 1) * (4 * a * np.sin(h / (2 * c)) ** 2) ** 2 / h**3
        Ft = np.sum(np.diff(curve.theta(m)) ** 2) / h
        # 1 − t·t ≈ ψ²/2 ~ 1e-2..1e-3 carries relative error ~eps/ψ², plus the ~1e-13
        # placement error of the nodes.
        np.testing.assert_allclose(E.F_bend, Fb, rtol=1e-10)
        np.testing.assert_allclose(E.F_tor, Ft, rtol=1e-11)
        np.testing.assert_allclose(E.F_bend,
                                   discrete_energy(X, length=L, form="spline").F_bend,
                                   rtol=1e-12)


def test_spline_converges_uniformly(sequence):
    """y_N → u and z_N → θ in max norm (section "Convergence (y_N, z_N) → (u, θ)")."""
    curve, seq = sequence
    L = curve.L
    t = np.linspace(0.0, L, 20001)
    uu, th = curve.u(t), curve.theta(t)
    ey, ez = [], []
    for d in seq:
        sp = FramedSpline(d["X"], d["phi"], L)
        ey.append(np.max(np.linalg.norm(sp(t) - uu, axis=1)))
        ez.append(np.max(np.abs(sp.angle(t) - th)))
        N = d["N"]
        # The paper's bounds: ‖u'‖ L/N + (5/2) r_N and ‖θ'‖∞ (5/2) L/N.
        assert ey[-1] <= L / N + 2.5 * d["rN"]
        assert ez[-1] <= np.max(np.abs(curve.dtheta(t))) * 2.5 * L / N
    # Observed: y_N − u = O(N⁻²) (midpoints of chords are O(h²) from u), z_N − θ = O(N⁻¹)
    # (z_N is constant on the end half cells).
    assert 1.9 <= order(NS, ey) <= 2.1, ey
    # Finest error: the sagitta of a chord of length h is κh²/8 (observed 0.125 κ_max h²).
    assert ey[-1] <= 0.13 * curve.kappa_max() * (L / NS[-1]) ** 2
    if curve.name != "straight_ends":
        assert 0.95 <= order(NS, ez) <= 1.05, ez
    # Finest error: ≤ max|θ'|·h/2 + O(h²), the constant end value missing θ' on h/2
    # (observed 0.500 max|θ'| h, resp. O(h²) for straight ends).
    assert ez[-1] <= 0.51 * np.max(np.abs(curve.dtheta(t))) * L / NS[-1]
