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
import operator
from dataclasses import dataclass, fields, replace
from functools import cached_property, lru_cache
from typing import Literal, Optional, get_args

import numpy as np

from rodopt.discrete.energy import VARIANTS
from rodopt.scene import NATURAL_SAMPLES, Clamp, Cylinder, Free, Pin, Plane, Ring, Scene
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
    x, y, z = (float(c) for c in v)  # plain floats: this runs on every solve
    return abs(z) <= 1e-12 * max(abs(x), abs(y), abs(z))


def _planar_clamp_angle(c: Clamp) -> float:
    """Material angle of a clamp frame against the planar Bishop frame (b2 = +z)."""
    base = 0.0 if c.normal[2] > 0 else math.pi
    return base + 2.0 * math.pi * c.turns


def _in_plane_component_zero(rod, axis: int) -> bool:
    """Whether the rod's natural shape bends only about the plane's normal axis (``axis``:
    2 or 3, the director normal to the plane) and has no natural twist, on the sample
    points of ``rodopt.scene.NATURAL_SAMPLES``."""
    k = rod.natural_at(np.linspace(0.0, rod.length, NATURAL_SAMPLES))
    other = k[1] if axis == 2 else k[0]
    return bool(np.all(other == 0.0) and np.all(k[2] == 0.0))


def _planar_obstacle(o) -> bool:
    """Whether an obstacle is symmetric about the xy-plane (so a planar rod's contact
    with it is planar): a plane with an in-plane normal, a cylinder whose axis lies in the
    plane or is normal to it, a sphere centred in it."""
    if isinstance(o, Plane):
        return _in_plane(o.normal)
    if isinstance(o, Cylinder):
        return (_in_plane(o.axis) and _in_plane(o.point)) or abs(abs(o.axis[2]) - 1.0) < 1e-12
    return _in_plane(o.center)


def contact_kind(o) -> str:
    """The structural kind of an obstacle (its numbers are NLP parameters)."""
    if isinstance(o, Plane):
        return "plane"
    side = "in" if o.inside else "out"
    return f"{'cylinder' if isinstance(o, Cylinder) else 'sphere'}_{side}"


def planar_axis(scene: Scene) -> Optional[tuple[int, float]]:
    """For a planar scene: which principal director (2 or 3) is normal to the plane, and
    its sign (±1 along +z), as the clamps hold it; None if there is no clamp (the section
    may then turn freely) or the clamps disagree or hold an oblique frame."""
    found = set()
    for c in (scene.start, scene.end):
        if not isinstance(c, Clamp):
            continue
        d = c.director
        d3 = np.cross(np.asarray(c.tangent), d)
        if abs(abs(d[2]) - 1.0) < 1e-12:
            found.add((2, float(np.sign(d[2]))))
        elif abs(abs(d3[2]) - 1.0) < 1e-12:
            found.add((3, float(np.sign(d3[2]))))
        else:
            return None
    return found.pop() if len(found) == 1 else None


def classify(scene: Scene) -> str:
    """Return the smallest model that represents ``scene`` exactly (see module doc).

    A naturally curved or anisotropic rod stays planar only when a clamp holds a
    principal axis normal to the plane and the natural shape bends about it alone (no
    natural twist): it is then an isotropic planar rod of the in-plane stiffness
    (``rodopt.nlp.parameters.bending_scale``).  Otherwise it needs the framed model: the
    material frame decides the energy.
    """
    vectors = []
    for s in (scene.start, scene.end):
        vectors.append(s.force)
        if not isinstance(s, Free):
            vectors.append(s.position)
            if s.slide is not None:
                vectors.append(s.slide)
        if isinstance(s, Clamp):
            vectors.append(s.tangent)
    vectors += [q.force_per_length for q in scene.uniform_loads]
    vectors += [q.force for q in scene.point_loads]
    for k in scene.supports:
        vectors.append(k.position)
        if k.slide is not None:
            vectors.append(k.slide)
    planar = all(_in_plane(v) for v in vectors) and all(map(_planar_obstacle, scene.obstacles))
    if scene.self_contact:
        planar = False  # a rod that touches itself in the plane crosses itself: contact is 3D
    clamps = [s for s in (scene.start, scene.end) if isinstance(s, Clamp)]
    rod = scene.rod
    simple = rod.isotropic and rod.straight
    if planar and len(clamps) == 2:
        normals_ok = all(abs(abs(c.normal[2]) - 1.0) < 1e-12 for c in clamps)
        planar = normals_ok and abs(_planar_clamp_angle(clamps[0]) - _planar_clamp_angle(clamps[1])) < 1e-12
        if planar and not simple and not isinstance(rod.natural_twist, (int, float)):
            planar = False
    if any(c.torque is not None for c in clamps):
        planar = False  # the frame's rotation is a variable: twist carried (framed)
    if any(isinstance(s, Free) and s.end_frame for s in (scene.start, scene.end)):
        planar = False  # a semi-tangential moment or an arm needs the end's material frame
    if planar and not simple:
        axis = planar_axis(scene)
        planar = axis is not None and _in_plane_component_zero(rod, axis[0])
        if not planar and rod.isotropic and not callable(rod.natural_curvature) \
                and not any(rod.natural_curvature) and len(clamps) < 2:
            planar = True  # only a natural twist, which relaxes: the shape is not affected
    if planar:
        return "planar"
    for s in (scene.start, scene.end):
        if isinstance(s, Free) and s.planar_moment != 0.0:
            raise ValueError("Free.moment is supported only in planar scenes (all data in the "
                             "xy-plane, no imposed twist): a dead moment in 3D is not conservative")
    straight_shape = not callable(rod.natural_curvature) and not any(rod.natural_curvature)
    torque = any(c.torque is not None for c in clamps)
    end_frame = any(isinstance(s, Free) and s.end_frame for s in (scene.start, scene.end))
    if len(clamps) == 2 or torque or end_frame or not (rod.isotropic and straight_shape):
        return "framed"
    return "spatial"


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
    natural: bool = False  # natural curvature (and twist, framed) as per-node parameters
    start_torque: bool = False  # the start clamp's frame turns about its tangent under a dead torque
    end_torque: bool = False
    #: a free end loaded through its material frame, held by a ghost frame at the end
    #: node (``rodopt.nlp.end_loads``): "" none, "arm" (a force through a rigid arm: the
    #: ghost frame's chart is the last edge's frame), "semi-tangential" (a moment of
    #: potential −M·ψ, and maybe an arm: the chart is the start clamp's frame, so that the
    #: chart's coordinate is ψ itself)
    end_load: str = ""
    spans: tuple = ()  # (fraction of L, edges) per span between interior points; () = uniform
    point_loads: tuple = ()  # node index of each PointLoad
    point_supports: tuple = ()  # (node index, slides) of each PointSupport
    contact: tuple = ()  # kind of each obstacle: plane | cylinder_out | cylinder_in | sphere_out | sphere_in
    self_contact: bool = False  # node positions as variables for self-contact rows
    self_pairs: tuple = ()  # node pairs (i, j) held ≥ 2a apart (self-contact candidates)

    @cached_property
    def _key(self) -> tuple:
        return _fields_of(self)

    def __eq__(self, other) -> bool:
        # a sweep compares structures several times per point: identity first, then one
        # tuple comparison of the fields, computed once per structure (it is frozen)
        if self is other:
            return True
        if other.__class__ is not Structure:
            return NotImplemented
        return self._key == other._key

    def __hash__(self) -> int:
        return hash(self._key)

    def refined(self, factor: int) -> "Structure":
        """The same structure with every span's edges multiplied by ``factor`` (the
        Richardson levels: the coarse nodes are nodes of the fine mesh); memoised, as a
        sweep asks for the same levels at every point."""
        return _refined(self, factor)

    def edge_fractions(self) -> np.ndarray:
        """Edge lengths in units of L, (N,): equal within each span."""
        if not self.spans:
            return np.full(self.N, 1.0 / self.N)
        return np.concatenate([np.full(n, f / n) for f, n in self.spans])

    def node_fractions(self) -> np.ndarray:
        """Arc length of each node in units of L, (N+1,)."""
        if not self.spans:
            return np.arange(self.N + 1) / self.N
        s = np.concatenate([[0.0], np.cumsum(self.edge_fractions())])
        s[-1] = 1.0
        return s
    anisotropic: bool = False  # B3 ≠ B2 in the framed model (the ratio is a parameter)

    @property
    def dim(self) -> int:
        return 2 if self.model == "planar" else 3

    @property
    def fixed_edges(self) -> tuple[bool, bool]:
        """Whether edge 1 / edge N is fixed by an edge clamp (a ring's gauge holds no edge:
        it acts at node 0, ``rodopt.nlp.constraints.support_constraints``)."""
        return (self.start == "clamp" and self.start_form == "edge",
                self.end == "clamp" and self.end_form == "edge")

    @property
    def free_range(self) -> tuple[int, int]:
        """Indices [lo, hi) of the edges whose direction is a variable."""
        a, b = self.fixed_edges
        return int(a), self.N - int(b)

    def minimum_edges(self) -> int:
        """The smallest N these supports allow."""
        if self.start == "ring":
            return max(3, len(self.spans))
        a, b = self.fixed_edges
        both_fixed = self.start != "free" and self.end != "free"
        return max(2, 1 + int(a) + int(b) + int(both_fixed), len(self.spans))


#: the fields of a Structure as one tuple (its identity; ``Structure._key``)
_fields_of = operator.attrgetter(*(f.name for f in fields(Structure)))


@lru_cache(maxsize=64)
def _refined(st: "Structure", factor: int) -> "Structure":
    return replace(st, N=st.N * factor, spans=tuple((f, n * factor) for f, n in st.spans),
                   point_loads=tuple(j * factor for j in st.point_loads),
                   point_supports=tuple((j * factor, s) for j, s in st.point_supports))


def structure_of(scene, N: int, *, length_mode: str = "equal", variant: str = "sin",
                 clamp: Optional[str] = None, model: Optional[str] = None,
                 mesh_bound: float = 2.0, penalty: tuple = (1.0, 0.5), self_pairs: tuple = ()) -> Structure:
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
        if N < 3:
            raise ValueError(f"N must be >= 3 for a Ring, got {N}")
        st = Structure(model="framed", N=int(N), length_mode="equal", variant=variant,
                       start="ring", end="ring", start_form=None, end_form=None,
                       start_slide=False, end_slide=False,
                       distributed=any(np.any(np.asarray(q.force_per_length) != 0) for q in scene.uniform_loads),
                       end_moment=False, mesh_bound=0.0, penalty=(),
                       natural=not scene.rod.straight, anisotropic=not scene.rod.isotropic,
                       **interior_points(scene, int(N), length_mode))
        if N < st.minimum_edges():
            raise ValueError(f"N must be >= {st.minimum_edges()} for a Ring, got {N}")
        return st
    if clamp is not None:
        choice("clamp", clamp, CLAMP_FORMS)
    check_end_loads(scene)
    if isinstance(scene.start, Free) and scene.start.planar_moment != 0.0:
        raise ValueError("Scene.start.moment: an end moment is supported at the end only (Scene.end = "
                         "Free(moment=...)); reverse the rod so that the free end comes last")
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
        distributed=any(np.any(np.asarray(q.force_per_length) != 0) for q in scene.uniform_loads),
        end_moment=isinstance(b, Free) and b.planar_moment != 0.0,
        end_load=end_load_kind(b),
        mesh_bound=mesh_bound if length_mode == "total" else 0.0, penalty=pen,
        natural=_natural_in(scene, model), anisotropic=model == "framed" and not scene.rod.isotropic,
        start_torque=isinstance(a, Clamp) and a.torque is not None,
        end_torque=isinstance(b, Clamp) and b.torque is not None,
        contact=tuple(contact_kind(o) for o in scene.obstacles), self_pairs=tuple(self_pairs),
        self_contact=scene.self_contact,
        **interior_points(scene, int(N), length_mode))
    if structure.end_moment and model != "planar":
        raise ValueError(f"model={model!r} cannot carry Free.moment: an end moment is a planar load (a dead "
                         "moment in 3D is not conservative); solve it in the planar model")
    if N < structure.minimum_edges():
        raise ValueError(f"N must be >= {structure.minimum_edges()} for these supports "
                         f"({structure.start}/{structure.end}, clamp forms "
                         f"{structure.start_form}/{structure.end_form}), got {N}")
    return structure


def end_load_kind(s) -> str:
    """The ``Structure.end_load`` of the end support ``s``."""
    if not isinstance(s, Free) or not s.end_frame:
        return ""
    return "semi-tangential" if s.moment_kind is not None else "arm"


def check_end_loads(scene) -> None:
    """A semi-tangential moment or an arm is carried at the end of the rod only, and a
    semi-tangential moment needs a Clamp (without torque) at the start: its rotation
    vector is measured from the start clamp's frame."""
    a, b = scene.start, scene.end
    if isinstance(a, Free) and a.end_frame:
        raise ValueError("Scene.start: a semi-tangential moment or an arm is supported at the end only "
                         "(Scene.end = Free(...)); reverse the rod so that the free end comes last")
    if isinstance(b, Free) and b.moment_kind is not None and not (isinstance(a, Clamp) and a.torque is None):
        raise ValueError("Scene.end.moment_kind='semi-tangential' needs Scene.start = Clamp(...) without "
                         "torque: the end rotation ψ is measured from the start clamp's frame")


def span_counts(fractions: list, N: int) -> list:
    """Edges per span for spans of the given length ``fractions`` (summing to 1): each at
    least 1, the rest by largest remainder, so the N-edge mesh has a node at every
    interior point and is equal within each span (a uniform mesh when the points fall
    on its nodes)."""
    if N < len(fractions):
        raise ValueError(f"N = {N} edges cannot put a node at each of the {len(fractions) - 1} interior "
                         f"points (loads and supports); use N >= {len(fractions)}")
    exact = np.asarray(fractions) * N
    counts = np.maximum(1, np.floor(exact + 1e-9).astype(int))
    while counts.sum() > N:
        counts[np.argmax(counts - exact)] -= 1
    while counts.sum() < N:
        counts[np.argmax(exact - counts)] += 1
    return [int(c) for c in counts]


def interior_points(scene, N: int, length_mode: str) -> dict:
    """The Structure fields of a scene's (or a ring's) point loads and supports: the
    spans, and the node of each point (a ring's point at arc length 0 is node 0)."""
    points = [q.at for q in scene.point_loads] + [k.at for k in getattr(scene, "supports", ())]
    if not points:
        return {}
    if length_mode != "equal":
        raise ValueError("PointLoad and PointSupport need length_mode='equal' (nodes at fixed arc lengths)")
    L = scene.rod.length
    breaks = sorted(set(points) - {0.0})
    fr = np.diff([0.0] + [b / L for b in breaks] + [1.0])
    counts = span_counts(list(fr), N)
    node_of = {0.0: 0, **dict(zip(breaks, np.cumsum(counts)[:-1].tolist()))}
    return {"spans": tuple((float(f), c) for f, c in zip(fr, counts)),
            "point_loads": tuple(int(node_of[q.at]) for q in scene.point_loads),
            "point_supports": tuple((int(node_of[k.at]), k.slide is not None)
                                    for k in getattr(scene, "supports", ()))}


def _natural_in(scene: Scene, model: str) -> bool:
    """Whether the NLP of ``model`` carries the natural shape: the in-plane curvature in
    the planar model, curvature and twist in the framed one (the spatial model has no
    frames: only a straight isotropic rod is spatial)."""
    rod = scene.rod
    if rod.straight:
        return False
    if model == "planar":
        axis = planar_axis(scene)
        if axis is None:
            return False
        k = rod.natural_at(np.linspace(0.0, rod.length, NATURAL_SAMPLES))
        return bool(np.any(k[axis[0] - 2] != 0.0))
    return model == "framed" and not rod.straight
