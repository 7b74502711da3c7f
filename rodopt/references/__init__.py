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
:class:`FreeEnd`. Spatial: :func:`greenhill`, :func:`helix`, :func:`michell_ring`. Contact:
:func:`cantilever_on_floor`, :func:`lifted_heavy_rod`, :func:`tube_helix`,
:func:`uniform_ply`, :func:`plectoneme_plateau`.
"""

from ._elliptic import complete_e, complete_k, ellip_d, ellip_e, ellip_f, jacobi_amplitude
from ._extended import ExtendedPlanarSolution
from ._results import PlanarSolution, SpatialSolution
from .bend45 import BEND45_PUBLISHED, Bend45, bend45, bend45_linear_deflection
from .bvp import ClampedEnd, FreeEnd, PinnedEnd, PointLoad, SlidingEnd, shoot_planar, solve_planar_bvp
from .cantilever import (
    EndMomentCantilever,
    HeavyCantilever,
    TipLoadCantilever,
    cantilever_end_moment,
    cantilever_tip_load,
    heavy_cantilever,
)
from .columns import BuckledColumn, buckled_column
from .contact import CantileverOnFloor, LiftedHeavyRod, TubeHelix, cantilever_on_floor, lifted_heavy_rod, tube_helix
from .elastica import clamped_loop, clamped_s_curve, planar_elastica
from .euler import EulerStrut, euler_clamped, euler_critical_load, euler_pinned
from .helical3d import (
    EndMomentHelix,
    HelicalSpring,
    NaturalHelix,
    end_moment_helix,
    helical_spring,
    love_spring_deflection,
    natural_helix,
)
from .kirchhoff3d import Rod3DSolution, SpatialClamp, SpatialFreeEnd, SpatialGuidedEnd, solve_kirchhoff3d
from .ply import PlectonemePlateau, UniformPly, plectoneme_plateau, uniform_ply
from .precurved import PrecurvedCantilever, PrecurvedEndMoment, precurved_cantilever, precurved_end_moment
from .rings import PinchedRing, RingOnPoint, pinched_ring, ring_on_point
from .supported import SimplySupportedBeam, simply_supported_point_load
from .three_point import ThreePointBending, three_point_bending
from .torque import TwistedUnderTorque, critical_torque, torque_tension_condition, twisted_under_torque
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
    "BEND45_PUBLISHED",
    "Bend45",
    "BuckledColumn",
    "CantileverOnFloor",
    "ClampedEnd",
    "EndMomentCantilever",
    "EndMomentHelix",
    "EulerStrut",
    "ExtendedPlanarSolution",
    "FreeEnd",
    "HeavyCantilever",
    "HelicalSpring",
    "HelixRod",
    "LiftedHeavyRod",
    "NaturalHelix",
    "PinchedRing",
    "PinnedEnd",
    "PlectonemePlateau",
    "PlanarSolution",
    "PointLoad",
    "PrecurvedCantilever",
    "PrecurvedEndMoment",
    "RingOnPoint",
    "Rod3DSolution",
    "SimplySupportedBeam",
    "SlidingEnd",
    "SpatialClamp",
    "SpatialFreeEnd",
    "SpatialGuidedEnd",
    "SpatialSolution",
    "ThreePointBending",
    "TipLoadCantilever",
    "TubeHelix",
    "TwistedRing",
    "TwistedRod",
    "TwistedUnderTorque",
    "UniformPly",
    "bend45",
    "bend45_linear_deflection",
    "buckled_column",
    "cantilever_end_moment",
    "cantilever_on_floor",
    "cantilever_tip_load",
    "clamped_loop",
    "clamped_s_curve",
    "complete_e",
    "complete_k",
    "critical_torque",
    "ellip_d",
    "ellip_e",
    "ellip_f",
    "end_moment_helix",
    "euler_clamped",
    "euler_critical_load",
    "euler_pinned",
    "greenhill",
    "greenhill_critical_twist",
    "heavy_cantilever",
    "helical_spring",
    "helix",
    "jacobi_amplitude",
    "lifted_heavy_rod",
    "love_spring_deflection",
    "michell_ring",
    "natural_helix",
    "pinched_ring",
    "planar_elastica",
    "plectoneme_plateau",
    "precurved_cantilever",
    "precurved_end_moment",
    "ring_on_point",
    "shoot_planar",
    "simply_supported_point_load",
    "solve_kirchhoff3d",
    "solve_planar_bvp",
    "three_point_bending",
    "torque_tension_condition",
    "tube_helix",
    "twisted_under_torque",
    "uniform_ply",
]
