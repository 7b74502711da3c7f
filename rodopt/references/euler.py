"""Euler's elastica struts: pinned–pinned and clamped–clamped, displacement controlled.

The ends are moved together by ``Delta = delta L`` along the x axis (no dead loads, so
``energy = bending_energy``); the compressive force ``P`` follows. With ``k = sin(theta0/2)``,
``theta0`` the largest tangent angle (at the pins, resp. at the inflection points),
``m = k^2``:

    1 - delta = 2 E(m) / K(m) - 1,   mid-span deflection = k L / K,
    pinned:  P = 4 K^2 B / L^2  (half a wave),    clamped: P = 16 K^2 B / L^2  (a full wave,
    inflection points at L/4 and 3L/4: each quarter is half of a pinned elastica of length L/2).

Sources: Euler (1744), *Methodus inveniendi*, Additamentum I; Love's Treatise §263;
Timoshenko & Gere, *Theory of Elastic Stability* §2.7.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from ._elliptic import complete_e, complete_k
from ._inflectional import InflectionalElastica
from ._results import (
    PlanarSolution,
    check_finite,
    check_positive,
    frozen,
    make_reactions,
    planar_fields,
)
from .bvp import ClampedEnd, PinnedEnd, solve_planar_bvp

__all__ = ["EulerStrut", "euler_clamped", "euler_critical_load", "euler_pinned"]

SOURCE = "Euler 1744; Love's Treatise §263; Timoshenko & Gere, Theory of Elastic Stability §2.7"
# clamped-pinned: (x1 / pi)^2 with x1 = 4.493409457909064 the first root of tan x = x
_CRITICAL = {"pinned": 1.0, "clamped": 4.0, "clamped-free": 0.25,
             "clamped-pinned": (4.493409457909064 / math.pi) ** 2}


def euler_critical_load(bc: str = "pinned", L: float = 1.0, B: float = 1.0) -> float:
    """Euler buckling load [N] of a straight strut, ``c pi^2 B / L^2``.

    Parameters
    ----------
    bc : {"pinned", "clamped", "clamped-free", "clamped-pinned"}
        Supports: ``c = 1``, ``4``, ``1/4`` and ``(x1/pi)^2 = 2.0457`` with ``x1 = 4.4934``
        the first positive root of ``tan x = x``. Source: Euler; Timoshenko & Gere §2.
    L, B : float
        Length [m], bending stiffness [N m^2].
    """
    if bc not in _CRITICAL:
        raise ValueError(f"bc must be one of {sorted(_CRITICAL)}, got {bc!r}")
    L, B = check_positive("L", L), check_positive("B", B)
    return _CRITICAL[bc] * math.pi**2 * B / L**2


@dataclass(frozen=True, kw_only=True)
class EulerStrut(PlanarSolution):
    """A buckled Euler strut; the fields of :class:`PlanarSolution` and:

    Attributes
    ----------
    delta : float
        End shortening ``Delta / L``.
    load : float
        Compressive axial force ``P`` [N] (the internal force is ``n = (-P, 0, 0)``).
    critical_load : float
        Euler load of the straight strut [N].
    end_angle : float
        Tangent angle at ``s = 0`` [rad] (``theta0`` for pins, 0 for clamps).
    max_angle : float
        Largest tangent angle ``theta0 = 2 arcsin k`` [rad].
    midspan_deflection : float
        ``y(L/2)`` [m].
    modulus_m : float
        ``m = k^2`` (nan for solve_bvp).
    """

    delta: float
    load: float
    critical_load: float
    end_angle: float
    max_angle: float
    midspan_deflection: float
    modulus_m: float = math.nan


def _modulus(delta: float) -> tuple[float, float]:
    """``(m, 1 - m)`` solving ``2 E/K - 2 + delta = 0`` (in ``log(1 - m)`` near ``m = 1``)."""
    f_m = lambda m: 2.0 * complete_e(m) / complete_k(m) - 2.0 + delta  # noqa: E731
    if f_m(0.9) <= 0.0:
        m = brentq(f_m, 0.0, 0.9, xtol=1e-300, rtol=4 * np.finfo(float).eps)
        return m, 1.0 - m
    f_log = lambda x: (2.0 * complete_e(1.0 - math.exp(x), math.exp(x))  # noqa: E731
                       / complete_k(1.0 - math.exp(x), math.exp(x)) - 2.0 + delta)
    lo = math.log(1e-300)
    if f_log(lo) >= 0.0:
        raise ValueError(f"delta={delta!r} is too close to 2 for double precision")
    mc = math.exp(brentq(f_log, lo, math.log(0.1), xtol=1e-15, rtol=4 * np.finfo(float).eps))
    return 1.0 - mc, mc


def _check_delta(delta: float) -> float:
    d = check_finite("delta", delta)
    if not 0.0 < d < 2.0:
        raise ValueError(f"delta (end shortening / L) must lie in (0, 2), got {delta!r}")
    return d


def _strut(delta: float, L: float, B: float, clamped: bool, method: str) -> EulerStrut:
    delta, L, B = _check_delta(delta), check_positive("L", L), check_positive("B", B)
    end = (L - delta * L, 0.0)
    bc = "clamped" if clamped else "pinned"
    if method == "solve_bvp":
        sol = _strut_bvp(delta, L, B, clamped)
        return EulerStrut(**planar_fields(sol), delta=delta,
                          load=-float(sol.internal_force([0.0])[0, 0]),
                          critical_load=euler_critical_load(bc, L, B),
                          end_angle=float(sol.angle([0.0])[0]), max_angle=_max_angle(sol),
                          midspan_deflection=float(sol.shape([L / 2])[0, 1]))
    if method != "elliptic":
        raise ValueError(f"method must be 'elliptic' or 'solve_bvp', got {method!r}")
    m, mc = _modulus(delta)
    K = complete_k(m, mc)
    lam = (4.0 if clamped else 2.0) * K / L
    el = InflectionalElastica(m, mc, lam, 0.0 if clamped else K, 0.0, 1.0, B)
    P = B * lam**2
    k = math.sqrt(m)
    # clamp moment B theta'(0) = 2 B k lam (= the end moment by symmetry); pins carry none
    m_start = 2.0 * B * k * lam if clamped else 0.0
    n = np.array([-P, 0.0])
    bend = el.bending_energy(L)
    return EulerStrut(
        L=L, B=B, energy=bend, bending_energy=bend, load_work=0.0,
        tip=frozen([end[0], 0.0, 0.0]), tip_angle=float(el.angle(np.array([L]))[0]),
        reactions=make_reactions(start=(-n, [0.0, 0.0, -m_start]), end=(n, [0.0, 0.0, m_start])),
        supports=("clamp", "clamp") if clamped else ("pin", "pin"),
        source=SOURCE, method="elliptic", delta=delta, load=P,
        critical_load=euler_critical_load(bc, L, B),
        end_angle=float(el.angle(np.array([0.0]))[0]), max_angle=2.0 * math.asin(k),
        midspan_deflection=k * L / K, modulus_m=m,
        _angle=el.angle, _curvature=el.curvature, _position=el.position,
        _force=lambda s: np.tile(n, (len(s), 1)),
    )


def _max_angle(sol: PlanarSolution) -> float:
    """Largest tangent angle: at an end, or where the curvature vanishes (brentq)."""
    s = np.linspace(0.0, sol.L, 401)
    i = int(np.argmax(sol.angle(s)))
    if i in (0, len(s) - 1):
        return float(sol.angle([s[i]])[0])
    root = brentq(lambda x: sol.curvature([x])[0], s[i - 1], s[i + 1], xtol=1e-15)
    return float(sol.angle([root])[0])


def _strut_bvp(delta: float, L: float, B: float, clamped: bool) -> PlanarSolution:
    # Guess the small-deflection mode (amplitude 2 sqrt(delta)) and continue in delta in
    # steps of <= 0.2 beyond 0.5, each solve starting from the previous shape and force.
    bc = "clamped" if clamped else "pinned"
    amp = 2.0 * math.sqrt(min(delta, 0.5))
    if clamped:
        theta = lambda s: amp * np.sin(2.0 * np.pi * s / L)  # noqa: E731
    else:
        theta = lambda s: amp * np.cos(np.pi * s / L)  # noqa: E731
    force = (-euler_critical_load(bc, L, B) * (1.0 + min(delta, 0.5) / 2.0), 0.0)
    steps = [delta] if delta <= 0.5 else np.linspace(0.5, delta, math.ceil((delta - 0.5) / 0.2) + 1)
    for d in steps:
        end = (L - d * L, 0.0)
        start, stop = (ClampedEnd(), ClampedEnd(end, 0.0)) if clamped else (PinnedEnd(), PinnedEnd(end))
        sol = solve_planar_bvp(start, stop, L, B, theta_guess=theta, force_guess=force)
        theta, force = sol.angle, sol.internal_force([0.0])[0, :2]
    return sol


def euler_pinned(
    delta: float, L: float = 1.0, B: float = 1.0, method: str = "elliptic"
) -> EulerStrut:
    """Pinned–pinned Euler strut, pins at (0, 0, 0) and (L - Delta, 0, 0), first mode (+y).

    ``theta(s) = 2 arcsin(k sn(2 K s / L + K | m))``, ``theta(0) = theta0 = 2 arcsin k``.
    Valid for ``delta`` in (0, 2): for ``delta > 1`` the pins have crossed (``x(L) < 0``,
    ``theta0 > pi/2``) and the curve crosses itself (no contact is modelled); at
    ``delta = 1`` the pins coincide and the shape is unique only up to a rigid rotation
    about them (the one returned carries its load along x); compare only rotation-invariant
    quantities (energy, ``P``) there. That rotation is the zero mode where the branch
    loses stability: for ``delta < 1`` the strut is an in-plane minimum, for ``delta > 1``
    a saddle (``stability_eigenvalue()`` changes sign at ``delta = 1``).
    Reactions: start pin ``(+P, 0, 0)``, end pin ``(-P, 0, 0)``, no moments.
    Source: Euler 1744; Love's Treatise §263; Timoshenko & Gere §2.7.

    Parameters
    ----------
    delta : float
        End shortening ``Delta / L`` in (0, 2).
    L, B : float
        Length [m], bending stiffness [N m^2].
    method : {"elliptic", "solve_bvp"}
        ``"solve_bvp"`` (cross-check; continuation in delta beyond 0.5) fails near
        ``delta = 1``, where the solution is not unique.
    """
    return _strut(delta, L, B, clamped=False, method=method)


def euler_clamped(
    delta: float, L: float = 1.0, B: float = 1.0, method: str = "elliptic"
) -> EulerStrut:
    """Clamped–clamped Euler strut, clamps (tangent +x) at (0,0,0) and (L - Delta, 0, 0).

    First (symmetric) mode bulging to +y: ``theta(s) = 2 arcsin(k sn(4 K s / L | m))``,
    inflection points at L/4 and 3L/4, ``P = 16 K^2 B / L^2`` (``-> 4 pi^2 B / L^2``).
    The clamp moments are ``-+ B theta'(0) = -+ 2 B k lam`` (start: ``-``, about +z).
    The strut first touches itself at ``delta = 0.848652`` (the two lobes meet on the
    symmetry axis where ``theta = pi/2``); no contact is modelled, the shapes beyond cross
    themselves.
    Valid for ``delta`` in (0, 2). Source: Euler 1744; Love's Treatise §263; Timoshenko &
    Gere §2.7.

    Parameters
    ----------
    delta : float
        End shortening ``Delta / L`` in (0, 2).
    L, B : float
        Length [m], bending stiffness [N m^2].
    method : {"elliptic", "solve_bvp"}
        ``"solve_bvp"`` (cross-check; continuation in delta beyond 0.5) reaches tol 1e-10
        up to ``delta ~ 0.9``; beyond, its residual hits round-off and it raises.
    """
    return _strut(delta, L, B, clamped=True, method=method)
