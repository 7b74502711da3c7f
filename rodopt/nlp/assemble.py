"""From an NLP solution to the one ``Result``: rodopt's own checks, nodes, frames,
energies and reactions in the scene's physical units.

Kept lean on purpose: a warm solve of a small scene takes about a millisecond in IPOPT,
so everything here is a handful of vectorised numpy operations after a single fused
CasADi call (``RodNLP.post``).  The Richardson driver uses the same pieces per level
(``level_shape``) and only combines their arrays.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Callable, Optional

import numpy as np

from rodopt.discrete.geometry import bishop_frames, cross, transport
from rodopt.result import Contact, LazyReactions, Reaction, Result, Solution, Stability, Stats, Verdict
from rodopt.scene import Clamp, Cylinder, Free, Plane, Ring, Scene

from . import stability as stab
from .build import RodNLP
from .cache import cached
from .checks import EPS10, FORCE_INDEX, bound_flags
from .constraints import contact_nodes
from .end_loads import rotation_failure
from .parameters import FIXED_SIZE, bending_scale, param_slices, scene_parameters
from .state import EdgeState
from .status import Status
from .status import make as make_status
from .structure import Structure

#: constraint violation (units of L) above which a point is never reported as a success
FEASIBILITY_TOL = 1e-7
#: a success needs ‖∇ₓL‖∞ / h ≤ STATIONARITY_RTOL · F + 10 ε N² max(1, ‖x‖∞): the
#: residual of the discrete equilibrium equations per unit length, against the largest
#: force F acting (loads and reactions, units B/L²), above the round-off of evaluating
#: it (bending gradients are angle differences over h, so round-off per unit length
#: grows like ε|θ|/h²).  IPOPT's own ``tol`` bounds the residual per *variable*, whose
#: scale is O(h): a loose one accepts the initial guess, which this check refuses.
#: Bound-active components are excluded (their multipliers are IPOPT's bound
#: multipliers, not returned).
STATIONARITY_RTOL = 1e-4
#: a success needs nodes that double precision places to within FEASIBILITY_TOL:
#: NODE_ROUNDOFF · max|x| ≤ FEASIBILITY_TOL · L (nodes beyond ≈ 1e8 L cannot hold the
#: support and length rows, nor be checked against them; a support sliding along a line
#: no load pushes along, a zero mode, let IPOPT's iterates drift there)
NODE_ROUNDOFF = 4.0 * np.finfo(float).eps


def too_far(X: np.ndarray, L) -> np.ndarray:
    """Whether nodes ``X`` (..., N+1, 3), in length units of rods of length ``L``
    (scalar or (...,)), lie too far from the origin for double precision to hold
    FEASIBILITY_TOL (``NODE_ROUNDOFF``); NaN nodes are not "too far" (a NaN maximum
    compares False: finiteness is checked apart)."""
    return NODE_ROUNDOFF * np.abs(X).max(axis=(-2, -1), initial=0.0) > FEASIBILITY_TOL * np.asarray(L)


def stationarity(nlp, x: np.ndarray, p: np.ndarray, post) -> tuple[float, float]:
    """``(residual, force scale, round-off)``: ``‖∇ₓL‖∞ / h`` over the components off
    their bounds, the largest load or reaction entry, and the round-off floor of the
    residual (all nondimensional, see ``STATIONARITY_RTOL``)."""
    r, force, roundoff = stationarity_many(nlp, x[None], p[None], post.dLdx[None], post.dLdp[None])
    return float(r[0]), float(force[0]), float(roundoff[0])


def stationarity_many(nlp, x: np.ndarray, p: np.ndarray, dLdx: np.ndarray, dLdp: np.ndarray) -> tuple:
    """``stationarity`` of K points at once: ``x`` (K, n), ``p`` (K, n_p) and their
    ``∇ₓL`` (K, n) and ``∂L/∂p`` (K, n_p); three (K,) arrays."""
    N = nlp.st.N
    g = np.abs(dLdx)
    if bound_flags(nlp)[0]:
        g = np.where((x - nlp.lbx > 1e-7) & (nlp.ubx - x > 1e-7), g, 0.0)
    r = g.max(axis=1, initial=0.0) * N
    force = np.maximum(np.abs(p[:, FORCE_INDEX]).max(axis=1), np.abs(dLdp).max(axis=1, initial=0.0))
    roundoff = EPS10 * N * N * np.maximum(1.0, np.abs(x).max(axis=1, initial=0.0))
    return r, force, roundoff


def violation(nlp, x: np.ndarray, g: np.ndarray) -> float:
    """Largest violation of the constraint rows ``g`` and of the variable bounds."""
    return float(violation_many(nlp, x[None], g[None])[0])


def violation_many(nlp, x: np.ndarray, g: np.ndarray) -> np.ndarray:
    """``violation`` of K points: ``x`` (K, n), ``g`` (K, m) → (K,)."""
    bounded, rows = bound_flags(nlp)
    viol = np.max(np.maximum(nlp.lbg - g, g - nlp.ubg), axis=1, initial=0.0) if rows else np.zeros(len(x))
    if bounded:  # infinite bounds are never violated
        viol = np.maximum(viol, np.max(np.maximum(nlp.lbx - x, x - nlp.ubx), axis=1, initial=0.0))
    return viol


def checked_status(status: Status, finite: bool, viol: float,
                   residual: tuple = (0.0, 0.0, 0.0)) -> Status:
    """``status`` unless IPOPT's success is contradicted by NaN, by the constraints or by
    stationarity (``residual``: ``stationarity(...)``)."""
    if status.success and not finite:
        return make_status("invalid_number", "the solution contains NaN", status.ipopt)
    if status.success and viol > FEASIBILITY_TOL:
        return make_status("infeasible_point", f"constraint violation {viol:.2e} > {FEASIBILITY_TOL:g}",
                        status.ipopt)
    r, force, roundoff = residual
    if status.success and not r <= STATIONARITY_RTOL * force + roundoff:  # a NaN is refused too
        return make_status("not_stationary", f"residual {r:.2e} per unit length against forces up to "
                        f"{force:.2e} (B/L² units)", status.ipopt)
    return status


def frames_of(scene: Scene, st: Structure, es: EdgeState, X: np.ndarray) -> np.ndarray:
    """Material frames (N, 3, 3) of a solution ``es`` with nodes ``X``: columns (tangent,
    d2, d3).  Without director variables the frame is the clamp's director carried along
    (planar: a constant angle to b2 = +z; spatial: the Bishop frame)."""
    t = es.dirs
    if es.d2 is not None:
        return orthonormal_frames(t, es.d2)
    a, b = scene.start, scene.end
    if st.model == "planar":
        return planar_frames(t, scene)
    # spatial: the Bishop frame that starts at the (single) clamp's director, carried by
    # parallel transport from the clamp tangent onto the first edge (the twist-free frame,
    # as the framed model's half-cell twist term makes it)
    fr = bishop_frames(X, transport(a.director, np.asarray(a.tangent), t[0]) if isinstance(a, Clamp) else None)
    if isinstance(b, Clamp) and not isinstance(a, Clamp):
        n = transport(b.director, np.asarray(b.tangent), t[-1])
        ang = math.atan2(float(np.dot(n, fr[-1, :, 2])), float(np.dot(n, fr[-1, :, 1])))
        c, s = math.cos(ang), math.sin(ang)
        d2 = c * fr[:, :, 1] + s * fr[:, :, 2]
        fr = np.stack([fr[:, :, 0], d2, np.cross(fr[:, :, 0], d2)], axis=2)
    return fr


def orthonormal_frames(t: np.ndarray, d2: np.ndarray) -> np.ndarray:
    """Frames (..., N, 3, 3) from unit tangents ``t`` and directors ``d2`` (..., N, 3),
    the directors made perpendicular to ``t`` and unit."""
    d2 = d2 - np.sum(d2 * t, axis=-1)[..., None] * t
    d2 = d2 / np.linalg.norm(d2, axis=-1)[..., None]
    return np.stack([t, d2, cross(t, d2)], axis=-1)


def planar_frames(t: np.ndarray, scene: Scene) -> np.ndarray:
    """Frames (N, 3, 3) of an untwisted planar rod with in-plane unit tangents ``t``
    (N, 3) (see ``planar_frames_many``)."""
    return planar_frames_many(t[None], np.array([planar_director_angle(scene)]))[0]


def planar_director_angle(scene: Scene) -> float:
    """The constant angle of a planar rod's director d2 to the Bishop frame (b2 = +z,
    b3 = t × z), as its clamp holds it (0 without a clamp), radians."""
    a, b = scene.start, scene.end
    clamp = a if isinstance(a, Clamp) else b if isinstance(b, Clamp) else None
    if clamp is None:
        return 0.0
    n, ct = clamp.director, clamp.tangent
    # n · (t × z) with t × z = (t_y, −t_x, 0)
    return math.atan2(n[0] * ct[1] - n[1] * ct[0], n[2])


def planar_frames_many(t: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Frames (K, N, 3, 3) of K untwisted planar rods with in-plane unit tangents ``t``
    (K, N, 3) whose directors keep the angles ``angle`` (K,) to the Bishop frame (b2 =
    +z, b3 = t × z = (t_y, −t_x, 0); t × (t × z) = −z)."""
    c, s = np.cos(angle)[:, None], np.sin(angle)[:, None]
    F = np.zeros(t.shape + (3,))
    F[..., 0] = t
    # d2 = c·z + s·(t × z), d3 = c·(t × z) − s·z
    F[..., 0, 1], F[..., 1, 1], F[..., 2, 1] = s * t[..., 1], -s * t[..., 0], c
    F[..., 0, 2], F[..., 1, 2], F[..., 2, 2] = c * t[..., 1], -c * t[..., 0], -s
    return F


def reactions_of(scene: Scene, p: np.ndarray, dLdp: np.ndarray, B: float, L: float,
                 spin: Optional[np.ndarray] = None) -> dict:
    """Force and moment of each support (``Reaction``) of one point (see
    ``reactions_many``)."""
    many = reactions_many(scene, p[None], dLdp[None], np.array([B]), np.array([L]),
                          None if spin is None else np.asarray(spin)[None])
    return {name: Reaction(force=f[0], moment=m[0]) for name, (f, m) in many.items()}


def reactions_many(scene: Scene, p: np.ndarray, dLdp: np.ndarray, B: np.ndarray, L: np.ndarray,
                   spin: Optional[np.ndarray] = None) -> dict:
    """Force and moment of each support of K points of one structure (``scene``: any
    of them, for the kinds of its supports) from ``∂L/∂p`` (see ``rodopt.nlp.build``):
    ``{name: (forces (K, 3), moments (K, 3))}`` in the scenes' units; ``p``, ``dLdp``
    (K, n_p), ``B``, ``L`` (K,).  Linear in ``dLdp`` for fixed ``p``.  ``spin`` (K, 2):
    the rotations of torque clamps (their director enters the NLP as ``n' = cos φ n +
    sin φ t × n``, so ∂L/∂n' = R(φ) ∂L/∂n and the path of t through n' is taken out of
    ∂L/∂t)."""
    ps = param_slices()
    fs, ms = (B / L**2)[:, None], (B / L)[:, None]
    out = {}
    for k, (tag, name, sup) in enumerate((("s", "start", scene.start), ("e", "end", scene.end))):
        if isinstance(sup, Free):
            continue
        force = dLdp[:, ps[f"pos_{tag}"]] * fs
        moment = np.zeros_like(force)
        if isinstance(sup, Clamp):
            t, n = p[:, ps[f"tan_{tag}"]], p[:, ps[f"nor_{tag}"]]
            gt, gn = dLdp[:, ps[f"tan_{tag}"]], dLdp[:, ps[f"nor_{tag}"]]
            if sup.torque is not None and spin is not None:
                c, s = np.cos(spin[:, k])[:, None], np.sin(spin[:, k])[:, None]
                gn = c * gn + s * cross(t, gn) + (1.0 - c) * np.sum(t * gn, axis=1)[:, None] * t  # R(φ) ∂L/∂n
                gt = gt - s * cross(n, gn)
                n = c * n + s * cross(t, n)
            m = cross(t, gt) + cross(n, gn)
            if sup.torque is not None:
                # the dead axial torque is a load, not a reaction (as a dead force along a
                # slide is): the support's own moment is what holds the tangent
                m = m - p[:, ps[f"torque_{tag}"]] * t
            m[:, 2] += dLdp[:, ps[f"angle_{tag}"]][:, 0]  # planar clamp angle: rotation about +z
            moment = m * ms
        out[name] = (force, moment)
    if not isinstance(scene, Ring) and scene.supports:  # interior supports: ∂L/∂(their point)
        base = FIXED_SIZE + 3 * len(scene.point_loads)
        for k in range(len(scene.supports)):
            f = dLdp[:, base + 6 * k: base + 6 * k + 3] * fs
            out[f"support{k + 1}"] = (f, np.zeros_like(f))
    return out


#: IPOPT's returns before any iteration (its iteration count is then left uninitialised)
NO_ITERATION = ("Invalid_Option", "Invalid_Problem_Definition", "Not_Enough_Degrees_Of_Freedom")


def iterations(ipstats: dict) -> int:
    """IPOPT's iteration count (0 when IPOPT stops before its first iteration, e.g. on
    Invalid_Option, where it is left uninitialised)."""
    if ipstats.get("return_status") in NO_ITERATION or not ipstats.get("n_call_nlp_f", 1):
        return 0
    return max(0, int(ipstats.get("iter_count", 0)))


@dataclass(frozen=True)
class Timing:
    """What a solve cost: the build (0 if reused), the IPOPT call, and whether the NLP
    was reused and the start warm."""

    build: float = 0.0
    solve: float = 0.0
    reused: bool = False
    warm: bool = False


def make_stats(st: Structure, nlp, status: Status, ipstats: dict, timing: Timing, viol: float,
               extra: Optional[dict] = None) -> Stats:
    extra = dict(extra or {})
    if getattr(nlp, "origin", None):  # a compiled NLP (rodopt.nlp.compiled)
        extra["compiled"] = {"origin": nlp.origin, "build_seconds": nlp.seconds, "path": str(nlp.path)}
    return Stats(iterations=iterations(ipstats), build_seconds=timing.build, solve_seconds=timing.solve,
                 variables=nlp.n_var, constraints=nlp.n_con, model=st.model,
                 length_mode=st.length_mode, variant=st.variant,
                 clamp="/".join(f for f in (st.start_form, st.end_form) if f) or "none",
                 reused=timing.reused, warm_start=timing.warm, max_violation=viol,
                 ipopt_status=status.ipopt, extra=extra)


@dataclass
class LevelShape:
    """One NLP point in physical units: nodes (N+1, 3), frames (N, 3, 3), the planar
    tangent angles and the configuration."""

    X: np.ndarray
    frames: np.ndarray
    theta: Optional[np.ndarray]
    state: EdgeState


def level_shape(scene, st: Structure, nlp, p: np.ndarray, x: np.ndarray, x0: np.ndarray) -> LevelShape:
    """Nodes and frames of the NLP point ``x`` (``x0``: its first node, nondimensional)."""
    es = nlp.unpack(x, p, x0)
    X = es.positions * scene.rod.length
    theta = None if es.theta is None else es.theta.copy()
    return LevelShape(X, frames_of(scene, st, es, X), theta, es)


def contact_of(scene, st: Structure, nlp, X: np.ndarray, g: np.ndarray, lam_g: np.ndarray, B: float,
               L: float) -> Optional[Contact]:
    """Contact forces (from the multipliers of the clearance rows: −λ times the unit
    normal, in B/L² force units), gaps and the contact set of nodes ``X`` (physical)."""
    if not (st.contact or st.self_contact):
        return None
    a = scene.rod.radius
    K = len(st.contact)
    forces = np.zeros((st.N + 1, 3))
    gaps = np.full((K, st.N + 1), np.nan)
    active = np.zeros((K, st.N + 1), dtype=bool)
    rows = getattr(nlp, "contact_rows", None)
    if K and rows is not None:
        nodes = np.asarray(contact_nodes(st))
        lam = lam_g[rows].reshape(K, len(nodes))
        gap_rows = g[rows].reshape(K, len(nodes))
        for k, o in enumerate(scene.obstacles):
            P = X[nodes]
            gaps[k, nodes] = o.clearance(P, a)
            active[k, nodes] = gap_rows[k] < ACTIVE_GAP
            forces[nodes] += (-lam[k] * (B / L**2))[:, None] * clearance_gradient(o, P, a)
    pairs = np.asarray(st.self_pairs, dtype=int).reshape(-1, 2)
    pair_forces = np.zeros(len(pairs))
    prows = getattr(nlp, "pair_rows", None)
    if len(pairs) and prows is not None:
        # row (|d|² − 4a²)/(4a): ∇ wrt node i is d/(2a), the unit direction i − j at contact
        pair_forces = -lam_g[prows] * (B / L**2)
        d = (X[pairs[:, 0]] - X[pairs[:, 1]]) / (2.0 * a)
        np.add.at(forces, pairs[:, 0], pair_forces[:, None] * d)
        np.add.at(forces, pairs[:, 1], -pair_forces[:, None] * d)
    return Contact(forces=forces, gaps=gaps, active=active, pairs=pairs, pair_forces=pair_forces)


#: a clearance row below this (units of L) is in contact
ACTIVE_GAP = 1e-8


def clearance_gradient(o, P: np.ndarray, a: float) -> np.ndarray:
    """∇ of the NLP's clearance rows (``rodopt.nlp.constraints._clearance``) at points ``P``
    (n, 3): the unit normal along which obstacle ``o`` pushes, exactly at contact."""
    if isinstance(o, Plane):
        return np.tile(np.asarray(o.normal), (len(P), 1))
    c = np.asarray(o.point if isinstance(o, Cylinder) else o.center)
    v = P - c
    if isinstance(o, Cylinder):
        ax = np.asarray(o.axis)
        v = v - np.outer(v @ ax, ax)
    return -v / (o.radius - a) if o.inside else v / (o.radius + a)


def analyse_solution(sol: Solution) -> Stability:
    """The stability analysis of a solved point (handed to its Result): in its own model,
    and for a planar solution also against perturbations out of the plane
    (``analyse_lateral``, the framed model at the lifted point).  An anisotropic or
    naturally curved rod gets the lifted verdict; an isotropic straight one keeps its
    planar verdict unless the lifted analysis finds a negative direction (an out-of-plane
    instability: reported unstable) — its out-of-plane zero modes are the rigid
    rotations a pin allows, not instabilities."""
    st, scene = sol.structure, sol.scene
    planar = stab.analyse(sol.nlp, sol.x, sol.p, sol.lam_g)
    if not (st.model == "planar" and scene is not None and not isinstance(scene, Ring) and not st.contact
            and not st.end_moment):
        return planar
    lateral = analyse_lateral(sol)
    if not (scene.rod.isotropic and scene.rod.straight):
        return replace(lateral, in_plane=planar)
    if lateral.verdict is Verdict.UNSTABLE and planar.verdict is not Verdict.UNSTABLE:
        return replace(lateral, in_plane=planar,
                       reason=f"unstable out of the plane (the in-plane verdict is {planar.verdict})")
    return replace(planar, in_plane=planar)


#: a planar point whose lift is not stationary in the framed model beyond this
#: (relative) is not analysed there
LIFT_TOL = 1e-6


def analyse_lateral(sol: Solution) -> Stability:
    """Stability of a planar solution in the framed model (tangents and directors as
    variables): a strip bent in its stiff plane is unstable past lateral–torsional
    buckling although every in-plane perturbation raises its energy.  The planar point
    is lifted (directors from the planar frames), its framed multipliers found by least
    squares (it is a KKT point of the framed NLP by symmetry), and the framed reduced
    Hessian analysed.  Eigenvalues are in the framed scale (B = B2, L = 1)."""
    scene, st = sol.scene, sol.structure
    fst = replace(st, model="framed", natural=not scene.rod.straight, anisotropic=not scene.rod.isotropic)
    fnlp, _ = cached(("lateral", fst), lambda: RodNLP(fst, None))
    es = sol.nlp.unpack(sol.x, sol.p)
    frames = frames_of(scene, st, es, es.positions * scene.rod.length)
    lifted = EdgeState(dirs=es.dirs, d2=frames[:, :, 1], r=es.r, x0=es.x0, sigma=es.sigma)
    p = scene_parameters(scene, fst)
    x = fnlp.pack(lifted)
    lam, residual = stab.kkt_multipliers(fnlp, x, p)
    if residual > LIFT_TOL:
        base = stab.analyse(sol.nlp, sol.x, sol.p, sol.lam_g)
        return replace(base, verdict=Verdict.UNKNOWN if base.verdict is Verdict.STABLE else base.verdict,
                       reason=f"in-plane verdict only: the lifted point is not stationary in the framed "
                              f"model (relative residual {residual:.2e})")
    return stab.analyse(fnlp, x, p, lam)


def _lazy_reactions(scene, p: np.ndarray, dLdp: np.ndarray, B: float, L: float, spin) -> LazyReactions:
    """``reactions_of`` on first access, from copies of what it reads (a caller's later
    change of ``res.solution.p`` does not change them, and the post-processing and shape
    are not kept alive)."""
    p, dLdp, spin = p.copy(), dLdp.copy(), None if spin is None else np.array(spin, dtype=float)
    return LazyReactions(lambda: reactions_of(scene, p, dLdp, B, L, spin))


def evaluate(nlp, x: np.ndarray, p: np.ndarray, lam_g: np.ndarray, status: Status,
             post=None) -> tuple:
    """rodopt's own check of an IPOPT point: ``(status, post, violation, finite)``;
    ``post`` is None where ``x`` is not finite, ``finite`` says whether the point and its
    energies and constraints are."""
    finite = bool(np.all(np.isfinite(x)))
    viol, residual = math.inf, (0.0, 0.0, 0.0)
    if finite:
        post = post if post is not None else nlp.post_values(x, p, lam_g)
        viol = violation(nlp, x, post.g)
        finite = bool(np.isfinite(post.bending + post.twist + post.work) and np.all(np.isfinite(post.g)))
        if finite and status.success:
            residual = stationarity(nlp, x, p, post)
            if not (np.all(np.isfinite(post.dLdx)) and np.all(np.isfinite(post.dLdp))):
                # NaN multipliers would make the stationarity test compare against NaN
                # (never true, so never refused) and the reactions NaN
                status = make_status("invalid_number", "the multipliers (∇ₓL, ∂L/∂p) contain NaN or inf",
                                     status.ipopt)
    else:
        post = None
    status = checked_status(status, finite, viol, residual)
    why = rotation_failure(nlp.st, nlp.slices, x, p) if finite else None
    if why:  # the end loads' own conditions (rodopt.nlp.end_loads): say so rather than IPOPT's advice
        status = make_status("failed", why, status.ipopt)
    return status, post, viol, finite


def assemble(scene, st: Structure, nlp, p: np.ndarray, x: np.ndarray, lam_g: np.ndarray,
             status: Status, ipstats: dict, timing: Timing, post=None,
             message: str = "",
             analyse: Optional[Callable[[Solution], Stability]] = analyse_solution) -> Result:
    """The ``Result`` of the NLP point ``x`` (with multipliers ``lam_g``) under parameters
    ``p``, checked in rodopt's own terms (``evaluate``); ``post``: ``nlp.post_values(x,
    p, lam_g)`` if already evaluated; ``message`` is put before the status message."""
    L, B = scene.rod.length, bending_scale(scene, st.model)
    status, post, viol, finite = evaluate(nlp, x, p, lam_g, status, post)
    N = st.N
    if finite:
        shape = level_shape(scene, st, nlp, p, x, post.x0)
        X, frames, theta = shape.X, shape.frames, shape.theta
        if status.success and not (np.all(np.isfinite(X)) and np.all(np.isfinite(frames))):
            status = make_status("invalid_number", "the nodes or frames are not finite", status.ipopt)
        elif status.success and too_far(X, L):
            status = make_status("unrepresentable", f"nodes up to {np.max(np.abs(X)) / L:.3g} L from the origin",
                                 status.ipopt)
        # computed when first read (rodopt.result.LazyReactions): a caller that never
        # reads them does not pay for them (a sweep's table does read them)
        reactions = {} if st.start == "ring" else _lazy_reactions(scene, p, post.dLdp, B, L, shape.state.spin)
        E_b, E_t, W = post.bending, post.twist, post.work
        contact = contact_of(scene, st, nlp, X, post.g, lam_g, B, L)
    else:
        E_b = E_t = W = math.nan
        X = np.full((N + 1, 3), np.nan)
        frames = np.full((N, 3, 3), np.nan)
        reactions, theta, contact = {}, None, None
    stats = make_stats(st, nlp, status, ipstats, timing, viol)
    scale = B / L
    return Result(success=status.success, status=status.name,
                  message=(message + ": " if message else "") + status.message,
                  positions=X, frames=frames, energy=scale * (E_b + E_t - W),
                  bending_energy=scale * E_b, twist_energy=scale * E_t, reactions=reactions,
                  stats=stats, scene=scene, N=N, tangent_angles=theta, contact=contact,
                  solution=Solution(st, x, p, lam_g, nlp, scene), analyse=analyse)
