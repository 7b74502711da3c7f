"""Stability verdicts and critical loads against published values (issue 4).

The critical loads are found by ``critical_point`` (Brent on the smallest reduced-Hessian
eigenvalue).  For the straight strut the discrete problem is the second-difference
eigenproblem, whose relative error is exactly ``(sin x / x)² − 1 ≈ −x²/3`` with
``x = π h / (2ℓ)`` for the mode wavelength ``2ℓ`` — so the order is 2 and the constant
is known: ``−π²/(12 N²)`` pinned–pinned, ``−π²/(3 N²)`` clamped–clamped.
"""
import math

import numpy as np
import pytest
from helpers import second_order_cap

import rodopt as R

ROD = R.Rod(length=1.0, bending=1.0, twisting=1.0)
NS = [25, 50, 100]
GREENHILL_X = 8.986818916  # 2 × first positive root of tan y = y (tan(x/2) = x/2)


def pinned(P):
    return R.Scene(ROD, R.Pin(), R.Pin(position=(1, 0, 0), slide=(1, 0, 0), force=(-P, 0, 0)))


def clamped(P):
    return R.Scene(ROD, R.Clamp(), R.Clamp(position=(1, 0, 0), slide=(1, 0, 0), force=(-P, 0, 0)))


@pytest.mark.parametrize("make,exact,const", [
    (pinned, math.pi**2, math.pi**2 / 12),        # Euler: π²B/L²
    (clamped, 4 * math.pi**2, math.pi**2 / 3),    # 4π²B/L²
])
def test_euler_critical_load(make, exact, const, order):
    errs = [R.critical_parameter(make, 0.5 * exact, 1.5 * exact, N=N) / exact - 1 for N in NS]
    assert order(NS, np.abs(errs)) == pytest.approx(2.0, abs=0.1)
    # the discrete Laplacian's own error, −const/N² (to 1 % of itself)
    assert np.allclose(errs, [-const / N**2 for N in NS], rtol=0.01)
    assert abs(errs[-1]) < 1.02 * const / 100**2  # pinned 8.2e-5; clamped 3.3e-4 (see note)


@pytest.mark.parametrize("C", [1.0, 3.0])
def test_greenhill_threshold(C, order):
    """Straight clamped rod, far clamp sliding axially with zero force, twisted by turns:
    loses stability at m L/B = 8.9868, m = CΘ/L (Greenhill 1883)."""
    def scene(turns):
        return R.Scene(R.Rod(1.0, 1.0, C), R.Clamp(),
                       R.Clamp(position=(1, 0, 0), slide=(1, 0, 0), turns=turns))
    exact = GREENHILL_X / (2 * math.pi * C)
    errs = [abs(R.critical_parameter(scene, 0.6 * exact, 1.4 * exact, N=N) / exact - 1) for N in NS]
    assert order(NS, errs) == pytest.approx(2.0, abs=0.1)
    # cap tied to the order: C·h² with C from the N = 25 error against Greenhill's value
    # (the discrete threshold has no closed form here; measured 5.92/N² → 6.02/N²)
    assert errs[-1] <= second_order_cap(NS, errs)


@pytest.mark.parametrize("C", [1.0, 0.5])
def test_michell_ring(C, order):
    """Closed ring with total twist Tw: energy 2π²(B + C Tw²)/L; loses stability at
    C·Tw = √3·B (mode n = 2; Michell 1889, Zajac 1962, Goriely 2006)."""
    exact = math.sqrt(3.0) / C
    errs = [abs(R.critical_parameter(lambda tw: R.Ring(R.Rod(1, 1, C), turns=tw),
                                     0.6 * exact, 1.4 * exact, N=N) / exact - 1) for N in NS]
    assert order(NS, errs) == pytest.approx(2.0, abs=0.1)
    # cap tied to the order: C·h² with C from the N = 25 error against Michell's value
    # (measured −8.13/N² → −8.22/N²)
    assert errs[-1] <= second_order_cap(NS, errs)
    tw = 0.8 * exact
    res = R.solve(R.Ring(R.Rod(1, 1, C), turns=tw), N=200)
    # regular 200-gon: bending N(1 − cos 2π/N)/h = 2π²(1 − O(N⁻²)), twist exact
    assert res.energy == pytest.approx(2 * math.pi**2 * (1 + C * tw**2), rel=1e-4)
    assert res.stability.verdict == "stable"
    past = R.solve(R.Ring(R.Rod(1, 1, C), turns=1.2 * exact), N=100).stability
    assert past.verdict == "unstable" and past.negative == 2  # the n = 2 pair


def test_verdicts_and_modes():
    cant = R.solve(R.Scene(ROD, R.Clamp(), R.Free(force=(0, -2, 0))), N=80).stability
    assert cant.verdict == "stable" and cant.negative == 0
    above = R.solve(pinned(1.2 * math.pi**2), N=80).stability
    assert above.verdict == "unstable" and above.negative == 1
    # the buckling mode of the straight pinned strut is the half sine
    s = np.linspace(0, 1, 81)
    mode = above.modes[0][:, 1]
    mode = mode * np.sign(mode[40])
    assert np.allclose(mode, np.sin(np.pi * s), atol=2e-3)
    # eigenvalues approximate the continuum second variation (nπ)² − P
    below = R.solve(pinned(0.5 * math.pi**2), N=200).stability
    assert below.eigenvalues[:2] == pytest.approx([0.5 * math.pi**2, 3.5 * math.pi**2], rel=2e-3)


def test_redundant_active_rows_are_dropped_before_the_shift_invert():
    """A support on an obstacle's surface holds a node that the contact row holds too:
    the active rows are linearly dependent and the KKT matrix [[H − σI, Aᵀ], [A, 0]] is
    exactly singular.  The reduction keeps a basis of the rows, and the eigenvalues of H
    on null(A) are then those of the dense reduced Hessian."""
    import scipy.linalg as sla
    import scipy.sparse as sp

    from rodopt.nlp import stability as S
    n = 120
    rng = np.random.default_rng(3)
    H = sp.diags(np.linspace(-2.0, 5.0, n)).tocsc()
    rows = rng.standard_normal((3, n))
    A = sp.csr_matrix(np.vstack([rows, rows[0], rows[1] - 2.0 * rows[2]]))  # 5 rows, rank 3
    with pytest.raises(RuntimeError):
        S._shift_invert(H, A, 4)  # the singular KKT matrix (what a redundant row did)
    B = S._independent_rows(A)
    assert B.shape == (3, n)
    tiny = sp.csr_matrix(np.vstack([rows[0], rows[1], 1e-12 * rows[2]]))  # independent, whatever the scales
    assert S._independent_rows(tiny).shape == (3, n)
    w, _ = S._shift_invert(H, B, 4)
    Z = sla.null_space(A.toarray())
    exact = np.linalg.eigvalsh(Z.T @ H.toarray() @ Z)
    near = exact[np.argsort(np.abs(exact + 1e-3))[:4]]  # the 4 nearest the shift σ = −1e-3
    np.testing.assert_allclose(np.sort(w), np.sort(near), atol=1e-9)
