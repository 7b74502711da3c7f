"""Cantilevers: tip force at any angle, end moment, uniform distributed load.

All start clamped at the origin with tangent +x; the end ``s = L`` is free.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from ._elliptic import complete_k, ellip_f
from ._inflectional import InflectionalElastica
from ._results import (
    Array,
    PlanarSolution,
    check_finite,
    check_nonnegative,
    check_positive,
    frozen,
    make_reactions,
    planar_fields,
)
from .bvp import ClampedEnd, FreeEnd, shoot_planar, solve_planar_bvp

__all__ = [
    "EndMomentCantilever",
    "HeavyCantilever",
    "TipLoadCantilever",
    "cantilever_end_moment",
    "cantilever_tip_load",
    "heavy_cantilever",
]

TIP_LOAD_SOURCE = (
    "Bisshopp & Drucker 1945 (Q. Appl. Math. 3, 272) for the vertical load; general angle "
    "by the pendulum analogy, Love's Treatise §263; tabulated in Mattiasson 1981 "
    "(Int. J. Numer. Meth. Eng. 17, 145)"
)


@dataclass(frozen=True, kw_only=True)
class TipLoadCantilever(PlanarSolution):
    """Cantilever under a dead tip force; the fields of :class:`PlanarSolution` and:

    Attributes
    ----------
    alpha : float
        Load parameter ``P L^2 / B``.
    force : ndarray, shape (3,)
        The dead tip force ``P (cos angle, sin angle, 0)`` [N].
    critical_load : float
        Buckling load of the cantilever under axial compression, ``pi^2 B / (4 L^2)`` [N]
        (relevant when the force pushes along -x).
    modulus_m : float
        Elliptic parameter ``m = k^2`` of the closed form (nan for ``solve_bvp``).
    """

    alpha: float
    force: Array
    critical_load: float
    modulus_m: float = math.nan


def _tip_load_elliptic(alpha: float, angle: float, L: float, B: float) -> InflectionalElastica:
    # Reduce the load direction to beta in [-pi, 0] (load in the lower half plane); the
    # upper half plane is its mirror image y -> -y.
    beta = (angle + math.pi) % (2.0 * math.pi) - math.pi
    mirrored = beta > 0.0
    beta = -beta if mirrored else beta
    lam = math.sqrt(alpha) / L
    compression = abs(beta + math.pi) < 1e-15
    # psi = theta - beta - pi obeys B psi'' = -P sin psi, from |psi(0)| = pi + beta to the
    # turning point |psi(L)| = a at the free end; k = sin(a/2), s0 = sin(|psi(0)|/2).
    s0 = 0.0 if compression else math.cos(beta / 2.0)
    c0sq = 1.0 if compression else math.sin(-beta / 2.0) ** 2
    straight = alpha == 0.0 or beta == 0.0 or (compression and lam * L <= math.pi / 2.0)
    if straight:
        return InflectionalElastica(0.0, 1.0, lam, 0.0, 0.0, 1.0, B)

    def phi0(mc: float) -> float:
        return math.atan2(s0, math.sqrt(max(c0sq - mc, 0.0)))

    def g(log_mc: float) -> float:  # K - F(phi0) - lam L, increasing in k
        mc = math.exp(log_mc)
        return complete_k(1.0 - mc, mc) - float(ellip_f(phi0(mc), 1.0 - mc, mc)) - lam * L

    hi = math.log(c0sq) if not compression else math.log(1.0 - 1e-300)
    lo = math.log(1e-300)
    if g(lo) <= 0.0:
        raise ValueError(f"alpha={alpha!r} is too large for double-precision elliptic moduli")
    mc = math.exp(brentq(g, lo, hi, xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=200))
    m = 1.0 - mc
    w0 = float(ellip_f(phi0(mc), m, mc))
    a0, sigma = beta + math.pi, -1.0
    if mirrored:
        a0, sigma = -a0, 1.0
    return InflectionalElastica(m, mc, lam, w0, a0, sigma, B)


def cantilever_tip_load(
    alpha: float,
    angle: float = -math.pi / 2,
    L: float = 1.0,
    B: float = 1.0,
    method: str = "elliptic",
) -> TipLoadCantilever:
    """Cantilever under a dead tip force of magnitude ``P = alpha B / L^2`` at ``angle``.

    Clamped at the origin with tangent +x, free at ``s = L``. Closed form (``method =
    "elliptic"``): the pendulum analogy ``B theta'' = P sin(theta - angle)`` with
    ``theta(0) = 0``, ``theta'(L) = 0``; for the vertical load Bisshopp & Drucker (1945):
    ``sqrt(alpha) = K(k) - F(phi0, k)``, ``sin phi0 = 1 / (k sqrt 2)``. The branch returned
    is the fundamental one (``theta`` monotone, no inflection point), continuous from
    ``alpha = 0``; for a purely compressive load (``angle = pi``) the rod stays straight up
    to ``alpha = pi^2 / 4`` and then buckles towards -y. ``method = "solve_bvp"`` solves
    the same problem numerically (independent cross-check).

    Parameters
    ----------
    alpha : float
        Load parameter ``P L^2 / B`` >= 0.
    angle : float
        Direction of the force [rad] from +x (default -pi/2: straight down).
    L, B : float
        Length [m], bending stiffness [N m^2].
    method : {"elliptic", "solve_bvp"}

    Returns
    -------
    TipLoadCantilever
        Reactions: start force ``-F``, start moment ``-(u(L) x F)``.
        Source: Bisshopp & Drucker 1945; Love's Treatise §263; Mattiasson 1981.
    """
    alpha, angle = check_nonnegative("alpha", alpha), check_finite("angle", angle)
    L, B = check_positive("L", L), check_positive("B", B)
    P = alpha * B / L**2
    F = P * np.array([math.cos(angle), math.sin(angle)])
    extra = dict(alpha=alpha, force=frozen([F[0], F[1], 0.0]),
                 critical_load=math.pi**2 * B / (4.0 * L**2))
    if method == "solve_bvp":
        sol = _tip_load_bvp(alpha, angle, F, L, B)
        return TipLoadCantilever(**planar_fields(sol), **extra)
    if method != "elliptic":
        raise ValueError(f"method must be 'elliptic' or 'solve_bvp', got {method!r}")
    el = _tip_load_elliptic(alpha, angle, L, B)
    tip = el.position(np.array([L]))[0]
    tip_angle = float(el.angle(np.array([L]))[0])
    bend = el.bending_energy(L)
    work = float(F @ tip)
    moment = -(tip[0] * F[1] - tip[1] * F[0])
    return TipLoadCantilever(
        L=L, B=B, energy=bend - work, bending_energy=bend, load_work=work,
        tip=frozen([tip[0], tip[1], 0.0]), tip_angle=tip_angle,
        reactions=make_reactions(start=(-F, [0.0, 0.0, moment])), supports=("clamp", "free"),
        source=TIP_LOAD_SOURCE, method="elliptic", modulus_m=el.m,
        _angle=el.angle, _curvature=el.curvature, _position=el.position,
        _force=lambda s: np.tile(F, (len(s), 1)), **extra,
    )


def _tip_load_bvp(alpha: float, angle: float, F: Array, L: float, B: float) -> PlanarSolution:
    # The tip turns towards the force direction beta in [-pi, pi) as alpha grows (a purely
    # compressive load, beta = -pi, buckles towards -y as in the closed form); guess the
    # quadratic shape theta = theta_L (2 s/L - s^2/L^2) with that trend.
    beta = (angle + math.pi) % (2.0 * math.pi) - math.pi
    theta_tip = beta * (1.0 - math.exp(-alpha / 4.0))
    return solve_planar_bvp(ClampedEnd(), FreeEnd(force=F), L, B, force_guess=F,
                            theta_guess=lambda s: theta_tip * (2.0 * s / L - (s / L) ** 2))


END_MOMENT_SOURCE = (
    "Euler; circular arc of curvature M/B (Timoshenko & Gere, Theory of Elastic Stability)"
)


@dataclass(frozen=True, kw_only=True)
class EndMomentCantilever(PlanarSolution):
    """Cantilever bent by an end moment into a circular arc; :class:`PlanarSolution` and:

    Attributes
    ----------
    moment : ndarray, shape (3,)
        The applied dead end moment ``(0, 0, M)`` [N m].
    curvature_value : float
        ``kappa = M / B`` [1/m].
    """

    moment: Array
    curvature_value: float


def cantilever_end_moment(m: float, L: float = 1.0, B: float = 1.0) -> EndMomentCantilever:
    """Cantilever with a dead end moment ``M = m B / L`` about +z: a circular arc.

    ``theta(s) = kappa s`` with ``kappa = M / B``; ``m = 2 pi`` closes the arc into a ring.
    ``energy = 1/2 B kappa^2 L - M theta(L) = -1/2 B kappa^2 L``.
    Source: Euler; Timoshenko & Gere.

    Parameters
    ----------
    m : float
        Moment parameter ``M L / B`` (any sign).
    L, B : float
        Length [m], bending stiffness [N m^2].
    """
    m = check_finite("m", m)
    L, B = check_positive("L", L), check_positive("B", B)
    M, kappa = m * B / L, m / L

    def position(s: Array) -> Array:
        h = 0.5 * kappa * s
        sinc = np.sinc(h / np.pi)  # sin(h)/h, exact at h = 0
        return np.column_stack([s * np.sinc(2.0 * h / np.pi), s * h * sinc**2])

    tip = position(np.array([L]))[0]
    bend = 0.5 * B * kappa**2 * L
    return EndMomentCantilever(
        L=L, B=B, energy=bend - M * kappa * L, bending_energy=bend, load_work=M * kappa * L,
        tip=frozen([tip[0], tip[1], 0.0]), tip_angle=kappa * L,
        reactions=make_reactions(start=([0.0, 0.0], [0.0, 0.0, -M])), supports=("clamp", "free"),
        source=END_MOMENT_SOURCE, method="circular arc",
        moment=frozen([0.0, 0.0, M]), curvature_value=kappa,
        _angle=lambda s: kappa * s, _curvature=lambda s: np.full(len(s), kappa),
        _position=position, _force=lambda s: np.zeros((len(s), 2)),
    )


HEAVY_SOURCE = (
    "Heavy elastica (Love's Treatise §263 ff.; Timoshenko & Gere); no closed form: "
    "solve_bvp at tol 1e-10, cross-checked by shooting; linear limit q L^4 / (8 B)"
)


@dataclass(frozen=True, kw_only=True)
class HeavyCantilever(PlanarSolution):
    """Cantilever under a uniform dead load per length; :class:`PlanarSolution` and:

    Attributes
    ----------
    w : float
        Load parameter ``|q| L^3 / B``.
    distributed_load : ndarray, shape (3,)
        ``q`` [N/m].
    linear_tip_deflection : float
        Euler–Bernoulli small-deflection tip displacement along y, ``q_y L^4 / (8 B)`` [m].
    """

    w: float
    distributed_load: Array
    linear_tip_deflection: float


def heavy_cantilever(
    w: float,
    L: float = 1.0,
    B: float = 1.0,
    angle: float = -math.pi / 2,
    method: str = "solve_bvp",
) -> HeavyCantilever:
    """Cantilever under a uniform dead load ``q = w B / L^3`` per length at ``angle``.

    Clamped at the origin with tangent +x, free at ``s = L``; the load work is
    ``int_0^L q . u ds``. No closed form: ``method = "solve_bvp"`` (collocation, tol 1e-10)
    or ``"shooting"`` (``n(0) = q L`` is known, so ``m(0)`` is bracketed in
    ``[-|q| L^2/2, |q| L^2/2]`` and found by ``brentq``, then polished by Newton shooting
    at rtol 1e-12). The branch is the one continuous from ``w = 0``, with the tip turning
    towards the load. For loads with a component back along the rod (``cos(angle) < 0``)
    the rod buckles under its own weight (``w = 7.837`` for ``angle = pi``) and the
    equilibrium is no longer unique: the two methods may then select different branches.
    Source: Love's Treatise; Timoshenko & Gere.

    Parameters
    ----------
    w : float
        Load parameter ``|q| L^3 / B`` >= 0.
    L, B : float
        Length [m], bending stiffness [N m^2].
    angle : float
        Direction of the load [rad] from +x (default -pi/2: gravity along -y).
    method : {"solve_bvp", "shooting"}
    """
    w, angle = check_nonnegative("w", w), check_finite("angle", angle)
    L, B = check_positive("L", L), check_positive("B", B)
    q = w * B / L**3 * np.array([math.cos(angle), math.sin(angle)])
    if method == "solve_bvp":
        beta = (angle + math.pi) % (2.0 * math.pi) - math.pi
        theta_tip = beta * (1.0 - math.exp(-w / 8.0))
        sol = solve_planar_bvp(ClampedEnd(), FreeEnd(), L, B, q=q, force_guess=q * L,
                               theta_guess=lambda s: theta_tip * (1.0 - (1.0 - s / L) ** 3))
    elif method == "shooting":
        sol = shoot_planar(ClampedEnd(), FreeEnd(), (_heavy_start_moment(q, L, B), *(q * L)), L, B, q=q)
    else:
        raise ValueError(f"method must be 'solve_bvp' or 'shooting', got {method!r}")
    return HeavyCantilever(**planar_fields(sol), w=w, distributed_load=frozen([q[0], q[1], 0.0]),
                           linear_tip_deflection=q[1] * L**4 / (8.0 * B))


def _heavy_start_moment(q: Array, L: float, B: float) -> float:
    """Clamp moment ``m(0)`` of the heavy cantilever by brentq on ``m(L) = 0``."""

    def tip_moment(m0: float) -> float:
        def rhs(s: float, y: Array) -> Array:  # theta, m ; n(s) = q (L - s)
            n = q * (L - s)
            return [y[1] / B, n[0] * math.sin(y[0]) - n[1] * math.cos(y[0])]

        ivp = solve_ivp(rhs, (0.0, L), [0.0, m0], method="DOP853", rtol=1e-12,
                        atol=1e-12 * B / L)
        return float(ivp.y[1, -1])

    if not np.any(q):
        return 0.0
    bound = 0.5 * float(np.linalg.norm(q)) * L**2
    lin = 0.5 * q[1] * L**2  # linear theory, the starting side of the scan
    grid = np.linspace(-bound, bound, 65)
    grid = grid[np.argsort(np.abs(grid - lin))]
    f_lin = tip_moment(lin)
    for g in grid:
        fg = tip_moment(g)
        if fg == 0.0:
            return float(g)
        if np.sign(fg) != np.sign(f_lin):
            lo, hi = sorted((lin, float(g)))
            return brentq(tip_moment, lo, hi, xtol=1e-14 * bound, rtol=1e-14)
    raise RuntimeError("shooting found no sign change of the tip moment; the load is too large")
