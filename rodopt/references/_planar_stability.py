"""In-plane second variation of a planar elastica (Ritz method).

For angle perturbations ``eta(s)`` of an equilibrium with internal force ``n(s)``, the
second variation of the energy (with the end-position constraint's multiplier ``-n``) is

    Q[eta] = int_0^L ( B eta'^2 + (n . u') eta^2 ) ds,

over ``eta`` with ``eta = 0`` at clamps and, when the end position is prescribed (clamp
or pin at ``s = L``), ``int_0^L u'_perp eta ds = 0``, ``u'_perp = (-sin theta, cos theta)``
(Audoly & Pomeau 2010, ch. 3; Maddocks 1984 for the conjugate-point view). The
smallest Rayleigh quotient ``Q / int eta^2`` is approximated from above by trigonometric
modes that satisfy the angle conditions exactly.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import eigh, null_space


def _modes(start_fixed: bool, end_fixed: bool, n: int,
           x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Values and derivatives (per unit x), shape (n, len(x)), x = s / L in [0, 1]."""
    j = np.arange(1, n + 1)[:, None]
    if start_fixed:
        k = (j if end_fixed else j - 0.5) * np.pi
        return np.sin(k * x), k * np.cos(k * x)
    k = (j - 0.5 if end_fixed else j - 1.0) * np.pi
    return np.cos(k * x), -k * np.sin(k * x)


def smallest_eigenvalue(sol, n_modes: int = 48) -> float:
    """Smallest eigenvalue [N] of ``Q`` relative to ``int eta^2 ds`` (see module doc) of
    ``sol``, a ``PlanarSolution`` (its supports, ``L``, ``B``, ``angle`` and
    ``internal_force``)."""
    if int(n_modes) < 4:
        raise ValueError(f"n_modes must be an integer >= 4, got {n_modes!r}")
    n_modes = int(n_modes)
    start, end = sol.supports
    L = sol.L
    g, w = np.polynomial.legendre.leggauss(max(4 * n_modes, 200))
    x, w = 0.5 * (g + 1.0), 0.5 * w * L
    s = x * L
    phi, dphi = _modes(start == "clamp", end == "clamp", n_modes, x)
    dphi = dphi / L
    th = sol.angle(s)
    tension = np.einsum("ij,ij->i", sol.internal_force(s)[:, :2],
                        np.column_stack([np.cos(th), np.sin(th)]))
    Q = (dphi * (sol.B * w)) @ dphi.T + (phi * (tension * w)) @ phi.T
    M = (phi * w) @ phi.T
    if end in ("clamp", "pin"):
        A = np.vstack([-np.sin(th), np.cos(th)]) * w @ phi.T
        Z = null_space(A, rcond=1e-10)
        Q, M = Z.T @ Q @ Z, Z.T @ M @ Z
    return float(eigh(Q, M, eigvals_only=True, subset_by_index=[0, 0])[0])
