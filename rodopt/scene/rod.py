"""The rod: its length, stiffnesses (isotropic or not), natural shape and thickness."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Optional, Tuple, Union

import numpy as np

from rodopt.validate import finite_scalar, vector3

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
