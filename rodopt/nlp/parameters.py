"""The numbers of a scene as the NLP sees them: nondimensional (lengths / L, forces ·
L²/B, moments · L/B, loads · L³/B, with B the ``bending_scale``), in one flat parameter
vector, and the checks that need them.

The vector is a fixed block (``PARAM_ORDER``: supports, loads, stiffness ratios), the
interior points' block (``point_block``: point loads, interior supports), and, for a
naturally shaped rod, the natural shape at the nodes (``natural_block``; one per level in
a stack): a sweep over any of these numbers reuses the built NLP.
"""
from __future__ import annotations

import math

import numpy as np

from rodopt.scene import Clamp, Cylinder, Free, Plane, Ring, Scene

from .structure import Structure, planar_axis

PARAM_SIZES = {"twist_ratio": 1, "bend_ratio": 1, "moment_e": 1, "load": 3, "gauge": 3,
               "torque_s": 1, "torque_e": 1, "radius": 1,
               **{f"{k}_{t}": n for t in "se" for k, n in
                  (("pos", 3), ("slide", 3), ("force", 3), ("tan", 3), ("nor", 3), ("angle", 1))}}
PARAM_ORDER = tuple(sorted(PARAM_SIZES))
#: size of the fixed block
FIXED_SIZE = sum(PARAM_SIZES.values())


def _slices() -> dict[str, slice]:
    out, k = {}, 0
    for name in PARAM_ORDER:
        out[name] = slice(k, k + PARAM_SIZES[name])
        k += PARAM_SIZES[name]
    return out


_SLICES = _slices()


def param_slices() -> dict[str, slice]:
    """Where each named parameter sits in the fixed block of the parameter vector (one
    dict, computed once: treat it as read-only)."""
    return _SLICES


#: ``(name, size)`` of each entry of the fixed block, in ``PARAM_ORDER``
_ENTRIES = tuple((name, PARAM_SIZES[name]) for name in PARAM_ORDER)


def flatten_parameters(p: dict[str, np.ndarray]) -> np.ndarray:
    """The fixed block in ``PARAM_ORDER``.

    Parameters
    ----------
    p : dict
        Every name of ``PARAM_SIZES``: a number (or a 1-array) for a scalar entry, a
        sequence of ``PARAM_SIZES[name]`` numbers for the others (nondimensional).

    Returns
    -------
    ndarray, (FIXED_SIZE,)
    """
    vals: list = []
    for name, size in _ENTRIES:  # a list, then one array: about half the time of slice writes
        v = p[name]
        cls = v.__class__
        if size == 1 and cls is float:  # the common cases first (a sweep builds this per point)
            vals.append(v)
        elif cls is tuple and len(v) == size:
            vals.extend(v)
        else:  # a numpy value, a list, an int: checked like the slice it fills
            a = np.asarray(v, dtype=float)
            if a.ndim > 1 or a.size != size:
                raise ValueError(f"parameter {name!r} has {a.size} numbers, expected {size}")
            vals.extend(a.reshape(-1).tolist())
    return np.array(vals, dtype=float)


def point_size(st: Structure) -> int:
    """Length of the interior-points block: each PointLoad's force (3), each
    PointSupport's position and slide direction (3 + 3)."""
    return 3 * len(st.point_loads) + 6 * len(st.point_supports)


def point_block(scene, B: float) -> np.ndarray:
    """The interior points' numbers, nondimensional: forces · L²/B, positions / L."""
    L = scene.rod.length
    parts = [np.asarray(q.force) * (L * L / B) for q in scene.point_loads]
    for k in getattr(scene, "supports", ()):  # a Ring has none
        parts += [np.asarray(k.position) / L, np.zeros(3) if k.slide is None else np.asarray(k.slide)]
    return np.concatenate(parts) if parts else np.zeros(0)


#: numbers per obstacle: a point (3), a direction (3), a radius (1)
OBSTACLE_SIZE = 7


def obstacle_size(st: Structure) -> int:
    return OBSTACLE_SIZE * len(st.contact)


def obstacle_block(scene) -> np.ndarray:
    """Each obstacle's point / 3 numbers of direction / radius, nondimensional (/ L)."""
    if isinstance(scene, Ring) or not scene.obstacles:
        return np.zeros(0)
    L = scene.rod.length
    out = []
    for o in scene.obstacles:
        if isinstance(o, Plane):
            out.append(np.concatenate([np.asarray(o.point) / L, o.normal, [0.0]]))
        elif isinstance(o, Cylinder):
            out.append(np.concatenate([np.asarray(o.point) / L, o.axis, [o.radius / L]]))
        else:
            out.append(np.concatenate([np.asarray(o.center) / L, np.zeros(3), [o.radius / L]]))
    return np.concatenate(out)


#: numbers of a free end loaded through its frame: the semi-tangential moment (3), the
#: arm in the end frame (3), the tangent and director of the chart's reference frame (3 + 3)
END_LOAD_SIZE = 12


def end_load_size(st: Structure) -> int:
    return END_LOAD_SIZE if st.end_load else 0


def end_load_offset(st: Structure) -> int:
    """Where the end-load block starts (after the fixed, points and obstacles blocks)."""
    return FIXED_SIZE + point_size(st) + obstacle_size(st)


def end_load_block(scene, st: Structure, B: float) -> np.ndarray:
    """The end-load numbers, nondimensional: moment · L/B, arm / L, and the chart's
    reference frame: the start clamp's frame for a semi-tangential moment (ψ is measured
    from it), unused (zero) for an arm alone (its chart is the last edge's frame)."""
    if not st.end_load:
        return np.zeros(0)
    end, L = scene.end, scene.rod.length
    M = np.asarray(end.moment, dtype=float) * (L / B) if end.moment_kind is not None else np.zeros(3)
    arm = np.zeros(3) if end.arm is None else np.asarray(end.arm) / L
    ref = np.zeros(6)
    if st.end_load == "semi-tangential":
        ref = np.concatenate([scene.start.tangent, scene.start.director])
    return np.concatenate([M, arm, ref])


def shared_size(st: Structure) -> int:
    """The blocks that Richardson levels share: fixed, interior points, obstacles, end
    load."""
    return FIXED_SIZE + point_size(st) + obstacle_size(st) + end_load_size(st)


def natural_size(st: Structure) -> int:
    """Length of the natural-shape block of ``st``: (κ̂2, κ̂3, τ̂) at the N+1 nodes."""
    return 3 * (st.N + 1) if st.natural else 0


def bending_scale(scene, model: str) -> float:
    """The stiffness B that makes the NLP nondimensional: the in-plane stiffness of a
    planar scene (B2 or B3, whichever director is normal to the plane), else B2."""
    rod = scene.rod
    if model == "planar" and not rod.isotropic and not isinstance(scene, Ring):
        axis = planar_axis(scene)
        if axis is not None and axis[0] == 3:
            return rod.B3
    return rod.B2


def natural_block(scene, st: Structure) -> np.ndarray:
    """The natural shape at the nodes s_i = i·L/N, nondimensional (× L), as rows
    (κ̂2, κ̂3, τ̂) flattened; in the planar model row 0 is the in-plane curvature κ̂ (θ' of
    the natural shape) and the other rows are zero."""
    if not st.natural:
        return np.zeros(0)
    rod = scene.rod
    L = rod.length
    k = rod.natural_at(np.linspace(0.0, L, st.N + 1)) * L
    if st.model == "planar":
        axis, sign = planar_axis(scene)
        inplane = sign * k[axis - 2]
        k = np.vstack([inplane, np.zeros_like(inplane), np.zeros_like(inplane)])
    return k.reshape(-1)


def scaled_parameters(scene: Scene, B: float) -> dict[str, np.ndarray]:
    """Nondimensional numbers of ``scene`` (lengths / L, forces · L²/B, ...) for the
    stiffness scale ``B``.

    Returns a dict of 3-vectors and scalars (sequences and floats); unused entries are
    zero.
    """
    L = scene.rod.length
    fs, ms, qs = L * L / B, L / B, L * L * L / B
    z3 = (0.0, 0.0, 0.0)  # plain floats and tuples: this runs at every point of a sweep
    p: dict = {"twist_ratio": scene.rod.twisting / B, "bend_ratio": scene.rod.B3 / B}
    for tag, s in (("s", scene.start), ("e", scene.end)):
        p[f"pos_{tag}"] = z3 if isinstance(s, Free) else tuple(c / L for c in s.position)
        p[f"slide_{tag}"] = z3 if isinstance(s, Free) or s.slide is None else s.slide
        p[f"force_{tag}"] = tuple(c * fs for c in s.force)
        if isinstance(s, Clamp):
            t = s.tangent
            p[f"tan_{tag}"], p[f"nor_{tag}"] = t, s.director
            p[f"angle_{tag}"] = math.atan2(t[1], t[0])
        else:
            p[f"tan_{tag}"], p[f"nor_{tag}"] = z3, z3
            p[f"angle_{tag}"] = 0.0
        p[f"torque_{tag}"] = s.torque * ms if isinstance(s, Clamp) and s.torque is not None else 0.0
    p["moment_e"] = scene.end.planar_moment * ms if isinstance(scene.end, Free) else 0.0
    q = [0.0, 0.0, 0.0]
    for load in scene.uniform_loads:
        for i, c in enumerate(load.force_per_length):
            q[i] += c
    p["load"] = tuple(c * qs for c in q)
    p["gauge"] = z3
    p["radius"] = (scene.rod.radius or 0.0) / L
    return p


def ring_parameters(ring, st: Structure) -> dict[str, np.ndarray]:
    """Nondimensional parameters of a ``Ring`` of structure ``st``: the gauge at node 0
    (its position ``pos_s``, its tangent ``tan_s``, the plane normal ``gauge`` = the
    material director ``nor_s`` there), the total twist 2π·turns (``angle_e``, by which
    edge 1's director is turned where edge N closes onto it) and the loads."""
    L = ring.rod.length
    n = np.asarray(ring.normal)
    z3 = np.zeros(3)
    p = {name: np.zeros(k) for name, k in PARAM_SIZES.items()}
    p.update(twist_ratio=np.array([ring.rod.twisting / ring.rod.B2]), bend_ratio=np.array([ring.rod.B3 / ring.rod.B2]),
             pos_s=np.asarray(ring.position) / L, tan_s=np.asarray(ring.tangent), nor_s=n, gauge=n,
             angle_e=np.array([2.0 * math.pi * ring.turns]), slide_s=z3, slide_e=z3)
    q = sum((np.asarray(load.force_per_length) for load in ring.uniform_loads), z3)
    p["load"] = np.asarray(q) * (L**3 / ring.rod.B2)
    return p


def check_units(rod) -> None:
    """The scale factors between the scene's units and the NLP's (forces B/L², moments
    B/L, loads B/L³ and their inverses) must be representable doubles: a rod of length
    1e-170 or 1e103 in units where B = 1 is refused rather than solved in overflow."""
    L, B = rod.length, min(rod.B2, rod.B3)
    factors = {"L²/B": L * L / B, "L/B": L / B, "L³/B": L * L * L / B,
               "B/L": B / L, "B/L²": B / L / L, "B/L³": B / L / L / L, "C/B": rod.twisting / B}
    bad = [name for name, v in factors.items() if not (math.isfinite(v) and v > 0.0)]
    if bad:
        raise ValueError(f"Rod.length = {L:g} and Rod.bending = {rod.bending} (Rod.twisting = {rod.twisting:g}) "
                         f"are too far apart for double precision: the scale factor(s) {', '.join(bad)} "
                         "overflow or underflow; express the scene in units nearer the rod's size")


def check_scene_numbers(scene, st: Structure, p: np.ndarray) -> None:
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
        m = abs(scene.end.planar_moment) * scene.rod.length / bending_scale(scene, st.model)
        pure = (not scene.loads and not scene.supports and not np.any(scene.end.force)
                and not np.any(scene.start.force))
        limit = 1.0 if pure else 2.0
        if m / st.N > limit:
            raise ValueError(f"no discrete equilibrium: the end moment |M|h/B = {m / st.N:.3g} exceeds "
                             f"{limit:g}, the most a sin² node resists at N = {st.N}; use N > "
                             f"{m / limit:.3g} or variant='tan'")
    if st.start != "ring":
        check_edge_clamp_reach(scene, st)


def check_edge_clamp_reach(scene: Scene, st: Structure) -> None:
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


def scene_parameters(scene, st: Structure) -> np.ndarray:
    """The flat, nondimensional parameter vector of ``scene`` at ``st``, checked."""
    check_units(scene.rod)
    B = bending_scale(scene, st.model)
    fixed = flatten_parameters(ring_parameters(scene, st) if isinstance(scene, Ring)
                               else scaled_parameters(scene, B))
    p = np.concatenate([fixed, point_block(scene, B), obstacle_block(scene), end_load_block(scene, st, B),
                        natural_block(scene, st)])
    check_scene_numbers(scene, st, p)
    return p


def stacked_parameters(scene, structures: list) -> np.ndarray:
    """The parameter vector of stacked levels: the fixed block once, then each level's
    natural block (``rodopt.nlp.stack``)."""
    p = scene_parameters(scene, structures[0])
    return np.concatenate([p] + [natural_block(scene, st) for st in structures[1:]])
