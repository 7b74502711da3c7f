"""``EdgeState``: a configuration of the rod in the NLP's own variables, nondimensional
(lengths / L) — what initial guesses produce and what a solution unpacks to."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np


@dataclass
class EdgeState:
    """A configuration in nondimensional units (lengths / L).

    Attributes
    ----------
    dirs : (N, 3) array
        Unit edge tangents.
    d2 : (N, 3) array or None
        Unit directors perpendicular to ``dirs`` (framed model).
    r : (N,) array
        Edge lengths.
    x0 : (3,) array
        First node.
    sigma : (2,) array
        Slide coordinates of the start and end supports.
    theta : (N,) array or None
        Continuous tangent angles (planar model).
    spin : (2,) array or None
        Rotation of a torque clamp's frame about its tangent at the start and end,
        radians, counted continuously from the clamp's ``turns``.
    """

    dirs: np.ndarray
    d2: Optional[np.ndarray]
    r: np.ndarray
    x0: np.ndarray
    sigma: np.ndarray
    theta: Optional[np.ndarray] = None
    spin: Optional[np.ndarray] = None

    @property
    def positions(self) -> np.ndarray:
        """Nodes, shape (N+1, 3)."""
        return np.vstack([self.x0, self.x0 + np.cumsum(self.r[:, None] * self.dirs, axis=0)])
