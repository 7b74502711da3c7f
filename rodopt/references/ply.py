"""The two-strand ply of self-contact and the plectoneme's torque plateau, from the
Kirchhoff equations (no rodopt solver):

* :func:`uniform_ply` — two strands wound into a uniform ply in line contact, carrying
  an axial tension and moment: the strands' loads and contact force per length.
* :func:`plectoneme_plateau` — the force- and moment-free ply of a plectoneme coexisting
  with straight tails under tension: the plateau torque ``M_p(T, a, B)``.

They import nothing from rodopt outside ``rodopt.references``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from ._results import check_finite, check_positive

__all__ = ["PlectonemePlateau", "UniformPly", "plectoneme_plateau", "uniform_ply"]

PLY_SOURCE = ("Uniform two-strand ply and plectoneme plateau from the Kirchhoff equations of a helical strand "
              "with a radial contact line force (derived in rodopt.references.uniform_ply / plectoneme_plateau; "
              "set-up of Thompson, van der Heijden & Neukirch 2002, Proc. R. Soc. A 458, 959, the generalized "
              "ply, whose formulas were not available to check against)")


@dataclass(frozen=True)
class UniformPly:
    """Two identical isotropic strands wound into a uniform ply (see :func:`uniform_ply`).

    Per strand, in the strand's Frenet frame ``(t, N, b)``: internal force
    ``n = n_t t + n_b b`` and moment ``m = Bκ b + m_t t`` (constant components).

    Attributes
    ----------
    theta : float
        Superhelix angle between a strand's tangent and the ply's axis [rad], ``0 < θ < π/4``.
    radius : float
        ``a``: the strands' centrelines lie on the cylinder of radius ``a`` about the axis,
        at distance ``2a`` (in line contact for rods of radius ``a``) [m].
    B : float
        Bending stiffness [N m²].
    handedness : int
        +1 right-handed, −1 left-handed ply.
    tension, moment : float
        Total axial force [N] and total axial moment [N m] the pair carries across a
        section normal to the axis (both strands oriented along +axis).
    twisting_moment : float
        ``m_t = m·t`` of each strand [N m] (``C`` × the strand's twist rate).
    n_t, n_b : float
        Tangential and binormal components of each strand's internal force [N].
    contact_force : float
        ``p``: the force per unit arc length with which each strand pushes the other
        away (along the line of centres) [N/m]; ≥ 0 for a ply held by contact.
    curvature, torsion : float
        ``κ = sin²θ/a`` and the signed ``τ = ±sinθ cosθ/a`` of each strand [1/m].
    pitch : float
        Axial length of one turn of a strand, ``2π a cot θ`` [m].
    writhe_rate : float
        Writhe per unit length of rod in the ply (both strands counted), for the
        plectoneme's antiparallel strands: ``−handedness · sin 2θ/(4π a)`` [1/m].
    """

    theta: float
    radius: float
    B: float
    handedness: int
    tension: float
    moment: float
    twisting_moment: float
    n_t: float
    n_b: float
    contact_force: float
    curvature: float
    torsion: float
    pitch: float
    writhe_rate: float
    source: str = PLY_SOURCE


def uniform_ply(theta: float, radius: float, tension: float = 0.0, moment: float = 0.0,
                B: float = 1.0, handedness: int = -1) -> UniformPly:
    """The uniform two-strand ply carrying a total axial tension ``T`` and axial moment
    ``M``: the strands' internal forces, twisting moment and contact force.

    Derivation (checked numerically in tests/test_plectoneme_plateau.py by substituting
    the helix back into the Kirchhoff equations).  Strand 1 is the helix
    ``x = a e_r(ψ) + z e_z`` with tangent ``t = χ sinθ e_ψ + cosθ e_z`` (``χ`` the
    handedness), so ``κ = sin²θ/a``, ``τ = χ sinθ cosθ/a``, ``N = −e_r``; strand 2 is
    strand 1 turned by π about the axis, at distance ``2a`` at the same height (the
    closest point for ``θ < π/4``; beyond, the strands would touch elsewhere).  The
    contact force on strand 1 is ``p e_r = −p N`` per unit length (pushing the strands
    apart, perpendicular to ``t``, through the centreline: no distributed moment, so
    ``m·t = m_t`` is constant).  With ``m = Bκ b + m_t t``, ``m' = κ(m_t − Bτ) N`` and
    ``n = n_t t + n_N N + n_b b`` (constant components by the helical symmetry):

    * moment balance ``m' + t × n = 0``: ``n_N = 0``, ``n_b = κ (m_t − B τ)``;
    * force balance ``n' − p N = 0``, ``n' = (κ n_t − τ n_b) N``: ``p = κ n_t − τ n_b``;
    * the pair's axial force: ``T = 2 (n_t cosθ + χ n_b sinθ)`` (``b·e_z = χ sinθ``);
    * the pair's axial moment (contact forces are radial: no moment about the axis):
      ``M = 2 (Bκ χ sinθ + m_t cosθ + a (χ n_t sinθ − n_b cosθ))``.

    The last two are linear in ``(n_t, m_t)`` at given θ and are solved for them; ``p``
    follows.  (For the plectoneme, where the pair is force- and moment-free, see
    :func:`plectoneme_plateau`.)

    Parameters
    ----------
    theta : float
        Superhelix angle in ``(0, π/4)`` [rad].
    radius : float
        ``a`` > 0 [m] (rod radius; strands' centrelines at distance 2a).
    tension, moment : float
        ``T`` [N] and ``M`` [N m] of the pair.
    B : float
        Bending stiffness [N m²].
    handedness : {+1, −1}
        Of the ply.

    Raises
    ------
    ValueError
        For θ outside ``(0, π/4)``, a non-positive radius or B, or a handedness not ±1.
    """
    th, a, B = float(theta), check_positive("radius", radius), check_positive("B", B)
    if not (math.isfinite(th) and 0.0 < th < math.pi / 4):
        raise ValueError(f"theta must lie in (0, π/4) (strands touching at the same height), got {theta!r}")
    if handedness not in (1, -1):
        raise ValueError(f"handedness must be +1 or -1, got {handedness!r}")
    T, M = check_finite("tension", tension), check_finite("moment", moment)
    chi = handedness
    s, c = math.sin(th), math.cos(th)
    kap, tau = s * s / a, chi * s * c / a
    # unknowns (n_t, m_t); n_b = κ m_t − κ B τ
    A = np.array([[c, chi * s * kap], [a * chi * s, c - a * c * kap]])
    rhs = np.array([T / 2 + chi * s * kap * B * tau,
                    M / 2 - B * kap * chi * s - a * c * kap * B * tau])
    n_t, m_t = np.linalg.solve(A, rhs)
    n_b = kap * (m_t - B * tau)
    return UniformPly(theta=th, radius=a, B=B, handedness=chi, tension=T, moment=M,
                      twisting_moment=float(m_t), n_t=float(n_t), n_b=float(n_b),
                      contact_force=float(kap * n_t - tau * n_b), curvature=kap, torsion=tau,
                      pitch=2 * math.pi * a * c / s, writhe_rate=-chi * math.sin(2 * th) / (4 * math.pi * a))


@dataclass(frozen=True)
class PlectonemePlateau:
    """The torque plateau of a plectoneme under tension (see :func:`plectoneme_plateau`).

    Attributes
    ----------
    tension : float
        ``T`` of the tails [N].
    radius, B, C : float
        Rod radius [m], bending and twisting stiffness [N m²].
    theta : float
        Superhelix angle of the ply [rad].
    torque : float
        ``M_p``: the axial torque on the plateau [N m] (for positive turns; the ply is
        then left-handed).
    contact_force : float
        Contact force per unit arc length between the strands [N/m].
    shortening_per_turn : float
        Growth of the end shortening per turn added on the plateau,
        ``4π a / sin 2θ`` [m] (rod length moved from the tails into the ply per unit
        of writhe).
    twist_rate : float
        ``M_p / C`` [rad/m], the same in tails and ply.
    ply : UniformPly
        The ply's strand loads (``tension = moment = 0``).
    small_angle_theta, small_angle_torque : float
        Leading-order forms ``θ ≈ (2 T a²/3B)^¼``, ``M_p ≈ 2Bθ³/a``.
    """

    tension: float
    radius: float
    B: float
    C: float
    theta: float
    torque: float
    contact_force: float
    shortening_per_turn: float
    twist_rate: float
    ply: UniformPly
    small_angle_theta: float
    small_angle_torque: float
    source: str = PLY_SOURCE


def plectoneme_plateau(tension: float, radius: float, B: float = 1.0, C: float = 1.0) -> PlectonemePlateau:
    """The plectoneme's plateau: the torque ``M_p`` at which a uniform ply coexists with
    straight tails carrying the tension ``T`` (a rod of radius ``a``, frictionless
    self-contact, no other interaction).

    Derivation.  (1) *The ply.*  The ply ends in a free loop, so a cut through both
    strands leaves a body with no other load: the pair carries no force and no moment,
    ``T_ply = M_ply = 0`` in :func:`uniform_ply`.  Eliminating ``n_t = −χ n_b tanθ``:
    ``m_t = −2χ B sin³θ cosθ / (a cos 2θ)``, ``n_b = −χ B sin³θ cosθ / (a² cos 2θ)``,
    ``n_t = B sin⁴θ / (a² cos 2θ)``, ``p = B sin⁴θ / (a³ cos 2θ)``.  (2) *The tails*
    are straight along the applied axis with ``n = T e``, ``m = M e``; ``m·t`` is the same
    all along the rod (no distributed moment), so ``m_t = M`` and
    ``|M| a / B = sin²θ tan 2θ`` (left-handed ply for ``M > 0``).  (3) *The coexistence.*
    The contact forces are perpendicular to the tangent, so the Kirchhoff first
    integral ``H = |m_⊥|²/2B + m_t²/2C + n·t`` is the same in tails and ply:
    ``T = n_t + Bκ²/2``, i.e.

        T a² / B = sin⁴θ (2 + cos 2θ) / (2 cos 2θ),

    which fixes θ for given ``T`` (monotone on ``(0, π/4)``), and then ``M_p``.  The same
    condition is the energy balance of moving length from tails to ply at fixed ``T`` and
    ``M`` (the plateau's Maxwell condition): per unit length the tail's potential is
    ``−M²/2C − T``, the ply's ``Bκ²/2 − M²/2C − 2πM·sin 2θ/(4πa)`` (its writhe per length
    ``sin 2θ/4πa``, the end's rotation per length moved), equal exactly when the
    relation holds, and stationarity of the ply's potential in θ gives step (2)'s
    ``M(θ)``.  So ``M_p`` depends on ``T``, ``a`` and ``B`` only (not on ``C``); on the
    plateau the end shortening grows by ``4π a / sin 2θ`` per added turn.  Small θ:
    ``θ⁴ ≈ 2Ta²/3B`` and ``M_p ≈ 2Bθ³/a ∝ T^¾ B^¼ a^½``.

    Parameters
    ----------
    tension : float
        ``T`` > 0 [N].
    radius : float
        Rod radius ``a`` > 0 [m].
    B, C : float
        Bending and twisting stiffness [N m²].

    Returns
    -------
    PlectonemePlateau
    """
    T, a = check_positive("tension", tension), check_positive("radius", radius)
    B, C = check_positive("B", B), check_positive("C", C)
    g = T * a * a / B

    def f(th):
        s2 = math.sin(th) ** 2
        return s2 * s2 * (2.0 + math.cos(2 * th)) / (2.0 * math.cos(2 * th)) - g

    hi = math.pi / 4 * (1 - 1e-15)
    th = brentq(f, 0.0, hi, xtol=1e-15, rtol=1e-15)
    ply = uniform_ply(th, a, 0.0, 0.0, B, handedness=-1)
    th0 = (2.0 * g / 3.0) ** 0.25
    return PlectonemePlateau(tension=T, radius=a, B=B, C=C, theta=th, torque=ply.twisting_moment,
                             contact_force=ply.contact_force,
                             shortening_per_turn=4 * math.pi * a / math.sin(2 * th),
                             twist_rate=ply.twisting_moment / C, ply=ply,
                             small_angle_theta=th0, small_angle_torque=2 * B * th0**3 / a)
