"""The post-buckled cantilever column (Euler's elastica under a dead axial end load).

Clamped at the origin with tangent +x, free at ``s = L`` under a dead compressive force
``(-P, 0)``. Euler's elastica (the pendulum analogy, ``B theta'' = -P sin theta``,
``theta(0) = 0``, ``theta'(L) = 0``): with the tip angle ``alpha`` and ``k = sin(alpha/2)``,

    theta(s) = 2 arcsin(k sn(K s / L | k^2)),    sqrt(P / B) L = K(k),
    P / P_cr = (2 K(k) / pi)^2,   P_cr = pi^2 B / (4 L^2),
    u(L) = (L (2 E(k)/K(k) - 1), 2 k L / K(k)),

the closed form evaluated with Carlson's integrals (:mod:`._elliptic`) and the Jacobi
amplitude. Sources: Euler 1744, *Methodus inveniendi*, Additamentum I; Love's Treatise
§263; Timoshenko & Gere, *Theory of Elastic Stability* (2nd ed. 1961) §2.7, whose table
gives ``P/P_cr = 1.0154, 1.1517, 1.8848, 4.0301`` at ``alpha = 20, 60, 120, 160`` degrees.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._elliptic import complete_e, complete_k
from ._inflectional import InflectionalElastica
from ._results import PlanarSolution, check_finite, check_positive, frozen, make_reactions, planar_fields
from .bvp import ClampedEnd, FreeEnd, solve_planar_bvp

__all__ = ["BuckledColumn", "buckled_column"]

SOURCE = ("Euler 1744; Love's Treatise §263; Timoshenko & Gere, Theory of Elastic Stability §2.7 "
          "(post-buckled cantilever column, P/P_cr = (2K(k)/pi)^2, k = sin(alpha/2))")


@dataclass(frozen=True, kw_only=True)
class BuckledColumn(PlanarSolution):
    """A post-buckled cantilever column; the fields of :class:`PlanarSolution` and:

    Attributes
    ----------
    alpha : float
        Tip angle ``theta(L)`` [rad] (its sign is the side of buckling: > 0 towards +y).
    load : float
        Compressive dead tip force ``P`` [N]; the force is ``(-P, 0, 0)``.
    critical_load : float
        ``P_cr = pi^2 B / (4 L^2)`` [N].
    load_ratio : float
        ``P / P_cr = (2 K / pi)^2``.
    tip_deflection : float
        Lateral tip displacement ``y(L) = sign(alpha) 2 k L / K`` [m].
    axial_shortening : float
        ``L - x(L) = 2 L (1 - E / K)`` [m].
    modulus_m : float
        ``m = k^2 = sin^2(alpha / 2)``.
    """

    alpha: float
    load: float
    critical_load: float
    load_ratio: float
    tip_deflection: float
    axial_shortening: float
    modulus_m: float


def buckled_column(alpha_deg: float, L: float = 1.0, B: float = 1.0, method: str = "elliptic") -> BuckledColumn:
    """Post-buckled cantilever column with tip angle ``alpha_deg`` degrees (in (-180, 180)).

    The dead load is ``P = (2 K(k)/pi)^2 P_cr`` along -x, ``k = sin(alpha/2)``; the rod
    buckles towards +y for ``alpha > 0`` (the mirror image for ``alpha < 0``; 0 is the
    straight column at the bifurcation load ``P_cr``). The branch is stable (in-plane).
    ``method = "solve_bvp"`` solves the same problem (this ``P``) by collocation at tol
    1e-10 from a guess of this shape's sign (independent cross-check).
    Reactions: start force ``(P, 0, 0)``, start moment ``-(u(L) x F) = -P y(L)``.
    Source: Euler 1744; Love's Treatise §263; Timoshenko & Gere §2.7.

    Parameters
    ----------
    alpha_deg : float
        Tip angle in degrees, ``|alpha_deg| < 180``.
    L, B : float
        Length [m], bending stiffness [N m^2].
    method : {"elliptic", "solve_bvp"}
    """
    a_deg = check_finite("alpha_deg", alpha_deg)
    if not abs(a_deg) < 180.0:
        raise ValueError(f"alpha_deg must lie in (-180, 180), got {alpha_deg!r}")
    L, B = check_positive("L", L), check_positive("B", B)
    alpha = math.radians(a_deg)
    sigma = 1.0 if alpha >= 0.0 else -1.0
    half = 0.5 * abs(alpha)
    m, mc = math.sin(half) ** 2, math.cos(half) ** 2  # mc exact as alpha -> pi
    K, E = complete_k(m, mc), complete_e(m, mc)
    lam = K / L
    P = B * lam**2
    P_cr = math.pi**2 * B / (4.0 * L**2)
    F = np.array([-P, 0.0])
    k = math.sqrt(m)
    extra = dict(alpha=alpha, load=P, critical_load=P_cr, load_ratio=(2.0 * K / math.pi) ** 2,
                 tip_deflection=sigma * 2.0 * k * L / K, axial_shortening=2.0 * L * (1.0 - E / K),
                 modulus_m=m)
    if method == "solve_bvp":
        theta = lambda s: alpha * np.sin(0.5 * np.pi * s / L)  # noqa: E731  (the Euler mode)
        sol = solve_planar_bvp(ClampedEnd(), FreeEnd(force=F), L, B, theta_guess=theta, force_guess=F)
        return BuckledColumn(**{**planar_fields(sol), "source": SOURCE}, **extra)
    if method != "elliptic":
        raise ValueError(f"method must be 'elliptic' or 'solve_bvp', got {method!r}")
    el = InflectionalElastica(m, mc, lam, 0.0, 0.0, sigma, B)
    tip = el.position(np.array([L]))[0]
    bend = el.bending_energy(L)
    work = float(F @ tip)
    return BuckledColumn(
        L=L, B=B, energy=bend - work, bending_energy=bend, load_work=work,
        tip=frozen([tip[0], tip[1], 0.0]), tip_angle=float(el.angle(np.array([L]))[0]),
        reactions=make_reactions(start=(-F, [0.0, 0.0, -(tip[0] * F[1] - tip[1] * F[0])])),
        supports=("clamp", "free"), source=SOURCE, method="elliptic",
        _angle=el.angle, _curvature=el.curvature, _position=el.position,
        _force=lambda s: np.tile(F, (len(s), 1)), **extra,
    )
