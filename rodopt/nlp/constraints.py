"""The NLP's constraint rows (``lb ≤ g ≤ ub``, collected in order by ``Rows``): unit
directions, the end support and interior supports, the length rows, a ring's closure and
gauge, and contact with obstacles and with the rod itself (inequality rows)."""
from __future__ import annotations

from typing import Optional

import casadi as ca
import numpy as np

from .kinematics import Directions, node_position
from .parameters import FIXED_SIZE, OBSTACLE_SIZE, param_slices, point_size
from .structure import Structure


class Rows:
    """Constraint rows ``lb ≤ g ≤ ub`` collected in order."""

    def __init__(self) -> None:
        self.g: list = []
        self.lb: list = []
        self.ub: list = []
        self.gauge: Optional[slice] = None  # a ring's gauge rows (``ring_gauge``)

    def add(self, expr, n: int, lb=0.0, ub=0.0) -> None:
        """Append ``n`` rows.

        Parameters
        ----------
        expr : casadi symbol, (n, 1)
            The rows' values ``g``.
        n : int
            Their number.
        lb, ub : float or list of float
            Their bounds: one number for all ``n`` rows, or a list of ``n`` (``np.inf``
            for an inequality's open side).
        """
        self.g.append(expr)
        self.lb += list(lb) if isinstance(lb, list) else [lb] * n
        self.ub += list(ub) if isinstance(ub, list) else [ub] * n

    def __len__(self) -> int:
        return len(self.lb)


def _clearance(kind: str, Y, q, d, R, a):
    """Clearance of the points ``Y`` (3 × n) from an obstacle, (1 × n), ≈ the distance to
    its surface minus the rod radius ``a`` (squared forms, divided by twice the radius
    they compare with, so the gradient is the unit normal at contact and the multiplier
    is the force): smooth everywhere, also on a cylinder's axis or a sphere's centre."""
    n = Y.shape[1]
    v = Y - ca.repmat(q, 1, n)
    if kind == "plane":
        return ca.mtimes(d.T, v) - a
    if kind.startswith("cylinder"):
        v = v - ca.mtimes(d, ca.mtimes(d.T, v))
    rr = ca.sum1(v * v)
    if kind.endswith("_out"):
        return (rr - (R + a) ** 2) / (2.0 * (R + a))
    return ((R - a) ** 2 - rr) / (2.0 * (R - a))


def contact_constraints(st: Structure, V: dict, P: dict, dirs: Directions, r, x0, rows: Rows) -> tuple:
    """Non-penetration of the obstacles by the nodes, ``clearance ≥ 0`` (inequality rows);
    the node positions are variables tied by ``y_i = y_{i−1} + r_i t_i``.  Nodes suffice:
    the segment between two admissible nodes stays admissible for a half-space and for
    the inside of a tube or a sphere (convex regions), and cuts into a post or a sphere
    from outside by at most h²/(8R) — the order of the discretisation.  Nodes held by a
    support (a clamp or pin that does not slide) carry no row: the scene checked them.
    Returns the slices of the obstacle rows (obstacle-major: obstacle k, the i-th of
    ``contact_nodes(st)`` at ``k·len(nodes) + i``) and of the self-contact pair rows (in
    the order of ``st.self_pairs``), each None if absent."""
    if not (st.contact or st.self_contact):
        return None, None
    dim, N = st.dim, st.N
    Y = ca.reshape(V["node"], dim, N)  # nodes 1..N
    prev = ca.horzcat(x0, Y[:, :-1])
    rows.add(ca.vec(Y - prev - ca.repmat(r, dim, 1) * dirs.T[:dim, :]), dim * N)
    every = ca.horzcat(x0, Y)
    if st.self_pairs:
        # |y_i − y_j|² ≥ (2a)², divided by 4a so that the gradient is the unit direction
        # between the nodes at contact and the multiplier is the force
        i, j = (list(c) for c in zip(*st.self_pairs))
        d = every[:, i] - every[:, j]
        a2 = 2.0 * P["radius"]
        p0 = len(rows)
        rows.add((ca.sum1(d * d) - a2 * a2).T / (2.0 * a2), len(i), lb=0.0, ub=np.inf)
        pairs = slice(p0, len(rows))
    else:
        pairs = None
    if not st.contact:
        return None, pairs
    nodes = every[:, list(contact_nodes(st))]
    if dim == 2:
        nodes = ca.vertcat(nodes, 0.0 * nodes[0, :])
    a = P["radius"]
    base = FIXED_SIZE + point_size(st)
    c0 = len(rows)
    for k, kind in enumerate(st.contact):
        o = P.vector(base + OBSTACLE_SIZE * k, OBSTACLE_SIZE)
        g = _clearance(kind, nodes, o[0:3], o[3:6], o[6], a)
        rows.add(g.T, nodes.shape[1], lb=0.0, ub=np.inf)
    return slice(c0, len(rows)), pairs


def contact_nodes(st: Structure) -> tuple:
    """The nodes that carry contact rows: all but those a support holds in place."""
    held = set()
    if st.start in ("clamp", "pin") and not st.start_slide:
        held.add(0)
    if st.end in ("clamp", "pin") and not st.end_slide:
        held.add(st.N)
    held |= {j for j, slides in st.point_supports if not slides}
    return tuple(j for j in range(st.N + 1) if j not in held)


def unit_constraints(st: Structure, dirs: Directions, rows: Rows) -> slice:
    """Per-edge unit tangents (and orthonormal directors); returns their rows (removed
    analytically by ``rodopt.nlp.stability``)."""
    u0 = len(rows)
    if st.model != "planar":
        rows.add(ca.sum1(dirs.Tf * dirs.Tf).T - 1.0, dirs.Tf.shape[1])
    if st.model == "framed":
        nf = dirs.Df.shape[1]
        rows.add(ca.vertcat(ca.sum1(dirs.Df * dirs.Df).T - 1.0, ca.sum1(dirs.Tf * dirs.Df).T), 2 * nf)
    return slice(u0, len(rows))


def ring_gauge(st: Structure, P: dict, dirs: Directions, r, x0, xN, rows: Rows) -> None:
    """A ring's closure ``x_N = x_0`` and the gauge of its rigid motion, all at node 0:
    its position is the parameter ``x_0``; its tangent — ``r_1 t_N + r_N t_1``, the two
    edge tangents that meet there interpolated to it — lies along ``tan_s`` (2 rows); the
    node nearest arc length L/2 stays in the plane normal to ``gauge`` (the rotation about
    ``tan_s``; a far node keeps the row well conditioned); and edge 1's director does not
    spin about its tangent (the uniform spin of the material frame, a symmetry of an
    isotropic straight ring).  The tangent is held at the node, where a continuum
    reference holds it, so a loaded ring converges at O(h²) (holding edge 1 instead put
    the gauge h/2 away: O(h)).  Where the loads balance (no net force, and no net moment
    in the equilibrium's orientation) these rows carry no reaction (``gauge_reaction``);
    ``rows.gauge`` records them, and rodopt's stationarity check leaves their multipliers
    out (``RodNLP``), so a point that only the gauge holds is no success."""
    dim, T, n, t0 = st.dim, dirs.T, P["gauge"], P["tan_s"]
    rows.add(xN - x0, dim)
    g0 = len(rows)
    # t_N and t_1 are the tangents at −r_N/2 and r_1/2: interpolated to the node
    b = r[0, 0] * T[:, -1] + r[0, -1] * T[:, 0]
    rows.add(ca.vertcat(ca.dot(b, ca.cross(n, t0)), ca.dot(b, n)), 2)
    rows.add(ca.dot(n, node_position(dim, x0, dirs, r, ring_far_node(st)) - x0), 1)
    rows.add(ca.dot(dirs.D[:, 0], ca.cross(T[:, 0], P["nor_s"])), 1)
    rows.gauge = slice(g0, len(rows))


def ring_far_node(st: Structure) -> int:
    """The node of a ring nearest arc length L/2 (the gauge's plane row)."""
    return int(np.argmin(np.abs(st.node_fractions() - 0.5)))


def gauge_reaction(p: np.ndarray, dLdp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(force, moment)`` (3,) each, nondimensional (B/L², B/L), that a ring's gauge
    (``ring_gauge``) exerts, from ∂L/∂p of its parameters (envelope theorem, as for the
    reactions of supports): the force from its point, the moment about it from its
    directions (``Σ d × ∂L/∂d``).  A free ring is in equilibrium only where both vanish
    (to the solver's tolerance): a nonzero moment means the loads would turn it."""
    ps = param_slices()
    moment = sum(np.cross(p[ps[k]], dLdp[ps[k]]) for k in ("tan_s", "nor_s", "gauge"))
    return np.asarray(dLdp[ps["pos_s"]], dtype=float), np.asarray(moment, dtype=float)


def support_constraints(st: Structure, V: dict, P: dict, dirs: Directions, r, ratio, x0, xN,
                        rows: Rows):
    """The end support's position, a ring's gauge and the length rows; returns the
    penalty mode's extra objective (0 otherwise)."""
    dim, N = st.dim, st.N
    if st.end not in ("free", "ring"):
        sig = V["sigma_e"] if st.end_slide else 0.0
        rows.add(xN - (P["pos_e"][:dim] + sig * P["slide_e"][:dim]), dim)
    if st.start == "ring":
        ring_gauge(st, P, dirs, r, x0, xN, rows)
    base = FIXED_SIZE + 3 * len(st.point_loads)
    for k, (j, slides) in enumerate(st.point_supports):
        q, d = P.vector(base + 6 * k, 3)[:dim], P.vector(base + 6 * k + 3, 3)[:dim]
        target = q + V[f"sigma_p{k}"] * d if slides else q
        rows.add(node_position(dim, x0, dirs, r, j) - target, dim)
    if st.length_mode == "total":
        rows.add(ca.sum2(r) - 1.0, 1)
    elif st.length_mode == "penalty":
        alpha, beta = st.penalty
        s, mx = V["slack_len"], V["slack_max"]
        rows.add(ca.vertcat(ratio - ca.sum2(r), ratio - 1.0 - s, 1.0 - ratio - s, (r - mx).T), 3 + N,
                 lb=[0.0, -np.inf, -np.inf] + [-np.inf] * N, ub=[0.0] * (3 + N))
        return 0.5 * (N**alpha * s + N**beta * mx)
    return 0.0
