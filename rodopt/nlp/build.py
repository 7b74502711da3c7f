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
symbols: ``variable_layout`` (names, sizes, bounds; ``rodopt.nlp.layout``),
``edge_directions``, ``edge_lengths``, ``end_points`` (``rodopt.nlp.kinematics``),
``elastic_energy`` and ``load_work`` (here), ``unit_constraints``,
``support_constraints`` and ``contact_constraints`` (``rodopt.nlp.constraints``).  A new
energy term, load or constraint is one more function (or one more branch inside the
function of its kind), and ``RodNLP`` only calls them.
"""
from __future__ import annotations

from functools import cached_property
from typing import NamedTuple, Optional

import casadi as ca
import numpy as np

from rodopt.discrete import energy as en
from rodopt.discrete import geometry

from . import numeric
from .constraints import Rows, contact_constraints, support_constraints, unit_constraints
from .end_loads import ROTATION_BOUND, end_load_parameters, end_load_work, ghost_frame
from .ipopt import bounds_arrays, expand_solver, solver_options
from .kinematics import (
    Directions,
    edge_directions,
    edge_lengths,
    end_points,
    node_position,
    spun_director,
    unit_directions,
)
from .layout import pack, unpack, variable_layout
from .parameters import (
    END_LOAD_SIZE,
    FIXED_SIZE,
    end_load_offset,
    natural_size,
    param_slices,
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


# --- the pure functions of the structure ------------------------------------------------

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


def load_work(st: Structure, V: dict, P: dict, dirs: Directions, r, x0, xN, rows: Rows):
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

        rows = Rows()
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

