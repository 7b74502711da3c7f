"""Generic planar elastica by ``scipy.integrate.solve_bvp``, and by shooting.

The Kirchhoff equations of an inextensible, unshearable planar rod (Audoly & Pomeau 2010,
*Elasticity and Geometry*, ch. 3), with internal force ``n`` and moment ``m e_z`` the
action of the material at ``s+`` on the material at ``s-``, a uniform dead load ``q``
per length:

    x' = cos theta,  y' = sin theta,  theta' = m / B,
    m' = n_x sin theta - n_y cos theta      (m' + (u' x n)_z = 0),
    n' = -q,

with the bending energy ``int m^2 / 2B`` and ``int u ds`` (the work of ``q``) by
quadrature, all in units of ``L`` and ``B``. Each end is a :class:`ClampedEnd`
(position and angle), a :class:`PinnedEnd` (position, zero moment) or, at ``s = L``, a
:class:`FreeEnd` (dead force and moment). The constant (or, with ``q``, linear) internal
force ``n(s) = n(0) - q s`` enters through its two unknown start values, solve_bvp
parameters.

:func:`solve_planar_bvp` collocates (solve_bvp, ``tol <= 1e-10``); :func:`shoot_planar` is
the independent second method (``solve_ivp`` DOP853 at ``rtol = atol = 1e-12`` and
``scipy.optimize.root`` on the three unknown start values).

Extensions (keyword-only; without them both functions run exactly the original code):

* ``kappa_hat``: a natural curvature (number or callable of ``s``), ``theta' = kappa_hat +
  m / B``, bending energy ``int m^2 / 2B = 1/2 int B (theta' - kappa_hat)^2``;
* ``point_loads``: interior dead :class:`PointLoad` s (force and moment at a given arc
  length), where ``n`` and ``m`` jump, ``n(s+) = n(s-) - F``, ``m(s+) = m(s-) - M``. The
  rod is split there into segments, each mapped onto ``[0, 1]`` and stacked into one
  solve_bvp system with continuity conditions (collocation never straddles a jump);
  shooting integrates segment by segment;
* the end :class:`SlidingEnd`: on a frictionless straight guide, either moment free (a
  roller) or with its tangent angle held (a sliding clamp), with an optional dead force
  along the guide.

These return an :class:`~._extended.ExtendedPlanarSolution`.

The end conditions and point loads live in ``_ends``, the extended problem in
``_general_bvp``; this module keeps the original problem and the two entry points.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from types import MappingProxyType

import numpy as np
from numpy.typing import ArrayLike
from scipy.integrate import cumulative_trapezoid, solve_ivp
from scipy.optimize import root

from ._ends import _KIND, SOURCE, ClampedEnd, FreeEnd, PinnedEnd, PointLoad, SlidingEnd, Support, _pair
from ._general_bvp import _coarse_then_tight, _General, _shoot_general, _solve_general
from ._results import Array, PlanarSolution, check_positive, frozen, make_reactions

__all__ = ["ClampedEnd", "FreeEnd", "PinnedEnd", "PointLoad", "SlidingEnd", "shoot_planar",
           "solve_planar_bvp"]



class _Problem:
    """The nondimensional problem (lengths / L, moments L / B, forces L^2 / B).

    States ``y = (x, y, theta, m)``; the internal force ``n(s) = p - q s`` is linear, with
    ``p = n(0)`` the two unknown parameters.
    """

    def __init__(self, start: Support, end: Support, L: float, B: float, q: ArrayLike):
        if not isinstance(start, (ClampedEnd, PinnedEnd)):
            raise ValueError(f"start must be a ClampedEnd or a PinnedEnd, got {start!r}")
        if not isinstance(end, (ClampedEnd, PinnedEnd, FreeEnd)):
            raise ValueError(f"end must be a ClampedEnd, a PinnedEnd or a FreeEnd, got {end!r}")
        self.L, self.B = check_positive("L", L), check_positive("B", B)
        self.start, self.end = start, end
        self.q = np.array(_pair("q", q)) * L**3 / B
        self.p0 = np.array(start.position) / L
        if isinstance(end, FreeEnd):
            self.f_end = np.array(end.force) * L**2 / B
            self.m_end = end.moment * L / B
        else:
            self.pL = np.array(end.position) / L

    def force(self, s: Array, p: Array) -> tuple[Array, Array]:
        return p[0] - self.q[0] * s, p[1] - self.q[1] * s

    def rhs(self, s: Array, y: Array, p: Array) -> Array:
        c, sn = np.cos(y[2]), np.sin(y[2])
        nx, ny = self.force(s, p)
        return np.array([c, sn, y[3], nx * sn - ny * c])

    def jac(self, s: Array, y: Array, p: Array) -> tuple[Array, Array]:
        c, sn = np.cos(y[2]), np.sin(y[2])
        nx, ny = self.force(s, p)
        J = np.zeros((4, 4) + np.shape(s))
        J[0, 2], J[1, 2], J[2, 3], J[3, 2] = -sn, c, 1.0, nx * c + ny * sn
        Jp = np.zeros((4, 2) + np.shape(s))
        Jp[3, 0], Jp[3, 1] = sn, -c
        return J, Jp

    def ivp_rhs(self, s: float, y: Array, p: Array) -> Array:
        """``rhs`` augmented by ``U' = m^2/2``, ``X' = x``, ``Y' = y``."""
        return np.concatenate([self.rhs(s, y[:4], p), [0.5 * y[3] ** 2, y[0], y[1]]])

    def _end_rows(self) -> list[int]:
        if isinstance(self.end, FreeEnd):
            return [3]
        return [0, 1, 2 if isinstance(self.end, ClampedEnd) else 3]

    def start_residual(self, ya: Array) -> list[float]:
        last = ya[2] - self.start.angle if isinstance(self.start, ClampedEnd) else ya[3]
        return [ya[0] - self.p0[0], ya[1] - self.p0[1], last]

    def end_residual(self, yb: Array, p: Array) -> list[float]:
        if isinstance(self.end, FreeEnd):
            nx, ny = self.force(1.0, p)
            return [yb[3] - self.m_end, nx - self.f_end[0], ny - self.f_end[1]]
        last = yb[2] - self.end.angle if isinstance(self.end, ClampedEnd) else yb[3]
        return [yb[0] - self.pL[0], yb[1] - self.pL[1], last]

    def bc(self, ya: Array, yb: Array, p: Array) -> Array:
        return np.array(self.start_residual(ya) + self.end_residual(yb, p))

    def bc_jac(self, ya: Array, yb: Array, p: Array) -> tuple[Array, Array, Array]:
        Ja, Jb, Jp = np.zeros((6, 4)), np.zeros((6, 4)), np.zeros((6, 2))
        Ja[0, 0] = Ja[1, 1] = 1.0
        Ja[2, 2 if isinstance(self.start, ClampedEnd) else 3] = 1.0
        for i, j in enumerate(self._end_rows()):
            Jb[3 + i, j] = 1.0
        if isinstance(self.end, FreeEnd):
            Jp[4, 0] = Jp[5, 1] = 1.0
        return Ja, Jb, Jp

    def initial_state(self, z: Array) -> Array:
        """Augmented start state from the unknowns ``z = (m0 or theta0, n_x0, n_y0)``."""
        th, m0 = (self.start.angle, z[0]) if isinstance(self.start, ClampedEnd) else (z[0], 0.0)
        return np.array([self.p0[0], self.p0[1], th, m0, 0.0, 0.0, 0.0])

    def build(self, y_of_s: Callable[[Array], Array], p: Array, integrals: Array,
              method: str, diagnostics: dict) -> PlanarSolution:
        """Dimensional :class:`PlanarSolution` from the nondimensional solution.

        ``y_of_s`` maps s / L to the states (4, n); ``integrals`` = (U, X, Y) at s = L.
        """
        L, B = self.L, self.B
        sc = np.array([L, L, 1.0, B / L])
        y = lambda s: y_of_s(np.asarray(s) / L) * sc[:, None]  # noqa: E731
        force = lambda s: np.column_stack(self.force(np.asarray(s) / L, p)) * B / L**2  # noqa: E731
        ya, yb = y(np.array([0.0]))[:, 0], y(np.array([L]))[:, 0]
        na, nb = force([0.0])[0], force([L])[0]
        bend = integrals[0] * B / L
        work = (self.q * B / L**3) @ (integrals[1:3] * L**2)
        supports = {"start": (-na, [0.0, 0.0, -ya[3]])}
        if isinstance(self.end, FreeEnd):
            work += np.dot(self.end.force, yb[0:2]) + self.end.moment * yb[2]
        else:
            supports["end"] = (nb, [0.0, 0.0, yb[3]])
        return PlanarSolution(
            L=L, B=B, energy=float(bend - work), bending_energy=float(bend),
            load_work=float(work), tip=frozen([yb[0], yb[1], 0.0]), tip_angle=float(yb[2]),
            reactions=make_reactions(**supports),
            supports=(_KIND[type(self.start)], _KIND[type(self.end)]),
            source=SOURCE, method=method, diagnostics=MappingProxyType(diagnostics),
            _angle=lambda s: y(s)[2], _curvature=lambda s: y(s)[3] / B,
            _position=lambda s: y(s)[0:2].T, _force=force,
        )


def _guess_state(prob: _Problem, s: Array, theta: Array) -> Array:
    x = prob.p0[0] + cumulative_trapezoid(np.cos(theta), s, initial=0.0)
    y = prob.p0[1] + cumulative_trapezoid(np.sin(theta), s, initial=0.0)
    return np.vstack([x, y, theta, np.gradient(theta, s)])


def _integrals(sol: Callable[[Array], Array], mesh: Array) -> Array:
    """``(int m^2/2, int x, int y)`` over [0, 1] by 5-point Gauss–Legendre per mesh cell."""
    g, wg = np.polynomial.legendre.leggauss(5)
    h = np.diff(mesh)
    s = (mesh[:-1, None] + 0.5 * h[:, None] * (g + 1.0)).ravel()
    w = (0.5 * h[:, None] * wg).ravel()
    y = sol(s)
    return np.array([w @ (0.5 * y[3] ** 2), w @ y[0], w @ y[1]])


def solve_planar_bvp(
    start: Support,
    end: Support,
    L: float = 1.0,
    B: float = 1.0,
    q: ArrayLike = (0.0, 0.0),
    theta_guess: Callable[[Array], Array] | None = None,
    force_guess: ArrayLike = (0.0, 0.0),
    tol: float = 1e-10,
    max_nodes: int = 200_000,
    *,
    kappa_hat: float | Callable[[Array], Array] | None = None,
    point_loads: Sequence[PointLoad] = (),
) -> PlanarSolution:
    """Planar elastica equilibrium by collocation (``scipy.integrate.solve_bvp``).

    Parameters
    ----------
    start : ClampedEnd or PinnedEnd
        Support at ``s = 0``.
    end : ClampedEnd, PinnedEnd, FreeEnd or SlidingEnd
        Support or load at ``s = L``.
    L, B : float
        Length [m] and bending stiffness [N m^2].
    q : array_like, shape (2,)
        Uniform dead load per length [N/m].
    theta_guess : callable, optional
        ``theta_guess(s)`` [rad] for ``s`` in [0, L] (shape (n,) -> (n,)); selects the
        branch. Default: linear between clamp angles, else constant start angle.
    force_guess : array_like, shape (2,)
        Guess of the internal force ``n(0)`` [N].
    tol : float
        solve_bvp relative residual tolerance (at most 1e-10 for references); a first
        solve at 1e-5 provides the start and mesh of the tight one.
    max_nodes : int
        Mesh size limit of solve_bvp.
    kappa_hat : float or callable, optional
        Natural curvature [1/m] (positive curls counter-clockwise), a number or a
        vectorised ``kappa_hat(s)``; ``theta' = kappa_hat + m / B``.
    point_loads : sequence of PointLoad, optional
        Interior dead point loads (``0 < s < L``; loads at equal ``s`` are added).

    Returns
    -------
    PlanarSolution
        ``method = "solve_bvp"``; ``shape`` etc. use solve_bvp's C1 cubic interpolant
        (agrees with closed forms and shooting to ~1e-12 at tol 1e-10). With
        ``kappa_hat``, ``point_loads`` or a :class:`SlidingEnd`: an
        :class:`~._extended.ExtendedPlanarSolution` (the default guess then follows the
        natural shape ``theta = start angle + int kappa_hat``, corrected linearly to a
        held end angle).

    Raises
    ------
    RuntimeError
        If solve_bvp does not converge (status and message included).
    """
    if kappa_hat is not None or len(point_loads) > 0 or isinstance(end, SlidingEnd):
        return _solve_general(_General(start, end, L, B, q, kappa_hat, point_loads), theta_guess,
                              force_guess, tol, max_nodes)
    prob = _Problem(start, end, L, B, q)
    tol = check_positive("tol", tol)
    if int(max_nodes) != max_nodes or max_nodes < 10:
        raise ValueError(f"max_nodes must be an integer >= 10, got {max_nodes!r}")
    s = np.linspace(0.0, 1.0, 201)
    if theta_guess is None:
        a = start.angle if isinstance(start, ClampedEnd) else 0.0
        b = end.angle if isinstance(end, ClampedEnd) else a
        theta = a + (b - a) * s
    else:
        theta = np.asarray(theta_guess(s * prob.L), dtype=float)
        if theta.shape != s.shape or not np.all(np.isfinite(theta)):
            raise ValueError("theta_guess(s) must return finite angles of the shape of s")
    f0 = np.array(_pair("force_guess", force_guess)) * prob.L**2 / prob.B
    res = _coarse_then_tight(prob, s, _guess_state(prob, s, theta), f0, tol, max_nodes)
    diag = {"nodes": float(len(res.x)), "max_rms_residual": float(np.max(res.rms_residuals)),
            "niter": float(res.niter)}
    return prob.build(res.sol, res.p, _integrals(res.sol, res.x), "solve_bvp", diag)


def shoot_planar(
    start: Support,
    end: Support,
    unknowns: ArrayLike,
    L: float = 1.0,
    B: float = 1.0,
    q: ArrayLike = (0.0, 0.0),
    rtol: float = 1e-12,
    *,
    kappa_hat: float | Callable[[Array], Array] | None = None,
    point_loads: Sequence[PointLoad] = (),
) -> PlanarSolution:
    """Planar elastica equilibrium by shooting (``solve_ivp`` + ``scipy.optimize.root``).

    Parameters
    ----------
    start, end, L, B, q
        As in :func:`solve_planar_bvp`.
    unknowns : array_like, shape (3,)
        Initial guess of the unknown start values: ``(m(0) [N m], n_x(0), n_y(0) [N])``
        for a clamped start, ``(theta(0) [rad], n_x(0), n_y(0))`` for a pinned start.
    rtol : float
        Relative and absolute tolerance of the DOP853 integration (nondimensional).
    kappa_hat, point_loads
        As in :func:`solve_planar_bvp` (integration segment by segment between the loads).

    Returns
    -------
    PlanarSolution
        ``method = "shooting"``; ``shape`` etc. use the DOP853 dense output
        (an :class:`~._extended.ExtendedPlanarSolution` with the extensions).

    Raises
    ------
    RuntimeError
        If the root finder does not converge.
    """
    if kappa_hat is not None or len(point_loads) > 0 or isinstance(end, SlidingEnd):
        return _shoot_general(_General(start, end, L, B, q, kappa_hat, point_loads), unknowns, rtol)
    prob = _Problem(start, end, L, B, q)
    rtol = check_positive("rtol", rtol)
    z0 = np.asarray(unknowns, dtype=float).ravel()
    if z0.shape != (3,) or not np.all(np.isfinite(z0)):
        raise ValueError(f"unknowns must be 3 finite start values, got {unknowns!r}")
    z0 = z0 * np.array([1.0 if isinstance(start, PinnedEnd) else L / B, L**2 / B, L**2 / B])

    def integrate(z: Array, dense: bool = False):
        return solve_ivp(prob.ivp_rhs, (0.0, 1.0), prob.initial_state(z), method="DOP853",
                         rtol=rtol, atol=rtol, dense_output=dense, args=(z[1:],))

    sol = root(lambda z: prob.end_residual(integrate(z).y[:, -1], z[1:]), z0, method="hybr",
               options={"xtol": 1e-14})
    resid = float(np.max(np.abs(sol.fun)))
    if not resid <= 1e-10:  # nondimensional end residual; also catches nan
        raise RuntimeError(f"shooting did not converge (residual {resid:.2e}): {sol.message}")
    ivp = integrate(sol.x, dense=True)
    return prob.build(lambda s: ivp.sol(np.asarray(s))[:4], sol.x[1:], ivp.y[4:, -1],
                      "shooting", {"end_residual": float(resid), "nfev": float(sol.nfev)})
