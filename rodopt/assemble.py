"""From an NLP solution to the one ``Result``: feasibility check, nodes, frames,
energies and reactions in the scene's physical units.

Kept lean on purpose: a warm solve of a small scene takes about a millisecond in IPOPT,
so everything here is a handful of vectorised numpy operations after a single fused
CasADi call (``RodNLP.post``).
"""
from __future__ import annotations

import math
from typing import Optional

import numpy as np

from . import status as st_
from .geometry import bishop_frames
from .model import Structure, param_slices
from .result import Reaction, Result, Stats
from .scene import Clamp, Free, Scene

#: constraint violation (units of L) above which a point is never reported as a success
FEASIBILITY_TOL = 1e-7

_Z = np.array([0.0, 0.0, 1.0])


def violation(nlp, x: np.ndarray, g: np.ndarray) -> float:
    """Largest violation of the constraint rows ``g`` and of the variable bounds."""
    viol = float(np.max(np.maximum(nlp.lbg - g, g - nlp.ubg), initial=0.0))
    return max(viol, float(np.max(np.maximum(nlp.lbx - x, x - nlp.ubx), initial=0.0)))


def checked_status(status: st_.Status, finite: bool, viol: float) -> st_.Status:
    """``status`` unless IPOPT's success is contradicted by NaN or by the constraints."""
    if status.success and not finite:
        return st_.make("invalid_number", "the solution contains NaN", status.ipopt)
    if status.success and viol > FEASIBILITY_TOL:
        return st_.make("infeasible_point", f"constraint violation {viol:.2e} > {FEASIBILITY_TOL:g}",
                        status.ipopt)
    return status


def g_eval(nlp, x: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Constraint values at ``x``."""
    return nlp.post_values(x, p, np.zeros(nlp.n_con))[4]


def frames_of(scene: Scene, st: Structure, es, X: np.ndarray) -> np.ndarray:
    """Material frames (N, 3, 3) of a solution ``es`` (``rodopt.nlp.EdgeState``) with
    nodes ``X``: columns (tangent, d2, d3)."""
    t = es.dirs
    if es.d2 is not None:
        d2 = es.d2 - np.sum(es.d2 * t, axis=1)[:, None] * t
        d2 /= np.linalg.norm(d2, axis=1)[:, None]
        return np.stack([t, d2, np.cross(t, d2)], axis=2)
    a, b = scene.start, scene.end
    if st.model == "planar":
        return planar_frames(t, scene)
    # spatial: Bishop frame, rotated to meet the (single) clamp's normal
    fr = bishop_frames(X, a.normal if isinstance(a, Clamp) else None)
    if isinstance(b, Clamp) and not isinstance(a, Clamp):
        n = np.asarray(b.normal)
        ang = math.atan2(float(np.dot(n, fr[-1, :, 2])), float(np.dot(n, fr[-1, :, 1])))
        c, s = math.cos(ang), math.sin(ang)
        d2 = c * fr[:, :, 1] + s * fr[:, :, 2]
        fr = np.stack([fr[:, :, 0], d2, np.cross(fr[:, :, 0], d2)], axis=2)
    return fr


def planar_frames(t: np.ndarray, scene: Scene) -> np.ndarray:
    """Frames (N, 3, 3) of an untwisted planar rod with in-plane unit tangents ``t``
    (N, 3): d2 keeps the clamp's constant angle to the Bishop frame (b2 = +z,
    b3 = t × z = (t_y, −t_x, 0); t × (t × z) = −z)."""
    a, b = scene.start, scene.end
    clamp = a if isinstance(a, Clamp) else b if isinstance(b, Clamp) else None
    ang = 0.0
    if clamp is not None:
        n, ct = clamp.normal, clamp.tangent
        # n · (t × z) with t × z = (t_y, −t_x, 0)
        ang = math.atan2(n[0] * ct[1] - n[1] * ct[0], n[2])
    c, s = math.cos(ang), math.sin(ang)
    F = np.zeros((len(t), 3, 3))
    F[:, :, 0] = t
    # d2 = c·z + s·(t × z), d3 = c·(t × z) − s·z
    F[:, 0, 1], F[:, 1, 1], F[:, 2, 1] = s * t[:, 1], -s * t[:, 0], c
    F[:, 0, 2], F[:, 1, 2], F[:, 2, 2] = c * t[:, 1], -c * t[:, 0], -s
    return F


def reactions_of(scene: Scene, p: np.ndarray, dLdp: np.ndarray, B: float, L: float) -> dict:
    """Force and moment of each support from ``∂L/∂p`` (see ``rodopt.nlp``); linear in
    ``dLdp`` for fixed ``p``."""
    ps = param_slices()
    out = {}
    for tag, name, sup in (("s", "start", scene.start), ("e", "end", scene.end)):
        if isinstance(sup, Free):
            continue
        force = dLdp[ps[f"pos_{tag}"]] * (B / L**2)
        moment = np.zeros(3)
        if isinstance(sup, Clamp):
            t, n = p[ps[f"tan_{tag}"]], p[ps[f"nor_{tag}"]]
            m = cross3(t, dLdp[ps[f"tan_{tag}"]]) + cross3(n, dLdp[ps[f"nor_{tag}"]])
            m[2] += dLdp[ps[f"angle_{tag}"]][0]  # planar clamp angle: rotation about +z
            moment = m * (B / L)
        out[name] = Reaction(force=force, moment=moment)
    return out


def cross3(a, b) -> np.ndarray:
    """Cross product of two 3-vectors (np.cross costs ~50 µs of overhead per call)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def iterations(ipstats: dict) -> int:
    """IPOPT's iteration count (it is left uninitialised when IPOPT stops before its first
    evaluation, e.g. on Invalid_Option)."""
    return int(ipstats.get("iter_count", 0)) if ipstats.get("n_call_nlp_f", 1) else 0


def make_stats(st: Structure, nlp, status: st_.Status, ipstats: dict, build: float, solve_s: float,
               reused: bool, warm: bool, viol: float, extra: Optional[dict] = None) -> Stats:
    extra = dict(extra or {})
    if getattr(nlp, "origin", None):  # a compiled NLP (rodopt.compiled)
        extra["compiled"] = {"origin": nlp.origin, "build_seconds": nlp.seconds, "path": str(nlp.path)}
    return Stats(iterations=iterations(ipstats), build_seconds=build, solve_seconds=solve_s,
                 variables=nlp.n_var, constraints=nlp.n_con, model=st.model,
                 length_mode=st.length_mode, variant=st.variant,
                 clamp="/".join(f for f in (st.start_form, st.end_form) if f) or "none",
                 reused=reused, warm_start=warm, constraint_violation=viol,
                 ipopt_status=status.ipopt, extra=extra)


def assemble(scene, st: Structure, nlp, p: np.ndarray, x: np.ndarray, lam_g: np.ndarray,
             status: st_.Status, ipstats: dict, build: float, solve_s: float, reused: bool,
             warm: bool, post: Optional[tuple] = None) -> Result:
    """The ``Result`` of the NLP point ``x`` (with multipliers ``lam_g``) under parameters
    ``p``; ``post``: ``nlp.post_values(x, p, lam_g)`` if already evaluated."""
    L, B = scene.rod.length, scene.rod.bending
    finite = bool(np.all(np.isfinite(x)))
    viol = math.inf
    if finite:
        E_b, E_t, W, x0, g, dLdp = post if post is not None else nlp.post_values(x, p, lam_g)
        viol = violation(nlp, x, g)
        finite = bool(np.isfinite(E_b + E_t + W) and np.all(np.isfinite(g)))
    status = checked_status(status, finite, viol)
    N = st.N
    if finite:
        es = nlp.unpack(x, p, x0)
        X = es.positions * L
        frames = frames_of(scene, st, es, X)
        reactions = {} if st.start == "ring" else reactions_of(scene, p, dLdp, B, L)
        theta = None if es.theta is None else es.theta.copy()
    else:
        E_b = E_t = W = math.nan
        X = np.full((N + 1, 3), np.nan)
        frames = np.full((N, 3, 3), np.nan)
        reactions, theta = {}, None
    stats = make_stats(st, nlp, status, ipstats, build, solve_s, reused, warm, viol)
    scale = B / L
    return Result(success=status.success, status=status.name, message=status.message,
                  positions=X, frames=frames, energy=scale * (E_b + E_t - W),
                  bending_energy=scale * E_b, twist_energy=scale * E_t, reactions=reactions,
                  stats=stats, scene=scene, N=N, tangent_angles=theta,
                  _raw={"structure": st, "x": x, "lam_g": lam_g, "p": p, "nlp": nlp})
