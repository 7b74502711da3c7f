"""Pseudo-arclength continuation through folds.

Natural-parameter continuation (``rodopt.continuation``) cannot pass a fold, and IPOPT
— a minimiser with inertia correction — slides off unstable equilibria.  Here the KKT
equations ``∇ₓL(x, λ; p(t)) = 0, g(x; p(t)) = 0`` are followed in ``(x, λ, t)`` by a
predictor along the tangent and a Newton corrector on the KKT system bordered by the
arclength equation ``τₓ·(x − x₀) + τₜ (t − t₀) = ds``, with the NLP's exact Hessian; so
saddles and the unstable part of a branch are traced and labelled.  A fold is where the
tangent's parameter component ``τₜ`` changes sign; there the smallest reduced
eigenvalue crosses zero.

Only structures without inequality constraints (equal edges) are supported.  A scene
with ``self_contact=True`` is followed while no node pair is near contact (its NLP then
has no clearance rows): every point is checked against all node pairs, and a step that
reaches contact, or whose twist + writhe jumps (a strand passed through another between
two points, ``rodopt.analysis.continuation.LINK_JUMP``), is refused like a failed step.
"""
from __future__ import annotations

import time
from typing import Callable

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.optimize import brentq

from rodopt.nlp.assemble import Timing, assemble
from rodopt.nlp.parameters import scene_parameters
from rodopt.nlp.stability import to_scipy
from rodopt.nlp.status import make as make_status
from rodopt.result import Result
from rodopt.scene import Scene
from rodopt.solve import close_pairs, is_far, moved_initial, moved_result, solve

from .continuation import Branch, branch_of, progress_bar, self_passage

#: a node pair closer than this × 2a is in contact (as ``rodopt.solve``'s final check)
CONTACT_FACTOR = 1.0 - 1e-7


def arclength_continuation(make_scene: Callable[[float], Scene], start: float, stop: float,
                           N: int = 100, *, ds: float = 0.02, ds_max: float = 0.2,
                           max_steps: int = 400, tol: float = 1e-10, initial=None,
                           progress: bool | Callable = False, max_halvings: int = 8,
                           **solve_options) -> Branch:
    """Follow the equilibria of ``make_scene(t)`` from ``t = start`` through folds until
    ``t`` leaves the interval between ``start`` and ``stop`` (at either end), recording
    stability at every point.

    Parameters
    ----------
    make_scene : callable
        ``float -> Scene`` with a fixed structure.
    start, stop : float
        Parameter range.
    N : int
    ds, ds_max : float
        Initial and largest arclength step, in the norm ``√(|x|²/n + t²)`` of the NLP
        variables (nondimensional) and the parameter.
    max_steps : int
    tol : float
        Newton tolerance on the KKT residual.
    initial : optional
        Initial guess for the first (IPOPT) solve.
    progress : bool or callable
        True: a tqdm bar on stderr counting the points (the total is not known in
        advance), with the parameter and the folds found; a callable gets ``(points,
        max_steps + 1)`` after each point.  Default: nothing printed.
    max_halvings : int
        With ``self_contact``: how many times a step refused (it reaches contact, or the
        rod passes through itself) may be halved, from ``ds``, before the branch stops.

    Returns
    -------
    Branch
        With ``message`` listing the folds found (parameter values).  Not ``complete``
        if a scene with ``self_contact`` reaches contact or would pass through itself
        (the message says which and where): the points kept are all contact-free
        equilibria of one topology.

    Raises
    ------
    ValueError
        If the first point does not converge, or its NLP has inequality rows (obstacles,
        or node pairs of a self-contact scene already near contact: follow those with
        ``rodopt.continuation``).
    """
    t0 = time.perf_counter()
    given = make_scene
    d = given(start).anchor if is_far(given(start)) else None
    if d is not None:  # far from the origin: follow the branch relative to the anchor
        initial = moved_initial(initial, -d)

        def make_scene(t):
            return given(t).translated(-d)
    first = solve(make_scene(start), N, initial=initial, tol=tol, **solve_options)
    if not first.success:
        raise ValueError(f"the first point did not converge ({first.status}): {first.message}")
    nlp, st = first.solution.nlp, first.solution.structure
    contact = bool(getattr(make_scene(start), "self_contact", False))
    if contact and st.self_pairs:
        raise ValueError(f"arclength continuation follows a self_contact scene only where no node pair is near "
                         f"contact; at parameter {start:g} {len(st.self_pairs)} pairs are: follow it with "
                         "rodopt.continuation")
    if np.any(~np.isclose(nlp.lbg, nlp.ubg)) or np.any(np.isfinite(nlp.lbx)) or np.any(np.isfinite(nlp.ubx)):
        raise ValueError("arclength continuation needs an NLP with equality constraints only "
                         "(length_mode='equal')")
    kkt = nlp.kkt_functions()
    hess = nlp.lagrangian_hessian()
    n, m = nlp.n_var, nlp.n_con
    w = 1.0 / np.sqrt(n)  # arclength weight of x (so that ds is O(1) per unit change of t)

    def params(t):
        return scene_parameters(make_scene(t), st)

    def dparams(t, h=1e-6):
        return (params(t + h) - params(t - h)) / (2 * h)

    def jac(x, lam, t):
        p = params(t)
        H, J = hess(x, p, lam)
        F, Ft = kkt(x, p, lam, dparams(t))
        K = sp.bmat([[to_scipy(H), to_scipy(J).T], [to_scipy(J), None]], format="csc")
        return np.asarray(F).reshape(-1), K, np.asarray(Ft).reshape(-1)

    def tangent(x, lam, t, prev=None):
        F, K, Ft = jac(x, lam, t)
        dz = spla.splu(K).solve(-Ft)  # d(x, λ)/dt
        tau = np.concatenate([dz, [1.0]])
        norm = np.sqrt(w**2 * dz[:n] @ dz[:n] + 1.0)
        tau /= norm
        if prev is not None and (w**2 * tau[:n] @ prev[:n] + tau[-1] * prev[-1]) < 0:
            tau = -tau
        return tau

    def correct(x, lam, t, tau, ds):
        """Newton on the KKT system bordered by the arclength equation; (z, iterations)
        or (None, iterations) if it does not converge."""
        z = np.concatenate([x, lam, [t]]) + ds * tau
        for it in range(12):
            xz, lz, tz = z[:n], z[n:n + m], z[-1]
            try:
                F, K, Ft = jac(xz, lz, tz)
            except ValueError:  # the iterate left the scenes make_scene accepts (e.g. turns N cannot resolve)
                return None, it
            arc = w**2 * tau[:n] @ (xz - x) + tau[-1] * (tz - t) - ds
            res = np.concatenate([F, [arc]])
            if np.max(np.abs(res)) < tol:
                return z, it
            row = sp.csr_matrix(np.concatenate([w**2 * tau[:n], np.zeros(m)]))
            A = sp.bmat([[K, sp.csc_matrix(Ft.reshape(-1, 1))],
                         [row, sp.csc_matrix([[tau[-1]]])]], format="csc")
            try:
                z = z - spla.splu(A).solve(res)
            except RuntimeError:
                return None, it
            if not np.all(np.isfinite(z)):
                return None, it
        return None, it

    def refine_fold(x, lam, t, tau, ds):
        """The fold between (x, λ, t) and the point ds further: where the tangent's
        parameter component vanishes (Brent on the arclength)."""
        def tt(sig):
            z, _ = correct(x, lam, t, tau, sig)
            if z is None:
                raise RuntimeError("corrector failed while refining a fold")
            return tangent(z[:n], z[n:n + m], z[-1], tau)[-1], z[-1]
        sig = brentq(lambda q: tt(q)[0], 1e-9 * ds, ds, xtol=1e-12 * max(ds, 1.0))
        return float(tt(sig)[1])

    x, lam, t = first.solution.x, first.solution.lam_g, float(start)
    direction = 1.0 if stop >= start else -1.0
    tau = tangent(x, lam, t)
    if tau[-1] * direction < 0:
        tau = -tau
    pts = [(t, first)]
    folds = []
    lo_t, hi_t = min(start, stop), max(start, stop)
    complete, message = False, ""
    bar = progress_bar(progress, None, "arclength")
    floor, prev_scene = ds * 0.5 ** max_halvings, make_scene(start)
    try:
        for _ in range(max_steps):
            while True:
                z, it = correct(x, lam, t, tau, ds)
                refused = None
                if z is not None:
                    scene = make_scene(float(z[-1]))
                    res_t = assemble(scene, st, nlp, params(float(z[-1])), z[:n], z[n:n + m],
                                     make_status("converged"), {"iter_count": it}, Timing(reused=True, warm=True))
                    refused = _refusal(res_t, scene, pts[-1][1], prev_scene, st) if contact else None
                    if refused is None:
                        break
                    refused = f"between parameters {t:.8g} and {float(z[-1]):.8g} {refused}"
                ds *= 0.5
                if refused is not None:  # a converged step off the branch: shorter, and never longer again
                    ds_max = min(ds_max, ds)
                    if ds < floor:
                        raise RuntimeError(f"{refused}; the step could not be shortened past it")
                if ds < 1e-8:
                    raise RuntimeError("step size underflow")
            new_tau = tangent(z[:n], z[n:n + m], z[-1], tau)
            turned = np.sign(new_tau[-1]) != np.sign(tau[-1])
            if turned:
                try:
                    folds.append(refine_fold(x, lam, t, tau, ds))
                except (RuntimeError, ValueError):
                    folds.append(0.5 * (t + z[-1]))  # unrefined: midpoint of the bracket
            x, lam, t, tau, prev_scene = z[:n], z[n:n + m], float(z[-1]), new_tau, scene
            _ = res_t.stability
            pts.append((t, res_t))
            if bar is not None:
                bar.update(1)
                bar.set_postfix_str(f"t={t:.6g}, folds {[round(f, 6) for f in folds]}", refresh=False)
            elif callable(progress):
                progress(len(pts), max_steps + 1)
            if it <= 3:
                ds = min(ds * 1.5, ds_max)
            if (t - stop) * direction >= 0:
                complete = True
                break
            if t < lo_t or t > hi_t:  # came back out of the interval (past a fold)
                complete = True
                break
        message = (f"{'left the interval' if complete else 'stopped inside the interval'} "
                   f"[{lo_t:g}, {hi_t:g}] after {len(pts)} points; folds at "
                   f"{[round(f, 8) for f in folds]}")
    except KeyboardInterrupt:
        message = f"interrupted after {len(pts)} points; folds at {folds}"
    except RuntimeError as exc:
        message = f"stopped after {len(pts)} points: {exc}; folds at {folds}"
    finally:
        if bar is not None:
            bar.close()
    if d is not None:
        pts = [(t, moved_result(r, d, given(t))) for t, r in pts]
    branch = branch_of(pts, complete, message, time.perf_counter() - t0, True)
    branch.folds = folds
    return branch


def _refusal(res: Result, scene, before: Result, scene_before, st) -> str | None:
    """Why a converged point of a self-contact scene is not on the branch (its NLP holds no
    node pair apart): rodopt's check refused it, a pair is in contact (all pairs, k-d
    tree), or the rod passed through itself since ``before``; None if it is."""
    if not res.success:
        return f"rodopt's check refused the point ({res.status}: {res.message})"
    near = close_pairs(res.positions, st, scene.rod.radius, CONTACT_FACTOR)
    if near:
        return (f"the rod reaches self-contact ({len(near)} node pairs closer than 2a, e.g. {sorted(near)[0]}), "
                "which this branch's NLP (no clearance rows) does not hold: continue with rodopt.continuation")
    return self_passage(before, scene_before, res, scene)
