"""Rigid, frictionless obstacles the rod does not penetrate: a half-space, a cylinder, a
sphere."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Union

import numpy as np

from rodopt.validate import Vec3, finite_scalar, flag, vector3


@dataclass(frozen=True)
class Plane:
    """A rigid, frictionless half-space: the rod stays on the side ``normal`` points to
    (a floor, a wall).

    Parameters
    ----------
    point : (3,) float
        A point of the plane, in length units.
    normal : (3,) float
        Its normal, pointing into the free side.
    """

    point: Vec3 = (0.0, 0.0, 0.0)
    normal: Vec3 = (0.0, 1.0, 0.0)

    def __post_init__(self) -> None:
        object.__setattr__(self, "point", vector3("Plane.point", self.point))
        object.__setattr__(self, "normal", vector3("Plane.normal", self.normal, unit=True))

    def clearance(self, X: np.ndarray, a: float) -> np.ndarray:
        """Signed clearance (n,) of points ``X`` (n, 3) for a rod of radius ``a``: > 0 free."""
        return (np.asarray(X) - np.asarray(self.point)) @ np.asarray(self.normal) - a


@dataclass(frozen=True)
class Cylinder:
    """A rigid, frictionless infinite cylinder: a tube the rod is inside
    (``inside=True``) or a post it goes around.

    Parameters
    ----------
    point : (3,) float
        A point of the axis, in length units.
    axis : (3,) float
        Its direction.
    radius : float
        In length units.
    inside : bool
        Whether the rod is inside the tube.
    """

    point: Vec3 = (0.0, 0.0, 0.0)
    axis: Vec3 = (0.0, 0.0, 1.0)
    radius: float = 1.0
    inside: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "point", vector3("Cylinder.point", self.point))
        object.__setattr__(self, "axis", vector3("Cylinder.axis", self.axis, unit=True))
        object.__setattr__(self, "radius", finite_scalar("Cylinder.radius", self.radius, positive=True))
        object.__setattr__(self, "inside", flag("Cylinder.inside", self.inside))

    def clearance(self, X: np.ndarray, a: float) -> np.ndarray:
        v = np.asarray(X) - np.asarray(self.point)
        ax = np.asarray(self.axis)
        d = np.linalg.norm(v - (v @ ax)[..., None] * ax, axis=-1)
        return (self.radius - a - d) if self.inside else (d - self.radius - a)


@dataclass(frozen=True)
class Sphere:
    """A rigid, frictionless sphere: the rod inside (``inside=True``) or outside it.

    Parameters
    ----------
    center : (3,) float
    radius : float
    inside : bool
    """

    center: Vec3 = (0.0, 0.0, 0.0)
    radius: float = 1.0
    inside: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", vector3("Sphere.center", self.center))
        object.__setattr__(self, "radius", finite_scalar("Sphere.radius", self.radius, positive=True))
        object.__setattr__(self, "inside", flag("Sphere.inside", self.inside))

    def clearance(self, X: np.ndarray, a: float) -> np.ndarray:
        d = np.linalg.norm(np.asarray(X) - np.asarray(self.center), axis=-1)
        return (self.radius - a - d) if self.inside else (d - self.radius - a)


Obstacle = Union[Plane, Cylinder, Sphere]
