"""Result objects shared by the continuum references, and input validation.

Reaction convention (every reference): ``reactions[name]["force"]`` and
``reactions[name]["moment"]`` are the force and moment *exerted by the support on the
rod*, the moment taken about the support point. With the internal force ``n(s)`` and
moment ``m(s)`` defined as the action of the material at ``s+`` on the material at
``s-`` (balance laws ``n' + q = 0``, ``m' + u' x n = 0``), a support at ``s = 0`` exerts
``(-n(0), -m(0))`` and a support at ``s = L`` exerts ``(n(L), m(L))``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, fields
from types import MappingProxyType

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]


def frozen(a: ArrayLike) -> Array:
    """Return a read-only float copy of ``a``."""
    out = np.array(a, dtype=float)
    out.flags.writeable = False
    return out


def vec3(v: ArrayLike) -> Array:
    """Pad a planar vector (2,) with z = 0; pass a (3,) vector through (read-only copy)."""
    v = np.asarray(v, dtype=float).ravel()
    if v.shape == (2,):
        v = np.array([v[0], v[1], 0.0])
    if v.shape != (3,):
        raise ValueError(f"expected a vector of shape (2,) or (3,), got shape {v.shape}")
    return frozen(v)


def make_reactions(**supports: tuple[ArrayLike, ArrayLike]) -> Mapping[str, Mapping[str, Array]]:
    """Read-only ``{name: {"force": (3,), "moment": (3,)}}`` from ``name=(force, moment)``."""
    return MappingProxyType(
        {
            name: MappingProxyType({"force": vec3(f), "moment": vec3(mo)})
            for name, (f, mo) in supports.items()
        }
    )


def check_positive(name: str, value: float) -> float:
    """``value`` as float, or ValueError naming ``name`` unless it is finite and > 0."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a positive finite number, got {value!r}") from None
    if not (math.isfinite(v) and v > 0.0):
        raise ValueError(f"{name} must be a positive finite number, got {value!r}")
    return v


def check_finite(name: str, value: float) -> float:
    """``value`` as float, or ValueError naming ``name`` unless it is finite."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a finite number, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    return v


def check_nonnegative(name: str, value: float) -> float:
    """``value`` as float, or ValueError naming ``name`` unless it is finite and >= 0."""
    v = check_finite(name, value)
    if v < 0.0:
        raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
    return v


def planar_fields(sol: PlanarSolution) -> dict:
    """The :class:`PlanarSolution` fields of ``sol``, to build a family's subclass from it."""
    return {f.name: getattr(sol, f.name) for f in fields(PlanarSolution)}


def arclengths(s: ArrayLike, L: float) -> Array:
    """Arc lengths as a 1-D float array, or ValueError unless all lie in ``[0, L]``."""
    s = np.atleast_1d(np.asarray(s, dtype=float))
    if s.ndim != 1:
        raise ValueError(f"s must be a scalar or 1-D array of arc lengths, got shape {s.shape}")
    tol = 1e-12 * L
    if not np.all(np.isfinite(s)) or np.any(s < -tol) or np.any(s > L + tol):
        raise ValueError(f"s must lie in [0, L] = [0, {L}], got values in [{s.min()}, {s.max()}]")
    return np.clip(s, 0.0, L)


@dataclass(frozen=True, kw_only=True)
class PlanarSolution:
    """A planar equilibrium of an inextensible elastica in the xy-plane.

    Attributes
    ----------
    L, B : float
        Length [m] and bending stiffness ``B = EI`` [N m^2].
    energy : float
        Total potential energy ``bending_energy - load_work`` [J].
    bending_energy : float
        ``1/2 int_0^L B theta'^2 ds`` [J].
    twist_energy : float
        0 for planar problems [J].
    load_work : float
        Work of the dead loads: ``F . u(L) + M theta(L) + int q . u ds`` [J]
        (0 for displacement-controlled supports).
    tip : ndarray, shape (3,)
        ``u(L)`` [m].
    tip_angle : float
        Tangent angle ``theta(L)`` [rad], continuous from ``theta(0)`` (not mod 2 pi).
    reactions : mapping
        ``{"start" | "end": {"force": (3,), "moment": (3,)}}``, force [N] and moment
        [N m] exerted by each support on the rod, moment about the support point.
    supports : tuple of str
        Kinds of the two ends: ``"clamp"``, ``"pin"`` or ``"free"``.
    source : str
        Literature the reference follows.
    method : str
        ``"elliptic"`` (closed form), ``"solve_bvp"``, ``"shooting"`` or ``"circular arc"``.
    diagnostics : mapping
        Solver statistics (numerical methods), e.g. mesh size and residual.
    """

    L: float
    B: float
    energy: float
    bending_energy: float
    load_work: float
    tip: Array
    tip_angle: float
    reactions: Mapping[str, Mapping[str, Array]]
    supports: tuple[str, str]
    source: str
    method: str
    twist_energy: float = 0.0
    diagnostics: Mapping[str, float] = field(default_factory=lambda: MappingProxyType({}))
    _angle: Callable[[Array], Array] = field(repr=False, compare=False)
    _curvature: Callable[[Array], Array] = field(repr=False, compare=False)
    _position: Callable[[Array], Array] = field(repr=False, compare=False)
    _force: Callable[[Array], Array] = field(repr=False, compare=False)

    def angle(self, s: ArrayLike) -> Array:
        """Tangent angle ``theta(s)`` [rad] from +x, shape (len(s),)."""
        return self._angle(arclengths(s, self.L))

    def curvature(self, s: ArrayLike) -> Array:
        """Signed curvature ``theta'(s)`` [1/m], shape (len(s),)."""
        return self._curvature(arclengths(s, self.L))

    def shape(self, s: ArrayLike) -> Array:
        """Centreline ``u(s)`` [m], shape (len(s), 3), z = 0."""
        s = arclengths(s, self.L)
        xy = self._position(s)
        return np.column_stack([xy[:, 0], xy[:, 1], np.zeros(len(s))])

    def tangent(self, s: ArrayLike) -> Array:
        """Unit tangent ``u'(s) = (cos theta, sin theta, 0)``, shape (len(s), 3)."""
        th = self.angle(s)
        return np.column_stack([np.cos(th), np.sin(th), np.zeros(len(th))])

    def internal_force(self, s: ArrayLike) -> Array:
        """Internal force ``n(s)`` [N] (action of ``s+`` on ``s-``), shape (len(s), 3)."""
        s = arclengths(s, self.L)
        n = self._force(s)
        return np.column_stack([n[:, 0], n[:, 1], np.zeros(len(s))])

    def internal_moment(self, s: ArrayLike) -> Array:
        """Internal moment ``m(s) = B theta'(s) e_z`` [N m], shape (len(s), 3)."""
        k = self.curvature(s)
        return np.column_stack([np.zeros((len(k), 2)), self.B * k])

    def stability_eigenvalue(self, n_modes: int = 48) -> float:
        """Smallest eigenvalue of the in-plane second variation [N].

        ``min Q[eta] / int eta^2 ds`` with ``Q = int B eta'^2 + (n . u') eta^2 ds`` over
        angle perturbations ``eta`` compatible with the supports (Ritz method on
        ``n_modes`` trigonometric modes). Positive: a strict local minimum among
        planar shapes; negative: unstable in the plane. Out-of-plane stability is not
        assessed.
        """
        from ._planar_stability import smallest_eigenvalue

        return smallest_eigenvalue(self, n_modes)


@dataclass(frozen=True, kw_only=True)
class SpatialSolution:
    """A three-dimensional equilibrium of an isotropic Kirchhoff rod.

    Attributes
    ----------
    L, B, C : float
        Length [m], bending stiffness [N m^2], twist stiffness ``C = GJ`` [N m^2].
    energy, bending_energy, twist_energy : float
        Total energy (no dead loads here: ``energy = bending + twist``) [J].
    tip : ndarray, shape (3,)
        ``u(L)`` [m].
    twist_angle : float
        Total rotation of the material frame against the Bishop frame, ``int theta' ds``
        [rad] (carries the winding number; not reduced mod 2 pi).
    clamps : mapping
        ``{"start" | "end": {"position", "tangent", "d2"}}`` (each shape (3,)) for
        every clamped end.
    reactions : mapping
        As for :class:`PlanarSolution`.
    source, method : str
        Literature and method.
    """

    L: float
    B: float
    C: float
    energy: float
    bending_energy: float
    twist_energy: float
    tip: Array
    twist_angle: float
    clamps: Mapping[str, Mapping[str, Array]]
    reactions: Mapping[str, Mapping[str, Array]]
    source: str
    method: str
    _position: Callable[[Array], Array] = field(repr=False, compare=False)
    _frames: Callable[[Array], Array] = field(repr=False, compare=False)

    def shape(self, s: ArrayLike) -> Array:
        """Centreline ``u(s)`` [m], shape (len(s), 3)."""
        return self._position(arclengths(s, self.L))

    def frames(self, s: ArrayLike) -> Array:
        """Material frames, shape (len(s), 3, 3); columns ``t, d2, d3 = t x d2``."""
        return self._frames(arclengths(s, self.L))
