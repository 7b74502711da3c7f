"""What a scene needs: which variables model it, the structural key of its NLP, and its
numbers in nondimensional form.

Three models, chosen from the scene (``classify``):

``planar``
    Everything in the xy-plane and no imposed twist: one tangent angle per edge,
    ``t_i = (cos θ_i, sin θ_i)``, no twist variables.
``spatial``
    Out-of-plane data, but at most one clamp (the twist relaxes to zero for an
    isotropic rod): one unit tangent per edge, no twist variables.
``framed``
    Two clamps out of the plane or with imposed twist: a unit tangent and a unit
    director ``d2 ⟂ t`` per edge (the material frame), twist from consecutive frames.

Internally lengths are scaled by ``L`` and energies by ``B/L`` (forces by ``B/L²``,
moments by ``B/L``, distributed loads by ``B/L³``), so the NLP is the same for a 250 mm
steel wire and for a unit rod.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal, Optional, get_args

import numpy as np

from rodopt.discrete.energy import VARIANTS
from rodopt.scene import Clamp, Free, Pin, Ring, Scene
from rodopt.validate import choice, finite_scalar

Model = Literal["planar", "spatial", "framed"]
LengthMode = Literal["equal", "total", "penalty"]
ClampForm = Literal["node", "edge"]
#: what holds an end of the NLP; ``"ring"`` at both ends of a closed rod (its first edge
#: is then held by the gauge and the last node is joined to the first)
EndKind = Literal["clamp", "pin", "free", "ring"]
MODELS: tuple = get_args(Model)
LENGTH_MODES: tuple = get_args(LengthMode)
CLAMP_FORMS: tuple = get_args(ClampForm)
#: the largest N accepted (about 1 GB of NLP at N = 10⁷)
MAX_EDGES = 10_000_000


def support_kind(s) -> EndKind:
    """The ``EndKind`` of a support."""
    return "clamp" if isinstance(s, Clamp) else "pin" if isinstance(s, Pin) else "free"


def _in_plane(v) -> bool:
    """z-component negligible relative to the vector itself (scale-free: a 1e-18 N force
    on a micro-wire is not 'zero')."""
    v = np.asarray(v, dtype=float)
    return abs(v[2]) <= 1e-12 * float(np.max(np.abs(v)))


def _planar_clamp_angle(c: Clamp) -> float:
    """Material angle of a clamp frame against the planar Bishop frame (b2 = +z)."""
    base = 0.0 if c.normal[2] > 0 else math.pi
    return base + 2.0 * math.pi * c.turns


def classify(scene: Scene) -> str:
    """Return the smallest model that represents ``scene`` exactly (see module doc)."""
    vectors = []
    for s in (scene.start, scene.end):
        vectors.append(s.force)
        if not isinstance(s, Free):
            vectors.append(s.position)
            if s.slide is not None:
                vectors.append(s.slide)
        if isinstance(s, Clamp):
            vectors.append(s.tangent)
    vectors += [q.force_per_length for q in scene.loads]
    planar = all(_in_plane(np.asarray(v)) for v in vectors)
    clamps = [s for s in (scene.start, scene.end) if isinstance(s, Clamp)]
    if planar and len(clamps) == 2:
        normals_ok = all(abs(abs(c.normal[2]) - 1.0) < 1e-12 for c in clamps)
        planar = normals_ok and abs(_planar_clamp_angle(clamps[0]) - _planar_clamp_angle(clamps[1])) < 1e-12
    if planar:
        return "planar"
    for s in (scene.start, scene.end):
        if isinstance(s, Free) and s.moment != 0.0:
            raise ValueError("Free.moment is supported only in planar scenes (all data in the "
                             "xy-plane, no imposed twist): a dead moment in 3D is not conservative")
    return "framed" if len(clamps) == 2 else "spatial"


@dataclass(frozen=True)
class Structure:
    """Everything that changes the shape of the NLP (its cache key)."""

    model: Model
    N: int
    length_mode: LengthMode
    variant: str
    start: EndKind
    end: EndKind
    start_form: Optional[ClampForm]  # clamps only
    end_form: Optional[ClampForm]
    start_slide: bool
    end_slide: bool
    distributed: bool
    end_moment: bool  # planar free end loaded by a moment: ghost tangent at the end node
    mesh_bound: float  # c in max r_i <= c L/N (free-edge modes)
    penalty: tuple  # (alpha, beta) in penalty mode, () otherwise

    @property
    def dim(self) -> int:
        return 2 if self.model == "planar" else 3

    @property
    def fixed_edges(self) -> tuple[bool, bool]:
        """Whether edge 1 / edge N is fixed by an edge clamp."""
        return ((self.start == "clamp" and self.start_form == "edge") or self.start == "ring",
                self.end == "clamp" and self.end_form == "edge")

    @property
    def free_range(self) -> tuple[int, int]:
        """Indices [lo, hi) of the edges whose direction is a variable."""
        a, b = self.fixed_edges
        return int(a), self.N - int(b)

    def minimum_edges(self) -> int:
        """The smallest N these supports allow."""
        if self.start == "ring":
            return 3
        a, b = self.fixed_edges
        both_fixed = self.start != "free" and self.end != "free"
        return max(2, 1 + int(a) + int(b) + int(both_fixed))


def scaled_parameters(scene: Scene) -> dict[str, np.ndarray]:
    """Nondimensional numbers of ``scene`` (lengths / L, forces · L²/B, ...).

    Returns a dict of 3-vectors and scalars; unused entries are zero.
    """
    L, B = scene.rod.length, scene.rod.bending
    fs, ms, qs = L * L / B, L / B, L * L * L / B
    z3 = np.zeros(3)
    p: dict[str, np.ndarray] = {"twist_ratio": np.array([scene.rod.twisting / B])}
    for tag, s in (("s", scene.start), ("e", scene.end)):
        pos = z3 if isinstance(s, Free) else np.asarray(s.position) / L
        p[f"pos_{tag}"] = pos
        p[f"slide_{tag}"] = z3 if isinstance(s, Free) or s.slide is None else np.asarray(s.slide)
        p[f"force_{tag}"] = np.asarray(s.force) * fs
        if isinstance(s, Clamp):
            t = np.asarray(s.tangent)
            p[f"tan_{tag}"], p[f"nor_{tag}"] = t, s.director
            p[f"angle_{tag}"] = np.array([math.atan2(t[1], t[0])])
        else:
            p[f"tan_{tag}"], p[f"nor_{tag}"] = z3, z3
            p[f"angle_{tag}"] = np.zeros(1)
    p["moment_e"] = np.array([scene.end.moment * ms if isinstance(scene.end, Free) else 0.0])
    q = sum((np.asarray(load.force_per_length) for load in scene.loads), z3)
    p["load"] = np.asarray(q) * qs
    p["gauge"] = z3
    return p


def ring_parameters(ring, N: int) -> dict[str, np.ndarray]:
    """Nondimensional parameters of a ``Ring`` at resolution N: the gauge (first node and
    first edge frame of the regular polygon) and the closure (x_N = x_0)."""
    L = ring.rod.length
    X, D = ring.polygon(N)
    t0 = (X[1] - X[0]) / np.linalg.norm(X[1] - X[0])
    z3 = np.zeros(3)
    p = {name: np.zeros(n) for name, n in PARAM_SIZES.items()}
    a = 2.0 * math.pi * ring.turns
    # closure target: edge 1's director rotated by the total twist 2π·turns
    closure = math.cos(a) * D[0] + math.sin(a) * np.cross(t0, D[0])
    p.update(twist_ratio=np.array([ring.rod.twisting / ring.rod.bending]),
             pos_s=X[0] / L, pos_e=X[0] / L, tan_s=t0, nor_s=D[0], nor_e=closure, gauge=D[0],
             slide_s=z3, slide_e=z3)
    return p


PARAM_SIZES = {"twist_ratio": 1, "moment_e": 1, "load": 3, "gauge": 3,
               **{f"{k}_{t}": n for t in "se" for k, n in
                  (("pos", 3), ("slide", 3), ("force", 3), ("tan", 3), ("nor", 3), ("angle", 1))}}
PARAM_ORDER = tuple(sorted(PARAM_SIZES))


def param_slices() -> dict[str, slice]:
    """Where each named parameter sits in the flat parameter vector."""
    out, k = {}, 0
    for name in PARAM_ORDER:
        out[name] = slice(k, k + PARAM_SIZES[name])
        k += PARAM_SIZES[name]
    return out


def flatten_parameters(p: dict[str, np.ndarray]) -> np.ndarray:
    """The flat parameter vector in ``PARAM_ORDER``."""
    return np.concatenate([np.asarray(p[name], dtype=float).reshape(-1) for name in PARAM_ORDER])


def structure_of(scene, N: int, *, length_mode: str = "equal", variant: str = "sin",
                 clamp: Optional[str] = None, model: Optional[str] = None,
                 mesh_bound: float = 2.0, penalty: tuple = (1.0, 0.5)) -> Structure:
    """The NLP structure of ``scene`` (a Scene or a Ring) at resolution ``N``; validates
    the options (``ValueError`` naming the option)."""
    if isinstance(N, bool) or not isinstance(N, (int, np.integer)):
        raise ValueError(f"N must be an integer number of edges, got {N!r}")
    if N > MAX_EDGES:
        raise ValueError(f"N must be at most {MAX_EDGES:,} edges (memory), got {N:,}")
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
        choice("clamp", clamp, CLAMP_FORMS)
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
        start=support_kind(a), end=support_kind(b), start_form=form(a), end_form=form(b),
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


def check_units(rod) -> None:
    """The scale factors between the scene's units and the NLP's (forces B/L², moments
    B/L, loads B/L³ and their inverses) must be representable doubles: a rod of length
    1e-170 or 1e103 in units where B = 1 is refused rather than solved in overflow."""
    L, B = rod.length, rod.bending
    factors = {"L²/B": L * L / B, "L/B": L / B, "L³/B": L * L * L / B,
               "B/L": B / L, "B/L²": B / L / L, "B/L³": B / L / L / L, "C/B": rod.twisting / B}
    bad = [name for name, v in factors.items() if not (math.isfinite(v) and v > 0.0)]
    if bad:
        raise ValueError(f"Rod.length = {L:g} and Rod.bending = {B:g} (Rod.twisting = {rod.twisting:g}) "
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
        m = abs(scene.end.moment) * scene.rod.length / scene.rod.bending
        pure = not scene.loads and not np.any(scene.end.force) and not np.any(scene.start.force)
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
    p = flatten_parameters(ring_parameters(scene, st.N) if isinstance(scene, Ring)
                           else scaled_parameters(scene))
    check_scene_numbers(scene, st, p)
    return p
