"""Initial guesses, in nondimensional units, as ``EdgeState``.

The default is a smooth, non-singular start: a straight rod along the clamp tangent
when an end is free or slides, and a circular arc of the rod's length through both
supports (bulging to the left of the chord) when both ends are fixed — the straight
start there is infeasible and its constraint Jacobian degenerate.  Twist is distributed
linearly so that the winding number of the clamps (``turns``) is kept.
"""
from __future__ import annotations

import math
from dataclasses import replace
from typing import Optional

import numpy as np
from scipy.optimize import brentq

from rodopt.discrete import geometry
from rodopt.result import Result, Solution
from rodopt.scene import Clamp, Free, Ring, Scene

from .state import EdgeState


def _unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def _arc_half_angle(ratio: float) -> float:
    """φ in (0, π] with sin φ / φ = ratio (chord / arc length)."""
    if ratio <= 1e-12:
        return math.pi
    return brentq(lambda p: math.sin(p) / p - ratio, 1e-12, math.pi)


def _default_curve(scene: Scene, N: int, nodes: Optional[np.ndarray] = None) -> np.ndarray:
    """Nodes (N+1, 3) of the default initial curve, in units of L, at the arc-length
    fractions ``nodes`` (default: equal edges)."""
    L = scene.rod.length
    a, b = scene.start, scene.end
    s = np.linspace(0.0, 1.0, N + 1) if nodes is None else np.asarray(nodes, dtype=float)
    fixed_a = not isinstance(a, Free)
    fixed_b = not isinstance(b, Free)
    target = None
    if fixed_a and fixed_b and a.slide is None and b.slide is None:
        target = np.asarray(b.position) / L
    elif fixed_a and fixed_b and a.slide is None:
        # the end slides: aim at the point of its line nearest to the straight rod's tip;
        # if the straight tip is on the line already (Greenhill, load-controlled struts)
        # the straight rod is the right start
        t = np.asarray(a.tangent) if isinstance(a, Clamp) else _line_direction(scene)
        tip = np.asarray(a.position) / L + t
        q, d = np.asarray(b.position) / L, np.asarray(b.slide)
        near = q + np.dot(tip - q, d) * d
        p0 = np.asarray(a.position) / L
        if np.linalg.norm(near - tip) > 1e-9:  # the straight rod misses the line
            if np.linalg.norm(near - p0) >= 1.0 - 1e-9:  # out of reach: nearest to the start
                near = q + np.dot(p0 - q, d) * d
            if np.linalg.norm(near - p0) < 1.0 - 1e-9:
                target = near
    if target is not None:
        pa, pb = np.asarray(a.position) / L, target
        chord = pb - pa
        d = float(np.linalg.norm(chord))
        c = _unit(chord) if d > 1e-12 else (np.asarray(a.tangent) if isinstance(a, Clamp)
                                             else np.array([1.0, 0.0, 0.0]))
        t0 = np.asarray(a.tangent) if isinstance(a, Clamp) else None
        n = np.cross(c, t0) if t0 is not None else np.zeros(3)
        if np.linalg.norm(n) < 1e-6:
            n = np.array([0.0, 0.0, 1.0]) if abs(c[2]) < 0.9 else geometry.perpendicular(c)
        n = n - np.dot(n, c) * c
        n = _unit(n) if np.linalg.norm(n) > 1e-9 else geometry.perpendicular(c)
        w = np.cross(n, c)  # bulge to the left of the chord
        phi = _arc_half_angle(d)
        ang = phi * (1.0 - 2.0 * s)  # tangent angle against the chord
        if phi < 1e-9:
            return pa + np.outer(s, chord)
        R = 1.0 / (2.0 * phi)
        # integrate the tangent (cos ang, sin ang) in the (c, w) basis exactly
        xc = R * (np.sin(phi) - np.sin(ang))
        yw = R * (np.cos(ang) - np.cos(phi))
        return pa + np.outer(xc, c) + np.outer(yw, w)
    if fixed_a:
        t = np.asarray(a.tangent) if isinstance(a, Clamp) else _line_direction(scene)
        if isinstance(a, Clamp) and isinstance(b, Free) and b.moment == 0.0 and not scene.loads \
                and not scene.supports:
            hanging = _hanging_curve(t, np.asarray(b.force) * L * L / scene.rod.B2, s)
            if hanging is not None:
                return np.asarray(a.position) / L + hanging
        return np.asarray(a.position) / L + np.outer(s, t)
    t = np.asarray(b.tangent) if isinstance(b, Clamp) else _line_direction(scene)
    return np.asarray(b.position) / L - np.outer(1.0 - s, t)


def _hanging_curve(t0: np.ndarray, F: np.ndarray, s: np.ndarray) -> Optional[np.ndarray]:
    """Cantilever under a large tip load α = |F|L²/B: it hangs along the load beyond a
    clamp boundary layer of length ~2/√α.  The guess turns the tangent uniformly from t0
    to the load direction over that length, then runs straight (units of L); None for
    moderate loads (α < 30), where the straight rod is the better start."""
    alpha = float(np.linalg.norm(F))
    if alpha < 30.0:
        return None
    f = F / alpha
    c = float(np.clip(np.dot(t0, f), -1.0, 1.0))
    w = f - c * t0
    if np.linalg.norm(w) < 1e-9:  # load along the tangent: straight is right (or a buckling start)
        return None
    w /= np.linalg.norm(w)
    gamma = math.acos(c)
    ell = min(1.0, 2.0 / math.sqrt(alpha))
    # the tangent angle grows as k·s up to s = ℓ: integrate cos(ks) t0 + sin(ks) w exactly
    k = gamma / ell
    inside = np.minimum(s, ell)
    X = np.outer(np.sin(k * inside) / k, t0) + np.outer((1.0 - np.cos(k * inside)) / k, w)
    X += np.outer(np.maximum(s - ell, 0.0), f)
    return X


def _line_direction(scene: Scene) -> np.ndarray:
    """Direction for a straight guess from a pin: towards the other support, else +x."""
    a, b = scene.start, scene.end
    if not isinstance(a, Free) and not isinstance(b, Free):
        d = np.asarray(b.position) - np.asarray(a.position)
        if np.linalg.norm(d) > 1e-12:
            return _unit(d)
    if isinstance(b, Clamp):
        return np.asarray(b.tangent)
    return np.array([1.0, 0.0, 0.0])


def _twist_directors(scene: Scene, X: np.ndarray) -> np.ndarray:
    """Directors d2 (N, 3) on curve ``X``: Bishop frame from the start clamp's normal,
    rotated by a linear angle that meets the end clamp's frame with its winding."""
    a, b = scene.start, scene.end
    frames = geometry.bishop_frames(X, a.normal if isinstance(a, Clamp) else None)
    N = len(frames)
    spin = initial_spin(scene)
    turns_a = (a.turns + spin[0] / (2.0 * math.pi)) if isinstance(a, Clamp) else 0.0
    total = 0.0
    if isinstance(b, Clamp):
        bn = np.asarray(b.normal)
        tN, b2, b3 = frames[-1, :, 0], frames[-1, :, 1], frames[-1, :, 2]
        v = bn - np.dot(bn, tN) * tN
        alpha0 = math.atan2(float(np.dot(v, b3)), float(np.dot(v, b2)))
        total = alpha0 + 2.0 * math.pi * (b.turns + spin[1] / (2.0 * math.pi) - turns_a)
    s_mid = (np.arange(N) + 0.5) / N
    phi = 2.0 * math.pi * turns_a + total * s_mid
    return (np.cos(phi)[:, None] * frames[:, :, 1] + np.sin(phi)[:, None] * frames[:, :, 2])


def initial_spin(scene) -> np.ndarray:
    """Start rotations (2,) of torque clamps: the straight rod's ``M L / C`` (the twist a
    dead axial torque M puts into it), so that the solve starts in the basin of the
    continuously tracked rotation (the discrete twist of the end half cell is 2π-periodic:
    a rotation off by whole turns has the same elastic energy but other work)."""
    out = np.zeros(2)
    if isinstance(scene, Ring):
        return out
    for k, s in enumerate((scene.start, scene.end)):
        if isinstance(s, Clamp) and s.torque is not None:
            out[k] = s.torque * scene.rod.length / scene.rod.twisting
    return out


def _sigma(scene: Scene, X: np.ndarray) -> np.ndarray:
    L = scene.rod.length
    out = np.zeros(2)
    for k, (sup, x) in enumerate(((scene.start, X[0]), (scene.end, X[-1]))):
        if not isinstance(sup, Free) and sup.slide is not None:
            out[k] = float(np.dot(x - np.asarray(sup.position) / L, np.asarray(sup.slide)))
    return out


def state_from_curve(scene: Scene, X: np.ndarray, d2: Optional[np.ndarray] = None,
                     equal: bool = True, directors: bool = True,
                     nodes: Optional[np.ndarray] = None) -> EdgeState:
    """An ``EdgeState`` from nodes ``X`` (N+1, 3) in units of L (``equal``: the edge
    lengths of the mesh whose node fractions are ``nodes``, default equal)."""
    N = len(X) - 1
    dirs = geometry.tangents(X)
    if equal:
        r = np.full(N, 1.0 / N) if nodes is None else np.diff(np.asarray(nodes, dtype=float))
    else:
        r = geometry.lengths(X)
    theta = np.unwrap(np.arctan2(dirs[:, 1], dirs[:, 0]))
    if isinstance(scene.start, Clamp):
        a0 = math.atan2(scene.start.tangent[1], scene.start.tangent[0])
        theta += 2.0 * math.pi * round((a0 - theta[0]) / (2.0 * math.pi))
    if d2 is None and directors:
        d2 = _twist_directors(scene, X)
    return EdgeState(dirs=dirs, d2=d2, r=r, x0=X[0].copy(), sigma=_sigma(scene, X), theta=theta,
                     spin=initial_spin(scene))


def initial_state(scene: Scene, N: int, initial=None, equal: bool = True,
                  directors: bool = True, nodes: Optional[np.ndarray] = None) -> EdgeState:
    """The initial configuration for ``solve``.

    Parameters
    ----------
    scene : Scene
    N : int
    initial : None, callable, (M+1, 3) array or Result
        ``None``: the default curve; a callable ``s -> (len(s), 3)`` positions at arc
        lengths ``s`` (physical units); an array of nodes (resampled at equal arc
        length); or a ``Result`` (its nodes and directors, resampled if N differs).
    """
    L = scene.rod.length
    s = np.linspace(0.0, L, N + 1) if nodes is None else np.asarray(nodes, dtype=float) * L
    d2 = None
    if initial is None:
        X = _default_curve(scene, N, nodes)
    elif isinstance(initial, Result):
        P, F = initial.positions, initial.frames
        if not (np.all(np.isfinite(P)) and np.all(np.isfinite(F))):
            raise ValueError(f"initial: the Result (status {initial.status!r}) has no finite shape "
                             "to start from")
        X, d2 = resampled(P, F[:, :, 1], s)
        X = X / L
    elif callable(initial):
        try:
            X = np.asarray(initial(s), dtype=float).reshape(N + 1, -1) / L
        except (TypeError, ValueError) as exc:
            raise ValueError(f"initial: the callable must map arc lengths s (shape ({N + 1},)) to "
                             f"positions of shape ({N + 1}, 3); it gave: {exc}") from None
    else:
        try:
            if np.iscomplexobj(initial):
                raise TypeError("complex")
            P = np.asarray(initial, dtype=float)
        except (TypeError, ValueError):
            P = None
        if P is None or P.ndim != 2 or P.shape[1] not in (2, 3) or len(P) < 2 or not np.all(np.isfinite(P)):
            raise ValueError("initial must be an (M+1, 3) array of finite node positions, a "
                             f"callable s -> positions, a Result or None; got {type(initial).__name__}"
                             + ("" if P is None else f" of shape {P.shape}"))
        X = _resample(P, s) / L
    if X.shape[1] == 2:
        X = np.column_stack([X, np.zeros(len(X))])
    if not np.all(np.isfinite(X)):
        raise ValueError("initial guess produced non-finite positions")
    if np.any(geometry.lengths(X) <= 0):
        raise ValueError("initial guess has coincident consecutive nodes")
    state = state_from_curve(scene, X, d2, equal, directors, nodes)
    sol = initial.solution if isinstance(initial, Result) else None
    if sol is not None and sol.nlp is not None and state.spin is not None and np.any(state.spin):
        state.spin = sol.nlp.unpack(sol.x, sol.p).spin  # the torque clamps' tracked rotations
    return state


def default_states(scene: Scene, Ns: list, directors: bool, nodes: Optional[np.ndarray] = None) -> list:
    """Default equal-edge starts at the resolutions ``Ns`` (each a divisor of the last):
    the default curve is a function of arc length, so it is computed once, at the
    finest resolution (node fractions ``nodes``), and subsampled (Richardson levels)."""
    X = _default_curve(scene, Ns[-1], nodes)
    nd = np.linspace(0.0, 1.0, Ns[-1] + 1) if nodes is None else np.asarray(nodes)
    return [state_from_curve(scene, X[:: Ns[-1] // N], None, True, directors, nd[:: Ns[-1] // N]) for N in Ns]


def resampled(P: np.ndarray, d2: np.ndarray, s: np.ndarray) -> tuple:
    """Nodes of the polyline ``P`` (M+1, 3) at arc lengths ``s`` (N+1,) and its
    directors ``d2`` (M, 3) moved to the new edges (unchanged if M = N)."""
    if len(P) == len(s):
        return np.asarray(P, dtype=float).copy(), np.asarray(d2, dtype=float).copy()
    X = _resample(P, s)
    return X, resample_directors(P, d2, X)


def resample_directors(P: np.ndarray, d2: np.ndarray, X: np.ndarray) -> np.ndarray:
    """Directors (M, 3) of the polyline ``P`` (M+1 nodes) moved to the edges of ``X``
    (N+1 nodes, same curve resampled, any units): interpolated along arc length between
    the old edge midpoints, then made perpendicular to the new tangents.  Neighbouring
    directors differ by a small angle on a resolved rod, so the winding is kept."""
    def mids(Y):
        seg = np.linalg.norm(np.diff(Y, axis=0), axis=1)
        cum = np.concatenate([[0.0], np.cumsum(seg)])
        return 0.5 * (cum[:-1] + cum[1:]) / cum[-1]
    u_old, u_new = mids(np.asarray(P, dtype=float)), mids(np.asarray(X, dtype=float))
    D = np.column_stack([np.interp(u_new, u_old, d2[:, k]) for k in range(3)])
    t = geometry.tangents(X)
    D -= np.sum(D * t, axis=1)[:, None] * t
    n = np.linalg.norm(D, axis=1)
    bad = n < 1e-9  # opposite neighbours: take any perpendicular
    D[bad] = geometry.perpendicular(t[bad]) if bad.any() else D[bad]
    n[bad] = 1.0
    return D / n[:, None]


def _resample(P: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Resample the polyline ``P`` at arc lengths ``s`` (scaled to its own length)."""
    if P.shape[1] == 2:
        P = np.column_stack([P, np.zeros(len(P))])
    seg = np.linalg.norm(np.diff(P, axis=0), axis=1)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    u = s / s[-1] * cum[-1]
    return np.column_stack([np.interp(u, cum, P[:, k]) for k in range(3)])


def warm_start(nlp, st, sol, scene, x0: Optional[np.ndarray] = None) -> Optional[np.ndarray]:
    """The exact start ``x`` (n,) from the NLP point ``sol`` (a ``Solution``) for the NLP
    ``nlp`` of structure ``st`` solving ``scene``, or None if their variables differ: the
    same structure, or one that differs only in its self-contact pairs (rows, not
    variables).  The clamps' turns are moved to ``scene`` (``retwist``; ``x0``: the point's
    first node if known, as ``RodNLP.unpack`` takes it)."""
    if sol is None or not (sol.structure == st
                           or replace(sol.structure, self_pairs=()) == replace(st, self_pairs=())):
        return None
    x = np.clip(sol.x, nlp.lbx, nlp.ubx)
    if st.model == "framed" and sol.scene is not None:
        x = nlp.pack(retwist(nlp.unpack(x, sol.p, x0), sol.scene, scene))
    return x


def start_solution(initial) -> Optional[Solution]:
    """The NLP point a start carries: a ``Result``'s solution, a ``Solution`` itself, else
    None (a curve, a default start)."""
    return initial.solution if isinstance(initial, Result) else initial if isinstance(initial, Solution) else None


def warm_multipliers(sol, st, nlp) -> Optional[np.ndarray]:
    """The constraint multipliers (m,) of the NLP point ``sol`` for ``nlp`` (structure
    ``st``), or None: only a point of the very same structure has the same rows (a
    self-contact point with other pairs, another variant or load does not)."""
    if sol is None or getattr(sol, "lam_g", None) is None or sol.structure != st or len(sol.lam_g) != nlp.n_con:
        return None
    return sol.lam_g


def start_point(nlp, st, scene, initial) -> tuple:
    """The start ``(x0, warm)`` of a single solve of ``scene`` by ``nlp`` (structure
    ``st``): the exact NLP point of a ``Result``/``Solution`` of the same variables
    (``warm``), else ``initial`` as a curve (``initial_state``; ``ring_state`` for a Ring)."""
    x0 = warm_start(nlp, st, start_solution(initial), scene)
    if x0 is not None:
        return x0, True
    if isinstance(initial, Solution):
        raise ValueError("initial: a predicted NLP point must have the structure of this solve")
    if isinstance(scene, Ring):
        return nlp.pack(ring_state(scene, st.N, initial)), False
    return nlp.pack(initial_state(scene, st.N, initial, equal=st.length_mode == "equal",
                                  nodes=st.node_fractions(), directors=st.model == "framed")), False


def retwist(state: EdgeState, old: Scene, new: Scene) -> EdgeState:
    """Map a configuration of ``old`` to the boundary data of ``new``: the change of the
    clamps' ``turns`` is spread linearly along the rod, so a warm start keeps (and moves)
    the winding number instead of snapping to the nearest end frame mod 2π."""
    def turns(scene, which):
        if isinstance(scene, Ring):  # the ring's twist enters at the closure (end)
            return scene.turns if which == "end" else 0.0
        s = getattr(scene, which)
        return s.turns if isinstance(s, Clamp) else 0.0
    ds = turns(new, "start") - turns(old, "start")
    de = turns(new, "end") - turns(old, "end")
    if state.d2 is None or (ds == 0.0 and de == 0.0):
        return state
    N = len(state.dirs)
    s_mid = (np.arange(N) + 0.5) / N
    phi = 2.0 * math.pi * (ds * (1.0 - s_mid) + de * s_mid)
    t, d = state.dirs, state.d2
    d_new = np.cos(phi)[:, None] * d + np.sin(phi)[:, None] * np.cross(t, d)
    return EdgeState(dirs=t, d2=d_new, r=state.r, x0=state.x0, sigma=state.sigma, theta=state.theta)


def ring_state(ring: Ring, N: int, initial=None) -> EdgeState:
    """Initial configuration of a ``Ring``: the regular polygon (or ``initial`` nodes
    (N+1, 3) with x_N = x_0) with the twist ``turns`` spread uniformly, edge 1 untwisted."""
    L = ring.rod.length
    X0, _ = ring.polygon(N)
    if initial is None or isinstance(initial, (Result, Solution)):
        X = X0
    else:
        try:
            X = np.asarray(initial, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"initial for a Ring must be an (N+1, 3) = ({N + 1}, 3) array of node positions, "
                             f"got {type(initial).__name__}") from None
    if X.shape != (N + 1, 3):
        raise ValueError(f"initial for a Ring must have shape (N+1, 3) = ({N + 1}, 3), got {X.shape}")
    X = X / L
    frames = geometry.bishop_frames(X, ring.normal)
    phi = 2.0 * math.pi * ring.turns * np.arange(N) / N
    d2 = np.cos(phi)[:, None] * frames[:, :, 1] + np.sin(phi)[:, None] * frames[:, :, 2]
    return EdgeState(dirs=frames[:, :, 0], d2=d2, r=np.full(N, 1.0 / N), x0=X[0].copy(),
                     sigma=np.zeros(2))
