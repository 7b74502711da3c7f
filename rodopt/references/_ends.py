"""The end conditions and interior loads of the planar reference BVPs (``rodopt.references.bvp``):
a clamped, pinned, free or sliding end and a dead point load, as frozen dataclasses in
physical units."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ._results import check_finite

#: the source of the planar BVP references
SOURCE = "Kirchhoff equations, planar (Audoly & Pomeau 2010, ch. 3); scipy solve_bvp / shooting"


def _pair(name: str, v: ArrayLike) -> tuple[float, float]:
    a = np.asarray(v, dtype=float).ravel()
    if a.shape != (2,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be a finite planar vector of shape (2,), got {v!r}")
    return float(a[0]), float(a[1])


@dataclass(frozen=True)
class ClampedEnd:
    """Clamped end: position (x, y) [m] and tangent angle [rad] (continuous, not mod 2 pi)."""

    position: tuple[float, float] = (0.0, 0.0)
    angle: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", _pair("ClampedEnd.position", self.position))
        object.__setattr__(self, "angle", check_finite("ClampedEnd.angle", self.angle))


@dataclass(frozen=True)
class PinnedEnd:
    """Pinned end: position (x, y) [m], free rotation (zero moment)."""

    position: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", _pair("PinnedEnd.position", self.position))


@dataclass(frozen=True)
class FreeEnd:
    """Free end at ``s = L`` loaded by a dead force [N] and a moment about +z [N m]."""

    force: tuple[float, float] = (0.0, 0.0)
    moment: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "force", _pair("FreeEnd.force", self.force))
        object.__setattr__(self, "moment", check_finite("FreeEnd.moment", self.moment))


@dataclass(frozen=True)
class SlidingEnd:
    """End at ``s = L`` on a frictionless straight guide (extension; see the module doc).

    The end stays on the line through ``point`` [m] along the direction ``direction``
    [rad]; the guide exerts no force along itself. ``angle = None``: moment free (a
    roller, kind ``"roller"``); a number: the tangent angle [rad] is held (a sliding
    clamp, kind ``"sliding clamp"``). ``force`` [N]: a dead force along the guide
    direction (a load, not a reaction; default 0).
    """

    point: tuple[float, float] = (0.0, 0.0)
    direction: float = 0.0
    angle: float | None = None
    force: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "point", _pair("SlidingEnd.point", self.point))
        object.__setattr__(self, "direction", check_finite("SlidingEnd.direction", self.direction))
        if self.angle is not None:
            object.__setattr__(self, "angle", check_finite("SlidingEnd.angle", self.angle))
        object.__setattr__(self, "force", check_finite("SlidingEnd.force", self.force))


@dataclass(frozen=True)
class PointLoad:
    """Interior dead point load at arc length ``s`` [m] (``0 < s < L``): force [N], moment [N m]."""

    s: float
    force: tuple[float, float] = (0.0, 0.0)
    moment: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "s", check_finite("PointLoad.s", self.s))
        object.__setattr__(self, "force", _pair("PointLoad.force", self.force))
        object.__setattr__(self, "moment", check_finite("PointLoad.moment", self.moment))


Support = ClampedEnd | PinnedEnd | FreeEnd
_KIND = {ClampedEnd: "clamp", PinnedEnd: "pin", FreeEnd: "free"}
