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
from typing import Optional

import numpy as np

from .scene import Clamp, Free, Pin, Scene

MODELS = ("planar", "spatial", "framed")
LENGTH_MODES = ("equal", "total", "penalty")


def _kind(s) -> str:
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

    model: str
    N: int
    length_mode: str
    variant: str
    start: str  # "clamp" | "pin" | "free"
    end: str
    start_form: Optional[str]  # "node" | "edge" for clamps
    end_form: Optional[str]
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
    fs, ms, qs = L * L / B, L / B, L**3 / B
    z3 = np.zeros(3)
    p: dict[str, np.ndarray] = {"twist_ratio": np.array([scene.rod.twisting / B])}
    for tag, s in (("s", scene.start), ("e", scene.end)):
        pos = z3 if isinstance(s, Free) else np.asarray(s.position) / L
        p[f"pos_{tag}"] = pos
        p[f"slide_{tag}"] = z3 if isinstance(s, Free) or s.slide is None else np.asarray(s.slide)
        p[f"force_{tag}"] = np.asarray(s.force) * fs
        if isinstance(s, Clamp):
            t, n = np.asarray(s.tangent), np.asarray(s.normal)
            a = 2.0 * math.pi * s.turns
            if a != 0.0:
                n = math.cos(a) * n + math.sin(a) * np.cross(t, n)
            p[f"tan_{tag}"], p[f"nor_{tag}"] = t, n
            p[f"angle_{tag}"] = np.array([math.atan2(t[1], t[0])])
        else:
            p[f"tan_{tag}"], p[f"nor_{tag}"] = z3, z3
            p[f"angle_{tag}"] = np.zeros(1)
    p["moment_e"] = np.array([scene.end.moment * ms if isinstance(scene.end, Free) else 0.0])
    q = sum((np.asarray(l.force_per_length) for l in scene.loads), z3)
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
