"""Naturally curved (precurved) cantilevers: dead tip force, and end moment in closed form.

Clamped at the origin with tangent +x, free at ``s = L``; natural curvature ``kappa_hat``
(positive curls counter-clockwise), energy ``1/2 int B (theta' - kappa_hat)^2 ds`` minus
the work of the dead loads; moment ``m = B (theta' - kappa_hat)``. The equilibrium
equations are the planar Kirchhoff equations with ``theta' = kappa_hat + m / B``
(Antman, *Nonlinear Problems of Elasticity*, 2nd ed. 2005, ch. 4; Audoly & Pomeau 2010,
*Elasticity and Geometry*, ch. 3).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from ._continuation import follow
from ._extended import ExtendedPlanarSolution, extended_fields
from ._general_bvp import natural_curvature_of
from ._results import Array, check_finite, check_nonnegative, check_positive, frozen, make_reactions
from .bvp import ClampedEnd, FreeEnd, shoot_planar, solve_planar_bvp

__all__ = ["PrecurvedCantilever", "PrecurvedEndMoment", "precurved_cantilever", "precurved_end_moment"]

TIP_SOURCE = (
    "Planar Kirchhoff equations with natural curvature, theta' = kappa_hat + m/B (Antman 2005, "
    "Nonlinear Problems of Elasticity, ch. 4; Audoly & Pomeau 2010, ch. 3); solve_bvp at tol 1e-10, "
    "cross-checked by shooting; linear limit by the unit-load method on the natural shape"
)
_ALPHA_STEP = 5.0  # largest continuation step in alpha
END_MOMENT_SOURCE = (
    "Circular arc of curvature kappa_hat + M/B (Euler; Timoshenko & Gere, Theory of Elastic "
    "Stability): the moment is uniform, m = M"
)


@dataclass(frozen=True, kw_only=True)
class PrecurvedCantilever(ExtendedPlanarSolution):
    """Precurved cantilever under a dead tip force; :class:`ExtendedPlanarSolution` and:

    Attributes
    ----------
    alpha : float
        Load parameter ``P L^2 / B``.
    force : ndarray, shape (3,)
        The dead tip force ``P (cos angle, sin angle, 0)`` [N].
    natural_tip : ndarray, shape (3,)
        Tip ``u(L)`` of the unloaded natural shape [m].
    linear_tip_displacement : ndarray, shape (3,)
        Small-load (linear) tip displacement from the natural shape [m], by the unit-load
        method: ``(1/B) int_0^L m0(s) e_z x r(s) ds``, ``r = u0(L) - u0(s)``,
        ``m0 = (r x F) . e_z`` (error O(alpha^2)).
    """

    alpha: float
    force: Array
    natural_tip: Array
    linear_tip_displacement: Array


def _natural_shape(kappa: Callable[[Array], Array], L: float) -> Callable[[Array], Array]:
    """``(theta0, x0, y0)(s)`` of the unloaded rod, shape (3, n) (DOP853, rtol 1e-13)."""
    def rhs(s: float, y: Array) -> Array:
        return np.array([float(kappa(np.asarray(s))), math.cos(y[0]), math.sin(y[0])])

    ivp = solve_ivp(rhs, (0.0, L), [0.0, 0.0, 0.0], method="DOP853", rtol=1e-13, atol=1e-14 * L,
                    dense_output=True)
    return lambda s: ivp.sol(np.asarray(s, dtype=float))


def _linear_tip(natural: Callable[[Array], Array], F: Array, L: float, B: float) -> Array:
    """Unit-load (Castigliano) tip displacement of the natural shape under the tip force F."""
    g, w = np.polynomial.legendre.leggauss(24)
    edges = np.linspace(0.0, L, 17)
    s = np.concatenate([0.5 * (b - a) * (g + 1.0) + a for a, b in zip(edges[:-1], edges[1:])])
    w = np.tile(0.5 * (edges[1] - edges[0]) * w, len(edges) - 1)
    u = natural(s)[1:3]
    r = natural(np.array([L]))[1:3] - u
    m0 = r[0] * F[1] - r[1] * F[0]
    return np.array([-(w * m0) @ r[1], (w * m0) @ r[0]]) / B


def precurved_cantilever(
    kappa_hat: float | Callable[[Array], Array],
    alpha: float,
    angle: float = -90.0,
    L: float = 1.0,
    B: float = 1.0,
    method: str = "solve_bvp",
) -> PrecurvedCantilever:
    """Naturally curved cantilever under a dead tip force ``P = alpha B / L^2`` at ``angle`` DEGREES.

    Clamped at the origin along +x (the clamp holds the natural tangent there), free at
    ``s = L``. Natural curvature ``kappa_hat`` [1/m]: a number, or a vectorised callable
    ``kappa_hat(s)`` on ``[0, L]`` (positive curls counter-clockwise). Unloaded, the rod
    takes its natural shape ``theta0 = int kappa_hat``; the branch returned is the one
    continuous from it (continuation in ``alpha``, steps of at most 5, each accepted
    only if the angle moves by <= 0.5 rad).

    ``method = "solve_bvp"``: collocation of ``x' = cos theta``, ``y' = sin theta``,
    ``theta' = kappa_hat + m/B``, ``m' = n_x sin theta - n_y cos theta``, ``n = F``,
    with ``theta(0) = 0``, ``m(L) = 0`` at tol 1e-10. ``"shooting"``: Newton shooting on
    ``m(0)`` (DOP853, rtol 1e-12) seeded by a coarse (tol 1e-4) solve_bvp; the converged
    result does not depend on the seed. ``kappa_hat = 0`` is :func:`cantilever_tip_load`.

    Parameters
    ----------
    kappa_hat : float or callable
        Natural curvature [1/m].
    alpha : float
        Load parameter ``P L^2 / B`` >= 0.
    angle : float
        Direction of the force in degrees from +x (default -90: straight down). NB: in
        degrees, unlike :func:`cantilever_tip_load` (radians).
    L, B : float
        Length [m], bending stiffness [N m^2].
    method : {"solve_bvp", "shooting"}

    Returns
    -------
    PrecurvedCantilever
        Reactions: start force ``-F``, start moment ``-(u(L) x F)``;
        ``internal_moment = B (theta' - kappa_hat)``; ``bending_energy =
        1/2 int B (theta' - kappa_hat)^2``; ``energy = bending_energy - F . u(L)``.
        Source: Antman 2005 ch. 4; Audoly & Pomeau 2010 ch. 3.
    """
    alpha, angle = check_nonnegative("alpha", alpha), check_finite("angle", angle)
    L, B = check_positive("L", L), check_positive("B", B)
    if method not in ("solve_bvp", "shooting"):
        raise ValueError(f"method must be 'solve_bvp' or 'shooting', got {method!r}")
    kappa = natural_curvature_of(kappa_hat)
    a = math.radians(angle)
    direction = np.array([math.cos(a), math.sin(a)])
    F = alpha * B / L**2 * direction
    natural = _natural_shape(kappa, L)
    th0 = lambda s: natural(s)[0]  # noqa: E731
    start = ClampedEnd()

    def step(al: float, guess: tuple) -> tuple:
        f = al * B / L**2 * direction
        sol = solve_planar_bvp(start, FreeEnd(force=f), L, B, theta_guess=guess[0], force_guess=f, tol=1e-6,
                               kappa_hat=kappa)
        return sol.angle, None

    # continuation from the natural shape (alpha = 0) on one branch (steps <= 5, see _continuation)
    theta, _ = follow(step, alpha, (th0, None), L, first_step=1.0, max_step=_ALPHA_STEP)
    nguess = F
    end = FreeEnd(force=F)
    if method == "solve_bvp":
        sol = solve_planar_bvp(start, end, L, B, theta_guess=theta, force_guess=nguess, kappa_hat=kappa)
    else:
        rough = solve_planar_bvp(start, end, L, B, theta_guess=theta, force_guess=nguess, tol=1e-4,
                                 kappa_hat=kappa)
        z = (-rough.reactions["start"]["moment"][2], *F)
        sol = shoot_planar(start, end, z, L, B, kappa_hat=kappa)
    fields = extended_fields(sol)
    fields["source"] = TIP_SOURCE
    tip0 = natural(np.array([L]))[1:3, 0]
    return PrecurvedCantilever(**fields, alpha=alpha, force=frozen([F[0], F[1], 0.0]),
                               natural_tip=frozen([tip0[0], tip0[1], 0.0]),
                               linear_tip_displacement=frozen([*_linear_tip(natural, F, L, B), 0.0]))


@dataclass(frozen=True, kw_only=True)
class PrecurvedEndMoment(ExtendedPlanarSolution):
    """Precurved cantilever under a dead end moment; :class:`ExtendedPlanarSolution` and:

    Attributes
    ----------
    moment : ndarray, shape (3,)
        The dead end moment ``(0, 0, M)`` [N m].
    kappa_hat_value : float
        The (uniform) natural curvature [1/m].
    curvature_value : float
        ``kappa = kappa_hat + M / B`` [1/m].
    """

    moment: Array
    kappa_hat_value: float
    curvature_value: float


def precurved_end_moment(kappa_hat: float, M: float, L: float = 1.0, B: float = 1.0) -> PrecurvedEndMoment:
    """Cantilever of uniform natural curvature ``kappa_hat`` under a dead end moment ``M``.

    Clamped at the origin along +x, free at ``s = L``; the moment ``m = M`` is uniform, so
    the rod is a circular arc of curvature ``kappa = kappa_hat + M/B``:
    ``theta = kappa s``, ``u = (sin(kappa s), 1 - cos(kappa s)) / kappa``;
    ``bending_energy = M^2 L / 2B``, ``load_work = M kappa L``,
    ``energy = -M^2 L / 2B - M kappa_hat L``. Reactions: start moment ``-M``, no force.
    Source: Euler; Timoshenko & Gere.

    Parameters
    ----------
    kappa_hat : float
        Uniform natural curvature [1/m] (any sign).
    M : float
        Dead end moment about +z [N m] (any sign).
    L, B : float
        Length [m], bending stiffness [N m^2].
    """
    kh, M = check_finite("kappa_hat", kappa_hat), check_finite("M", M)
    L, B = check_positive("L", L), check_positive("B", B)
    kappa = kh + M / B

    def position(s: Array) -> Array:
        h = 0.5 * kappa * s
        sinc = np.sinc(h / np.pi)  # sin(h)/h, exact at h = 0
        return np.column_stack([s * np.sinc(2.0 * h / np.pi), s * h * sinc**2])

    tip = position(np.array([L]))[0]
    bend = 0.5 * M**2 * L / B
    work = M * kappa * L
    return PrecurvedEndMoment(
        L=L, B=B, energy=bend - work, bending_energy=bend, load_work=work,
        tip=frozen([tip[0], tip[1], 0.0]), tip_angle=kappa * L,
        reactions=make_reactions(start=([0.0, 0.0], [0.0, 0.0, -M])), supports=("clamp", "free"),
        source=END_MOMENT_SOURCE, method="circular arc",
        moment=frozen([0.0, 0.0, M]), kappa_hat_value=kh, curvature_value=kappa,
        _natural_curvature=lambda s: np.full(len(s), kh),
        _angle=lambda s: kappa * s, _curvature=lambda s: np.full(len(s), kappa),
        _position=position, _force=lambda s: np.zeros((len(s), 2)),
    )
