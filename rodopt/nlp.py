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
"""
from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass
from typing import Optional

import casadi as ca
import numpy as np

from . import energy as en
from . import status as st_
from . import geometry
from .model import PARAM_SIZES, Structure, param_slices

_CACHE: "OrderedDict[tuple, RodNLP]" = OrderedDict()
_CACHE_SIZE = 16


@dataclass
class EdgeState:
    """A configuration in nondimensional units (lengths / L).

    Attributes
    ----------
    dirs : (N, 3) array
        Unit edge tangents.
    d2 : (N, 3) array or None
        Unit directors perpendicular to ``dirs`` (framed model).
    r : (N,) array
        Edge lengths.
    x0 : (3,) array
        First node.
    sigma : (2,) array
        Slide coordinates of the start and end supports.
    theta : (N,) array or None
        Continuous tangent angles (planar model).
    """

    dirs: np.ndarray
    d2: Optional[np.ndarray]
    r: np.ndarray
    x0: np.ndarray
    sigma: np.ndarray
    theta: Optional[np.ndarray] = None

    @property
    def positions(self) -> np.ndarray:
        """Nodes, shape (N+1, 3)."""
        return np.vstack([self.x0, self.x0 + np.cumsum(self.r[:, None] * self.dirs, axis=0)])


class _Slices(dict):
    """``name -> p[slice]``, created on first access (a CasADi slice costs ~10 µs and most
    structures use a few of the parameters)."""

    def __init__(self, p, slices: dict) -> None:
        super().__init__()
        self._p, self._slices = p, slices

    def __missing__(self, name: str):
        v = self[name] = self._p[self._slices[name]]
        return v


def _cached(key, build):
    """LRU cache of built NLPs: (object, whether it was already built)."""
    if key in _CACHE:
        _CACHE.move_to_end(key)
        return _CACHE[key], True
    obj = _CACHE[key] = build()
    while len(_CACHE) > _CACHE_SIZE:
        _CACHE.popitem(last=False)
    return obj, False


def get_nlp(st: Structure, ipopt: dict, graph: str = "mx", jit: bool = False) -> tuple["RodNLP", bool]:
    """Return the cached NLP for ``st`` and ``ipopt`` options (and whether it was cached);
    ``jit``: compiled, through the on-disk cache of ``rodopt.compiled``."""
    def build():
        if jit:
            from .compiled import compiled_nlp
            return compiled_nlp([st], ipopt, graph)
        return RodNLP(st, ipopt, graph=graph)
    return _cached((st, tuple(sorted(ipopt.items())), graph, jit), build)


def run_solver(nlp, x0: np.ndarray, p: np.ndarray) -> tuple:
    """One IPOPT call of ``nlp`` (a RodNLP or StackedNLP) from ``x0`` under parameters
    ``p``: ``(x, lam_g, ipopt_stats, status)``.  An IPOPT/CasADi error becomes status
    ``error`` with NaN ``x`` (reported, never a crash of the session).  The bounds are
    converted to CasADi once, and the positional call skips the keyword dictionaries
    (~0.1 ms per solve)."""
    if not hasattr(nlp, "_bounds_dm"):
        nlp._bounds_dm = [ca.DM(b) for b in (nlp.lbx, nlp.ubx, nlp.lbg, nlp.ubg)]
    lbx, ubx, lbg, ubg = nlp._bounds_dm
    try:
        out = nlp.solver.call([ca.DM(x0), ca.DM(p), lbx, ubx, lbg, ubg, ca.DM(), ca.DM()])
    except RuntimeError as exc:
        ipstats = nlp.solver.stats()
        status = st_.make("error", str(exc).splitlines()[0][:200], ipstats.get("return_status", ""))
        return np.full(nlp.n_var, np.nan), np.zeros(nlp.n_con), ipstats, status
    ipstats = nlp.solver.stats()
    # outputs: x, f, g, lam_x, lam_g, lam_p (ca.nlpsol_out())
    return (out[0].full().reshape(-1), out[4].full().reshape(-1), ipstats,
            st_.from_ipopt(ipstats.get("return_status", "unknown")))


def split_post(v: np.ndarray, sizes: list) -> tuple:
    """Split a flat ``post`` vector into ``(E_bend, E_twist, W, x0, g, dL/dp)``."""
    o = np.cumsum([0] + sizes)
    return (float(v[0]), float(v[1]), float(v[2]), v[o[3]:o[4]], v[o[4]:o[5]], v[o[5]:o[6]])


def clear_cache() -> None:
    """Forget all built NLPs."""
    _CACHE.clear()


class RodNLP:
    """The symbolic NLP of one structure and its IPOPT solver.

    Parameters
    ----------
    st : Structure
    ipopt : dict or None
        IPOPT options (without the ``ipopt.`` prefix); None builds no solver.
    graph : {"mx", "sx"}
        CasADi graph type (MX: vectorised nodes, O(1) construction; SX: scalar graph).
    p : casadi.MX, optional
        A parameter symbol to share (the levels of a ``StackedNLP``).

    A compiled variant without the symbolic build is ``rodopt.compiled.CompiledNLP``.
    """

    def __init__(self, st: Structure, ipopt: Optional[dict], graph: str = "mx",
                 p: Optional[ca.MX] = None) -> None:
        self.st = st
        N, h = st.N, 1.0 / st.N
        # MX: vectorised operations are single graph nodes, so building is O(1) in N;
        # SX: scalar graph, cheaper per evaluation for small N
        S = ca.MX if graph == "mx" else ca.SX
        self._S = S
        pslc = param_slices()
        # p: a parameter symbol shared with other levels (StackedNLP)
        self.p = p = S.sym("p", sum(PARAM_SIZES.values())) if p is None else p
        P = _Slices(p, pslc)  # the named parameters, sliced on first use
        self.slices, self.lbx, self.ubx = self._layout(st)
        self.x = S.sym("x", int(self.lbx.size))
        V = {name: self.x[sl] for name, sl in self.slices.items()}
        lo, hi = st.free_range
        nf = hi - lo
        fixed_a, fixed_b = st.fixed_edges
        planar = st.model == "planar"

        # --- edge directions -------------------------------------------------------
        if planar:
            th = V["theta"]
            theta = ca.vertcat(*([P["angle_s"]] if fixed_a else []), th,
                               *([P["angle_e"]] if fixed_b else [])).T  # 1×N
            T = ca.vertcat(ca.cos(theta), ca.sin(theta))  # 2×N
            cos_int = ca.cos(theta[:, 1:] - theta[:, :-1])
            self.theta = theta
        else:
            Tf = ca.reshape(V["tangent"], 3, nf)
            T = ca.horzcat(*([P["tan_s"]] if fixed_a else []), Tf, *([P["tan_e"]] if fixed_b else []))
            cos_int = ca.sum1(T[:, :-1] * T[:, 1:])
        if st.model == "framed":
            Df = ca.reshape(V["director"], 3, nf)
            D = ca.horzcat(*([P["nor_s"]] if fixed_a else []), Df, *([P["nor_e"]] if fixed_b else []))

        # --- edge lengths ----------------------------------------------------------
        free_len = st.length_mode != "equal"
        if free_len:
            r = V["length"].T  # 1×N
        else:
            r = np.full((1, N), h)  # numpy: the equal-edge weights fold into constants
        lam = V["lambda"] if st.length_mode == "penalty" else 1.0

        # --- ends -----------------------------------------------------------------
        sig_s = V["sigma_s"] if st.start_slide else 0.0
        sig_e = V["sigma_e"] if st.end_slide else 0.0
        dim = st.dim
        if st.start == "free":
            x0 = V["x0"]
        else:
            x0 = P["pos_s"][:dim] + sig_s * P["slide_s"][:dim]
        xN = x0 + ca.sum2(ca.repmat(r, dim, 1) * T[:dim, :])

        # --- elastic energy (units B/L) ---------------------------------------------
        bend = ca.sum2(en.bend_node(cos_int, r[:, :-1], r[:, 1:], st.variant))
        ring = st.start == "ring"
        if ring:  # closure node between edge N and edge 1
            bend += en.bend_node(ca.dot(T[:, -1], T[:, 0]), r[:, -1], r[:, 0], st.variant)
        tw_terms = []
        for tag, at_start in (("s", True), ("e", False)):
            kind, form = (st.start, st.start_form) if at_start else (st.end, st.end_form)
            if kind != "clamp" or form != "node":
                continue
            k = 0 if at_start else N - 1
            if planar:
                c = ca.cos(theta[:, k] - P[f"angle_{tag}"])
            else:
                c = ca.dot(T[:, k], P[f"tan_{tag}"])
            bend += en.bend_half_cell(c, r[:, k], st.variant)
            if st.model == "framed":
                if at_start:
                    m = geometry.frame_twist(P["tan_s"], P["nor_s"], T[:, 0], D[:, 0])
                else:
                    m = geometry.frame_twist(T[:, -1], D[:, -1], P["tan_e"], P["nor_e"])
                tw_terms.append(en.twist_half_cell(m, r[:, k]))
        E_bend = 0.5 * lam**3 * bend
        if st.model == "framed":
            ta, da, tb, db = (ca.SX.sym(n, 3) for n in ("ta", "da", "tb", "db"))
            twf = ca.Function("twist", [ta, da, tb, db], [geometry.frame_twist(ta, da, tb, db)])
            m_int = twf.map(N - 1)(T[:, :-1], D[:, :-1], T[:, 1:], D[:, 1:])
            tw = ca.sum2(en.twist_node(m_int, r[:, :-1], r[:, 1:])) + sum(tw_terms)
            if ring:
                m_close = geometry.frame_twist(T[:, -1], D[:, -1], P["tan_s"], P["nor_e"])
                tw += en.twist_node(m_close, r[:, -1], r[:, 0])
            E_twist = 0.5 * P["twist_ratio"] * lam * tw
        else:
            E_twist = 0.0

        # --- work of dead loads -------------------------------------------------------
        W = ca.dot(P["force_s"][:dim], x0) + ca.dot(P["force_e"][:dim], xN)
        if st.end_moment:
            # a free end under a moment acts at the node: ghost tangent angle with a
            # half-cell bending term (otherwise the last half edge is straight and the
            # energy is only first order); the moment works on the ghost angle
            th_end = V["theta_end"]
            E_bend += 0.5 * lam**3 * en.bend_half_cell(ca.cos(th_end - theta[:, -1]), r[:, -1], st.variant)
            W += P["moment_e"] * th_end
            self.end_angle = th_end
        g, lbg, ubg = [], [], []
        if st.distributed:
            q = P["load"][:dim]
            if free_len:
                # Q_j = Σ_{i>=j} w_i (trapezoid weights): local recursion keeps the Hessian banded
                Q = V["load_weight"].T
                g += [Q[:, -1] - 0.5 * r[:, -1],
                      (Q[:, :-1] - Q[:, 1:] - 0.5 * (r[:, :-1] + r[:, 1:])).T]
                lbg += [0.0] * N
                ubg += [0.0] * N
                W += ca.dot(q, (Q[:, 0] + 0.5 * r[:, 0]) * x0
                            + ca.sum2(ca.repmat(Q * r, dim, 1) * T[:dim, :]))
            else:
                w = ca.DM(1.0 - (np.arange(1, N + 1) - 0.5) * h).T  # Σ_{i>=j} w_i, 1×N
                W += ca.dot(q, x0 + ca.sum2(ca.repmat(h * w, dim, 1) * T[:dim, :]))

        f = E_bend + E_twist - W

        # --- constraints ------------------------------------------------------------
        u0 = len(lbg)  # rows of the per-edge unit-vector constraints (see rodopt.stability)
        if not planar:
            g.append(ca.sum1(Tf * Tf).T - 1.0)
            lbg += [0.0] * nf
            ubg += [0.0] * nf
        if st.model == "framed":
            g += [ca.sum1(Df * Df).T - 1.0, ca.sum1(Tf * Df).T]
            lbg += [0.0] * (2 * nf)
            ubg += [0.0] * (2 * nf)
        self.unit_rows = slice(u0, len(lbg))
        if st.end != "free":
            g.append(xN - (P["pos_e"][:dim] + sig_e * P["slide_e"][:dim]))
            lbg += [0.0] * dim
            ubg += [0.0] * dim
        if ring:
            # gauge of the remaining symmetry (rigid rotation about edge 1 combined with a
            # uniform counter-rotation of the material frame): the node opposite edge 1
            # stays in the initial plane (a far node keeps the row well conditioned; a
            # near one is moved by the symmetry only by O(h)); its multiplier vanishes
            # at an equilibrium
            half = N // 2
            g.append(ca.dot(P["gauge"], ca.sum2(ca.repmat(r[:, :half], 3, 1) * T[:, :half])))
            lbg.append(0.0)
            ubg.append(0.0)
        if st.length_mode == "total":
            g.append(ca.sum2(r) - 1.0)
            lbg.append(0.0)
            ubg.append(0.0)
        elif st.length_mode == "penalty":
            alpha, beta = st.penalty
            s, mx = V["slack_len"], V["slack_max"]
            g += [lam - ca.sum2(r), lam - 1.0 - s, 1.0 - lam - s, (r - mx).T]
            lbg += [0.0, -np.inf, -np.inf] + [-np.inf] * N
            ubg += [0.0, 0.0, 0.0] + [0.0] * N
            f += 0.5 * (N**alpha * s + N**beta * mx)

        self.g = ca.vertcat(*g) if g else S(0, 1)
        self.f = f
        self.lbg, self.ubg = np.array(lbg, dtype=float), np.array(ubg, dtype=float)
        self.n_var, self.n_con = self.x.numel(), self.g.numel()
        if ipopt is not None:  # None: a level of a StackedNLP, which owns the solver
            # rodopt computes ∂L/∂p itself (reactions): CasADi's lam_p/lam_x are not needed
            opts = {"ipopt": dict(ipopt), "print_time": False, "calc_lam_p": False, "calc_lam_x": False}
            self.solver = ca.nlpsol("rodopt", "ipopt", {"x": self.x, "p": p, "f": f, "g": self.g}, opts)
        lam_g = S.sym("lam_g", self.n_con)
        lagr = f + (ca.dot(lam_g, self.g) if self.n_con else 0)
        # everything a Result needs after the solve, in one call: energies, work, first
        # node, constraint values, and ∂L/∂p (the reactions)
        outs = [E_bend, E_twist, W, x0, self.g, ca.gradient(lagr, p)]
        # one flat output: a single DM → numpy conversion per call (see post_values)
        self.post_sizes = [int(o.numel()) if hasattr(o, "numel") else 1 for o in outs]
        self.post_flat = ca.vertcat(*[ca.vec(o) if isinstance(o, S) else S(o) for o in outs])
        self._lam_g_sym, self._lagr = lam_g, lagr

    @property
    def post(self) -> ca.Function:
        """``(x, p, lam_g)`` → everything a Result needs, flat (split by ``post_values``);
        built on first use (the levels of a StackedNLP use the stack's own)."""
        if not hasattr(self, "_post"):
            self._post = ca.Function("post", [self.x, self.p, self._lam_g_sym], [self.post_flat])
        return self._post

    @staticmethod
    def _layout(st: Structure) -> tuple[dict, np.ndarray, np.ndarray]:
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
        slices, k = {}, 0
        for name, n, _, _ in rows:
            slices[name] = slice(k, k + n)
            k += n
        lb = np.concatenate([np.full(n, a) for _, n, a, _ in rows])
        ub = np.concatenate([np.full(n, b) for _, n, _, b in rows])
        return slices, lb, ub

    # --- packing ----------------------------------------------------------------
    def pack(self, s: EdgeState) -> np.ndarray:
        """The NLP vector of a configuration (projected onto the bounds)."""
        st, x = self.st, np.zeros(self.n_var)
        lo, hi = st.free_range
        sl = self.slices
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
        return np.clip(x, self.lbx, self.ubx)

    def unpack(self, x: np.ndarray, p: np.ndarray, x0: Optional[np.ndarray] = None) -> EdgeState:
        """The configuration of an NLP vector ``x`` under parameters ``p`` (``x0``: the
        first node if already evaluated)."""
        st, sl, N = self.st, self.slices, self.st.N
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
        d2 = None
        if "director" in sl:
            d2 = np.empty((N, 3))
            d2[lo:hi] = x[sl["director"]].reshape(-1, 3)
            if lo:
                d2[0] = p[ps["nor_s"]]
            if hi < N:
                d2[-1] = p[ps["nor_e"]]
        r = x[sl["length"]] if "length" in sl else np.full(N, 1.0 / N)
        sigma = np.array([x[sl["sigma_s"]][0] if "sigma_s" in sl else 0.0,
                          x[sl["sigma_e"]][0] if "sigma_e" in sl else 0.0])
        if x0 is None:
            x0 = self.post_values(x, p, np.zeros(self.n_con))[3]
        x0 = np.append(x0, 0.0) if len(x0) == 2 else np.asarray(x0, dtype=float)
        return EdgeState(dirs=dirs, d2=d2, r=np.array(r, dtype=float), x0=x0, sigma=sigma, theta=theta)

    def post_values(self, x: np.ndarray, p: np.ndarray, lam_g: np.ndarray) -> tuple:
        """Everything a Result needs, by one CasADi call: ``(E_bend, E_twist, W, x0, g,
        dL/dp)`` — three floats (units B/L) and three 1-D arrays."""
        return split_post(np.asarray(self.post(x, p, lam_g)).reshape(-1), self.post_sizes)

    def lagrangian_hessian(self) -> ca.Function:
        """``(x, p, lam_g) -> (∇²ₓL, ∇ₓg)`` as sparse matrices (built on first use)."""
        if not hasattr(self, "_hess"):
            H = ca.hessian(self._lagr, self.x)[0]
            J = ca.jacobian(self.g, self.x)
            self._hess = ca.Function("lagrangian_hessian", [self.x, self.p, self._lam_g_sym], [H, J])
        return self._hess
