"""Rotations for the 3D Kirchhoff references: quaternions and rotation matrices, rotations
about an axis, rotation vectors, and checked vectors and frames."""
from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from ._results import (
    Array,
    frozen,
)


def quat_matrix(q: Array) -> Array:
    """Rotation matrices (m, 3, 3) of quaternions ``q = (w, x, y, z)``, shape (4, m),
    normalised first (columns ``t, d2, d3``)."""
    q = np.asarray(q, dtype=float)
    w, x, y, z = q / np.sqrt(np.sum(q * q, axis=0))
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1)], -2)


def quat_of(R: Array) -> Array:
    """Unit quaternions (4, m) of rotation matrices (m, 3, 3), sign-continuous along m
    (Shepperd's method: the largest of the four squared components is taken first)."""
    R = np.asarray(R, dtype=float).reshape(-1, 3, 3)
    tr = np.trace(R, axis1=1, axis2=2)
    sq = np.stack([1 + tr, 1 + 2 * R[:, 0, 0] - tr, 1 + 2 * R[:, 1, 1] - tr, 1 + 2 * R[:, 2, 2] - tr], 1)
    out = np.empty((len(R), 4))
    for k, Rk in enumerate(R):
        i = int(np.argmax(sq[k]))
        c = 0.5 * math.sqrt(max(sq[k, i], 0.0))
        f = 0.25 / c
        if i == 0:
            v = [c, (Rk[2, 1] - Rk[1, 2]) * f, (Rk[0, 2] - Rk[2, 0]) * f, (Rk[1, 0] - Rk[0, 1]) * f]
        elif i == 1:
            v = [(Rk[2, 1] - Rk[1, 2]) * f, c, (Rk[0, 1] + Rk[1, 0]) * f, (Rk[0, 2] + Rk[2, 0]) * f]
        elif i == 2:
            v = [(Rk[0, 2] - Rk[2, 0]) * f, (Rk[0, 1] + Rk[1, 0]) * f, c, (Rk[1, 2] + Rk[2, 1]) * f]
        else:
            v = [(Rk[1, 0] - Rk[0, 1]) * f, (Rk[0, 2] + Rk[2, 0]) * f, (Rk[1, 2] + Rk[2, 1]) * f, c]
        out[k] = v
        if k and np.dot(out[k], out[k - 1]) < 0:
            out[k] *= -1
    if out[0, 0] < 0:
        out *= -1
    return out.T


def rotation_about(axis: ArrayLike, angle: ArrayLike) -> Array:
    """Rotation matrices (m, 3, 3) by ``angle`` (m,) about the unit vector ``axis`` (Rodrigues)."""
    k = np.asarray(axis, dtype=float)
    a = np.atleast_1d(np.asarray(angle, dtype=float))
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return (np.eye(3)[None] + np.sin(a)[:, None, None] * K[None]
            + (1.0 - np.cos(a))[:, None, None] * (K @ K)[None])


def rotation_vector(R: Array) -> Array:
    """Rotation vector (3,) of one rotation matrix (angle in [0, pi])."""
    q = quat_of(np.asarray(R)[None])[:, 0]
    vn = np.linalg.norm(q[1:])
    if vn == 0.0:
        return np.zeros(3)
    return 2.0 * math.atan2(vn, q[0]) * q[1:] / vn


def _vec(name: str, v: ArrayLike) -> Array:
    a = np.asarray(v, dtype=float).ravel()
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be a finite vector of shape (3,), got {v!r}")
    return frozen(a)


def _frame(name: str, F: ArrayLike) -> Array:
    """A proper rotation matrix (columns t, d2, d3), or ValueError naming ``name``."""
    R = np.asarray(F, dtype=float)
    if R.shape != (3, 3) or not np.all(np.isfinite(R)):
        raise ValueError(f"{name} must be a finite 3x3 matrix with columns t, d2, d3, got {F!r}")
    if np.max(np.abs(R.T @ R - np.eye(3))) > 1e-9 or np.linalg.det(R) < 0:
        raise ValueError(f"{name} must be orthonormal and right-handed (d3 = t x d2), got {F!r}")
    return frozen(quat_matrix(quat_of(R[None]))[0])  # projected onto SO(3) to round-off


def _unit(name: str, v: ArrayLike) -> Array:
    a = _vec(name, v)
    n = float(np.linalg.norm(a))
    if n == 0.0:
        raise ValueError(f"{name} must be a nonzero vector, got {v!r}")
    return frozen(a / n)


def _perp_basis(a: Array) -> tuple[Array, Array]:
    """Two unit vectors completing the unit ``a`` to a right-handed orthonormal basis."""
    e = np.eye(3)[int(np.argmin(np.abs(a)))]
    p1 = np.cross(a, e)
    p1 /= np.linalg.norm(p1)
    return p1, np.cross(a, p1)
