"""Discrete geometry of a polygonal rod (paper, subsections "Discrete rods" and
"Bishop frame"): edges, lengths, unit tangents, turning angles, parallel transport and
the discrete Bishop frame, and the twist between two edge frames.

Arrays: nodes ``X`` have shape (N+1, 3), edges (N, 3), frames (N, 3, 3) with columns
(tangent, d2, d3).  The per-edge primitives (``transport``, ``frame_twist``) also work on
CasADi 3×1 columns.
"""
from __future__ import annotations

import math

import numpy as np

from . import _backend as bk

#: the cross product over the last axis, for numpy arrays and CasADi symbols alike
cross = bk.cross


def edges(X: np.ndarray) -> np.ndarray:
    """Edge vectors ``e_i = x_i − x_{i−1}``, shape (N, 3)."""
    X = np.asarray(X, dtype=float)
    return X[1:] - X[:-1]


def lengths(X: np.ndarray) -> np.ndarray:
    """Edge lengths ``r_i = |e_i|``, shape (N,)."""
    return np.linalg.norm(edges(X), axis=1)


def tangents(X: np.ndarray) -> np.ndarray:
    """Unit edge tangents ``t_i = e_i / r_i``, shape (N, 3)."""
    e = edges(X)
    return e / np.linalg.norm(e, axis=1)[:, None]


def turning_angles(X: np.ndarray) -> np.ndarray:
    """Turning angles ``ψ_i ∈ [0, π]`` between edges i and i+1, shape (N−1,).

    Computed as ``atan2(|t_i × t_{i+1}|, t_i·t_{i+1})``, accurate near 0 and π."""
    t = tangents(X)
    return np.arctan2(np.linalg.norm(np.cross(t[:-1], t[1:]), axis=1),
                      np.sum(t[:-1] * t[1:], axis=1))


def transport(v, ta, tb):
    """Parallel transport of ``v`` from unit tangent ``ta`` to unit tangent ``tb``.

    The rotation about ``ta × tb`` by the angle between them (Rodrigues):
    ``P v = (ta·tb) v + (ta×tb)×v + ((ta×tb)·v)/(1 + ta·tb) (ta×tb)``.
    Undefined only for a 180° turn (``ta·tb = −1``).
    """
    k = bk.cross(ta, tb)
    c = bk.dot(ta, tb)
    return bk.scale(c, v) + bk.cross(k, v) + bk.scale(bk.dot(k, v) / (1.0 + c), k)


def frame_twist(ta, da, tb, db):
    """Signed twist angle from frame (ta, da) to frame (tb, db), in (−π, π].

    The angle by which ``db`` is rotated about ``tb`` away from the parallel transport of
    ``da``; for frames given as Bishop frames rotated by angles ``φ_a``, ``φ_b`` it equals
    ``φ_b − φ_a`` (mod 2π).  Written without division: both atan2 arguments carry the
    positive factor ``1 + ta·tb``, so it is smooth for all but 180° turns.
    """
    c1 = 1.0 + bk.dot(ta, tb)
    # (1 + ta·tb) · P(da), valid for da ⟂ ta
    pd = bk.scale(c1, da) - bk.scale(bk.dot(tb, da), ta + tb)
    return bk.atan2(bk.dot(bk.cross(pd, db), tb), bk.dot(pd, db))


def perpendicular(v: np.ndarray) -> np.ndarray:
    """Unit vector(s) perpendicular to unit ``v`` ((3,) or (n, 3)): +z made perpendicular,
    or +x where ``v`` is within ~26° of the z axis (so the projection never degenerates)."""
    v = np.asarray(v, dtype=float)
    ref = np.where(np.abs(v[..., 2:3]) < 0.9, [0.0, 0.0, 1.0], [1.0, 0.0, 0.0])
    w = ref - np.sum(ref * v, axis=-1, keepdims=True) * v
    return w / np.linalg.norm(w, axis=-1, keepdims=True)


def bishop_frames(X: np.ndarray, d2_first=None) -> np.ndarray:
    """Discrete Bishop frames by parallel transport from the first edge.

    Parameters
    ----------
    X : (N+1, 3) array
        Nodes.
    d2_first : (3,) array, optional
        Second director of edge 1 (made perpendicular to ``t_1``); default: +z made
        perpendicular (or +x if ``t_1`` is along z).

    Returns
    -------
    (N, 3, 3) array
        Frames with columns (t_i, b2_i, b3_i), ``b3 = t × b2``.
    """
    t = tangents(X)
    if d2_first is None:
        b = perpendicular(t[0])
    else:
        ref = np.asarray(d2_first, dtype=float)
        b = ref - np.dot(ref, t[0]) * t[0]
        b /= np.linalg.norm(b)
    # the transport from edge 1 to edge i is the product of the per-node rotations;
    # compose them as unit quaternions with a prefix scan (log₂N vectorised steps)
    Q = _prefix_product(_transport_quaternions(t))
    bs = np.vstack([b, _quat_rotate(Q, b)])
    bs -= np.sum(bs * t, axis=1)[:, None] * t  # orthogonality against round-off
    bs /= np.linalg.norm(bs, axis=1)[:, None]
    return np.stack([t, bs, np.cross(t, bs)], axis=2)


def _transport_quaternions(t: np.ndarray) -> np.ndarray:
    """Unit quaternions (w, x, y, z) of the rotations taking t_i to t_{i+1}, (N−1, 4)."""
    w = 1.0 + np.sum(t[:-1] * t[1:], axis=1)
    q = np.column_stack([w, np.cross(t[:-1], t[1:])])
    return q / np.linalg.norm(q, axis=1)[:, None]


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product a ⊗ b (rotation b first, then a), batched (..., 4)."""
    aw, av = a[..., :1], a[..., 1:]
    bw, bv = b[..., :1], b[..., 1:]
    return np.concatenate([aw * bw - np.sum(av * bv, axis=-1, keepdims=True),
                           aw * bv + bw * av + np.cross(av, bv)], axis=-1)


def _prefix_product(q: np.ndarray) -> np.ndarray:
    """``P_i = q_i ⊗ … ⊗ q_1`` for all i (Hillis–Steele scan)."""
    P = q.copy()
    k = 1
    while k < len(P):
        P[k:] = _quat_mul(P[k:], P[:-k])
        P /= np.linalg.norm(P, axis=1)[:, None]
        k *= 2
    return P


def _quat_rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate vector ``v`` (3,) by each unit quaternion in ``q`` (n, 4)."""
    w, u = q[:, :1], q[:, 1:]
    c = np.cross(u, v)
    return v + 2.0 * w * c + 2.0 * np.cross(u, c)


def material_frames(X: np.ndarray, angles: np.ndarray, d2_first=None) -> np.ndarray:
    """Bishop frames rotated about each tangent by ``angles`` (shape (N,)), (N, 3, 3)."""
    B = bishop_frames(X, d2_first)
    c, s = np.cos(angles)[:, None], np.sin(angles)[:, None]
    out = B.copy()
    out[:, :, 1] = c * B[:, :, 1] + s * B[:, :, 2]
    out[:, :, 2] = -s * B[:, :, 1] + c * B[:, :, 2]
    return out


def frame_twists(frames: np.ndarray) -> np.ndarray:
    """Twist angles between consecutive frames, shape (N−1,), from (N, 3, 3) frames."""
    t, d = frames[:, :, 0], frames[:, :, 1]
    return frame_twist(t[:-1], d[:-1], t[1:], d[1:])


def curve_from_darboux(x0: np.ndarray, t0: np.ndarray, d0: np.ndarray, u: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Nodes (N+1, 3) of the curve whose material frame starts at (``t0``, ``d0``) and
    turns by the Darboux vector ``u`` (N, 3), given in material components (τ, κ2, κ3),
    over edges of lengths ``h`` (N,): each edge is straight along the frame's tangent at
    its start rotated by half its own turn (second order), the frame then rotated by the
    whole.  The rest shape of a naturally curved rod (for drawing)."""
    t, d = np.asarray(t0, float), np.asarray(d0, float)
    d = d - (d @ t) * t
    d /= np.linalg.norm(d)
    X = [np.asarray(x0, float)]
    for (tau, k2, k3), hi in zip(np.asarray(u, float), np.asarray(h, float)):
        F = np.column_stack([t, d, np.cross(t, d)])
        w = F @ np.array([tau, k2, k3]) * hi  # rotation vector in space
        Rh, R = _rotation(0.5 * w), _rotation(w)
        X.append(X[-1] + hi * (Rh @ t))
        t, d = R @ t, R @ d
    return np.array(X)


def _rotation(w: np.ndarray) -> np.ndarray:
    """Rotation matrix of the rotation vector ``w`` (Rodrigues)."""
    a = float(np.linalg.norm(w))
    if a < 1e-300:
        return np.eye(3)
    k = w / a
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + math.sin(a) * K + (1.0 - math.cos(a)) * (K @ K)


def writhe(X: np.ndarray) -> float:
    """The writhe of the polyline ``X`` (N+1, 3): the Gauss double integral over pairs of
    its edges, each pair's exact solid angle (Klenin & Langowski 2000, method 1a; edges
    sharing a node add nothing).  Continuous in the nodes except where two edges pass
    through each other, where it jumps by ±2 — which is what ``rodopt.continuation``
    uses it for.  O(N²) time and memory per call (in blocks of rows)."""
    P = np.asarray(X, dtype=float)
    n = len(P) - 1
    if n < 3:
        return 0.0
    a, b = P[:-1], P[1:]
    total = 0.0
    block = max(1, 2_000_000 // max(n, 1))
    for lo in range(0, n, block):
        i = np.arange(lo, min(n, lo + block))[:, None]
        j = np.arange(n)[None, :]
        keep = j > i + 1  # each unordered pair once, neighbours excluded
        ii, jj = np.broadcast_to(i, keep.shape)[keep], np.broadcast_to(j, keep.shape)[keep]
        if ii.size == 0:
            continue
        p1, p2, p3, p4 = a[ii], b[ii], a[jj], b[jj]
        r13, r14, r23, r24 = p3 - p1, p4 - p1, p3 - p2, p4 - p2

        def unit(v):
            nv = np.linalg.norm(v, axis=1)
            return v / np.where(nv > 0.0, nv, 1.0)[:, None]
        n1, n2 = unit(np.cross(r13, r14)), unit(np.cross(r14, r24))
        n3, n4 = unit(np.cross(r24, r23)), unit(np.cross(r23, r13))
        omega = sum(np.arcsin(np.clip(np.sum(u * v, axis=1), -1.0, 1.0))
                    for u, v in ((n1, n2), (n2, n3), (n3, n4), (n4, n1)))
        sign = np.sign(np.sum(np.cross(p4 - p3, p2 - p1) * r13, axis=1))
        total += float(np.sum(omega * sign))
    return 2.0 * total / (4.0 * math.pi)
