"""Planar elastica clamped at both ends: the general problem and two named cases.

Clamped at the origin with tangent angle ``start_angle``, clamped at ``end_position``
with tangent angle ``end_angle`` (absolute and continuous: a loop has ``end_angle = 2 pi``).
No closed form in general: ``solve_bvp`` at tol 1e-10 on the Kirchhoff equations with the
constant internal force as two unknown parameters (:mod:`.bvp`), cross-checked by
shooting. Source: Audoly & Pomeau 2010, *Elasticity and Geometry*, ch. 3; Love's
Treatise §263.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace

import numpy as np
from numpy.typing import ArrayLike

from ._results import Array, PlanarSolution, check_finite, check_positive
from .bvp import ClampedEnd, shoot_planar, solve_planar_bvp

__all__ = ["clamped_loop", "clamped_s_curve", "planar_elastica"]

SOURCE = "Audoly & Pomeau 2010, Elasticity and Geometry, ch. 3; Love's Treatise §263"


def _named_guess(name: str, end: Array, a: float, b: float, L: float) -> Callable[[Array], Array]:
    if name == "linear":
        return lambda s: a + (b - a) * s / L
    if name == "s-curve":
        # small-deflection (cubic) S: transverse offset h gives theta = 6 h/L x (1 - x)
        h = float(end @ np.array([-math.sin(a), math.cos(a)])) / L
        return lambda s: a + (b - a) * s / L + 6.0 * h * (s / L) * (1.0 - s / L)
    raise ValueError(f"guess must be a callable theta(s) or 'linear' or 's-curve', got {name!r}")


def planar_elastica(
    end_position: ArrayLike,
    end_angle: float,
    L: float = 1.0,
    B: float = 1.0,
    start_angle: float = 0.0,
    guess: str | Callable[[Array], Array] = "linear",
    force_guess: ArrayLike = (0.0, 0.0),
    method: str = "solve_bvp",
) -> PlanarSolution:
    """Planar elastica clamped at the origin and at ``end_position``.

    Parameters
    ----------
    end_position : array_like, shape (2,)
        Position [m] of the far clamp (the near clamp is at the origin).
    end_angle : float
        Tangent angle at ``s = L`` [rad], continuous from ``start_angle`` (not mod 2 pi).
    L, B : float
        Length [m], bending stiffness [N m^2].
    start_angle : float
        Tangent angle at the origin [rad].
    guess : {"linear", "s-curve"} or callable
        Initial ``theta(s)`` [rad]: linear between the clamp angles, the small-deflection
        S (cubic), or a callable; it selects the branch.
    force_guess : array_like, shape (2,)
        Guess of the constant internal force [N].
    method : {"solve_bvp", "shooting"}
        ``"shooting"`` takes its three start values from a coarse (tol 1e-4) solve_bvp
        and converges them by Newton shooting at rtol 1e-12 (the converged result is
        independent of the collocation).

    Returns
    -------
    PlanarSolution
        ``reactions`` at both clamps; ``stability_eigenvalue()`` tells minimum from saddle.
        Source: Audoly & Pomeau 2010, ch. 3.
    """
    end = np.asarray(end_position, dtype=float).ravel()
    if end.shape != (2,) or not np.all(np.isfinite(end)):
        raise ValueError(f"end_position must be a finite (x, y) pair, got {end_position!r}")
    a, b = check_finite("start_angle", start_angle), check_finite("end_angle", end_angle)
    L, B = check_positive("L", L), check_positive("B", B)
    if np.hypot(*end) > L * (1.0 + 1e-12):
        raise ValueError(f"end_position must lie within distance L = {L} of the origin, "
                         f"got distance {np.hypot(*end)}")
    theta = guess if callable(guess) else _named_guess(guess, end, a, b, L)
    start, stop = ClampedEnd((0.0, 0.0), a), ClampedEnd(tuple(end), b)
    if method == "solve_bvp":
        sol = solve_planar_bvp(start, stop, L, B, theta_guess=theta, force_guess=force_guess)
    elif method == "shooting":
        rough = solve_planar_bvp(start, stop, L, B, theta_guess=theta,
                                 force_guess=force_guess, tol=1e-4)
        z = (rough.B * rough.curvature([0.0])[0], *rough.internal_force([0.0])[0, :2])
        sol = shoot_planar(start, stop, z, L, B)
    else:
        raise ValueError(f"method must be 'solve_bvp' or 'shooting', got {method!r}")
    return replace(sol, source=SOURCE)


def clamped_s_curve(L: float = 1.0, B: float = 1.0, method: str = "solve_bvp") -> PlanarSolution:
    """S-shaped elastica between parallel clamps: origin (angle 0) to ``(0.8 L, 0.5 L)`` (angle 0).

    The point-symmetric S, under compression ``n ~ (-27.7, -14.6) B/L^2``; it is a strict
    in-plane minimum (``stability_eigenvalue() ~ +9.09 B/L^2``). The data are chosen so:
    more compressed S's between parallel clamps, e.g. to ``(0.6, 0.35) L`` or
    ``(L/2, L/2)``, are saddles (negative eigenvalue) whose minima are an asymmetric
    mirror pair, not a unique reference. Source: Audoly & Pomeau 2010, ch. 3.
    """
    L = check_positive("L", L)
    sol = planar_elastica((0.8 * L, 0.5 * L), 0.0, L, B, guess="s-curve", method=method)
    return replace(sol, source=SOURCE + "; clamped S-curve, in-plane minimum")


def clamped_loop(L: float = 1.0, B: float = 1.0, method: str = "solve_bvp") -> PlanarSolution:
    """A closed-up loop: clamps at the origin (angle 0) and ``(-0.1 L, 0)`` (angle ``2 pi``).

    The tangent turns once (``end_angle = 2 pi``; a discretisation must carry the
    cumulative angle, a frame fixed mod 2 pi would see a straight rod). The end sits
    0.1 L behind the start pointing at it, so the loop does not cross itself (with the
    end at ``(+0.1 L, 0)`` it would); compressive force ``n ~ (-8.016, 0) B/L^2``,
    in-plane stable (``stability_eigenvalue() ~ +40.6 B/L^2``). Out-of-plane stability
    is not assessed (planar problem). Source: Audoly & Pomeau 2010, ch. 3.
    """
    L = check_positive("L", L)
    sol = planar_elastica((-0.1 * L, 0.0), 2.0 * math.pi, L, B, guess="linear", method=method)
    return replace(sol, source=SOURCE + "; clamped loop (one full turn), in-plane minimum")
