"""A simply supported rod under a point load: the pin–roller beam.

:func:`simply_supported_point_load`: pin at the origin, the other end on a frictionless
horizontal guide (a roller on the x axis), a dead point load ``(0, -P)`` at arc length
``at L``. The load and the reactions are vertical, so ``n_x = 0`` and each side of the
load is a cantilever clamped at the load point under a vertical end force: the closed
form joins two of Bisshopp & Drucker's / Love's cantilevers (:func:`cantilever_tip_load`)
at a common load-point angle (Frisch-Fay, *Flexible Bars*, 1962).  Three-point bending
on sliding rollers is :mod:`rodopt.references.three_point`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np
from scipy.optimize import root

from ._continuation import follow
from ._extended import ExtendedPlanarSolution, extended_fields
from ._results import Array, PlanarSolution, check_finite, check_positive, frozen, make_reactions
from .bvp import PinnedEnd, PointLoad, SlidingEnd, shoot_planar, solve_planar_bvp
from .cantilever import cantilever_tip_load

__all__ = ["SimplySupportedBeam", "simply_supported_point_load"]

SS_SOURCE = (
    "Large-deflection simply supported beam, one end on a horizontal roller (Frisch-Fay 1962, "
    "Flexible Bars; each side a Bisshopp & Drucker 1945 cantilever clamped at the load point)"
)
def _rot(phi: float) -> Array:
    c, s = math.cos(phi), math.sin(phi)
    return np.array([[c, -s], [s, c]])


@dataclass(frozen=True, kw_only=True)
class SimplySupportedBeam(ExtendedPlanarSolution):
    """Pin–roller beam under a point load; :class:`ExtendedPlanarSolution` and:

    Attributes
    ----------
    load : float
        ``P`` [N] (the dead load is ``(0, -P)``).
    at : float
        Load position ``s / L``.
    load_point : ndarray, shape (3,)
        Deformed position of the loaded point [m].
    deflection : float
        ``-y`` of the loaded point [m] (the supports stay on the x axis).
    span : float
        Deformed distance between the supports ``x(L)`` [m].
    roller_travel : float
        ``L - x(L)`` [m].
    linear_deflection : float
        Euler–Bernoulli load-point deflection ``P a^2 b^2 / (3 B L)``, ``a = at L``,
        ``b = L - a`` [m].
    """

    load: float
    at: float
    load_point: Array
    deflection: float
    span: float
    roller_travel: float
    linear_deflection: float


def _side(R: float, length: float, clamp_angle: float, B: float) -> PlanarSolution:
    """Cantilever of ``length`` clamped along ``clamp_angle`` under the vertical end force (0, R)."""
    if R >= 0.0:
        return cantilever_tip_load(R * length**2 / B, math.pi / 2 - clamp_angle, length, B)
    return cantilever_tip_load(-R * length**2 / B, -math.pi / 2 - clamp_angle, length, B)


def _ss_elliptic(P: float, a: float, b: float, B: float):
    """Load-point angle and left reaction of the pin–roller beam by joining two cantilevers."""
    L = a + b

    def residual(z: Array, P: float) -> Array:
        th, RA = z[0], z[1] * P
        ra = _rot(th + math.pi) @ _side(RA, a, th + math.pi, B).tip[:2]
        rb = _rot(th) @ _side(P - RA, b, th, B).tip[:2]
        # both supports at the same height; no net moment at the load point
        return np.array([(ra[1] - rb[1]) / L, (RA * ra[0] + (P - RA) * rb[0]) / (P * L)])

    # continuation from the linear beam (load-point slope, R_A = P b / L) in steps of
    # |P| L^2 / B <= 5: keeps the branch continuous from P = 0 (root would otherwise find
    # e.g. the mirror image with the roller at x < 0)
    n_steps = max(1, math.ceil(abs(P) * L**2 / B / 5.0))
    z = np.array([-P / n_steps * a * b * (b - a) / (3.0 * B * L), b / L])
    for j in range(1, n_steps + 1):
        p = P * j / n_steps
        sol = root(lambda z: residual(z, p), z, method="hybr", options={"xtol": 1e-14})
        if not (sol.success or np.max(np.abs(sol.fun)) < 1e-13):
            raise RuntimeError(f"the two-cantilever closed form did not converge: {sol.message}")
        z = sol.x
    return z[0], z[1] * P


def simply_supported_point_load(
    P: float, L: float = 1.0, B: float = 1.0, at: float = 0.5, method: str = "solve_bvp"
) -> SimplySupportedBeam:
    """Pin–roller beam under a dead point load ``(0, -P)`` at arc length ``at L``.

    Pin at the origin; the end ``s = L`` is pinned to a roller on the x axis (a
    frictionless horizontal guide: ``y(L) = 0``, no horizontal force, no moment); the rod
    starts straight along +x and sags towards -y for ``P > 0``. The reactions are vertical
    (``n_x = 0`` throughout): ``R_A + R_B = P``, ``R_A (x_P - 0) = R_B (x_B - x_P)``.

    Methods: ``"solve_bvp"`` (default): the extended :func:`solve_planar_bvp` with the load
    as an interior jump ``n(s+) = n(s-) - F`` (two stacked collocation segments, tol 1e-10);
    ``"shooting"``: Newton shooting on ``(theta(0), n(0))`` seeded by a coarse solve_bvp;
    ``"elliptic"``: the two sides as cantilevers clamped at the load point under their
    vertical reactions (:func:`cantilever_tip_load`, closed form), joined by ``root`` on the
    load-point angle and ``R_A`` (equal support heights, zero net moment at the load).

    Parameters
    ----------
    P : float
        Load [N] (any sign; ``P > 0`` pushes down).
    L, B : float
        Length [m], bending stiffness [N m^2].
    at : float
        Load position ``s / L`` in (0, 1).
    method : {"solve_bvp", "shooting", "elliptic"}

    Returns
    -------
    SimplySupportedBeam
        ``supports = ("pin", "roller")``; reactions ``start``: ``(0, R_A)``, ``end``:
        ``(0, R_B)``, no moments; ``load_work = -P y_P``. Source: Frisch-Fay 1962;
        Bisshopp & Drucker 1945.
    """
    P = check_finite("P", P)
    L, B = check_positive("L", L), check_positive("B", B)
    at = check_finite("at", at)
    if not 0.0 < at < 1.0:
        raise ValueError(f"at must lie in (0, 1), got {at!r}")
    a, b = at * L, (1.0 - at) * L
    load = PointLoad(a, (0.0, -P))
    extra = dict(load=P, at=at, linear_deflection=P * a**2 * b**2 / (3.0 * B * L))
    start, end = PinnedEnd(), SlidingEnd((0.0, 0.0), 0.0)
    if method in ("solve_bvp", "shooting"):
        # linear beam theory as the first guess: theta(x) = w'(x)
        def theta_lin(p: float) -> Callable[[Array], Array]:
            c = p / (6.0 * B * L)
            return lambda s: np.where(s <= a, -c * b * (L**2 - b**2 - 3.0 * s**2),
                                      c * a * (L**2 - a**2 - 3.0 * (L - s) ** 2))

        def step(p: float, guess: tuple) -> tuple:
            sol = solve_planar_bvp(start, end, L, B, theta_guess=guess[0], force_guess=guess[1], tol=1e-6,
                                   point_loads=[PointLoad(a, (0.0, -p))])
            return sol.angle, sol.internal_force([0.0])[0, :2]

        # continuation on the branch continuous from P = 0 (steps |P| L^2/B <= 10)
        p1 = math.copysign(min(abs(P), 5.0 * B / L**2), P)
        theta, force = follow(step, P, (theta_lin(p1), (0.0, -p1 * b / L)), L, first_step=5.0 * B / L**2,
                              max_step=10.0 * B / L**2)
        if method == "solve_bvp":
            sol = solve_planar_bvp(start, end, L, B, theta_guess=theta, force_guess=force,
                                   point_loads=[load])
        else:
            rough = solve_planar_bvp(start, end, L, B, theta_guess=theta, force_guess=force, tol=1e-4,
                                     point_loads=[load])
            z = (rough.angle([0.0])[0], *rough.internal_force([0.0])[0, :2])
            sol = shoot_planar(start, end, z, L, B, point_loads=[load])
        fields = extended_fields(sol)
        fields["source"] = SS_SOURCE
        up = sol.shape([a])[0]
        return SimplySupportedBeam(**fields, load_point=frozen(up), deflection=-float(up[1]),
                                   span=float(sol.tip[0]), roller_travel=L - float(sol.tip[0]), **extra)
    if method != "elliptic":
        raise ValueError(f"method must be 'solve_bvp', 'shooting' or 'elliptic', got {method!r}")
    th, RA = _ss_elliptic(P, a, b, B) if P != 0.0 else (0.0, 0.0)
    RB = P - RA
    left, right = _side(RA, a, th + math.pi, B), _side(RB, b, th, B)
    QA, QB = _rot(th + math.pi), _rot(th)
    up = -(QA @ left.tip[:2])  # the load point; pin A at the origin
    tipB = up + QB @ right.tip[:2]

    def split(s: Array) -> tuple[Array, Array]:
        return s <= a, s > a

    def position(s: Array) -> Array:
        out = np.empty((len(s), 2))
        lo, hi = split(s)
        out[lo] = up + left.shape(a - s[lo])[:, :2] @ QA.T
        out[hi] = up + right.shape(s[hi] - a)[:, :2] @ QB.T
        return out

    def angle(s: Array) -> Array:
        lo, hi = split(s)
        out = np.empty(len(s))
        out[lo] = th + left.angle(a - s[lo])
        out[hi] = th + right.angle(s[hi] - a)
        return out

    def curvature(s: Array) -> Array:
        lo, hi = split(s)
        out = np.empty(len(s))
        out[lo] = -left.curvature(a - s[lo])
        out[hi] = right.curvature(s[hi] - a)
        return out

    def force(s: Array) -> Array:
        return np.where((s < a)[:, None], [0.0, -RA], [0.0, RB])

    bend = left.bending_energy + right.bending_energy
    work = -P * float(up[1])
    return SimplySupportedBeam(
        L=L, B=B, energy=bend - work, bending_energy=bend, load_work=work,
        tip=frozen([tipB[0], 0.0, 0.0]), tip_angle=float(th + right.tip_angle),
        reactions=make_reactions(start=([0.0, RA], [0.0, 0.0, 0.0]), end=([0.0, RB], [0.0, 0.0, 0.0])),
        supports=("pin", "roller"), source=SS_SOURCE, method="elliptic",
        point_loads=((a, frozen([0.0, -P, 0.0]), frozen([0.0, 0.0, 0.0])),), end_guide=0.0,
        diagnostics=MappingProxyType({"load_point_angle": float(th)}),
        _angle=angle, _curvature=curvature, _position=position, _force=force,
        load_point=frozen([up[0], up[1], 0.0]), deflection=-float(up[1]), span=float(tipB[0]),
        roller_travel=L - float(tipB[0]), **extra,
    )
