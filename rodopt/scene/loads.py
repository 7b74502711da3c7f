"""Loads along the rod: a dead load per unit length and dead forces at interior points."""
from __future__ import annotations

from dataclasses import dataclass

from rodopt.validate import Vec3, finite_scalar, vector3


@dataclass(frozen=True)
class UniformLoad:
    """A dead load per unit length (gravity-like), in force / length.

    Parameters
    ----------
    force_per_length : (3,) float
        The load vector ``q``; its work is ``∫ q·u(s) ds``.
    """

    force_per_length: Vec3 = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        object.__setattr__(self, "force_per_length",
                           vector3("UniformLoad.force_per_length", self.force_per_length))


@dataclass(frozen=True)
class PointLoad:
    """A dead force at an interior point of the rod.

    Parameters
    ----------
    at : float
        Arc length of the point, in length units, strictly between 0 and L (a force at
        an end is that support's ``force``).
    force : (3,) float
        In force units.

    Notes
    -----
    rodopt puts a node there: with equal edges the mesh is equal within each span
    between such points (``rodopt.nlp.structure.span_counts``), which keeps the error
    O(h²) (measured in the tests).
    """

    at: float
    force: Vec3 = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        object.__setattr__(self, "at", finite_scalar("PointLoad.at", self.at))
        object.__setattr__(self, "force", vector3("PointLoad.force", self.force))
