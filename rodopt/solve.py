"""``solve(scene, N)``: build (or reuse) the NLP of the scene's structure, run IPOPT, and
return one ``Result`` in the scene's physical units."""
from __future__ import annotations

import math
import time
from dataclasses import replace
from typing import Optional

import numpy as np

from ._validate import choice, finite_scalar
from .assemble import assemble
from .energy import VARIANTS
from .guess import initial_state, retwist, ring_state
from .model import LENGTH_MODES, MODELS, Structure, classify, flatten_parameters, ring_parameters, \
    scaled_parameters
from .nlp import get_nlp, run_solver
from .result import Result
from .scene import Clamp, Free, Pin, Ring, Scene


def _kind(s) -> str:
    return "clamp" if isinstance(s, Clamp) else "pin" if isinstance(s, Pin) else "free"


def structure_of(scene: Scene, N: int, *, length_mode: str = "equal", variant: str = "sin",
                 clamp: Optional[str] = None, model: Optional[str] = None,
                 mesh_bound: float = 2.0, penalty: tuple = (1.0, 0.5)) -> Structure:
    """The NLP structure of ``scene`` at resolution ``N`` (validates the options)."""
    if isinstance(N, bool) or not isinstance(N, (int, np.integer)):
        raise ValueError(f"N must be an integer number of edges, got {N!r}")
    choice("length_mode", length_mode, LENGTH_MODES)
    choice("variant", variant, VARIANTS)
    if isinstance(scene, Ring):
        if length_mode != "equal":
            raise ValueError("length_mode must be 'equal' for a Ring")
        st = Structure(model="framed", N=int(N), length_mode="equal", variant=variant,
                       start="ring", end="ring", start_form=None, end_form=None,
                       start_slide=False, end_slide=False, distributed=False,
                       end_moment=False, mesh_bound=0.0, penalty=())
        if N < st.minimum_edges():
            raise ValueError(f"N must be >= {st.minimum_edges()} for a Ring, got {N}")
        return st
    if clamp is not None:
        choice("clamp", clamp, ("node", "edge"))
    auto = classify(scene)
    if model is None:
        model = auto
    else:
        choice("model", model, MODELS)
        if MODELS.index(model) < MODELS.index(auto):
            raise ValueError(f"model={model!r} cannot represent this scene; it needs {auto!r} or richer")
    mesh_bound = finite_scalar("mesh_bound", mesh_bound)
    if length_mode == "total" and mesh_bound < 1.0:
        raise ValueError(f"mesh_bound must be >= 1 (max r_i <= mesh_bound·L/N), got {mesh_bound}")
    pen = ()
    if length_mode == "penalty":
        if not isinstance(penalty, (tuple, list)) or len(penalty) != 2:
            raise ValueError(f"penalty must be a pair (alpha, beta), got {penalty!r}")
        alpha, beta = (finite_scalar("penalty[0] (alpha)", penalty[0]),
                       finite_scalar("penalty[1] (beta)", penalty[1]))
        if not (0 < alpha < 2 and 0 < beta < 1):
            raise ValueError(f"penalty=(alpha, beta) needs alpha in (0, 2) and beta in (0, 1), got {penalty}")
        pen = (alpha, beta)
    a, b = scene.start, scene.end

    def form(s):
        return (clamp or s.form) if isinstance(s, Clamp) else None

    structure = Structure(
        model=model, N=int(N), length_mode=length_mode, variant=variant,
        start=_kind(a), end=_kind(b), start_form=form(a), end_form=form(b),
        start_slide=not isinstance(a, Free) and a.slide is not None,
        end_slide=not isinstance(b, Free) and b.slide is not None,
        distributed=any(np.any(np.asarray(q.force_per_length) != 0) for q in scene.loads),
        end_moment=isinstance(b, Free) and b.moment != 0.0,
        mesh_bound=mesh_bound if length_mode == "total" else 0.0, penalty=pen)
    if N < structure.minimum_edges():
        raise ValueError(f"N must be >= {structure.minimum_edges()} for these supports "
                         f"({structure.start}/{structure.end}, clamp forms "
                         f"{structure.start_form}/{structure.end_form}), got {N}")
    return structure


def _ipopt_options(tol: float, max_iter: int, verbose: bool, extra: Optional[dict]) -> dict:
    tol = finite_scalar("tol", tol, positive=True)
    if isinstance(max_iter, bool) or not isinstance(max_iter, (int, np.integer)) or max_iter < 0:
        raise ValueError(f"max_iter must be an integer >= 0, got {max_iter!r}")
    opts = {"tol": tol, "acceptable_tol": max(1e-6, tol), "max_iter": int(max_iter),
            "print_level": 5 if verbose else 0, "sb": "yes"}
    if extra is not None and not isinstance(extra, dict):
        raise ValueError(f"ipopt must be a dict of IPOPT options, got {type(extra).__name__}")
    for k, v in (extra or {}).items():
        if not isinstance(k, str):
            raise ValueError(f"ipopt: option names must be strings, got {k!r}")
        if isinstance(v, float) and not math.isfinite(v):
            raise ValueError(f"ipopt: option {k!r} must be finite, got {v!r}")
        if not isinstance(v, (str, int, float)) or isinstance(v, bool):
            raise ValueError(f"ipopt: option {k!r} must be a number or a string, got {v!r}")
    opts.update(extra or {})
    return opts


def _check_scene_numbers(scene, st: Structure, p: np.ndarray) -> None:
    """Checks that need N or the scaled numbers, before IPOPT runs."""
    if not np.all(np.isfinite(p)):
        raise ValueError("the nondimensional scene is not finite (forces·L²/B, moments·L/B or "
                         "loads·L³/B overflow): express the scene in more balanced units")
    if isinstance(scene, Ring):
        dturns = abs(scene.turns)
    else:
        ta = scene.start.turns if isinstance(scene.start, Clamp) else 0.0
        tb = scene.end.turns if isinstance(scene.end, Clamp) else 0.0
        dturns = abs(tb - ta) if st.model == "framed" else 0.0
    if st.model == "framed" and 2.0 * dturns >= st.N:
        raise ValueError(f"N = {st.N} cannot resolve {dturns:g} turns of imposed twist: the twist per "
                         f"edge would reach π and alias (the winding would be lost); use N > "
                         f"{int(2 * dturns)} (N ≥ {int(8 * dturns) + 1} for accuracy)")
    if st.end_moment and st.variant == "sin":
        # a sin² node resists a moment of at most B/h (the ghost half cell 2B/h); with other
        # loads acting the bound is not sharp, so only the certain case is refused
        m = abs(scene.end.moment) * scene.rod.length / scene.rod.bending
        pure = not scene.loads and not np.any(scene.end.force) and not np.any(scene.start.force)
        limit = 1.0 if pure else 2.0
        if m / st.N > limit:
            raise ValueError(f"no discrete equilibrium: the end moment |M|h/B = {m / st.N:.3g} exceeds "
                             f"{limit:g}, the most a sin² node resists at N = {st.N}; use N > "
                             f"{m / limit:.3g} or variant='tan'")


def solve(scene: Scene, N: int = 100, *, length_mode: str = "equal", variant: str = "sin",
          clamp: Optional[str] = None, model: Optional[str] = None, initial=None,
          tol: float = 1e-10, max_iter: int = 500, verbose: bool = False,
          ipopt: Optional[dict] = None, mesh_bound: float = 2.0,
          penalty: tuple = (1.0, 0.5), richardson: Optional[int] = None,
          graph: str = "mx", jit: bool = False) -> Result:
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
        Initial guess (see ``rodopt.guess.initial_state``); a Result of the same
        structure warm-starts from its exact variables.
    tol, max_iter : float, int
        IPOPT's tolerance and iteration limit.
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
        error estimates are in ``res.stats.extra["richardson"]``.

    Returns
    -------
    Result
    """
    if not isinstance(scene, (Scene, Ring)):
        raise ValueError(f"scene must be a rodopt.Scene or rodopt.Ring, got {type(scene).__name__}")
    choice("graph", graph, ("mx", "sx"))
    if richardson is not None:
        if richardson not in (2, 3) or isinstance(richardson, bool):
            raise ValueError(f"richardson must be None, 2 (N, 2N) or 3 (N, 2N, 4N), got {richardson!r}")
        if length_mode != "equal":
            raise ValueError("richardson needs length_mode='equal' (nodes at fixed arc lengths)")
        if isinstance(scene, Ring):
            raise ValueError("richardson is not available for a Ring: its gauge (first edge of the "
                             "regular N-gon) differs between N and 2N")
        from .richardson import solve_levels
        st = structure_of(scene, N, length_mode=length_mode, variant=variant, clamp=clamp,
                          model=model, mesh_bound=mesh_bound, penalty=penalty)
        sts = [replace(st, N=st.N * 2**k) for k in range(richardson)]
        return solve_levels(scene, sts, initial, _ipopt_options(tol, max_iter, verbose, ipopt), bool(jit))
    st = structure_of(scene, N, length_mode=length_mode, variant=variant, clamp=clamp,
                      model=model, mesh_bound=mesh_bound, penalty=penalty)
    _check_edge_clamp_reach(scene, st)
    ring = isinstance(scene, Ring)
    p = flatten_parameters(ring_parameters(scene, st.N) if ring else scaled_parameters(scene))
    _check_scene_numbers(scene, st, p)
    t0 = time.perf_counter()
    nlp, reused = _build(lambda: get_nlp(st, _ipopt_options(tol, max_iter, verbose, ipopt), graph, bool(jit)))
    build = 0.0 if reused else time.perf_counter() - t0
    warm = False
    raw = getattr(initial, "_raw", None)
    if raw and raw.get("structure") == st:
        x0, warm = np.clip(raw["x"], nlp.lbx, nlp.ubx), True
        old_scene = getattr(initial, "scene", None)
        if st.model == "framed" and old_scene is not None and "p" in raw:
            x0 = nlp.pack(retwist(nlp.unpack(x0, raw["p"]), old_scene, scene))
    else:
        if ring:
            x0 = nlp.pack(ring_state(scene, st.N, initial))
        else:
            x0 = nlp.pack(initial_state(scene, st.N, initial, equal=st.length_mode == "equal",
                                        directors=st.model == "framed"))
    t1 = time.perf_counter()
    x, lam_g, ipstats, status = run_solver(nlp, x0, p)
    solve_s = time.perf_counter() - t1
    return assemble(scene, st, nlp, p, x, lam_g, status, ipstats, build, solve_s, reused, warm)


def _build(make):
    """Build (or fetch) an NLP; CasADi's construction errors (e.g. an unknown IPOPT option)
    become a ValueError that says so."""
    try:
        return make()
    except RuntimeError as exc:
        lines = [l for l in str(exc).splitlines() if l.strip()]
        raise ValueError("ipopt: building the solver failed (an unknown or invalid IPOPT option?): "
                         + (lines[-1][:300] if lines else "")) from None


def _check_edge_clamp_reach(scene: Scene, st: Structure) -> None:
    """With edge clamps the fixed edges shorten the free span: check it is reachable."""
    fa, fb = st.fixed_edges
    if st.start == "ring" or not (fa or fb) or st.start == "free" or st.end == "free" or st.start_slide or st.end_slide:
        return
    L, h = scene.rod.length, scene.rod.length / st.N
    pa, pb = np.asarray(scene.start.position), np.asarray(scene.end.position)
    if fa:
        pa = pa + h * np.asarray(scene.start.tangent)
    if fb:
        pb = pb - h * np.asarray(scene.end.tangent)
    span = L - h * (fa + fb)
    if np.linalg.norm(pb - pa) > span * (1 - 1e-12):
        raise ValueError(f"infeasible scene at N={st.N}: with the paper's edge clamp the free "
                         f"edges must span {np.linalg.norm(pb - pa):.6g} but have length {span:.6g}")
