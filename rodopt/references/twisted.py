"""Twisted isotropic rods in closed form: Greenhill's straight rod, the helix, Michell's ring.

Isotropic rod (bending ``B``, twist ``C``), material frame ``(t, d2, d3 = t x d2)``
rotated by ``theta`` against the Bishop frame; internal moment ``m = B t x t' + C theta' t``,
balance ``n' = 0``, ``m' + t x n = 0`` (no dead loads: ``energy = bending + twist``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np
from scipy.optimize import brentq

from ._results import Array, SpatialSolution, check_finite, check_positive, frozen, make_reactions

__all__ = ["HelixRod", "TwistedRing", "TwistedRod", "greenhill", "greenhill_critical_twist",
           "helix", "michell_ring"]


def greenhill_critical_twist() -> float:
    """``x* = M_c L / B = 8.98681891581813`` for a clamped–clamped rod at zero axial force.

    The linearised Kirchhoff equation ``B w'''' - i M w''' = 0`` (``w = x + i y``) with
    clamped ends has a nontrivial solution iff ``tan(x/2) = x/2``, ``x = M L / B``; ``x*``
    is twice the first positive root ``4.49340945790906`` of ``tan y = y`` (brentq, xtol
    1e-15). Source: Greenhill 1883 (Proc. Inst. Mech. Eng.); Timoshenko & Gere.
    """
    y = brentq(lambda y: math.sin(y) - y * math.cos(y), math.pi + 0.1, 1.5 * math.pi - 1e-9,
               xtol=1e-15, rtol=4 * np.finfo(float).eps)
    return 2.0 * y


def _clamp(p: Array, t: Array, d2: Array) -> MappingProxyType:
    return MappingProxyType({"position": frozen(p), "tangent": frozen(t), "d2": frozen(d2)})


@dataclass(frozen=True, kw_only=True)
class TwistedRod(SpatialSolution):
    """A straight rod twisted between clamps (Greenhill); :class:`SpatialSolution` and:

    Attributes
    ----------
    turns : float
        Imposed rotation of the far clamp [turns].
    twisting_moment : float
        ``C Theta / L`` [N m].
    critical_twist : float
        ``Theta_c = x* B / C`` [rad], ``x* = 8.9868`` (:func:`greenhill_critical_twist`).
    critical_turns : float
        ``Theta_c / 2 pi`` [turns].
    stable : bool
        ``|Theta| < Theta_c``.
    """

    turns: float
    twisting_moment: float
    critical_twist: float
    critical_turns: float
    stable: bool


def greenhill(turns: float, L: float = 1.0, B: float = 1.0, C: float = 1.0) -> TwistedRod:
    """Straight rod clamped at both ends, far clamp rotated by ``Theta = 2 pi turns``.

    The far clamp slides freely along the axis (zero axial force). The straight twisted
    rod has ``theta = Theta s / L``, twist energy ``C Theta^2 / (2 L)``, twisting moment
    ``C Theta / L``; it buckles at ``M L / B = x* = 8.9868`` (:func:`greenhill_critical_twist`),
    i.e. ``Theta_c = x* B / C``. Reactions: no forces, moments ``-+ (C Theta / L) e_x``.
    Source: Greenhill 1883; Timoshenko & Gere.

    Parameters
    ----------
    turns : float
        Imposed rotation of the far clamp in turns (any sign; not reduced mod 1).
    L, B, C : float
        Length [m], bending and twist stiffness [N m^2].
    """
    turns = check_finite("turns", turns)
    L, B, C = check_positive("L", L), check_positive("B", B), check_positive("C", C)
    Th = 2.0 * math.pi * turns
    M = C * Th / L
    Th_c = greenhill_critical_twist() * B / C
    ex = np.array([1.0, 0.0, 0.0])

    def frames(s: Array) -> Array:
        a = Th * s / L
        F = np.zeros((len(s), 3, 3))
        F[:, 0, 0] = 1.0
        F[:, 1, 1], F[:, 2, 1] = np.cos(a), np.sin(a)
        F[:, 1, 2], F[:, 2, 2] = -np.sin(a), np.cos(a)
        return F

    d2L = frames(np.array([L]))[0][:, 1]
    return TwistedRod(
        L=L, B=B, C=C, energy=C * Th**2 / (2 * L), bending_energy=0.0,
        twist_energy=C * Th**2 / (2 * L), tip=frozen([L, 0.0, 0.0]), twist_angle=Th,
        clamps=MappingProxyType({"start": _clamp(np.zeros(3), ex, [0.0, 1.0, 0.0]),
                                 "end": _clamp(L * ex, ex, d2L)}),
        reactions=make_reactions(start=(np.zeros(3), -M * ex), end=(np.zeros(3), M * ex)),
        source="Greenhill 1883; Timoshenko & Gere (twisted shaft, clamped ends)",
        method="closed form", turns=turns, twisting_moment=M, critical_twist=Th_c,
        critical_turns=Th_c / (2 * math.pi), stable=abs(Th) < Th_c,
        _position=lambda s: np.outer(s, ex), _frames=frames,
    )


@dataclass(frozen=True, kw_only=True)
class HelixRod(SpatialSolution):
    """A uniform helix; the fields of :class:`SpatialSolution` and:

    Attributes
    ----------
    radius, pitch : float
        ``a`` and the rise per turn ``2 pi b`` [m].
    curvature, torsion : float
        ``kappa = a / c^2``, ``tau = b / c^2`` [1/m].
    twist_rate : float
        ``omega`` [rad/m], against the Bishop frame.
    axial_force : float
        ``F`` [N], the internal force being ``n = F e_z`` (action of ``s+`` on ``s-``).
    internal_moment_axial : float
        ``m . e_z = B kappa a / c + C omega b / c`` [N m] (constant).
    """

    radius: float
    pitch: float
    curvature: float
    torsion: float
    twist_rate: float
    axial_force: float
    internal_moment_axial: float


def helix(radius: float, pitch: float, L: float = 1.0, B: float = 1.0, C: float = 1.0,
          twist_rate: float = 0.0) -> HelixRod:
    """Uniform helix about the z axis, an exact equilibrium of the isotropic Kirchhoff rod.

    ``u(s) = (a cos(s/c), a sin(s/c), b s/c)``, ``b = pitch / 2 pi``, ``c = sqrt(a^2 + b^2)``;
    curvature ``kappa = a/c^2``, torsion ``tau = b/c^2``, material twist rate ``omega``
    against the Bishop frame. Internal moment ``m = B kappa b_F + C omega t`` (``b_F`` the
    Frenet binormal); ``m' = kappa (C omega - B tau) N`` and ``t x e_z = -(a/c) N`` give the
    constant internal force ``n = F e_z``, ``F = (C omega - B tau) / c
    = (C omega - B tau) sqrt(kappa^2 + tau^2)``. Material frame: ``d2(0) = N(0)``, rotating
    against Frenet at rate ``omega - tau``. Both ends clamped (``clamps``), no dead loads:
    ``energy = L (B kappa^2 + C omega^2) / 2``; ``twist_angle = omega L``.
    Reactions: start ``(-n, -m(0))``, end ``(n, m(L))``, moments about the clamp points.
    Source: Love's Treatise §270; Audoly & Pomeau 2010.

    Parameters
    ----------
    radius : float
        Helix radius ``a`` > 0 [m].
    pitch : float
        Rise per turn [m] (negative: left-handed; 0: a circle).
    L, B, C : float
        Length [m], bending and twist stiffness [N m^2].
    twist_rate : float
        ``omega = theta'`` [rad/m].
    """
    a, pitch = check_positive("radius", radius), check_finite("pitch", pitch)
    w = check_finite("twist_rate", twist_rate)
    L, B, C = check_positive("L", L), check_positive("B", B), check_positive("C", C)
    b = pitch / (2 * math.pi)
    c = math.hypot(a, b)
    kappa, tau = a / c**2, b / c**2
    F = (C * w - B * tau) / c

    def frenet(s: Array) -> tuple[Array, Array, Array]:
        p = s / c
        one = np.ones_like(s)
        T = np.column_stack([-a / c * np.sin(p), a / c * np.cos(p), b / c * one])
        N = np.column_stack([-np.cos(p), -np.sin(p), 0.0 * one])
        Bf = np.column_stack([b / c * np.sin(p), -b / c * np.cos(p), a / c * one])
        return T, N, Bf

    def frames(s: Array) -> Array:
        T, N, Bf = frenet(s)
        chi = ((w - tau) * s)[:, None]
        d2 = np.cos(chi) * N + np.sin(chi) * Bf
        return np.stack([T, d2, np.cos(chi) * Bf - np.sin(chi) * N], axis=2)

    def position(s: Array) -> Array:
        p = s / c
        return np.column_stack([a * np.cos(p), a * np.sin(p), b * p])

    def moment(s: float) -> Array:
        T, _, Bf = frenet(np.array([s]))
        return (B * kappa * Bf + C * w * T)[0]

    ends = frames(np.array([0.0, L]))
    u0, uL = position(np.array([0.0, L]))
    n = np.array([0.0, 0.0, F])
    bend, twist = 0.5 * B * kappa**2 * L, 0.5 * C * w**2 * L
    return HelixRod(
        L=L, B=B, C=C, energy=bend + twist, bending_energy=bend, twist_energy=twist,
        tip=frozen(uL), twist_angle=w * L,
        clamps=MappingProxyType({"start": _clamp(u0, ends[0][:, 0], ends[0][:, 1]),
                                 "end": _clamp(uL, ends[1][:, 0], ends[1][:, 1])}),
        reactions=make_reactions(start=(-n, -moment(0.0)), end=(n, moment(L))),
        source="Love's Treatise §270 (helical equilibria); Audoly & Pomeau 2010",
        method="closed form", radius=a, pitch=pitch, curvature=kappa, torsion=tau,
        twist_rate=w, axial_force=F, internal_moment_axial=B * kappa * a / c + C * w * b / c,
        _position=position, _frames=frames,
    )


@dataclass(frozen=True, kw_only=True)
class TwistedRing(SpatialSolution):
    """Michell's twisted ring; the fields of :class:`SpatialSolution` and:

    Attributes
    ----------
    twist_turns : float
        Total twist ``Tw`` [turns].
    twist_rate : float
        ``omega = 2 pi Tw / L`` [rad/m].
    twisting_moment : float
        ``C omega`` [N m].
    internal_force : ndarray, shape (3,)
        ``n = C omega kappa e_z`` [N], a constant out-of-plane shear force.
    critical_twist : float
        ``Tw_c = sqrt(3) B / C`` [turns].
    stable : bool
        ``|Tw| < Tw_c``.
    """

    twist_turns: float
    twist_rate: float
    twisting_moment: float
    internal_force: Array
    critical_twist: float
    stable: bool


def michell_ring(twist_turns: float, L: float = 1.0, B: float = 1.0, C: float = 1.0) -> TwistedRing:
    """Closed circular ring of length ``L`` carrying ``Tw`` turns of uniform twist.

    ``u(s) = R (sin(s/R), 1 - cos(s/R), 0)``, ``R = L / 2 pi`` (starts at the origin along
    +x, in the xy-plane); ``d2(0) = N(0) = (0, 1, 0)`` rotating by ``omega s`` about ``t``.
    ``energy = 2 pi^2 (B + C Tw^2) / L``. Michell's instability: mode ``n`` grows once
    ``C Tw > B sqrt(n^2 - 1)``, first for ``n = 2``: ``Tw_c = sqrt(3) B / C``. A smooth
    closed isotropic ring has integer ``Tw`` (= Lk, the writhe of a circle being 0);
    non-integer values are accepted as a continuous parameter. There are no supports
    (``reactions`` and ``clamps`` are empty). Source: Michell 1889 (Messenger of Math.
    18, 68); Zajac 1962 (J. Appl. Mech. 29, 136); Goriely 2006 (J. Elasticity 84, 281).

    Parameters
    ----------
    twist_turns : float
        Total twist ``Tw`` in turns.
    L, B, C : float
        Length [m], bending and twist stiffness [N m^2].
    """
    Tw = check_finite("twist_turns", twist_turns)
    L, B, C = check_positive("L", L), check_positive("B", B), check_positive("C", C)
    R, w = L / (2 * math.pi), 2 * math.pi * Tw / L

    def frames(s: Array) -> Array:
        p, chi = s / R, w * s
        one = np.ones_like(s)
        T = np.column_stack([np.cos(p), np.sin(p), 0 * one])
        N = np.column_stack([-np.sin(p), np.cos(p), 0 * one])
        ez = np.column_stack([0 * one, 0 * one, one])
        c, sn = np.cos(chi)[:, None], np.sin(chi)[:, None]
        return np.stack([T, c * N + sn * ez, c * ez - sn * N], axis=2)

    bend, twist = 2 * math.pi**2 * B / L, 2 * math.pi**2 * C * Tw**2 / L
    Tw_c = math.sqrt(3.0) * B / C
    return TwistedRing(
        L=L, B=B, C=C, energy=bend + twist, bending_energy=bend, twist_energy=twist,
        tip=frozen([0.0, 0.0, 0.0]), twist_angle=w * L, clamps=MappingProxyType({}),
        reactions=make_reactions(),
        source="Michell 1889; Zajac 1962; Goriely 2006",
        method="closed form", twist_turns=Tw, twist_rate=w, twisting_moment=C * w,
        internal_force=frozen([0.0, 0.0, C * w / R]), critical_twist=Tw_c,
        stable=abs(Tw) < Tw_c,
        _position=lambda s: np.column_stack([R * np.sin(s / R), R * (1 - np.cos(s / R)),
                                             np.zeros(len(s))]),
        _frames=frames,
    )
