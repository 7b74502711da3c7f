"""Loads at a free end that act through its material frame: the semi-tangential moment
and a force through a rigid arm (``rodopt.Free(moment=..., moment_kind=..., arm=...)``).

Both need the frame of the end *section* (at the end node), not that of the last edge,
which lags it by half an edge (an O(h) error of the end rotation, and so a first-order
energy).  As a node clamp does, the free end carries a **ghost frame** ``R_g = [t_g, d_g,
t_g × d_g]`` at the end node with the node clamp's half-cell bending and twist terms
between the last edge and it (``elastic_energy``); unlike a clamp's, it is a variable.
It is parameterised by a rotation vector (3 variables ``end_rotation``, no constraint
rows) on a chart ``R_g = exp([ψ]×) R_ref``:

* ``semi-tangential``: ``R_ref`` is the start clamp's frame, so the chart's coordinate
  is the end rotation vector ``ψ`` of ``R_end R_start^T`` itself and the potential of the
  moment is ``−M·ψ`` — linear in the variables.  ``ψ`` is a variable, not a log map of the
  configuration, so it moves continuously through ``|ψ| = π`` (where the principal
  logarithm jumps): the rotation vector is tracked as the planar model tracks its end
  angle.  Its initial value is the rod's own rotation: the frames along the rod lifted
  continuously to unit quaternions (``lifted_rotation_vector``), which fixes the branch.
  The chart (and the potential) is defined for ``|ψ| < 2π``: at ``|ψ| = 2π`` every
  direction of ``ψ`` gives the identity, so a point there is never reported as a success
  (``rotation_failure``), and an inequality row ``|ψ| ≤ ROTATION_BOUND`` (inactive at
  an equilibrium) keeps IPOPT from running past it; a second keeps the section within
  90° of the last edge.  The end section may also turn a
  full turn about ψ more than the rod (the half cell's twist angle wraps at π) — same
  frames, lower −M·ψ: ``rotation_failure`` refuses such a point by comparing ψ with the
  rod's own lifted rotation.  From the straight default start IPOPT's first steps can
  land there (``docs/end-loads.md``): large moments are reached by continuation.
* ``arm`` (an arm without a semi-tangential moment): ``R_ref`` is the last edge's frame,
  so ``ψ`` is the half-edge rotation, O(h), a chart that never degenerates.

The work of the loads (``end_load_work``): ``M·ψ + F·(R_g a)`` with ``a`` the arm in the
end frame, added to the dead force's ``F·x_N``; so the potential ``−F·(x_N + R_g a) −
M·ψ`` is a smooth function of the variables and IPOPT's exact Hessian, and the reduced
Hessian of ``rodopt.nlp.stability``, contain its second derivatives (the load stiffness
of both loads) without further work.  Derivations and where a semi-tangential and a dead
moment agree: ``docs/end-loads.md``.
"""
from __future__ import annotations

import math
from typing import Optional

import casadi as ca
import numpy as np
from scipy.spatial.transform import Rotation

from .parameters import end_load_offset
from .structure import Structure

#: below this |ψ|² the rotation's coefficients come from their Taylor series
_TAYLOR_BELOW = 1e-2


def _series(s2, first: int):
    """``Σ_k (−s2)^k / (2k + first)!`` for k = 0..4 (error below 3e-18 for s2 < 1e-2)."""
    return sum((-s2) ** k / math.factorial(2 * k + first) for k in range(5))


def rotation_coefficients(psi):
    """``(sin a / a, (1 − cos a) / a²)`` with ``a = |ψ|`` for a CasADi 3-vector ``ψ``,
    smooth (with all derivatives) at ``ψ = 0``."""
    s2 = ca.dot(psi, psi)
    safe = ca.if_else(s2 < _TAYLOR_BELOW, 1.0, s2)
    a = ca.sqrt(safe)
    exact1 = ca.sin(a) / a
    exact2 = 2.0 * ca.sin(0.5 * a) ** 2 / safe
    small = s2 < _TAYLOR_BELOW
    return ca.if_else(small, _series(s2, 1), exact1), ca.if_else(small, _series(s2, 2), exact2)


def rotate(psi, v, coefficients=None):
    """``exp([ψ]×) v`` (Rodrigues), ψ and v CasADi 3-vectors."""
    f1, f2 = rotation_coefficients(psi) if coefficients is None else coefficients
    w = ca.cross(psi, v)
    return v + f1 * w + f2 * ca.cross(psi, w)


def end_load_parameters(e) -> dict:
    """The end-load block ``e`` (``parameters.END_LOAD_SIZE`` symbols at ``end_load_offset``):
    moment, arm, reference frame."""
    return {"moment": e[0:3], "arm": e[3:6], "ref_t": e[6:9], "ref_d": e[9:12]}


def ghost_frame(st: Structure, psi, E: dict, T, D) -> tuple:
    """``(t_g, d_g)``, the end node's frame on its chart (see the module doc); ``T, D``:
    the edges' tangents and directors (3 × N)."""
    if st.end_load == "semi-tangential":
        ref_t, ref_d = E["ref_t"], E["ref_d"]
    else:
        ref_t, ref_d = T[:, -1], D[:, -1]
    c = rotation_coefficients(psi)
    return rotate(psi, ref_t, c), rotate(psi, ref_d, c)


def end_load_work(st: Structure, psi, E: dict, force, tg, dg):
    """Work of the end loads beyond the dead force at the node (units B/L): ``M·ψ`` for a
    semi-tangential moment, ``F·(R_g a)`` for the arm ``a``."""
    W = ca.dot(force, E["arm"][0] * tg + E["arm"][1] * dg + E["arm"][2] * ca.cross(tg, dg))
    if st.end_load == "semi-tangential":
        W += ca.dot(E["moment"], psi)
    return W


def lifted_rotation_vector(dirs: np.ndarray, d2: np.ndarray) -> np.ndarray:
    """The rotation vector (3,) of the last edge's frame relative to the first, on the
    branch the rod itself selects: each frame relative to the first as a unit quaternion,
    its sign chosen continuous from edge to edge (consecutive frames differ by far less
    than π), so ``|ψ|`` runs continuously in [0, 2π] instead of jumping at π.

    Parameters
    ----------
    dirs, d2 : (N, 3)
        Unit tangents and directors (d2 made perpendicular here).
    """
    d2 = d2 - np.sum(d2 * dirs, axis=1)[:, None] * dirs
    d2 = d2 / np.linalg.norm(d2, axis=1)[:, None]
    F = np.stack([dirs, d2, np.cross(dirs, d2)], axis=2)
    q = Rotation.from_matrix(F @ F[0].T).as_quat()  # (x, y, z, w)
    # q_i · s_i with s_0 = +1 (q_0 is the identity, w = 1) and s_i = s_{i-1} sign(q_i · q_{i-1})
    signs = np.where(np.sum(q[1:] * q[:-1], axis=1) < 0.0, -1.0, 1.0)
    qe = q[-1] * np.prod(signs) * (1.0 if q[0, 3] >= 0.0 else -1.0)
    v, w = qe[:3], qe[3]
    n = float(np.linalg.norm(v))
    if n == 0.0:
        return np.zeros(3)
    return 2.0 * math.atan2(n, w) * v / n


#: the NLP keeps ``|ψ| ≤ ROTATION_BOUND`` (one inequality row, inactive at an
#: equilibrium): the potential −M·ψ decreases by 2π|M| each time ψ winds once more about
#: its own axis, which the discrete end's half cell can do (its twist angle wraps at π),
#: so without it a large first step may run away through the chart's singular sphere
ROTATION_BOUND = 2.0 * math.pi * (1.0 - 1e-3)
#: ``|ψ|`` at or beyond ``2π (1 − this)`` is not an equilibrium: the bound is active, or
#: the chart degenerates
_ROTATION_MARGIN = 2e-3


#: ψ and the rod's own lifted rotation agree to this (relative): they are the same rotation
_LIFT_TOL = 1e-6
#: the ghost frame may turn at most this far from the last edge's frame (radians): the
#: half cell's twist angle wraps at π, so a moment could otherwise unwind it by 2π.  The
#: NLP's row keeps the turn ≤ π/2; a point is refused a margin before it, so that a point
#: the row holds (active, an artificial support) is never a success, as for |ψ| above
_HALF_CELL_LIMIT = 0.5 * math.pi * (1.0 - _ROTATION_MARGIN)


def rotation_failure(st: Structure, slices: dict, x: np.ndarray, p: np.ndarray) -> Optional[str]:
    """Why the point ``x`` is not an equilibrium of the scene's end loads, or None: the end
    rotation reached ``|ψ| = 2π``, where the potential ``−M·ψ`` of a semi-tangential moment
    is not defined, or the ghost frame turned by more than 90° from the last edge (an
    aliased half cell: the discrete end has wrapped, not an equilibrium of the rod)."""
    if not st.end_load:
        return None
    o = end_load_offset(st)
    psi = np.asarray(x[slices["end_rotation"]], dtype=float)
    a = float(np.linalg.norm(psi))
    if st.end_load == "semi-tangential" and np.any(p[o:o + 3]) and a >= 2.0 * math.pi * (1.0 - _ROTATION_MARGIN):
        return (f"the end rotation |ψ| = {a:.6g} reached 2π, where the semi-tangential moment's potential "
                "−M·ψ is not defined (Free.moment_kind)")
    T = np.asarray(x[slices["tangent"]], dtype=float).reshape(-1, 3)
    D = np.asarray(x[slices["director"]], dtype=float).reshape(-1, 3)
    T = T / np.linalg.norm(T, axis=1)[:, None]
    D = D - np.sum(D * T, axis=1)[:, None] * T
    D = D / np.linalg.norm(D, axis=1)[:, None]
    last = np.column_stack([T[-1], D[-1], np.cross(T[-1], D[-1])])
    ref = last if st.end_load == "arm" else np.column_stack([p[o + 6:o + 9], p[o + 9:o + 12],
                                                             np.cross(p[o + 6:o + 9], p[o + 9:o + 12])])
    ghost = Rotation.from_rotvec(psi).as_matrix() @ ref
    turn = float(np.arccos(np.clip(0.5 * (np.trace(ghost @ last.T) - 1.0), -1.0, 1.0)))
    if turn > _HALF_CELL_LIMIT:
        return (f"the end section turned by {turn:.3g} rad against the last edge (π/2 or more over half "
                "an edge): the discrete end has wrapped; refine N")
    if st.end_load == "semi-tangential":
        # ψ must be the rod's own rotation: the frames from the start clamp along the edges
        # to the end section, lifted continuously; a ψ that has wound about its own axis
        # (the end section turning a full turn more than the rod) is a spurious point of
        # the chart, of lower −M·ψ
        lift = lifted_rotation_vector(np.vstack([ref[:, 0], T, ghost[:, 0]]),
                                      np.vstack([ref[:, 1], D, ghost[:, 1]]))
        if np.linalg.norm(lift - psi) > _LIFT_TOL * max(1.0, a):
            return (f"the end rotation ψ = {np.array2string(psi, precision=4)} is not the rod's own rotation "
                    f"{np.array2string(lift, precision=4)} (the end section wound about itself, a spurious point "
                    "of the rotation chart)")
    return None


def end_section_frame(nlp, x: np.ndarray, p: np.ndarray) -> Optional[np.ndarray]:
    """The end section's frame (3, 3), columns ``(t, d2, d3)``: the ghost frame of an NLP
    point ``x`` under parameters ``p`` (e.g. ``res.solution``'s), or None when the structure
    has no end load through the frame.  With an arm ``a`` the load point is
    ``x_N + R a``."""
    st = nlp.st
    if not st.end_load:
        return None
    o = end_load_offset(st)
    psi = np.asarray(x[nlp.slices["end_rotation"]], dtype=float)
    if st.end_load == "semi-tangential":
        t, d = p[o + 6:o + 9], p[o + 9:o + 12]
    else:
        t = np.asarray(x[nlp.slices["tangent"]], dtype=float)[-3:]
        d = np.asarray(x[nlp.slices["director"]], dtype=float)[-3:]
        t = t / np.linalg.norm(t)
        d = d - (d @ t) * t
        d = d / np.linalg.norm(d)
    return Rotation.from_rotvec(psi).as_matrix() @ np.column_stack([t, d, np.cross(t, d)])
