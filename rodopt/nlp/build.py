"""The equilibrium NLP in CasADi, built once per ``Structure`` and reused for new numbers.

Variables are edge directions (tangent angles in the planar model; unit tangents, and
unit directors ``d2`` in the framed model), edge lengths in the free-edge modes, and a
few scalars (slide coordinates, a free start point, penalty slacks).  Positions are
``x_i = x_0 + Σ_{j≤i} r_j t_j``: they enter only the support rows and the (linear) work
of dead loads, so the Hessian of the Lagrangian is banded and the constraint Jacobian is
banded plus a few dense rows — one IPOPT iteration costs O(N).

Every numeric scene datum is an NLP parameter, so a second solve with the same structure
reuses the solver, and reactions come out exactly as ``∂L/∂p`` (envelope theorem: the
derivative of the optimal energy with respect to a support's position is the force the
support exerts; with respect to a rotation of its frame, the moment).

The NLP is assembled from pure functions of the structure, one per job, each returning
symbols: ``variable_layout`` (names, sizes, bounds), ``edge_directions``,
``edge_lengths``, ``end_points``, ``elastic_energy``, ``load_work`` and
``support_constraints``.  A new energy term, load or constraint is one more function
(or one more branch inside the function of its kind), and ``RodNLP`` only calls them.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any, NamedTuple, Optional

import casadi as ca
import numpy as np

from rodopt.discrete import energy as en
from rodopt.discrete import geometry

from . import numeric
from .end_loads import ROTATION_BOUND, end_load_parameters, end_load_work, ghost_frame, lifted_rotation_vector
from .ipopt import bounds_arrays, expand_solver, solver_options
from .parameters import (
    END_LOAD_SIZE,
    FIXED_SIZE,
    OBSTACLE_SIZE,
    end_load_offset,
    natural_size,
    param_slices,
    point_size,
    shared_size,
)
from .state import EdgeState
from .structure import Structure


class PostValues(NamedTuple):
    """Everything a Result needs from one NLP point (nondimensional: B = L = 1)."""

    bending: float       #: bending energy
    twist: float         #: twist energy
    work: float          #: work of the dead loads
    x0: np.ndarray       #: first node, (dim,)
    g: np.ndarray        #: constraint values, (n_con,)
    dLdp: np.ndarray     #: ∂L/∂p, the reactions' source, (n_p,)
    dLdx: np.ndarray     #: ∇ₓL, the stationarity residual, (n_var,)

    @classmethod
    def split(cls, v: np.ndarray, sizes: list) -> "PostValues":
        """Split a flat ``post`` vector (sizes of the seven parts) into its fields."""
        o = np.cumsum([0] + list(sizes))
        return cls(float(v[0]), float(v[1]), float(v[2]), v[o[3]:o[4]], v[o[4]:o[5]], v[o[5]:o[6]],
                   v[o[6]:o[7]])


class _Slices(dict):
    """``name -> p[slice]``, created on first access (a CasADi slice costs ~10 µs and most
    structures use a few of the parameters)."""

    def __init__(self, p, slices: dict) -> None:
        super().__init__()
        self._p, self._slices = p, slices

    def __missing__(self, name: str):
        v = self[name] = self._p[self._slices[name]]
        return v

    def vector(self, start: int, n: int):
        """``p[start:start+n]`` outside the named fixed block (interior points)."""
        return self._p[start:start + n]


class _Rows:
    """Constraint rows ``lb ≤ g ≤ ub`` collected in order."""

    def __init__(self) -> None:
        self.g: list = []
        self.lb: list = []
        self.ub: list = []
        self.gauge: Optional[slice] = None  # a ring's gauge rows (``ring_gauge``)

    def add(self, expr, n: int, lb=0.0, ub=0.0) -> None:
        self.g.append(expr)
        self.lb += list(lb) if isinstance(lb, list) else [lb] * n
        self.ub += list(ub) if isinstance(ub, list) else [ub] * n

    def __len__(self) -> int:
        return len(self.lb)


# --- the pure functions of the structure ------------------------------------------------

def variable_layout(st: Structure) -> tuple[dict, np.ndarray, np.ndarray]:
    """Names, slices and bounds of the NLP variables, in order."""
    N, h = st.N, 1.0 / st.N
    lo, hi = st.free_range
    nf = hi - lo
    inf = np.inf
    rows = []
    if st.model == "planar":
        rows.append(("theta", nf, -inf, inf))
    else:
        rows.append(("tangent", 3 * nf, -inf, inf))
    if st.model == "framed":
        rows.append(("director", 3 * nf, -inf, inf))
    if st.length_mode != "equal":
        rows.append(("length", N, 1e-3 * h, st.mesh_bound * h if st.length_mode == "total" else inf))
    if st.length_mode == "penalty":
        rows += [("lambda", 1, 1e-3, inf), ("slack_len", 1, 0.0, inf), ("slack_max", 1, 0.0, inf)]
    if st.start_slide:
        rows.append(("sigma_s", 1, -inf, inf))
    if st.end_slide:
        rows.append(("sigma_e", 1, -inf, inf))
    if st.start == "free":
        rows.append(("x0", st.dim, -inf, inf))
    if st.distributed and st.length_mode != "equal":
        rows.append(("load_weight", N, -inf, inf))
    if st.end_moment:
        rows.append(("theta_end", 1, -inf, inf))
    if st.start_torque:
        rows.append(("spin_s", 1, -inf, inf))
    if st.end_torque:
        rows.append(("spin_e", 1, -inf, inf))
    if st.end_load:  # the free end's ghost frame on its chart (rodopt.nlp.end_loads)
        rows.append(("end_rotation", 3, -inf, inf))
    for k, (_, slides) in enumerate(st.point_supports):
        if slides:
            rows.append((f"sigma_p{k}", 1, -inf, inf))
    if st.contact or st.self_contact:  # node positions as variables: contact rows stay local
        rows.append(("node", st.dim * N, -inf, inf))
    slices, k = {}, 0
    for name, n, _, _ in rows:
        slices[name] = slice(k, k + n)
        k += n
    lb = np.concatenate([np.full(n, a) for _, n, a, _ in rows])
    ub = np.concatenate([np.full(n, b) for _, n, _, b in rows])
    return slices, lb, ub


def spun_director(t, n, phi):
    """The director ``n`` (⟂ ``t``) turned by ``phi`` about ``t``: ``cos φ n + sin φ t × n``."""
    return ca.cos(phi) * n + ca.sin(phi) * ca.cross(t, n)


@dataclass
class Directions:
    """Edge directions of a structure, as symbols.

    Attributes
    ----------
    T : (dim, N)
        Unit tangents (planar: (cos θ, sin θ)).
    cos_int : (1, N−1)
        cos of the turning angle at the interior nodes.
    theta : (1, N) or None
        Tangent angles (planar model).
    Tf, Df : the free tangent / director variables as 3 × nf (spatial / framed).
    D : (3, N) or None
        Directors d2 (framed model).
    """

    T: Any
    cos_int: Any
    theta: Any = None
    Tf: Any = None
    Df: Any = None
    D: Any = None


def edge_directions(st: Structure, V: dict, P: dict) -> Directions:
    """Tangents (and directors) of all edges: the variables, with fixed edge-clamp edges
    taken from the parameters."""
    lo, hi = st.free_range
    nf = hi - lo
    fixed_a, fixed_b = st.fixed_edges
    if st.model == "planar":
        theta = ca.vertcat(*([P["angle_s"]] if fixed_a else []), V["theta"],
                           *([P["angle_e"]] if fixed_b else [])).T  # 1×N
        T = ca.vertcat(ca.cos(theta), ca.sin(theta))  # 2×N
        return Directions(T=T, cos_int=ca.cos(theta[:, 1:] - theta[:, :-1]), theta=theta)
    Tf = ca.reshape(V["tangent"], 3, nf)
    T = ca.horzcat(*([P["tan_s"]] if fixed_a else []), Tf, *([P["tan_e"]] if fixed_b else []))
    out = Directions(T=T, cos_int=ca.sum1(T[:, :-1] * T[:, 1:]), Tf=Tf)
    if st.model == "framed":
        out.Df = ca.reshape(V["director"], 3, nf)
        out.D = ca.horzcat(*([P["nor_s"]] if fixed_a else []), out.Df, *([P["nor_e"]] if fixed_b else []))
    return out


def unit_directions(st: Structure, dirs: Directions, P: dict) -> Directions:
    """The directions with unit tangents and unit directors ⟂ them (what the result
    reports), for evaluating the energy of the returned shape."""
    fixed_a, fixed_b = st.fixed_edges
    Tf = dirs.Tf / ca.repmat(ca.sqrt(ca.sum1(dirs.Tf * dirs.Tf)), 3, 1)
    T = ca.horzcat(*([P["tan_s"]] if fixed_a else []), Tf, *([P["tan_e"]] if fixed_b else []))
    out = Directions(T=T, cos_int=ca.sum1(T[:, :-1] * T[:, 1:]), Tf=Tf)
    if dirs.Df is not None:
        Df = dirs.Df - ca.repmat(ca.sum1(dirs.Df * Tf), 3, 1) * Tf
        out.Df = Df / ca.repmat(ca.sqrt(ca.sum1(Df * Df)), 3, 1)
        out.D = ca.horzcat(*([P["nor_s"]] if fixed_a else []), out.Df, *([P["nor_e"]] if fixed_b else []))
    return out


def edge_lengths(st: Structure, V: dict) -> tuple:
    """``(r, λ)``: edge lengths (1 × N; numpy constants with equal edges, so the weights
    fold into the graph) and the length ratio λ = ℓ/L (a variable in penalty mode)."""
    r = V["length"].T if st.length_mode != "equal" else st.edge_fractions()[None, :]
    return r, (V["lambda"] if st.length_mode == "penalty" else 1.0)


def end_points(st: Structure, V: dict, P: dict, dirs: Directions, r) -> tuple:
    """``(x_0, x_N)``: the first node (a variable at a free start, else the support's
    point moved along its slide) and the last, ``x_0 + Σ r_i t_i``."""
    dim = st.dim
    if st.start == "free":
        x0 = V["x0"]
    else:
        sig = V["sigma_s"] if st.start_slide else 0.0
        x0 = P["pos_s"][:dim] + sig * P["slide_s"][:dim]
    return x0, x0 + ca.sum2(ca.repmat(r, dim, 1) * dirs.T[:dim, :])


def _bend_projections(ta, da, tb, db):
    """``(κ·m2, κ·m3)·T`` at a node between frames (ta, da) and (tb, db): the discrete
    curvature binormal ``2 sin(ψ/2) (ta × tb)/|ta × tb|`` (the magnitude of the paper's
    sin² measure) on the averaged directors m2 = (da + db)/2, m3 = (ta × da + tb × db)/2."""
    kb = ca.cross(ta, tb) * ca.sqrt(2.0 / (1.0 + ca.sum1(ta * tb)))
    m2 = 0.5 * (da + db)
    m3 = 0.5 * (ca.cross(ta, da) + ca.cross(tb, db))
    return ca.sum1(kb * m2), ca.sum1(kb * m3)


def _shape_terms(k2T, k3T, T, K2, K3, beta, anisotropic: bool, natural: bool):
    """Anisotropy and natural curvature at nodes of weight ``T`` (units B2/L), with
    ``k2T, k3T`` the curvature components times T: the exact expansion of
    ``½ T [(κ2 − κ̂2)² + β(κ3 − κ̂3)²]`` minus the paper's ``½ T |κ|²``."""
    out = 0.0
    if anisotropic:
        out += 0.5 * (beta - 1.0) * ca.sum2(k3T * k3T / T)
    if natural:
        out += ca.sum2(-K2 * k2T - beta * K3 * k3T + 0.5 * T * (K2 * K2 + beta * K3 * K3))
    return out


def elastic_energy(st: Structure, V: dict, P: dict, dirs: Directions, r, ratio, K=None) -> tuple:
    """``(E_bend, E_twist)`` in units of B/L: the paper's Bend_i and Tor_i summed over the
    interior nodes, the half cells of node clamps (and of a moment-loaded free end), and
    the closure node of a ring; with ``K`` (the natural shape at the nodes, (N+1) × 3:
    κ̂2, κ̂3, τ̂) and anisotropy (``P["bend_ratio"]`` = B3/B2) the exact expansion of
    ``½ Σ T [(κ2 − κ̂2)² + β(κ3 − κ̂3)²] + ½ C Σ (m − τ̂ T)²/T`` around the paper's terms,
    which it leaves unchanged (so κ̂ = τ̂ = 0, β = 1 is the paper's energy exactly)."""
    N, planar, framed = st.N, st.model == "planar", st.model == "framed"
    T = dirs.T
    bend = ca.sum2(en.bend_node(dirs.cos_int, r[:, :-1], r[:, 1:], st.variant))
    ring = st.start == "ring"
    if ring:  # closure node between edge N and edge 1
        bend += en.bend_node(ca.dot(T[:, -1], T[:, 0]), r[:, -1], r[:, 0], st.variant)
    tw = 0.0
    shape = 0.0  # the natural-shape and anisotropy terms
    Tn = 0.5 * (r[:, :-1] + r[:, 1:])  # interior node weights, 1 × (N−1)
    K2 = K3 = Kt = None
    if K is not None:
        K2, K3, Kt = K[:, 0].T, K[:, 1].T, K[:, 2].T  # 1 × (N+1)
    beta = P["bend_ratio"] if st.anisotropic else 1.0
    if planar and K is not None:  # in-plane natural curvature at the interior nodes
        shape += ca.sum2(-2.0 * ca.sin(0.5 * (dirs.theta[:, 1:] - dirs.theta[:, :-1])) * K2[:, 1:N]
                         + 0.5 * Tn * K2[:, 1:N] ** 2)
    for tag, kind, form in (("s", st.start, st.start_form), ("e", st.end, st.end_form)):
        ghost = tag == "e" and bool(st.end_load)  # a free end's ghost frame (rodopt.nlp.end_loads)
        if not ghost and (kind != "clamp" or form != "node"):
            continue
        k = 0 if tag == "s" else N - 1
        c = ca.cos(dirs.theta[:, k] - P[f"angle_{tag}"]) if planar else ca.dot(T[:, k], P[f"tan_{tag}"])
        bend += en.bend_half_cell(c, r[:, k], st.variant)
        node, half = (0 if tag == "s" else N), 0.5 * r[:, k]
        if planar and K is not None:
            d = dirs.theta[:, k] - P["angle_s"] if tag == "s" else P["angle_e"] - dirs.theta[:, k]
            shape += -2.0 * ca.sin(0.5 * d) * K2[:, node] + 0.5 * half * K2[:, node] ** 2
        if framed:
            D = dirs.D
            frames = ((P["tan_s"], P["nor_s"], T[:, 0], D[:, 0]) if tag == "s"
                      else (T[:, -1], D[:, -1], P["tan_e"], P["nor_e"]))
            m = geometry.frame_twist(*frames)
            tw += en.twist_half_cell(m, r[:, k])
            if K is not None or st.anisotropic:
                k2T, k3T = _bend_projections(*frames)
                shape += _shape_terms(k2T, k3T, half, K2[:, node] if K is not None else 0.0,
                                      K3[:, node] if K is not None else 0.0, beta, st.anisotropic, K is not None)
            if K is not None:
                tw += -2.0 * Kt[:, node] * m + half * Kt[:, node] ** 2
    if st.end_moment:
        # a free end under a moment acts at the node: ghost tangent angle with a half-cell
        # bending term (otherwise the last half edge is straight and the energy is only
        # first order); the moment works on the ghost angle (``load_work``)
        bend += en.bend_half_cell(ca.cos(V["theta_end"] - dirs.theta[:, -1]), r[:, -1], st.variant)
        if K is not None:
            d = V["theta_end"] - dirs.theta[:, -1]
            shape += -2.0 * ca.sin(0.5 * d) * K2[:, N] + 0.25 * r[:, -1] * K2[:, N] ** 2
    E_bend = 0.5 * ratio**3 * bend
    if not framed:
        return E_bend + shape, 0.0
    D = dirs.D
    ta, da, tb, db = (ca.SX.sym(n, 3) for n in ("ta", "da", "tb", "db"))
    twf = ca.Function("twist", [ta, da, tb, db], [geometry.frame_twist(ta, da, tb, db)])
    m_int = twf.map(N - 1)(T[:, :-1], D[:, :-1], T[:, 1:], D[:, 1:])
    tw = ca.sum2(en.twist_node(m_int, r[:, :-1], r[:, 1:])) + tw
    if K is not None or st.anisotropic:
        pr = ca.Function("bend_projections", [ta, da, tb, db], list(_bend_projections(ta, da, tb, db)))
        k2T, k3T = pr.map(N - 1)(T[:, :-1], D[:, :-1], T[:, 1:], D[:, 1:])
        shape += _shape_terms(k2T, k3T, Tn, K2[:, 1:N] if K is not None else 0.0,
                              K3[:, 1:N] if K is not None else 0.0, beta, st.anisotropic, K is not None)
    if K is not None:
        # ½ Σ (m − τ̂T)²/T − ½ Σ m²/T = Σ (−τ̂ m + ½ τ̂² T); the 2× here cancels the ½ below
        tw += ca.sum2(-2.0 * Kt[:, 1:N] * m_int + Tn * Kt[:, 1:N] ** 2)
    if ring:  # edge N closes onto edge 1, whose director is turned by the total twist 2π·turns
        closure = (T[:, -1], D[:, -1], T[:, 0], spun_director(T[:, 0], D[:, 0], P["angle_e"]))
        m_close = geometry.frame_twist(*closure)
        tw += en.twist_node(m_close, r[:, -1], r[:, 0])
        Tc = 0.5 * (r[:, -1] + r[:, 0])
        if K is not None or st.anisotropic:
            k2T, k3T = _bend_projections(*closure)
            shape += _shape_terms(k2T, k3T, Tc, K2[:, N] if K is not None else 0.0,
                                  K3[:, N] if K is not None else 0.0, beta, st.anisotropic, K is not None)
        if K is not None:
            tw += -2.0 * Kt[:, N] * m_close + Tc * Kt[:, N] ** 2
    return E_bend + shape, 0.5 * P["twist_ratio"] * ratio * tw


def load_work(st: Structure, V: dict, P: dict, dirs: Directions, r, x0, xN, rows: _Rows):
    """Work of the dead loads (units B/L): end forces, a planar end moment on the ghost
    angle, and a uniform load ``∫ q·u ds`` by the trapezoid rule on the nodes (with free
    edge lengths its weights are variables tied by local rows, added to ``rows``)."""
    dim, N = st.dim, st.N
    W = ca.dot(P["force_s"][:dim], x0) + ca.dot(P["force_e"][:dim], xN)
    if st.end_moment:
        W += P["moment_e"] * V["theta_end"]
    if st.end_load:  # P["tan_e"], P["nor_e"] are the ghost frame (RodNLP)
        E = end_load_parameters(P.vector(end_load_offset(st), END_LOAD_SIZE))
        W += end_load_work(st, V["end_rotation"], E, P["force_e"], P["tan_e"], P["nor_e"])
        if st.end_load == "semi-tangential":
            # ψ stays in the potential's domain |ψ| < 2π, and the end section within 90° of
            # the last edge (trace of their relative rotation ≥ 1): both rows are inactive at
            # an equilibrium (the half cell turns by O(h)) and make it harder for IPOPT's
            # first steps to wind the section about itself (rodopt.nlp.end_loads)
            rows.add(ca.dot(V["end_rotation"], V["end_rotation"]), 1, lb=-np.inf, ub=ROTATION_BOUND**2)
            tg, dg, TN, DN = P["tan_e"], P["nor_e"], dirs.T[:, -1], dirs.D[:, -1]
            rows.add(ca.dot(tg, TN) + ca.dot(dg, DN) + ca.dot(ca.cross(tg, dg), ca.cross(TN, DN)), 1,
                     lb=1.0, ub=np.inf)
    for tag, on in (("s", st.start_torque), ("e", st.end_torque)):
        if on:  # a dead axial torque works on the clamp frame's rotation about its tangent
            W += P[f"torque_{tag}"] * V[f"spin_{tag}"]
    base = FIXED_SIZE
    for k, j in enumerate(st.point_loads):  # a point load works on its node
        W += ca.dot(P.vector(base + 3 * k, 3)[:dim], node_position(dim, x0, dirs, r, j))
    if not st.distributed:
        return W
    q, T = P["load"][:dim], dirs.T
    if st.length_mode != "equal":
        # Q_j = Σ_{i>=j} w_i (trapezoid weights): local recursion keeps the Hessian banded
        Q = V["load_weight"].T
        rows.add(ca.vertcat(Q[:, -1] - 0.5 * r[:, -1],
                            (Q[:, :-1] - Q[:, 1:] - 0.5 * (r[:, :-1] + r[:, 1:])).T), N)
        return W + ca.dot(q, (Q[:, 0] + 0.5 * r[:, 0]) * x0
                          + ca.sum2(ca.repmat(Q * r, dim, 1) * T[:dim, :]))
    if not st.spans:
        h = 1.0 / N
        w = ca.DM(1.0 - (np.arange(1, N + 1) - 0.5) * h).T  # Σ_{i>=j} w_i, 1×N
        return W + ca.dot(q, x0 + ca.sum2(ca.repmat(h * w, dim, 1) * T[:dim, :]))
    # unequal spans: trapezoid node weights w_j = (r_j + r_{j+1})/2, and edge i carries
    # r_i Σ_{j>=i} w_j of the load's work
    re = st.edge_fractions()
    wn = np.concatenate([[0.5 * re[0]], 0.5 * (re[:-1] + re[1:]), [0.5 * re[-1]]])
    tail = np.cumsum(wn[::-1])[::-1][1:]  # Σ_{j>=i} w_j for edges i = 1..N
    return W + ca.dot(q, x0 + ca.sum2(ca.repmat(ca.DM(re * tail).T, dim, 1) * T[:dim, :]))


def node_position(dim: int, x0, dirs: Directions, r, j: int):
    """Node ``j``: ``x_0 + Σ_{i<=j} r_i t_i`` (a dense row, like the end position)."""
    if j == 0:
        return x0
    return x0 + ca.sum2(ca.repmat(r[:, :j], dim, 1) * dirs.T[:dim, :j])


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


def contact_constraints(st: Structure, V: dict, P: dict, dirs: Directions, r, x0, rows: _Rows) -> tuple:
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


def unit_constraints(st: Structure, dirs: Directions, rows: _Rows) -> slice:
    """Per-edge unit tangents (and orthonormal directors); returns their rows (removed
    analytically by ``rodopt.nlp.stability``)."""
    u0 = len(rows)
    if st.model != "planar":
        rows.add(ca.sum1(dirs.Tf * dirs.Tf).T - 1.0, dirs.Tf.shape[1])
    if st.model == "framed":
        nf = dirs.Df.shape[1]
        rows.add(ca.vertcat(ca.sum1(dirs.Df * dirs.Df).T - 1.0, ca.sum1(dirs.Tf * dirs.Df).T), 2 * nf)
    return slice(u0, len(rows))


def ring_gauge(st: Structure, P: dict, dirs: Directions, r, x0, xN, rows: _Rows) -> None:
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
                        rows: _Rows):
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


# --- the NLP object ---------------------------------------------------------------------

class RodNLP:
    """The symbolic NLP of one structure and its IPOPT solver.

    Parameters
    ----------
    st : Structure
    ipopt : dict or None
        IPOPT options (without the ``ipopt.`` prefix); None builds no solver (a level of
        a ``StackedNLP``, which owns the solver).
    graph : {"mx", "sx"}
        CasADi graph type (MX: vectorised nodes, O(1) construction; SX: scalar graph).
    p : casadi.MX, optional
        A parameter symbol to share (the levels of a ``StackedNLP``).
    natural_offset : int, optional
        Where this level's natural-shape block starts in a shared ``p``.

    A compiled variant without the symbolic build is ``rodopt.nlp.compiled.CompiledNLP``;
    both satisfy what the rest of rodopt uses: ``st``, ``slices``, the bounds, ``n_var``,
    ``n_con``, ``unit_rows``, ``pack``, ``unpack``, ``post_values``,
    ``lagrangian_hessian`` and ``kkt_functions``.
    """

    def __init__(self, st: Structure, ipopt: Optional[dict], graph: str = "mx",
                 p: Optional[ca.MX] = None, natural_offset: Optional[int] = None) -> None:
        self.st = st
        S = ca.MX if graph == "mx" else ca.SX
        self.p = p = S.sym("p", shared_size(st) + natural_size(st)) if p is None else p
        P = _Slices(p, param_slices())  # the named parameters, sliced on first use
        # the natural shape at the nodes, (N+1) × 3 (κ̂2, κ̂3, τ̂), after the fixed block
        # (or at ``natural_offset`` in a stack of levels)
        K = None
        if st.natural:
            off = shared_size(st) if natural_offset is None else natural_offset
            K = ca.reshape(p[off:off + natural_size(st)], st.N + 1, 3)
        self.slices, self.lbx, self.ubx = variable_layout(st)
        self.x = S.sym("x", int(self.lbx.size))
        V = {name: self.x[sl] for name, sl in self.slices.items()}

        rows = _Rows()
        for tag, on in (("s", st.start_torque), ("e", st.end_torque)):
            if on:  # the clamp's director, turned by the variable angle about the tangent
                P[f"nor_{tag}"] = spun_director(P[f"tan_{tag}"], P[f"nor_{tag}"], V[f"spin_{tag}"])
        dirs = edge_directions(st, V, P)
        if st.end_load:  # the free end's frame: a ghost frame on its chart, as a node clamp's
            E = end_load_parameters(P.vector(end_load_offset(st), END_LOAD_SIZE))
            P["tan_e"], P["nor_e"] = ghost_frame(st, V["end_rotation"], E, dirs.T, dirs.D)
        r, ratio = edge_lengths(st, V)
        x0, xN = end_points(st, V, P, dirs, r)
        E_bend, E_twist = elastic_energy(st, V, P, dirs, r, ratio, K)
        W = load_work(st, V, P, dirs, r, x0, xN, rows)
        self.unit_rows = unit_constraints(st, dirs, rows)
        extra = support_constraints(st, V, P, dirs, r, ratio, x0, xN, rows)
        self.contact_rows, self.pair_rows = contact_constraints(st, V, P, dirs, r, x0, rows)
        self.f = f = E_bend + E_twist - W + extra

        self.g = ca.vertcat(*rows.g) if rows.g else S(0, 1)
        self.lbg, self.ubg = np.array(rows.lb, dtype=float), np.array(rows.ub, dtype=float)
        self.n_var, self.n_con = self.x.numel(), self.g.numel()
        self.ipopt, self.graph = ipopt, graph
        if ipopt is not None:
            self.solver = ca.nlpsol("rodopt", "ipopt", {"x": self.x, "p": p, "f": f, "g": self.g},
                                    solver_options(ipopt))
            self.bounds = bounds_arrays(self.lbx, self.ubx, self.lbg, self.ubg)
        self.lam_g = S.sym("lam_g", self.n_con)
        self.lagrangian = f + (ca.dot(self.lam_g, self.g) if self.n_con else 0)
        # everything a Result needs after the solve, in one call: energies, work, first
        # node, constraint values, ∂L/∂p (the reactions) and ∇ₓL (rodopt's own check of
        # stationarity); one flat output, so a single DM → numpy conversion per call
        # the reported energies are those of the returned shape: with unit-vector variables
        # the tangents are unit only to the solver's tolerance, and (1 − t·t') carries
        # that error times N² (a straight rod's bending energy came out −1e-8)
        if st.model != "planar":
            E_bend, E_twist = elastic_energy(st, V, P, unit_directions(st, dirs, P), r, ratio, K)
        # a ring's gauge is no support: a point is an equilibrium only if the gauge rows carry
        # nothing, so rodopt's stationarity check sees ∇ₓL without them (a gauge that holds
        # the ring against a net moment of the loads makes it fail: not a false success)
        free = self.lagrangian
        if rows.gauge is not None:
            free = free - ca.dot(self.lam_g[rows.gauge], self.g[rows.gauge])
        outs = [E_bend, E_twist, W, x0, self.g, ca.gradient(self.lagrangian, p),
                ca.gradient(free, self.x)]
        self.post_sizes = [int(o.numel()) if hasattr(o, "numel") else 1 for o in outs]
        self.post_flat = ca.vertcat(*[ca.vec(o) if isinstance(o, S) else S(o) for o in outs])

    @cached_property
    def post(self) -> ca.Function:
        """``(x, p, lam_g)`` → everything a Result needs, flat (split by ``post_values``);
        built on first use (the levels of a StackedNLP use the stack's own)."""
        return ca.Function("post", [self.x, self.p, self.lam_g], [self.post_flat])

    def expand(self) -> bool:
        """Rebuild the solver and ``post`` on the SX graph (``rodopt.nlp.ipopt.EXPAND_AFTER``:
        the cache does it for an NLP that is reused); False if not done."""
        return self.ipopt is not None and self.graph == "mx" and expand_solver(self, "rodopt")

    @cached_property
    def hessian_function(self) -> ca.Function:
        """``(x, p, lam_g) -> (∇²ₓL, ∇ₓg)`` as sparse matrices."""
        H = ca.hessian(self.lagrangian, self.x)[0]
        J = ca.jacobian(self.g, self.x)
        return ca.Function("lagrangian_hessian", [self.x, self.p, self.lam_g], [H, J])

    @cached_property
    def kkt_function(self) -> ca.Function:
        """``(x, p, λ, dp) -> (F, ∂F/∂p·dp)`` with ``F = [∇ₓL; g]`` (arclength continuation)."""
        F = ca.vertcat(ca.gradient(self.lagrangian, self.x), self.g)
        dp = type(self.p).sym("dp", self.p.numel())
        return ca.Function("kkt_residual", [self.x, self.p, self.lam_g, dp], [F, ca.jtimes(F, self.p, dp)])

    def lagrangian_hessian(self) -> ca.Function:
        return self.hessian_function

    def kkt_functions(self) -> ca.Function:
        return self.kkt_function

    # --- numeric methods (shared with rodopt.nlp.compiled through NumericLevel) ---------
    def pack(self, s: EdgeState) -> np.ndarray:
        return pack(self, s)

    def unpack(self, x: np.ndarray, p: np.ndarray, x0: Optional[np.ndarray] = None) -> EdgeState:
        return unpack(self, x, p, x0)

    def post_values(self, x: np.ndarray, p: np.ndarray, lam_g: np.ndarray) -> PostValues:
        """Everything a Result needs, by one CasADi call (see ``PostValues``)."""
        return PostValues.split(numeric.call(self.post, [x, p, lam_g])[0], self.post_sizes)

    def constraint_values(self, x: np.ndarray, p: np.ndarray) -> np.ndarray:
        """The constraint rows ``g`` at ``x``."""
        return self.post_values(x, p, np.zeros(self.n_con)).g


def pack(nlp, s: EdgeState) -> np.ndarray:
    """The NLP vector of a configuration (projected onto the bounds); ``nlp`` is any NLP
    with ``st``, ``slices``, ``n_var`` and the variable bounds."""
    st, x = nlp.st, np.zeros(nlp.n_var)
    lo, hi = st.free_range
    sl = nlp.slices
    if st.model == "planar":
        x[sl["theta"]] = s.theta[lo:hi]
    else:
        x[sl["tangent"]] = s.dirs[lo:hi].reshape(-1)
    if "director" in sl:
        x[sl["director"]] = s.d2[lo:hi].reshape(-1)
    if "length" in sl:
        x[sl["length"]] = s.r
    if "lambda" in sl:
        x[sl["lambda"]] = s.r.sum()
        x[sl["slack_len"]] = abs(s.r.sum() - 1.0)
        x[sl["slack_max"]] = s.r.max()
    if "load_weight" in sl:
        w = np.concatenate([0.5 * (s.r[:-1] + s.r[1:]), [0.5 * s.r[-1]]])
        x[sl["load_weight"]] = np.cumsum(w[::-1])[::-1]
    if "sigma_s" in sl:
        x[sl["sigma_s"]] = s.sigma[0]
    if "sigma_e" in sl:
        x[sl["sigma_e"]] = s.sigma[1]
    if "x0" in sl:
        x[sl["x0"]] = s.x0[: st.dim]
    if "theta_end" in sl:
        x[sl["theta_end"]] = s.theta[-1]
    if "end_rotation" in sl and st.end_load == "semi-tangential":
        x[sl["end_rotation"]] = lifted_rotation_vector(s.dirs, s.d2)  # the branch the rod selects
    if "node" in sl:
        x[sl["node"]] = s.positions[1:, : st.dim].reshape(-1)
    for k, tag in enumerate("se"):
        if f"spin_{tag}" in sl:
            x[sl[f"spin_{tag}"]] = 0.0 if s.spin is None else s.spin[k]
    return np.clip(x, nlp.lbx, nlp.ubx)


def unpack(nlp, x: np.ndarray, p: np.ndarray, x0: Optional[np.ndarray] = None) -> EdgeState:
    """The configuration of an NLP vector ``x`` under parameters ``p`` (``x0``: the first
    node if already evaluated)."""
    st, sl, N = nlp.st, nlp.slices, nlp.st.N
    lo, hi = st.free_range
    ps = param_slices()
    theta = None
    if st.model == "planar":
        theta = np.empty(N)
        theta[lo:hi] = x[sl["theta"]]
        if lo:
            theta[0] = p[ps["angle_s"]][0]
        if hi < N:
            theta[-1] = p[ps["angle_e"]][0]
        dirs = np.column_stack([np.cos(theta), np.sin(theta), np.zeros(N)])
    else:
        dirs = np.empty((N, 3))
        dirs[lo:hi] = x[sl["tangent"]].reshape(-1, 3)
        if lo:
            dirs[0] = p[ps["tan_s"]]
        if hi < N:
            dirs[-1] = p[ps["tan_e"]]
    spin = np.array([x[sl[f"spin_{tag}"]][0] if f"spin_{tag}" in sl else 0.0 for tag in "se"])
    d2 = None
    if "director" in sl:
        d2 = np.empty((N, 3))
        d2[lo:hi] = x[sl["director"]].reshape(-1, 3)
        for k, tag, fixed in ((0, "s", lo), (N - 1, "e", hi < N)):
            if fixed:  # an edge clamp's director, turned by its spin if it carries a torque
                t, n, a = p[ps[f"tan_{tag}"]], p[ps[f"nor_{tag}"]], spin[0 if tag == "s" else 1]
                d2[k] = np.cos(a) * n + np.sin(a) * np.cross(t, n)
    r = x[sl["length"]] if "length" in sl else st.edge_fractions()
    sigma = np.array([x[sl["sigma_s"]][0] if "sigma_s" in sl else 0.0,
                      x[sl["sigma_e"]][0] if "sigma_e" in sl else 0.0])
    if x0 is None:
        x0 = nlp.post_values(x, p, np.zeros(nlp.n_con)).x0
    x0 = np.append(x0, 0.0) if len(x0) == 2 else np.asarray(x0, dtype=float)
    return EdgeState(dirs=dirs, d2=d2, r=np.array(r, dtype=float), x0=x0, sigma=sigma, theta=theta,
                     spin=spin)
