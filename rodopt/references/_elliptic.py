"""Incomplete elliptic integrals and the Jacobi amplitude, robust for every real angle.

scipy's ``ellipkinc`` / ``ellipeinc`` return wrong values for some arguments (scipy issue
#19498: scipy 1.17.1 gives ``ellipeinc(1.1872410672083598, 0.09871763252779155) = 1.5490``
where the true value is 1.16620; ``ellipkinc`` is wrong there too). Here the incomplete
integrals are built from Carlson's symmetric forms ``elliprf`` / ``elliprd``, which scipy
computes reliably, on the reduced angle ``|r| <= pi/2`` and extended to every real angle
by the quasi-periodicity ``F(r + n pi) = F(r) + 2 n K``, ``E(r + n pi) = E(r) + 2 n E``.

All functions use the *parameter* ``m = k**2`` (scipy's convention, not the modulus ``k``).
Near ``m = 1`` pass the complementary parameter ``mc = 1 - m`` explicitly: ``1 - m`` rounded
from ``m`` loses the digits on which ``K`` depends logarithmically.

References
----------
B. C. Carlson, "Numerical computation of real or complex elliptic integrals",
Numer. Algorithms 10 (1995) 13-26; DLMF 19.25.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import special

__all__ = ["complete_e", "complete_k", "ellip_d", "ellip_e", "ellip_f", "jacobi_amplitude"]


def _check_parameter(m: float, mc: float | None) -> tuple[float, float]:
    m = float(m)
    mc = 1.0 - m if mc is None else float(mc)
    if not (0.0 <= m <= 1.0) or not (0.0 < mc <= 1.0) or abs(m + mc - 1.0) > 1e-15:
        raise ValueError(
            f"elliptic parameter m must satisfy 0 <= m <= 1 with mc = 1 - m > 0; "
            f"got m={m!r}, mc={mc!r}"
        )
    return m, mc


def complete_k(m: float, mc: float | None = None) -> float:
    """Complete elliptic integral of the first kind ``K(m)`` (accurate as ``m -> 1``).

    Parameters
    ----------
    m : float
        Parameter ``k**2`` in ``[0, 1)``.
    mc : float, optional
        Complementary parameter ``1 - m``; pass it when ``m`` is close to 1.
    """
    m, mc = _check_parameter(m, mc)
    return float(special.ellipkm1(mc))


def complete_e(m: float, mc: float | None = None) -> float:
    """Complete elliptic integral of the second kind ``E(m)``, via Carlson forms."""
    m, mc = _check_parameter(m, mc)
    # E(m) = R_F(0, mc, 1) - m/3 R_D(0, mc, 1): uses mc, not a rounded 1 - m.
    return float(special.elliprf(0.0, mc, 1.0) - m / 3.0 * special.elliprd(0.0, mc, 1.0))


def _reduce(phi: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    phi = np.asarray(phi, dtype=float)
    n = np.round(phi / np.pi)
    return n, phi - n * np.pi


def _delta2(r: NDArray[np.float64], mc: float) -> NDArray[np.float64]:
    # 1 - m sin^2 r, written without cancellation when m is close to 1
    s, c = np.sin(r), np.cos(r)
    return c * c + mc * s * s


def ellip_f(phi: ArrayLike, m: float, mc: float | None = None) -> NDArray[np.float64]:
    """Incomplete elliptic integral of the first kind ``F(phi | m)`` for any real ``phi``.

    Parameters
    ----------
    phi : array_like, shape (...)
        Amplitude in radians, any real value (not restricted to ``[-pi/2, pi/2]``).
    m : float
        Parameter ``k**2`` in ``[0, 1)``.
    mc : float, optional
        ``1 - m``, passed exactly when ``m`` is close to 1.

    Returns
    -------
    ndarray, shape (...)
        ``F(phi | m) = int_0^phi dt / sqrt(1 - m sin^2 t)``.
    """
    m, mc = _check_parameter(m, mc)
    n, r = _reduce(phi)
    s, c = np.sin(r), np.cos(r)
    reduced = s * special.elliprf(c * c, _delta2(r, mc), 1.0)
    return reduced + 2.0 * n * complete_k(m, mc)


def ellip_e(phi: ArrayLike, m: float, mc: float | None = None) -> NDArray[np.float64]:
    """Incomplete elliptic integral of the second kind ``E(phi | m)`` for any real ``phi``.

    Parameters and conventions as in :func:`ellip_f`;
    ``E(phi | m) = int_0^phi sqrt(1 - m sin^2 t) dt``.
    """
    m, mc = _check_parameter(m, mc)
    n, r = _reduce(phi)
    s, c = np.sin(r), np.cos(r)
    d2 = _delta2(r, mc)
    reduced = s * special.elliprf(c * c, d2, 1.0) - m / 3.0 * s**3 * special.elliprd(
        c * c, d2, 1.0
    )
    return reduced + 2.0 * n * complete_e(m, mc)


def ellip_d(phi: ArrayLike, m: float, mc: float | None = None) -> NDArray[np.float64]:
    """Incomplete integral ``D(phi | m) = int_0^phi sin^2 t / sqrt(1 - m sin^2 t) dt``.

    ``D = (F - E) / m`` without the cancellation of that difference at small ``m``
    (``E = F - m D``); Carlson form ``D = sin^3(phi)/3 R_D(cos^2, 1 - m sin^2, 1)``
    (DLMF 19.25.13), extended by ``D(r + n pi) = D(r) + 2 n D(pi/2)``.
    Conventions as in :func:`ellip_f`.
    """
    m, mc = _check_parameter(m, mc)
    n, r = _reduce(phi)
    s, c = np.sin(r), np.cos(r)
    reduced = s**3 / 3.0 * special.elliprd(c * c, _delta2(r, mc), 1.0)
    return reduced + 2.0 * n * float(special.elliprd(0.0, mc, 1.0)) / 3.0


def jacobi_amplitude(u: ArrayLike, m: float, mc: float | None = None) -> NDArray[np.float64]:
    """Jacobi amplitude ``am(u | m)``: the angle ``phi`` with ``F(phi | m) = u``.

    ``u`` is reduced to ``r = u - 2 n K`` in ``[-K, K]`` (``am(u) = n pi + am(r)``); scipy's
    ``ellipj`` gives the starting value (its ``ph`` is unreliable for ``|u| > K`` as
    ``m -> 1``), then bracketed Newton steps on the Carlson-based :func:`ellip_f`
    (``dF/dphi = 1/dn``, bisection when a step leaves the bracket) invert it to
    round-off; then ``sn = sin(am)``, ``cn = cos(am)``, ``dn = sqrt(cos^2 + mc sin^2)``.

    Parameters
    ----------
    u : array_like, shape (...)
        Argument, any real value.
    m, mc : float
        Parameter and complementary parameter as in :func:`ellip_f`.

    Returns
    -------
    ndarray, shape (...)
        The amplitude in radians (continuous, unbounded in ``u``).
    """
    m, mc = _check_parameter(m, mc)
    u = np.asarray(u, dtype=float)
    K = complete_k(m, mc)
    n = np.round(u / (2.0 * K))
    r = u - 2.0 * n * K
    phi = np.clip(special.ellipj(r, m)[3], -0.5 * np.pi, 0.5 * np.pi)
    lo, hi = np.full_like(r, -0.5 * np.pi), np.full_like(r, 0.5 * np.pi)
    for _ in range(100):
        f = ellip_f(phi, m, mc) - r
        lo, hi = np.where(f < 0, phi, lo), np.where(f > 0, phi, hi)
        new = phi - f * np.sqrt(_delta2(phi, mc))
        new = np.where((new > lo) & (new < hi), new, 0.5 * (lo + hi))
        done = np.abs(new - phi) <= 2e-16 * np.maximum(1.0, np.abs(phi))
        phi = np.where(f == 0, phi, new)
        if np.all(done | (f == 0)):
            break
    return phi + n * np.pi
