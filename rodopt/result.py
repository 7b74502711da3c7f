"""The one result object of a solve: shape, frames, energies, reactions, status, stats."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Optional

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
        Time in IPOPT, including function evaluations.
    variables, constraints : int
        NLP size.
    model : str
        ``planar`` | ``spatial`` | ``framed``.
    length_mode, variant, clamp : str
        Formulation options used.
    reused : bool
        Whether the NLP was reused from an earlier solve of the same structure.
    warm_start : bool
        Whether multipliers from an earlier result were passed to IPOPT.
    constraint_violation : float
        Max |g| at the returned point, nondimensional (units of L).
    ipopt_status : str
        IPOPT's own return status.
    extra : dict
        Anything else (e.g. Richardson error estimates).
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
    constraint_violation: float
    ipopt_status: str
    extra: dict = field(default_factory=dict)

    @property
    def total_seconds(self) -> float:
        return self.build_seconds + self.solve_seconds


@dataclass
class Result:
    """Equilibrium of a scene at resolution N.

    Attributes
    ----------
    success : bool
        True only if IPOPT converged and the constraints hold.
    status : str
        One of ``rodopt.status.STATUSES``.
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
    reactions : dict
        ``"start"`` / ``"end"`` → ``Reaction`` for each Clamp or Pin.
    stats : Stats
    scene : Scene
    N : int
    stability : Stability
        Stability verdict (``rodopt.stability``), computed on first access and cached.
    """

    success: bool
    status: str
    message: str
    positions: np.ndarray
    frames: np.ndarray
    energy: float
    bending_energy: float
    twist_energy: float
    reactions: dict
    stats: Stats
    scene: Any
    N: int
    tangent_angles: Optional[np.ndarray] = None
    _raw: dict = field(default_factory=dict, repr=False)

    @property
    def stability(self):
        """The stability verdict of this equilibrium (computed on first access)."""
        if "stability" not in self._raw:
            from .stability import analyse, unavailable
            raw = self._raw
            if not self.success or "nlp" not in raw:
                self._raw["stability"] = unavailable(self.status)
            else:
                self._raw["stability"] = analyse(raw["nlp"], raw["x"], raw["p"], raw["lam_g"])
        return self._raw["stability"]

    @property
    def tip(self) -> np.ndarray:
        """Position of the last node, (3,)."""
        return self.positions[-1]

    @property
    def twist_angles(self) -> np.ndarray:
        """Twist between consecutive edges, (N−1,), radians."""
        from .geometry import frame_twists
        return frame_twists(self.frames)

    def spline(self):
        """The paper's framed spline of the solution (``rodopt.spline.FramedSpline``)."""
        from .geometry import bishop_frames, frame_twist
        from .spline import FramedSpline
        bish = bishop_frames(self.positions, self.frames[0, :, 1])
        phi = frame_twist(bish[:, :, 0], bish[:, :, 1], self.frames[:, :, 0], self.frames[:, :, 1])
        return FramedSpline(self.positions, np.unwrap(phi), self.scene.rod.length)

    def __repr__(self) -> str:
        return (f"Result(status={self.status!r}, N={self.N}, energy={self.energy:.10g}, "
                f"model={self.stats.model!r}, iterations={self.stats.iterations})")
