"""The non-inflectional elastica in closed form (Love, *Treatise*, §263: the rotating pendulum).

Under a constant internal force ``n = -P e0`` the tangent angle obeys the pendulum equation
``B theta'' = -P sin(theta - a0)``; its solutions that turn monotonically (the pendulum
going over the top, no inflection point) are

    theta(s) = a0 + 2 phi(s),   phi = am(mu s + w0 | m),   mu = lam / sqrt(m),  lam = sqrt(P/B),

``0 < m < 1``. With ``dn = sqrt(1 - m sin^2 phi)``, ``du = dphi / dn``:

    theta'   = 2 mu dn(phi),
    u . e0   = (w - w0 - 2 (D(phi) - D(phi0))) / mu                 (cos 2 phi = 1 - 2 sn^2),
    u . e0p  = 2 (sin^2 phi / (1 + dn) - sin^2 phi0 / (1 + dn0)) / mu   (sn cn du = (1 - dn)/m),
    1/2 int_0^s B theta'^2 = 2 B mu (E(phi) - E(phi0)),

``w = mu s + w0``, ``e0p`` = ``e0`` rotated by +pi/2; no expression cancels as ``m -> 0``
(``D`` and ``sin^2/(1 + dn)`` replace ``(F - E)/m`` and ``(1 - dn)/m``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._elliptic import ellip_d, ellip_e, jacobi_amplitude
from ._results import Array


@dataclass(frozen=True)
class NonInflectionalElastica:
    """``theta(s) = a0 + 2 am(mu s + w0 | m)`` starting at ``origin``; ``P = B m mu^2``."""

    m: float
    mc: float
    mu: float
    w0: float
    a0: float
    B: float
    origin: tuple[float, float] = (0.0, 0.0)

    def _phi(self, s: Array) -> Array:
        return jacobi_amplitude(self.mu * np.asarray(s, dtype=float) + self.w0, self.m, self.mc)

    def _dn(self, phi: Array) -> Array:
        return np.sqrt(np.cos(phi) ** 2 + self.mc * np.sin(phi) ** 2)

    @property
    def phi0(self) -> float:
        return float(jacobi_amplitude(self.w0, self.m, self.mc))

    def angle(self, s: Array) -> Array:
        return self.a0 + 2.0 * self._phi(s)

    def curvature(self, s: Array) -> Array:
        return 2.0 * self.mu * self._dn(self._phi(s))

    def position(self, s: Array) -> Array:
        """``u(s)`` in the plane, shape (len(s), 2)."""
        s = np.asarray(s, dtype=float)
        e0 = np.array([np.cos(self.a0), np.sin(self.a0)])
        e0p = np.array([-e0[1], e0[0]])
        phi, phi0 = self._phi(s), self.phi0
        m, mc = self.m, self.mc
        along = (self.mu * s - 2.0 * (ellip_d(phi, m, mc) - ellip_d(phi0, m, mc))) / self.mu
        h = lambda p: np.sin(p) ** 2 / (1.0 + self._dn(p))  # noqa: E731
        across = 2.0 * (h(phi) - h(phi0)) / self.mu
        return np.asarray(self.origin) + np.outer(along, e0) + np.outer(across, e0p)

    def bending_energy(self, length: float) -> float:
        """``1/2 int_0^length B theta'^2 ds`` [J]."""
        phi1 = float(self._phi(np.array(length)))
        return 2.0 * self.B * self.mu * float(ellip_e(phi1, self.m, self.mc) - ellip_e(self.phi0, self.m, self.mc))

    def force(self) -> Array:
        """The constant internal force ``n = -B m mu^2 e0`` [N], shape (2,)."""
        return -self.B * self.m * self.mu**2 * np.array([np.cos(self.a0), np.sin(self.a0)])
