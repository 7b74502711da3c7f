"""Many scenes of one family solved K at a time in one IPOPT call (``solve_many``).

A sweep solves hundreds of scenes that differ only in numbers.  Each solve pays IPOPT's
fixed cost per call and rodopt's own set-up and checks; solving K points of the same
structure in one call (``rodopt.nlp.batch.BatchNLP``: block-diagonal derivatives) pays
them once per K.  Every point is still checked on its own (constraints, stationarity in
rodopt's scaling, Richardson's one-branch test), and a point that fails inside a batch
— or a batch IPOPT does not solve — is solved alone, so one hard point never poisons its
neighbours; ``res.stats.extra["batch"]`` says which happened.

The result of a batched point is the same ``Result`` a lone ``solve`` returns (the same
NLP and checks; IPOPT's termination test runs over the whole batch, so it is rodopt's
per-point check that vouches for each point), except for the timings:
``stats.solve_seconds``, ``stats.build_seconds`` and ``stats.wall_seconds`` are the
point's share (1/K) of the batch's IPOPT call, build and whole call,
``stats.iterations`` the batch's iterations, and ``extra["batch"]`` holds the batch's
size and its whole IPOPT time.
"""
from __future__ import annotations

import inspect
import time
from typing import Optional, Sequence

import numpy as np

from rodopt.nlp.assemble import Timing, assemble
from rodopt.nlp.cache import get_batch
from rodopt.nlp.guess import start_point, start_solution, warm_multipliers
from rodopt.nlp.ipopt import guarded_build, ipopt_options, run_solver
from rodopt.nlp.parameters import check_edge_clamp_reach, scene_parameters, stacked_parameters
from rodopt.nlp.richardson import (
    branch_mismatch,
    check_levels,
    extrapolated,
    level_failure,
    level_numbers,
    level_shapes,
    levels_many,
    levels_multipliers,
    levels_start,
    vectorised,
)
from rodopt.nlp.status import make as make_status
from rodopt.nlp.structure import structure_of

from .result import Result, Solution
from .scene import Ring, Scene
from .solve import is_far, solve
from .validate import flag, integer

#: the keyword options of ``solve`` (``solve_many`` takes the same)
SOLVE_OPTIONS = {k: v.default for k, v in inspect.signature(solve).parameters.items()
                 if v.kind is inspect.Parameter.KEYWORD_ONLY}
#: default number of points per IPOPT call for planar points: the 1000-point cantilever
#: sweep at N = 16/32/64 (``benchmarks/sweep_scaling.py``) ran 1.13× faster at 32 than at
#: 16 and about as fast at 48 and 64 (more IPOPT iterations a batch, each point predicted
#: further ahead), and a batch that IPOPT does not solve is solved again point by point
BATCH = 32
#: the default for 3D (spatial, framed) points, compiled or not: the 45° bend (N = 11 with
#: three Richardson levels, tol 1e-7) ran at 146, 302, 328 and 230 points/s with 1, 4, 8
#: and 16 points per call (1.2 IPOPT iterations a point from the quadratic predictor at 8,
#: 1.8 at 16)
BATCH_3D = 8
#: the default for scenes with obstacles (planar or 3D): a batch takes the iterations of
#: its hardest point, and where the contact set changes a point takes several (the
#: cantilever pushed onto a floor, 200 points with ``CONTACT_WARM_START``: 0.55, 0.57 and
#: 0.84 s at 8, 16 and 32 points per call; 2.3, 2.5 and 4.7 iterations a point)
BATCH_CONTACT = 8
#: IPOPT's iteration limit for a batch (the points alone keep ``max_iter``): a batch takes
#: its hardest point's iterations, each K times a point's work, and a batch IPOPT does not
#: solve is solved again point by point, so a point that needs hundreds of iterations
#: (up to ``max_iter`` = 3000 by default) stops its batch here instead of carrying the
#: other K − 1 through them; a warm sweep's batch takes 1–3, one where a contact set
#: changes 10–16
BATCH_MAX_ITER = 100


def default_batch(model: str, contact: bool = False) -> int:
    """Points per IPOPT call in a sweep whose points are solved in ``model``, with
    obstacles (``contact``) or without: ``BATCH`` for planar points, ``BATCH_3D`` for 3D
    ones, ``BATCH_CONTACT`` with obstacles.  A batch of any size builds in milliseconds
    (``rodopt.nlp.batch``: the point's functions, mapped)."""
    if contact:
        return BATCH_CONTACT
    return BATCH if model == "planar" else BATCH_3D


def solve_many(scenes: Sequence, N: int = 100, *, initial=None, batch: Optional[int] = None, pad: bool = False,
               **options) -> list:
    """Solve ``scenes`` (each as ``solve(scene, N, **options)`` would), K = ``batch`` of
    the same structure per IPOPT call.

    Parameters
    ----------
    scenes : sequence of Scene or Ring
        Consecutive scenes of one structure (same supports, loads, obstacles and N; only
        numbers differ) are batched; the others are solved alone.
    N : int
        Number of edges.
    initial : None, one start for all, or a list of one start per scene
        As for ``solve`` (a Result of the same structure starts from its exact NLP point;
        with ``richardson``, a tuple of one predicted ``Solution`` per level).
    batch : int, optional
        Points per IPOPT call (1: every scene alone, as ``solve``); None (default):
        ``default_batch`` of each group's model and obstacles.
    pad : bool
        Pad a group shorter than ``batch`` (the end of ``scenes``, or a change of
        structure) to ``batch`` points with copies of its last point, so that one batch
        NLP serves every group; the copies' results are dropped.  Default False: a short
        group is a call of its own size (a batch NLP of another K builds in milliseconds,
        ``rodopt.nlp.batch``, and is kept; a copy costs its share of the call).
    **options
        ``solve``'s keyword options.  Batching needs the default ``graph="mx"`` and no
        ``seek``; scenes with self-contact or held far from the origin are solved alone.
        With ``jit=True`` a batch maps the point's compiled library (once the point is
        compiled), otherwise the point's functions expanded to SX.  A batch stops after
        ``BATCH_MAX_ITER`` IPOPT iterations (at most ``max_iter``); its points are then
        solved alone, each with ``max_iter``.

    Returns
    -------
    list of Result
        One per scene, in order.
    """
    scenes = list(scenes)
    unknown = sorted(set(options) - set(SOLVE_OPTIONS) - {"initial"})
    if unknown:
        raise ValueError(f"solve_many: unknown option(s) {', '.join(unknown)}; expected options of rodopt.solve")
    if batch is not None:
        batch = integer("batch", batch, minimum=1)
    flag("pad", pad)
    if isinstance(initial, list):
        if len(initial) != len(scenes):
            raise ValueError(f"initial: expected one start per scene ({len(scenes)}), got {len(initial)}")
        starts = list(initial)
    else:
        starts = [initial] * len(scenes)
    opts = {**SOLVE_OPTIONS, **options}
    alone = batch == 1 or opts["seek"] is not None or opts["graph"] != "mx"
    plans = [None if alone else _plan(scene, N, opts, s) for scene, s in zip(scenes, starts)]
    out: list = [None] * len(scenes)
    i = 0
    while i < len(scenes):
        j = i + 1
        K = (1 if plans[i] is None else batch if batch is not None
             else default_batch(plans[i][0][0].model, bool(plans[i][0][0].contact)))
        while j < len(scenes) and j - i < K and plans[i] is not None and plans[j] is not None \
                and plans[j][0] == plans[i][0]:
            j += 1
        if j - i == 1:
            out[i] = solve(scenes[i], N, initial=starts[i], **options)
        else:
            # padded: one batch NLP serves every group, not one per remainder
            idx = list(range(i, j)) + [j - 1] * ((K - (j - i)) if pad else 0)
            done = _solve_batch([scenes[t] for t in idx], N, [plans[t][1] for t in idx], plans[i][0],
                                [starts[t] for t in idx], opts, options, real=j - i)
            if len(idx) > j - i:
                for res in done[:j - i]:
                    res.stats.extra["batch"].update(size=j - i, padded=K - (j - i))
            out[i:j] = done[:j - i]
        i = j
    return out


def _plan(scene, N: int, opts: dict, start=None) -> Optional[tuple]:
    """``(structures, parameters)`` of a batchable scene (started from ``start``), None
    for one solved alone (``solve`` then says what is wrong, if anything)."""
    if not isinstance(scene, (Scene, Ring)) or is_far(scene) or (isinstance(scene, Scene) and scene.self_contact):
        return None
    richardson = opts["richardson"]
    if richardson is not None and (isinstance(scene, Ring) or opts["length_mode"] != "equal"
                                   or isinstance(richardson, bool) or not isinstance(richardson, (int, np.integer))
                                   or richardson not in (2, 3) or isinstance(start, Solution)):
        return None  # solve() says why
    st = structure_of(scene, N, length_mode=opts["length_mode"], variant=opts["variant"], clamp=opts["clamp"],
                      model=opts["model"], mesh_bound=opts["mesh_bound"], penalty=opts["penalty"])
    if richardson is None:
        return (st,), scene_parameters(scene, st)
    sts = tuple(st.refined(2**k) for k in range(richardson))
    for level in sts[1:]:
        check_edge_clamp_reach(scene, level)
    return sts, stacked_parameters(scene, list(sts))


def _solve_batch(scenes: list, N: int, ps: list, sts: tuple, starts: list, opts: dict, options: dict,
                 real: Optional[int] = None) -> list:
    """One IPOPT call for the K scenes of one structure; each point checked on its own,
    the failures solved alone (only the first ``real`` ones: the rest pad the call)."""
    t0 = time.perf_counter()
    K = len(scenes)
    ipopt = ipopt_options(opts["tol"], opts["max_iter"], opts["verbose"], opts["ipopt"])
    (bnlp, reused) = guarded_build(lambda: get_batch(list(sts), K, ipopt, opts["jit"],
                                                     max_iter=min(ipopt["max_iter"], BATCH_MAX_ITER)))
    base = bnlp.base
    levels = len(sts) > 1
    begun = [levels_start(base, list(sts), s, scene) if levels else start_point(base, sts[0], scene, s)
             for scene, s in zip(scenes, starts)]
    n, m, _ = bnlp.point_sizes
    P = np.concatenate(ps)
    lam0 = _start_multipliers(starts, begun, sts, base) if ipopt.get("warm_start_init_point") == "yes" else None
    t1 = time.perf_counter()
    build = 0.0 if reused else t1 - t0
    x, lam, ipstats, status = run_solver(bnlp, np.concatenate([b[0] for b in begun]), P, lam0)
    spent = time.perf_counter() - t1
    share_of = real or K  # the real points share the call (the copies that pad it are its cost)
    timings = [Timing(build / share_of, spent / share_of, reused, b[1]) for b in begun]
    out: list = [None] * K
    if not (status.success and np.all(np.isfinite(x))):
        lone = [(k, f"the batch of {K}: {status.name}") for k in range(K)]
    elif levels and vectorised(sts[0]):
        got = level_numbers(base, x, P, lam, K, post=bnlp.post, built=bnlp.expanded)  # a batch is built for reuse
        out = levels_many(scenes, list(sts), base, x.reshape(K, n), P.reshape(K, -1), lam.reshape(K, m), got,
                          status, ipstats, timings)
        lone = [(k, f"in the batch of {K}: " + ("refused by rodopt's checks" if r is None else r.status))
                for k, r in enumerate(out) if r is None or not r.success]
    else:
        posts = bnlp.post_values(x, P, lam)
        for k, scene in enumerate(scenes):
            xk, lk, pk = x[k * n:(k + 1) * n], lam[k * m:(k + 1) * m], ps[k]
            out[k] = (_levels_result(scene, list(sts), base, pk, xk, lk, status, posts[k], ipstats, timings[k])
                      if levels else assemble(scene, sts[0], base, pk, xk, lk, status, ipstats, timings[k],
                                              post=posts[k]))
        lone = [(k, f"in the batch of {K}: {r.status}") for k, r in enumerate(out) if not r.success]
    share = (time.perf_counter() - t0) / share_of
    for k, res in enumerate(out):
        if res is not None:
            res.stats.wall_seconds = share
            res.stats.extra["batch"] = {"size": K, "ipopt_seconds": spent, "alone": None}
    for k, why in lone:  # never poisoned by a neighbour: the point alone, from its own start
        if real is not None and k >= real:
            continue
        res = solve(scenes[k], N, initial=starts[k], **options)
        res.stats.extra["batch"] = {"size": K, "ipopt_seconds": spent, "alone": why}
        out[k] = res
    return out


def _start_multipliers(starts: list, begun: list, sts: tuple, base) -> Optional[np.ndarray]:
    """The batch's start multipliers (K·m,) when every point starts exactly (``begun``)
    from a point of the same structure(s) with multipliers (``warm_multipliers``), else
    None."""
    out = []
    for s, (_, warm) in zip(starts, begun):
        if len(sts) > 1:
            lam = levels_multipliers(base, list(sts), s)
        else:
            lam = warm_multipliers(start_solution(s), sts[0], base)
        if not warm or lam is None:
            return None
        out.append(lam)
    return np.concatenate(out)


def _levels_result(scene, sts: list, stack, p, x, lam, status, posts: list, ipstats: dict,
                   timing: Timing) -> Result:
    """The Richardson Result of one batched point; an unsuccessful one (a level refused,
    or levels on two branches) is solved alone by the caller, which retries the branch."""
    status, posts, viol = check_levels(stack, x, p, lam, status, posts)
    if not status.success:
        return level_failure(scene, sts, stack, p, x, lam, status, ipstats, timing, posts)
    shapes = level_shapes(scene, sts, stack, p, x, posts)
    mismatch = branch_mismatch(shapes, posts, scene.rod.length)
    if mismatch is not None:
        return level_failure(scene, sts, stack, p, x, lam, make_status("mixed_branches", mismatch, status.ipopt),
                             ipstats, timing, posts)
    return extrapolated(scene, sts, stack, p, x, lam, status, posts, shapes, viol, ipstats, timing)
