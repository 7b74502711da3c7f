"""Rods as they are made (issue 13): natural curvature and twist, anisotropic sections,
and the stability verdict of planar solutions against out-of-plane perturbations.

References: closed forms (a circular arc, a helix whose material frame is its Frenet
frame, the pure-moment arc of curvature κ̂ + M/B, lateral–torsional buckling of a
cantilever strip at 2·j₋₁/₄,₁·√(B C)/L²) and the paper's energy itself.  Tolerances are
stated where used; the method is second order in h = L/N.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq
from scipy.special import jv

import rodopt as R
from rodopt.nlp.build import RodNLP
from rodopt.nlp.parameters import scene_parameters
from rodopt.nlp.state import EdgeState
from rodopt.nlp.structure import structure_of


def _order(errors, Ns) -> float:
    return float(-np.polyfit(np.log(Ns), np.log(errors), 1)[0])


# --- the discrete energy ------------------------------------------------------------------

def test_natural_terms_vanish_exactly_for_a_straight_isotropic_rod():
    """With κ̂ = τ̂ = 0 and β = 1 the natural-shape and anisotropy terms add exactly
    nothing: the paper's Bend_i and Tor_i, to round-off, on a random framed polygon."""
    rng = np.random.default_rng(3)
    sc = R.Scene(R.Rod(), R.Clamp(), R.Clamp(position=(0.3, 0.4, 0.2), tangent=(0, 1, 0)))
    st = structure_of(sc, 12)
    plain = RodNLP(st, None)
    full = RodNLP(st.__class__(**{**st.__dict__, "natural": True, "anisotropic": True}), None)
    p0 = scene_parameters(sc, st)
    p1 = np.concatenate([p0, np.zeros(3 * 13)])
    # a random framed polygon: unit tangents within 0.5 rad of +x, unit directors ⟂ them
    t = np.array([1.0, 0.0, 0.0]) + 0.5 * rng.standard_normal((12, 3))
    t /= np.linalg.norm(t, axis=1)[:, None]
    d = rng.standard_normal((12, 3))
    d -= np.sum(d * t, axis=1)[:, None] * t
    d /= np.linalg.norm(d, axis=1)[:, None]
    x = plain.pack(EdgeState(dirs=t, d2=d, r=np.full(12, 1 / 12), x0=np.zeros(3), sigma=np.zeros(2)))
    a = plain.post_values(x, p0, np.zeros(plain.n_con))
    b = full.post_values(x, p1, np.zeros(full.n_con))
    assert b.bending == pytest.approx(a.bending, rel=1e-13, abs=1e-13)
    assert b.twist == pytest.approx(a.twist, rel=1e-13, abs=1e-13)


def test_straight_isotropic_scene_builds_todays_nlp():
    st = structure_of(R.Scene(R.Rod(), R.Clamp(), R.Free(force=(0, -2, 0))), 20)
    assert not st.natural and not st.anisotropic and st.model == "planar"


# --- natural shapes have zero energy and zero reactions -------------------------------------

def test_natural_arc_is_the_unloaded_shape():
    """A cantilever with natural curvature κ̂ and no load takes its natural arc: tip at
    (sin κ̂L, 1 − cos κ̂L)/κ̂, zero energy and zero reactions; the tip error is O(h²)."""
    k = 2.0
    exact = np.array([math.sin(k) / k, (1 - math.cos(k)) / k, 0.0])
    Ns, errs = (20, 40, 80), []
    for N in Ns:
        res = R.solve(R.Scene(R.Rod(natural_curvature=(k, 0.0)), R.Clamp(), R.Free()), N)
        assert res.success and res.stats.model == "planar"
        assert abs(res.energy) < 1e-10
        assert np.max(np.abs(res.reactions["start"].force)) < 1e-9
        assert np.max(np.abs(res.reactions["start"].moment)) < 1e-9
        errs.append(np.linalg.norm(res.tip - exact))
    assert _order(errs, Ns) == pytest.approx(2.0, abs=0.1)


def _helix(a: float, c: float, s: np.ndarray):
    """Helix of radius a and pitch 2πc about +z, arc length s: position and Frenet frame."""
    w = 1.0 / math.hypot(a, c)
    X = np.column_stack([a * np.cos(w * s), a * np.sin(w * s), c * w * s])
    t = np.column_stack([-a * w * np.sin(w * s), a * w * np.cos(w * s), np.full_like(s, c * w)])
    n = np.column_stack([-np.cos(w * s), -np.sin(w * s), np.zeros_like(s)])
    return X, t, n


def test_naturally_helical_rod_with_frenet_frame():
    """A rod whose natural shape is a helix with the material frame its Frenet frame
    (d2 = principal normal): κ̂ = (0, κ) since t' = κ3 d2, and the natural twist equals
    the helix's torsion.  Unloaded and clamped, it takes that helix: energy and reactions
    vanish to O(h²), the tip converges at second order."""
    a, c = 0.3, 0.1
    kappa, tau = a / (a * a + c * c), c / (a * a + c * c)
    X, t, n = _helix(a, c, np.array([0.0, 1.0]))
    rod = R.Rod(natural_curvature=(0.0, kappa), natural_twist=tau)
    clamp = R.Clamp(position=tuple(X[0]), tangent=tuple(t[0]), normal=tuple(n[0]))
    Ns, errs, energies = (16, 32, 64), [], []
    for N in Ns:
        res = R.solve(R.Scene(rod, clamp, R.Free()), N)
        assert res.success and res.stats.model == "framed"
        errs.append(np.linalg.norm(res.tip - X[1]))
        energies.append(res.energy)
        assert np.max(np.abs(res.reactions["start"].force)) < 1e-8
    assert _order(errs, Ns) == pytest.approx(2.0, abs=0.15)
    assert _order(np.abs(energies), Ns) == pytest.approx(2.0, abs=0.15)


def test_precurved_cantilever_under_end_moment_is_an_arc():
    """Pure end moment M on a rod of natural curvature κ̂: the arc of curvature κ̂ + M/B
    (closed form), second order."""
    k, M = 1.0, 1.5
    K = k + M
    exact = np.array([math.sin(K) / K, (1 - math.cos(K)) / K, 0.0])
    Ns, errs = (20, 40, 80), []
    for N in Ns:
        res = R.solve(R.Scene(R.Rod(natural_curvature=(k, 0.0)), R.Clamp(), R.Free(moment=M)), N)
        assert res.success
        errs.append(np.linalg.norm(res.tip - exact))
        # energy: ½ B (M/B)² L − M·θ_end, θ_end = K L
        assert res.energy == pytest.approx(0.5 * M * M - M * K, abs=5.0 / N**2)
    assert _order(errs, Ns) == pytest.approx(2.0, abs=0.1)


# --- anisotropic sections -------------------------------------------------------------------

def test_planar_anisotropic_rod_is_a_planar_rod_of_the_in_plane_stiffness():
    """Bent about d2 (normal +z) it is the isotropic rod of stiffness B2; bent about d3
    (normal in the plane, d3 = +z) the one of stiffness B3 — the same NLP, the same
    numbers."""
    load = R.Free(force=(0, -2, 0))
    about_d2 = R.solve(R.Scene(R.Rod(bending=(1.0, 50.0)), R.Clamp(), load), 30)
    about_d3 = R.solve(R.Scene(R.Rod(bending=(50.0, 1.0)), R.Clamp(normal=(0, 1, 0)), load), 30)
    iso = R.solve(R.Scene(R.Rod(), R.Clamp(), load), 30)
    for res in (about_d2, about_d3):
        assert res.stats.model == "planar"
        assert res.energy == pytest.approx(iso.energy, rel=1e-12)
        np.testing.assert_allclose(res.positions, iso.positions, atol=1e-12)


def _ltb_scene(P: float, ratio: float) -> R.Scene:
    """Cantilever strip, weak B2 = 1 out of the plane, stiff B3 = ratio in it, C = 1,
    tip load P in its stiff plane."""
    rod = R.Rod(bending=(1.0, ratio), twisting=1.0)
    return R.Scene(rod, R.Clamp(normal=(0, 1, 0)), R.Free(force=(0, -P, 0)))


def test_strip_loaded_in_its_stiff_plane_buckles_laterally():
    """The planar solution of a strip is called unstable past lateral–torsional buckling
    (it was called stable: only in-plane perturbations were tried).  Michell/Prandtl:
    P_cr = γ √(B2 C)/L² with γ = 2·j₋₁/₄,₁ = 4.0126 as B3/B2 → ∞."""
    gamma = 2.0 * brentq(lambda x: jv(-0.25, x), 1.5, 2.5)
    assert gamma == pytest.approx(4.0126, abs=1e-4)
    for P, verdict in ((0.97 * gamma, "stable"), (1.03 * gamma, "unstable")):
        res = R.solve(_ltb_scene(P, 1e6), 40)
        assert res.success and res.stats.model == "planar" and res.stability.verdict == verdict


def test_lateral_torsional_critical_load():
    """critical_parameter finds γ: the N = 40, 80 values extrapolated (second order) match
    4.0126… to 1e-4 (the finite ratio 1e6 shifts it by ~γ·1e-6)."""
    gamma = 2.0 * brentq(lambda x: jv(-0.25, x), 1.5, 2.5)
    c40 = R.critical_parameter(lambda P: _ltb_scene(P, 1e6), 3.5, 4.5, N=40)
    c80 = R.critical_parameter(lambda P: _ltb_scene(P, 1e6), 3.5, 4.5, N=80)
    assert abs(c80 - gamma) < abs(c40 - gamma)  # converging
    assert c80 + (c80 - c40) / 3.0 == pytest.approx(gamma, abs=1e-4)


def test_anisotropy_in_3d_is_framed_and_parametric():
    """Out of plane, B3/B2 is an NLP parameter: two ratios share one built NLP."""
    make = lambda b3: R.Scene(R.Rod(bending=(1.0, b3)), R.Clamp(), R.Free(force=(0, -1, 0.3)))  # noqa: E731
    a, b = R.solve(make(2.0), 20), R.solve(make(5.0), 20)
    assert a.success and b.success and a.stats.model == "framed" and b.stats.reused
    assert a.energy != pytest.approx(b.energy)


# --- twist under torque, and end moments in 3D -------------------------------------------

def test_straight_rod_under_torque_and_tension():
    """A straight rod between a clamp and a clamp sliding along its axis under tension T
    and a dead axial torque M: twist rate M/C, end rotation M L/C (exact at any N: the
    straight twisted rod is in the discrete space), energy −M²L/(2C) − T L, and the
    clamp exerts −M about the axis while the torque clamp's own reaction (what holds its
    tangent; the dead torque is a load, like a dead force along a slide) vanishes.
    Richardson gives the same."""
    M, T, C = 2.0, 1.0, 0.7
    sc = R.Scene(R.Rod(twisting=C), R.Clamp(),
                 R.Clamp(position=(1, 0, 0), slide=(1, 0, 0), force=(T, 0, 0), torque=M))
    for res in (R.solve(sc, 30), R.solve(sc, 30, richardson=2)):
        assert res.success and res.stats.model == "framed"
        assert res.energy == pytest.approx(-0.5 * M * M / C - T, rel=1e-9)
        np.testing.assert_allclose(res.reactions["start"].moment, [-M, 0, 0], atol=1e-8)
        np.testing.assert_allclose(res.reactions["end"].moment, [0, 0, 0], atol=1e-8)
    spin = res.solution.nlp.unpack(res.solution.x, res.solution.p).spin
    assert spin[1] == pytest.approx(M / C, rel=1e-9)


def test_torque_rotation_is_tracked_past_half_a_turn():
    """Three turns of end rotation under torque are three turns, not their value mod 2π
    (a tension of 300 B/L² keeps the straight rod stable: Greenhill needs M²/4B² − T/B > 4π²)."""
    C, turns = 1.0, 3.0
    M = 2 * math.pi * turns * C
    sc = R.Scene(R.Rod(twisting=C), R.Clamp(),
                 R.Clamp(position=(1, 0, 0), slide=(1, 0, 0), force=(300.0, 0, 0), torque=M))
    res = R.solve(sc, 60)
    assert res.success
    spin = res.solution.nlp.unpack(res.solution.x, res.solution.p).spin[1]
    assert spin == pytest.approx(2 * math.pi * turns, rel=1e-9)
    assert res.twist_energy == pytest.approx(0.5 * C * (2 * math.pi * turns) ** 2, rel=1e-9)


def test_dead_moment_of_fixed_direction_is_refused_with_the_reason():
    with pytest.raises(ValueError, match=r"not conservative .* Clamp\(\.\.\., torque=M\)"):
        R.Free(moment=(0.0, 1.0, 0.0))


# --- seek a stable equilibrium ---------------------------------------------------------------

@pytest.mark.parametrize("alpha_deg,ratio", [(20, 1.01540), (60, 1.15172), (120, 1.88480), (160, 4.03009)])
def test_seek_stable_finds_the_buckled_column(alpha_deg, ratio):
    """Cantilever column under a dead axial load P/P_cr = (2K(k)/π)², k = sin(α/2): the
    straight start converges to the straight, unstable equilibrium; seek='stable' steps
    along the negative mode to the elastica with tip angle α (Euler; Timoshenko & Gere):
    tip at L(2E/K − 1, ±2k/K).  prefer=+y picks the branch bending towards +y.  The tip
    error is O(h²): below 3e-4 L at N = 100 (measured constant ~2, with margin)."""
    from rodopt.references._elliptic import complete_e, complete_k
    a = math.radians(alpha_deg)
    k = math.sin(a / 2)
    K, E = complete_k(k * k), complete_e(k * k)
    assert (2 * K / math.pi) ** 2 == pytest.approx(ratio, abs=1e-5)
    P = math.pi**2 / 4 * (2 * K / math.pi) ** 2
    sc = R.Scene(R.Rod(), R.Clamp(), R.Free(force=(-P, 0, 0)))
    assert R.solve(sc, 100).stability.verdict == "unstable"
    res = R.solve(sc, 100, seek="stable", prefer=(0, 1, 0))
    assert res.success and res.stability.verdict == "stable"
    steps = res.stats.extra["seek"]["steps"]
    assert steps and steps[0]["eigenvalue"] < 0 and steps[-1]["to_energy"] < steps[0]["from_energy"]
    np.testing.assert_allclose(res.tip, [2 * E / K - 1, 2 * k / K, 0], atol=3e-4)
    mirror = R.solve(sc, 100, seek="stable", prefer=(0, -1, 0))
    assert mirror.tip[1] == pytest.approx(-res.tip[1], rel=1e-6)


def test_seek_validation():
    sc = R.Scene(R.Rod(), R.Clamp(), R.Free(force=(0, -1, 0)))
    with pytest.raises(ValueError, match=r"seek must be one of 'stable'"):
        R.solve(sc, 10, seek="lowest")
    with pytest.raises(ValueError, match=r"prefer is used only with seek='stable'"):
        R.solve(sc, 10, prefer=(0, 1, 0))
    res = R.solve(sc, 10, seek="stable")  # already stable: no step
    assert res.stats.extra["seek"]["steps"] == []


@pytest.mark.parametrize("T", [0.0, 6.0, -5.0])
def test_torque_controlled_greenhill_threshold(T):
    """The straight rod under torque control loses stability at the critical torque of
    the clamped–guided rod (rodopt.references.critical_torque: 2(cos p − cos σ) = t sin p/p,
    σ = ML/2B, t = TL²/B; Greenhill's 8.9868 at T = 0): stable at 0.97 M_c, unstable at
    1.03 M_c (the straight start is the exact discrete equilibrium, so no iteration is
    needed and the verdict is that of the straight branch)."""
    import rodopt.references as ref
    Mc = ref.critical_torque(T, 1.0, 1.0)
    if T == 0.0:
        assert Mc == pytest.approx(8.98681891581813, rel=1e-9)
    for f, verdict in ((0.97, "stable"), (1.03, "unstable")):
        sc = R.Scene(R.Rod(), R.Clamp(), R.Clamp(position=(1, 0, 0), slide=(1, 0, 0), force=(T, 0, 0), torque=f * Mc))
        res = R.solve(sc, 80)
        assert res.success and res.stability.verdict == verdict


def test_rectangular_section():
    """Saint-Venant's torsion constant of a rectangle: 0.1406 a⁴ for a square (Timoshenko
    & Goodier's table, 4 digits), and b c³ (1/3 − 0.210083 c/b) for a thin strip (the
    series with tanh → 1: (64/π⁵)(1 − 2⁻⁵) ζ(5) = 0.210083); bending stiffnesses about the
    width and thickness directions."""
    E, nu = 2.0, 0.0  # G = 1: twisting = J
    sq = R.Rod.rectangular(1.0, 1.0, 1.0, E, nu)
    assert sq.twisting == pytest.approx(0.1406, abs=5e-5) and sq.isotropic
    strip = R.Rod.rectangular(1.0, 200.0, 1.0, E, nu)
    assert strip.twisting == pytest.approx(200.0 * (1 / 3 - 0.210083 / 200.0), rel=1e-6)
    assert strip.B2 == pytest.approx(E * 200.0 / 12.0) and strip.B3 == pytest.approx(E * 200.0**3 / 12.0)
    with pytest.raises(ValueError, match=r"thickness must be > 0"):
        R.Rod.rectangular(1.0, 1.0, 0.0, E)


def test_natural_curvature_varying_along_the_rod():
    """κ̂(s) = 3s (a clothoid rest shape) under a tip load: the reference is solve_bvp on
    θ' = κ̂(s) + m/B (rodopt.references.precurved_cantilever with the same callable);
    the tip converges at second order."""
    import rodopt.references as ref
    kappa = lambda s: 3.0 * np.asarray(s)  # noqa: E731
    exact = ref.precurved_cantilever(kappa, 2.0).tip
    rod = R.Rod(natural_curvature=lambda s: np.column_stack([kappa(s), np.zeros_like(s)]))
    Ns, errs = (20, 40, 80), []
    for N in Ns:
        res = R.solve(R.Scene(rod, R.Clamp(), R.Free(force=(0, -2, 0))), N)
        assert res.success and res.stats.model == "planar"
        errs.append(np.linalg.norm(res.tip - exact))
    assert _order(errs, Ns) == pytest.approx(2.0, abs=0.15)
