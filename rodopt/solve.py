"""``solve(scene, N)``: build (or reuse) the NLP of the scene's structure, run IPOPT, and
return one ``Result`` in the scene's physical units."""
from __future__ import annotations

import math
import time
from dataclasses import replace
from typing import Optional

import numpy as np

from rodopt.nlp.assemble import FEASIBILITY_TOL, Timing, assemble
from rodopt.nlp.cache import get_nlp
from rodopt.nlp.guess import initial_state, start_point, start_solution, warm_multipliers
from rodopt.nlp.ipopt import guarded_build, ipopt_options, run_solver
from rodopt.nlp.parameters import check_edge_clamp_reach, scene_parameters, stacked_parameters
from rodopt.nlp.richardson import solve_levels
from rodopt.nlp.status import make as make_status
from rodopt.nlp.structure import structure_of

from .result import Result, Solution
from .scene import Ring, Scene
from .validate import choice, flag, vector3

#: a scene held farther than this many rod lengths from the origin is solved relative to
#: its anchor (at 1e15 L the digits of the shape are lost to cancellation in x₀ + Σ r t)
FAR = 100.0
#: beyond this many rod lengths from the origin even the returned (absolute) nodes cannot
#: hold FEASIBILITY_TOL (ε·1e7 ≈ 2e-9 L) with margin: refused (a result whose nodes lie
#: beyond ≈ 1.1e8 L, where they cannot hold it at all, is never a success:
#: ``rodopt.nlp.assemble.too_far``)
FAR_LIMIT = 1e7


#: what ``solve(seek=...)`` can look for
SEEK_MODES = ("stable",)
#: at most this many escapes along negative modes
SEEK_STEPS = 6
#: amplitudes tried along a mode, as the largest node displacement in units of L
SEEK_AMPLITUDES = (0.05, 0.2, 0.5)


def seek_stable(res: Result, resolve, prefer: Optional[np.ndarray]) -> Result:
    """From the solved ``res``, step along the most negative mode and solve again
    (``resolve(initial)``) while the point is unstable; a step is taken only if it lands
    on a converged point of lower energy.  Records the steps in ``stats.extra["seek"]``."""
    steps = []
    L = res.scene.rod.length
    for _ in range(SEEK_STEPS):
        if not res.success or res.stability.verdict != "unstable":
            break
        mode = res.stability.modes[0]
        signs = (1.0, -1.0)
        if prefer is not None:
            signs = (1.0, -1.0) if float(mode[-1] @ prefer) >= 0.0 else (-1.0, 1.0)
        found = None
        for amp in SEEK_AMPLITUDES:
            for sign in signs:
                new = resolve(res.positions + sign * amp * L * mode)
                if new.success and new.energy < res.energy - 1e-12 * max(1.0, abs(res.energy)):
                    found = (new, sign, amp)
                    break
            if found:
                break
        if found is None:
            break
        new, sign, amp = found
        steps.append({"mode": 0, "sign": sign, "amplitude": amp, "eigenvalue": float(res.stability.smallest),
                      "from_energy": res.energy, "to_energy": new.energy})
        res = new
    res.stats.extra["seek"] = {"steps": steps, "verdict": str(res.stability.verdict) if res.success else "unknown"}
    return res


def is_far(scene) -> bool:
    """Whether ``scene`` is held far from the origin (see ``FAR``)."""
    return max(map(abs, scene.anchor.tolist())) > FAR * scene.rod.length  # plain floats: every solve runs this


def dead_load_total(scene) -> np.ndarray:
    """The resultant of the dead loads, (3,): end forces and the distributed loads × L."""
    if isinstance(scene, Ring):
        return np.zeros(3)
    total = np.asarray(scene.start.force) + np.asarray(scene.end.force)
    for q in scene.uniform_loads:
        total = total + scene.rod.length * np.asarray(q.force_per_length)
    for q in scene.point_loads:
        total = total + np.asarray(q.force)
    return total


def moved_initial(initial, d: np.ndarray):
    """An initial guess moved by ``d`` (3,) with the scene (see ``solve``)."""
    if initial is None or isinstance(initial, Solution):
        return initial
    if isinstance(initial, Result):
        return replace(initial, positions=initial.positions + d)
    if callable(initial):
        def moved(s):
            X = np.asarray(initial(s), dtype=float)
            return X + d[: X.shape[-1]] if X.ndim == 2 else X
        return moved
    try:
        X = np.asarray(initial, dtype=float)
    except (TypeError, ValueError):
        return initial  # initial_state reports it
    return X + d[: X.shape[1]] if X.ndim == 2 and X.shape[1] in (2, 3) else initial


def moved_result(res: Result, d: np.ndarray, scene) -> Result:
    """``res`` of the scene moved by −d, moved back by ``d``: nodes shifted, and the work
    of the dead loads (F·x, which depends on the origin) corrected by F_total·d."""
    out = replace(res, positions=res.positions + d, energy=res.energy - float(dead_load_total(scene) @ d),
                  scene=scene)
    if "stability" in res.__dict__:  # already analysed: a translation does not change it
        out.__dict__["stability"] = res.__dict__["stability"]
    return out


def solve(scene: Scene, N: int = 100, *, length_mode: str = "equal", variant: str = "sin",
          clamp: Optional[str] = None, model: Optional[str] = None, initial=None,
          tol: float = 1e-10, max_iter: int = 500, verbose: bool = False,
          ipopt: Optional[dict] = None, mesh_bound: float = 2.0,
          penalty: tuple = (1.0, 0.5), richardson: Optional[int] = None,
          graph: str = "mx", jit: bool = False, seek: Optional[str] = None,
          prefer=None) -> Result:
    """Compute an equilibrium of ``scene`` with ``N`` edges.

    Parameters
    ----------
    scene : Scene
    N : int
        Number of edges (the rod has N+1 nodes).
    length_mode : {"equal", "total", "penalty"}
        ``"equal"``: every edge has length L/N (hard); ``"total"``: ``Σ r_i = L`` with the
        hard mesh bound ``r_i <= mesh_bound·L/N``; ``"penalty"``: the paper's soft penalty
        ``N^α|λ−1| + N^β max r_i`` with ``penalty = (α, β)``.
    variant : {"sin", "tan"}
        The paper's bending term or Bergou et al.'s.
    clamp : {"node", "edge"}, optional
        Override the clamps' ``form`` (see ``Clamp``).
    model : {"planar", "spatial", "framed"}, optional
        Force a richer model than the scene needs (e.g. to compare formulations).
    initial : None, callable, array or Result
        Initial guess (see ``rodopt.nlp.guess.initial_state``); a Result of the same
        structure warm-starts from its exact variables, one of another N (or the levels
        of ``richardson``) from its nodes and directors resampled.
    tol, max_iter : float, int
        IPOPT's tolerance (in (0, 1e-4]; rodopt also checks stationarity in its own
        scaling, ``rodopt.nlp.assemble.STATIONARITY_RTOL``) and iteration limit.
    verbose : bool
        Show IPOPT's log.
    ipopt : dict, optional
        Further IPOPT options.
    graph : {"mx", "sx"}
        CasADi graph type of the NLP (MX is faster to build and to evaluate here).
    jit : bool
        Use the NLP compiled to C and cached on disk (``rodopt.compiled``): the first
        build of a structure compiles (about a second, needs a C compiler); every later
        build, in any process, loads it in milliseconds instead of rebuilding the
        symbolic derivatives.  ``res.stats.extra["compiled"]`` says which happened.
    richardson : {None, 2, 3}
        Also solve at 2N (and 4N) and return the Richardson-extrapolated nodes (at the N
        mesh), energies and reactions (equal-edge mode only; always the MX graph); the
        error estimates are in ``res.stats.extra["richardson"]``.  Levels that land on
        different equilibria are re-solved along the N level's branch, and otherwise give
        status ``mixed_branches`` (never a success).
    seek : {None, "stable"}
        ``"stable"``: when the equilibrium found is unstable, step along its most
        negative mode and solve again, until the point is stable (at most
        ``SEEK_STEPS`` steps; ElasticRods escapes saddles along negative curvature the
        same way).  The steps taken (mode, sign, amplitude, energy) are in
        ``res.stats.extra["seek"]``; a result still unstable keeps its verdict.
    prefer : (3,) array, optional
        With ``seek``: of the two mirror branches a mode leads to, take the one whose
        displacement of the last node points along ``prefer`` (default: the first
        sign that lowers the energy, + first).

    Returns
    -------
    Result
    """
    t_call = time.perf_counter()
    res = _solve(scene, N, length_mode=length_mode, variant=variant, clamp=clamp, model=model, initial=initial,
                 tol=tol, max_iter=max_iter, verbose=verbose, ipopt=ipopt, mesh_bound=mesh_bound,
                 penalty=penalty, richardson=richardson, graph=graph, jit=jit, seek=seek, prefer=prefer)
    res.stats.wall_seconds = time.perf_counter() - t_call
    return res


def _solve(scene, N, *, length_mode, variant, clamp, model, initial, tol, max_iter, verbose, ipopt, mesh_bound,
           penalty, richardson, graph, jit, seek, prefer) -> Result:
    """``solve`` without its timer (the nested solves of seek, far scenes and self-contact
    call ``solve`` itself: the outermost call's wall time is the one kept)."""
    if not isinstance(scene, (Scene, Ring)):
        raise ValueError(f"scene must be a rodopt.Scene or rodopt.Ring, got {type(scene).__name__}")
    choice("graph", graph, ("mx", "sx"))
    jit = flag("jit", jit)
    if seek is not None:
        choice("seek", seek, SEEK_MODES)
        pref = None if prefer is None else np.asarray(vector3("prefer", prefer, unit=True))

        def again(initial):
            return solve(scene, N, length_mode=length_mode, variant=variant, clamp=clamp, model=model,
                         initial=initial, tol=tol, max_iter=max_iter, verbose=verbose, ipopt=ipopt,
                         mesh_bound=mesh_bound, penalty=penalty, richardson=richardson, graph=graph,
                         jit=jit)
        return seek_stable(again(initial), again, pref)
    elif prefer is not None:
        raise ValueError("prefer is used only with seek='stable'")
    if is_far(scene):
        d = scene.anchor
        reach = float(np.max(np.abs(d))) / scene.rod.length
        if reach > FAR_LIMIT:
            raise ValueError(f"the scene is held {reach:.3g} rod lengths from the origin (Scene.start/end "
                             f"position): double precision cannot place nodes there to rodopt's accuracy "
                             f"({FEASIBILITY_TOL:g} L); put the origin near the rod")
        res = solve(scene.translated(-d), N, length_mode=length_mode, variant=variant, clamp=clamp,
                    model=model, initial=moved_initial(initial, -d), tol=tol, max_iter=max_iter,
                    verbose=verbose, ipopt=ipopt, mesh_bound=mesh_bound, penalty=penalty,
                    richardson=richardson, graph=graph, jit=jit)
        return moved_result(res, d, scene)
    opts = ipopt_options(tol, max_iter, verbose, ipopt)
    st = structure_of(scene, N, length_mode=length_mode, variant=variant, clamp=clamp,
                      model=model, mesh_bound=mesh_bound, penalty=penalty)
    p = scene_parameters(scene, st)
    if richardson is not None:
        if isinstance(richardson, bool) or not isinstance(richardson, (int, np.integer)) or richardson not in (2, 3):
            raise ValueError(f"richardson must be None, 2 (N, 2N) or 3 (N, 2N, 4N), got {richardson!r}")
        if length_mode != "equal":
            raise ValueError("richardson needs length_mode='equal' (nodes at fixed arc lengths)")
        if isinstance(scene, Ring):
            raise ValueError("richardson is not available for a Ring (the stacked levels start and "
                             "report reactions as an open rod does); solve rings at one N")
        sts = [st.refined(2**k) for k in range(richardson)]
        for level in sts[1:]:
            check_edge_clamp_reach(scene, level)
        if isinstance(initial, Solution):
            raise ValueError("initial: a predicted NLP point seeds a single solve, not Richardson levels")
        return solve_levels(scene, sts, stacked_parameters(scene, sts), initial, opts, jit)
    if isinstance(scene, Scene) and scene.self_contact:
        return solve_self_contact(scene, st, p, opts, initial, graph, jit)
    return solve_structure(scene, st, p, opts, initial, graph, jit)


def solve_structure(scene, st, p: np.ndarray, opts: dict, initial, graph: str, jit: bool) -> Result:
    """One IPOPT solve of ``scene`` with the structure ``st`` and checked parameters ``p``."""
    t0 = time.perf_counter()
    nlp, reused = guarded_build(lambda: get_nlp(st, opts, graph, jit))
    build = 0.0 if reused else time.perf_counter() - t0
    x0, warm = start_point(nlp, st, scene, initial)
    # the multipliers too, when IPOPT is told to read them
    lam0 = (warm_multipliers(start_solution(initial), st, nlp) if warm and opts.get("warm_start_init_point") == "yes"
            else None)
    t1 = time.perf_counter()
    x, lam_g, ipstats, status = run_solver(nlp, x0, p, lam0)
    timing = Timing(build, time.perf_counter() - t1, reused, warm)
    return assemble(scene, st, nlp, p, x, lam_g, status, ipstats, timing)


#: self-contact candidate pairs are nodes closer than this × 2a (the broad phase's margin)
PAIR_MARGIN = 1.5
#: at most this many rounds of the active-set loop
PAIR_ROUNDS = 8


def solve_self_contact(scene: Scene, st, p: np.ndarray, opts: dict, initial, graph: str, jit: bool) -> Result:
    """Self-contact by an outer active-set loop: solve with the candidate pairs (nodes
    closer than ``PAIR_MARGIN`` × 2a, from a k-d tree: O(N log N), not all N² pairs), check
    every pair of the result, add the violated and near ones, and solve again (warm) until
    no pair is violated.  The rounds and pairs are in ``res.stats.extra["self_contact"]``."""
    a, L = scene.rod.radius, scene.rod.length
    if L / st.N > a:
        raise ValueError(f"self_contact needs edges no longer than the rod's radius (h = L/N = {L / st.N:.3g} > "
                         f"Rod.radius = {a:.3g}): node distances then resolve contact to O(h²/a); use "
                         f"N >= {math.ceil(L / a)}")
    pairs = set(close_pairs(initial_positions(scene, st, initial, opts, graph, jit), st, a, PAIR_MARGIN))
    rounds, prev = [], initial
    for _ in range(PAIR_ROUNDS):
        res = solve_structure(scene, replace(st, self_pairs=tuple(sorted(pairs))), p, opts, prev, graph, jit)
        new = set(close_pairs(res.positions, st, a, PAIR_MARGIN)) - pairs if res.success else set()
        rounds.append({"pairs": len(pairs), "status": res.status, "iterations": res.stats.iterations,
                       "new_pairs": len(new)})
        if not new:
            break
        pairs |= new
        prev = res
    violated = [q for q in close_pairs(res.positions, st, a, 1.0 - 1e-7) if q not in pairs] if res.success else []
    if violated:  # the loop ran out of rounds with pairs still interpenetrating: not an equilibrium
        status = make_status("not_stationary", f"self-contact unresolved after {PAIR_ROUNDS} rounds: "
                             f"{len(violated)} node pairs closer than 2a without a constraint")
        res = replace(res, success=False, status=status.name, message=status.message)
    res.stats.extra["self_contact"] = {"rounds": rounds, "pairs": len(pairs)}
    return res


def initial_positions(scene, st, initial, opts: dict, graph: str, jit: bool) -> np.ndarray:
    """Nodes (N+1, 3) of the start, in length units (for the first broad phase); a
    predicted NLP point (``Solution``, as ``continuation``'s secant predictor hands over)
    is unpacked by the NLP of its own structure."""
    if isinstance(initial, Solution):
        nlp, _ = guarded_build(lambda: get_nlp(initial.structure, opts, graph, jit))
        return nlp.unpack(initial.x, initial.p).positions * scene.rod.length
    es = initial_state(scene, st.N, initial, nodes=st.node_fractions(), directors=False)
    return es.positions * scene.rod.length


def close_pairs(X: np.ndarray, st, a: float, factor: float) -> list:
    """Node pairs closer than ``factor`` × 2a whose arc-length distance exceeds π a (closer
    along the rod, their nearness is bending, not contact: a hairpin of diameter 2a turns
    through π a), from a k-d tree."""
    from scipy.spatial import cKDTree
    s = st.node_fractions() * (np.linalg.norm(np.diff(X, axis=0), axis=1).sum())
    out = []
    for i, j in cKDTree(X).query_pairs(factor * 2.0 * a):
        i, j = min(i, j), max(i, j)
        if abs(s[j] - s[i]) > math.pi * a + 1e-12:
            out.append((int(i), int(j)))
    return out
