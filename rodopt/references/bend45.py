"""The 45-degree bend of Bathe & Bolourchi (1979): a curved cantilever under an
out-of-plane tip load, the classic benchmark of geometrically exact 3D beams.

Set-up (the standard one): the natural shape is a 45-degree circular arc of radius
``R = 100`` in the xy-plane, starting at the origin with tangent +x and curving towards
+y (centre ``(0, R, 0)``), clamped at the origin, free at the tip (natural tip
``R (sin 45, 1 - cos 45, 0) = (70.711, 29.289, 0)``) where a dead force ``P e_z`` acts.
Square section ``a x a`` (``a = 1``), ``E = 1e7``, ``nu = 0`` (``G = E / 2``):
``B2 = B3 = E a^4 / 12``, ``C = G J``. The material frame is ``d2 = `` the inward
principal normal, ``d3 = e_z``, so ``t' = kappa3 d2`` gives the natural strains
``kappa3^ = 1 / R``, ``kappa2^ = tau^ = 0``.

Solved as an inextensible, unshearable Kirchhoff rod by :func:`solve_kirchhoff3d`
(solve_bvp, tol 1e-10; an independent world-frame shooting agrees to 5e-12). The
published values come from extensible, shearable finite elements (``EA = 1e7``,
``k G A = 4.17e6``): a Simo–Reissner shooting with those stiffnesses moves our P = 600,
J = 1/6 tip by (-0.001, -0.0004, +0.007) only, far below the spread of the published
values (~ 0.1-0.2 per component, i.e. their discretisation errors).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

from ._results import Array, check_finite, check_positive, frozen
from .kirchhoff3d import Rod3DSolution, SpatialFreeEnd, rod_fields, solve_kirchhoff3d

__all__ = ["BEND45_PUBLISHED", "Bend45", "bend45", "bend45_linear_deflection"]

SOURCE = ("Bathe & Bolourchi 1979 (Int. J. Numer. Meth. Eng. 14, 961), the 45-degree bend; "
          "Simo & Vu-Quoc 1986 (Comput. Meth. Appl. Mech. Eng. 58, 79); Kirchhoff rod by solve_bvp")

#: Published tip positions ``(x, y, z)`` in this module's axes (the papers list the
#: coordinate that starts at 29.29 first, or give displacements) — APPROXIMATE, finite
#: elements with few elements, 3 to 4 figures:
#:
#: * Simo & Vu-Quoc 1986: quoted from memory of their table, NOT re-checked against the paper;
#: * Bathe & Bolourchi 1979: tip displacement ``(-13.4, -23.5, 53.4)`` at P = 600 (in the
#:   order y, x, z of this module's axes) as reproduced in the documentation of NREL's
#:   Kynema and of GXBeam;
#: * Wang et al. 2015 (BeamDyn, NREL/CP-5000-63165): displacement ``(-13.5, -23.7, 53.4)``
#:   (same order), as reproduced in the Kynema documentation.
#:
#: These benchmark runs use ``J = 1/6`` (the polar moment; GXBeam's example takes
#: ``J = Iyy + Izz``, Kynema's ``GJ = 8.333e5``), not the Saint-Venant 0.1406; our
#: J = 1/6 tips agree with all three to 0.05 .. 0.22 per component.
BEND45_PUBLISHED: Mapping[str, Mapping[float, tuple[float, float, float]]] = MappingProxyType({
    "Simo & Vu-Quoc 1986": MappingProxyType({
        300.0: (58.84, 22.33, 40.08),
        450.0: (52.32, 18.62, 48.39),
        600.0: (47.23, 15.79, 53.37),
    }),
    "Bathe & Bolourchi 1979": MappingProxyType({
        600.0: (47.21, 15.89, 53.4),
    }),
    "Wang et al. 2015 (BeamDyn)": MappingProxyType({
        600.0: (47.01, 15.79, 53.4),
    }),
})

SAINT_VENANT_SQUARE = 0.1406  # J / a^4 for a square (Timoshenko & Goodier: 0.1406; series 0.140577)


def bend45_linear_deflection(P: float, R: float = 100.0, B: float = 1e7 / 12, C: float = 0.5e7 * 0.1406,
                             angle: float = math.pi / 4) -> float:
    """Small-load tip deflection ``delta_z`` of a circular-arc cantilever under an
    out-of-plane tip force ``P`` (Castigliano).

    At the angle ``phi`` measured from the tip, the tip force ``P e_z`` gives the bending
    moment ``P R sin(phi)`` (about the in-plane normal) and the torque
    ``P R (1 - cos(phi))``; ``U = int (M_b^2 / 2B + T^2 / 2C) R dphi`` and
    ``delta = dU/dP`` give

        delta_z = P R^3 [ (a/2 - sin(2a)/4) / B + (3a/2 - 2 sin(a) + sin(2a)/4) / C ],

    ``a`` the arc's angle (pi/4 here). Exact for the linearised inextensible rod.
    Source: Castigliano's theorem; e.g. Timoshenko, Strength of Materials I, §§ on
    curved bars loaded perpendicular to their plane; Roark's Formulas, table of
    out-of-plane loaded curved beams.
    """
    P = check_finite("P", P)
    R, B, C = check_positive("R", R), check_positive("B", B), check_positive("C", C)
    a = check_positive("angle", angle)
    return P * R**3 * ((a / 2 - math.sin(2 * a) / 4) / B
                       + (1.5 * a - 2 * math.sin(a) + math.sin(2 * a) / 4) / C)


@dataclass(frozen=True, kw_only=True)
class Bend45(Rod3DSolution):
    """The 45-degree bend; the fields of :class:`Rod3DSolution` and:

    Attributes
    ----------
    load : float
        ``P`` [N] (the dead tip force is ``P e_z``).
    radius : float
        ``R`` [m].
    torsion_constant : float
        ``J`` [m^4] (``C = G J``).
    displacement : ndarray, shape (3,)
        ``tip - natural tip`` [m].
    linear_deflection : float
        Castigliano's small-load ``delta_z`` (:func:`bend45_linear_deflection`) [m].
    published : mapping
        ``{source: (x, y, z)}`` of the approximate published tips at this load (empty
        unless ``P`` is 300, 450 or 600 with the default geometry).
    """

    load: float
    radius: float
    torsion_constant: float
    displacement: Array
    linear_deflection: float
    published: Mapping[str, tuple[float, float, float]]


def bend45(P: float = 600.0, R: float = 100.0, E: float = 1e7, nu: float = 0.0, a: float = 1.0,
           J: float | None = None, tol: float = 1e-10) -> Bend45:
    """Tip of the 45-degree bend under the dead out-of-plane tip force ``P e_z``.

    Parameters
    ----------
    P : float
        Tip load [N] (the benchmark: 300, 450, 600; any sign).
    R : float
        Radius of the natural arc [m] (length ``L = pi R / 4``).
    E, nu : float
        Young's modulus [Pa] and Poisson's ratio (``G = E / (2 (1 + nu))``).
    a : float
        Side of the square section [m] (``B2 = B3 = E a^4 / 12``).
    J : float, optional
        Torsion constant [m^4]; default the Saint-Venant value of the square,
        ``0.1406 a^4``. ``J = a^4 / 6`` (the polar moment) is what the published
        solutions appear to use.
    tol : float
        solve_bvp tolerance.

    Returns
    -------
    Bend45
        With ``tip``, ``displacement``, shapes, frames, energies, the clamp reaction
        ``(-P e_z, -(tip x P e_z))`` and ``published`` values for comparison.

    Published tips (approximate, see :data:`BEND45_PUBLISHED`; this module's axes):
    Simo & Vu-Quoc 1986 (from memory, not re-checked): ``P = 300: (58.84, 22.33, 40.08)``,
    ``450: (52.32, 18.62, 48.39)``, ``600: (47.23, 15.79, 53.37)``; Bathe & Bolourchi 1979,
    ``P = 600: (47.21, 15.89, 53.4)``; BeamDyn (Wang et al. 2015) ``(47.01, 15.79, 53.4)``.
    This Kirchhoff solution at ``P = 600``: ``J = 1/6``: ``(47.1513, 15.6851, 53.4686)``;
    ``J = 0.1406``: ``(46.8930, 15.5582, 53.6010)`` (the torsion constant moves the tip by ~0.3).
    Source: Bathe & Bolourchi 1979; Simo & Vu-Quoc 1986.
    """
    P = check_finite("P", P)
    R, E, a = check_positive("R", R), check_positive("E", E), check_positive("a", a)
    nu = check_finite("nu", nu)
    if not -1.0 < nu <= 0.5:
        raise ValueError(f"nu must lie in (-1, 0.5], got {nu!r}")
    J = SAINT_VENANT_SQUARE * a**4 if J is None else check_positive("J", J)
    B = E * a**4 / 12.0
    C = E / (2.0 * (1.0 + nu)) * J
    L = math.pi * R / 4.0
    sol = solve_kirchhoff3d(SpatialFreeEnd(force=(0.0, 0.0, P)), L, B, B, C, kappa3=1.0 / R, tol=tol,
                            load_steps=1 + int(abs(P) * R**2 / B > 5.0))
    natural_tip = np.array([R * math.sin(math.pi / 4), R * (1 - math.cos(math.pi / 4)), 0.0])
    default = R == 100.0 and E == 1e7 and nu == 0.0 and a == 1.0
    published = {src: vals[P] for src, vals in BEND45_PUBLISHED.items() if default and P in vals}
    return Bend45(**{**rod_fields(sol), "source": SOURCE}, load=P, radius=R, torsion_constant=J,
                  displacement=frozen(sol.tip - natural_tip),
                  linear_deflection=bend45_linear_deflection(P, R, B, C),
                  published=MappingProxyType(published))
