"""Peers measured by the speed-vs-error study: on the α = 2 planar cantilever (L = B = 1,
clamp at the origin along +x, dead tip force (0, −α, 0)) and, in 3D, on the clamped helix.

* ``solve_bvp``: scipy's collocation solver on the elastica ODE
  ``θ'' = α cos θ``, ``θ(0) = 0``, ``θ'(L) = 0``, ``x' = cos θ``, ``y' = sin θ``, from a
  straight start — what a user writes by hand per problem.
* ``slsqp``: ``scipy.optimize.minimize(method="SLSQP")`` on the same discrete energy as
  rodopt (planar angles, node clamp), with an analytic gradient, no CasADi.
* ``kirchhoff_solve_bvp``: the 3D peer — ``solve_bvp`` on the Kirchhoff equations of a
  rod clamped at both ends (the named ``helix``).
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


# --- 3D: the Kirchhoff equations by collocation (what a user writes without rodopt) ----

def _quat_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrices (m, 3, 3) of quaternions q = (w, x, y, z), shape (4, m), taken
    as unit (the ODE keeps |q| = 1)."""
    w, x, y, z = q
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1)], -2)


def _quat_of(R: np.ndarray) -> np.ndarray:
    """Quaternions (4, m) of rotation matrices (m, 3, 3), sign-continuous along m."""
    from scipy.spatial.transform import Rotation
    q = Rotation.from_matrix(R).as_quat()[:, [3, 0, 1, 2]].T  # scipy: (x, y, z, w)
    for k in range(1, q.shape[1]):
        if np.dot(q[:, k], q[:, k - 1]) < 0:
            q[:, k] *= -1
    return q


def kirchhoff_solve_bvp(reference, B: float, C: float, L: float, tol: float,
                        nodes: int = 11) -> dict:
    """``solve_bvp`` on the Kirchhoff equations of a rod clamped at both ends, without
    loads: 13 states — position x, material frame as a unit quaternion q (columns t, d2,
    d3), internal force n and moment m —

        x' = t,  q' = ½ q ⊗ (0, u),  n' = 0,  m' = −t × n,
        u = (m·t / C, m·d2 / B, m·d3 / B) in the material frame,

    with x, q given at s = 0 and x and the frame at s = L.  Started from the reference
    positions and frames at ``nodes`` points with n = m = 0 (rodopt's named ``helix``
    starts from the reference positions only).  Returns the solution's nodes at 201
    points, n(0), success, the message and the final mesh size."""
    s = np.linspace(0.0, L, nodes)
    F = reference.frames(s)
    q0 = _quat_of(F)
    X = reference.shape(s).T
    y0 = np.vstack([X, q0, np.zeros((6, nodes))])
    xa, xb = X[:, 0], X[:, -1]
    qa, qb = q0[:, 0], q0[:, -1]

    def f(_, y):
        R = _quat_matrix(y[3:7])
        t = R[:, :, 0].T
        mm = np.einsum("mji,jm->im", R, y[10:13])  # material components of m
        u = np.vstack([mm[0] / C, mm[1] / B, mm[2] / B])
        w, v = y[3], y[4:7]
        dq = 0.5 * np.vstack([-np.sum(v * u, axis=0), w * u + np.cross(v, u, axis=0)])
        return np.vstack([t, dq, np.zeros((3, y.shape[1])), -np.cross(t, y[7:10], axis=0)])

    def bc(ya, yb):
        w1, v1 = qb[0], -qb[1:]  # conj(qb) ⊗ q(L): its vector part vanishes at the clamp
        w2, v2 = yb[3], yb[4:7]
        rel = w1 * v2 + w2 * v1 + np.cross(v1, v2)
        return np.concatenate([ya[:3] - xa, ya[3:7] - qa, yb[:3] - xb, rel])

    sol = solve_bvp(f, bc, s, y0, tol=tol, bc_tol=tol, max_nodes=100000)
    S = np.linspace(0.0, L, 201)
    return {"positions": sol.sol(S)[:3].T, "s": S, "force": sol.sol(0.0)[7:10],
            "success": bool(sol.success), "message": sol.message, "nodes": int(sol.x.size)}
