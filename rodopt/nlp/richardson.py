"""Richardson extrapolation over N, 2N (and 4N).  The equal-edge discretisation has an
error expansion ``a₂h² + a₃h³ + O(h⁴)`` in h = L/N — the h³ term comes from the end
half cells (e.g. a free end, where the spline is straight over the last half edge
while κ vanishes only linearly) — so two levels leave O(h³) and three levels O(h⁴)
(measured on the α = 2 cantilever: orders 3.0 and 4.0).

All levels are solved in one IPOPT call (``rodopt.nlp.stack.StackedNLP``) and
post-processed by one fused CasADi call; each level is checked and turned into arrays by
the same functions as a single solve (``rodopt.nlp.assemble``), and this module only
combines them.  Node i of the N mesh is node 2i of the 2N mesh (and 4i of the 4N mesh),
so node positions are extrapolated at the common nodes; energies are scalars, and the
reactions are extrapolated through ``∂L/∂p``, on which they depend linearly.  Frames are
recomputed: tangents from the extrapolated nodes, directors from the base level
projected onto them.

**One branch.**  Extrapolation is only meaningful when the levels are discretisations of
the same equilibrium.  Their difference is then the O(h²) of the discretisation, which
is bounded by the resolution of the shape: ``|X_2N − X_N| ≲ ψ² L`` and
``|E_2N − E_N| ≲ ψ² (|E_el| + |W|)`` with ψ² = max((κh)², (h/L)²), κh the largest turning
or twist angle per edge of the N level (the O(h²) constants measured on the named
problems are 0.1–0.2, so the factor ``BRANCH_FACTOR = 1`` leaves a margin of 5–10).  Levels that differ by more landed
on different equilibria: the finer levels are then solved again, warm-started from the
N level's shape (one branch followed through the levels), and if they still differ the
result is status ``mixed_branches``, never a success.
"""
from __future__ import annotations

import math
import time
from typing import NamedTuple, Optional

import numpy as np

from rodopt.discrete.geometry import frame_twist, frame_twists
from rodopt.result import Reaction, Result, Solution, Stability, Verdict

from . import numeric
from .assemble import (
    FEASIBILITY_TOL,
    STATIONARITY_RTOL,
    Timing,
    analyse_solution,
    assemble,
    evaluate,
    level_shape,
    make_stats,
    orthonormal_frames,
    planar_director_angle,
    planar_frames_many,
    reactions_many,
    stationarity_many,
    too_far,
    violation_many,
)
from .batch import angles_many, arrays_of, directors_many, positions_many, spins_many, tangents_many
from .cache import get_stacked
from .fused import fields, levels_function, vectorised
from .guess import default_states, initial_state, resampled, state_from_curve, warm_multipliers, warm_start
from .ipopt import guarded_build, run_solver
from .parameters import bending_scale
from .stack import combine
from .status import make as make_status

#: levels whose difference exceeds this × ψ² (see the module docstring) are on two branches
BRANCH_FACTOR = 1.0
#: the energy's O(h²) constant is larger where κ' jumps (a point load or an interior
#: support: 12 measured on a continuous beam), and mirror branches have equal energies
#: anyway, so the shape decides and the energy is checked 20× more loosely (it catches
#: levels whose shapes agree but whose twist windings do not)
ENERGY_FACTOR = 20.0


def resolution(shape) -> float:
    """ψ: the largest turning angle between neighbouring edges (and twist angle, with
    directors) of a level, radians."""
    t = shape.frames[:, :, 0]
    psi = float(turning_many(t[None])[0])
    if shape.state.d2 is not None and len(t) > 1:
        psi = max(psi, float(np.max(np.abs(frame_twists(shape.frames)))))
    return psi


def turning_many(t: np.ndarray) -> np.ndarray:
    """The largest turning angle between neighbouring edges of K levels' unit tangents
    ``t`` (K, N, 3), radians, (K,)."""
    return np.arccos(np.clip(np.sum(t[:, :-1] * t[:, 1:], axis=2), -1.0, 1.0)).max(axis=1, initial=0.0)


def branch_gaps(X: list, psi: list, energies: list) -> list:
    """The one-branch test of consecutive levels for K points at once: ``X`` the levels'
    nodes (K, N_l+1, 3) in units of L, ``psi`` their resolutions (K,) (``resolution``),
    ``energies`` their (bending, twist, work) arrays (K,) each, nondimensional.  One
    ``(ok, dx, de, psi2)`` per pair of levels, (K,) arrays: the levels differ by no more
    than one branch's O(h²) — (κh)² where the shape turns fast (boundary layers), (h/L)²
    of the shape's own scale where it is nearly straight."""
    out = []
    for k in range(len(X) - 1):
        psi2 = np.maximum(psi[k] ** 2, (1.0 / (X[k].shape[1] - 1)) ** 2)
        dx = np.linalg.norm(X[k + 1][:, ::2] - X[k], axis=2).max(axis=1)
        (ba, ta, wa), (bb, tb, wb) = energies[k], energies[k + 1]
        de = np.abs((bb + tb - wb) - (ba + ta - wa))
        scale = np.abs(ba) + np.abs(ta) + np.abs(wa)
        out.append((one_branch(dx, de, scale, psi2), dx, de, psi2))
    return out


def one_branch(dx: np.ndarray, de: np.ndarray, scale: np.ndarray, psi2: np.ndarray) -> np.ndarray:
    """The one-branch test of two levels (``branch_gaps``): their largest node distance
    ``dx`` (units of L) and energy difference ``de`` against ψ² and the energies'
    ``scale``, (K,) arrays → (K,) bool."""
    return (dx <= BRANCH_FACTOR * psi2 + 1e-8) & (de <= ENERGY_FACTOR * BRANCH_FACTOR * psi2 * scale + 1e-10)


def branch_mismatch(shapes: list, posts: list, L: float) -> Optional[str]:
    """None if consecutive levels differ by no more than one branch's O(h²)
    (``branch_gaps``); else what differs (nondimensional energies in ``posts``, nodes in
    ``shapes``)."""
    gaps = branch_gaps([s.X[None] / L for s in shapes], [np.array([resolution(s)]) for s in shapes],
                       [(np.array([q.bending]), np.array([q.twist]), np.array([q.work])) for q in posts])
    for k, (ok, dx, de, psi2) in enumerate(gaps):
        if not ok[0]:
            Na, Nb = len(shapes[k].X) - 1, len(shapes[k + 1].X) - 1
            return (f"levels N = {Na} and {Nb} differ by {dx[0]:.3g} L in shape and {de[0]:.3g} B/L in "
                    f"energy, against ψ² = {psi2[0]:.3g} for one branch")
    return None


def _level_stability(levels: list):
    """The stability of the Richardson result: the levels' verdicts must agree."""
    def analyse(sol: Solution) -> Stability:
        found = [analyse_solution(s) for s in levels]
        if len({s.verdict for s in found}) == 1:
            return found[0]
        said = ", ".join(f"N = {s.structure.N}: {f.verdict}" for s, f in zip(levels, found))
        return Stability(Verdict.UNKNOWN, found[0].eigenvalues, -1, found[0].modes, found[0].vectors,
                         found[0].method, reason=f"the Richardson levels disagree ({said})")
    return analyse


def _starts(scene, sts: list, stack, initial, shape0=None) -> np.ndarray:
    """Stacked start: every level from ``initial`` (None: the default curve, computed
    once at the finest level), or from the N level's ``shape0`` (one branch)."""
    framed = sts[0].model == "framed"
    L = scene.rod.length
    if shape0 is not None:
        states = [shape0.state]
        for st in sts[1:]:
            X, d2 = resampled(shape0.X, shape0.frames[:, :, 1], st.node_fractions() * L)
            states.append(state_from_curve(scene, X / L, d2 if framed else None, True, framed, st.node_fractions()))
    elif initial is None:
        states = default_states(scene, [st.N for st in sts], directors=framed, nodes=sts[-1].node_fractions())
    else:
        states = [initial_state(scene, st.N, initial, equal=True, directors=framed, nodes=st.node_fractions())
                  for st in sts]
    return np.concatenate([lv.pack(es) for es, lv in zip(states, stack.levels)])


def check_levels(stack, x: np.ndarray, p: np.ndarray, lam: np.ndarray, status, posts: list) -> tuple:
    """rodopt's own check of every level of a stacked point (``evaluate``): ``(status,
    posts, violation)`` — the first level's refusal if any level is refused."""
    checked = [evaluate(lv, x[xs], p, lam[gs], status, post)
               for lv, xs, gs, post in zip(stack.levels, stack.x_slices, stack.g_slices, posts)]
    bad = next((c[0] for c in checked if not c[0].success), None)
    return (bad or checked[0][0]), [c[1] for c in checked], max(c[2] for c in checked)


def level_shapes(scene, sts: list, stack, p: np.ndarray, x: np.ndarray, posts: list) -> list:
    """The ``LevelShape`` of every level of a stacked point."""
    return [level_shape(scene, st, lv, p, x[xs], post.x0)
            for st, lv, xs, post in zip(sts, stack.levels, stack.x_slices, posts)]


def start_of(stack, sts: list, initial, scene) -> Optional[np.ndarray]:
    """The exact stacked start from a Richardson ``Result`` of the same levels (its
    levels' NLP points, the clamps' turns moved to ``scene``) or from a tuple of one
    ``Solution`` per level (a predicted point), else None."""
    levels = initial if isinstance(initial, tuple) else getattr(initial, "levels", ())
    if len(levels) != len(sts) or any(sol.structure != st for sol, st in zip(levels, sts)):
        return None
    x0s = [None] * len(sts)
    if sts[0].model == "framed" and levels[0].scene is not None:  # retwist unpacks: the first nodes
        if any("node" in lv.slices for lv in stack.levels):  # node variables: their true positions
            posts = stack.post_values(np.concatenate([sol.x for sol in levels]), levels[0].p,
                                      np.zeros(stack.n_con))
            x0s = [q.x0 for q in posts]
        else:  # pack reads only a free start's node (a variable) — no post call needed
            x0s = [sol.x[lv.slices["x0"]] if "x0" in lv.slices else np.zeros(3)
                   for sol, lv in zip(levels, stack.levels)]
    xs = [warm_start(lv, st, sol, scene, x0) for lv, st, sol, x0 in zip(stack.levels, sts, levels, x0s)]
    return None if any(x is None for x in xs) else np.concatenate(xs)


def levels_multipliers(stack, sts: list, initial) -> Optional[np.ndarray]:
    """The stacked constraint multipliers (stack.n_con,) of a Richardson ``Result`` of
    the same levels or of a tuple of one ``Solution`` per level (``warm_multipliers`` of
    each level), else None."""
    levels = initial if isinstance(initial, tuple) else getattr(initial, "levels", ())
    if len(levels) != len(sts):
        return None
    lams = [warm_multipliers(sol, st, lv) for sol, st, lv in zip(levels, sts, stack.levels)]
    return None if any(lam is None for lam in lams) else np.concatenate(lams)


def levels_start(stack, sts: list, initial, scene) -> tuple:
    """The stacked start ``(x0, warm)``: a Richardson Result's exact levels (``start_of``),
    else every level from ``initial`` as a curve."""
    x0 = start_of(stack, sts, initial, scene)
    return (x0, True) if x0 is not None else (_starts(scene, sts, stack, initial), False)


def solve_levels(scene, sts: list, p: np.ndarray, initial, ipopt: dict, jit: bool = False) -> Result:
    """Solve the levels ``sts`` (N, 2N[, 4N]) of a (non-ring) scene in one IPOPT call from
    ``initial`` (see ``rodopt.nlp.guess.initial_state``; a Richardson Result of the same
    levels starts from its exact NLP points) under the checked parameters ``p`` and
    return the extrapolated ``Result``; the error estimates (size of the last Romberg
    correction) are in ``res.stats.extra["richardson"]``."""
    t0 = time.perf_counter()
    stack, reused = guarded_build(lambda: get_stacked(sts, ipopt, jit))
    build = 0.0 if reused else time.perf_counter() - t0

    def run(x0, lam0=None):
        t1 = time.perf_counter()
        x, lam, ipstats, status = run_solver(stack, x0, p, lam0)
        return x, lam, ipstats, time.perf_counter() - t1, status

    def checked(x, lam, ipstats, spent, status):
        posts = stack.post_values(x, p, lam) if np.all(np.isfinite(x)) else [None] * len(sts)
        return (x, lam, ipstats, spent, *check_levels(stack, x, p, lam, status, posts))

    x0, warm = levels_start(stack, sts, initial, scene)
    # the multipliers too, when IPOPT is told to read them
    solved = run(x0, levels_multipliers(stack, sts, initial) if warm and ipopt.get("warm_start_init_point") == "yes"
                 else None)
    x, lam, ipstats, spent, status = solved
    timing = Timing(build, spent, reused, warm)
    if vectorised(sts[0]) and status.success and np.all(np.isfinite(x)):
        # the common case, vectorised (as a batch of one): checked and combined from one
        # post call; a point it refuses takes the path below, which says why and retries
        res = levels_many([scene], sts, stack, x[None], p[None], lam[None], level_numbers(stack, x, p, lam), status,
                          ipstats, [timing])[0]
        if res is not None:
            return res
    x, lam, ipstats, spent, status, posts, viol = checked(*solved)
    if not status.success:
        return level_failure(scene, sts, stack, p, x, lam, status, ipstats, timing, posts)
    shapes = level_shapes(scene, sts, stack, p, x, posts)
    mismatch = branch_mismatch(shapes, posts, scene.rod.length)
    retried = False
    if mismatch is not None:  # follow the N level's branch through the finer levels
        retried = True
        x2, lam2, ip2, spent2, status2, posts2, viol2 = checked(*run(_starts(scene, sts, stack, None, shapes[0])))
        timing = Timing(build, spent + spent2, reused, warm)
        if status2.success:
            x, lam, ipstats, posts, viol = x2, lam2, ip2, posts2, viol2
            shapes = level_shapes(scene, sts, stack, p, x, posts)
            mismatch = branch_mismatch(shapes, posts, scene.rod.length)
        if mismatch is not None:
            return level_failure(scene, sts, stack, p, x, lam, make_status("mixed_branches", mismatch, status.ipopt),
                                 ipstats, timing, posts)
    return extrapolated(scene, sts, stack, p, x, lam, status, posts, shapes, viol, ipstats, timing, retried)


def level_failure(scene, sts: list, stack, p: np.ndarray, x: np.ndarray, lam: np.ndarray, status,
                  ipstats: dict, timing: Timing, posts: Optional[list] = None) -> Result:
    """The (unsuccessful) Result of a stacked point: the N level's, with ``status``
    (``posts``: the levels' ``PostValues`` if evaluated)."""
    levels = [st.N for st in sts]
    return assemble(scene, sts[0], stack.levels[0], p, x[stack.x_slices[0]], lam[stack.g_slices[0]], status,
                    ipstats, timing, post=None if posts is None else posts[0],
                    message=f"richardson levels N = {levels}")


def extrapolated(scene, sts: list, stack, p: np.ndarray, x: np.ndarray, lam: np.ndarray, status, posts: list,
                 shapes: list, viol: float, ipstats: dict, timing: Timing, retried: bool = False) -> Result:
    """The Richardson ``Result`` of checked levels on one branch (``shapes``, ``posts``):
    extrapolated nodes, energies and reactions, recomputed frames, and the error
    estimates; not a success if the extrapolation leaves the asymptotic range."""
    L = scene.rod.length
    Xr, dX = combine([s.X[:: 2**k] / L for k, s in enumerate(shapes)])
    E = [combine([getattr(q, k) for q in posts]) for k in ("bending", "twist", "work")]
    Dr, dD = combine([q.dLdp for q in posts])
    s0 = shapes[0]
    return richardson_result(scene, sts, stack, p, x, lam, status, Levels(Xr, dX, *E, Dr, dD),
                             s0.theta, None if sts[0].model == "planar" else s0.frames[:, :, 1], s0.state.spin,
                             viol, ipstats, timing, retried)


class Levels(NamedTuple):
    """The Richardson combination of one point's levels (nondimensional: L = B = 1) and
    the signed last corrections (``combine``)."""

    X: np.ndarray         #: extrapolated nodes at the N mesh, (N+1, 3)
    dX: np.ndarray        #: their last correction, (N+1, 3)
    bending: tuple        #: (extrapolated, correction)
    twist: tuple
    work: tuple
    dLdp: np.ndarray      #: extrapolated ∂L/∂p (the reactions' source), (n_p,)
    ddLdp: np.ndarray     #: its last correction


def richardson_result(scene, sts: list, stack, p: np.ndarray, x: np.ndarray, lam: np.ndarray, status,
                      c: Levels, theta0: Optional[np.ndarray], d2: Optional[np.ndarray],
                      spin: Optional[np.ndarray], viol: float, ipstats: dict, timing: Timing,
                      retried: bool = False) -> Result:
    """The ``Result`` of the combined levels ``c`` of one point (``theta0``: the N
    level's planar angles, ``d2`` its directors (N, 3) or None, ``spin`` its torque
    clamps' rotations); see ``richardson_results``."""
    def one(v):
        return None if v is None else np.asarray(v)[None]
    c1 = Levels(*(tuple(one(u) for u in f) if isinstance(f, tuple) else one(f) for f in c))
    return richardson_results([scene], sts, stack, one(p), one(x), one(lam), status, c1, one(theta0), one(d2),
                              one(spin), np.array([viol]), ipstats, [timing], retried)[0]


def richardson_results(scenes: list, sts: list, stack, p: np.ndarray, x: np.ndarray, lam: np.ndarray, status,
                       c: Levels, theta0: Optional[np.ndarray], d2: Optional[np.ndarray],
                       spin: Optional[np.ndarray], viol: np.ndarray, ipstats: dict, timings: list,
                       retried: bool = False) -> list:
    """The ``Result`` of each of K points of the levels ``sts`` from their combined
    levels ``c`` (every field with a leading axis K), computed for all K at once: ``p``
    (K, n_p), ``x`` (K, n), ``lam`` (K, m) the stacked NLP points, ``theta0`` (K, N) the
    N levels' planar angles (or None), ``d2`` (K, N, 3) their directors (or None),
    ``spin`` (K, 2) their torque clamps' rotations (or None), ``viol`` (K,) the largest
    constraint violations, ``timings`` one ``Timing`` per point.  A point is
    ``not_asymptotic`` if an elastic energy extrapolates below zero, ``invalid_number``
    if anything extrapolated is not finite, and ``unrepresentable`` if its nodes lie too
    far from the origin for double precision (``rodopt.nlp.assemble.too_far``)."""
    levels = [st.N for st in sts]
    model = sts[0].model
    L = np.array([sc.rod.length for sc in scenes])
    B = np.array([bending_scale(sc, model) for sc in scenes])
    scale = B / L
    (Ebr, dEb), (Etr, dEt), (Wr, dW) = c.bending, c.twist, c.work
    Er, dE = (Ebr + Etr - Wr) * scale, (dEb + dEt - dW) * scale
    Ebr, Etr = Ebr * scale, Etr * scale
    # elastic energies are ≥ 0: an extrapolation below zero is outside the asymptotic range
    negative = np.minimum(Ebr, Etr) < -1e-9 * scale * np.maximum(1.0, np.abs(Er) / scale)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        Xr = c.X * L[:, None, None]
        reactions = reactions_many(scenes[0], p, c.dLdp, B, L, spin)
        corr = reactions_many(scenes[0], p, c.ddLdp, B, L, spin)
        t = np.diff(Xr, axis=1)
        t /= np.linalg.norm(t, axis=2)[:, :, None]
        frames = (planar_frames_many(t, np.array([planar_director_angle(sc) for sc in scenes]))
                  if model == "planar" else orthonormal_frames(t, d2))
        finite = np.isfinite(Xr).all(axis=(1, 2)) & np.isfinite(frames).all(axis=(1, 2, 3)) & np.isfinite(Er)
        far = too_far(Xr, L)
        for f, m in reactions.values():
            finite &= np.isfinite(f).all(axis=1) & np.isfinite(m).all(axis=1)
        rerr = {name: np.maximum(np.abs(f).max(axis=1), np.abs(m).max(axis=1)) for name, (f, m) in corr.items()}
        perr = np.max(np.linalg.norm(c.dX, axis=2), axis=1) * L
        theta = theta0
        if theta is not None:  # the base levels' continuous angles, moved to the new tangents
            d = np.arctan2(t[:, :, 1], t[:, :, 0]) - theta
            theta = theta + d - 2.0 * math.pi * np.round(d / (2.0 * math.pi))
    out = []
    for k, scene in enumerate(scenes):
        if negative[k] or not finite[k] or far[k]:
            # not finite, or too far: e.g. a zero mode (a slide no load pushes along) let the
            # levels drift apart, or drift off together
            why = (make_status("not_asymptotic", f"extrapolated bending {Ebr[k]:.3g}, twist {Etr[k]:.3g}",
                               status.ipopt) if negative[k] else
                   make_status("invalid_number", "the extrapolated nodes, frames or reactions are not finite",
                               status.ipopt) if not finite[k] else
                   make_status("unrepresentable", f"nodes up to {np.max(np.abs(Xr[k])) / L[k]:.3g} L from the "
                               "origin", status.ipopt))
            out.append(level_failure(scene, sts, stack, p[k], x[k], lam[k], why, ipstats, timings[k]))
            continue
        extra = {"richardson": {"levels": levels, "energy_error_estimate": float(abs(dE[k])),
                                "position_error_estimate": float(perr[k]),
                                "reaction_error_estimate": {name: float(r[k]) for name, r in rerr.items()},
                                "branch_retry": retried}}
        stats = make_stats(sts[0], stack, status, ipstats, timings[k], float(viol[k]), extra)
        sols = [Solution(st, x[k, xs], p[k], lam[k, gs], lv, scene)
                for st, lv, xs, gs in zip(sts, stack.levels, stack.x_slices, stack.g_slices)]
        out.append(Result(success=True, status=status.name,
                          message=status.message + f" (Richardson over N = {levels})",
                          positions=Xr[k], frames=frames[k], energy=float(Er[k]), bending_energy=float(Ebr[k]),
                          twist_energy=float(Etr[k]),
                          reactions={name: Reaction(force=f[k], moment=m[k]) for name, (f, m) in reactions.items()},
                          stats=stats, scene=scene, N=sts[0].N,
                          tangent_angles=None if theta is None else theta[k], solution=sols[0], levels=tuple(sols),
                          analyse=_level_stability(sols)))
    return out


def level_numbers(stack, x: np.ndarray, p: np.ndarray, lam: np.ndarray, K: int = 1, post=None,
                  built: bool = False):
    """What ``levels_many`` checks, for K points of ``stack`` (``x``, ``p``, ``lam`` their
    flat stacked vectors): the fused function's numbers (``rodopt.nlp.fused``: a reused
    stack, or ``built`` for a batch's), else every level's ``LevelArrays`` from one call
    of ``post`` (default ``stack.post``; a batch's mapped one for K points)."""
    fused = levels_function(stack, K, built)
    if fused is not None:
        return fields(fused, numeric.call(fused.fn, [x, p, lam])[0].reshape(K, -1).T)
    out = numeric.call(post if post is not None else stack.post, [x, p, lam])[0].reshape(K, -1).T
    return arrays_of(stack, x.reshape(K, -1), out)


def _placed(K: int, ok: np.ndarray, results: list) -> list:
    """K entries: the ``results`` of the points ``ok`` (indices) in their places, None elsewhere."""
    out: list = [None] * K
    for k, res in zip(ok, results):
        out[k] = res
    return out


def levels_many(scenes: list, sts: list, stack, x: np.ndarray, p: np.ndarray, lam: np.ndarray, arrays: list,
                status, ipstats: dict, timings: list) -> list:
    """The Richardson Results of K points of the levels ``sts`` (``stack``: their
    ``StackedNLP``; ``vectorised(sts[0])``), checked and combined for all K at once: the
    same tests as ``check_levels`` (finite, feasible, stationary in rodopt's scaling) and
    ``branch_mismatch`` (one branch), then ``richardson_results``.  ``x`` (K, n), ``p``
    (K, n_p), ``lam`` (K, m) the stacked NLP points, ``arrays`` their ``LevelArrays``
    (``rodopt.nlp.batch.arrays_of``), or the same checks' numbers from the fused levels
    function (``rodopt.nlp.fused.fields``, a dict).  None for a point a check refuses:
    the caller says why (``check_levels``) or solves it alone."""
    if isinstance(arrays, dict):  # the fused function's numbers (rodopt.nlp.fused)
        return _fused_levels(scenes, sts, stack, x, p, lam, arrays, status, ipstats, timings)
    K = len(scenes)
    framed = sts[0].model == "framed"
    ok = np.ones(K, dtype=bool)
    viol = np.zeros(K)
    X, psi, frames0, spin0 = [], [], None, None
    for lv, a in zip(stack.levels, arrays):
        v = violation_many(lv, a.x, a.g)
        finite = (np.isfinite(a.x).all(axis=1) & np.isfinite(a.bending + a.twist + a.work)
                  & np.isfinite(a.g).all(axis=1))
        r, force, roundoff = stationarity_many(lv, a.x, p, a.dLdx, a.dLdp)
        ok &= finite & (v <= FEASIBILITY_TOL) & (r <= STATIONARITY_RTOL * force + roundoff)
        viol = np.maximum(viol, v)
        t = tangents_many(lv, a.x, p)
        X.append(positions_many(lv, a, t))
        psi.append(turning_many(t))
        if framed:  # frames as frames_of makes them, and the twist in the resolution ψ
            spin = spins_many(lv, a.x)
            fr = orthonormal_frames(t, directors_many(lv, a.x, p, spin))
            if t.shape[1] > 1:
                tw = frame_twist(fr[:, :-1, :, 0], fr[:, :-1, :, 1], fr[:, 1:, :, 0], fr[:, 1:, :, 1])
                psi[-1] = np.maximum(psi[-1], np.abs(tw).max(axis=1))
            if frames0 is None:
                frames0, spin0 = fr, spin
    energies = [(a.bending, a.twist, a.work) for a in arrays]
    for gap in branch_gaps(X, psi, energies):  # one branch, as branch_mismatch
        ok &= gap[0]
    ok = np.flatnonzero(ok)
    if not len(ok):
        return [None] * K
    Xr, dX = combine([Y[ok, :: 2**k] for k, Y in enumerate(X)])
    E = [combine([getattr(a, name)[ok] for a in arrays]) for name in ("bending", "twist", "work")]
    Dr, dD = combine([a.dLdp[ok] for a in arrays])
    theta0 = None if framed else angles_many(stack.levels[0], arrays[0].x[ok], p[ok])
    done = richardson_results([scenes[k] for k in ok], sts, stack, p[ok], x[ok], lam[ok], status,
                              Levels(Xr, dX, *E, Dr, dD), theta0, frames0[ok, :, :, 1] if framed else None,
                              spin0[ok] if framed else None, viol[ok], ipstats, [timings[k] for k in ok])
    return _placed(K, ok, done)


def _fused_levels(scenes: list, sts: list, stack, x: np.ndarray, p: np.ndarray, lam: np.ndarray, f: dict,
                  status, ipstats: dict, timings: list) -> list:
    """``levels_many`` from the numbers of the fused levels function ``f``
    (``rodopt.nlp.fused.fields``): the same tests on the same quantities."""
    K = len(scenes)
    ok = np.isfinite(f["sentinel"][:, 0]) & np.isfinite(f["X"]).all(axis=(1, 2))
    ok &= ((f["v"] <= FEASIBILITY_TOL) & (f["r"] <= STATIONARITY_RTOL * f["force"] + f["roundoff"])).all(axis=1)
    for j in range(f["dx"].shape[1]):
        ok &= one_branch(f["dx"][:, j], f["de"][:, j], f["scale"][:, j], f["psi2"][:, j])
    ok = np.flatnonzero(ok)
    if not len(ok):
        return [None] * K
    c = Levels(f["X"][ok], f["dX"][ok], *((f[k][ok, 0], f[k][ok, 1]) for k in ("bending", "twist", "work")),
               f["dLdp"][ok], f["ddLdp"][ok])
    done = richardson_results([scenes[k] for k in ok], sts, stack, p[ok], x[ok], lam[ok], status, c,
                              f["theta"][ok] if "theta" in f else None, f["d2"][ok] if "d2" in f else None,
                              f["spin"][ok] if "spin" in f else None, f["v"].max(axis=1)[ok], ipstats,
                              [timings[k] for k in ok])
    return _placed(K, ok, done)
