"""Scenes: a rod, its two end supports and the loads on it, as frozen dataclasses of
physical data only (no CasADi objects).  Everything is validated on construction and a
bad value raises ``ValueError`` naming the field.

Units are whatever consistent system the user chooses (SI is typical): lengths in m,
bending stiffness ``B = EI`` in N m², twist stiffness ``C = GJ`` in N m², forces in N,
moments in N m, distributed loads in N/m.  rodopt nondimensionalises internally by
``L`` and ``B``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Callable, Optional, Tuple, Union

import numpy as np

from rodopt.discrete.geometry import perpendicular

from .validate import choice, finite_scalar, flag, vector3

Vec3 = Tuple[float, float, float]


#: points at which a callable natural shape is sampled to validate it and classify the
#: scene (a component that is zero there is taken as zero everywhere)
NATURAL_SAMPLES = 65


def _natural_curvature(value, L: float):
    """A constant pair (κ̂2, κ̂3) as a tuple, or a callable checked on sample points."""
    if callable(value):
        s = np.linspace(0.0, L, NATURAL_SAMPLES)
        try:
            k = np.asarray(value(s), dtype=float)
        except Exception as exc:  # a user callable: say which field failed, and how
            raise ValueError(f"Rod.natural_curvature: calling it on arc lengths s (shape "
                             f"({NATURAL_SAMPLES},)) failed: {exc}") from None
        if k.shape != (NATURAL_SAMPLES, 2) or not np.all(np.isfinite(k)):
            raise ValueError("Rod.natural_curvature must map arc lengths s (n,) to finite (κ̂2, κ̂3) "
                             f"values of shape (n, 2); got shape {k.shape}")
        return value
    if isinstance(value, (int, float, np.floating, np.integer)) and not isinstance(value, bool):
        raise ValueError("Rod.natural_curvature must be a pair (κ̂2, κ̂3) in the material frame "
                         f"(1/length) or a callable s -> (n, 2); got the single number {value!r}")
    if (type(value) is tuple and len(value) == 2 and all(type(c) is float for c in value)
            and math.isfinite(value[0]) and math.isfinite(value[1])):
        return value  # the common case (the default (0.0, 0.0)), without numpy
    v = vector3("Rod.natural_curvature", value) if np.size(value) == 2 else None
    if v is None:
        raise ValueError(f"Rod.natural_curvature must be a pair (κ̂2, κ̂3), got {value!r}")
    return (v[0], v[1])


def _natural_twist(value, L: float):
    if callable(value):
        s = np.linspace(0.0, L, NATURAL_SAMPLES)
        try:
            k = np.asarray(value(s), dtype=float)
        except Exception as exc:  # a user callable: say which field failed, and how
            raise ValueError(f"Rod.natural_twist: calling it on arc lengths s failed: {exc}") from None
        if k.shape != (NATURAL_SAMPLES,) or not np.all(np.isfinite(k)):
            raise ValueError("Rod.natural_twist must map arc lengths s (n,) to finite values (n,); "
                             f"got shape {k.shape}")
        return value
    return finite_scalar("Rod.natural_twist", value)


def _elastic_moduli(youngs_modulus: float, poisson_ratio: float) -> tuple[float, float]:
    """``(E, G)`` with ``G = E/(2(1+ν))``, checked: E > 0, ν in (−1, 0.5]."""
    e = finite_scalar("youngs_modulus", youngs_modulus, positive=True)
    nu = finite_scalar("poisson_ratio", poisson_ratio)
    if not -1.0 < nu <= 0.5:
        raise ValueError(f"poisson_ratio must be in (-1, 0.5], got {nu}")
    return e, e / (2.0 * (1.0 + nu))


@dataclass(frozen=True)
class Rod:
    """An inextensible, unshearable rod, possibly anisotropic and naturally curved.

    The section's principal axes are the material directors d2 and d3 = t × d2 (d2 is
    a clamp's ``normal``, turned by its ``turns``).  The energy is
    ``½∫ B2(κ2 − κ̂2)² + B3(κ3 − κ̂3)² + C(τ − τ̂)² ds`` with the Darboux vector
    ``u = κ2 d2 + κ3 d3 + τ t`` (``d' = u × d``, so ``t' = κ3 d2 − κ2 d3``).  In a planar
    scene with d2 = +z, ``κ2 = θ'``: positive κ̂2 curls the rod counter-clockwise.

    Parameters
    ----------
    length : float
        Rest length ``L`` (> 0), e.g. in m.
    bending : float or (float, float)
        Bending stiffness ``B = EI`` (> 0), e.g. in N m², or the principal pair
        ``(B2, B3)`` about d2 and d3.  Stored as a float when isotropic.
    twisting : float
        Twist stiffness ``C = GJ`` (> 0), e.g. in N m².  Only used by scenes that
        carry twist.
    natural_curvature : (float, float) or callable
        ``(κ̂2, κ̂3)`` in 1/length, constant, or a callable ``s -> (len(s), 2)`` of arc
        length (e.g. ``np.interp`` of values per edge).
    natural_twist : float or callable
        ``τ̂`` in rad/length, constant or a callable ``s -> (len(s),)``.
    radius : float, optional
        The rod's thickness (radius of its section), in length units: used only by
        contact (``Scene.obstacles``), which needs it.
    """

    length: float = 1.0
    bending: Union[float, Tuple[float, float]] = 1.0
    twisting: float = 1.0
    natural_curvature: Union[Tuple[float, float], Callable] = (0.0, 0.0)
    natural_twist: Union[float, Callable] = 0.0
    radius: Optional[float] = None

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        if self.radius is not None:
            set_(self, "radius", finite_scalar("Rod.radius", self.radius, positive=True))
        set_(self, "length", finite_scalar("Rod.length", self.length, positive=True))
        b = self.bending
        if isinstance(b, (tuple, list, np.ndarray)):
            if len(b) != 2:
                raise ValueError(f"Rod.bending must be a number B or a pair (B2, B3), got {b!r}")
            pair = (finite_scalar("Rod.bending[0] (B2)", b[0], positive=True),
                    finite_scalar("Rod.bending[1] (B3)", b[1], positive=True))
            set_(self, "bending", pair[0] if pair[0] == pair[1] else pair)
        else:
            set_(self, "bending", finite_scalar("Rod.bending", b, positive=True))
        set_(self, "twisting", finite_scalar("Rod.twisting", self.twisting, positive=True))
        set_(self, "natural_curvature", _natural_curvature(self.natural_curvature, self.length))
        set_(self, "natural_twist", _natural_twist(self.natural_twist, self.length))

    @property
    def B2(self) -> float:
        """Bending stiffness about d2."""
        return self.bending[0] if isinstance(self.bending, tuple) else self.bending

    @property
    def B3(self) -> float:
        """Bending stiffness about d3."""
        return self.bending[1] if isinstance(self.bending, tuple) else self.bending

    @property
    def isotropic(self) -> bool:
        return not isinstance(self.bending, tuple)

    @property
    def straight(self) -> bool:
        """No natural curvature and no natural twist."""
        return (not callable(self.natural_curvature) and not any(self.natural_curvature)
                and not callable(self.natural_twist) and self.natural_twist == 0.0)

    def natural_at(self, s: np.ndarray) -> np.ndarray:
        """``(κ̂2, κ̂3, τ̂)`` at arc lengths ``s`` (n,), shape (3, n), physical units."""
        s = np.asarray(s, dtype=float)
        k = self.natural_curvature
        kk = (np.asarray(k(s), dtype=float).T if callable(k)
              else np.outer(np.asarray(k, dtype=float), np.ones(len(s))))
        t = self.natural_twist
        tau = np.asarray(t(s), dtype=float) if callable(t) else np.full(len(s), float(t))
        return np.vstack([kk, tau[None, :]])

    @classmethod
    def rectangular(cls, length: float, width: float, thickness: float, youngs_modulus: float,
                    poisson_ratio: float = 0.3) -> "Rod":
        """A solid rectangular strip: width along d2, thickness along d3, so
        ``B2 = E w t³/12`` (about d2: the weak axis when t < w), ``B3 = E t w³/12``, and
        ``C = G J`` with Saint-Venant's torsion constant of a rectangle (long side ``b``,
        short side ``c``; Timoshenko & Goodier §109):
        ``J = b c³ [1/3 − (64/π⁵)(c/b) Σ_{n odd} tanh(nπb/2c)/n⁵]``, the series summed
        until its terms are below 1e-16 of the sum (J = 0.140577 a⁴ for a square).

        Parameters
        ----------
        length, width, thickness : float
            In m.
        youngs_modulus : float
            ``E`` in Pa.
        poisson_ratio : float
            ``ν`` in (-1, 0.5].
        """
        w = finite_scalar("width", width, positive=True)
        t = finite_scalar("thickness", thickness, positive=True)
        e, G = _elastic_moduli(youngs_modulus, poisson_ratio)
        b, c = max(w, t), min(w, t)
        total, n = 0.0, 1
        while True:
            term = math.tanh(n * math.pi * b / (2.0 * c)) / n**5
            total += term
            if term < 1e-16 * total:
                break
            n += 2
        J = b * c**3 * (1.0 / 3.0 - 64.0 / math.pi**5 * (c / b) * total)
        return cls(length=length, bending=(e * w * t**3 / 12.0, e * t * w**3 / 12.0), twisting=G * J)

    @classmethod
    def circular(cls, length: float, radius: float, youngs_modulus: float,
                 poisson_ratio: float = 0.3) -> "Rod":
        """A solid circular wire: ``B = E π r⁴/4``, ``C = G π r⁴/2`` with ``G = E/(2(1+ν))``,
        and thickness ``radius = r`` (for contact).

        Parameters
        ----------
        length, radius : float
            In m.
        youngs_modulus : float
            ``E`` in Pa.
        poisson_ratio : float
            ``ν`` in (-1, 0.5].
        """
        r = finite_scalar("radius", radius, positive=True)
        e, G = _elastic_moduli(youngs_modulus, poisson_ratio)
        try:
            inertia = math.pi * r**4 / 4.0
            B, C = e * inertia, G * 2.0 * inertia
        except OverflowError:
            raise ValueError(f"Rod.circular: E·πr⁴/4 overflows for radius={r!r}, "
                             f"youngs_modulus={e!r}; use consistent smaller units") from None
        return cls(length=length, bending=B, twisting=C, radius=r)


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
Support = Union[Clamp, Pin, Free]


def _fixes_position(s: Support) -> bool:
    return isinstance(s, (Clamp, Pin))


def _line_distance(p: np.ndarray, q: np.ndarray, d: Optional[np.ndarray]) -> float:
    """Distance from point ``p`` to the line ``q + σ d`` (to ``q`` if ``d`` is None)."""
    v = p - q
    if d is not None:
        v = v - np.dot(v, d) * d
    return float(np.linalg.norm(v))


def _lines_distance(p, dp, q, dq) -> float:
    """Distance between the lines ``p + σ dp`` and ``q + τ dq``."""
    if dp is None:
        return _line_distance(p, q, dq)
    if dq is None:
        return _line_distance(q, p, dp)
    n = np.cross(dp, dq)
    if np.linalg.norm(n) < 1e-12:
        return _line_distance(p, q, dq)
    return float(abs(np.dot(p - q, n)) / np.linalg.norm(n))


class Loaded:
    """The loads of a ``Scene`` or ``Ring`` by kind (its ``loads`` field)."""

    @property
    def uniform_loads(self) -> Tuple[UniformLoad, ...]:
        return tuple(q for q in self.loads if isinstance(q, UniformLoad))

    @property
    def point_loads(self) -> Tuple[PointLoad, ...]:
        return tuple(q for q in self.loads if isinstance(q, PointLoad))


@dataclass(frozen=True)
class Scene(Loaded):
    """A rod between two supports under loads.

    Parameters
    ----------
    rod : Rod
    start, end : Clamp | Pin | Free
        The supports at arc length 0 and ``L``.
    loads : tuple of UniformLoad and PointLoad
        Distributed loads and forces at interior points.
    supports : tuple of PointSupport
        Interior supports (pins or guides at an arc length).
    obstacles : tuple of Plane, Cylinder, Sphere
        Rigid, frictionless obstacles; the rod (``Rod.radius`` thick) does not
        penetrate them (inequality constraints on its nodes; see
        ``rodopt.nlp.build.contact_constraints``).
    self_contact : bool
        Non-neighbouring parts of the rod keep a distance ≥ 2·``Rod.radius``
        (frictionless self-contact; see ``rodopt.nlp.self_contact``).
    """

    rod: Rod
    start: Support = field(default_factory=Clamp)
    end: Support = field(default_factory=Free)
    loads: Tuple[Union[UniformLoad, PointLoad], ...] = ()
    supports: Tuple[PointSupport, ...] = ()
    obstacles: Tuple[Obstacle, ...] = ()
    self_contact: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.rod, Rod):
            raise ValueError(f"Scene.rod must be a rodopt.Rod, got {type(self.rod).__name__}")
        for name in ("start", "end"):
            s = getattr(self, name)
            if not isinstance(s, (Clamp, Pin, Free)):
                raise ValueError(f"Scene.{name} must be a rodopt.Clamp, Pin or Free, "
                                 f"got {type(s).__name__}")
        loads = tuple(self.loads) if isinstance(self.loads, (list, tuple)) else (self.loads,)
        for q in loads:
            if not isinstance(q, (UniformLoad, PointLoad)):
                raise ValueError("Scene.loads must contain rodopt.UniformLoad or rodopt.PointLoad, "
                                 f"got {type(q).__name__}")
        object.__setattr__(self, "loads", loads)
        sup = tuple(self.supports) if isinstance(self.supports, (list, tuple)) else (self.supports,)
        for k in sup:
            if not isinstance(k, PointSupport):
                raise ValueError(f"Scene.supports must contain rodopt.PointSupport, got {type(k).__name__}")
        object.__setattr__(self, "supports", sup)
        obs = tuple(self.obstacles) if isinstance(self.obstacles, (list, tuple)) else (self.obstacles,)
        for o in obs:
            if not isinstance(o, (Plane, Cylinder, Sphere)):
                raise ValueError("Scene.obstacles must contain rodopt.Plane, Cylinder or Sphere, "
                                 f"got {type(o).__name__}")
        object.__setattr__(self, "obstacles", obs)
        if obs and self.rod.radius is None:
            raise ValueError("Scene.obstacles need the rod's thickness: give Rod(..., radius=a)")
        object.__setattr__(self, "self_contact", flag("Scene.self_contact", self.self_contact))
        if self.self_contact and self.rod.radius is None:
            raise ValueError("Scene.self_contact needs the rod's thickness: give Rod(..., radius=a)")
        for o in obs:
            for name, s in (("start", self.start), ("end", self.end)):
                if isinstance(s, Free) or s.slide is not None:
                    continue
                gap = float(o.clearance(np.asarray(s.position), self.rod.radius))
                if gap < 0:
                    raise ValueError(f"infeasible scene: Scene.{name} at {s.position} lies inside the obstacle "
                                     f"{type(o).__name__} (clearance {gap:.3g} for Rod.radius {self.rod.radius:g})")
        L = self.rod.length
        for kind, items in (("PointLoad", self.point_loads), ("PointSupport", sup)):
            for k in items:
                if not 0.0 < k.at < L:
                    raise ValueError(f"{kind}.at must be strictly between 0 and the rod length {L:g}, got "
                                     f"{k.at:g} (a force at an end is the end support's force)")
        ats = [k.at for k in sup]
        if len(set(ats)) != len(ats):
            raise ValueError(f"Scene.supports: two PointSupports at the same arc length ({sorted(ats)})")
        self._check_supports()
        self._check_interior_supports()

    def _check_interior_supports(self) -> None:
        """Consecutive held points (ends that fix a position, interior supports) must be
        reachable along the rod between them, and not exactly taut unless one slides."""
        held = [(0.0, self.start.position, self.start.slide)] if _fixes_position(self.start) else []
        held += [(k.at, k.position, k.slide) for k in sorted(self.supports, key=lambda k: k.at)]
        if _fixes_position(self.end):
            held.append((self.rod.length, self.end.position, self.end.slide))
        if not self.supports:
            return
        for (sa, pa, da), (sb, pb, db) in zip(held[:-1], held[1:]):
            da_ = None if da is None else np.array(da)
            db_ = None if db is None else np.array(db)
            gap = _lines_distance(np.array(pa), da_, np.array(pb), db_)
            span = sb - sa
            if gap > span * (1.0 + 1e-12):
                raise ValueError(f"infeasible scene: the supports at arc lengths {sa:g} and {sb:g} are "
                                 f"{gap:.6g} apart, more than the {span:.6g} of rod between them "
                                 "(Scene.supports)")
            if da is None and db is None and gap > span * (1.0 - 1e-12):
                raise ValueError(f"degenerate scene: the supports at arc lengths {sa:g} and {sb:g} are "
                                 f"exactly the {span:.6g} of rod between them apart (a taut straight "
                                 "span); let one of them slide (slide=...)")

    @property
    def anchor(self) -> np.ndarray:
        """The point the scene is held at, (3,): the start support's position, else the
        end's (one of them holds the rod)."""
        held = self.start if not isinstance(self.start, Free) else self.end
        return np.asarray(held.position)

    def translated(self, offset) -> "Scene":
        """The same scene moved by ``offset`` (3,): support positions shifted, nothing
        else changed."""
        d = np.asarray(offset, dtype=float)

        def move(s):
            return s if isinstance(s, Free) else replace(s, position=tuple(np.asarray(s.position) + d))
        def move_obstacle(o):
            key = "center" if isinstance(o, Sphere) else "point"
            return replace(o, **{key: tuple(np.asarray(getattr(o, key)) + d)})
        return Scene(self.rod, move(self.start), move(self.end), self.loads, tuple(map(move, self.supports)),
                     tuple(map(move_obstacle, self.obstacles)), self.self_contact)

    def _check_supports(self) -> None:
        a, b, L = self.start, self.end, self.rod.length
        if all(isinstance(c, Clamp) and c.torque is not None for c in (a, b)):
            raise ValueError("Scene.start and Scene.end both carry a torque: the rod would spin freely "
                             "about its axis; hold one of the clamps' rotation (torque=None)")
        if not (_fixes_position(a) or _fixes_position(b)):
            raise ValueError("Scene.start and Scene.end are both Free: at least one end must be "
                             "a Clamp or a Pin (otherwise the rod floats away)")
        if not (_fixes_position(a) and _fixes_position(b)):
            held = a if _fixes_position(a) else b
            if held.slide is not None:
                total = np.asarray(a.force) + np.asarray(b.force) + L * sum(
                    (np.asarray(q.force_per_length) for q in self.uniform_loads), np.zeros(3)) + sum(
                    (np.asarray(q.force) for q in self.point_loads), np.zeros(3))
                along = float(np.dot(total, held.slide))
                if abs(along) > 1e-12 * max(float(np.max(np.abs(total))), 1e-300):
                    raise ValueError(
                        f"no equilibrium: the only support slides along {held.slide} and the net "
                        f"dead load has a component {along:.6g} along it (Scene loads); fix the "
                        "support (slide=None) or balance the load")
            return
        pa, pb = np.array(a.position), np.array(b.position)
        da = None if a.slide is None else np.array(a.slide)
        db = None if b.slide is None else np.array(b.slide)
        if da is not None and db is not None and np.linalg.norm(np.cross(da, db)) < 1e-12:
            raise ValueError("Scene.start.slide and Scene.end.slide are parallel: the rod can "
                             "translate along them freely; fix one of the ends")
        gap = _lines_distance(pa, da, pb, db)
        if gap > L * (1.0 + 1e-12):
            raise ValueError(f"infeasible scene: the supports are {gap:.6g} apart but the rod length "
                             f"is {L:.6g} (Scene.start/Scene.end positions)")
        if da is None and db is None and gap > L * (1.0 - 1e-12):
            raise ValueError(f"degenerate scene: the supports are exactly the rod length ({L:.6g}) apart, "
                             "so the only feasible shape is a straight taut rod; let one end slide "
                             "(slide=...) to load it axially")


@dataclass(frozen=True)
class Ring(Loaded):
    """A closed rod: the last node joins the first, tangent and frame continuous.

    Parameters
    ----------
    rod : Rod
    turns : float
        Total twist of the material frame around the ring, in turns (for the planar
        circle this is the link; it is kept through continuation).
    position : (3,) float
        First node of the initial circle, in length units.
    tangent : (3,) float
        Direction of the initial circle at ``position``.
    normal : (3,) float
        Normal of the initial circle's plane (perpendicular to ``tangent``); the circle
        turns counter-clockwise about it, and it is the material director d2 there.
    loads : tuple of UniformLoad and PointLoad
        Dead loads, as on a ``Scene``; a ``PointLoad.at`` is an arc length in
        ``[0, L)`` from ``position`` (``at = 0`` is the first node).  A free ring under
        a net force has no equilibrium: their resultant must vanish.

    Notes
    -----
    Rigid motions are removed by a gauge at the first node (arc length 0): its position
    is held; its tangent (the two edge tangents that meet there, interpolated to the
    node) is held along ``tangent``; the node nearest arc length L/2 stays in the initial
    plane; and the first edge's material frame does not spin about its tangent
    (``rodopt.nlp.build.ring_gauge``).  The tangent is held *at the node*, where a
    continuum reference that fixes the tangent at a point holds it, so a loaded ring
    converges at O(h²) (holding the first edge put the gauge h/2 away: O(h)).

    The gauge is not a support.  Where the loads balance — no net force (checked here)
    and no net moment in the equilibrium's orientation — it carries no reaction
    (``rodopt.nlp.build.gauge_reaction``).  Where they have a net moment there (a couple
    on the initial circle, say: a free ring would turn until the forces line up), the
    gauge holds the ring against it; such a point is no equilibrium and is not reported
    as a success (status ``inaccurate``).  So orient the ring so that the loads balance
    in it: e.g. a pair of opposite forces on the line through node 0, loads symmetric
    about that line.  The same holds, to round-off, only on a mesh symmetric about node
    0: with point loads rodopt puts a node at each (edges equal within each span, as on
    a ``Scene``), so choose N so that the spans' edges are equal (e.g. N even for loads
    at 0 and L/2).

    The stability verdict is taken with the gauge held: it is the verdict of a ring
    whose orientation is kept (as a reference's "clamped gauge" is).  Under dead loads a
    free ring is also unstable to a rigid turn wherever the turn lowers the loads'
    potential (a ring pinched by a dead pair, or standing on a dead point force, is);
    the verdict does not see that.
    """

    rod: Rod
    turns: float = 0.0
    position: Vec3 = (0.0, 0.0, 0.0)
    tangent: Vec3 = (1.0, 0.0, 0.0)
    normal: Vec3 = (0.0, 0.0, 1.0)
    loads: Tuple[Union[UniformLoad, PointLoad], ...] = ()

    def __post_init__(self) -> None:
        if not isinstance(self.rod, Rod):
            raise ValueError(f"Ring.rod must be a rodopt.Rod, got {type(self.rod).__name__}")
        self._check_loads()
        object.__setattr__(self, "turns", finite_scalar("Ring.turns", self.turns))
        object.__setattr__(self, "position", vector3("Ring.position", self.position))
        t = np.array(vector3("Ring.tangent", self.tangent, unit=True))
        n = np.array(vector3("Ring.normal", self.normal, unit=True))
        if abs(float(np.dot(n, t))) > 1e-8:
            raise ValueError("Ring.normal must be perpendicular to Ring.tangent; "
                             f"|normal·tangent| = {abs(float(np.dot(n, t))):.3g} (expected < 1e-8)")
        n = n - np.dot(n, t) * t
        n /= np.linalg.norm(n)
        object.__setattr__(self, "tangent", tuple(float(v) for v in t))
        object.__setattr__(self, "normal", tuple(float(v) for v in n))

    def _check_loads(self) -> None:
        loads = tuple(self.loads) if isinstance(self.loads, (list, tuple)) else (self.loads,)
        for q in loads:
            if not isinstance(q, (UniformLoad, PointLoad)):
                raise ValueError("Ring.loads must contain rodopt.UniformLoad or rodopt.PointLoad, "
                                 f"got {type(q).__name__}")
        object.__setattr__(self, "loads", loads)
        L = self.rod.length
        ats = [q.at for q in self.point_loads]
        for a in ats:
            if not 0.0 <= a < L:
                raise ValueError(f"PointLoad.at on a Ring must be in [0, L) = [0, {L:g}) (arc length from "
                                 f"Ring.position, 0 the first node), got {a:g}")
        if len(set(ats)) != len(ats):
            raise ValueError(f"Ring.loads: two PointLoads at the same arc length ({sorted(ats)}); add their forces")
        total = self.net_load
        scale = max([float(np.max(np.abs(q.force))) for q in self.point_loads]
                    + [L * float(np.max(np.abs(q.force_per_length))) for q in self.uniform_loads] + [0.0])
        if float(np.max(np.abs(total))) > 1e-12 * scale:
            raise ValueError(f"Ring.loads: the net load on a free ring must vanish (otherwise it has no "
                             f"equilibrium: it accelerates away), got the resultant {tuple(total.tolist())} "
                             "(point forces plus L × force_per_length); balance the loads")

    @property
    def net_load(self) -> np.ndarray:
        """The resultant of the loads, (3,), in force units."""
        total = np.zeros(3)
        for q in self.point_loads:
            total = total + np.asarray(q.force)
        for q in self.uniform_loads:
            total = total + self.rod.length * np.asarray(q.force_per_length)
        return total

    @property
    def anchor(self) -> np.ndarray:
        """The first node of the initial circle, (3,)."""
        return np.asarray(self.position)

    def translated(self, offset) -> "Ring":
        """The same ring moved by ``offset`` (3,)."""
        return replace(self, position=tuple(np.asarray(self.position) + np.asarray(offset, dtype=float)))

    def polygon(self, N: int) -> tuple[np.ndarray, np.ndarray]:
        """Nodes (N+1, 3) of the regular N-gon of perimeter L (x_N = x_0) and the
        Bishop directors (N, 3) (= the plane normal), in length units."""
        t, n = np.asarray(self.tangent), np.asarray(self.normal)
        inward = np.cross(n, t)
        R = self.rod.length / (2.0 * N * math.sin(math.pi / N))
        a = 2.0 * math.pi * np.arange(N + 1) / N
        X = (np.asarray(self.position) + R * (np.outer(np.sin(a), t)
                                              + np.outer(1.0 - np.cos(a), inward)))
        X[-1] = X[0]
        return X, np.tile(n, (N, 1))
