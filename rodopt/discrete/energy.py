"""The paper's discrete energy (section "An energy depending only on nearest
neighbors"):

    Bend_i = 2 sin²(ψ_i/2) (r_i³ + r_{i+1}³) / T_i⁴,   Tor_i = (φ_{i+1} − φ_i)² / T_i,
    F_N^bend = λ³ Σ Bend_i,   F_N^tor = λ Σ Tor_i,   T_i = (r_i + r_{i+1})/2,  λ = ℓ/L,

with ``2 sin²(ψ/2) = 1 − t_i·t_{i+1}`` (smooth at the straight rod), the Bergou et al.
variant ``tan²`` in place of ``sin²``, the half-cell terms of the node clamp, and the
soft and hard length penalties.  The per-node terms take ``cos ψ`` and work on numpy
arrays and CasADi symbols alike.

The physical energy is ``(B/2) F_N^bend + (C/2) F_N^tor``; the paper's setting is
``B = C = 2``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rodopt.validate import choice, finite_scalar

from . import geometry

VARIANTS = ("sin", "tan")


def _turn_factor(cos_psi, variant: str):
    """``2 sin²(ψ/2) = 1 − cos ψ`` or ``2 tan²(ψ/2) = 2(1 − cos ψ)/(1 + cos ψ)``."""
    if variant == "sin":
        return 1.0 - cos_psi
    return 2.0 * (1.0 - cos_psi) / (1.0 + cos_psi)


def bend_node(cos_psi, r_a, r_b, variant: str = "sin"):
    """``Bend_i`` for one interior node (or a batch), dimension 1/length.

    Parameters
    ----------
    cos_psi : float or array
        ``t_i · t_{i+1}``.
    r_a, r_b : float or array
        Lengths of the edges before and after the node.
    variant : {"sin", "tan"}
        The paper's ``sin²`` or Bergou et al.'s ``tan²``.
    """
    T = 0.5 * (r_a + r_b)
    return _turn_factor(cos_psi, variant) * (r_a**3 + r_b**3) / T**4


def bend_half_cell(cos_psi, r, variant: str = "sin"):
    """Bending term of the node clamp: ghost tangent at the end node against the end
    edge of length ``r``, over the half cell ``T = r/2`` from the node to the edge
    midpoint: ``(4/T) sin²(ψ/2)`` (the equal-edge ``(4/r) sin²(ψ/2)`` with the cell
    length halved), so that the clamp acts at the node and keeps second order."""
    T = 0.5 * r
    return 2.0 * _turn_factor(cos_psi, variant) / T


def twist_node(dphi, r_a, r_b):
    """``Tor_i = (φ_{i+1} − φ_i)² / T_i``."""
    return dphi**2 / (0.5 * (r_a + r_b))


def twist_half_cell(dphi, r):
    """Twist term of the node clamp over the half cell ``T = r/2``."""
    return dphi**2 / (0.5 * r)


@dataclass(frozen=True)
class DiscreteEnergy:
    """The discrete energy of a framed polygon.

    Attributes
    ----------
    bending : float
        ``(B/2) F_N^bend``, in energy units.
    twist : float
        ``(C/2) F_N^tor``.
    total : float
        ``bending + twist``.
    F_bend, F_tor : float
        The paper's functionals (``B = C = 2`` normalisation), in 1/length.
    lam : float
        ``λ = ℓ(X)/L``.
    """

    bending: float
    twist: float
    total: float
    F_bend: float
    F_tor: float
    lam: float


def discrete_energy(positions, angles=None, *, bending: float = 2.0, twisting: float = 2.0,
                    length: float | None = None, form: str = "local",
                    variant: str = "sin") -> DiscreteEnergy:
    """Evaluate the paper's discrete energy of a framed polygon ``(X, Φ)``.

    Parameters
    ----------
    positions : (N+1, 3) array
        Nodes ``X`` (2 columns are accepted for planar polygons).
    angles : (N,) array, optional
        Edge angles ``Φ`` against the discrete Bishop frame (radians); default 0.
    bending, twisting : float
        ``B`` and ``C``; the defaults 2, 2 give the paper's ``F_N`` exactly.
    length : float, optional
        ``L`` (default: the polygon length ``ℓ(X)``, i.e. ``λ = 1``).
    form : {"local", "spline"}
        ``"local"``: ``λ³ Σ Bend_i`` and ``λ Σ Tor_i``; ``"spline"``: the exact integrals
        ``∫|y''|²`` and ``∫|z'|²`` of the paper's framed spline (they agree, by the
        paper's Proposition).
    variant : {"sin", "tan"}
        Bending term (``"spline"`` exists only for ``"sin"``).

    Returns
    -------
    DiscreteEnergy
    """
    X = np.asarray(positions, dtype=float)
    if X.ndim != 2 or X.shape[1] not in (2, 3) or X.shape[0] < 2:
        raise ValueError(f"positions must have shape (N+1, 3) with N >= 1, got {X.shape}")
    if not np.all(np.isfinite(X)):
        raise ValueError("positions must be finite")
    if X.shape[1] == 2:
        X = np.column_stack([X, np.zeros(len(X))])
    N = len(X) - 1
    phi = np.zeros(N) if angles is None else np.asarray(angles, dtype=float).reshape(-1)
    if phi.shape != (N,):
        raise ValueError(f"angles must have shape (N,) = ({N},), got {phi.shape}")
    if not np.all(np.isfinite(phi)):
        raise ValueError("angles must be finite")
    B = finite_scalar("bending", bending, positive=True)
    C = finite_scalar("twisting", twisting, positive=True)
    choice("form", form, ("local", "spline"))
    choice("variant", variant, VARIANTS)
    r = geometry.lengths(X)
    if np.any(r <= 0):
        raise ValueError("positions must not repeat (an edge has zero length)")
    L = float(r.sum()) if length is None else finite_scalar("length", length, positive=True)
    lam = float(r.sum()) / L
    if form == "spline":
        if variant != "sin":
            raise ValueError("form='spline' exists only for variant='sin' (the paper's energy)")
        from .spline import FramedSpline
        sp = FramedSpline(X, phi, L)
        Fb, Ft = sp.bending_integral(), sp.twist_integral()
    else:
        t = geometry.tangents(X)
        c = np.sum(t[:-1] * t[1:], axis=1)
        Fb = lam**3 * float(np.sum(bend_node(c, r[:-1], r[1:], variant)))
        Ft = lam * float(np.sum(twist_node(np.diff(phi), r[:-1], r[1:])))
    return DiscreteEnergy(bending=0.5 * B * Fb, twist=0.5 * C * Ft,
                          total=0.5 * B * Fb + 0.5 * C * Ft, F_bend=Fb, F_tor=Ft, lam=lam)
