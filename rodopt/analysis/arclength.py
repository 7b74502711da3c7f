"""Pseudo-arclength continuation through folds.

Natural-parameter continuation (``rodopt.continuation``) cannot pass a fold, and IPOPT
— a minimiser with inertia correction — slides off unstable equilibria.  Here the KKT
equations ``∇ₓL(x, λ; p(t)) = 0, g(x; p(t)) = 0`` are followed in ``(x, λ, t)`` by a
predictor along the tangent and a Newton corrector on the KKT system bordered by the
arclength equation ``τₓ·(x − x₀) + τₜ (t − t₀) = ds``, with the NLP's exact Hessian; so
saddles and the unstable part of a branch are traced and labelled.  A fold is where the
tangent's parameter component ``τₜ`` changes sign; there the smallest reduced
eigenvalue crosses zero.

Only structures without inequality constraints (equal edges) are supported.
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
from rodopt.scene import Scene
from rodopt.solve import is_far, moved_initial, moved_result, solve

from .continuation import Branch, branch_of, progress_bar


def arclength_continuation(make_scene: Callable[[float], Scene], start: float, stop: float,
                           N: int = 100, *, ds: float = 0.02, ds_max: float = 0.2,
                           max_steps: int = 400, tol: float = 1e-10, initial=None,
                           progress: bool | Callable = False, **solve_options) -> Branch:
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

    Returns
    -------
    Branch
        With ``message`` listing the folds found (parameter values).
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
            F, K, Ft = jac(xz, lz, tz)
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
    try:
        for _ in range(max_steps):
            while True:
                z, it = correct(x, lam, t, tau, ds)
                if z is not None:
                    break
                ds *= 0.5
                if ds < 1e-8:
                    raise RuntimeError("step size underflow")
            new_tau = tangent(z[:n], z[n:n + m], z[-1], tau)
            turned = np.sign(new_tau[-1]) != np.sign(tau[-1])
            if turned:
                try:
                    folds.append(refine_fold(x, lam, t, tau, ds))
                except (RuntimeError, ValueError):
                    folds.append(0.5 * (t + z[-1]))  # unrefined: midpoint of the bracket
            x, lam, t, tau = z[:n], z[n:n + m], float(z[-1]), new_tau
            scene = make_scene(t)
            res_t = assemble(scene, st, nlp, params(t), x, lam, make_status("converged"),
                             {"iter_count": it}, Timing(reused=True, warm=True))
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
