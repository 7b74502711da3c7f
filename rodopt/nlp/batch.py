"""K points of one scene family in a single IPOPT call: a sweep's fixed cost per call
(IPOPT's set-up, CasADi's dispatch, rodopt's own work around it) paid once per K.

The points share one structure (the same supports, N, options; only numbers differ), so
their NLP is K copies of one point's NLP with their own variables and parameter blocks:
one CasADi ``map`` of the point's ``(f, g)`` — the Hessian and Jacobian are
block-diagonal, and IPOPT's work per iteration grows like K while its fixed cost does not.
A point is one structure (``RodNLP``) or the Richardson levels of one scene
(``StackedNLP``).  The post-processing function is mapped the same way: one CasADi call
gives every point's energies, constraints and multiplier-derived values.

The points are coupled only through IPOPT's shared iterations: a point that does not
converge stops the whole call, and the driver (``rodopt.batch.solve_many``) then solves
every point alone; a point that IPOPT accepts but rodopt's own checks refuse is solved
alone too.  What one point's result reports is therefore always that point's own check.
"""
from __future__ import annotations

from typing import NamedTuple

import casadi as ca
import numpy as np

from rodopt.discrete.geometry import cross

from . import numeric
from .build import PostValues
from .compiled import is_compiled, library_batch
from .ipopt import EXPAND_LIMIT, bounds_arrays, solver_options
from .parameters import param_slices
from .stack import split_levels


class BatchNLP:
    """K copies of one point's NLP ``base`` in one NLP (block-diagonal derivatives).

    Parameters
    ----------
    base : RodNLP, StackedNLP, CompiledNLP or CompiledStack
        One point's NLP: symbolic (``x``, ``p``, ``f``, ``g``, ``lam_g``, ``post``; the
        batch is one map of its graph, expanded to SX) or compiled (``library_batch``:
        the map of its library's functions and derivatives).
    K : int
        Number of points.
    ipopt : dict
        IPOPT options.

    Attributes
    ----------
    n_var, n_con : int
        Sizes of the batch (K × the point's).
    solver : casadi.Function
        The batch's ``nlpsol``.
    """

    def __init__(self, base, K: int, ipopt: dict) -> None:
        self.base, self.K = base, int(K)
        n, m = base.n_var, base.n_con
        self.n_var, self.n_con = n * K, m * K
        self.bounds = bounds_arrays(*(np.tile(getattr(base, k), K) for k in ("lbx", "ubx", "lbg", "ubg")))
        if is_compiled(base):  # the point's compiled functions, mapped (built in milliseconds)
            self.solver, self.post = library_batch(base, K, ipopt)
            self.point_sizes = (n, m, int(self.post.nnz_in(1)) // K)
            self.expanded = False
            return
        q = int(base.p.numel())
        self.point_sizes = (n, m, q)
        point = ca.Function("point", [base.x, base.p], [base.f, base.g])
        X, P = ca.MX.sym("x", n * K), ca.MX.sym("p", q * K)
        f, g = point.map(K)(ca.reshape(X, n, K), ca.reshape(P, q, K))
        # expanded to SX up to EXPAND_LIMIT variables (as a reused single NLP is): the batch's
        # gradient and Hessian then cost about half and a quarter of the MX map's (the
        # 16-point N = 16/32/64 cantilever: IPOPT call 6.6 → 4.8 ms), for 0.14 s of build
        # there and 2.3–2.7 s for 8 points of the framed 45° bend
        self.expanded = n * K <= EXPAND_LIMIT
        self.solver = ca.nlpsol("rodopt_batch", "ipopt",
                                {"x": X, "p": P, "f": ca.sum2(f), "g": ca.reshape(g, m * K, 1)},
                                {**solver_options(ipopt), "expand": self.expanded})
        self.post = (base.post.expand() if self.expanded else base.post).map(K)

    def post_values(self, x: np.ndarray, p: np.ndarray, lam_g: np.ndarray) -> list:
        """Every point's ``PostValues`` (a list per point of one per level for a stack),
        by one CasADi call; ``x``, ``p``, ``lam_g`` are the flat batch vectors."""
        n, m, q = self.point_sizes
        K = self.K
        out = numeric.call(self.post, [x, p, lam_g])[0].reshape(K, -1).T  # (rows, K)
        levels = getattr(self.base, "levels", None)
        if levels is None:
            return [PostValues.split(out[:, k], self.base.post_sizes) for k in range(K)]
        return [split_levels(levels, out[:, k]) for k in range(K)]


class LevelArrays(NamedTuple):
    """One level of every point of a batch (nondimensional; leading axis K)."""

    x: np.ndarray          #: the level's variables, (K, n)
    bending: np.ndarray    #: (K,)
    twist: np.ndarray      #: (K,)
    work: np.ndarray       #: (K,)
    x0: np.ndarray         #: first node, (K, 3)
    g: np.ndarray          #: constraint values, (K, m)
    dLdp: np.ndarray       #: ∂L/∂p, (K, n_p)
    dLdx: np.ndarray       #: ∇ₓL, (K, n)


def arrays_of(base, X: np.ndarray, out: np.ndarray) -> list:
    """Every level's ``LevelArrays`` of K points of ``base`` (a ``RodNLP`` or a
    ``StackedNLP``, symbolic or compiled): ``X`` (K, n) their variables, ``out`` (rows,
    K) their ``post`` outputs, one column per point."""
    K, n = X.shape
    levels = getattr(base, "levels", None) or [base]
    xsl = getattr(base, "x_slices", None) or [slice(0, n)]
    arrays, row = [], 0
    for lv, xs in zip(levels, xsl):
        o = row + np.cumsum([0] + list(lv.post_sizes))
        x0 = out[o[3]:o[4]].T
        if x0.shape[1] == 2:
            x0 = np.column_stack([x0, np.zeros(K)])
        arrays.append(LevelArrays(X[:, xs], out[0 + row], out[1 + row], out[2 + row], x0, out[o[4]:o[5]].T,
                                  out[o[5]:o[6]].T, out[o[6]:o[7]].T))
        row = o[7]
    return arrays


def angles_many(nlp, X: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Continuous tangent angles (K, N) of K points of a planar level ``nlp``: ``X``
    (K, n) its variables, ``p`` (K, n_p) the parameters (the fixed edges of edge clamps
    come from there, as in ``RodNLP.unpack``)."""
    st, sl, N = nlp.st, nlp.slices, nlp.st.N
    lo, hi = st.free_range
    ps = param_slices()
    theta = np.empty((len(X), N))
    theta[:, lo:hi] = X[:, sl["theta"]]
    if lo:
        theta[:, 0] = p[:, ps["angle_s"]][:, 0]
    if hi < N:
        theta[:, -1] = p[:, ps["angle_e"]][:, 0]
    return theta


def tangents_many(nlp, X: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Unit edge tangents (K, N, 3) of K points of a planar or spatial level ``nlp`` (no
    director variables); arguments as for ``angles_many``."""
    st, sl, N = nlp.st, nlp.slices, nlp.st.N
    K = len(X)
    if st.model == "planar":
        theta = angles_many(nlp, X, p)
        return np.stack([np.cos(theta), np.sin(theta), np.zeros((K, N))], axis=2)
    lo, hi = st.free_range
    ps = param_slices()
    t = np.empty((K, N, 3))
    t[:, lo:hi] = X[:, sl["tangent"]].reshape(K, -1, 3)
    if lo:
        t[:, 0] = p[:, ps["tan_s"]]
    if hi < N:
        t[:, -1] = p[:, ps["tan_e"]]
    return t


def spins_many(nlp, X: np.ndarray) -> np.ndarray:
    """The torque clamps' rotations (K, 2) (start, end; 0 where there is none) of K points
    of a level ``nlp``, as ``RodNLP.unpack`` reads them."""
    sl = nlp.slices
    out = np.zeros((len(X), 2))
    for k, tag in enumerate("se"):
        if f"spin_{tag}" in sl:
            out[:, k] = X[:, sl[f"spin_{tag}"]][:, 0]
    return out


def directors_many(nlp, X: np.ndarray, p: np.ndarray, spin: np.ndarray) -> np.ndarray:
    """The directors d2 (K, N, 3) of K points of a framed level ``nlp`` (as
    ``RodNLP.unpack``: an edge clamp's fixed edge carries its director turned by its
    spin); ``X`` (K, n), ``p`` (K, n_p), ``spin`` (K, 2) from ``spins_many``."""
    st, sl, N = nlp.st, nlp.slices, nlp.st.N
    lo, hi = st.free_range
    ps = param_slices()
    d2 = np.empty((len(X), N, 3))
    d2[:, lo:hi] = X[:, sl["director"]].reshape(len(X), -1, 3)
    for k, tag, fixed in ((0, "s", lo), (N - 1, "e", hi < N)):
        if fixed:
            t, n, a = p[:, ps[f"tan_{tag}"]], p[:, ps[f"nor_{tag}"]], spin[:, 0 if tag == "s" else 1, None]
            d2[:, k] = np.cos(a) * n + np.sin(a) * cross(t, n)
    return d2


def positions_many(nlp, a: LevelArrays, t: np.ndarray) -> np.ndarray:
    """Nodes (K, N+1, 3) of K points from their first nodes and tangents ``t``."""
    sl = nlp.slices
    r = a.x[:, sl["length"]] if "length" in sl else nlp.st.edge_fractions()[None]
    return np.concatenate([a.x0[:, None, :], a.x0[:, None, :] + np.cumsum(r[:, :, None] * t, axis=1)], axis=1)
