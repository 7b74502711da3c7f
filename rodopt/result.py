"""The one result object of a solve — shape, frames, energies, reactions, status, stats
— and the plain data it carries: ``Reaction``, ``Stats``, ``Stability`` with its
``Verdict``, and the ``Solution`` record of the NLP point behind it.

This module is data only: it computes nothing about the NLP.  A ``Result`` receives its
stability analysis from the solver as a callable (evaluated on first access), so the
data object never imports the analysis.
"""
from __future__ import annotations

import enum
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, Callable, Optional

import numpy as np


@dataclass(frozen=True)
class Reaction:
    """Force and moment exerted by a support on the rod (moment about the support point).

    Attributes
    ----------
    force : (3,) array
        In force units.
    moment : (3,) array
        In force × length.
    """

    force: np.ndarray
    moment: np.ndarray


class LazyReactions(Mapping):
    """A Result's reactions (support name → ``Reaction``), computed on first access: a
    solve whose caller never reads them does not pay for them (≈ 35 µs of a warm
    single-level solve's ≈ 0.2 ms of rodopt's own work).  A read-only mapping like the
    dict it stands for; it pickles as that dict.

    Parameters
    ----------
    compute : callable
        ``() -> dict`` of the reactions; called once (twice at most, by two threads
        reading at once), on copies of the solve's arrays.
    """

    def __init__(self, compute: Callable[[], dict]) -> None:
        self._compute: Optional[Callable[[], dict]] = compute
        self._data: Optional[dict] = None

    def _values(self) -> dict:
        data = self._data
        if data is None:
            compute = self._compute
            data = self._data if compute is None else compute()  # another thread may have done it
            self._data, self._compute = data, None
        return data

    def __getitem__(self, name: str) -> Reaction:
        return self._values()[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._values())

    def __len__(self) -> int:
        return len(self._values())

    def __repr__(self) -> str:
        return repr(self._values())

    def __reduce__(self):
        return dict, (dict(self._values()),)


@dataclass
class Stats:
    """Cost and shape of a solve.

    Attributes
    ----------
    iterations : int
        IPOPT iterations.
    build_seconds : float
        Time to build the CasADi graph and the IPOPT solver (0 if reused from the cache).
    solve_seconds : float
        Time of the IPOPT call, including its function evaluations.
    variables, constraints : int
        NLP size.
    model : str
        ``planar`` | ``spatial`` | ``framed``.
    length_mode, variant, clamp : str
        Formulation options used.
    reused : bool
        Whether the NLP was reused from an earlier solve of the same structure.
    warm_start : bool
        Whether the primal start came from an earlier solution of the same structure
        (its exact NLP variables); its multipliers are passed too where IPOPT reads them
        (``warm_start_init_point``, as in ``rodopt.nlp.ipopt.CONTACT_WARM_START``).
    max_violation : float
        Largest violation of the constraint rows and of the variable bounds at the
        returned point, nondimensional (units of L).
    ipopt_status : str
        IPOPT's own return status.
    extra : dict
        Anything else (e.g. Richardson error estimates).
    wall_seconds : float
        The whole ``solve`` call, end to end (NaN if not measured).
    """

    iterations: int
    build_seconds: float
    solve_seconds: float
    variables: int
    constraints: int
    model: str
    length_mode: str
    variant: str
    clamp: str
    reused: bool
    warm_start: bool
    max_violation: float
    ipopt_status: str
    extra: dict = field(default_factory=dict)
    wall_seconds: float = float("nan")

    @property
    def total_seconds(self) -> float:
        return self.build_seconds + self.solve_seconds

    @property
    def own_seconds(self) -> float:
        """rodopt's own work in the call: set-up, checks and post-processing — the wall
        time less the IPOPT call and the build."""
        return self.wall_seconds - self.solve_seconds - self.build_seconds


class Verdict(str, enum.Enum):
    """A stability verdict (a ``str``, so ``verdict == "stable"`` reads as before)."""

    STABLE = "stable"          #: no reduced eigenvalue below +tol
    UNSTABLE = "unstable"      #: one below −tol
    DEGENERATE = "degenerate"  #: the smallest within ±tol: a bifurcation, or a symmetry
    UNKNOWN = "unknown"        #: not an equilibrium (the solve did not converge)

    def __str__(self) -> str:
        return self.value


@dataclass(frozen=True)
class Stability:
    """Stability verdict of an equilibrium (computed by ``rodopt.nlp.stability``).

    Attributes
    ----------
    verdict : Verdict
    eigenvalues : (k,) array
        Reduced-Hessian eigenvalues nearest zero, ascending; nondimensional (B = L = 1,
        per unit length of the L² metric).
    negative : int
        Number of negative reduced eigenvalues (exact inertia count; −1 if unknown).
    modes : (k, N+1, 3) array
        Node displacements of the corresponding modes (max norm 1), in units of L.
    vectors : (k, n) array
        The modes in NLP variables.
    method : str
        ``"dense"``, ``"inertia+shift-invert"``, ``"shift-invert"`` or ``"none"``.
    reason : str
        Why the verdict is unknown (the result's status), else ``""``.
    in_plane : Stability or None
        For a planar scene whose verdict comes from out-of-plane perturbations: the
        verdict against in-plane perturbations alone (the planar problem's own, e.g. for
        a snap-through in the plane).
    """

    verdict: Verdict
    eigenvalues: np.ndarray
    negative: int
    modes: np.ndarray
    vectors: np.ndarray
    method: str
    reason: str = ""
    in_plane: Optional["Stability"] = None

    @property
    def stable(self) -> bool:
        return self.verdict is Verdict.STABLE

    @property
    def smallest(self) -> float:
        return float(self.eigenvalues[0]) if len(self.eigenvalues) else float("nan")

    @classmethod
    def unavailable(cls, status: str) -> "Stability":
        """The verdict of a result that is not an equilibrium."""
        return cls(Verdict.UNKNOWN, np.array([np.nan]), -1, np.zeros((0, 0, 3)),
                   np.zeros((0, 0)), "none", reason=status)


@dataclass(frozen=True)
class Contact:
    """Contact with the scene's obstacles at an equilibrium.

    Attributes
    ----------
    forces : (N+1, 3) array
        Force each node receives from the obstacles (sum over them), in force units;
        from IPOPT's multipliers of the non-penetration rows.
    gaps : (K, N+1) array
        Clearance of each node from each obstacle (distance to its surface minus the
        rod radius), in length units; NaN for nodes a support holds.
    active : (K, N+1) bool array
        Where the clearance is zero to the solver's accuracy (the contact set).
    pairs : (m, 2) int array
        Self-contact: the node pairs held ≥ 2a apart (the active set's candidates).
    pair_forces : (m,) array
        The force each pair's nodes push each other apart with, in force units (equal
        and opposite on the two nodes: Newton's third law by construction).
    """

    forces: np.ndarray
    gaps: np.ndarray
    active: np.ndarray
    pairs: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), dtype=int))
    pair_forces: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def total(self) -> np.ndarray:
        """Resultant contact force, (3,) (self-contact adds nothing to it)."""
        return self.forces.sum(axis=0)


@dataclass(frozen=True)
class Solution:
    """The NLP point behind a result, nondimensional: what a warm start, the stability
    analysis and continuation need.

    Attributes
    ----------
    structure : rodopt.nlp.structure.Structure
        The NLP's structural key.
    x : (n,) array
        Primal variables.
    p : (m,) array
        Flat parameter vector.
    lam_g : (k,) array or None
        Constraint multipliers (CasADi's sign convention), None for a predicted point.
    nlp : object, optional
        The built NLP (``RodNLP`` or a compiled one); None for a predicted point.
    scene : Scene or Ring, optional
        The scene whose numbers ``p`` are (None for a predicted point: its twist is
        already extrapolated).
    """

    structure: Any
    x: np.ndarray
    p: np.ndarray
    lam_g: Optional[np.ndarray] = None
    nlp: Any = None
    scene: Any = None


@dataclass
class Result:
    """Equilibrium of a scene at resolution N.

    Attributes
    ----------
    success : bool
        True only if IPOPT converged and rodopt's own checks hold.
    status : str
        One of ``rodopt.STATUSES``.
    message : str
        What happened and what to try.
    positions : (N+1, 3) array
        Node positions, in length units.
    frames : (N, 3, 3) array
        Material frame of each edge, columns (tangent, d2, d3 = tangent × d2).
    energy : float
        Total potential energy: elastic energy minus work of the loads, in energy units.
    bending_energy, twist_energy : float
        The two elastic parts.
    reactions : mapping
        ``"start"`` / ``"end"`` → ``Reaction`` for each Clamp or Pin (``"supportK"`` for
        interior supports); a single-level solve's is a ``LazyReactions``, computed on
        first access.
    stats : Stats
    scene : Scene or Ring
    N : int
    tangent_angles : (N,) array or None
        Continuous tangent angles (planar model), radians.
    solution : Solution or None
        The NLP point (for warm starts and the analyses); None if there is none.
    contact : Contact or None
        Contact forces, gaps and the contact set, for a scene with obstacles.
    levels : tuple of Solution
        A Richardson result's levels (N, 2N[, 4N]) as NLP points (an exact warm start
        of the same levels); empty otherwise.
    stability : Stability
        Stability verdict, computed on first access (by the callable the solver handed
        over) and cached.
    """

    success: bool
    status: str
    message: str
    positions: np.ndarray
    frames: np.ndarray
    energy: float
    bending_energy: float
    twist_energy: float
    reactions: Mapping
    stats: Stats
    scene: Any
    N: int
    tangent_angles: Optional[np.ndarray] = None
    solution: Optional[Solution] = field(default=None, repr=False)
    contact: Optional[Contact] = field(default=None, repr=False)
    levels: tuple = field(default=(), repr=False)
    analyse: Optional[Callable[[Solution], Stability]] = field(default=None, repr=False, compare=False)

    @cached_property
    def stability(self) -> Stability:
        """The stability verdict of this equilibrium (computed on first access)."""
        if not self.success or self.solution is None or self.analyse is None:
            return Stability.unavailable(self.status)
        return self.analyse(self.solution)

    @property
    def arclengths(self) -> np.ndarray:
        """Arc length of each node, (N+1,), in length units: ``i·L/N`` with equal edges
        (equal within each span between interior points; exactly, also for a Richardson
        result, whose extrapolated chords are unequal), else the polygon's cumulative
        length scaled to ``L``."""
        L = self.scene.rod.length
        if self.stats.length_mode == "equal":
            sol = self.solution
            if sol is not None and getattr(sol.structure, "spans", ()):  # equal within spans
                return sol.structure.node_fractions() * L
            return np.linspace(0.0, L, len(self.positions))
        seg = np.linalg.norm(np.diff(self.positions, axis=0), axis=1)
        s = np.concatenate([[0.0], np.cumsum(seg)])
        return s * (L / s[-1])

    @property
    def tip(self) -> np.ndarray:
        """Position of the last node, (3,)."""
        return self.positions[-1]

    @property
    def twist_angles(self) -> np.ndarray:
        """Twist between consecutive edges, (N−1,), radians."""
        from rodopt.discrete.geometry import frame_twists
        return frame_twists(self.frames)

    def spline(self):
        """The paper's framed spline of the solution (``rodopt.discrete.spline.FramedSpline``)."""
        from rodopt.discrete.spline import framed_spline
        return framed_spline(self.positions, self.frames, self.scene.rod.length)

    def __repr__(self) -> str:
        return (f"Result(status={self.status!r}, N={self.N}, energy={self.energy:.10g}, "
                f"model={self.stats.model!r}, iterations={self.stats.iterations})")
