"""The scenes: a rod between two supports (``Scene``) or closed on itself (``Ring``), with
its loads, interior supports and obstacles."""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Optional, Tuple, Union

import numpy as np

from rodopt.validate import Vec3, finite_scalar, flag, vector3

from .loads import PointLoad, UniformLoad
from .obstacles import Cylinder, Obstacle, Plane, Sphere
from .rod import Rod
from .supports import Clamp, Free, Pin, PointSupport, Support


def _fixes_position(s: Support) -> bool:
    return isinstance(s, (Clamp, Pin))


def _line_distance(p: np.ndarray, q: np.ndarray, d: Optional[np.ndarray]) -> float:
    """Distance from point ``p`` to the line ``q + σ d`` (to ``q`` if ``d`` is None)."""
    v = p - q
    if d is not None:
        v = v - np.dot(v, d) * d
    return float(np.linalg.norm(v))


def _lines_distance(p, dp, q, dq) -> float:
    """Distance between the lines ``p + σ dp`` and ``q + τ dq``."""
    if dp is None:
        return _line_distance(p, q, dq)
    if dq is None:
        return _line_distance(q, p, dp)
    n = np.cross(dp, dq)
    if np.linalg.norm(n) < 1e-12:
        return _line_distance(p, q, dq)
    return float(abs(np.dot(p - q, n)) / np.linalg.norm(n))


class Loaded:
    """The loads of a ``Scene`` or ``Ring`` by kind (its ``loads`` field)."""

    @property
    def uniform_loads(self) -> Tuple[UniformLoad, ...]:
        return tuple(q for q in self.loads if isinstance(q, UniformLoad))

    @property
    def point_loads(self) -> Tuple[PointLoad, ...]:
        return tuple(q for q in self.loads if isinstance(q, PointLoad))


@dataclass(frozen=True)
class Scene(Loaded):
    """A rod between two supports under loads.

    Parameters
    ----------
    rod : Rod
    start, end : Clamp | Pin | Free
        The supports at arc length 0 and ``L``.
    loads : tuple of UniformLoad and PointLoad
        Distributed loads and forces at interior points.
    supports : tuple of PointSupport
        Interior supports (pins or guides at an arc length).
    obstacles : tuple of Plane, Cylinder, Sphere
        Rigid, frictionless obstacles; the rod (``Rod.radius`` thick) does not
        penetrate them (inequality constraints on its nodes; see
        ``rodopt.nlp.constraints.contact_constraints``).
    self_contact : bool
        Non-neighbouring parts of the rod keep a distance ≥ 2·``Rod.radius``
        (frictionless self-contact; see ``rodopt.nlp.self_contact``).
    """

    rod: Rod
    start: Support = field(default_factory=Clamp)
    end: Support = field(default_factory=Free)
    loads: Tuple[Union[UniformLoad, PointLoad], ...] = ()
    supports: Tuple[PointSupport, ...] = ()
    obstacles: Tuple[Obstacle, ...] = ()
    self_contact: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.rod, Rod):
            raise ValueError(f"Scene.rod must be a rodopt.Rod, got {type(self.rod).__name__}")
        for name in ("start", "end"):
            s = getattr(self, name)
            if not isinstance(s, (Clamp, Pin, Free)):
                raise ValueError(f"Scene.{name} must be a rodopt.Clamp, Pin or Free, "
                                 f"got {type(s).__name__}")
        loads = tuple(self.loads) if isinstance(self.loads, (list, tuple)) else (self.loads,)
        for q in loads:
            if not isinstance(q, (UniformLoad, PointLoad)):
                raise ValueError("Scene.loads must contain rodopt.UniformLoad or rodopt.PointLoad, "
                                 f"got {type(q).__name__}")
        object.__setattr__(self, "loads", loads)
        sup = tuple(self.supports) if isinstance(self.supports, (list, tuple)) else (self.supports,)
        for k in sup:
            if not isinstance(k, PointSupport):
                raise ValueError(f"Scene.supports must contain rodopt.PointSupport, got {type(k).__name__}")
        object.__setattr__(self, "supports", sup)
        obs = tuple(self.obstacles) if isinstance(self.obstacles, (list, tuple)) else (self.obstacles,)
        for o in obs:
            if not isinstance(o, (Plane, Cylinder, Sphere)):
                raise ValueError("Scene.obstacles must contain rodopt.Plane, Cylinder or Sphere, "
                                 f"got {type(o).__name__}")
        object.__setattr__(self, "obstacles", obs)
        if obs and self.rod.radius is None:
            raise ValueError("Scene.obstacles need the rod's thickness: give Rod(..., radius=a)")
        object.__setattr__(self, "self_contact", flag("Scene.self_contact", self.self_contact))
        if self.self_contact and self.rod.radius is None:
            raise ValueError("Scene.self_contact needs the rod's thickness: give Rod(..., radius=a)")
        for o in obs:
            for name, s in (("start", self.start), ("end", self.end)):
                if isinstance(s, Free) or s.slide is not None:
                    continue
                gap = float(o.clearance(np.asarray(s.position), self.rod.radius))
                if gap < 0:
                    raise ValueError(f"infeasible scene: Scene.{name} at {s.position} lies inside the obstacle "
                                     f"{type(o).__name__} (clearance {gap:.3g} for Rod.radius {self.rod.radius:g})")
        L = self.rod.length
        for kind, items in (("PointLoad", self.point_loads), ("PointSupport", sup)):
            for k in items:
                if not 0.0 < k.at < L:
                    raise ValueError(f"{kind}.at must be strictly between 0 and the rod length {L:g}, got "
                                     f"{k.at:g} (a force at an end is the end support's force)")
        ats = [k.at for k in sup]
        if len(set(ats)) != len(ats):
            raise ValueError(f"Scene.supports: two PointSupports at the same arc length ({sorted(ats)})")
        self._check_supports()
        self._check_interior_supports()

    def _check_interior_supports(self) -> None:
        """Consecutive held points (ends that fix a position, interior supports) must be
        reachable along the rod between them, and not exactly taut unless one slides."""
        held = [(0.0, self.start.position, self.start.slide)] if _fixes_position(self.start) else []
        held += [(k.at, k.position, k.slide) for k in sorted(self.supports, key=lambda k: k.at)]
        if _fixes_position(self.end):
            held.append((self.rod.length, self.end.position, self.end.slide))
        if not self.supports:
            return
        for (sa, pa, da), (sb, pb, db) in zip(held[:-1], held[1:]):
            da_ = None if da is None else np.array(da)
            db_ = None if db is None else np.array(db)
            gap = _lines_distance(np.array(pa), da_, np.array(pb), db_)
            span = sb - sa
            if gap > span * (1.0 + 1e-12):
                raise ValueError(f"infeasible scene: the supports at arc lengths {sa:g} and {sb:g} are "
                                 f"{gap:.6g} apart, more than the {span:.6g} of rod between them "
                                 "(Scene.supports)")
            if da is None and db is None and gap > span * (1.0 - 1e-12):
                raise ValueError(f"degenerate scene: the supports at arc lengths {sa:g} and {sb:g} are "
                                 f"exactly the {span:.6g} of rod between them apart (a taut straight "
                                 "span); let one of them slide (slide=...)")

    @property
    def anchor(self) -> np.ndarray:
        """The point the scene is held at, (3,): the start support's position, else the
        end's (one of them holds the rod)."""
        held = self.start if not isinstance(self.start, Free) else self.end
        return np.asarray(held.position)

    def translated(self, offset) -> "Scene":
        """The same scene moved by ``offset`` (3,): support positions shifted, nothing
        else changed."""
        d = np.asarray(offset, dtype=float)

        def move(s):
            return s if isinstance(s, Free) else replace(s, position=tuple(np.asarray(s.position) + d))
        def move_obstacle(o):
            key = "center" if isinstance(o, Sphere) else "point"
            return replace(o, **{key: tuple(np.asarray(getattr(o, key)) + d)})
        return Scene(self.rod, move(self.start), move(self.end), self.loads, tuple(map(move, self.supports)),
                     tuple(map(move_obstacle, self.obstacles)), self.self_contact)

    def _check_supports(self) -> None:
        a, b, L = self.start, self.end, self.rod.length
        if all(isinstance(c, Clamp) and c.torque is not None for c in (a, b)):
            raise ValueError("Scene.start and Scene.end both carry a torque: the rod would spin freely "
                             "about its axis; hold one of the clamps' rotation (torque=None)")
        if not (_fixes_position(a) or _fixes_position(b)):
            raise ValueError("Scene.start and Scene.end are both Free: at least one end must be "
                             "a Clamp or a Pin (otherwise the rod floats away)")
        if not (_fixes_position(a) and _fixes_position(b)):
            held = a if _fixes_position(a) else b
            if held.slide is not None:
                total = np.asarray(a.force) + np.asarray(b.force) + L * sum(
                    (np.asarray(q.force_per_length) for q in self.uniform_loads), np.zeros(3)) + sum(
                    (np.asarray(q.force) for q in self.point_loads), np.zeros(3))
                along = float(np.dot(total, held.slide))
                if abs(along) > 1e-12 * max(float(np.max(np.abs(total))), 1e-300):
                    raise ValueError(
                        f"no equilibrium: the only support slides along {held.slide} and the net "
                        f"dead load has a component {along:.6g} along it (Scene loads); fix the "
                        "support (slide=None) or balance the load")
            return
        pa, pb = np.array(a.position), np.array(b.position)
        da = None if a.slide is None else np.array(a.slide)
        db = None if b.slide is None else np.array(b.slide)
        if da is not None and db is not None and np.linalg.norm(np.cross(da, db)) < 1e-12:
            raise ValueError("Scene.start.slide and Scene.end.slide are parallel: the rod can "
                             "translate along them freely; fix one of the ends")
        gap = _lines_distance(pa, da, pb, db)
        if gap > L * (1.0 + 1e-12):
            raise ValueError(f"infeasible scene: the supports are {gap:.6g} apart but the rod length "
                             f"is {L:.6g} (Scene.start/Scene.end positions)")
        if da is None and db is None and gap > L * (1.0 - 1e-12):
            raise ValueError(f"degenerate scene: the supports are exactly the rod length ({L:.6g}) apart, "
                             "so the only feasible shape is a straight taut rod; let one end slide "
                             "(slide=...) to load it axially")


@dataclass(frozen=True)
class Ring(Loaded):
    """A closed rod: the last node joins the first, tangent and frame continuous.

    Parameters
    ----------
    rod : Rod
    turns : float
        Total twist of the material frame around the ring, in turns (for the planar
        circle this is the link; it is kept through continuation).
    position : (3,) float
        First node of the initial circle, in length units.
    tangent : (3,) float
        Direction of the initial circle at ``position``.
    normal : (3,) float
        Normal of the initial circle's plane (perpendicular to ``tangent``); the circle
        turns counter-clockwise about it, and it is the material director d2 there.
    loads : tuple of UniformLoad and PointLoad
        Dead loads, as on a ``Scene``; a ``PointLoad.at`` is an arc length in
        ``[0, L)`` from ``position`` (``at = 0`` is the first node).  A free ring under
        a net force has no equilibrium: their resultant must vanish.

    Notes
    -----
    Rigid motions are removed by a gauge at the first node (arc length 0): its position
    is held; its tangent (the two edge tangents that meet there, interpolated to the
    node) is held along ``tangent``; the node nearest arc length L/2 stays in the initial
    plane; and the first edge's material frame does not spin about its tangent
    (``rodopt.nlp.constraints.ring_gauge``).  The tangent is held *at the node*, where a
    continuum reference that fixes the tangent at a point holds it, so a loaded ring
    converges at O(h²) (holding the first edge put the gauge h/2 away: O(h)).

    The gauge is not a support.  Where the loads balance — no net force (checked here)
    and no net moment in the equilibrium's orientation — it carries no reaction
    (``rodopt.nlp.constraints.gauge_reaction``).  Where they have a net moment there (a couple
    on the initial circle, say: a free ring would turn until the forces line up), the
    gauge holds the ring against it; such a point is no equilibrium and is not reported
    as a success (status ``inaccurate``).  So orient the ring so that the loads balance
    in it: e.g. a pair of opposite forces on the line through node 0, loads symmetric
    about that line.  The same holds, to round-off, only on a mesh symmetric about node
    0: with point loads rodopt puts a node at each (edges equal within each span, as on
    a ``Scene``), so choose N so that the spans' edges are equal (e.g. N even for loads
    at 0 and L/2).

    The stability verdict is taken with the gauge held: it is the verdict of a ring
    whose orientation is kept (as a reference's "clamped gauge" is).  Under dead loads a
    free ring is also unstable to a rigid turn wherever the turn lowers the loads'
    potential (a ring pinched by a dead pair, or standing on a dead point force, is);
    the verdict does not see that.
    """

    rod: Rod
    turns: float = 0.0
    position: Vec3 = (0.0, 0.0, 0.0)
    tangent: Vec3 = (1.0, 0.0, 0.0)
    normal: Vec3 = (0.0, 0.0, 1.0)
    loads: Tuple[Union[UniformLoad, PointLoad], ...] = ()

    def __post_init__(self) -> None:
        if not isinstance(self.rod, Rod):
            raise ValueError(f"Ring.rod must be a rodopt.Rod, got {type(self.rod).__name__}")
        self._check_loads()
        object.__setattr__(self, "turns", finite_scalar("Ring.turns", self.turns))
        object.__setattr__(self, "position", vector3("Ring.position", self.position))
        t = np.array(vector3("Ring.tangent", self.tangent, unit=True))
        n = np.array(vector3("Ring.normal", self.normal, unit=True))
        if abs(float(np.dot(n, t))) > 1e-8:
            raise ValueError("Ring.normal must be perpendicular to Ring.tangent; "
                             f"|normal·tangent| = {abs(float(np.dot(n, t))):.3g} (expected < 1e-8)")
        n = n - np.dot(n, t) * t
        n /= np.linalg.norm(n)
        object.__setattr__(self, "tangent", tuple(float(v) for v in t))
        object.__setattr__(self, "normal", tuple(float(v) for v in n))

    def _check_loads(self) -> None:
        loads = tuple(self.loads) if isinstance(self.loads, (list, tuple)) else (self.loads,)
        for q in loads:
            if not isinstance(q, (UniformLoad, PointLoad)):
                raise ValueError("Ring.loads must contain rodopt.UniformLoad or rodopt.PointLoad, "
                                 f"got {type(q).__name__}")
        object.__setattr__(self, "loads", loads)
        L = self.rod.length
        ats = [q.at for q in self.point_loads]
        for a in ats:
            if not 0.0 <= a < L:
                raise ValueError(f"PointLoad.at on a Ring must be in [0, L) = [0, {L:g}) (arc length from "
                                 f"Ring.position, 0 the first node), got {a:g}")
        if len(set(ats)) != len(ats):
            raise ValueError(f"Ring.loads: two PointLoads at the same arc length ({sorted(ats)}); add their forces")
        total = self.net_load
        scale = max([float(np.max(np.abs(q.force))) for q in self.point_loads]
                    + [L * float(np.max(np.abs(q.force_per_length))) for q in self.uniform_loads] + [0.0])
        if float(np.max(np.abs(total))) > 1e-12 * scale:
            raise ValueError(f"Ring.loads: the net load on a free ring must vanish (otherwise it has no "
                             f"equilibrium: it accelerates away), got the resultant {tuple(total.tolist())} "
                             "(point forces plus L × force_per_length); balance the loads")

    @property
    def net_load(self) -> np.ndarray:
        """The resultant of the loads, (3,), in force units."""
        total = np.zeros(3)
        for q in self.point_loads:
            total = total + np.asarray(q.force)
        for q in self.uniform_loads:
            total = total + self.rod.length * np.asarray(q.force_per_length)
        return total

    @property
    def anchor(self) -> np.ndarray:
        """The first node of the initial circle, (3,)."""
        return np.asarray(self.position)

    def translated(self, offset) -> "Ring":
        """The same ring moved by ``offset`` (3,)."""
        return replace(self, position=tuple(np.asarray(self.position) + np.asarray(offset, dtype=float)))

    def polygon(self, N: int) -> tuple[np.ndarray, np.ndarray]:
        """Nodes (N+1, 3) of the regular N-gon of perimeter L (x_N = x_0) and the
        Bishop directors (N, 3) (= the plane normal), in length units."""
        t, n = np.asarray(self.tangent), np.asarray(self.normal)
        inward = np.cross(n, t)
        R = self.rod.length / (2.0 * N * math.sin(math.pi / N))
        a = 2.0 * math.pi * np.arange(N + 1) / N
        X = (np.asarray(self.position) + R * (np.outer(np.sin(a), t)
                                              + np.outer(1.0 - np.cos(a), inward)))
        X[-1] = X[0]
        return X, np.tile(n, (N, 1))
