"""Continuum reference solutions for inextensible Kirchhoff rods (independent of rodopt's solver).

Closed forms (elliptic integrals via Carlson forms, circular arcs, helices, twisted rods)
and ``scipy.integrate.solve_bvp`` / shooting solutions of the Kirchhoff equations, each
citing its source. Energies are ``1/2 int (B |u''|^2 + C theta'^2) ds - (work of dead
loads)``; reactions are the force and moment *exerted by each support on the rod*, the
moment taken about the support point.

Planar (xy-plane, tangent angle from +x, start clamp at the origin along +x):
:func:`cantilever_tip_load`, :func:`cantilever_end_moment`, :func:`heavy_cantilever`,
:func:`euler_pinned`, :func:`euler_clamped`, :func:`euler_critical_load`,
:func:`planar_elastica`, :func:`clamped_s_curve`, :func:`clamped_loop`; generic
:func:`solve_planar_bvp` / :func:`shoot_planar` with :class:`ClampedEnd`, :class:`PinnedEnd`,
:class:`FreeEnd`. Spatial: :func:`greenhill`, :func:`helix`, :func:`michell_ring`.
"""

from ._elliptic import complete_e, complete_k, ellip_d, ellip_e, ellip_f, jacobi_amplitude
from ._results import PlanarSolution, SpatialSolution
from .bvp import ClampedEnd, FreeEnd, PinnedEnd, shoot_planar, solve_planar_bvp
from .cantilever import (
    EndMomentCantilever,
    HeavyCantilever,
    TipLoadCantilever,
    cantilever_end_moment,
    cantilever_tip_load,
    heavy_cantilever,
)
from .elastica import clamped_loop, clamped_s_curve, planar_elastica
from .euler import EulerStrut, euler_clamped, euler_critical_load, euler_pinned
from .twisted import (
    HelixRod,
    TwistedRing,
    TwistedRod,
    greenhill,
    greenhill_critical_twist,
    helix,
    michell_ring,
)

__all__ = [
    "ClampedEnd",
    "EndMomentCantilever",
    "EulerStrut",
    "FreeEnd",
    "HeavyCantilever",
    "HelixRod",
    "PinnedEnd",
    "PlanarSolution",
    "SpatialSolution",
    "TipLoadCantilever",
    "TwistedRing",
    "TwistedRod",
    "cantilever_end_moment",
    "cantilever_tip_load",
    "clamped_loop",
    "clamped_s_curve",
    "complete_e",
    "complete_k",
    "ellip_d",
    "ellip_e",
    "ellip_f",
    "euler_clamped",
    "euler_critical_load",
    "euler_pinned",
    "greenhill",
    "greenhill_critical_twist",
    "heavy_cantilever",
    "helix",
    "jacobi_amplitude",
    "michell_ring",
    "planar_elastica",
    "shoot_planar",
    "solve_planar_bvp",
]
