"""The extended planar BVP behind ``rodopt.references.bvp``'s keyword-only extensions: a
natural curvature, interior point loads (the rod cut into segments stacked into one
system) and a sliding end, solved by collocation and by shooting (see ``bvp``'s
module docstring for the equations)."""
from __future__ import annotations

from collections.abc import Callable, Sequence
from types import MappingProxyType

import numpy as np
from numpy.typing import ArrayLike
from scipy.integrate import cumulative_trapezoid, solve_bvp, solve_ivp
from scipy.optimize import root

from ._ends import _KIND, SOURCE, ClampedEnd, FreeEnd, PinnedEnd, PointLoad, SlidingEnd, Support, _pair
from ._extended import ExtendedPlanarSolution, _no_curvature
from ._results import Array, check_finite, check_positive, frozen, make_reactions, vec3


def natural_curvature_of(kappa_hat: float | Callable[[Array], Array]) -> Callable[[Array], Array]:
    """A vectorised natural curvature ``kappa_hat(s)`` [1/m] of a number or a callable."""
    if callable(kappa_hat):
        def kappa(s: Array) -> Array:
            s = np.asarray(s, dtype=float)
            try:
                v = kappa_hat(s)
            except TypeError:  # a scalar function: evaluate point by point
                v = np.vectorize(kappa_hat, otypes=[float])(s)
            v = np.array(np.broadcast_to(np.asarray(v, dtype=float), s.shape))
            if not np.all(np.isfinite(v)):
                raise ValueError("kappa_hat(s) must return finite curvatures")
            return v

        return kappa
    c = check_finite("kappa_hat", kappa_hat)
    return lambda s: np.full(np.shape(s), c)


class _General:
    """The extended nondimensional problem: natural curvature, point loads, sliding end.

    The rod is cut at the point loads into segments ``[sigma_j, sigma_j+1]`` (units of
    ``L``), each mapped onto ``t`` in [0, 1]; their states ``(x, y, theta, m)`` are stacked
    (rows ``4 j .. 4 j + 3``). ``n(s) = p - q s - cumF_j`` in segment ``j``.
    """

    def __init__(self, start: Support, end: Support | SlidingEnd, L: float, B: float, q: ArrayLike,
                 kappa_hat: float | Callable[[Array], Array] | None, point_loads: Sequence[PointLoad]):
        if not isinstance(start, (ClampedEnd, PinnedEnd)):
            raise ValueError(f"start must be a ClampedEnd or a PinnedEnd, got {start!r}")
        if not isinstance(end, (ClampedEnd, PinnedEnd, FreeEnd, SlidingEnd)):
            raise ValueError(f"end must be a ClampedEnd, a PinnedEnd, a FreeEnd or a SlidingEnd, "
                             f"got {end!r}")
        self.L, self.B = L, B = check_positive("L", L), check_positive("B", B)
        self.start, self.end = start, end
        self.q = np.array(_pair("q", q)) * L**3 / B
        self.p0 = np.array(start.position) / L
        self.kappa_dim = None if kappa_hat is None else natural_curvature_of(kappa_hat)
        merged: dict[float, list] = {}
        for pl in point_loads:
            if not isinstance(pl, PointLoad):
                raise ValueError(f"point_loads must hold PointLoad objects, got {pl!r}")
            if not 0.0 < pl.s < L:
                raise ValueError(f"PointLoad.s must lie strictly inside (0, L) = (0, {L}), got {pl.s!r}")
            acc = merged.setdefault(pl.s, [0.0, 0.0, 0.0])
            acc[0], acc[1], acc[2] = acc[0] + pl.force[0], acc[1] + pl.force[1], acc[2] + pl.moment
        self.loads = tuple((s, np.array(v[:2]), v[2]) for s, v in sorted(merged.items()))
        self.sigma = np.array([0.0, *(s / L for s, _, _ in self.loads), 1.0])
        self.h = np.diff(self.sigma)
        self.K = len(self.h)
        F = np.array([f for _, f, _ in self.loads]).reshape(-1, 2) * L**2 / B
        self.cumF = np.vstack([np.zeros(2), np.cumsum(F, axis=0)])
        self.dM = np.array([mo for _, _, mo in self.loads]) * L / B
        if isinstance(end, FreeEnd):
            self.f_end = np.array(end.force) * L**2 / B
            self.m_end = end.moment * L / B
        elif isinstance(end, SlidingEnd):
            self.pL = np.array(end.point) / L
            self.e = np.array([np.cos(end.direction), np.sin(end.direction)])
            self.f_end = end.force * L**2 / B
        else:
            self.pL = np.array(end.position) / L

    # -- pieces
    def kap(self, s: Array) -> Array:
        """Nondimensional natural curvature at nondimensional ``s``."""
        if self.kappa_dim is None:
            return np.zeros(np.shape(s))
        return self.L * self.kappa_dim(np.asarray(s) * self.L)

    def segment(self, s: Array) -> Array:
        return np.clip(np.searchsorted(self.sigma, s, side="right") - 1, 0, self.K - 1)

    def force(self, s: Array, p: Array, j: int | Array) -> Array:
        """``n`` (nondimensional) at ``s`` in segment ``j``, shape (..., 2)."""
        return p - np.multiply.outer(s, self.q) - self.cumF[j]

    def end_angle(self) -> float | None:
        if isinstance(self.end, ClampedEnd) or (isinstance(self.end, SlidingEnd) and self.end.angle is not None):
            return self.end.angle
        return None

    # -- collocation
    def rhs(self, t: Array, Y: Array, p: Array) -> Array:
        out = np.empty_like(Y)
        for j in range(self.K):
            s, h, y = self.sigma[j] + self.h[j] * t, self.h[j], Y[4 * j:4 * j + 4]
            c, sn = np.cos(y[2]), np.sin(y[2])
            n = self.force(s, p, j)
            out[4 * j:4 * j + 4] = h * np.array([c, sn, y[3] + self.kap(s), n[:, 0] * sn - n[:, 1] * c])
        return out

    def jac(self, t: Array, Y: Array, p: Array) -> tuple[Array, Array]:
        J = np.zeros((4 * self.K, 4 * self.K, len(t)))
        Jp = np.zeros((4 * self.K, 2, len(t)))
        for j in range(self.K):
            s, h, y, o = self.sigma[j] + self.h[j] * t, self.h[j], Y[4 * j:4 * j + 4], 4 * j
            c, sn = np.cos(y[2]), np.sin(y[2])
            n = self.force(s, p, j)
            J[o, o + 2], J[o + 1, o + 2], J[o + 2, o + 3] = -h * sn, h * c, h
            J[o + 3, o + 2] = h * (n[:, 0] * c + n[:, 1] * sn)
            Jp[o + 3, 0], Jp[o + 3, 1] = h * sn, -h * c
        return J, Jp

    def start_residual(self, ya: Array) -> list[float]:
        last = ya[2] - self.start.angle if isinstance(self.start, ClampedEnd) else ya[3]
        return [ya[0] - self.p0[0], ya[1] - self.p0[1], last]

    def end_residual(self, yb: Array, p: Array) -> list[float]:
        n = self.force(1.0, p, self.K - 1)
        end = self.end
        if isinstance(end, FreeEnd):
            return [yb[3] - self.m_end, n[0] - self.f_end[0], n[1] - self.f_end[1]]
        if isinstance(end, SlidingEnd):
            e = self.e
            off = -(yb[0] - self.pL[0]) * e[1] + (yb[1] - self.pL[1]) * e[0]
            last = yb[3] if end.angle is None else yb[2] - end.angle
            return [off, n @ e - self.f_end, last]
        last = yb[2] - end.angle if isinstance(end, ClampedEnd) else yb[3]
        return [yb[0] - self.pL[0], yb[1] - self.pL[1], last]

    def bc(self, Ya: Array, Yb: Array, p: Array) -> Array:
        r = self.start_residual(Ya[0:4])
        for j in range(self.K - 1):
            a, b = Ya[4 * j + 4:4 * j + 8], Yb[4 * j:4 * j + 4]
            r += [a[0] - b[0], a[1] - b[1], a[2] - b[2], a[3] - (b[3] - self.dM[j])]
        return np.array(r + self.end_residual(Yb[4 * self.K - 4:], p))

    def bc_jac(self, Ya: Array, Yb: Array, p: Array) -> tuple[Array, Array, Array]:
        nr, ns = 4 * self.K + 2, 4 * self.K
        Ja, Jb, Jp = np.zeros((nr, ns)), np.zeros((nr, ns)), np.zeros((nr, 2))
        Ja[0, 0] = Ja[1, 1] = 1.0
        Ja[2, 2 if isinstance(self.start, ClampedEnd) else 3] = 1.0
        for j in range(self.K - 1):
            for i in range(4):
                Ja[3 + 4 * j + i, 4 * j + 4 + i], Jb[3 + 4 * j + i, 4 * j + i] = 1.0, -1.0
        r, o, end = nr - 3, ns - 4, self.end
        if isinstance(end, FreeEnd):
            Jb[r, o + 3], Jp[r + 1, 0], Jp[r + 2, 1] = 1.0, 1.0, 1.0
        elif isinstance(end, SlidingEnd):
            Jb[r, o], Jb[r, o + 1] = -self.e[1], self.e[0]
            Jp[r + 1] = self.e
            Jb[r + 2, o + (3 if end.angle is None else 2)] = 1.0
        else:
            Jb[r, o], Jb[r + 1, o + 1] = 1.0, 1.0
            Jb[r + 2, o + (2 if isinstance(end, ClampedEnd) else 3)] = 1.0
        return Ja, Jb, Jp

    def stacked(self, sol: Callable[[Array], Array]) -> Callable[[Array], Array]:
        """States (4, n) at nondimensional ``s`` from the stacked solution ``sol(t)``."""
        def y_of_s(s: Array) -> Array:
            s = np.atleast_1d(np.asarray(s, dtype=float))
            j = self.segment(s)
            Y = sol((s - self.sigma[j]) / self.h[j])
            return np.take_along_axis(Y, 4 * j[None, :] + np.arange(4)[:, None], axis=0)

        return y_of_s

    def integrals(self, sol: Callable[[Array], Array], mesh: Array) -> Array:
        """``(int m^2/2, int x, int y)`` over [0, 1], 5-point Gauss–Legendre per mesh cell."""
        g, wg = np.polynomial.legendre.leggauss(5)
        dt = np.diff(mesh)
        t = (mesh[:-1, None] + 0.5 * dt[:, None] * (g + 1.0)).ravel()
        w = (0.5 * dt[:, None] * wg).ravel()
        Y = sol(t)
        out = np.zeros(3)
        for j in range(self.K):
            y = Y[4 * j:4 * j + 4]
            out += self.h[j] * np.array([w @ (0.5 * y[3] ** 2), w @ y[0], w @ y[1]])
        return out

    def guess(self, theta_guess: Callable[[Array], Array] | None, t: Array) -> Array:
        """Stacked initial states on the mesh ``t`` from ``theta_guess`` (or the default)."""
        s = self.sigma[:-1, None] + self.h[:, None] * t  # (K, n), nondimensional
        if theta_guess is None:
            sg = np.linspace(0.0, 1.0, 2001)
            Kh = cumulative_trapezoid(self.kap(sg), sg, initial=0.0)
            a = self.start.angle if isinstance(self.start, ClampedEnd) else 0.0
            b = self.end_angle()
            theta = a + np.interp(s, sg, Kh) + (0.0 if b is None else (b - a - Kh[-1]) * s)
        else:
            theta = np.asarray(theta_guess(s.ravel() * self.L), dtype=float)
            if theta.shape != (s.size,) or not np.all(np.isfinite(theta)):
                raise ValueError("theta_guess(s) must return finite angles of the shape of s")
            theta = theta.reshape(s.shape)
        flat_s, flat_th = s.ravel(), theta.ravel()
        x = self.p0[0] + cumulative_trapezoid(np.cos(flat_th), flat_s, initial=0.0)
        y = self.p0[1] + cumulative_trapezoid(np.sin(flat_th), flat_s, initial=0.0)
        Y = np.zeros((4 * self.K, len(t)))
        for j in range(self.K):
            sl = slice(j * len(t), (j + 1) * len(t))
            m = np.gradient(theta[j], s[j]) - self.kap(s[j])
            Y[4 * j:4 * j + 4] = np.vstack([x[sl], y[sl], theta[j], m])
        return Y

    # -- shooting
    def ivp_rhs(self, s: float, y: Array, p: Array, j: int) -> Array:
        c, sn = np.cos(y[2]), np.sin(y[2])
        n = self.force(s, p, j)
        return np.array([c, sn, y[3] + float(self.kap(s)), n[0] * sn - n[1] * c,
                         0.5 * y[3] ** 2, y[0], y[1]])

    def initial_state(self, z: Array) -> Array:
        th, m0 = (self.start.angle, z[0]) if isinstance(self.start, ClampedEnd) else (z[0], 0.0)
        return np.array([self.p0[0], self.p0[1], th, m0, 0.0, 0.0, 0.0])

    def integrate(self, z: Array, rtol: float, dense: bool = False) -> tuple[Array, list]:
        y, sols = self.initial_state(z), []
        for j in range(self.K):
            ivp = solve_ivp(self.ivp_rhs, (self.sigma[j], self.sigma[j + 1]), y, method="DOP853",
                            rtol=rtol, atol=rtol, dense_output=dense, args=(z[1:], j))
            sols.append(ivp.sol)
            y = ivp.y[:, -1].copy()
            if j < self.K - 1:
                y[3] -= self.dM[j]
        return y, sols

    def piecewise(self, sols: list) -> Callable[[Array], Array]:
        def y_of_s(s: Array) -> Array:
            s = np.atleast_1d(np.asarray(s, dtype=float))
            j = self.segment(s)
            out = np.empty((4, len(s)))
            for k in np.unique(j):
                out[:, j == k] = sols[k](s[j == k])[:4]
            return out

        return y_of_s

    # -- result
    def build(self, y_of_s: Callable[[Array], Array], p: Array, integrals: Array,
              method: str, diagnostics: dict) -> ExtendedPlanarSolution:
        L, B, end = self.L, self.B, self.end
        sc = np.array([L, L, 1.0, B / L])
        y = lambda s: y_of_s(np.asarray(s, dtype=float) / L) * sc[:, None]  # noqa: E731

        def force(s: Array) -> Array:
            s = np.asarray(s, dtype=float) / L
            return self.force(s, p, self.segment(s)) * B / L**2

        kd = self.kappa_dim
        natural = _no_curvature if kd is None else (lambda s: kd(np.asarray(s, dtype=float)))
        ya, yb = y(np.array([0.0]))[:, 0], y(np.array([L]))[:, 0]
        na, nb = force([0.0])[0], force([L])[0]
        bend = integrals[0] * B / L
        work = float((self.q * B / L**3) @ (integrals[1:3] * L**2))
        for s_i, F, M in self.loads:
            yi = y(np.array([s_i]))[:, 0]
            work += float(F @ yi[0:2] + M * yi[2])
        supports = {"start": (-na, [0.0, 0.0, -ya[3]])}
        guide = None
        if isinstance(end, FreeEnd):
            work += float(np.dot(end.force, yb[0:2]) + end.moment * yb[2])
            kind = "free"
        elif isinstance(end, SlidingEnd):
            fe = end.force * self.e
            work += float(fe @ yb[0:2])
            supports["end"] = (nb - fe, [0.0, 0.0, yb[3]])
            kind, guide = ("roller" if end.angle is None else "sliding clamp"), end.direction
        else:
            supports["end"] = (nb, [0.0, 0.0, yb[3]])
            kind = _KIND[type(end)]
        return ExtendedPlanarSolution(
            L=L, B=B, energy=float(bend - work), bending_energy=float(bend),
            load_work=float(work), tip=frozen([yb[0], yb[1], 0.0]), tip_angle=float(yb[2]),
            reactions=make_reactions(**supports), supports=(_KIND[type(self.start)], kind),
            source=SOURCE, method=method, diagnostics=MappingProxyType(diagnostics),
            point_loads=tuple((s_i, vec3(F), vec3([0.0, 0.0, M])) for s_i, F, M in self.loads),
            end_guide=guide, _natural_curvature=natural,
            _angle=lambda s: y(s)[2], _curvature=lambda s: y(s)[3] / B + natural(s),
            _position=lambda s: y(s)[0:2].T, _force=force,
        )


def _coarse_then_tight(prob, x: Array, y: Array, p: Array, tol: float, max_nodes: int):
    """``solve_bvp`` of ``prob`` (its ``rhs``, ``bc``, ``jac``, ``bc_jac``) from the mesh ``x``
    and states ``y`` with parameters ``p``: a coarse solve at ``max(tol, 1e-5)`` first (Newton
    far from the solution at 1e-10 refines the mesh needlessly, often past ``max_nodes``),
    then the tight one from it (``bc_tol = tol·1e-2``); ``RuntimeError`` if either fails."""
    res = solve_bvp(prob.rhs, prob.bc, x, y, p=p, fun_jac=prob.jac, bc_jac=prob.bc_jac,
                    tol=max(tol, 1e-5), max_nodes=max_nodes)
    if res.status == 0 and tol < 1e-5:
        res = solve_bvp(prob.rhs, prob.bc, res.x, res.y, p=res.p, fun_jac=prob.jac,
                        bc_jac=prob.bc_jac, tol=tol, bc_tol=tol * 1e-2, max_nodes=max_nodes)
    if res.status != 0:
        raise RuntimeError(f"solve_bvp did not converge (status {res.status}): {res.message}")
    return res


def _solve_general(prob: _General, theta_guess: Callable[[Array], Array] | None, force_guess: ArrayLike,
                   tol: float, max_nodes: int) -> ExtendedPlanarSolution:
    tol = check_positive("tol", tol)
    if int(max_nodes) != max_nodes or max_nodes < 10:
        raise ValueError(f"max_nodes must be an integer >= 10, got {max_nodes!r}")
    t = np.linspace(0.0, 1.0, 201)
    Y = prob.guess(theta_guess, t)
    f0 = np.array(_pair("force_guess", force_guess)) * prob.L**2 / prob.B
    res = _coarse_then_tight(prob, t, Y, f0, tol, max_nodes)
    diag = {"nodes": float(len(res.x)), "max_rms_residual": float(np.max(res.rms_residuals)),
            "niter": float(res.niter), "segments": float(prob.K)}
    return prob.build(prob.stacked(res.sol), res.p, prob.integrals(res.sol, res.x), "solve_bvp", diag)


def _shoot_general(prob: _General, unknowns: ArrayLike, rtol: float) -> ExtendedPlanarSolution:
    rtol = check_positive("rtol", rtol)
    L, B = prob.L, prob.B
    z0 = np.asarray(unknowns, dtype=float).ravel()
    if z0.shape != (3,) or not np.all(np.isfinite(z0)):
        raise ValueError(f"unknowns must be 3 finite start values, got {unknowns!r}")
    z0 = z0 * np.array([1.0 if isinstance(prob.start, PinnedEnd) else L / B, L**2 / B, L**2 / B])
    sol = root(lambda z: prob.end_residual(prob.integrate(z, rtol)[0], z[1:]), z0, method="hybr",
               options={"xtol": 1e-14})
    resid = float(np.max(np.abs(sol.fun)))
    if not resid <= 1e-10:  # nondimensional end residual; also catches nan
        raise RuntimeError(f"shooting did not converge (residual {resid:.2e}): {sol.message}")
    yend, sols = prob.integrate(sol.x, rtol, dense=True)
    return prob.build(prob.piecewise(sols), sol.x[1:], yend[4:], "shooting",
                      {"end_residual": float(resid), "nfev": float(sol.nfev), "segments": float(prob.K)})
