"""What holds the rod: the end supports (``Clamp``, ``Pin``, ``Free``) and the interior ones
(``PointSupport``)."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional, Union

import numpy as np

from rodopt.discrete.geometry import perpendicular
from rodopt.validate import Vec3, choice, finite_scalar, vector3


def _slide(name: str, slide) -> Optional[Vec3]:
    return None if slide is None else vector3(name, slide, unit=True)


@dataclass(frozen=True)
class Clamp:
    """A clamped end: position, tangent and material frame prescribed.

    Parameters
    ----------
    position : (3,) float
        End point, in length units.
    tangent : (3,) float
        Direction of the rod at the end, pointing *into* the rod at the start and
        *out of* it at the end (i.e. always along increasing arc length).
    normal : (3,) float, optional
        Material director ``d2`` at the end, perpendicular to ``tangent``.  Default: +z
        made perpendicular to the tangent (so planar scenes in the xy-plane need none).
    turns : float
        Extra rotation of the end frame about the tangent, in turns (may exceed one:
        the winding number is kept when the twist is distributed along the rod).
    slide : (3,) float, optional
        If given, the end is free to slide along this direction (the frame stays
        prescribed).
    force : (3,) float
        Dead force applied at the end (meaningful along ``slide``), in force units.
    form : {"node", "edge"}
        ``"node"``: the clamp acts at the node through a ghost tangent with a half-cell
        bending term (second order, default).  ``"edge"``: the paper's discrete clamp,
        the end edge is fixed along ``tangent`` (first order).
    torque : float, optional
        If given, the clamp holds the tangent but its frame turns freely about it under
        this dead axial torque (force × length, right-handed about ``tangent``), instead
        of being held at ``turns`` (which is then where the rotation is counted from).
        The work is ``torque × rotation``, the rotation tracked continuously (several
        turns are several turns): conservative, so torque–rotation curves are
        equilibria.  A dead moment of fixed direction at a free end is not (see
        ``Free.moment``).
    """

    position: Vec3 = (0.0, 0.0, 0.0)
    tangent: Vec3 = (1.0, 0.0, 0.0)
    normal: Optional[Vec3] = None
    turns: float = 0.0
    slide: Optional[Vec3] = None
    force: Vec3 = (0.0, 0.0, 0.0)
    form: str = "node"
    torque: Optional[float] = None

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        if self.torque is not None:
            set_(self, "torque", finite_scalar("Clamp.torque", self.torque))
        set_(self, "position", vector3("Clamp.position", self.position))
        t = vector3("Clamp.tangent", self.tangent, unit=True)
        set_(self, "tangent", t)
        if self.normal is None:
            n = tuple(float(v) for v in perpendicular(np.array(t)))
        else:  # plain floats: a sweep builds a clamp at every point
            n = vector3("Clamp.normal", self.normal, unit=True)
            cos = n[0] * t[0] + n[1] * t[1] + n[2] * t[2]
            if abs(cos) > 1e-8:
                raise ValueError(
                    f"Clamp.normal must be perpendicular to Clamp.tangent; |normal·tangent| = "
                    f"{abs(cos):.3g} (expected < 1e-8)")
            if cos != 0.0:
                n = tuple(a - cos * b for a, b in zip(n, t))
                size = math.sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2])
                n = tuple(a / size for a in n)
        set_(self, "normal", n)
        set_(self, "turns", finite_scalar("Clamp.turns", self.turns))
        set_(self, "slide", _slide("Clamp.slide", self.slide))
        set_(self, "force", vector3("Clamp.force", self.force))
        set_(self, "form", choice("Clamp.form", self.form, ("node", "edge")))

    @property
    def director(self) -> np.ndarray:
        """The material director d2 the clamp holds, (3,): ``normal`` turned by ``turns``
        about ``tangent``."""
        t, n = np.asarray(self.tangent), np.asarray(self.normal)
        a = 2.0 * math.pi * self.turns
        if a == 0.0:
            return n
        return math.cos(a) * n + math.sin(a) * np.cross(t, n)


@dataclass(frozen=True)
class Pin:
    """A pinned end: position prescribed, frame free (ball joint).

    Parameters
    ----------
    position : (3,) float
        End point, in length units.
    slide : (3,) float, optional
        If given, the end is free to slide along this direction.
    force : (3,) float
        Dead force applied at the end, in force units.
    """

    position: Vec3 = (0.0, 0.0, 0.0)
    slide: Optional[Vec3] = None
    force: Vec3 = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", vector3("Pin.position", self.position))
        object.__setattr__(self, "slide", _slide("Pin.slide", self.slide))
        object.__setattr__(self, "force", vector3("Pin.force", self.force))


@dataclass(frozen=True)
class Free:
    """A free end, optionally loaded.

    Parameters
    ----------
    force : (3,) float
        Dead force at the end, in force units.
    moment : float or (3,) float
        A number: the end moment about +z (planar scenes in the xy-plane only), in
        force × length; its work is ``moment · θ_end`` with the tangent angle ``θ_end``
        tracked continuously, so ``2πB/L`` rolls a cantilever into a full ring.  A vector
        ``(mx, my, mz)`` (world components) needs ``moment_kind="semi-tangential"``.
    moment_kind : {None, "semi-tangential"}
        ``"semi-tangential"``: the conservative end moment of potential ``−M·ψ``, ``ψ`` the
        rotation vector of the end's material frame relative to the start clamp's
        (``R_end R_start^T = exp([ψ]×)``), tracked continuously past ``|ψ| = π`` (the
        potential is defined for ``|ψ| < 2π``).  It acts on the end section as the moment
        ``J_r(ψ)^{-1} M`` (``J_r`` the right Jacobian of the rotation vector): equal to the
        dead moment ``M`` whenever ``ψ ∥ M``, as for the helix of an isotropic rod
        (``B2 = B3 = C``) under ``M`` alone, and different otherwise (see
        ``docs/end-loads.md``; Argyris et al. 1979, Ziegler).  Needs a Clamp at the start
        (without ``torque``).  A dead moment of fixed direction is refused: it is not
        conservative.
    arm : (3,) float, optional
        A rigid arm fixed to the end section, in its material frame ``(t, d2, d3)``, length
        units: ``force`` acts at ``x_end + R_end·arm`` (potential ``−F·(x_end + R_end·arm)``,
        conservative: the arm turns with the end).  E.g. an axial pull on the axis of a
        helical spring.
    """

    force: Vec3 = (0.0, 0.0, 0.0)
    moment: Union[float, Vec3] = 0.0
    moment_kind: Optional[str] = None
    arm: Optional[Vec3] = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "force", vector3("Free.force", self.force))
        m = self.moment
        if self.moment_kind is not None:
            choice("Free.moment_kind", self.moment_kind, ("semi-tangential",))
            if not isinstance(m, (tuple, list, np.ndarray)):
                raise ValueError("Free.moment must be a vector (mx, my, mz) with moment_kind='semi-tangential', "
                                 f"got {m!r}")
            object.__setattr__(self, "moment", vector3("Free.moment", m))
        elif isinstance(m, (tuple, list, np.ndarray)):
            raise ValueError(
                "Free.moment must be a number (a moment about +z in a planar scene): a dead moment of "
                "fixed direction at a free end in 3D is not conservative (Ziegler; Argyris et al. 1979: "
                "its load stiffness is not symmetric), so no energy has it as its gradient and an "
                "energy minimiser cannot apply it; use Free(moment=(mx, my, mz), "
                "moment_kind='semi-tangential') for the conservative moment of potential −M·ψ, or "
                "Clamp(..., torque=M) for an axial torque at an end whose tangent is held")
        else:
            object.__setattr__(self, "moment", finite_scalar("Free.moment", m))
        if self.arm is not None:
            object.__setattr__(self, "arm", vector3("Free.arm", self.arm))

    @property
    def planar_moment(self) -> float:
        """The planar end moment about +z (0 for a semi-tangential moment)."""
        return 0.0 if self.moment_kind is not None else float(self.moment)

    @property
    def semi_tangential(self) -> bool:
        """Whether the end carries a nonzero semi-tangential moment."""
        return self.moment_kind is not None and any(self.moment)

    @property
    def end_frame(self) -> bool:
        """Whether the load needs the end section's frame (a semi-tangential moment or an
        arm)."""
        return self.moment_kind is not None or self.arm is not None


@dataclass(frozen=True)
class PointSupport:
    """The rod passes through a fixed point at an interior arc length, free to turn
    there (an interior pin), or free to slide along a line through it (a guide).

    Parameters
    ----------
    at : float
        Arc length, in length units, strictly between 0 and L.
    position : (3,) float
        The point, in length units.
    slide : (3,) float, optional
        If given, the rod's point may move along this direction (a guide or roller).
    """

    at: float
    position: Vec3 = (0.0, 0.0, 0.0)
    slide: Optional[Vec3] = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "at", finite_scalar("PointSupport.at", self.at))
        object.__setattr__(self, "position", vector3("PointSupport.position", self.position))
        object.__setattr__(self, "slide", _slide("PointSupport.slide", self.slide))


Support = Union[Clamp, Pin, Free]
