"""Rods in contact with rigid, frictionless obstacles: continuum references.

* :func:`cantilever_on_floor` — a cantilever whose tip load would take its tip below a
  floor: the tip rests on the floor, which carries part of the load.  Away from the tip
  the rod is above the floor, so the rod is the elliptic cantilever under the part of
  the load the floor does not carry, with its tip at the floor's height (a cantilever
  whose tip is held on the floor by a sliding pin, Bisshopp & Drucker's closed form);
  ``method="solve_bvp"`` computes the same sliding-pin cantilever by collocation.
* :func:`lifted_heavy_rod` — a heavy rod lying on a table, lifted by one end to a height
  ``d`` by a pin: the free-boundary heavy elastica of the lifted span (``solve_bvp`` with
  the lifted length as an unknown), the rest flat on the table; with the
  small-deflection closed form ``ℓ = (24 B d / q)^¼``, ``F = qℓ/2`` as its limit.
* :func:`tube_helix` — the helix of a weightless rod buckled inside a tube under axial
  compression, with torque-free ends (Lubinski), in finite-angle form and in Lubinski's
  small-angle form.

Self-contact between two strands (a ply, a plectoneme) is in :mod:`rodopt.references.ply`.

All planar references lie in the xy-plane; gravity and loads point along −y.  They
import nothing from rodopt outside ``rodopt.references``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_bvp
from scipy.optimize import brentq

from ._results import (
    Array,
    PlanarSolution,
    check_nonnegative,
    check_positive,
    frozen,
    make_reactions,
    planar_fields,
)
from .bvp import ClampedEnd, SlidingEnd, solve_planar_bvp
from .cantilever import cantilever_tip_load

__all__ = [
    "CantileverOnFloor",
    "LiftedHeavyRod",
    "TubeHelix",
    "cantilever_on_floor",
    "lifted_heavy_rod",
    "tube_helix",
]

FLOOR_SOURCE = (
    "Cantilever whose tip rests on a frictionless floor: the elliptic cantilever under the "
    "vertical load P - R (Bisshopp & Drucker 1945, Q. Appl. Math. 3, 272) with R the floor's "
    "force, fixed by the tip's height (brentq on the closed form)"
)
LIFTED_SOURCE = (
    "Heavy elastica lifted from a frictionless table: free-boundary problem (zero curvature "
    "and slope at the lift-off point), scipy solve_bvp with the lifted length as an unknown; "
    "small-deflection limit l = (24 B d/q)^(1/4), F = q l / 2 (beam theory, y'''' = -q/B)"
)


@dataclass(frozen=True, kw_only=True)
class CantileverOnFloor(PlanarSolution):
    """A cantilever pushed onto a floor; the fields of :class:`PlanarSolution` and:

    Attributes
    ----------
    alpha : float
        Load parameter ``P L² / B`` of the dead tip load ``(0, −P)``.
    depth : float
        How far below the clamp the floor holds the tip's centreline [m] (the floor's
        distance below the clamp minus the rod's radius).
    floor_force : ndarray, shape (3,)
        The force ``(0, R, 0)`` the floor exerts on the tip [N] (0 if the tip does not
        reach the floor).
    carried_alpha : float
        ``(P − R) L² / B``: the part of the load the clamp carries.
    in_contact : bool
        Whether the tip touches the floor.
    """

    alpha: float
    depth: float
    floor_force: Array
    carried_alpha: float
    in_contact: bool


def cantilever_on_floor(alpha: float, depth: float, L: float = 1.0, B: float = 1.0,
                        method: str = "elliptic") -> CantileverOnFloor:
    """A cantilever under a dead tip load ``P = alpha B/L²`` down (−y) above a
    frictionless floor that holds its tip's centreline at ``y ≥ −depth``.

    Clamped at the origin along +x.  If the free cantilever's tip stays above the floor
    it is the answer (``floor_force = 0``).  Otherwise the tip rests on the floor and
    the floor pushes it up with ``R`` (frictionless: no horizontal force, and a free end:
    no moment), so the rod is the cantilever under the tip load ``P − R`` whose tip is at
    ``y = −depth``: ``R`` by brentq on the elliptic closed form's tip height (monotone in
    the load).  The rest of the rod is above the floor (``y`` decreases along the rod).
    ``method="solve_bvp"``: the same rod as a cantilever whose tip is on a horizontal
    frictionless guide (a sliding pin) at ``y = −depth``, by collocation; the guide's
    force is the load the clamp carries.

    The energy is ``½∫B θ'² ds − P·u(L)``: the work of the applied load ``P`` (the floor
    is a constraint and does no work).

    Parameters
    ----------
    alpha : float
        ``P L² / B`` ≥ 0.
    depth : float
        The tip centreline's lowest admissible height below the clamp, 0 < depth < L [m].
    L, B : float
        Length [m], bending stiffness [N m²].
    method : {"elliptic", "solve_bvp"}

    Returns
    -------
    CantileverOnFloor
        Reactions: the clamp's force ``(0, P − R)`` and moment; the floor's force in
        ``floor_force``.
    """
    alpha = check_nonnegative("alpha", alpha)
    depth = check_positive("depth", depth)
    L, B = check_positive("L", L), check_positive("B", B)
    if depth >= L:
        raise ValueError(f"depth must be below the rod length L = {L:g}, got {depth!r} (the tip "
                         "could never reach the floor)")
    if method not in ("elliptic", "solve_bvp"):
        raise ValueError(f"method must be 'elliptic' or 'solve_bvp', got {method!r}")
    down = -math.pi / 2
    free = cantilever_tip_load(alpha, down, L, B)
    P = alpha * B / L**2
    if free.tip[1] >= -depth:
        return CantileverOnFloor(**planar_fields(free), alpha=alpha, depth=depth,
                                 floor_force=frozen([0.0, 0.0, 0.0]), carried_alpha=alpha, in_contact=False)
    carried = brentq(lambda a: cantilever_tip_load(a, down, L, B).tip[1] + depth, 0.0, alpha,
                     xtol=1e-15 * max(alpha, 1.0), rtol=4 * np.finfo(float).eps, maxiter=200)
    if method == "elliptic":
        sol = cantilever_tip_load(carried, down, L, B)
        R = P - carried * B / L**2
        start_force = np.array(sol.reactions["start"]["force"])
        start_moment = np.array(sol.reactions["start"]["moment"])
        fields = planar_fields(sol)
    else:
        sol = solve_planar_bvp(ClampedEnd(), SlidingEnd(point=(0.0, -depth), direction=0.0), L, B,
                               force_guess=(0.0, -carried * B / L**2),
                               theta_guess=lambda s: free.angle(s) * 0.9)
        R = P + float(sol.reactions["end"]["force"][1])  # the guide's force is −(P − R)
        start_force = np.array(sol.reactions["start"]["force"])
        start_moment = np.array(sol.reactions["start"]["moment"])
        fields = planar_fields(sol)
        carried = (P - R) * L**2 / B
    tip = np.array(fields["tip"])
    work = -P * float(tip[1])
    fields.update(energy=fields["bending_energy"] - work, load_work=work, supports=("clamp", "free"),
                  reactions=make_reactions(start=(start_force, start_moment)),
                  source=FLOOR_SOURCE + ("" if method == "elliptic" else "; solve_bvp sliding-pin cross-check"),
                  method=method)
    return CantileverOnFloor(**fields, alpha=alpha, depth=depth, floor_force=frozen([0.0, R, 0.0]),
                             carried_alpha=float(carried), in_contact=True)


@dataclass(frozen=True, kw_only=True)
class LiftedHeavyRod(PlanarSolution):
    """A heavy rod lifted from a table by one end; :class:`PlanarSolution` and:

    Attributes
    ----------
    w : float
        Weight parameter ``q L³ / B``.
    lift : float
        Height ``d`` of the lifted end's centreline above the resting centreline [m].
    lift_off : float
        Arc length ``ℓ`` of the lift-off point from the lifted end [m].
    lifting_force : ndarray, shape (3,)
        The force the pin exerts on the rod [N] (upward, ``(0, F, 0)``).
    lift_off_force : ndarray, shape (3,)
        The concentrated force the table exerts at the lift-off point [N]
        (``n_y(ℓ⁻)``; the rest of the weight, ``q (L − ℓ)``, is carried evenly).
    linear_lift_off, linear_lifting_force : float
        The small-deflection limit ``(24 B d/q)^¼`` [m] and ``q ℓ / 2`` [N].
    """

    w: float
    lift: float
    lift_off: float
    lifting_force: Array
    lift_off_force: Array
    linear_lift_off: float
    linear_lifting_force: float


def lifted_heavy_rod(w: float, lift: float, L: float = 1.0, B: float = 1.0,
                     tol: float = 1e-10) -> LiftedHeavyRod:
    """A rod of weight ``q = w B/L³`` per length on a frictionless table, its end
    ``s = 0`` pinned at height ``lift`` above the resting centreline (``y = 0``).

    The span ``0 ≤ s ≤ ℓ`` is lifted, ``ℓ ≤ s ≤ L`` lies flat.  The flat part is straight
    with zero moment and, frictionless with a free end, carries no internal force, so the
    lifted span has ``n_x = 0``, ``n_y(s) = n_y(0) + q s`` and

        x' = cos θ,  y' = sin θ,  B θ' = m,  m' = −n_y cos θ,

    with ``y(0) = lift``, ``m(0) = 0`` (pin) and, at the free boundary ``s = ℓ``,
    ``y = 0``, ``θ = 0`` (tangent to the table) and ``m = 0`` (the moment of the flat
    part: the condition that makes ``ℓ`` optimal).  On ``σ = s/ℓ ∈ [0, 1]`` that is four
    states and two unknowns (``ℓ``, ``n_y(0)``) for six conditions: ``solve_bvp`` at
    ``tol``, started from the small-deflection solution
    ``y = (qℓ/12B)(ℓ−s)³ − (q/24B)(ℓ−s)⁴``, ``ℓ = (24 B d/q)^¼``, ``n_y(0) = −qℓ/2``.
    The table's force at the lift-off point is ``n_y(ℓ⁻)`` (≥ 0: checked).

    The energy is ``½∫B θ'² ds + q∫ y ds`` (the flat part at y = 0 adds nothing).

    Parameters
    ----------
    w : float
        ``q L³/B`` > 0.
    lift : float
        Height of the pinned end ``d`` > 0 [m].
    L, B : float
        Length [m], bending stiffness [N m²].
    tol : float
        solve_bvp tolerance.

    Returns
    -------
    LiftedHeavyRod
        Supports ``("pin", "free")``; reactions: the pin's force (the lifting force).

    Raises
    ------
    ValueError
        If the lifted span would be the whole rod (``ℓ ≥ L``: the rod does not rest on
        the table), or solve_bvp fails.
    """
    w, d = check_positive("w", w), check_positive("lift", lift)
    L, B = check_positive("L", L), check_positive("B", B)
    q = w * B / L**3
    ell0 = (24.0 * B * d / q) ** 0.25
    if ell0 >= L:
        raise ValueError(f"lift = {d:g} lifts the whole rod (small-deflection lift-off at "
                         f"{ell0:.4g} ≥ L = {L:g}): lower it or make the rod heavier (w)")

    def rhs(sig, y, p):
        ell, n0 = p
        ny = n0 + q * ell * sig
        return np.vstack([ell * np.cos(y[2]), ell * np.sin(y[2]), ell * y[3] / B, -ell * ny * np.cos(y[2])])

    def bc(ya, yb, p):
        return np.array([ya[0], ya[1] - d, ya[3], yb[1], yb[2], yb[3]])

    sig = np.linspace(0.0, 1.0, 201)
    u = ell0 * (1.0 - sig)  # ℓ − s
    yl = q * ell0 / (12 * B) * u**3 - q / (24 * B) * u**4
    dy = -q * ell0 / (4 * B) * u**2 + q / (6 * B) * u**3
    d2y = q * ell0 / (2 * B) * u - q / (2 * B) * u**2
    guess = np.vstack([ell0 * sig, yl, np.arctan(dy), B * d2y])
    sol = solve_bvp(rhs, bc, sig, guess, p=[ell0, -q * ell0 / 2], tol=1e-6, max_nodes=100_000)
    if sol.success:
        sol = solve_bvp(rhs, bc, sol.x, sol.y, p=sol.p, tol=tol, max_nodes=200_000)
    if not sol.success:
        raise ValueError(f"lifted_heavy_rod: solve_bvp failed ({sol.message}) for w = {w:g}, lift = {d:g}")
    ell, n0 = (float(v) for v in sol.p)
    if not 0.0 < ell < L:
        raise ValueError(f"lift = {d:g} lifts the whole rod (lift-off at {ell:.4g}, L = {L:g})")
    x_ell = float(sol.sol(1.0)[0])
    n_ell = n0 + q * ell
    if n_ell < 0.0:
        raise ValueError(f"lifted_heavy_rod: the table would pull at the lift-off point ({n_ell:.3g})")

    def states(s):
        s = np.asarray(s, dtype=float)
        y = sol.sol(np.clip(s / ell, 0.0, 1.0))
        flat = s > ell
        y[0, flat] = x_ell + (s[flat] - ell)
        y[1:, flat] = 0.0
        return y

    g, wg = np.polynomial.legendre.leggauss(8)
    mesh = sol.x
    hh = np.diff(mesh)
    nodes = (mesh[:-1, None] + 0.5 * hh[:, None] * (g + 1.0)).ravel()
    weights = (0.5 * hh[:, None] * wg).ravel() * ell
    yq = sol.sol(nodes)
    bend = float(weights @ (0.5 * yq[3] ** 2 / B))
    work = -q * float(weights @ yq[1])
    tip = states(np.array([L]))[:, 0]

    def force(s):
        s = np.asarray(s, dtype=float)
        return np.column_stack([np.zeros(len(s)), np.where(s <= ell, n0 + q * s, 0.0)])

    return LiftedHeavyRod(
        L=L, B=B, energy=bend - work, bending_energy=bend, load_work=work,
        tip=frozen([tip[0], tip[1], 0.0]), tip_angle=0.0,
        reactions=make_reactions(start=([0.0, -n0], [0.0, 0.0, 0.0])), supports=("pin", "free"),
        source=LIFTED_SOURCE, method="solve_bvp",
        _angle=lambda s: states(s)[2], _curvature=lambda s: states(s)[3] / B,
        _position=lambda s: states(s)[0:2].T, _force=force,
        w=w, lift=d, lift_off=ell, lifting_force=frozen([0.0, -n0, 0.0]),
        lift_off_force=frozen([0.0, n_ell, 0.0]), linear_lift_off=ell0, linear_lifting_force=q * ell0 / 2,
    )


@dataclass(frozen=True)
class TubeHelix:
    """The helix of a rod buckled in a tube (see :func:`tube_helix`).

    Attributes
    ----------
    force : float
        Axial compression ``F`` [N].
    clearance : float
        Radius ``r`` of the cylinder the centreline lies on (tube radius minus rod
        radius) [m].
    B : float
        Bending stiffness [N m²].
    helix_angle : float
        ``φ``, the angle between the tangent and the tube's axis [rad].
    pitch : float
        Axial length of one turn, ``2π r cot φ`` [m].
    wall_force : float
        Wall force per unit arc length, ``B sin⁴φ / r³`` [N/m] (per unit axial length:
        ``wall_force / cos φ``).
    curvature, torsion : float
        ``sin²φ / r`` and ``sin φ cos φ / r`` [1/m].
    shortening : float
        Axial shortening per unit arc length, ``1 − cos φ``.
    lubinski_pitch, lubinski_wall_force : float
        The small-angle forms ``π √(8B/F)`` [m] and ``r F² / (4B)`` [N/m].
    max_force : float
        The largest compression a torque-free helix carries, ``4B / (3√3 r²)`` (at
        ``tan²φ = 2``) [N].
    """

    force: float
    clearance: float
    B: float
    helix_angle: float
    pitch: float
    wall_force: float
    curvature: float
    torsion: float
    shortening: float
    lubinski_pitch: float
    lubinski_wall_force: float
    max_force: float
    source: str = ("Lubinski, Althouse & Logan 1962 (J. Petrol. Technol. 14, 655) small-angle forms; "
                   "finite-angle forms from the Kirchhoff equations of a helix on a cylinder with zero "
                   "twisting moment and zero axial torque (derivation in rodopt.references.tube_helix)")


def tube_helix(force: float, clearance: float, B: float = 1.0) -> TubeHelix:
    """The torque-free helix of a weightless, isotropic rod pressed against the wall of
    a frictionless tube by an axial compression ``F`` (Lubinski's helical buckling).

    Derivation (checked here, not quoted).  The centreline lies on the cylinder of
    radius ``r`` (the clearance) with tangent ``t = sin φ e_ψ + cos φ e_z`` (``φ`` from
    the axis ``e_z``), so its curvature is ``κ = sin²φ/r``, torsion ``τ = sin φ cos φ/r``,
    principal normal ``N = −e_r`` and binormal ``b = sin φ e_z − cos φ e_ψ``.  With zero
    twisting moment (torque-free ends: an isotropic rod keeps ``m·t`` constant, here 0)
    the moment is ``m = Bκ b``, and ``m' = Bκ cos φ (sin φ/r) e_r``.  By the helical
    symmetry the internal force ``n = n_t t + n_N N + n_b b`` has constant components.

    * Moment balance ``m' + t × n = 0`` (``t × n = n_N b − n_b N``):
      ``n_N = 0``, ``n_b = −B sin³φ cos φ / r²``.
    * Zero axial torque: the wall's forces are radial, so they exert no moment about the
      axis, and the axial moment ``(m + x × n)·e_z`` is the same in every section; with
      torque-free ends it vanishes: ``Bκ sin φ + r (n_t sin φ − n_b cos φ) = 0``, i.e.
      ``n_t = −B sin²φ (1 + cos²φ) / r²``.
    * Axial force: the wall adds nothing along the axis, ``n·e_z = −F`` (compression):
      ``F = −(n_t cos φ + n_b sin φ) = 2B sin²φ cos φ / r²``.
    * Force balance ``n' + w N = 0`` (the wall pushes along ``N``, towards the axis,
      with ``w`` per unit arc length; ``n' = (κ n_t − τ n_b) N``):
      ``w = τ n_b − κ n_t = B sin⁴φ / r³``.

    So the finite-angle forms ``F = 2B sin²φ cos φ / r²`` and ``w = B sin⁴φ / r³`` are
    right (with ``φ`` measured from the axis and ``w`` per unit arc length); for small
    ``φ``: ``φ² ≈ F r²/2B``, pitch ``2π r cot φ ≈ π√(8B/F)`` and ``w ≈ r F²/(4B)``
    (Lubinski), with relative errors O(φ²).  Exactly, ``w = r F² / (4B cos²φ)``.
    ``F(φ)`` rises to ``4B/(3√3 r²)`` at ``tan²φ = 2`` and falls after it; the branch
    returned is the one continuous from ``F = 0`` (``φ < atan √2``).

    Parameters
    ----------
    force : float
        Axial compression ``F`` > 0 [N].
    clearance : float
        ``r`` > 0 [m]: the tube's radius minus the rod's.
    B : float
        Bending stiffness [N m²].

    Raises
    ------
    ValueError
        If ``F`` exceeds the largest force a torque-free helix carries.
    """
    F, r = check_positive("force", force), check_positive("clearance", clearance)
    B = check_positive("B", B)
    top = math.atan(math.sqrt(2.0))
    f_max = 4.0 * B / (3.0 * math.sqrt(3.0) * r**2)
    if F > f_max:
        raise ValueError(f"force = {F:g} exceeds the largest compression a torque-free helix in this tube "
                         f"carries, 4B/(3√3 r²) = {f_max:.6g}")
    phi = top if F == f_max else brentq(
        lambda p: 2.0 * B * math.sin(p) ** 2 * math.cos(p) / r**2 - F, 0.0, top, xtol=1e-15, rtol=1e-15)
    s, c = math.sin(phi), math.cos(phi)
    return TubeHelix(force=F, clearance=r, B=B, helix_angle=phi, pitch=2.0 * math.pi * r * c / s,
                     wall_force=B * s**4 / r**3, curvature=s * s / r, torsion=s * c / r, shortening=1.0 - c,
                     lubinski_pitch=math.pi * math.sqrt(8.0 * B / F), lubinski_wall_force=r * F * F / (4.0 * B),
                     max_force=f_max)
