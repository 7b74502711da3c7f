"""The NLP's variables: their layout (names, slices and bounds, ``variable_layout``) and the
maps between a configuration (``EdgeState``) and the NLP vector (``pack``, ``unpack``)."""
from __future__ import annotations

from typing import Optional

import numpy as np

from .end_loads import lifted_rotation_vector
from .parameters import param_slices
from .state import EdgeState
from .structure import Structure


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
