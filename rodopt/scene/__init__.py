"""Scenes: a rod, its two end supports and the loads on it, as frozen dataclasses of
physical data only (no CasADi objects).  Everything is validated on construction and a
bad value raises ``ValueError`` naming the field.

Units are whatever consistent system the user chooses (SI is typical): lengths in m,
bending stiffness ``B = EI`` in N m², twist stiffness ``C = GJ`` in N m², forces in N,
moments in N m, distributed loads in N/m.  rodopt nondimensionalises internally by
``L`` and ``B``.
"""
from __future__ import annotations

from rodopt.validate import Vec3

from .loads import PointLoad, UniformLoad
from .obstacles import Cylinder, Obstacle, Plane, Sphere
from .rod import NATURAL_SAMPLES, Rod
from .scenes import Loaded, Ring, Scene
from .supports import Clamp, Free, Pin, PointSupport, Support

__all__ = ["NATURAL_SAMPLES", "Clamp", "Cylinder", "Free", "Loaded", "Obstacle", "Pin", "Plane", "PointLoad",
           "PointSupport", "Ring", "Rod", "Scene", "Sphere", "Support", "UniformLoad", "Vec3"]
