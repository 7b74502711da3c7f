"""Straight isotropic rod under tension and a dead axial torque between a clamp and a
guided clamp, and its Greenhill instability.

Set-up: the rod lies along +x from the origin, clamped at ``s = 0`` with the identity
frame (``t = e_x``, ``d2 = e_y``); the end ``s = L`` is a guided clamp
(:class:`~rodopt.references.kirchhoff3d.SpatialGuidedEnd`): it stays on the x axis with
``t(L) = e_x``, free to slide along and turn about the axis, under a dead tension ``T``
(``n(L) . e_x = T``) and a dead axial torque ``M`` (``m(L) . e_x = M``, torque control).
Isotropic: ``B2 = B3 = B``, twist stiffness ``C``, no natural strains.

Critical torque (derived here; the classical ingredients are Greenhill 1883 and Love's
Treatise §§ on the stability of a twisted rod). Linearising about the straight twisted
rod (``n = T e_x``, ``m = M e_x``) with the lateral displacement ``w = y + i z``:

    B w'''' - i M w''' - T w'' = 0,      w(0) = w'(0) = w(L) = w'(L) = 0

(the guided end holds the lateral position and tangent). With ``w = a + b s + c e^{i mu1 s}
+ d e^{i mu2 s}``, ``B mu^2 - M mu + T = 0``, the 4x4 determinant reduces (after removing
the phase ``e^{i (mu1 + mu2) L / 2}``) to the real condition

    2 (cos p - cos sigma) = t sin(p) / p,
    sigma = M L / (2B),   t = T L^2 / B,   p^2 = sigma^2 - t

(``p`` imaginary when ``t > sigma^2``: ``cos -> cosh``; both sides are even in ``p``). It
vanishes to second order at ``t = 0``; divided by ``t^2`` it tends to
``(sigma cos(sigma) - sin(sigma)) / (4 sigma^3)``, whose zero ``tan(sigma) = sigma`` is
Greenhill's clamped value ``M L / B = 8.98682`` (:func:`greenhill_critical_twist`). At
``M = 0`` it gives the clamped Euler loads ``-T = 4 pi^2 B / L^2`` (``sin(p/2) = 0``) and
``8.18 pi^2 B / L^2`` (``tan(p/2) = p/2``). For comparison, hinged ends give Greenhill's
closed form ``M^2 / (4 B^2) - T / B = pi^2 / L^2`` (Greenhill 1883; Timoshenko & Gere,
Theory of Elastic Stability, ch. 2, shafts under compression and torsion).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import MappingProxyType

import mpmath
import numpy as np

from ._results import check_finite, check_positive, frozen, make_reactions
from ._rotations import rotation_about
from .kirchhoff3d import Rod3DSolution, clamp_record

__all__ = ["TwistedUnderTorque", "critical_torque", "torque_tension_condition", "twisted_under_torque"]

SOURCE = ("Greenhill 1883 (Proc. Inst. Mech. Eng.); Love's Treatise (twisted rod stability); clamped-guided "
          "condition 2 (cos p - cos sigma) = t sin(p)/p derived in rodopt.references.torque")


def _dps(t: float) -> int:
    return 30 + (int(math.ceil(-math.log10(abs(t)))) if 0.0 < abs(t) < 1.0 else 0)


def _condition(sigma: mpmath.mpf, t: mpmath.mpf) -> mpmath.mpf:
    """``[2 (cos p - cos sigma) - t sin(p)/p] / t^2`` (its ``t -> 0`` limit at ``t = 0``)."""
    if t == 0:
        return (sigma * mpmath.cos(sigma) - mpmath.sin(sigma)) / (4 * sigma**3)
    P2 = sigma**2 - t
    if P2 > 0:
        p = mpmath.sqrt(P2)
        cp, sc = mpmath.cos(p), mpmath.sin(p) / p
    elif P2 < 0:
        q = mpmath.sqrt(-P2)
        cp, sc = mpmath.cosh(q), mpmath.sinh(q) / q
    else:
        cp, sc = mpmath.mpf(1), mpmath.mpf(1)
    return (2 * (cp - mpmath.cos(sigma)) - t * sc) / t**2


def torque_tension_condition(M: float, T: float, L: float = 1.0, B: float = 1.0) -> float:
    """The clamped–guided buckling condition (zero at criticality), as a float:
    ``[2 (cos p - cos sigma) - t sin(p)/p] / t^2`` with ``sigma = M L / 2B``,
    ``t = T L^2 / B``, ``p^2 = sigma^2 - t`` (the ``t -> 0`` limit at ``T = 0``). Evaluated
    with mpmath at ``30 + log10(1/|t|)`` digits (the bracket cancels to second order in ``t``)."""
    M, T = check_finite("M", M), check_finite("T", T)
    L, B = check_positive("L", L), check_positive("B", B)
    sigma, t = M * L / (2 * B), T * L**2 / B
    with mpmath.workdps(_dps(t)):
        if sigma == 0 and t == 0:
            return -1.0 / 12.0  # (sigma cos sigma - sin sigma) / (4 sigma^3) -> -1/12
        return float(_condition(mpmath.mpf(sigma), mpmath.mpf(t)))


def critical_torque(T: float = 0.0, L: float = 1.0, B: float = 1.0) -> float:
    """Smallest torque ``M_c > 0`` [N m] at which the straight rod of this module (clamped,
    guided end, tension ``T``) loses stability: the first root in ``sigma = M L / 2B`` of
    the condition of the module docstring (grid scan of step 0.01 from 0, then mpmath's
    bisection-secant ``anderson`` to 1e-25). ``M_c(0) = 8.98681891581813 B / L``
    (Greenhill). For ``T <= -4 pi^2 B / L^2`` the untwisted rod is already beyond its
    clamped Euler load and ``0.0`` is returned. The criterion is even in ``M``.

    Parameters
    ----------
    T : float
        Axial tension [N] (negative: compression).
    L, B : float
        Length [m] and bending stiffness [N m^2].
    """
    T = check_finite("T", T)
    L, B = check_positive("L", L), check_positive("B", B)
    t = T * L**2 / B
    if t <= -4 * math.pi**2:
        return 0.0
    if abs(t) < 1e-15:
        t = 0.0
    with mpmath.workdps(_dps(t)):
        tm = mpmath.mpf(t)
        f = lambda sg: _condition(sg, tm)  # noqa: E731
        step = mpmath.mpf("0.01")
        a = mpmath.mpf(0) if t != 0 else step / 10  # H(0, t) is finite for t != 0
        fa = f(a)
        top = math.sqrt(abs(t)) + 30.0
        while a < top:
            b = a + step
            fb = f(b)
            if fa * fb <= 0:
                root = mpmath.findroot(f, (a, b), solver="anderson", tol=mpmath.mpf(10) ** (-25))
                return float(2 * root * B / L)
            a, fa = b, fb
    raise RuntimeError(f"no critical torque found for T = {T!r} (scanned sigma up to {top})")


@dataclass(frozen=True, kw_only=True)
class TwistedUnderTorque(Rod3DSolution):
    """The straight, uniformly twisted branch; :class:`Rod3DSolution` and:

    Attributes
    ----------
    tension, torque : float
        ``T`` [N], ``M`` [N m] (dead loads at the guided end).
    twist_rate : float
        ``M / C`` [rad/m].
    end_rotation : float
        ``M L / C`` [rad], the rotation of the guided end about the axis.
    critical_torque : float
        ``M_c(T)`` [N m] (:func:`critical_torque`).
    stable : bool
        ``|M| < M_c(T)`` (and ``T > -4 pi^2 B / L^2``).
    """

    tension: float
    torque: float
    twist_rate: float
    end_rotation: float
    critical_torque: float
    stable: bool


def twisted_under_torque(M: float, T: float = 0.0, L: float = 1.0, B: float = 1.0,
                         C: float = 1.0) -> TwistedUnderTorque:
    """Straight rod under the dead axial torque ``M`` and tension ``T`` (closed form).

    The set-up of the module docstring. The straight rod with ``theta = M s / C`` is an
    equilibrium for every ``(M, T)``: ``n = T e_x``, ``m = M e_x``; frames rotated by
    ``M s / C`` about ``e_x``; twist energy ``M^2 L / (2C)``; load work ``T L + M (M L / C)``
    (as for every dead load of these references, the work of the tension is taken on the
    end's position relative to the start, ``T (x(L) - x(0)) . e_x``, not on its
    displacement); ``energy = -M^2 L / (2C) - T L``. Reactions: the
    clamp ``(-T e_x, -M e_x)``; the guide ``(0, 0)`` (tension and torque are loads). It is
    stable while ``|M| < M_c(T)`` (:func:`critical_torque`). Source: Greenhill 1883; Love.

    Parameters
    ----------
    M : float
        Axial torque [N m] (any sign).
    T : float
        Tension [N] (negative: compression).
    L, B, C : float
        Length [m], bending and twist stiffness [N m^2].
    """
    M, T = check_finite("M", M), check_finite("T", T)
    L, B, C = check_positive("L", L), check_positive("B", B), check_positive("C", C)
    ex = np.array([1.0, 0.0, 0.0])
    k = M / C

    def frames(s):
        return rotation_about(ex, k * np.asarray(s, dtype=float))

    Mc = critical_torque(T, L, B)
    twist = 0.5 * M**2 * L / C
    work = M * k * L + T * L
    const = lambda v: (lambda s: np.tile(v, (len(s), 1)))  # noqa: E731
    return TwistedUnderTorque(
        L=L, B=B, C=C, B2=B, B3=B, energy=twist - work, bending_energy=0.0, twist_energy=twist,
        load_work=work, tip=frozen(L * ex), twist_angle=k * L,
        clamps=MappingProxyType({"start": clamp_record(np.zeros(3), np.eye(3))}),
        reactions=make_reactions(start=(-T * ex, -M * ex), end=(np.zeros(3), np.zeros(3))),
        supports=("clamp", "guided"),
        loads=MappingProxyType({"distributed": frozen(np.zeros(3)), "tension": T, "torque": M,
                                "axis": frozen(ex), "end_rotation": k * L}),
        source=SOURCE, method="closed form",
        _position=lambda s: np.outer(s, ex), _frames=frames, _strains=const(np.array([0.0, 0.0, k])),
        _natural=const(np.zeros(3)), _force=const(T * ex), _moment=const(M * ex),
        tension=T, torque=M, twist_rate=k, end_rotation=k * L, critical_torque=Mc,
        stable=abs(M) < Mc,
    )
