"""The inflectional elastica in closed form (Love, *Treatise*, §263; the pendulum analogy).

Under a constant internal force ``n = -P e0``, ``e0 = (cos a0, sin a0)``, the tangent angle
obeys the pendulum equation ``B theta'' = -P sin(theta - a0)``. Its oscillating solutions
(through inflection points) are

    theta(s) = a0 + 2 sigma arcsin(k sn(w | m)),     w = lam s + w0,  lam = sqrt(P/B),

with ``m = k^2 < 1``, ``sigma = +-1``. With ``phi = am(w | m)``, ``dn = sqrt(1 - m sin^2 phi)``:

    theta'   = 2 sigma k lam cos(phi)
    u . e0   = s - 2 m (D(phi) - D(phi0)) / lam
    u . e0p  = 2 sigma k (cos(phi0) - cos(phi)) / lam,          e0p = e0 rotated by +pi/2
    1/2 int_0^s B theta'^2 = 2 B m lam (G(phi) - G(phi0)),   G = F - D = int cos^2 / dn

with the incomplete integrals of :mod:`._elliptic` (no cancellation as ``m -> 0``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._elliptic import ellip_d, ellip_f, jacobi_amplitude
from ._results import Array


@dataclass(frozen=True)
class InflectionalElastica:
    """``theta(s) = a0 + 2 sigma arcsin(k sn(lam s + w0 | m))`` starting at ``origin``.

    ``m = 0`` is the straight rod along ``e0``.
    """

    m: float
    mc: float
    lam: float
    w0: float
    a0: float
    sigma: float
    B: float
    origin: tuple[float, float] = (0.0, 0.0)

    @property
    def k(self) -> float:
        return float(np.sqrt(self.m))

    @property
    def phi0(self) -> float:
        return float(jacobi_amplitude(self.w0, self.m, self.mc)) if self.m > 0 else 0.0

    def _phi(self, s: Array) -> Array:
        return jacobi_amplitude(self.lam * s + self.w0, self.m, self.mc)

    def angle(self, s: Array) -> Array:
        if self.m == 0.0:
            return np.full(len(s), self.a0)
        return self.a0 + 2.0 * self.sigma * np.arcsin(self.k * np.sin(self._phi(s)))

    def curvature(self, s: Array) -> Array:
        if self.m == 0.0:
            return np.zeros(len(s))
        return 2.0 * self.sigma * self.k * self.lam * np.cos(self._phi(s))

    def position(self, s: Array) -> Array:
        """``u(s)`` in the plane, shape (len(s), 2)."""
        e0 = np.array([np.cos(self.a0), np.sin(self.a0)])
        e0p = np.array([-e0[1], e0[0]])
        if self.m == 0.0:
            along, across = s, np.zeros(len(s))
        else:
            phi, phi0 = self._phi(s), self.phi0
            d0 = ellip_d(phi0, self.m, self.mc)
            along = s - 2.0 * self.m * (ellip_d(phi, self.m, self.mc) - d0) / self.lam
            across = 2.0 * self.sigma * self.k * (np.cos(phi0) - np.cos(phi)) / self.lam
        return np.asarray(self.origin) + np.outer(along, e0) + np.outer(across, e0p)

    def bending_energy(self, length: float) -> float:
        """``1/2 int_0^length B theta'^2 ds`` [J]."""
        if self.m == 0.0:
            return 0.0
        phi0 = self.phi0
        phi1 = float(jacobi_amplitude(self.lam * length + self.w0, self.m, self.mc))

        def g(p: float) -> float:
            return float(ellip_f(p, self.m, self.mc) - ellip_d(p, self.m, self.mc))

        return 2.0 * self.B * self.m * self.lam * (g(phi1) - g(phi0))

    def force(self) -> Array:
        """The constant internal force ``n = -B lam^2 e0`` [N], shape (2,)."""
        return -self.B * self.lam**2 * np.array([np.cos(self.a0), np.sin(self.a0)])
