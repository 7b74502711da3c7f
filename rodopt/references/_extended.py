"""A planar solution with natural curvature, interior point loads and guided ends.

:class:`ExtendedPlanarSolution` is the :class:`~._results.PlanarSolution` returned by the
extended planar BVP (:mod:`.bvp` with ``kappa_hat``, ``point_loads`` or a
:class:`~.bvp.SlidingEnd`) and by the closed forms that need those features (precurved
rods, rings, point-loaded beams). Differences from the base class:

* ``internal_moment(s) = B (theta'(s) - kappa_hat(s)) e_z`` and ``bending_energy =
  1/2 int B (theta' - kappa_hat)^2 ds`` (natural curvature ``kappa_hat``, positive curling
  counter-clockwise; 0 recovers the base class);
* ``load_work`` includes the dead point loads ``sum F_i . u(s_i) + M_i theta(s_i)``;
* the end kinds ``"roller"`` (end on a frictionless straight guide, moment free) and
  ``"sliding clamp"`` (on the guide, tangent angle held), guide direction ``end_guide``;
* :meth:`ExtendedPlanarSolution.stability_eigenvalue` handles those kinds and splits its
  quadrature at the point loads (where ``n`` jumps).

The in-plane second variation is unchanged by a natural curvature (``kappa_hat`` enters
the energy linearly in ``theta'``): ``Q = int B eta'^2 + (n . u') eta^2 ds`` (Audoly &
Pomeau 2010, ch. 3), with ``eta = 0`` where the angle is held and, for an end whose
position is (partly) prescribed, ``c . int u'_perp eta ds = 0`` for each constrained
direction ``c``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, fields

import numpy as np
from numpy.typing import ArrayLike
from scipy.linalg import eigh, null_space

from ._planar_stability import _modes
from ._results import Array, PlanarSolution, arclengths


def _no_curvature(s: Array) -> Array:
    return np.zeros(len(s))


@dataclass(frozen=True, kw_only=True)
class ExtendedPlanarSolution(PlanarSolution):
    """A :class:`PlanarSolution` with natural curvature, point loads and guided ends.

    Attributes (besides those of :class:`PlanarSolution`)
    ----------
    point_loads : tuple
        The interior dead point loads ``((s, force (3,), moment (3,)), ...)`` [m, N, N m],
        sorted by arc length (empty if none).
    end_guide : float or None
        Direction [rad] of the guide of a ``"roller"`` / ``"sliding clamp"`` end.

    ``bending_energy`` is ``1/2 int B (theta' - kappa_hat)^2 ds``; ``curvature`` is
    ``theta'`` (the total curvature), ``natural_curvature`` is ``kappa_hat``. At a point
    load ``s_i`` the jumping fields (``internal_force``, and ``internal_moment`` under a
    point moment) return their values just after it, at ``s_i+``.
    """

    point_loads: tuple = ()
    end_guide: float | None = None
    _natural_curvature: Callable[[Array], Array] = field(default=_no_curvature, repr=False,
                                                         compare=False)

    def natural_curvature(self, s: ArrayLike) -> Array:
        """Natural curvature ``kappa_hat(s)`` [1/m], shape (len(s),)."""
        return np.asarray(self._natural_curvature(arclengths(s, self.L)), dtype=float)

    def internal_moment(self, s: ArrayLike) -> Array:
        """Internal moment ``m(s) = B (theta'(s) - kappa_hat(s)) e_z`` [N m], shape (len(s), 3)."""
        k = self.curvature(s) - self.natural_curvature(s)
        return np.column_stack([np.zeros((len(k), 2)), self.B * k])

    def stability_eigenvalue(self, n_modes: int = 48) -> float:
        """Smallest eigenvalue [N] of the in-plane second variation (see the module doc).

        Ritz method on ``n_modes`` trigonometric modes, composite Gauss quadrature split at
        the point loads. Positive: strict local minimum among planar shapes. Raises
        NotImplementedError for support kinds it does not know.
        """
        return smallest_eigenvalue(self, n_modes)


def extended_fields(sol: ExtendedPlanarSolution) -> dict:
    """The :class:`ExtendedPlanarSolution` fields of ``sol`` (to build a subclass from it)."""
    return {f.name: getattr(sol, f.name) for f in fields(ExtendedPlanarSolution)}


_END_CONSTRAINTS = {"clamp": "both", "pin": "both", "roller": "normal", "sliding clamp": "normal",
                    "free": "none"}


def smallest_eigenvalue(sol: ExtendedPlanarSolution, n_modes: int = 48) -> float:
    """Smallest eigenvalue of ``Q`` relative to ``int eta^2 ds`` [N] (module doc)."""
    if int(n_modes) < 4:
        raise ValueError(f"n_modes must be an integer >= 4, got {n_modes!r}")
    n_modes = int(n_modes)
    start, end = sol.supports
    if start not in ("clamp", "pin") or end not in _END_CONSTRAINTS:
        raise NotImplementedError(f"stability of supports {sol.supports!r} is not implemented")
    L = sol.L
    breaks = np.unique(np.concatenate([[0.0, L], [p[0] for p in sol.point_loads]]))
    g, w = np.polynomial.legendre.leggauss(max(4 * n_modes, 200))
    s = np.concatenate([0.5 * (b - a) * (g + 1.0) + a for a, b in zip(breaks[:-1], breaks[1:])])
    w = np.concatenate([0.5 * (b - a) * w for a, b in zip(breaks[:-1], breaks[1:])])
    # interior nodes only: the internal force is evaluated inside each segment
    phi, dphi = _modes(start == "clamp", end in ("clamp", "sliding clamp"), n_modes, s / L)
    dphi = dphi / L
    th = sol.angle(s)
    tension = np.einsum("ij,ij->i", sol.internal_force(s)[:, :2],
                        np.column_stack([np.cos(th), np.sin(th)]))
    Q = (dphi * (sol.B * w)) @ dphi.T + (phi * (tension * w)) @ phi.T
    M = (phi * w) @ phi.T
    kind = _END_CONSTRAINTS[end]
    if kind != "none":
        A = np.vstack([-np.sin(th), np.cos(th)]) * w @ phi.T  # rows: delta u(L) . e_x, e_y
        if kind == "normal":
            gdir = float(sol.end_guide)
            A = np.array([[-math.sin(gdir), math.cos(gdir)]]) @ A
        Z = null_space(A, rcond=1e-10)
        Q, M = Z.T @ Q @ Z, Z.T @ M @ Z
    return float(eigh(Q, M, eigvals_only=True, subset_by_index=[0, 0])[0])
