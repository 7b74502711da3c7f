"""rodopt's own checks of stacked Richardson levels and their combination, as one CasADi
function of the NLP point.

``rodopt.nlp.richardson.levels_many`` checks every level of K points (feasible,
stationary in rodopt's scaling, finite), tests that consecutive levels lie on one branch
and combines them (Romberg), in vectorised numpy: some two hundred small array
operations, ≈ 0.3 ms for one point whatever K is.  ``levels_function`` writes the same
quantities once as an SX graph of ``(x, p, λ)`` — the levels' post-processing
(``RodNLP.post``) inlined — so one evaluation (mapped over the K points of a batch) gives
them all; the decisions (the tolerances, the branch test) stay in numpy, on the numbers
this function returns, exactly as ``levels_many`` takes them.  Only the planar and framed
models are written (``vectorised``); a compiled stack has it compiled into its library
(``rodopt.nlp.compiled``).
"""
from __future__ import annotations

from typing import NamedTuple, Optional

import casadi as ca
import numpy as np

from .checks import EPS10, FORCE_INDEX, bound_flags
from .parameters import param_slices
from .stack import combine


class Fused(NamedTuple):
    """A levels function and where its output fields sit."""

    fn: ca.Function       #: (x, p, λ) → (rows, K), one column per point
    layout: dict          #: field name → its slice of the output's rows
    levels: int           #: number of levels


def _rows(s, M):
    """Each row of the (n, 3) ``M`` scaled by the (n, 1) ``s``."""
    return ca.repmat(s, 1, 3) * M


def _dot(a, b):
    return ca.sum2(a * b)


def _cross(a, b):
    return ca.horzcat(a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1], a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2],
                      a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])


def _max(v, initial: float = 0.0):
    """The largest entry of ``v`` and ``initial`` (``np.max(..., initial=...)``)."""
    return initial if v.numel() == 0 else ca.fmax(initial, ca.mmax(v))


def _tangents(lv, xl, p):
    """The (N, 3) edge tangents of a spatial or framed level, the edge clamps' fixed edges
    from ``p`` (``tangents_many``)."""
    st, N = lv.st, lv.st.N
    lo, hi = st.free_range
    ps = param_slices()
    rows = []
    if lo:
        rows.append(p[ps["tan_s"]].T)
    if hi > lo:
        rows.append(ca.reshape(xl[lv.slices["tangent"]], 3, hi - lo).T)
    if hi < N:
        rows.append(p[ps["tan_e"]].T)
    return ca.vertcat(*rows)


def _level(lv, xl, p, post):
    """The symbolic checks, nodes and frames of one level: a dict."""
    st, sl, N = lv.st, lv.slices, lv.st.N
    o = np.cumsum([0] + list(lv.post_sizes))
    bending, twist, work = post[0], post[1], post[2]
    x0, g, dLdp, dLdx = post[o[3]:o[4]], post[o[4]:o[5]], post[o[5]:o[6]], post[o[6]:o[7]]
    if x0.numel() == 2:
        x0 = ca.vertcat(x0, 0)
    bounded, rows = bound_flags(lv)
    lbx, ubx, lbg, ubg = (ca.DM(getattr(lv, k)) for k in ("lbx", "ubx", "lbg", "ubg"))  # ±inf stay inf
    v = _max(ca.fmax(lbg - g, g - ubg)) if rows else ca.SX(0)
    gabs = ca.fabs(dLdx)
    if bounded:
        v = ca.fmax(v, _max(ca.fmax(lbx - xl, xl - ubx)))
        gabs = ca.if_else(ca.logic_and(xl - lbx > 1e-7, ubx - xl > 1e-7), gabs, 0)
    r = _max(gabs) * N
    force = ca.fmax(_max(ca.fabs(p[[int(i) for i in FORCE_INDEX]])), _max(ca.fabs(dLdp)))
    roundoff = EPS10 * N * N * _max(ca.fabs(xl), 1.0)
    lo, hi = st.free_range
    ps = param_slices()
    theta = None
    if st.model == "planar":
        parts = ([p[ps["angle_s"]][0]] if lo else []) + [xl[sl["theta"]]] + ([p[ps["angle_e"]][0]] if hi < N else [])
        theta = ca.vertcat(*parts)
        t = ca.horzcat(ca.cos(theta), ca.sin(theta), ca.SX.zeros(N, 1))
    else:
        t = _tangents(lv, xl, p)
    r_edge = xl[sl["length"]] if "length" in sl else ca.SX(st.edge_fractions())
    nodes, acc = [x0.T], x0.T
    for i in range(N):  # x0 + the running sum of r_i t_i (positions_many)
        acc = acc + r_edge[i] * t[i, :]
        nodes.append(acc)
    X = ca.vertcat(*nodes)
    # summed into the finiteness sentinel: a NaN anywhere the numpy path would see one
    # (CasADi's fmax drops a NaN, so the maxima alone would hide it)
    raw = ([ca.sum1(q) for q in (xl, g, dLdx, dLdp) if q.numel()]
           + [bending + twist + work, ca.sum1(p[[int(i) for i in FORCE_INDEX]])])
    if N > 1:
        ang = ca.acos(ca.fmin(ca.fmax(_dot(t[:-1, :], t[1:, :]), -1.0), 1.0))
        psi = _max(ang)
        raw.append(ca.sum1(ang))
    else:
        psi = ca.SX(0)
    d2n = spin = None
    if st.model == "framed":  # frames as orthonormal_frames makes them; their twist in ψ
        spin = ca.vertcat(*[xl[sl[f"spin_{tag}"]][0] if f"spin_{tag}" in sl else ca.SX(0) for tag in "se"])
        def turned(tag: str, j: int):  # an edge clamp's director, turned by its rotation (directors_many)
            tk, nk = p[ps[f"tan_{tag}"]].T, p[ps[f"nor_{tag}"]].T
            return ca.cos(spin[j]) * nk + ca.sin(spin[j]) * _cross(tk, nk)
        d2 = ca.vertcat(*([turned("s", 0)] if lo else []), ca.reshape(xl[sl["director"]], 3, hi - lo).T,
                        *([turned("e", 1)] if hi < N else []))
        d2p = d2 - _rows(_dot(d2, t), t)
        d2n = _rows(1.0 / ca.sqrt(_dot(d2p, d2p)), d2p)
        if N > 1:
            ta, da, tb, db = t[:-1, :], d2n[:-1, :], t[1:, :], d2n[1:, :]
            pd = _rows(1.0 + _dot(ta, tb), da) - _rows(_dot(tb, da), ta + tb)
            tw = ca.atan2(_dot(_cross(pd, db), tb), _dot(pd, db))
            psi = ca.fmax(psi, _max(ca.fabs(tw)))
            raw.append(ca.sum1(tw))
        raw.append(ca.sum1(ca.sum2(d2n)))
    return {"v": v, "r": r, "force": force, "roundoff": roundoff, "raw": raw, "X": X, "psi": psi,
            "E": (bending, twist, work), "dLdp": dLdp, "theta": theta, "d2": d2n, "spin": spin, "N": N}


def _build(stack) -> Fused:
    post = stack.post if stack.post.is_a("SXFunction") else stack.post.expand()
    x, p, lam = ca.SX.sym("x", stack.n_var), ca.SX.sym("p", int(stack.p.numel())), ca.SX.sym("lam", stack.n_con)
    out_post = post(x, p, lam)
    levels, row = [], 0
    for lv, xs in zip(stack.levels, stack.x_slices):
        n = int(sum(lv.post_sizes))
        levels.append(_level(lv, x[xs], p, out_post[row:row + n]))
        row += n
    fields = []

    def put(name, expr):
        fields.append((name, ca.vec(ca.SX(expr).T) if ca.SX(expr).size2() > 1 else ca.SX(expr)))

    for key in ("v", "r", "force", "roundoff"):
        put(key, ca.vertcat(*[lv[key] for lv in levels]))
    put("sentinel", sum(sum(lv["raw"]) for lv in levels))
    pairs = []
    for a, b in zip(levels[:-1], levels[1:]):  # the one-branch test's numbers (branch_gaps)
        psi2 = ca.fmax(a["psi"] ** 2, (1.0 / a["N"]) ** 2)
        diff = b["X"][::2, :] - a["X"]
        dx = _max(ca.sqrt(_dot(diff, diff)))
        (ba, ta, wa), (bb, tb, wb) = a["E"], b["E"]
        pairs.append((dx, ca.fabs((bb + tb - wb) - (ba + ta - wa)), ca.fabs(ba) + ca.fabs(ta) + ca.fabs(wa), psi2))
    for j, key in enumerate(("dx", "de", "scale", "psi2")):
        put(key, ca.vertcat(*[q[j] for q in pairs]))
    Xr, dX = combine([lv["X"][:: 2**k, :] for k, lv in enumerate(levels)])
    put("X", Xr)
    put("dX", dX)
    for j, key in enumerate(("bending", "twist", "work")):
        est, corr = combine([lv["E"][j] for lv in levels])
        put(key, ca.vertcat(est, corr))
    Dr, dD = combine([lv["dLdp"] for lv in levels])
    put("dLdp", Dr)
    put("ddLdp", dD)
    first = levels[0]
    if first["theta"] is not None:
        put("theta", first["theta"])
    if first["d2"] is not None:
        put("d2", first["d2"])
        put("spin", first["spin"])
    layout, k = {}, 0
    for name, e in fields:
        layout[name] = slice(k, k + e.numel())
        k += e.numel()
    fn = ca.Function("rodopt_levels", [x, p, lam], [ca.vertcat(*[e for _, e in fields])])
    return Fused(fn, layout, len(levels))


def vectorised(st) -> bool:
    """Whether the levels of structure ``st`` are checked and combined for all points at
    once (``rodopt.nlp.richardson.levels_many``, in numpy or by ``levels_function``): the
    planar and the framed models, whose nodes and frames come from the variables and the
    clamps alone (the spatial model's Bishop frames are transported edge by edge),
    without an end load's rotation (its own check, ``rotation_failure``)."""
    return st.model == "planar" or (st.model == "framed" and not st.end_load)


def levels_function(stack, K: int = 1, built: bool = False) -> Optional[Fused]:
    """The ``Fused`` levels function of the ``StackedNLP`` ``stack`` for K points (``fn``
    mapped K times; built once per stack and K, then kept on the stack; a compiled stack's
    ``compiled_levels``, from its library), or None where it is not written (the spatial
    model, an end load, a compiled stack without it) or the symbolic stack has not been
    expanded (``rodopt.nlp.cache``: a stack solved once keeps the numpy path and does not
    pay for this graph) unless ``built`` (a batch's stack, whose batch is built to be
    reused)."""
    post = getattr(stack, "post", None)
    compiled = getattr(stack, "compiled_levels", None)  # a compiled stack's, from its library
    if compiled is None and (post is None or not hasattr(stack, "levels") or not hasattr(stack, "x")
                             or not vectorised(stack.levels[0].st) or not (built or post.is_a("SXFunction"))):
        return None
    cache = stack.__dict__.setdefault("_fused", {})
    if compiled is not None:
        cache.setdefault(1, compiled)
    if K not in cache:
        if 1 not in cache:
            try:
                cache[1] = _build(stack)
            except RuntimeError:  # an MX operation without an SX form: the numpy path
                cache[1] = None
        one = cache[1]
        cache[K] = one if K == 1 or one is None else Fused(one.fn.map(K), one.layout, one.levels)
    return cache[K]


def fields(fused: Fused, out: np.ndarray) -> dict:
    """The output ``out`` (rows, K) of ``fused.fn`` as a dict of (K, ...) arrays."""
    K = out.shape[1]
    got = {name: out[sl].T for name, sl in fused.layout.items()}
    got["X"] = got["X"].reshape(K, -1, 3)
    got["dX"] = got["dX"].reshape(K, -1, 3)
    if "d2" in got:
        got["d2"] = got["d2"].reshape(K, -1, 3)
    return got
