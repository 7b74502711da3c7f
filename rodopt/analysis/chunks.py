"""One chunk of a sweep, solved in a worker: its points in order along their grid lines,
each warm-started from its neighbours (a secant predictor, else the nearest converged
point), ``batch`` points at a time in one IPOPT call (``rodopt.solve_many``), a failure
retried from the nearest converged neighbour and then the default start, and one table
row per point — never an exception for a point.  ``rodopt.analysis.grid`` plans the
chunks; ``rodopt.analysis.sweep`` runs them on an executor and keeps the rows.
"""
from __future__ import annotations

import contextlib
import math
import os
import socket
import time
from collections import deque
from dataclasses import dataclass, replace
from typing import Any, Callable, Optional

import numpy as np

from rodopt.batch import solve_many
from rodopt.nlp.ipopt import load_ipopt
from rodopt.result import Solution
from rodopt.scene import Ring, Scene
from rodopt.solve import solve

from .continuation import feasible_step, self_passage

#: how a point was started: the secant predictor (for a batch, the quadratic through the
#: line's last three points where there are three), a converged neighbour's exact
#: variables, the default (or the user's ``initial``)
STARTS = ("secant", "neighbour", "default")
#: the status of a self-contact point none of whose starts gave an equilibrium of its
#: neighbour's topology: each converged one has twist + writhe jumped from the point it
#: started from (the default start: from the nearest converged neighbour), i.e. it is on
#: another branch, reached through the rod itself (``continuation.self_passage``)
SELF_PASSAGE = "self_passage"
#: converged results a chunk keeps for warm starts (memory: N = 1e5 is MBs per result)
KEEP_RESULTS = 8
#: BLAS threads per worker while a chunk runs (see ``blas_limit``)
BLAS_THREADS = 1
#: reaction components in the table, per support
COMPONENTS = ("fx", "fy", "fz", "mx", "my", "mz")


@dataclass
class ChunkTask:
    """What a worker needs to solve one chunk (pickled to it)."""

    key: str
    points: list         # [(index, line, params)]
    make_scene: Callable
    N: int
    options: dict
    stability: bool
    warm: bool
    predictor: str
    initial: Any
    names: tuple
    scales: dict
    batch: int = 1


def is_problem(obj) -> bool:
    """A ``make_scene`` may return a Scene/Ring, or an object with a ``scene`` and a
    ``solve(N, **options)`` (a ``rodopt.Problem``: its own [solve] options and start)."""
    return not isinstance(obj, (Scene, Ring)) and hasattr(obj, "scene") and callable(getattr(obj, "solve", None))


def make_target(make_scene, params):
    obj = make_scene(**params)
    if isinstance(obj, (Scene, Ring)) or is_problem(obj):
        return obj
    raise ValueError(f"make_scene returned {type(obj).__name__}, expected a rodopt.Scene, Ring or Problem")


def solve_target(target, N: int, options: dict, guess):
    kw = dict(options)
    if guess is not None:
        kw["initial"] = guess
    if is_problem(target):
        return target.solve(N, **kw)
    return solve(target, N, **kw)


def _line_weight(p0: dict, p1: dict, params: dict, names: tuple, scales: dict):
    """Where ``params`` lies on the line from ``p0`` to ``p1``, in units of its step
    (``p1`` at 0, ``p0`` at −1, projected), None if their non-numeric parameters differ
    or the step is zero."""
    num = den = 0.0
    for k in names:
        if k not in scales:
            if not (p0[k] == p1[k] == params[k]):
                return None
            continue
        d0, d1 = p1[k] - p0[k], params[k] - p1[k]
        num, den = num + d1 * d0, den + d0 * d0
    return None if den == 0.0 else num / den


def _levels(res) -> tuple:
    return res.levels or (res.solution,)


def _same_nlps(a: tuple, b: tuple) -> bool:
    return len(a) == len(b) and all(u is not None and v is not None and u.structure == v.structure
                                    for u, v in zip(a, b))


def _secant(prev, last, params: dict, names: tuple, scales: dict):
    """The secant predictor at ``params`` from two converged points ``(params, Result)``:
    a ``Solution`` (a tuple of one per level for Richardson results), None if their NLPs
    differ or the points do not lie on one line through ``params``."""
    (p0, r0), (p1, r1) = prev, last
    a, b = _levels(r0), _levels(r1)
    w = _line_weight(p0, p1, params, names, scales) if _same_nlps(a, b) else None
    if w is None:
        return None
    for u, v in zip(a, b):  # keep the predicted nodes out of the obstacles (see feasible_step)
        if v.structure.contact or v.structure.self_contact:
            w = feasible_step(v, v.x - u.x, v.p - u.p, w)
    out = tuple(Solution(v.structure, v.x + (v.x - u.x) * w, v.p + (v.p - u.p) * w, _lam_ahead(u, v, w))
                for u, v in zip(a, b))
    return out if r1.levels else out[0]


def _equality_rows(sol) -> Optional[np.ndarray]:
    """Which constraint rows of the converged NLP point ``sol`` are equalities (lbg = ubg),
    None where its NLP is not known."""
    nlp = getattr(sol, "nlp", None)
    if nlp is None or sol.lam_g is None or len(getattr(nlp, "lbg", ())) != len(sol.lam_g):
        return None
    return np.asarray(nlp.lbg) == np.asarray(nlp.ubg)


def _lam_ahead(u, v, w: float):
    """The constraint multipliers predicted by the secant (weight ``w`` ahead of ``v``),
    read by IPOPT only with ``warm_start_init_point``: extrapolated on the equality rows;
    an inequality row's multiplier (contact, a length penalty's bounds) keeps its sign
    and is left as it was."""
    eq = _equality_rows(v)
    if eq is None or u.lam_g is None or len(u.lam_g) != len(v.lam_g):
        return v.lam_g
    return np.where(eq, v.lam_g + (v.lam_g - u.lam_g) * w, v.lam_g)


def _quadratic(older, prev, last, group: list, names: tuple, scales: dict) -> Optional[list]:
    """The quadratic predictor at each parameter dict of ``group`` through three
    converged points ``(params, Result)`` of one line (Lagrange extrapolation in the
    coordinate along the line): its error grows like the cube of the distance ahead, the
    secant's like the square, which matters for a batch predicted up to K points ahead.
    One guess per point, computed for all of them at once (one (K, 3) weight matrix per
    level); None where ``_secant`` is None for a point, or where the oldest point is not
    on the line with its own NLPs; the secant's guesses where the oldest point is not
    behind the other two, or with contact (the secant's step is kept out of the
    obstacles, this one is not)."""
    (pa, ra), (p0, r0), (p1, r1) = older, prev, last
    A, B, C = _levels(ra), _levels(r0), _levels(r1)
    s = [_line_weight(p0, p1, params, names, scales) for params in group] if _same_nlps(B, C) else [None]
    sa = _line_weight(p0, p1, pa, names, scales)  # the oldest point's coordinate
    if (any(w is None for w in s) or sa is None or all(pa[k] == p1[k] for k in names if k in scales)
            or not _same_nlps(A, C)):
        return None
    if not sa < -1.0 or any(c.structure.contact or c.structure.self_contact for c in C):
        return [_secant(prev, last, params, names, scales) for params in group]
    s = np.array(s)
    W = np.column_stack([(s - sa) * (s + 1.0) / (-sa), (s - sa) * s / (1.0 + sa), (s + 1.0) * s / ((sa + 1.0) * sa)])
    def ahead(a, b, c):  # the multipliers too (read by IPOPT with warm_start_init_point), as _lam_ahead
        lams, eq = (c.lam_g, b.lam_g, a.lam_g), _equality_rows(c)
        if eq is None or any(v is None or len(v) != len(c.lam_g) for v in lams):
            return [c.lam_g] * len(s)
        return np.where(eq, W @ np.vstack(lams), c.lam_g)

    levels = [(c.structure, W @ np.vstack([c.x, b.x, a.x]), W @ np.vstack([c.p, b.p, a.p]), ahead(a, b, c))
              for a, b, c in zip(A, B, C)]
    out = [tuple(Solution(st, X[k], P[k], lam[k]) for st, X, P, lam in levels) for k in range(len(group))]
    return out if r1.levels else [o[0] for o in out]


def _nan_row() -> dict:
    return {"energy": math.nan, "tip_x": math.nan, "tip_y": math.nan, "tip_z": math.nan,
            "stability": "unknown", "smallest_eigenvalue": math.nan, "iterations": -1,
            "ipopt_seconds": math.nan, "build_seconds": math.nan, "model": ""}


def _result_fields(res, stability: bool) -> dict:
    row = {"status": res.status, "success": bool(res.success), "iterations": int(res.stats.iterations),
           "ipopt_seconds": float(res.stats.solve_seconds), "build_seconds": float(res.stats.build_seconds),
           "model": res.stats.model, "message": "" if res.success else res.message}
    if not res.success:  # no equilibrium: no numbers that could be mistaken for one
        return {**_nan_row(), **row}
    tip = np.asarray(res.tip, dtype=float)
    row.update(energy=float(res.energy), tip_x=float(tip[0]), tip_y=float(tip[1]), tip_z=float(tip[2]))
    try:  # a single-level result computes its reactions here, on first read
        reactions = dict(res.reactions)
    except Exception as exc:  # noqa: BLE001 - reported in the row, never the end of the chunk
        reactions, row["message"] = {}, f"reactions failed: {type(exc).__name__}: {exc}"
    for name, r in reactions.items():
        for c, v in zip(COMPONENTS, (*np.asarray(r.force, float), *np.asarray(r.moment, float))):
            row[f"{name}_{c}"] = float(v)
    row["stability"], row["smallest_eigenvalue"] = "not computed", math.nan
    if stability:
        try:
            st = res.stability
            row["stability"], row["smallest_eigenvalue"] = str(st.verdict), float(st.smallest)
        except Exception as exc:  # noqa: BLE001 - a failed analysis is reported, not fatal
            row["stability"], row["message"] = "unknown", f"stability analysis failed: {exc}"
    return row


def blas_limit():
    """One BLAS thread while a chunk runs (``threadpoolctl``, in the ``sweep`` extra):
    the workers already use every core, and OpenBLAS's own threads then fight them —
    IPOPT's (CasADi's bundled OpenBLAS, under MUMPS) and numpy's on the stability
    analysis's small dense matrices (eigh of 40×40 measured 10× slower with 2 threads on
    2 cores).  Dask's nanny already starts its workers with ``OPENBLAS_NUM_THREADS=1``."""
    try:
        import threadpoolctl
    except ImportError:  # pragma: no cover - the extra brings it
        return contextlib.nullcontext()
    _register_casadi_openblas(threadpoolctl)
    return _blas_controller(threadpoolctl).limit(limits=BLAS_THREADS, user_api="blas")


_CASADI_BLAS = []
#: the ThreadpoolController of this process, once it has found CasADi's OpenBLAS: making
#: one scans every loaded library (≈ 1.8 ms, at each of a sweep's chunks), its ``limit``
#: then costs ≈ 10 µs.  CasADi's OpenBLAS is loaded with its IPOPT plugin when it is
#: registered (``_register_casadi_openblas``); should it still be missing, a new
#: controller is made at each call (one made earlier would miss it).
_CONTROLLER: list = []


def _blas_controller(threadpoolctl):
    if _CONTROLLER:
        return _CONTROLLER[0]
    controller = threadpoolctl.ThreadpoolController()
    if any(lib.prefix == "libcasadi-tp-openblas" for lib in controller.lib_controllers):
        _CONTROLLER.append(controller)
    return controller


def _register_casadi_openblas(threadpoolctl) -> None:
    """Let threadpoolctl find the OpenBLAS CasADi ships (``libcasadi-tp-openblas``), once
    per process, and load it (``load_ipopt``): a worker started by spawn or forkserver
    (Python 3.14's default on Linux), or a Dask worker without a nanny, has not loaded it
    before its first chunk, and a limit made before would miss it (it ran with one
    thread per core)."""
    if _CASADI_BLAS:
        return
    load_ipopt()

    class CasadiOpenBLAS(threadpoolctl.OpenBLASController):
        filename_prefixes = ("libcasadi-tp-openblas",)

    threadpoolctl.register(CasadiOpenBLAS)
    _CASADI_BLAS.append(CasadiOpenBLAS)


#: the BLAS limit a local pool worker holds for its whole life (``hold_blas_limit``)
_HELD: list = []


def hold_blas_limit() -> None:
    """One BLAS thread for the rest of this process (a local pool worker's initializer).
    Entered per chunk instead, the limit cost a forked worker's next solve ≈ 30 ms
    (OpenBLAS starting again after the fork), and every chunk ≈ 1 ms."""
    if not _HELD:
        _HELD.append(blas_limit())  # threadpoolctl applies the limit when it is made


def run_chunk(task: ChunkTask) -> list:
    """Solve the points of ``task`` in order (in a worker); one row dict per point, never
    an exception for a point (a failure is a row with its status)."""
    if _HELD:
        return _run_points(task)
    with blas_limit():
        return _run_points(task)


def _run_points(task: ChunkTask) -> list:
    worker = f"{socket.gethostname()}:{os.getpid()}"
    converged: deque = deque(maxlen=KEEP_RESULTS)  # (position in chunk, index, line, params, Result)
    rows, pts, i = [], task.points, 0
    while i < len(pts):
        j = i + 1  # a batch: consecutive points of one line, once two have converged (a secant)
        while (task.batch > 1 and (len(converged) >= 2 or not task.warm) and j < len(pts) and j - i < task.batch
               and pts[j][1] == pts[i][1]):
            j += 1
        done = _batch_rows(task, i, pts[i:j], converged, worker) if j - i > 1 else {}
        for pos in range(i, j):
            rows.append(done[pos] if pos in done else _point_row(task, pos, *pts[pos], converged, worker))
        i = j
    return rows


def _batch_rows(task: ChunkTask, first: int, group: list, converged: deque, worker: str) -> dict:
    """The rows of the converged points of ``group`` (consecutive points of one line,
    starting at position ``first`` of the chunk), solved K at a time by ``solve_many``
    from the nearest converged neighbour (or the default start); the others are left to
    the one-point path, which retries them from the neighbours and the default."""
    t0 = time.perf_counter()
    calls = []
    try:
        for index, line, params in group:
            target = make_target(task.make_scene, params)
            calls.append(target.solve_call(task.N, **task.options) if is_problem(target)
                         else (target, task.N, {"initial": None, **task.options}))
    except Exception:  # noqa: BLE001 - the one-point path reports the refused scene
        return {}
    if any(getattr(c[0], "self_contact", False) for c in calls):
        return {}  # solve_many solves these alone anyway: the one-point path also checks self-passage
    kw = {k: v for k, v in calls[0][2].items() if k != "initial"}
    if any(c[1] != calls[0][1] or {k: v for k, v in c[2].items() if k != "initial"} != kw for c in calls):
        return {}  # the points' solves differ in more than the scene: one at a time
    start, kind, source = [task.initial if task.initial is not None else c[2]["initial"] for c in calls], "default", -1
    if task.warm and converged:
        near = min(reversed(converged), key=lambda c: _dist(c[3], group[0][2], task.names, task.scales))
        start, kind, source = near[4], "neighbour", near[1]
        last = converged[-1]
        if (task.predictor == "secant" and len(converged) >= 2 and last[0] == first - 1
                and converged[-2][0] == first - 2 and last[2] == group[0][1] == converged[-2][2]):
            # a batch is predicted up to K points ahead: through the last three points of
            # the line where they exist (the 45° bend, K = 8: 1.19 iterations a point
            # against the secant's 2.02)
            three = len(converged) >= 3 and converged[-3][0] == first - 3 and converged[-3][2] == last[2]
            params = [p for _, _, p in group]
            guesses = (_quadratic(converged[-3][3:], converged[-2][3:], last[3:], params, task.names, task.scales)
                       if three else [_secant(converged[-2][3:], last[3:], q, task.names, task.scales) for q in params])
            if guesses is not None and all(g is not None for g in guesses):
                start, kind, source = guesses, "secant", last[1]
    try:
        results = solve_many([c[0] for c in calls], calls[0][1], initial=start, batch=task.batch, **kw)
    except Exception:  # noqa: BLE001 - e.g. an option the batch refuses: one at a time
        return {}
    share = (time.perf_counter() - t0) / len(group)
    rows = {}
    for pos, (index, line, params), res in zip(range(first, first + len(group)), group, results):
        if not res.success:
            continue
        info = res.stats.extra.get("batch") or {}
        t1 = time.perf_counter()
        row = {"point": index, "line": line, "chunk": task.key, **params, "N": task.N, "worker": worker,
               **_result_fields(res, task.stability), "attempts": 1, "start": kind, "warm_from": source,
               "batch": 1 if info.get("alone") else int(info.get("size", 1))}
        row["seconds"] = share + time.perf_counter() - t1
        converged.append((pos, index, line, params, res))
        rows[pos] = row
    return rows


def _point_row(task: ChunkTask, pos: int, index: int, line: int, params: dict, converged: deque,
               worker: str) -> dict:
    """The row of one point solved alone: from the secant predictor or the nearest
    converged neighbour, retried from the neighbour and then the default start.  With
    self-contact, a warm start that converged through the rod itself (``self_passage``
    against the point it started from; the default start against the nearest converged
    neighbour) is retried too, and if no start is left the row is ``SELF_PASSAGE``."""
    t0 = time.perf_counter()
    base = {"point": index, "line": line, "chunk": task.key, **params, "N": task.N, "worker": worker, "batch": 1}
    try:
        target = make_target(task.make_scene, params)
    except Exception as exc:  # noqa: BLE001
        return {**base, **_nan_row(), "status": "error", "success": False, "attempts": 0,
                "start": "none", "warm_from": -1, "seconds": time.perf_counter() - t0,
                "message": f"make_scene: {type(exc).__name__}: {exc}"}
    contact = bool(getattr(target.scene if is_problem(target) else target, "self_contact", False))
    starts = []  # (kind, guess, source index, the converged result its topology must match)
    near = None
    if task.warm and converged:
        last = converged[-1]
        if (task.predictor == "secant" and len(converged) >= 2
                and last[0] == pos - 1 and converged[-2][0] == pos - 2 and last[2] == line == converged[-2][2]):
            guess = _secant(converged[-2][3:], last[3:], params, task.names, task.scales)
            if guess is not None:
                starts.append(("secant", guess, last[1], last[4]))
        near = min(reversed(converged), key=lambda c: _dist(c[3], params, task.names, task.scales))
        starts.append(("neighbour", near[4], near[1], near[4]))
    starts.append(("default", task.initial, -1, None if near is None else near[4]))
    kept, errors, passed = None, [], None  # the last solve that returned: (result, start, source)
    for attempt, (kind, guess, source, before) in enumerate(starts, 1):
        try:
            res = solve_target(target, task.N, task.options, guess)
        except Exception as exc:  # noqa: BLE001 - e.g. a scene the solver refuses at this point
            errors.append(f"{kind} start: {type(exc).__name__}: {exc}")
            continue
        why = None
        if contact and before is not None and res.success:
            why = self_passage(before, before.scene, res, res.scene)
        if why is not None:  # an equilibrium, but of another branch: not this line's point
            res = replace(res, success=False, status=SELF_PASSAGE, message=f"{kind} start: {why}")
            errors.append(res.message)
            passed = (res, kind, source)
        kept = (res, kind, source)
        if res.success:
            break
    if kept is None:
        return {**base, **_nan_row(), "status": "error", "success": False, "attempts": attempt,
                "start": kind, "warm_from": source, "seconds": time.perf_counter() - t0,
                "message": "; ".join(errors)}
    res, kind, source = kept if kept[0].success or passed is None else passed
    row = {**base, **_result_fields(res, task.stability), "attempts": attempt, "start": kind,
           "warm_from": source}
    if errors and not res.success:
        row["message"] = "; ".join(dict.fromkeys([row["message"], *errors]))
    if res.success:
        converged.append((pos, index, line, params, res))
    row["seconds"] = time.perf_counter() - t0
    return row


def _dist(pa: dict, pb: dict, names: tuple, scales: dict) -> float:
    return sum(((pa[k] - pb[k]) / scales[k]) ** 2 if k in scales else float(pa[k] != pb[k]) for k in names)


def error_rows(task: ChunkTask, message: str) -> list:
    return [{"point": i, "line": line, "chunk": task.key, **params, **_nan_row(), "status": "error",
             "success": False, "attempts": 0, "start": "none", "warm_from": -1, "batch": 0, "seconds": math.nan,
             "N": task.N, "worker": "", "message": message} for i, line, params in task.points]


