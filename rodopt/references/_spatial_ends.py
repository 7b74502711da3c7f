"""The end conditions of the 3D Kirchhoff reference (``rodopt.references.kirchhoff3d``): a
clamped end, a free end under a dead force and moment, and an end guided along a line."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ._results import (
    check_finite,
    frozen,
)
from ._rotations import _frame, _unit, _vec


@dataclass(frozen=True)
class SpatialClamp:
    """Clamped end: position [m] and frame (3x3, columns ``t, d2, d3``; default identity:
    tangent +x, ``d2 = +y``, ``d3 = +z``)."""

    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    frame: Any = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", _vec("SpatialClamp.position", self.position))
        F = np.eye(3) if self.frame is None else self.frame
        object.__setattr__(self, "frame", _frame("SpatialClamp.frame", F))


@dataclass(frozen=True)
class SpatialFreeEnd:
    """Free end at ``s = L`` under a dead force ``force`` [N] applied at the point
    ``x(L) + R(L) arm`` rigidly attached to the end section (``arm`` [m] in material
    components ``(t, d2, d3)``; default 0: at the end itself). The end conditions are
    ``n(L) = force``, ``m(L) = (R(L) arm) x force``; the load is conservative, its work
    ``force . (x(L) + R(L) arm - x(0))``. There is no dead end moment (its work is not
    defined in 3D)."""

    force: tuple[float, float, float] = (0.0, 0.0, 0.0)
    arm: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        object.__setattr__(self, "force", _vec("SpatialFreeEnd.force", self.force))
        object.__setattr__(self, "arm", _vec("SpatialFreeEnd.arm", self.arm))


@dataclass(frozen=True)
class SpatialGuidedEnd:
    """End that slides along a fixed axis and turns about it, its tangent held along it.

    The end point stays on the line ``point + lambda axis`` and ``t(L) = axis``; a dead
    tension ``tension`` [N] (``n(L) . axis``) and a dead axial torque ``torque`` [N m]
    (``m(L) . axis``) load it. Their work: ``tension (x(L) - x(0)) . axis + torque phi``
    with ``phi`` the rotation of ``d2(L)`` about ``axis`` from ``d2_ref`` (default: the
    start frame's ``d2`` made perpendicular to ``axis``), lifted to the 2 pi branch
    nearest the total twist ``int tau ds`` (exact while the writhe is below pi; for a
    straight rod ``phi`` is the twist). The guide's reaction (lateral force, bending
    moment) is ``reactions["end"]``; tension and torque are loads.
    """

    axis: tuple[float, float, float] = (1.0, 0.0, 0.0)
    point: tuple[float, float, float] = (0.0, 0.0, 0.0)
    tension: float = 0.0
    torque: float = 0.0
    d2_ref: Any = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "axis", _unit("SpatialGuidedEnd.axis", self.axis))
        object.__setattr__(self, "point", _vec("SpatialGuidedEnd.point", self.point))
        object.__setattr__(self, "tension", check_finite("SpatialGuidedEnd.tension", self.tension))
        object.__setattr__(self, "torque", check_finite("SpatialGuidedEnd.torque", self.torque))
        if self.d2_ref is not None:
            d = _vec("SpatialGuidedEnd.d2_ref", self.d2_ref)
            d = d - (d @ self.axis) * self.axis
            if np.linalg.norm(d) < 1e-12:
                raise ValueError("SpatialGuidedEnd.d2_ref must not be parallel to axis")
            object.__setattr__(self, "d2_ref", frozen(d / np.linalg.norm(d)))


End3D = SpatialClamp | SpatialFreeEnd | SpatialGuidedEnd
_KIND = {SpatialClamp: "clamp", SpatialFreeEnd: "free", SpatialGuidedEnd: "guided"}
