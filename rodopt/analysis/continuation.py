"""Following an equilibrium branch in a scalar scene parameter, and locating the
parameter at which its stability changes.

``continuation`` warm-starts each IPOPT solve from a secant predictor of the two
previous points (same NLP, exact variables, so twist winding and buckling direction are
kept), halves the step where a solve fails, records every point's stability, and
returns what it has if interrupted.  ``critical_point`` brackets a sign change of the
smallest reduced-Hessian eigenvalue and refines it with Brent's method.
"""
from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np
from scipy.optimize import brentq

from rodopt.discrete.geometry import writhe
from rodopt.nlp.ipopt import CONTACT_WARM_START
from rodopt.result import Result, Solution
from rodopt.scene import Clamp, Scene
from rodopt.solve import solve


@dataclass
class Branch:
    """A branch of equilibria.

    Attributes
    ----------
    parameter : (n,) array
        Parameter values reached (including intermediate points from step halving).
    energy : (n,) array
    stable : (n,) bool array
        Stability verdict ``== "stable"`` at each point.
    verdict : list of str
    smallest_eigenvalue : (n,) array
    tip : (n, 3) array
        Last node position.
    reactions : list of dict
        ``Result.reactions`` at each point.
    results : list of Result
    complete : bool
        False if the branch stopped early (failure or interrupt); see ``message``.
    message : str
    seconds : float
        Wall time of the whole branch.
    folds : list of float
        Parameters of the folds passed (arclength continuation only).
    """

    parameter: np.ndarray
    energy: np.ndarray
    stable: np.ndarray
    verdict: list
    smallest_eigenvalue: np.ndarray
    tip: np.ndarray
    reactions: list
    results: list
    complete: bool
    message: str
    seconds: float = 0.0
    folds: list = field(default_factory=list)


def progress_bar(progress, total, desc: str, unit: str = "pt", delay: float = 0.0):
    """The tqdm bar on stderr of ``progress=True`` (as ``rodopt.sweep`` draws), or None.

    Parameters
    ----------
    progress : bool or callable
        True: a bar; False or a callable (called by the loop itself): no bar.
    total : int or None
        Steps in all (None: unknown, the bar counts).
    desc : str
        The bar's label.
    unit : str
        What a step is.
    delay : float
        Seconds before the bar appears (s): a loop that ends sooner prints nothing.
    """
    if progress is not True:
        return None
    from tqdm import tqdm  # a dependency; imported here so that solving never pays for it
    return tqdm(total=total, unit=unit, desc=desc, file=sys.stderr, dynamic_ncols=True, delay=delay)


def continuation(make_scene: Callable[[float], Scene], values: Sequence[float], N: int = 100, *,
                 initial=None, stability: bool = True, progress: bool | Callable = False,
                 max_halvings: int = 8, warm: bool = True, interior_warm: bool = True,
                 **solve_options) -> Branch:
    """Follow the equilibrium branch of ``make_scene(v)`` for ``v`` in ``values``.

    Parameters
    ----------
    make_scene : callable
        ``float -> Scene``; the structure (support types, N) must not change with v.
    values : sequence of float
        Parameter values in the order to follow them.
    N : int
    initial : optional
        Initial guess for the first value (see ``solve``).
    stability : bool
        Compute the stability verdict at every point.
    progress : bool or callable
        True: a tqdm bar on stderr (values reached of ``len(values)``); a callable gets
        ``(values reached, len(values))`` after each point.  Default: nothing printed.
    max_halvings : int
        How many times a failed step may be halved before the branch stops.
    warm : bool
        Warm-start each point from the branch (secant predictor).  ``False`` solves every
        point from ``initial`` (or the default guess): the way to follow a trivial branch
        (straight strut, straight twisted rod, circular ring) through its instability,
        since IPOPT's inertia correction slides off an unstable point when it has to move.
    interior_warm : bool
        For a scene with contact (inequality rows), solve the warm-started points with
        ``rodopt.nlp.ipopt.CONTACT_WARM_START`` (a small initial barrier parameter, the
        start's slacks kept; the caller's ``ipopt`` options take precedence); a point that
        fails so is solved again with the plain options before the step is halved.
    **solve_options
        Passed to ``solve``.

    Returns
    -------
    Branch
    """
    values = [float(v) for v in values]
    if not values:
        raise ValueError("values must contain at least one parameter value")
    if not all(np.isfinite(values)):
        raise ValueError("values must be finite")
    pts: list[tuple[float, Result]] = []
    complete, message = True, "branch complete"
    t0 = time.perf_counter()
    target_i = 0
    bar = progress_bar(progress, len(values), "continuation")
    try:
        prev_guess = initial
        while target_i < len(values):
            target = values[target_i]
            lo = pts[-1][0] if pts else None
            v, halvings = target, 0
            while True:
                if not warm:
                    guess = prev_guess
                elif len(pts) >= 2:
                    guess = _predict(pts, v)
                else:
                    guess = pts[-1][1] if pts else prev_guess
                scene = make_scene(v)
                res = None
                if interior_warm and warm and pts and _has_contact(scene):
                    opts = dict(solve_options, ipopt={**CONTACT_WARM_START, **(solve_options.get("ipopt") or {})})
                    res = solve(scene, N, initial=guess, **opts)
                if res is None or not res.success:
                    res = solve(scene, N, initial=guess, **solve_options)
                passed = None
                if res.success and getattr(scene, "self_contact", False) and pts:
                    why = self_passage(pts[-1][1], pts[-1][1].scene, res, scene)
                    if why is not None:
                        passed = f"between parameters {lo:.8g} and {v:.8g} {why}"
                if res.success and passed is None:
                    break
                if lo is None or halvings >= max_halvings:
                    complete = False
                    message = (f"stopped at parameter {v:.8g}: "
                               + (passed if passed else f"{res.status} ({res.message})")
                               + f"; last converged value {lo!r}")
                    res = None if passed else res
                    break
                v = 0.5 * (lo + v)
                halvings += 1
            if res is None or not res.success:
                break
            if stability:
                _ = res.stability
            pts.append((v, res))
            if v == target:
                target_i += 1
                if bar is not None:
                    bar.update(1)
            if bar is not None:
                bar.set_postfix_str(f"value={v:.6g}", refresh=False)
            elif callable(progress):
                progress(target_i, len(values))
    except KeyboardInterrupt:
        complete, message = False, f"interrupted after {len(pts)} points"
    finally:
        if bar is not None:
            bar.close()
    return branch_of(pts, complete, message, time.perf_counter() - t0, stability)


def _has_contact(scene) -> bool:
    """Whether ``scene`` has inequality rows (obstacles or self-contact)."""
    return bool(getattr(scene, "obstacles", ()) or getattr(scene, "self_contact", False))


def _predict(pts, v: float):
    """Secant predictor from the last two points of the branch (same structure)."""
    (v0, r0), (v1, r1) = pts[-2], pts[-1]
    a, b = r0.solution, r1.solution
    if a is None or b is None or a.structure != b.structure or v1 == v0:
        return r1
    w = (v - v1) / (v1 - v0)
    if b.structure.contact or b.structure.self_contact:
        w = feasible_step(b, b.x - a.x, b.p - a.p, w)
        if w == 0.0:
            return r1
    # the predictor already extrapolates the twist: a point without a scene, so that
    # solve() does not spread the turns a second time; it keeps the last point's
    # multipliers (an interior-point warm start reads them, CONTACT_WARM_START)
    return Solution(b.structure, b.x + (b.x - a.x) * w, b.p + (b.p - a.p) * w, b.lam_g)


#: with self-contact, a step whose twist + writhe (``linking``) changes by more than this
#: is refused (halved): the sum changes by the turns the clamps add, continuously, except
#: where two strands pass through each other, where it jumps by ±2 — and the node-pair
#: rows only hold the pairs that were close at the start of a solve, so a long step can
#: carry a strand through another (seen at 2.3 turns in tests/test_plectoneme.py's scene)
LINK_JUMP = 1.0


def linking(res: Result) -> float:
    """Twist + writhe of a result's centreline and frames (turns): the frames' twist
    angles over 2π plus ``rodopt.discrete.geometry.writhe`` of the nodes."""
    cached = res.__dict__.get("_linking")  # writhe is O(N²): once per result
    if cached is None:
        cached = res.__dict__["_linking"] = float(np.sum(res.twist_angles)) / (2.0 * math.pi) + writhe(res.positions)
    return cached


def imposed_turns(scene: Scene) -> float:
    """The turns the clamps impose on the material frame, end minus start (turns; 0
    without two clamps): twist + writhe follows them continuously along a branch."""
    if isinstance(scene.start, Clamp) and isinstance(scene.end, Clamp):
        return float(scene.end.turns - scene.start.turns)
    return 0.0


def self_passage(before: Result, scene_before: Scene, after: Result, scene_after: Scene) -> str | None:
    """Why ``after`` is not on the branch of ``before``, or None if it is.

    Twist + writhe (``linking``, turns) changes continuously with the clamps' turns and the
    shape, except where one strand passes through another, where it jumps by ±2; a change
    of ``linking`` beyond the change of the imposed turns by more than ``LINK_JUMP`` is
    such a passage, reached through a state the node-pair rows did not hold apart.

    Parameters
    ----------
    before, after : Result
        Two converged points of one self-contact scene family (``after`` started from
        ``before``, or is compared with it).
    scene_before, scene_after : Scene
        Their scenes (for the clamps' turns).

    Returns
    -------
    str or None
        The passage, in words (twist + writhe of both points, turns), or None.
    """
    a, b = linking(before), linking(after)
    jump = (b - a) - (imposed_turns(scene_after) - imposed_turns(scene_before))
    if abs(jump) <= LINK_JUMP:
        return None
    return (f"the rod passed through itself (twist + writhe went from {a:.4f} to {b:.4f} turns, "
            f"{jump:+.4f} beyond the clamps' turns): another branch")


#: halvings of a secant step that would carry a node into an obstacle
INSIDE_HALVINGS = 6


def feasible_step(b: Solution, dx: np.ndarray, dp: np.ndarray, w: float) -> float:
    """The largest ``w / 2^k`` (k ≤ ``INSIDE_HALVINGS``, else 0) at which the secant
    point ``b + w·(dx, dp)`` keeps every inequality row (contact clearance) ≥ 0: a
    predictor that carries a node through an obstacle makes the interior-point solver
    restore feasibility first (measured: 21 iterations on the step where a cantilever's
    tip first reaches a floor, against 2 from a feasible start)."""
    nlp = b.nlp
    if nlp is None or not all(hasattr(nlp, k) for k in ("constraint_values", "lbg", "ubg")):
        return w
    rows = np.isinf(nlp.ubg) & np.isfinite(nlp.lbg)
    if not rows.any():
        return w
    for _ in range(INSIDE_HALVINGS + 1):
        g = nlp.constraint_values(b.x + dx * w, b.p + dp * w)
        if np.all(g[rows] >= nlp.lbg[rows]):
            return w
        w *= 0.5
    return 0.0


def branch_of(pts, complete: bool, message: str, seconds: float, stability: bool) -> Branch:
    res = [r for _, r in pts]
    ver = [r.stability.verdict if stability else "not computed" for r in res]
    eig = np.array([r.stability.smallest if stability else np.nan for r in res])
    return Branch(parameter=np.array([v for v, _ in pts]),
                  energy=np.array([r.energy for r in res]),
                  stable=np.array([v == "stable" for v in ver], dtype=bool), verdict=ver,
                  smallest_eigenvalue=eig,
                  tip=np.array([r.tip for r in res]).reshape(-1, 3),
                  reactions=[r.reactions for r in res], results=res,
                  complete=complete, message=message, seconds=seconds)


@dataclass
class CriticalPoint:
    """Where the smallest reduced-Hessian eigenvalue crosses zero.

    Attributes
    ----------
    parameter : float
    result : Result
        The equilibrium at the critical parameter.
    mode : (N+1, 3) array
        Critical mode (node displacements, max norm 1).
    evaluations : int
        Solves used.
    """

    parameter: float
    result: Result
    mode: np.ndarray
    evaluations: int
    history: list = field(default_factory=list)


def critical_point(make_scene: Callable[[float], Scene], lo: float, hi: float, N: int = 100, *,
                   xtol: float = 1e-12, initial=None, **solve_options) -> CriticalPoint:
    """Locate the parameter in ``[lo, hi]`` where the stability verdict changes.

    Each parameter is solved from the same initial guess (the default one, or
    ``initial``), so the search stays on the branch that guess selects (the straight
    strut, the straight twisted rod, the circular ring); Brent's method finds the zero of
    the smallest reduced-Hessian eigenvalue.

    Raises
    ------
    ValueError
        If the bracket is invalid or the smallest eigenvalue has the same sign at both ends.
    """
    lo, hi = float(lo), float(hi)
    if not (np.isfinite(lo) and np.isfinite(hi)) or lo == hi:
        raise ValueError(f"lo and hi must be distinct finite numbers, got {lo}, {hi}")
    solved: dict[float, Result] = {}
    history: list[tuple[float, float]] = []

    def smallest(v: float) -> float:
        # every point from the same guess: a warm start from a far point may slide off an
        # unstable branch (IPOPT's inertia correction follows negative curvature)
        res = solve(make_scene(v), N, initial=initial, **solve_options)
        if not res.success:
            raise RuntimeError(f"solve failed at parameter {v:.10g}: {res.status}: {res.message}")
        solved[v] = res
        lam = res.stability.smallest
        history.append((v, lam))
        return lam

    a, b = smallest(lo), smallest(hi)
    if np.sign(a) == np.sign(b):
        raise ValueError(f"the smallest eigenvalue does not change sign on [{lo}, {hi}] "
                         f"({a:.4g} and {b:.4g}): widen the bracket")
    pc = brentq(smallest, lo, hi, xtol=xtol, rtol=4 * np.finfo(float).eps)
    res = solved.get(pc) or solve(make_scene(pc), N, **solve_options)
    st = res.stability
    return CriticalPoint(parameter=pc, result=res, mode=st.modes[0], evaluations=len(history),
                         history=history)


def critical_parameter(make_scene: Callable[[float], Scene], lo: float, hi: float, N: int = 100,
                       **options) -> float:
    """The parameter in ``[lo, hi]`` at which the stability verdict changes (see
    ``critical_point`` for the mode and the equilibrium there)."""
    return critical_point(make_scene, lo, hi, N, **options).parameter
