"""Three-point bending: a rod on two knife-edge rollers, pushed down at its middle.

:func:`three_point_bending`: a rod of length ``L`` resting on two knife-edge rollers
``span`` apart, free to slide over them without friction, pushed down at its middle by a
dead load ``P`` (Conway 1947, *Phil. Mag.* 38, 905; Ohtsuki 1986, *Bull. JSME* 29, 1988).
The contact points move along the rod; beyond them the overhangs carry nothing and stay
straight. See :func:`three_point_bending` for the closed form.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy import special
from scipy.integrate import solve_bvp
from scipy.optimize import brentq, minimize_scalar

from ._elliptic import ellip_f
from ._inflectional import InflectionalElastica
from ._results import Array, PlanarSolution, check_finite, check_positive, frozen, make_reactions

__all__ = ["ThreePointBending", "three_point_bending"]

TPB_SOURCE = (
    "Three-point bending with frictionless sliding supports (Conway 1947, Phil. Mag. 38, 905; "
    "Ohtsuki 1986, Bull. JSME 29, 1988): each half a rectangular elastica, k = 1/sqrt 2"
)


@dataclass(frozen=True, kw_only=True)
class ThreePointBending(PlanarSolution):
    """Three-point bending with sliding supports; :class:`PlanarSolution` and:

    Attributes
    ----------
    load : float
        Central dead load ``P`` [N] (downwards).
    span : float
        Distance between the rollers [m]; they sit at ``(-span/2, 0)`` and ``(span/2, 0)``.
    deflection : float
        Depth ``delta`` of the rod's midpoint below the rollers' line [m].
    contact_arclength : float
        Arc length ``s_c`` from the midpoint to each contact [m] (``span/2`` unloaded);
        the contacts are at ``s = L/2 -+ s_c``.
    contact_arclengths : tuple of float
        ``(L/2 - s_c, L/2 + s_c)`` [m].
    contact_angle : float
        Slope ``theta_c`` of the rod at the right roller [rad].
    contact_force : float
        Magnitude ``R = P / (2 cos theta_c)`` of each roller's (normal) force [N].
    overhang : float
        Straight, unloaded length ``L/2 - s_c`` beyond each roller [m].
    max_load : float
        Largest load the set-up carries, ``6.6718 B / span^2`` (at ``theta_c = 38.3``
        degrees); beyond it the rod is pushed through between the rollers [N].
    linear_deflection : float
        Euler–Bernoulli ``P span^3 / (48 B)`` [m].
    """

    load: float
    span: float
    deflection: float
    contact_arclength: float
    contact_arclengths: tuple[float, float]
    contact_angle: float
    contact_force: float
    overhang: float
    max_load: float
    linear_deflection: float

    def stability_eigenvalue(self, n_modes: int = 48) -> float:
        """Not implemented: the unilateral, sliding contacts are not in the Ritz model."""
        raise NotImplementedError("stability of three_point_bending (sliding contacts) is not implemented")


def _tpb_half(theta_c: float) -> tuple[float, float, float, float]:
    """``(lam s_c, lam x_c, lam delta, dG)`` of the half rod with contact slope ``theta_c``.

    With ``sin psi = sqrt(sin theta_c)`` (``psi = pi/2 - phi0``, ``k^2 = 1/2``), both
    ``K - F(phi0)`` and ``G(pi/2) - G(phi0)`` are integrals over ``[0, psi]`` with the
    parameter -1, in Carlson form without cancellation: ``sqrt 2 sin psi R_F`` and
    ``sqrt 2 sin^3 psi / 3 R_D`` of ``(cos^2 psi, 1 + sin^2 psi, 1)``.
    """
    st = math.sin(theta_c)
    s2, c2 = st, 2.0 * math.sin(0.25 * math.pi - 0.5 * theta_c) ** 2  # sin^2 psi, cos^2 psi
    sp = math.sqrt(s2)
    S = math.sqrt(2.0) * sp * float(special.elliprf(c2, 1.0 + s2, 1.0))
    dG = math.sqrt(2.0) * sp**3 / 3.0 * float(special.elliprd(c2, 1.0 + s2, 1.0))
    ct = math.cos(theta_c)
    X = dG * st + math.sqrt(2.0) * sp * ct
    Y = -dG * ct + math.sqrt(2.0) * sp * st
    return S, X, Y, dG


def _tpb_phi(theta_c: float) -> float:
    """``lam x_c sqrt(cos theta_c)`` = ``(span/2) sqrt(P / 2B)``: the load-span relation."""
    return _tpb_half(theta_c)[1] * math.sqrt(math.cos(theta_c))


_TPB_MAX = minimize_scalar(lambda t: -_tpb_phi(t), bounds=(0.3, 1.0), method="bounded",
                           options={"xatol": 1e-13})
THETA_MAX, PHI_MAX = float(_TPB_MAX.x), float(-_TPB_MAX.fun)


def _tpb_bvp(P: float, span: float, B: float) -> tuple[Callable, float, float, float]:
    """Half rod by solve_bvp with the free contact: ``(states(sigma), s_c, n_x, theta_c)``.

    Units ``l = span/2``: ``t = sigma / s_c`` in [0, 1], unknown parameters ``n_x`` and
    ``s_c``; ``n_y = P/2``. Conditions ``x = y = theta = 0`` at the midpoint, ``x = 1``,
    ``m = 0`` and ``n . t = 0`` (frictionless) at the contact. Continuation in ``P`` from
    the linear beam in up to 8 steps.
    """
    ell = 0.5 * span
    Pn = P * ell**2 / B

    def solve(p: float, t: Array, y: Array, par: Array, tol: float):
        ny = 0.5 * p

        def rhs(t, y, q):
            nx, sc = q
            c, s = np.cos(y[2]), np.sin(y[2])
            return np.vstack([sc * c, sc * s, sc * y[3], sc * (nx * s - ny * c)])

        def bc(ya, yb, q):
            nx = q[0]
            return np.array([ya[0], ya[1], ya[2], yb[0] - 1.0, yb[3],
                             nx * np.cos(yb[2]) + ny * np.sin(yb[2])])

        res = solve_bvp(rhs, bc, t, y, p=par, tol=tol, bc_tol=tol * 1e-2, max_nodes=100_000)
        if res.status != 0:
            raise RuntimeError(f"solve_bvp did not converge (status {res.status}): {res.message}")
        return res

    t = np.linspace(0.0, 1.0, 101)
    steps = np.linspace(0.0, Pn, max(2, min(8, math.ceil(Pn / 0.25))) + 1)[1:]
    p1 = steps[0]
    y = np.vstack([t, np.zeros_like(t), 0.5 * p1 * (t - 0.5 * t**2), 0.5 * p1 * (1.0 - t)])
    par = np.array([-0.5 * p1 * (0.25 * p1), 1.0])
    for p in steps:
        res = solve(p, t, y, par, 1e-6)
        t, y, par = res.x, res.y, res.p
    res = solve(Pn, t, y, par, 1e-10)
    nx, sc = res.p
    sol = res.sol
    theta_c = float(sol(1.0)[2])
    scale = np.array([ell, ell, 1.0, B / ell])
    return (lambda sig: sol(np.asarray(sig) / (sc * ell)) * scale[:, None]), sc * ell, nx * B / ell**2, theta_c


def three_point_bending(
    P: float, span: float, L: float, B: float = 1.0, method: str = "elliptic"
) -> ThreePointBending:
    """Large-deflection three-point bending of a rod on two frictionless sliding rollers.

    Set-up: knife-edge rollers (zero radius, fixed in space) at ``(-span/2, 0)`` and
    ``(span/2, 0)``; the rod (length ``L``, weightless) rests on them symmetrically, free to
    slide over them, and a dead load ``(0, -P)`` pushes its midpoint ``s = L/2`` down to
    ``(0, -delta)``. The rollers push normal to the rod (no friction), with force ``R``;
    ``s = 0`` is the left end, the rod runs left to right. Each contact sits at the unknown
    arc length ``s_c`` from the midpoint (a free boundary): as the load grows the rod is
    drawn in over the rollers (``s_c > span/2``) and the overhangs ``L/2 - s_c`` beyond
    them carry no load and stay straight.

    Closed form (Conway 1947; Ohtsuki 1986): on the half rod ``0 < sigma = s - L/2 < s_c``
    the internal force is the roller's, ``n = R (-sin theta_c, cos theta_c)``, so
    ``B theta'' = -R cos(theta - theta_c)``; with ``theta(0) = 0`` (symmetry) and
    ``theta'(s_c) = 0`` (no moment at the contact, where the force is normal to the rod)
    it is the rectangular elastica: ``theta = theta_c - pi/2 + 2 arcsin(k sn(lam sigma +
    F(phi0)))``, ``k^2 = 1/2``, ``lam = sqrt(R/B)``, ``sin phi0 = sqrt 2 sin(pi/4 -
    theta_c/2)``, ``lam s_c = K - F(phi0)``. Vertical balance ``2 R cos theta_c = P`` and
    the contact at ``x = span/2`` give one equation for ``theta_c``,
    ``X(theta_c) sqrt(cos theta_c) = (span/2) sqrt(P/2B)``, ``X = lam x_c``, solved by
    brentq on the branch continuous from ``P = 0`` (``theta_c < 38.30`` degrees). Its
    left side is largest at ``theta_c = 38.30`` degrees: no equilibrium exists for
    ``P > max_load = 6.6718 B / span^2`` (the rod is pushed through).
    ``method = "solve_bvp"``: the half rod by collocation with ``s_c`` and ``n_x`` as
    unknown parameters (tol 1e-10), an independent cross-check.

    Parameters
    ----------
    P : float
        Central load [N], ``0 <= P < max_load``.
    span : float
        Distance between the rollers [m].
    L : float
        Rod length [m]; must exceed ``2 s_c`` (else the rod slides off the rollers).
    B : float
        Bending stiffness [N m^2].
    method : {"elliptic", "solve_bvp"}

    Returns
    -------
    ThreePointBending
        ``reactions``: ``"left_roller"`` ``R (sin theta_c, cos theta_c, 0)`` and
        ``"right_roller"`` ``R (-sin theta_c, cos theta_c, 0)`` (on the rod, moments zero
        about the contact points); ``load_work = P delta``; ``supports = ("free", "free")``
        (the rod's ends); ``tip`` is the right end. Source: Conway 1947; Ohtsuki 1986.
    """
    P, span = check_finite("P", P), check_positive("span", span)
    L, B = check_positive("L", L), check_positive("B", B)
    max_load = 2.0 * B * (PHI_MAX / (0.5 * span)) ** 2
    if not 0.0 <= P < max_load:
        raise ValueError(f"P must lie in [0, max_load) = [0, {max_load!r}) (6.6718 B/span^2: beyond "
                         f"it the rod is pushed through the rollers), got {P!r}")
    if P == 0.0:
        theta_c, R, s_c = 0.0, 0.0, 0.5 * span
        half = InflectionalElastica(0.0, 1.0, 0.0, 0.0, 0.0, 1.0, B)
        delta, half_bend = 0.0, 0.0
        h_angle, h_curv, h_pos = half.angle, half.curvature, half.position
    elif method == "elliptic":
        beta = 0.5 * span * math.sqrt(P / (2.0 * B))
        theta_c = brentq(lambda t: _tpb_phi(t) - beta, 0.0, THETA_MAX, xtol=1e-15,
                         rtol=4 * np.finfo(float).eps, maxiter=200)
        R = P / (2.0 * math.cos(theta_c))
        lam = math.sqrt(R / B)
        S, X, Y, dG = _tpb_half(theta_c)
        s_c, delta, half_bend = S / lam, Y / lam, B * lam * dG
        c2 = 2.0 * math.sin(0.25 * math.pi - 0.5 * theta_c) ** 2
        phi0 = math.atan2(math.sqrt(c2), math.sqrt(math.sin(theta_c)))
        half = InflectionalElastica(0.5, 0.5, lam, float(ellip_f(phi0, 0.5)), theta_c - 0.5 * math.pi, 1.0, B)
        h_angle, h_curv, h_pos = half.angle, half.curvature, half.position
    elif method == "solve_bvp":
        states, s_c, nx, theta_c = _tpb_bvp(P, span, B)
        R = P / (2.0 * math.cos(theta_c))
        delta = float(states(np.array([s_c]))[1, 0])
        g, w = np.polynomial.legendre.leggauss(8)
        edges = np.linspace(0.0, s_c, 65)
        sg = np.concatenate([0.5 * (q - p) * (g + 1.0) + p for p, q in zip(edges[:-1], edges[1:])])
        half_bend = float(np.tile(0.5 * (edges[1] - edges[0]) * w, 64) @ (0.5 * states(sg)[3] ** 2)) / B
        h_angle = lambda sig: states(sig)[2]  # noqa: E731
        h_curv = lambda sig: states(sig)[3] / B  # noqa: E731
        h_pos = lambda sig: states(sig)[0:2].T  # noqa: E731
    else:
        raise ValueError(f"method must be 'elliptic' or 'solve_bvp', got {method!r}")
    if not 2.0 * s_c < L:
        raise ValueError(f"the rod (L = {L!r}) is too short: it slides off the rollers, which need "
                         f"L > 2 s_c = {2.0 * s_c!r}")
    return _assemble_tpb(P, span, L, B, theta_c, R, s_c, delta, half_bend, h_angle, h_curv, h_pos,
                         max_load, "elliptic" if method != "solve_bvp" else "solve_bvp")


def _assemble_tpb(P, span, L, B, theta_c, R, s_c, delta, half_bend, h_angle, h_curv, h_pos,
                  max_load, method) -> ThreePointBending:
    """The whole rod from its right half (mirror image ``x -> -x`` for the left)."""
    mid = 0.5 * L
    centre = np.array([0.0, -delta])
    roller = np.array([0.5 * span, 0.0])
    t_c = np.array([math.cos(theta_c), math.sin(theta_c)])
    n_half = R * np.array([-math.sin(theta_c), math.cos(theta_c)])

    def right(sig: Array) -> tuple[Array, Array, Array, Array]:
        """Angle, curvature, position, force at ``sigma = s - L/2 >= 0``."""
        inner = sig <= s_c
        th, k = np.full(len(sig), theta_c), np.zeros(len(sig))
        u = roller + np.outer(sig - s_c, t_c)
        n = np.zeros((len(sig), 2))
        if np.any(inner):
            si = sig[inner]
            th[inner], k[inner] = h_angle(si), h_curv(si)
            u[inner] = centre + h_pos(si)
            n[inner] = n_half
        return th, k, u, n

    def evaluate(s: Array, what: int) -> Array:
        sig = np.abs(s - mid)
        vals = right(sig)[what]
        left = s < mid
        if what == 0:  # angle: theta(s) = -theta(L - s)
            return np.where(left, -vals, vals)
        if what == 1:  # curvature is symmetric
            return vals
        flip = np.array([-1.0, 1.0])
        if what == 2:
            return np.where(left[:, None], vals * flip, vals)
        # n(s) = -M n(L - s); at the jumps (contacts, load) the value just after s, as
        # solve_planar_bvp reports it at a point load
        vals = np.where(left[:, None], -vals * flip, vals)
        return np.where(((s - mid) >= s_c)[:, None], 0.0, vals)

    sin_c, cos_c = math.sin(theta_c), math.cos(theta_c)
    tip = roller + (mid - s_c) * t_c
    bend = 2.0 * half_bend
    work = P * delta
    return ThreePointBending(
        L=L, B=B, energy=bend - work, bending_energy=bend, load_work=work,
        tip=frozen([tip[0], tip[1], 0.0]), tip_angle=theta_c,
        reactions=make_reactions(left_roller=(R * np.array([sin_c, cos_c]), [0.0, 0.0, 0.0]),
                                 right_roller=(R * np.array([-sin_c, cos_c]), [0.0, 0.0, 0.0])),
        supports=("free", "free"), source=TPB_SOURCE, method=method,
        _angle=lambda s: evaluate(s, 0), _curvature=lambda s: evaluate(s, 1),
        _position=lambda s: evaluate(s, 2), _force=lambda s: evaluate(s, 3),
        load=P, span=span, deflection=delta, contact_arclength=s_c,
        contact_arclengths=(mid - s_c, mid + s_c), contact_angle=theta_c, contact_force=R,
        overhang=mid - s_c, max_load=max_load, linear_deflection=P * span**3 / (48.0 * B),
    )
