"""The inflectional elastica in closed form (Love, *Treatise*, §263; the pendulum analogy).

Under a constant internal force ``n = -P e0``, ``e0 = (cos a0, sin a0)``, the tangent angle
obeys the pendulum equation ``B theta'' = -P sin(theta - a0)``. Its oscillating solutions
(through inflection points) are

    theta(s) = a0 + 2 sigma arcsin(k sn(w | m)),     w = lam s + w0,  lam = sqrt(P/B),

with ``m = k^2 < 1``, ``sigma = +-1``. With ``phi = am(w | m)``, ``dn = sqrt(1 - m sin^2 phi)``:

    theta    = a0 + 2 sigma atan2(k sin(phi), dn)
    theta'   = 2 sigma k lam cos(phi)
    u . e0   = (1 - 2 m) s + 2 m (G(phi) - G(phi0)) / lam        (int sn^2 dw = w - int cn^2 dw)
    u . e0p  = 2 sigma k (cos(phi0) - cos(phi)) / lam,          e0p = e0 rotated by +pi/2
    1/2 int_0^s B theta'^2 = 2 B m lam (G(phi) - G(phi0)),
    G(phi)   = int_0^phi cos^2 / dn = F - D  (m < 1/2)  or  (E - (1 - m) F) / m  (m >= 1/2).

Every expression is well conditioned in ``phi``: as ``m -> 1`` the pendulum lingers near
``phi = pi/2`` where ``F`` and ``D`` are steep (``dF/dphi = 1/dn``), so ``arcsin(k sn)``
and ``D`` would lose the digits; ``atan2``, ``cos`` and ``G`` (``dG/dphi = cos^2/dn``) do
not, and neither form of ``G`` cancels in its range of ``m``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._elliptic import ellip_d, ellip_e, ellip_f, jacobi_amplitude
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

    def _g(self, phi: Array | float) -> Array:
        m, mc = self.m, self.mc
        if m < 0.5:
            return ellip_f(phi, m, mc) - ellip_d(phi, m, mc)
        return (ellip_e(phi, m, mc) - mc * ellip_f(phi, m, mc)) / m

    def angle(self, s: Array) -> Array:
        if self.m == 0.0:
            return np.full(len(s), self.a0)
        phi = self._phi(s)
        dn = np.sqrt(np.cos(phi) ** 2 + self.mc * np.sin(phi) ** 2)
        return self.a0 + 2.0 * self.sigma * np.arctan2(self.k * np.sin(phi), dn)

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
            g = self._g(phi) - self._g(phi0)
            along = (1.0 - 2.0 * self.m) * s + 2.0 * self.m * g / self.lam
            across = 2.0 * self.sigma * self.k * (np.cos(phi0) - np.cos(phi)) / self.lam
        return np.asarray(self.origin) + np.outer(along, e0) + np.outer(across, e0p)

    def bending_energy(self, length: float) -> float:
        """``1/2 int_0^length B theta'^2 ds`` [J]."""
        if self.m == 0.0:
            return 0.0
        phi1 = float(jacobi_amplitude(self.lam * length + self.w0, self.m, self.mc))
        return 2.0 * self.B * self.m * self.lam * float(self._g(phi1) - self._g(self.phi0))

    def force(self) -> Array:
        """The constant internal force ``n = -B lam^2 e0`` [N], shape (2,)."""
        return -self.B * self.lam**2 * np.array([np.cos(self.a0), np.sin(self.a0)])
