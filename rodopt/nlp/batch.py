"""K points of one scene family in a single IPOPT call: a sweep's fixed cost per call
(IPOPT's set-up, CasADi's dispatch, rodopt's own work around it) paid once per K.

The points share one structure (the same supports, N, options; only numbers differ), so
their NLP is K copies of one point's NLP with their own variables and parameter blocks:
CasADi maps of the point's functions and derivatives — the Hessian and Jacobian are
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
from .compiled import POINT_FUNCTIONS, is_compiled, library_functions
from .ipopt import bounds_arrays, solver_options
from .parameters import param_slices
from .stack import split_levels


class BatchNLP:
    """K copies of one point's NLP ``base`` in one NLP (block-diagonal derivatives).

    IPOPT calls the point's own functions and derivatives (``point_functions``: those of
    its solver expanded to SX, or of its compiled library), mapped over the K points
    (``mapped_solver``): nothing is differentiated for the batch, so a batch of any K
    builds in milliseconds, and the K points' SX evaluations are the same instructions as
    K expanded copies of the point's graph (which cost ≈ 12 ms a point to build: 0.6 s
    for 48 points of the N = 16/32/64 cantilever, 1.8–2.8 s for 8 of the 45° bend).

    Parameters
    ----------
    base : RodNLP, StackedNLP, CompiledNLP or CompiledStack
        One point's NLP: symbolic (``x``, ``p``, ``f``, ``g``, ``post``) or compiled.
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
    post : casadi.Function
        The point's ``post`` mapped over the K points.
    expanded : bool
        Whether the point's functions are SX (its expanded graph).
    """

    def __init__(self, base, K: int, ipopt: dict) -> None:
        self.base, self.K = base, int(K)
        n, m = base.n_var, base.n_con
        self.n_var, self.n_con = n * K, m * K
        self.bounds = bounds_arrays(*(np.tile(getattr(base, k), K) for k in ("lbx", "ubx", "lbg", "ubg")))
        fns, post, self.expanded = point_functions(base)
        self.point_sizes = (n, m, int(post.nnz_in(1)))
        self.solver = mapped_solver(fns, K, ipopt)
        self.post = post.map(K)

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


def point_functions(base) -> tuple:
    """``(functions, post, expanded)`` of one point's NLP ``base``: its solver's
    ``POINT_FUNCTIONS`` by name (those IPOPT uses: no ``nlp_hess_l`` under a Hessian
    approximation), its ``post``, and whether they are SX.  A compiled point's come from
    its library; a symbolic point is first expanded to SX (``expand``: up to
    ``EXPAND_LIMIT`` variables and where every operation has an SX form, once — the
    cache does it anyway for an NLP that is reused, and a batch's is), otherwise its MX
    graph's functions are mapped."""
    if is_compiled(base):
        fns, post = library_functions(base)
        return fns, post, False
    if hasattr(base, "expand"):
        base.expand()
    solver = base.solver
    fns = {name: solver.get_function(name) for name in POINT_FUNCTIONS if solver.has_function(name)}
    return fns, base.post, base.post.is_a("SXFunction")


def mapped_solver(fns: dict, K: int, ipopt: dict) -> ca.Function:
    """The ``nlpsol`` of K copies of the point whose functions are ``fns``
    (``point_functions``): IPOPT calls them mapped over the K points, and the batch's
    Jacobian and Hessian are the point's placed block-diagonally (the nonzeros of the K
    blocks side by side are, in order, those of their diagonal concatenation)."""
    n, q, m = fns["nlp_f"].nnz_in(0), fns["nlp_f"].nnz_in(1), fns["nlp_g"].nnz_out(0)
    X, P = ca.MX.sym("x", n * K), ca.MX.sym("p", q * K)
    lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", m * K)
    Xk, Pk = ca.reshape(X, n, K), ca.reshape(P, q, K)

    def diagonal(blocks, sparsity):  # (rows, K·cols) side by side → block diagonal
        return ca.sparsity_cast(blocks, ca.diagcat(*[sparsity] * K))

    f_k, grad_k = fns["nlp_grad_f"].map(K)(Xk, Pk)
    g_k, jac_k = fns["nlp_jac_g"].map(K)(Xk, Pk)
    derivatives = {
        "grad_f": ca.Function("grad_f", [X, P], [ca.sum2(f_k), ca.reshape(grad_k, n * K, 1)]),
        "jac_g": ca.Function("jac_g", [X, P], [ca.reshape(g_k, m * K, 1),
                                               diagonal(jac_k, fns["nlp_jac_g"].sparsity_out(1))])}
    if "nlp_hess_l" in fns:  # absent under a Hessian approximation (IPOPT's option)
        hess_k = fns["nlp_hess_l"].map(K)(Xk, Pk, ca.repmat(lam_f, 1, K), ca.reshape(lam_g, m, K))
        derivatives["hess_lag"] = ca.Function("hess_lag", [X, P, lam_f, lam_g],
                                              [diagonal(hess_k, fns["nlp_hess_l"].sparsity_out(0))])
    nlp = {"x": X, "p": P, "f": ca.sum2(fns["nlp_f"].map(K)(Xk, Pk)),
           "g": ca.reshape(fns["nlp_g"].map(K)(Xk, Pk), m * K, 1)}
    # the mapped functions' derivatives are given: CasADi must not differentiate them
    # again (f and g at the solution, ∇L for lam_x/lam_p; rodopt reads only x and lam_g
    # of the solver and computes the rest in ``post``)
    return ca.nlpsol("rodopt_batch", "ipopt", nlp,
                     {**solver_options(ipopt), "calc_f": False, "calc_g": False, "no_nlp_grad": True,
                      **derivatives})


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
