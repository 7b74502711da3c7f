"""Peers measured by the speed-vs-error study, on the α = 2 planar cantilever
(L = B = 1, clamp at the origin along +x, dead tip force (0, −α, 0)).

* ``solve_bvp``: scipy's collocation solver on the elastica ODE
  ``θ'' = α cos θ``, ``θ(0) = 0``, ``θ'(L) = 0``, ``x' = cos θ``, ``y' = sin θ``, from a
  straight start — what a user writes by hand per problem.
* ``slsqp``: ``scipy.optimize.minimize(method="SLSQP")`` on the same discrete energy as
  rodopt (planar angles, node clamp), with an analytic gradient, no CasADi.
"""
from __future__ import annotations

import numpy as np
from scipy.integrate import solve_bvp
from scipy.optimize import minimize


def cantilever_solve_bvp(alpha: float, tol: float, nodes: int = 11) -> np.ndarray:
    """Tip (x, y) of the tip-loaded cantilever by ``solve_bvp`` at tolerance ``tol``."""
    s = np.linspace(0.0, 1.0, nodes)

    def f(s, y):
        return np.vstack([np.cos(y[2]), np.sin(y[2]), y[3], alpha * np.cos(y[2])])

    def bc(ya, yb):
        return np.array([ya[0], ya[1], ya[2], yb[3]])

    y0 = np.vstack([s, np.zeros_like(s), np.zeros_like(s), np.zeros_like(s)])
    sol = solve_bvp(f, bc, s, y0, tol=tol, max_nodes=100000, bc_tol=tol)
    if not sol.success:
        raise RuntimeError(f"solve_bvp failed at tol={tol}: {sol.message}")
    return sol.sol(1.0)[:2]


def _energy_grad(theta: np.ndarray, alpha: float):
    """Discrete energy of the planar cantilever (node clamp at angle 0) and gradient."""
    N = len(theta)
    h = 1.0 / N
    d = np.diff(theta)
    E = np.sum(1.0 - np.cos(d)) / h + 2.0 * (1.0 - np.cos(theta[0])) / h \
        + alpha * h * np.sum(np.sin(theta))
    g = np.zeros(N)
    g[:-1] -= np.sin(d) / h
    g[1:] += np.sin(d) / h
    g[0] += 2.0 * np.sin(theta[0]) / h
    g += alpha * h * np.cos(theta)
    return E, g


def cantilever_slsqp(alpha: float, N: int, tol: float = 1e-12) -> tuple[np.ndarray, int]:
    """Tip and iterations of SLSQP on rodopt's discrete energy with N edges."""
    res = minimize(_energy_grad, np.zeros(N), args=(alpha,), jac=True, method="SLSQP",
                   options={"ftol": tol, "maxiter": 2000})
    h = 1.0 / N
    return np.array([h * np.sum(np.cos(res.x)), h * np.sum(np.sin(res.x))]), int(res.nit)
