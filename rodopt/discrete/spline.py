"""The paper's framed spline ``(y^X, z^{X,Φ})`` of a framed polygon (subsection
"Assigning a framed spline to a set of points and angles").

``η^X`` on ``[0, ℓ]`` runs straight from ``x_0`` to the midpoint of edge 1, joins the
midpoints of consecutive edges by cubic Hermite pieces whose end slopes are the unit
edge tangents, and runs straight into ``x_N``; ``y^X(t) = η^X(λ t)`` on ``[0, L]``.  The
angle ``ζ`` is piecewise linear between edge midpoints (constant on the end pieces),
``z(t) = ζ(λ t)``.  The spline is the object to compare pointwise with a continuum
shape, and its exact integrals ``∫|y''|²``, ``∫|z'|²`` equal the local energy.
"""
from __future__ import annotations

import numpy as np

from . import geometry


class FramedSpline:
    """The framed spline of nodes ``X`` (N+1, 3) and angles ``Φ`` (N,) for length ``L``.

    Parameters
    ----------
    X : (N+1, 3) array
        Nodes.
    angles : (N,) array
        Edge angles against the Bishop frame, in radians.
    length : float
        The rod length ``L`` (sets ``λ = ℓ(X)/L``).
    """

    def __init__(self, X: np.ndarray, angles: np.ndarray, length: float) -> None:
        X = np.asarray(X, dtype=float)
        if X.ndim != 2 or X.shape[1] not in (2, 3) or len(X) < 2:
            raise ValueError(f"X must have shape (N+1, 3) with N >= 1, got {X.shape}")
        if X.shape[1] == 2:
            X = np.column_stack([X, np.zeros(len(X))])
        self.X = X
        self.phi = np.asarray(angles, dtype=float).reshape(-1)
        if self.phi.shape != (len(X) - 1,):
            raise ValueError(f"angles must have shape (N,) = ({len(X) - 1},), got {self.phi.shape}")
        self.r = geometry.lengths(X)
        self.t = geometry.tangents(X)
        self.ell = float(self.r.sum())
        self.L = float(length)
        self.lam = self.ell / self.L
        cum = np.cumsum(self.r)
        # knots τ_0 = 0, τ_i = edge-i midpoint (i = 1..N), τ_{N+1} = ℓ
        self.tau = np.concatenate([[0.0], cum - 0.5 * self.r, [self.ell]])
        mid = 0.5 * (X[:-1] + X[1:])
        T = np.diff(self.tau)[1:-1]  # (N−1,) = (r_i + r_{i+1})/2
        P0, P1, m0, m1 = mid[:-1], mid[1:], self.t[:-1], self.t[1:]
        d = (P1 - P0) / T[:, None]
        self._T = T
        self._P0, self._m0 = P0, m0
        self._Bc = (3.0 * d - 2.0 * m0 - m1) / T[:, None]
        self._Ac = (m0 + m1 - 2.0 * d) / T[:, None] ** 2

    def _locate(self, t: np.ndarray):
        tau = np.clip(np.asarray(t, dtype=float) * self.lam, 0.0, self.ell)
        k = np.clip(np.searchsorted(self.tau, tau, side="right") - 1, 0, len(self.tau) - 2)
        return tau, k

    def __call__(self, t, derivative: int = 0) -> np.ndarray:
        """``y^X(t)`` (or its first/second derivative in ``t``), shape (len(t), 3)."""
        tau, k = self._locate(np.atleast_1d(t))
        N = len(self.r)
        out = np.zeros((len(tau), 3))
        first, last = k == 0, k == N
        mid = ~(first | last)
        if derivative == 0:
            out[first] = self.X[0] + tau[first, None] * self.t[0]
            out[last] = self.X[-1] - (self.ell - tau[last, None]) * self.t[-1]
        elif derivative == 1:
            out[first] = self.t[0]
            out[last] = self.t[-1]
        j = k[mid] - 1
        u = (tau[mid] - self.tau[k[mid]])[:, None]
        A, Bc = self._Ac[j], self._Bc[j]
        if derivative == 0:
            out[mid] = self._P0[j] + self._m0[j] * u + Bc * u**2 + A * u**3
        elif derivative == 1:
            out[mid] = self._m0[j] + 2.0 * Bc * u + 3.0 * A * u**2
        elif derivative == 2:
            out[mid] = 2.0 * Bc + 6.0 * A * u
        else:
            raise ValueError(f"derivative must be 0, 1 or 2, got {derivative}")
        return out * self.lam**derivative

    def angle(self, t) -> np.ndarray:
        """``z^{X,Φ}(t)``, shape (len(t),)."""
        tau, _ = self._locate(np.atleast_1d(t))
        return np.interp(tau, self.tau[1:-1], self.phi)

    def bending_integral(self) -> float:
        """Exact ``∫_0^L |y''|² dt = λ³ Σ ∫_0^{T_i} |S_i''|²`` (the straight ends add 0)."""
        T, A, Bc = self._T, self._Ac, self._Bc
        per = (4.0 * np.sum(Bc * Bc, axis=1) * T + 12.0 * np.sum(Bc * A, axis=1) * T**2
               + 12.0 * np.sum(A * A, axis=1) * T**3)
        return float(self.lam**3 * per.sum())

    def twist_integral(self) -> float:
        """Exact ``∫_0^L |z'|² dt = λ Σ (φ_{i+1} − φ_i)² / T_i``."""
        return float(self.lam * np.sum(np.diff(self.phi) ** 2 / self._T))


def framed_spline(X: np.ndarray, frames: np.ndarray, length: float) -> FramedSpline:
    """The framed spline of nodes ``X`` (N+1, 3) with material frames ``frames``
    (N, 3, 3; columns t, d2, d3): the angles are those of d2 against the Bishop frame
    that starts at the first edge's d2, unwrapped."""
    bish = geometry.bishop_frames(X, frames[0, :, 1])
    phi = geometry.frame_twist(bish[:, :, 0], bish[:, :, 1], frames[:, :, 0], frames[:, :, 1])
    return FramedSpline(X, np.unwrap(phi), length)
