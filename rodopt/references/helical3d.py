"""Helical rods: a naturally helical rod (unloaded, under an axial end force — Love's
helical spring) and the isotropic rod under a terminal couple.

Conventions of :mod:`rodopt.references.kirchhoff3d`: frame ``(t, d2, d3 = t x d2)``,
``d_i' = u x d_i``, ``u = kappa2 d2 + kappa3 d3 + tau t``, ``t' = kappa3 d2 - kappa2 d3``.

The helix about the z axis: ``u(s) = (r cos(s/c), r sin(s/c), b s/c)``, ``b = p / 2 pi``
(``p`` the pitch, the rise per turn), ``c = sqrt(r^2 + b^2)``; curvature ``kappa = r/c^2``,
torsion ``tau = b/c^2``, helix angle ``alpha`` (tangent against the plane normal to the
axis): ``cos(alpha) = r/c``, ``sin(alpha) = b/c``. Frenet frame ``T = (-r/c sin, r/c cos,
b/c)``, ``N = (-cos, -sin, 0)`` (towards the axis), ``Bf = T x N = (b/c sin, -b/c cos, r/c)``;
``T' = kappa N``, ``N' = -kappa T + tau Bf``, ``Bf' = -tau N``.

Material frame = Frenet frame, two labellings (``d2`` choice):

* ``d2 = "normal"``: ``d2 = N``, ``d3 = Bf``; then ``t' = kappa N = kappa3 d2``:
  ``kappa3^ = kappa``, ``kappa2^ = 0``, ``tau^ = tau`` (check: ``u x d2 = (tau T + kappa
  Bf) x N = tau Bf - kappa T = N'``). Bending in the osculating plane is about ``d3``: ``B3``.
* ``d2 = "binormal"``: ``d2 = Bf``, ``d3 = T x Bf = -N``; ``t' = kappa N = -kappa2 d3``:
  ``kappa2^ = kappa``, ``kappa3^ = 0``, ``tau^ = tau``. Bending in the osculating plane
  is about ``d2``: ``B2``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np
from numpy.typing import ArrayLike

from ._results import Array, check_finite, check_positive, frozen, make_reactions
from ._rotations import rotation_about, rotation_vector
from .kirchhoff3d import (
    Rod3DSolution,
    SpatialClamp,
    SpatialFreeEnd,
    clamp_record,
    rod_fields,
    solve_kirchhoff3d,
)

__all__ = ["EndMomentHelix", "HelicalSpring", "NaturalHelix", "end_moment_helix", "helical_spring",
           "love_spring_deflection", "natural_helix"]

HELIX_SOURCE = "Love's Treatise, ch. XIX (helical rods); Audoly & Pomeau 2010, ch. 3"
SPRING_SOURCE = ("Love's Treatise, ch. XIX (helical springs); Timoshenko, Strength of Materials "
                 "(open-coiled helical springs); Wahl, Mechanical Springs; Kirchhoff rod by solve_bvp")
COUPLE_SOURCE = ("Kirchhoff 1859; Love's Treatise, ch. XIX (rod held by terminal couples only: a helix about "
                 "the couple's axis); Antman, Nonlinear Problems of Elasticity, ch. 8")


def _helix_geometry(radius: float, pitch: float, d2: str) -> tuple[float, float, float, float, float]:
    r, pitch = check_positive("radius", radius), check_finite("pitch", pitch)
    if d2 not in ("normal", "binormal"):
        raise ValueError(f"d2 must be 'normal' or 'binormal', got {d2!r}")
    b = pitch / (2.0 * math.pi)
    c = math.hypot(r, b)
    return r, b, c, r / c**2, b / c**2


def _helix_position(r: float, b: float, c: float):
    def position(s: Array) -> Array:
        p = np.asarray(s) / c
        return np.column_stack([r * np.cos(p), r * np.sin(p), b * p])
    return position


def _helix_frames(r: float, b: float, c: float, d2: str):
    def frames(s: Array) -> Array:
        p = np.asarray(s) / c
        one = np.ones_like(p)
        T = np.column_stack([-r / c * np.sin(p), r / c * np.cos(p), b / c * one])
        N = np.column_stack([-np.cos(p), -np.sin(p), 0.0 * one])
        Bf = np.column_stack([b / c * np.sin(p), -b / c * np.cos(p), r / c * one])
        if d2 == "normal":
            return np.stack([T, N, Bf], axis=2)
        return np.stack([T, Bf, -N], axis=2)
    return frames


def _natural_strains(kappa: float, tau: float, d2: str) -> tuple[float, float, float]:
    return (0.0, kappa, tau) if d2 == "normal" else (kappa, 0.0, tau)


@dataclass(frozen=True, kw_only=True)
class NaturalHelix(Rod3DSolution):
    """A rod whose natural shape is a helix, unloaded; :class:`Rod3DSolution` and:

    Attributes
    ----------
    radius, pitch : float
        ``r`` [m] and the rise per turn ``p`` [m].
    curvature, torsion : float
        ``kappa = r / c^2``, ``tau = b / c^2`` [1/m].
    helix_angle : float
        ``alpha = atan2(b, r)`` [rad].
    turns : float
        ``L / (2 pi c)``.
    natural : tuple of float
        ``(kappa2^, kappa3^, tau^)`` [1/m] to pass to :func:`solve_kirchhoff3d`.
    d2 : str
        ``"normal"`` or ``"binormal"`` (which Frenet vector is ``d2``).
    """

    radius: float
    pitch: float
    curvature: float
    torsion: float
    helix_angle: float
    turns: float
    natural: tuple[float, float, float]
    d2: str


def natural_helix(radius: float = 1.0, pitch: float = 1.0, L: float = 2 * math.pi, B2: float = 1.0,
                  B3: float = 1.0, C: float = 1.0, d2: str = "normal") -> NaturalHelix:
    """Naturally helical rod clamped at ``s = 0``, free and unloaded at ``s = L``.

    The equilibrium is the natural shape itself: the helix of the module docstring
    with the material frame equal to the Frenet frame, ``u(0) = (r, 0, 0)``; strains
    equal the natural ones, ``n = m = 0``, energy 0, zero clamp reaction. Closed form.
    Source: Love's Treatise, ch. XIX; Audoly & Pomeau 2010.

    Parameters
    ----------
    radius, pitch : float
        Helix radius ``r`` > 0 and rise per turn (negative: left-handed; 0: a circle) [m].
    L, B2, B3, C : float
        Length [m] and stiffnesses [N m^2].
    d2 : {"normal", "binormal"}
        ``d2 = N`` (``kappa3^ = kappa``) or ``d2 = Bf`` (``kappa2^ = kappa``), ``tau^ = tau``.
    """
    r, b, c, kappa, tau = _helix_geometry(radius, pitch, d2)
    L, B2 = check_positive("L", L), check_positive("B2", B2)
    B3, C = check_positive("B3", B3), check_positive("C", C)
    position, frames = _helix_position(r, b, c), _helix_frames(r, b, c, d2)
    nat = _natural_strains(kappa, tau, d2)
    x0, xL = position(np.array([0.0, L]))
    zeros = lambda s: np.zeros((len(s), 3))  # noqa: E731
    return NaturalHelix(
        L=L, B=B2 if B2 == B3 else math.nan, C=C, B2=B2, B3=B3, energy=0.0, bending_energy=0.0,
        twist_energy=0.0, load_work=0.0, tip=frozen(xL), twist_angle=tau * L,
        clamps=MappingProxyType({"start": clamp_record(x0, frames(np.array([0.0]))[0])}),
        reactions=make_reactions(start=(np.zeros(3), np.zeros(3))), supports=("clamp", "free"),
        loads=MappingProxyType({"distributed": frozen(np.zeros(3)), "end_force": frozen(np.zeros(3)),
                                "end_arm": frozen(np.zeros(3))}),
        source=HELIX_SOURCE, method="closed form",
        _position=position, _frames=frames, _strains=lambda s: np.tile(nat, (len(s), 1)),
        _natural=lambda s: np.tile(nat, (len(s), 1)), _force=zeros, _moment=zeros,
        radius=r, pitch=float(pitch), curvature=kappa, torsion=tau, helix_angle=math.atan2(b, r),
        turns=L / (2 * math.pi * c), natural=nat, d2=d2,
    )


def love_spring_deflection(F: float, radius: float, helix_angle: float, L: float, B: float,
                           C: float) -> tuple[float, float]:
    """Love's small-load axial deflection and end rotation of a helical spring.

    An axial force ``F`` along the helix axis (applied on the axis, at a rigid arm
    reaching from the end section to the axis) gives at every section the moment
    ``F r e_theta = F r (cos(alpha) T - sin(alpha) Bf)``: a torque ``F r cos(alpha)`` and a
    bending moment ``-F r sin(alpha)`` about the binormal (bending stiffness ``B``).
    Castigliano, with ``U = L/2 [(m.T)^2 / C + (m.Bf)^2 / B]`` and a fictitious axial couple
    ``M_z`` at the arm (``m += M_z (sin(alpha) T + cos(alpha) Bf)``):

        delta  = dU/dF   = F r^2 L (cos^2(alpha) / C + sin^2(alpha) / B),
        phi_z  = dU/dM_z = F r L sin(alpha) cos(alpha) (1/C - 1/B)

    (``delta`` the axial displacement of the load point along ``F``; ``phi_z`` the rotation
    of the arm about +z, right-handed). Exact for the linearised rod, for any length.
    Source: Love's Treatise, ch. XIX (helical springs); Timoshenko, Strength of Materials
    (open-coiled helical springs); Wahl, Mechanical Springs.

    Returns
    -------
    (delta, phi_z)
    """
    F, a = check_finite("F", F), check_finite("helix_angle", helix_angle)
    r, L = check_positive("radius", radius), check_positive("L", L)
    B, C = check_positive("B", B), check_positive("C", C)
    ca, sa = math.cos(a), math.sin(a)
    return F * r**2 * L * (ca**2 / C + sa**2 / B), F * r * L * sa * ca * (1.0 / C - 1.0 / B)


@dataclass(frozen=True, kw_only=True)
class HelicalSpring(Rod3DSolution):
    """Naturally helical rod under an axial force; :class:`Rod3DSolution` and:

    Attributes
    ----------
    force : float
        ``F`` [N], the dead force ``F e_z`` (along the helix axis).
    radius, pitch, helix_angle, turns : float
        Natural helix (see :class:`NaturalHelix`).
    load_point : ndarray, shape (3,)
        Deformed position of the load point (on the axis in the natural state) [m].
    axial_deflection : float
        Its displacement along +z [m].
    end_rotation : float
        Rotation of the end section about +z against the natural one [rad] (from the
        rotation vector of ``R(L) R_natural(L)^T``; meaningful while below pi).
    love_deflection, love_rotation : float
        :func:`love_spring_deflection` (linear theory) [m], [rad].
    love_stiffness : float
        ``F / love_deflection`` [N/m].
    """

    force: float
    radius: float
    pitch: float
    helix_angle: float
    turns: float
    load_point: Array
    axial_deflection: float
    end_rotation: float
    love_deflection: float
    love_rotation: float
    love_stiffness: float


def helical_spring(F: float, radius: float = 1.0, pitch: float = 1.0, L: float = 4 * math.pi,
                   B2: float = 1.0, B3: float = 1.0, C: float = 1.0, d2: str = "normal",
                   load_steps: int = 1, tol: float = 1e-10) -> HelicalSpring:
    """Naturally helical rod, clamped at ``s = 0``, pulled along its axis at ``s = L``.

    Set-up (exact for Love's formula): the natural helix of :func:`natural_helix`
    (axis = z axis), clamped at ``u(0) = (r, 0, 0)`` with its Frenet frame. A rigid arm
    attached to the end section reaches from ``u(L)`` to the axis point ``(0, 0, b L/c)``
    (arm ``r N(L)``, in material components ``(0, r, 0)`` for ``d2 = "normal"`` and
    ``(0, 0, -r)`` for ``"binormal"``), where the dead force ``F e_z`` acts
    (:class:`SpatialFreeEnd` with ``arm``): ``n(L) = F e_z``, ``m(L) = (R(L) arm) x F e_z``.
    The arm rotates with the end, so the load stays conservative; in the natural state
    the moment at every section is exactly Love's ``F r e_theta``, so that the
    small-load axial deflection is :func:`love_spring_deflection` with the osculating-
    plane bending stiffness ``B3`` (``d2 = "normal"``) or ``B2`` (``"binormal"``).
    Solved by :func:`solve_kirchhoff3d` from the natural shape (``load_steps``
    continuation for large loads). Source: Love's Treatise, ch. XIX; Timoshenko.

    Parameters
    ----------
    F : float
        Axial force [N] (> 0 stretches a right-handed or left-handed spring alike).
    radius, pitch, L, B2, B3, C, d2
        As for :func:`natural_helix` (default ``L = 4 pi``: 1.98 turns at ``r = p = 1``).
    load_steps : int
        Load increments.
    tol : float
        solve_bvp tolerance.
    """
    F = check_finite("F", F)
    nh = natural_helix(radius, pitch, L, B2, B3, C, d2)
    r = nh.radius
    arm = (0.0, r, 0.0) if d2 == "normal" else (0.0, 0.0, -r)
    start = SpatialClamp(nh.shape([0.0])[0], nh.frames([0.0])[0])
    k2, k3, tw = nh.natural
    nodes = max(101, int(40 * nh.turns) + 1)
    sol = solve_kirchhoff3d(SpatialFreeEnd(force=(0.0, 0.0, F), arm=arm), L, B2, B3, C, start=start,
                            kappa2=k2, kappa3=k3, tau=tw, load_steps=load_steps, nodes=nodes, tol=tol)
    RL = sol.frames([L])[0]
    p_nat = np.array([0.0, 0.0, nh.tip[2]])
    load_point = sol.tip + RL @ np.asarray(arm)
    rot = rotation_vector(RL @ nh.frames([L])[0].T)
    Bb = B3 if d2 == "normal" else B2
    delta, phi = love_spring_deflection(F, r, nh.helix_angle, L, Bb, C)
    stiff = 1.0 / (r**2 * L * (math.cos(nh.helix_angle) ** 2 / C + math.sin(nh.helix_angle) ** 2 / Bb))
    return HelicalSpring(
        **{**rod_fields(sol), "source": SPRING_SOURCE}, force=F, radius=r, pitch=nh.pitch,
        helix_angle=nh.helix_angle, turns=nh.turns, load_point=frozen(load_point),
        axial_deflection=float(load_point[2] - p_nat[2]), end_rotation=float(rot[2]),
        love_deflection=delta, love_rotation=phi, love_stiffness=stiff,
    )


@dataclass(frozen=True, kw_only=True)
class EndMomentHelix(Rod3DSolution):
    """Isotropic rod (``B2 = B3 = C = B``) under a terminal couple; :class:`Rod3DSolution` and:

    Attributes
    ----------
    moment : ndarray, shape (3,)
        The end couple ``M`` [N m].
    rotation_vector : ndarray, shape (3,)
        ``psi = (|M| L / B) M / |M|``: the end frame is ``Rot(psi) R0`` [rad].
    helix_radius, helix_pitch : float
        ``|t0 x k| / w`` and ``2 pi (t0 . k) / w`` (``w = |M| / B``, ``k = M / |M|``) [m];
        0 and nan for ``M = 0``.
    axis_point : ndarray, shape (3,)
        A point of the helix axis (``x0 + (k x t0) / w``; the start for ``M = 0``) [m].
    """

    moment: Array
    rotation_vector: Array
    helix_radius: float
    helix_pitch: float
    axis_point: Array


def end_moment_helix(M: ArrayLike, L: float = 1.0, B: float = 1.0, start_position: ArrayLike = (0.0, 0.0, 0.0),
                     start_frame: ArrayLike | None = None) -> EndMomentHelix:
    """Straight isotropic rod, ``B2 = B3 = C = B``, clamped at ``s = 0``, under a
    terminal couple ``M`` at the free end ``s = L`` (no force). Closed form.

    With ``n = 0``, ``m' = 0``: ``m = M`` everywhere. For ``B2 = B3 = C = B`` and no
    natural strains the constitutive law is ``m = B u`` (``u`` the Darboux vector), so
    ``u = M / B`` is constant and every frame rotates rigidly about ``k = M / |M|``: ``R(s) = Rot(k, w s) R0``,
    ``w = |M| / B``; the centreline is the helix about ``k``
    ``x(s) = x0 + (t0.k) k s + (sin(w s)/w) t0p + ((1 - cos(w s))/w) k x t0p`` (``t0p = t0 -
    (t0.k) k``). The end's rotation vector ``psi = w L k`` stays parallel to ``M``, so a dead
    couple and a semi-tangential (axial) couple coincide and the work is ``M . psi =
    |M|^2 L / B``. Energies: ``bending = |M x t0|^2 L / (2B)``, ``twist = (M.t0)^2 L / (2B)``,
    ``energy = -|M|^2 L / (2B)``; material strains constant, ``(kappa2, kappa3, tau) =
    (M.d2_0, M.d3_0, M.t0) / B``. Reaction of the clamp: ``(0, -M)``.
    Source: Kirchhoff 1859; Love's Treatise, ch. XIX (terminal couples: helix); Antman, ch. 8.

    Parameters
    ----------
    M : array_like, shape (3,)
        The couple [N m] (world components).
    L, B : float
        Length [m], stiffness ``B = B2 = B3 = C`` [N m^2].
    start_position, start_frame
        Clamp at ``s = 0`` (frame columns ``t, d2, d3``; default identity).
    """
    Mv = np.asarray(M, dtype=float).ravel()
    if Mv.shape != (3,) or not np.all(np.isfinite(Mv)):
        raise ValueError(f"M must be a finite vector of shape (3,), got {M!r}")
    L, B = check_positive("L", L), check_positive("B", B)
    clamp = SpatialClamp(start_position, start_frame)
    x0, R0 = np.array(clamp.position), np.array(clamp.frame)
    t0 = R0[:, 0]
    Mn = float(np.linalg.norm(Mv))
    w = Mn / B
    k = Mv / Mn if Mn > 0 else t0.copy()
    tk = float(t0 @ k)
    t0p = t0 - tk * k
    kxt = np.cross(k, t0p)

    def position(s: Array) -> Array:
        s = np.asarray(s, dtype=float)
        ws = w * s
        si = s * np.sinc(ws / math.pi)  # sin(ws)/w
        co = 0.5 * w * s**2 * np.sinc(ws / (2 * math.pi)) ** 2  # (1 - cos(ws))/w
        return x0 + np.outer(s, tk * k) + np.outer(si, t0p) + np.outer(co, kxt)

    def frames(s: Array) -> Array:
        return rotation_about(k, w * np.asarray(s, dtype=float)) @ R0

    strains = np.array([Mv @ R0[:, 1], Mv @ R0[:, 2], Mv @ t0]) / B
    bend = 0.5 * float(np.sum(np.cross(Mv, t0) ** 2)) * L / B
    twist = 0.5 * float(Mv @ t0) ** 2 * L / B
    work = Mn**2 * L / B
    tip = position(np.array([L]))[0]
    radius = float(np.linalg.norm(t0p)) / w if w > 0 else 0.0
    pitch = 2 * math.pi * tk / w if w > 0 else math.nan
    axis_point = x0 + np.cross(k, t0) / w if w > 0 else x0
    return EndMomentHelix(
        L=L, B=B, C=B, B2=B, B3=B, energy=bend + twist - work, bending_energy=bend, twist_energy=twist,
        load_work=work, tip=frozen(tip), twist_angle=float(strains[2] * L),
        clamps=MappingProxyType({"start": clamp_record(x0, R0)}),
        reactions=make_reactions(start=(np.zeros(3), -Mv)), supports=("clamp", "free"),
        loads=MappingProxyType({"distributed": frozen(np.zeros(3)), "end_moment": frozen(Mv)}),
        source=COUPLE_SOURCE, method="closed form",
        _position=position, _frames=frames, _strains=lambda s: np.tile(strains, (len(s), 1)),
        _natural=lambda s: np.zeros((len(s), 3)), _force=lambda s: np.zeros((len(s), 3)),
        _moment=lambda s: np.tile(Mv, (len(s), 1)),
        moment=frozen(Mv), rotation_vector=frozen(w * L * k), helix_radius=radius, helix_pitch=pitch,
        axis_point=frozen(axis_point),
    )
