"""The rod's geometry in the NLP's symbols: the edge directions (tangents, and directors in
the framed model), the edge lengths, the end points and any node, ``x_j = x_0 + Σ_{i≤j} r_i t_i``."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca

from .structure import Structure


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


def node_position(dim: int, x0, dirs: Directions, r, j: int):
    """Node ``j``: ``x_0 + Σ_{i<=j} r_i t_i`` (a dense row, like the end position)."""
    if j == 0:
        return x0
    return x0 + ca.sum2(ca.repmat(r[:, :j], dim, 1) * dirs.T[:dim, :j])
