"""Planar rings: pinched by two opposite point loads, and standing on a clamp under gravity.

Both rings (length ``L``, radius ``R = L / 2 pi`` unloaded) start at ``s = 0`` at their
lowest point, at the origin with tangent +x, and run counter-clockwise to ``s = L``
(``theta(L) = 2 pi``). They are symmetric about the vertical line ``x = 0``; the
references build the half ``0 <= s <= L/2`` and mirror it (``u(s) = (-x, y)(L - s)``,
``theta(s) = 2 pi - theta(L - s)``, ``n(s) = (n_x, -n_y)(L - s)``).

Natural curvature: a uniform ``kappa_hat`` (default ``2 pi / L``: a stress-free circular
ring; 0: a straight rod closed into a ring). In a closed planar ring a uniform
``kappa_hat`` does not change the equilibrium shapes (only ``theta''`` enters the balance
laws and the conditions fix angles, not moments): it shifts the moment by ``-B kappa_hat``
and the bending energy by ``-2 pi B kappa_hat + B kappa_hat^2 L / 2``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np
from scipy.optimize import brentq

from ._continuation import follow
from ._elliptic import complete_k, ellip_f
from ._extended import ExtendedPlanarSolution
from ._inflectional import InflectionalElastica
from ._noninflectional import NonInflectionalElastica
from ._results import Array, PlanarSolution, check_finite, check_positive, frozen, make_reactions
from .bvp import ClampedEnd, SlidingEnd, shoot_planar, solve_planar_bvp

__all__ = ["PINCHED_CONTACT_LOAD", "PINCHED_STABILITY_LIMIT", "RING_MAX_LOAD", "RING_STABILITY_LIMIT",
           "PinchedRing", "RingOnPoint", "pinched_ring", "ring_on_point"]

PINCHED_SOURCE = (
    "Ring pinched by diametral point loads: the elastica of a quarter ring under the constant force P/2 "
    "(Love's Treatise §263, pendulum analogy, rotating and oscillating branches); linear limit "
    "Timoshenko, Strength of Materials I (thin ring, diametral loads): (pi/4 - 2/pi) and (2/pi - 1/2) P R^3/B"
)
RING_POINT_SOURCE = (
    "Heavy ring clamped at its lowest point: planar Kirchhoff equations (Audoly & Pomeau 2010, ch. 3) "
    "on the symmetric half ring by solve_bvp at tol 1e-10, cross-checked by shooting; linear limit "
    "by Castigliano's theorem on the curved beam (Timoshenko, Strength of Materials I)"
)
PINCHED_STABILITY_LIMIT = 1.9464
"""``P R^2 / B`` where the pinched ring (clamped gauge) loses in-plane stability (Ritz with
48, 96, 160 modes: 1.946450, 1.946436, 1.946434)."""
PINCHED_CONTACT_LOAD = 8.0349
"""``P R^2 / B`` where the loaded points of the pinched ring meet (``D = 0``)."""
_SEPARATRIX = math.asinh(1.0)  # F(pi/4 | 1) = atanh(sin(pi/4)) = 0.8813735870195430
_K_HALF = complete_k(0.5)  # 1.8540746773013719


def _check_ring(L: float, B: float, kappa_hat: float | None) -> tuple[float, float, float, float]:
    L, B = check_positive("L", L), check_positive("B", B)
    kh = 2.0 * math.pi / L if kappa_hat is None else check_finite("kappa_hat", kappa_hat)
    return L, B, L / (2.0 * math.pi), kh


def _mirror_ring(L: float, B: float, kh: float, half_angle: Callable, half_curv: Callable,
                 half_pos: Callable, half_force: Callable, half_bend: float, work: float,
                 point_loads: tuple, source: str, method: str, diagnostics: dict, cls: type, **extra):
    """The whole ring from its half ``[0, L/2]`` (mirror image ``x -> -x`` for the rest)."""
    mid = 0.5 * L

    def pick(s: Array, f: Callable, flip: Callable) -> Array:
        s = np.asarray(s, dtype=float)
        left = s >= mid  # at s = L/2 the value just after it (as solve_planar_bvp at a point load)
        out = np.asarray(f(np.where(left, L - s, s)), dtype=float)
        return np.where(left.reshape((-1,) + (1,) * (out.ndim - 1)), flip(out), out)

    angle = lambda s: pick(s, half_angle, lambda v: 2.0 * math.pi - v)  # noqa: E731
    curvature = lambda s: pick(s, half_curv, lambda v: v)  # noqa: E731
    position = lambda s: pick(s, half_pos, lambda v: v * np.array([-1.0, 1.0]))  # noqa: E731
    force = lambda s: pick(s, half_force, lambda v: v * np.array([1.0, -1.0]))  # noqa: E731
    # bending energy 1/2 int B (theta' - kh)^2 from 1/2 int B theta'^2 (theta turns by 2 pi)
    bend = 2.0 * half_bend - 2.0 * math.pi * B * kh + 0.5 * B * kh**2 * L
    n0 = half_force(np.array([0.0]))[0]
    m0 = B * (float(half_curv(np.array([0.0]))[0]) - kh)
    return cls(
        L=L, B=B, energy=bend - work, bending_energy=bend, load_work=work,
        tip=frozen([0.0, 0.0, 0.0]), tip_angle=2.0 * math.pi,
        reactions=make_reactions(start=(-n0, [0.0, 0.0, -m0]), end=(n0 * [1.0, -1.0], [0.0, 0.0, m0])),
        supports=("clamp", "clamp"), source=source, method=method, diagnostics=MappingProxyType(diagnostics),
        point_loads=point_loads, _natural_curvature=lambda s: np.full(len(s), kh),
        _angle=angle, _curvature=curvature, _position=position, _force=force, **extra,
    )


# ---------------------------------------------------------------- pinched ring


@dataclass(frozen=True, kw_only=True)
class PinchedRing(ExtendedPlanarSolution):
    """A ring pinched by ``(0, +P)`` at its bottom and ``(0, -P)`` at its top; and:

    Attributes
    ----------
    load : float
        ``P`` [N] (> 0 pinches, < 0 pulls apart).
    radius : float
        ``R = L / 2 pi`` [m].
    loaded_diameter, transverse_diameter : float
        Deformed distance between the loaded points ``D = y(L/2)`` and between the side
        points ``W = x(L/4) - x(3L/4)`` [m].
    loaded_diameter_decrease, transverse_diameter_increase : float
        ``2R - D`` and ``W - 2R`` [m].
    linear_loaded_decrease, linear_transverse_increase : float
        Linear (small-load) values ``(pi/4 - 2/pi) P R^3 / B`` and
        ``(2/pi - 1/2) P R^3 / B`` [m].
    load_point_moment, side_moment : float
        Internal moments ``B (theta' - kappa_hat)`` at the loaded and at the side points [N m].
    branch : str
        The closed form's pendulum regime on the quarter ring: ``"rotating"``
        (``P R^2/B < 0.62967`` or pulling), ``"oscillating"`` (up to ``2.78641``; the
        curvature is still >= 0 everywhere, zero at the load points at ``2.78641``) or
        ``"dimpled"`` (curvature reversed near the load points); ``""`` for solve_bvp and
        shooting.
    modulus_m : float
        Elliptic parameter of the closed form (nan for solve_bvp).
    """

    load: float
    radius: float
    loaded_diameter: float
    transverse_diameter: float
    loaded_diameter_decrease: float
    transverse_diameter_increase: float
    linear_loaded_decrease: float
    linear_transverse_increase: float
    load_point_moment: float
    side_moment: float
    branch: str = ""
    modulus_m: float = math.nan


def _solve_m(g: Callable[[float, float], float]) -> tuple[float, float]:
    """``(m, mc)`` with ``g(m, mc) = 0``, ``g`` increasing in ``m`` on (0, 1) (log(mc) near 1)."""
    if g(0.9, 0.1) >= 0.0:
        m = brentq(lambda m: g(m, 1.0 - m), 0.0, 0.9, xtol=1e-300, rtol=4 * np.finfo(float).eps, maxiter=200)
        return m, 1.0 - m
    f = lambda x: g(1.0 - math.exp(x), math.exp(x))  # noqa: E731
    lo = math.log(1e-300)
    if f(lo) <= 0.0:
        raise ValueError("the load is too large for double-precision elliptic moduli")
    x = brentq(f, lo, math.log(0.1), xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=200)
    return 1.0 - math.exp(x), math.exp(x)


def _pinched_quarter(P: float, L: float, B: float):
    """Closed form of the quarter ring ``0 <= s <= L/4`` (bottom load point to side point).

    ``n = (0, -P/2)``: ``B theta'' = (P/2) cos theta``, ``theta(0) = 0``, ``theta(L/4) = pi/2``,
    a pendulum in ``gamma = theta - a0`` (``a0 = pi/2`` pinching, ``-pi/2`` pulling),
    ``lam = sqrt(|P| / 2B)``, ``Lambda = lam L / 4``. Pinching: rotating for
    ``Lambda < F(pi/4 | 1) = asinh 1`` (``sqrt(m) F(pi/4 | m) = Lambda``), oscillating with
    ``sin(gamma/2) = k sn(lam s + w0)``, ``k sn(w0) = -1/sqrt 2``, up to ``Lambda = K(1/2)``
    (``F(phi0 | m) = Lambda``, ``sin phi0 = 1/(k sqrt 2)``; zero curvature at the load
    points at ``K(1/2)``), dimpled beyond (``2 K - F(phi0) = Lambda``). Pulling: rotating,
    ``sqrt(m) (K - F(pi/4 | m)) = Lambda``.
    """
    lam = math.sqrt(abs(P) / (2.0 * B))
    Lam = 0.25 * lam * L
    if P < 0.0:
        m, mc = _solve_m(lambda m, mc: math.sqrt(m) * (complete_k(m, mc) - float(ellip_f(0.25 * math.pi, m, mc))) - Lam)
        mu = lam / math.sqrt(m)
        return NonInflectionalElastica(m, mc, mu, float(ellip_f(0.25 * math.pi, m, mc)), -0.5 * math.pi, B), "rotating"
    if Lam < _SEPARATRIX:
        def g(m: float, mc: float) -> float:
            return math.sqrt(m) * float(ellip_f(0.25 * math.pi, m, mc)) - Lam

        if g(1.0 - 2.0**-52, 2.0**-52) < 0.0:
            raise ValueError("P is within round-off of the separatrix load of the pinched ring")
        m = brentq(lambda m: g(m, 1.0 - m), 0.0, 1.0 - 2.0**-52, xtol=1e-300, rtol=4 * np.finfo(float).eps,
                   maxiter=200)
        mu = lam / math.sqrt(m)
        return NonInflectionalElastica(m, 1.0 - m, mu, -float(ellip_f(0.25 * math.pi, m, 1.0 - m)), 0.5 * math.pi,
                                       B), "rotating"

    def phi0(m: float, mc: float) -> float:  # sin phi0 = 1 / sqrt(2 m), written without 1 - m
        return math.atan2(1.0, math.sqrt(max(2.0 * m - 1.0, 0.0)))

    if Lam <= _K_HALF:  # oscillating: F(phi0 | m) decreases from K(1/2) at m = 1/2 to asinh 1 at m = 1
        def h(m: float, mc: float) -> float:
            return Lam - float(ellip_f(phi0(m, mc), m, mc))

        lo, hi = math.log(0.5), math.log(1e-300)  # in log(mc)
        x = brentq(lambda x: h(1.0 - math.exp(x), math.exp(x)), hi, lo, xtol=1e-15, rtol=4 * np.finfo(float).eps,
                   maxiter=200) if Lam < _K_HALF else lo
        m, mc = 1.0 - math.exp(x), math.exp(x)
        w0, branch = -float(ellip_f(phi0(m, mc), m, mc)), "oscillating"
    else:  # dimpled: 2 K - F(phi0) increases from K(1/2) to infinity
        def g2(m: float, mc: float) -> float:
            return 2.0 * complete_k(m, mc) - float(ellip_f(phi0(m, mc), m, mc)) - Lam

        x = brentq(lambda x: g2(1.0 - math.exp(x), math.exp(x)), math.log(1e-300), math.log(0.5), xtol=1e-15,
                   rtol=4 * np.finfo(float).eps, maxiter=200)
        m, mc = 1.0 - math.exp(x), math.exp(x)
        w0, branch = -(2.0 * complete_k(m, mc) - float(ellip_f(phi0(m, mc), m, mc))), "dimpled"
    return InflectionalElastica(m, mc, lam, w0, 0.5 * math.pi, 1.0, B), branch


def _pinched_guess(L: float) -> Callable[[Array], Array]:
    return lambda s: 2.0 * math.pi * s / L


def pinched_ring(
    P: float, L: float = 1.0, B: float = 1.0, kappa_hat: float | None = None, method: str = "elliptic"
) -> PinchedRing:
    """A ring pinched along its vertical diameter by two opposite dead point loads.

    Loads ``(0, +P)`` at the bottom point ``s = 0`` (at the origin, tangent +x) and
    ``(0, -P)`` at the top ``s = L/2``; ``P > 0`` pinches, ``P < 0`` pulls apart. The
    rigid motion is fixed by clamping the bottom point (position and tangent), which by
    symmetry carries no moment (``reactions``: the two sides of the clamp, ``(0, P/2)``
    each, moments opposite): the same equilibrium as the free ring under the
    self-equilibrated pair. (The free ring under a dead compressive pair is unstable to a
    rigid rotation; clamped it is a strict in-plane minimum, see ``stability_eigenvalue``.)

    Closed form (``method = "elliptic"``, Love's Treatise §263, pendulum analogy): by the
    two symmetries the internal force is ``(0, -P/2)`` on the right half and the quarter
    from the bottom to the side point solves ``B theta'' = (P/2) cos theta``,
    ``theta(0) = 0``, ``theta(L/4) = pi/2``: a pendulum, rotating for small loads,
    oscillating beyond ``P R^2 / B = 8 asinh(1)^2 / pi^2 = 0.62967``, dimpled (curvature
    reversed near the load points) beyond ``P R^2 / B = 8 K(1/2)^2 / pi^2 = 2.78641`` (see
    :func:`_pinched_quarter`); the rest by symmetry. ``method = "solve_bvp"``: the half
    ring (clamped bottom, top on the vertical line ``x = 0`` with tangent angle ``pi`` and
    the dead force ``(0, -P/2)``) by the extended :func:`solve_planar_bvp` at tol 1e-10,
    continuation in ``P``; ``"shooting"``: the same half ring by shooting.

    Stability (in-plane, in this clamped gauge): a strict minimum for
    ``P R^2 / B < 1.9464`` (:data:`PINCHED_STABILITY_LIMIT`); beyond, the top sways
    sideways (``stability_eigenvalue() < 0``; a minimiser leaves the symmetric shape unless
    the top is held on the vertical axis). Pulling (``P < 0``) stays stable. No contact is
    modelled: the loaded points meet (``D = 0``) at ``P R^2 / B = 8.0349``
    (:data:`PINCHED_CONTACT_LOAD`); the shapes beyond cross themselves.

    Parameters
    ----------
    P : float
        Load [N] (any sign).
    L, B : float
        Length (circumference) [m], bending stiffness [N m^2].
    kappa_hat : float, optional
        Uniform natural curvature [1/m]; default ``2 pi / L`` (stress-free ring). The
        shape does not depend on it (module doc).
    method : {"elliptic", "solve_bvp", "shooting"}

    Returns
    -------
    PinchedRing
        ``load_work = -P D``; ``point_loads`` holds the top load.
        Source: Love's Treatise §263; Timoshenko, Strength of Materials I (linear limit).
    """
    P = check_finite("P", P)
    L, B, R, kh = _check_ring(L, B, kappa_hat)
    extra = dict(load=P, radius=R, linear_loaded_decrease=(math.pi / 4 - 2 / math.pi) * P * R**3 / B,
                 linear_transverse_increase=(2 / math.pi - 0.5) * P * R**3 / B)
    n_half = np.array([0.0, -0.5 * P])
    top_load = ((0.5 * L, frozen([0.0, -P, 0.0]), frozen([0.0, 0.0, 0.0])),)
    if method == "elliptic":
        if P == 0.0:
            el = NonInflectionalElastica(0.0, 1.0, math.pi / L, -0.25 * math.pi, 0.5 * math.pi, B)
            branch, m_el = "rotating", 0.0
        else:
            el, branch = _pinched_quarter(P, L, B)
            m_el = el.m
        q = 0.25 * L
        side = el.position(np.array([q]))[0]

        def half_pos(s: Array) -> Array:
            s = np.asarray(s, dtype=float)
            up = s > q
            u = el.position(np.where(up, 0.5 * L - s, s))
            return np.where(up[:, None], u * [1.0, -1.0] + [0.0, 2.0 * side[1]], u)

        def half_angle(s: Array) -> Array:
            s = np.asarray(s, dtype=float)
            up = s > q
            th = el.angle(np.where(up, 0.5 * L - s, s))
            return np.where(up, math.pi - th, th)

        def half_curv(s: Array) -> Array:
            s = np.asarray(s, dtype=float)
            return el.curvature(np.where(s > q, 0.5 * L - s, s))

        half_bend = 2.0 * el.bending_energy(q)
        diag = {}
    elif method in ("solve_bvp", "shooting"):
        half = _pinched_half_bvp(P, L, B, kh, method)
        half_pos = lambda s: half.shape(s)[:, :2]  # noqa: E731
        half_angle, half_curv = half.angle, half.curvature
        half_bend = half.bending_energy + 2.0 * math.pi * B * kh * 0.5 - 0.25 * B * kh**2 * L  # 1/2 int B theta'^2
        branch, m_el, diag = "", math.nan, dict(half.diagnostics)
    else:
        raise ValueError(f"method must be 'elliptic', 'solve_bvp' or 'shooting', got {method!r}")
    D = 2.0 * float(half_pos(np.array([0.25 * L]))[0, 1])
    W = 2.0 * float(half_pos(np.array([0.25 * L]))[0, 0])
    k0, kq = float(half_curv(np.array([0.0]))[0]), float(half_curv(np.array([0.25 * L]))[0])
    return _mirror_ring(
        L, B, kh, half_angle, half_curv, half_pos, lambda s: np.tile(n_half, (len(s), 1)), half_bend, -P * D,
        top_load, PINCHED_SOURCE, method, diag, PinchedRing,
        loaded_diameter=D, transverse_diameter=W, loaded_diameter_decrease=2.0 * R - D,
        transverse_diameter_increase=W - 2.0 * R, load_point_moment=B * (k0 - kh), side_moment=B * (kq - kh),
        branch=branch, modulus_m=m_el, **extra,
    )


def _pinched_half_bvp(P: float, L: float, B: float, kh: float, method: str) -> PlanarSolution:
    """Half ring: clamp at the bottom, top sliding on ``x = 0`` at angle pi, dead force (0, -P/2)."""
    def step(p: float, guess: tuple) -> tuple:
        sol = solve_planar_bvp(ClampedEnd(), SlidingEnd((0.0, 0.0), 0.5 * math.pi, math.pi, -0.5 * p), 0.5 * L, B,
                               theta_guess=guess[0], force_guess=guess[1], tol=1e-6, kappa_hat=kh)
        return sol.angle, sol.internal_force([0.0])[0, :2]

    # continuation from the circle (steps P L^2 / B <= 25)
    theta, force = follow(step, P, (_pinched_guess(L), (0.0, -0.5 * P)), 0.5 * L, first_step=10.0 * B / L**2,
                          max_step=25.0 * B / L**2)
    end = SlidingEnd((0.0, 0.0), 0.5 * math.pi, math.pi, -0.5 * P)
    if method == "solve_bvp":
        return solve_planar_bvp(ClampedEnd(), end, 0.5 * L, B, theta_guess=theta, force_guess=force, kappa_hat=kh)
    rough = solve_planar_bvp(ClampedEnd(), end, 0.5 * L, B, theta_guess=theta, force_guess=force, tol=1e-4,
                             kappa_hat=kh)
    z = (-rough.reactions["start"]["moment"][2], *rough.internal_force([0.0])[0, :2])
    return shoot_planar(ClampedEnd(), end, z, 0.5 * L, B, kappa_hat=kh)


# ---------------------------------------------------------------- ring on a point


@dataclass(frozen=True, kw_only=True)
class RingOnPoint(ExtendedPlanarSolution):
    """A heavy ring clamped at its lowest point; :class:`ExtendedPlanarSolution` and:

    Attributes
    ----------
    weight : float
        ``q`` [N/m], the load per length ``(0, -q)``.
    radius : float
        ``R = L / 2 pi`` [m].
    top_deflection : float
        ``y(L/2) - 2R`` [m] (negative: the top sinks).
    side_displacement : ndarray, shape (3,)
        ``u(L/4) - (R, R, 0)`` [m], the displacement of the right side point.
    linear_top_deflection : float
        ``-(pi^2/4 - 2) q R^4 / B`` [m] (Castigliano, small q).
    linear_side_displacement : ndarray, shape (3,)
        ``((1 - pi/4), (pi/2 - 3 pi^2/16), 0) q R^4 / B`` [m].
    linear_clamp_moment : float
        Internal moment at ``s = 0+`` in linear theory, ``-3/2 q R^2`` [N m] (the start
        reaction moment is its negative).
    """

    weight: float
    radius: float
    top_deflection: float
    side_displacement: Array
    linear_top_deflection: float
    linear_side_displacement: Array
    linear_clamp_moment: float


RING_STABILITY_LIMIT = 0.59299
"""``q R^3 / B`` where the symmetric heavy ring loses in-plane stability (Ritz, 48 and 96
modes agree to 2e-6; the smallest eigenvalue of the second variation crosses zero)."""
RING_MAX_LOAD = 1.8
"""Largest ``q R^3 / B`` accepted by :func:`ring_on_point`: the top nears the clamp (it
reaches it at ``q R^3 / B ~ 1.866``, contact not modelled; just beyond, the continuation
jumps to a distant, self-crossing branch)."""


def ring_on_point(
    q: float, L: float = 1.0, B: float = 1.0, kappa_hat: float | None = None, method: str = "solve_bvp"
) -> RingOnPoint:
    """A ring clamped at its lowest point (tangent horizontal) under its own weight.

    The ring starts and ends at the clamp at the origin (``theta(0) = 0``,
    ``theta(L) = 2 pi``, i.e. a rod clamped at both ends at the same point) and carries the
    dead load ``(0, -q)`` per length. The symmetric equilibrium: the half ring ``[0, L/2]``
    from the clamp to the top, where by symmetry ``x = 0``, ``theta = pi`` and the vertical
    internal force vanishes (:class:`SlidingEnd` on the line ``x = 0``), by collocation at
    tol 1e-10 (``method = "solve_bvp"``, continuation in ``q`` in steps of
    ``q R^3 / B <= 0.25`` on the symmetric branch) or shooting (``"shooting"``, seeded by a coarse solve_bvp), then
    mirrored.

    Stability: the symmetric ring is a strict in-plane minimum only for
    ``q R^3 / B < 0.59299`` (:data:`RING_STABILITY_LIMIT`); beyond it sways sideways (the
    minima are a mirror pair of leaning shapes, not a unique reference) and
    ``stability_eigenvalue()`` is negative. Accepted up to ``q R^3 / B = 1.8``
    (:data:`RING_MAX_LOAD`): the top then nears the clamp (contact at 1.866, not modelled).
    Linear theory (small ``q``): top deflection
    ``-(pi^2/4 - 2) q R^4/B``, side point ``((1 - pi/4), (pi/2 - 3 pi^2/16)) q R^4/B``,
    clamp moment ``-3/2 q R^2`` (Castigliano on the curved beam with the top's symmetry
    conditions, redundants ``H = -q R/2``, ``M_top = -q R^2/2``).

    Parameters
    ----------
    q : float
        Weight per length [N/m]. ``q < 0`` pulls the ring up from its lowest point: turned
        by pi about the clamp (``u -> -u``) it is the ring hanging from its top under its
        weight ``|q|`` (accepted down to ``q R^3 / B = -1.8``).
    L, B : float
        Length (circumference) [m], bending stiffness [N m^2].
    kappa_hat : float, optional
        Uniform natural curvature; default ``2 pi / L`` (stress-free ring); the shape does
        not depend on it.
    method : {"solve_bvp", "shooting"}

    Returns
    -------
    RingOnPoint
        ``reactions``: the two sides of the clamp (``start`` at ``s = 0``, ``end`` at
        ``s = L``), together ``(0, q L)`` and no net moment; ``load_work = -q int y ds``.
        Source: Audoly & Pomeau 2010 ch. 3; Timoshenko, Strength of Materials I.
    """
    q = check_finite("q", q)
    L, B, R, kh = _check_ring(L, B, kappa_hat)
    if q * R**3 / B > RING_MAX_LOAD:
        raise ValueError(f"q R^3 / B must be <= {RING_MAX_LOAD} (the top nears the clamp; contact is not "
                         f"modelled), got {q * R**3 / B!r}")
    if q * R**3 / B < -RING_MAX_LOAD:
        raise ValueError(f"q R^3 / B must be >= {-RING_MAX_LOAD} (a ring pulled up from its lowest point, "
                         f"checked that far), got {q * R**3 / B!r}")
    if method not in ("solve_bvp", "shooting"):
        raise ValueError(f"method must be 'solve_bvp' or 'shooting', got {method!r}")
    qv = (0.0, -q)
    end = SlidingEnd((0.0, 0.0), 0.5 * math.pi, math.pi, 0.0)
    def step(w: float, guess: tuple) -> tuple:
        sol = solve_planar_bvp(ClampedEnd(), end, 0.5 * L, B, q=(0.0, -w), theta_guess=guess[0],
                               force_guess=guess[1], tol=1e-6, kappa_hat=kh)
        return sol.angle, sol.internal_force([0.0])[0, :2]

    # continuation from the circle (steps q R^3 / B <= 0.25)
    theta, force = follow(step, q, (_pinched_guess(L), (0.0, 0.5 * q * L)), 0.5 * L, first_step=0.1 * B / R**3,
                          max_step=0.25 * B / R**3)
    if method == "solve_bvp":
        half = solve_planar_bvp(ClampedEnd(), end, 0.5 * L, B, q=qv, theta_guess=theta, force_guess=force,
                                kappa_hat=kh)
    else:
        rough = solve_planar_bvp(ClampedEnd(), end, 0.5 * L, B, q=qv, theta_guess=theta, force_guess=force,
                                 tol=1e-4, kappa_hat=kh)
        z = (-rough.reactions["start"]["moment"][2], *rough.internal_force([0.0])[0, :2])
        half = shoot_planar(ClampedEnd(), end, z, 0.5 * L, B, q=qv, kappa_hat=kh)
    half_bend = half.bending_energy + math.pi * B * kh - 0.25 * B * kh**2 * L  # 1/2 int B theta'^2
    top = half.tip
    side = half.shape([0.25 * L])[0]
    c = q * R**4 / B
    return _mirror_ring(
        L, B, kh, half.angle, half.curvature, lambda s: half.shape(s)[:, :2],
        lambda s: half.internal_force(s)[:, :2], half_bend, 2.0 * half.load_work, (), RING_POINT_SOURCE, method,
        dict(half.diagnostics), RingOnPoint,
        weight=q, radius=R, top_deflection=float(top[1] - 2.0 * R),
        side_displacement=frozen(side - [R, R, 0.0]), linear_top_deflection=-(math.pi**2 / 4 - 2.0) * c,
        linear_side_displacement=frozen([(1.0 - math.pi / 4) * c, (math.pi / 2 - 3 * math.pi**2 / 16) * c, 0.0]),
        linear_clamp_moment=-1.5 * q * R**2,
    )
