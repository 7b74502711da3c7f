"""Richardson extrapolation over N, 2N (and 4N).  The equal-edge discretisation has an
error expansion ``a₂h² + a₃h³ + O(h⁴)`` in h = L/N — the h³ term comes from the end
half cells (e.g. a free end, where the spline is straight over the last half edge
while κ vanishes only linearly) — so two levels leave O(h³) and three levels O(h⁴)
(measured on the α = 2 cantilever: orders 3.0 and 4.0).

All levels are solved in one IPOPT call (``StackedNLP``, below) and post-processed
by one fused CasADi call.  Node i of the N mesh is node 2i of the 2N mesh (and 4i of the
4N mesh), so node positions are extrapolated at the common nodes; energies are scalars,
and the reactions are extrapolated through ``∂L/∂p``, on which they depend linearly.
Frames are recomputed: tangents from the extrapolated nodes, directors from the base
level projected onto them.
"""
from __future__ import annotations

import math
import time

import casadi as ca
import numpy as np

from .assemble import assemble, checked_status, frames_of, make_stats, planar_frames, reactions_of, \
    violation
from .guess import default_states, initial_state
from .model import PARAM_SIZES, flatten_parameters, scaled_parameters
from .nlp import RodNLP, _cached, run_solver, split_post
from .result import Result


def _combine(values: list):
    """Romberg table for an error ``a₂h² + a₃h³ + …``: two levels cancel h², three
    levels h² and h³.  Returns (estimate, last correction) — the correction is signed."""
    if len(values) == 2:
        a, b = values
        return b + (b - a) / 3.0, (b - a) / 3.0
    a, b, c = values
    r1 = b + (b - a) / 3.0
    r2 = c + (c - b) / 3.0
    return r2 + (r2 - r1) / 7.0, (c - b) / 3.0 + (r2 - r1) / 7.0


def stack_layout(stack, levels: list) -> None:
    """Sizes, slices and bounds of the stacked variables and constraints of ``levels``
    (set on ``stack``: a StackedNLP or rodopt.compiled.CompiledStack)."""
    n = [lv.n_var for lv in levels]
    m = [lv.n_con for lv in levels]
    stack.n_var, stack.n_con = int(sum(n)), int(sum(m))
    stack.x_slices = [slice(a, a + b) for a, b in zip(np.cumsum([0] + n[:-1]), n)]
    stack.g_slices = [slice(a, a + b) for a, b in zip(np.cumsum([0] + m[:-1]), m)]
    for name in ("lbx", "ubx", "lbg", "ubg"):
        setattr(stack, name, np.concatenate([getattr(lv, name) for lv in levels]))


class StackedNLP:
    """Several resolutions of one scene in a single NLP (block-diagonal Hessian): the
    Richardson levels N, 2N, 4N are solved by one IPOPT call, paying its fixed cost once.

    The levels share one parameter symbol and the stacked variables are the concatenation
    of their symbols, so the NLP is one graph (a call node per level would cost 3× in
    ``nlpsol`` construction and 20 % per solve).

    Parameters
    ----------
    structures : list of Structure
    ipopt : dict

    Attributes
    ----------
    levels : list of RodNLP
        One graph per resolution (no solver of their own).
    post : casadi.Function
        ``(x, p, lam_g)`` → the flat ``RodNLP.post`` outputs of every level, in order:
        one call for all levels (split by ``post_values``).
    """

    def __init__(self, structures: list, ipopt: dict) -> None:
        p = ca.MX.sym("p", sum(PARAM_SIZES.values()))
        self.levels = [RodNLP(st, None, p=p) for st in structures]  # one shared p
        stack_layout(self, self.levels)
        # the stacked variables are the concatenation of the levels' own symbols (valid
        # Function inputs): one graph, no call nodes, nothing copied
        x = ca.vertcat(*[lv.x for lv in self.levels])
        lam = ca.vertcat(*[lv._lam_g_sym for lv in self.levels])
        f = sum(lv.f for lv in self.levels)
        g = [lv.g for lv in self.levels]
        opts = {"ipopt": dict(ipopt), "print_time": False, "calc_lam_p": False, "calc_lam_x": False}
        self.solver = ca.nlpsol("rodopt_stack", "ipopt", {"x": x, "p": p, "f": f, "g": ca.vertcat(*g)}, opts)
        self.post = ca.Function("post", [x, p, lam], [ca.vertcat(*[lv.post_flat for lv in self.levels])])

    def post_values(self, x: np.ndarray, p: np.ndarray, lam_g: np.ndarray) -> list:
        """``RodNLP.post_values`` of every level, by one CasADi call."""
        v = np.asarray(self.post(x, p, lam_g)).reshape(-1)
        out, k = [], 0
        for lv in self.levels:
            n = sum(lv.post_sizes)
            out.append(split_post(v[k:k + n], lv.post_sizes))
            k += n
        return out


def get_stacked(structures: list, ipopt: dict, jit: bool = False) -> tuple["StackedNLP", bool]:
    """Cached ``StackedNLP`` for these structures and options (``jit``: compiled)."""
    def build():
        if jit:
            from .compiled import compiled_nlp
            return compiled_nlp(list(structures), ipopt)
        return StackedNLP(structures, ipopt)
    return _cached(("stack", tuple(structures), tuple(sorted(ipopt.items())), jit), build)


def solve_levels(scene, sts: list, initial, ipopt: dict, jit: bool = False) -> Result:
    """Solve the levels ``sts`` (N, 2N[, 4N]) of a (non-ring) scene in one IPOPT call from
    ``initial`` (see ``rodopt.guess.initial_state``; a Result is not used) and return the
    extrapolated ``Result``; the error estimates (size of the last Romberg
    correction) are in ``res.stats.extra["richardson"]``."""
    from .solve import _build, _check_edge_clamp_reach, _check_scene_numbers
    for st in sts:
        _check_edge_clamp_reach(scene, st)
    p = flatten_parameters(scaled_parameters(scene))  # one parameter vector for all levels
    _check_scene_numbers(scene, sts[0], p)
    t0 = time.perf_counter()
    stack, reused = _build(lambda: get_stacked(sts, ipopt, jit))
    build = 0.0 if reused else time.perf_counter() - t0
    framed = sts[0].model == "framed"
    if initial is None or hasattr(initial, "_raw"):  # a Result of one level cannot seed all
        guesses = default_states(scene, [st.N for st in sts], directors=framed)
    else:
        guesses = [initial_state(scene, st.N, initial, equal=True, directors=framed) for st in sts]
    x0 = np.concatenate([lv.pack(es) for es, lv in zip(guesses, stack.levels)])
    t1 = time.perf_counter()
    x, lam, ipstats, status = run_solver(stack, x0, p)
    solve_s = time.perf_counter() - t1
    levels = [r.N for r in sts]
    finite = bool(np.all(np.isfinite(x)))
    post, viol = None, math.inf
    if finite:
        post = stack.post_values(x, p, lam)
        g = np.concatenate([v[4] for v in post])
        viol = violation(stack, x, g)
        finite = bool(np.all(np.isfinite(g)) and np.all(np.isfinite([v[:3] for v in post])))
    status = checked_status(status, finite, viol)
    base, xs0, gs0 = stack.levels[0], stack.x_slices[0], stack.g_slices[0]
    if not status.success:
        res = assemble(scene, sts[0], base, p, x[xs0], lam[gs0], status, ipstats, build, solve_s,
                       reused, False, post=None if post is None else post[0])
        res.message = f"richardson levels N = {levels}: {status.message}"
        return res
    L, B = scene.rod.length, scene.rod.bending
    X, E, Eb, Et, dLdp, states = [], [], [], [], [], []
    for k, (lv, xs, (E_b, E_t, W, x0k, _, d)) in enumerate(zip(stack.levels, stack.x_slices, post)):
        es = lv.unpack(x[xs], p, x0k)
        states.append(es)
        X.append(es.positions[:: 2**k] * L)
        Eb.append(E_b * B / L)
        Et.append(E_t * B / L)
        E.append((E_b + E_t - W) * B / L)
        dLdp.append(d)
    Xr, dX = _combine(X)
    Er, dE = _combine(E)
    Ebr, _ = _combine(Eb)
    Etr, _ = _combine(Et)
    Dr, dD = _combine(dLdp)
    reactions = reactions_of(scene, p, Dr, B, L)
    corr = reactions_of(scene, p, dD, B, L)
    rerr = {name: float(max(np.max(np.abs(c.force)), np.max(np.abs(c.moment)))) for name, c in corr.items()}
    t = np.diff(Xr, axis=0)
    t /= np.linalg.norm(t, axis=1)[:, None]
    if sts[0].model == "planar":
        frames = planar_frames(t, scene)
    else:
        F0 = frames_of(scene, sts[0], states[0], X[0])
        d2 = F0[:, :, 1] - np.sum(F0[:, :, 1] * t, axis=1)[:, None] * t
        d2 /= np.linalg.norm(d2, axis=1)[:, None]
        frames = np.stack([t, d2, np.cross(t, d2)], axis=2)
    extra = {"richardson": {"levels": levels, "energy_error_estimate": float(abs(dE)),
                            "position_error_estimate": float(np.max(np.linalg.norm(dX, axis=-1))),
                            "reaction_error_estimate": rerr}}
    stats = make_stats(sts[0], stack, status, ipstats, build, solve_s, reused, False, viol, extra)
    theta = states[0].theta
    if theta is not None:  # the base level's continuous angles, moved to the new tangents
        d = np.arctan2(t[:, 1], t[:, 0]) - theta
        theta = theta + d - 2.0 * math.pi * np.round(d / (2.0 * math.pi))
    return Result(success=True, status=status.name,
                  message=status.message + f" (Richardson over N = {levels})",
                  positions=Xr, frames=frames, energy=float(Er), bending_energy=float(Ebr),
                  twist_energy=float(Etr), reactions=reactions, stats=stats, scene=scene,
                  N=sts[0].N, tangent_angles=theta,
                  _raw={"structure": sts[0], "x": x[xs0], "lam_g": lam[gs0], "p": p, "nlp": base})
