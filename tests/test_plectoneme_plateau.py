"""The plectoneme's torque plateau (issue 14): the uniform ply and its coexistence with
straight tails, ``rodopt.references.uniform_ply`` / ``plectoneme_plateau``.

The reference is checked here in its own terms, independently of its formulas:

- the helix of each strand, with the reference's internal force and twisting moment,
  is substituted back into the Kirchhoff equations ``n' + f = 0``, ``m' + t × n = 0``
  (the moment taken from the geometry, ``m = B t × t' + m_t t``; derivatives by central
  differences of the explicit helix), with ``f`` the contact force along the line of
  centres to the other strand;
- the pair's axial force and moment, summed over the two strands at one height, are
  the ``T`` and ``M`` asked for (zero for the plectoneme), the transverse parts cancel;
- the strands' closest approach is ``2a`` at the same height for ``θ < π/4`` (brute
  force), and not beyond;
- the plateau: the Kirchhoff first integral ``H = |m_⊥|²/2B + m_t²/2C + n·t`` of the
  ply equals the tail's ``T + M²/2C``; the ply's potential per length (with the writhe
  per length ``sin 2θ/4πa``) equals the tail's and is stationary in θ at ``M_p``.

What the solver does with the scene (a rod under tension twisted into self-contact) is
in ``benchmarks/plectoneme_plateau.py`` and ``results/plectoneme-plateau.md``.
"""
from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

import rodopt as R
from rodopt.analysis.continuation import linking
from rodopt.nlp.assemble import FEASIBILITY_TOL
from rodopt.nlp.ipopt import CONTACT_WARM_START
from rodopt.references import plectoneme_plateau, uniform_ply


def _strand(ply, s: np.ndarray, turn: float = 0.0) -> np.ndarray:
    """Positions (len(s), 3) of a strand at arc lengths s, turned by ``turn`` about e_z."""
    a, th, chi = ply.radius, ply.theta, ply.handedness
    psi = turn + chi * s * math.sin(th) / a
    return np.column_stack([a * np.cos(psi), a * np.sin(psi), s * math.cos(th)])


def _derivatives(f, s: np.ndarray, h: float):
    return (f(s + h) - f(s - h)) / (2 * h), (f(s + h) - 2 * f(s) + f(s - h)) / h**2


@pytest.mark.parametrize("theta,T,M,chi", [(0.3, 0.0, 0.0, -1), (0.6, 0.0, 0.0, 1),
                                            (0.45, 3.0, -2.0, 1), (0.2, -1.5, 0.7, -1)])
def test_the_ply_strand_solves_the_kirchhoff_equations(theta, T, M, chi):
    a, B = 0.05, 1.3
    ply = uniform_ply(theta, a, T, M, B, handedness=chi)
    s = np.linspace(0.0, 2.0, 41)
    h = 1e-4
    x = _strand(ply, s)
    d1, d2 = _derivatives(lambda u: _strand(ply, u), s, h)
    t = d1 / np.linalg.norm(d1, axis=1)[:, None]

    def loads(u):
        """n(u), m(u) (len(u), 3) from the geometry and the reference's n_t, n_b, m_t."""
        v1, v2 = _derivatives(lambda w: _strand(ply, w), u, h)
        tt = v1 / np.linalg.norm(v1, axis=1)[:, None]
        kb = np.cross(tt, v2)  # κ b = t × t'
        kap = np.linalg.norm(kb, axis=1)[:, None]
        n = ply.n_t * tt + ply.n_b * kb / kap
        m = B * kb + ply.twisting_moment * tt
        return n, m

    n, m = loads(s)
    dn = (loads(s + 1e-3)[0] - loads(s - 1e-3)[0]) / 2e-3
    dm = (loads(s + 1e-3)[1] - loads(s - 1e-3)[1]) / 2e-3
    # the other strand at the same height: the line of centres is radial, length 2a
    other = _strand(ply, s, math.pi)
    u = (x - other) / np.linalg.norm(x - other, axis=1)[:, None]
    f = ply.contact_force * u
    scale = max(abs(ply.n_t), abs(ply.n_b), ply.contact_force * a, 1.0)
    # central differences of step 1e-3 on a helix of curvature ≤ 1/a = 20: error ~1e-5 relative
    np.testing.assert_allclose(dn + f, 0.0, atol=1e-4 * scale / a)
    np.testing.assert_allclose(dm + np.cross(t, n), 0.0, atol=1e-4 * scale)
    np.testing.assert_allclose(np.linalg.norm(d2, axis=1), math.sin(theta) ** 2 / a, rtol=1e-6)


@pytest.mark.parametrize("theta,T,M,chi", [(0.3, 0.0, 0.0, -1), (0.45, 3.0, -2.0, 1), (0.2, -1.5, 0.7, -1)])
def test_the_pair_carries_the_tension_and_moment_asked_for(theta, T, M, chi):
    a, B = 0.05, 1.3
    ply = uniform_ply(theta, a, T, M, B, handedness=chi)
    s = np.array([0.37])
    total_n, total_m = np.zeros(3), np.zeros(3)
    for turn in (0.0, math.pi):  # both strands oriented along +e_z, at the same height
        x = _strand(ply, s, turn)[0]
        v1 = (_strand(ply, s + 1e-5, turn) - _strand(ply, s - 1e-5, turn))[0] / 2e-5
        v2 = (_strand(ply, s + 1e-4, turn) - 2 * _strand(ply, s, turn) + _strand(ply, s - 1e-4, turn))[0] / 1e-8
        tt = v1 / np.linalg.norm(v1)
        kb = np.cross(tt, v2)
        n = ply.n_t * tt + ply.n_b * kb / np.linalg.norm(kb)
        total_n += n
        total_m += B * kb + ply.twisting_moment * tt + np.cross(x, n)
    np.testing.assert_allclose(total_n, [0.0, 0.0, T], atol=1e-5 * max(1.0, abs(T)))
    np.testing.assert_allclose(total_m, [0.0, 0.0, M], atol=1e-5 * max(1.0, abs(M)))


def test_the_strands_touch_at_the_same_height_only_below_45_degrees():
    a = 0.05
    for theta, touching in [(0.3, True), (0.7, True), (0.9, False)]:
        chi = -1
        pitch_rate = a / math.tan(theta)  # dz/dψ
        dpsi = np.linspace(-3 * math.pi, 3 * math.pi, 200001)
        # strand 1 at ψ = 0 against strand 2 at ψ + π + δ: squared distance over a²
        d2 = 2 + 2 * np.cos(dpsi) + (pitch_rate / a) ** 2 * dpsi**2
        closest = a * math.sqrt(d2.min())
        if touching:
            assert closest == pytest.approx(2 * a, rel=1e-12)
            uniform_ply(theta, a, handedness=chi)
        else:
            assert closest < 2 * a * (1 - 1e-3)
            with pytest.raises(ValueError, match="theta"):
                uniform_ply(theta, a, handedness=chi)


@pytest.mark.parametrize("T,a,C", [(100.0, 0.01, 1.0), (30.0, 0.02, 1 / 1.3), (2.0, 0.1, 0.5)])
def test_the_plateau_balances_ply_and_tails(T, a, C):
    B = 1.0
    p = plectoneme_plateau(T, a, B, C)
    ply = p.ply
    assert 0 < p.theta < math.pi / 4 and p.torque > 0 and p.contact_force > 0
    assert ply.tension == 0.0 and ply.moment == 0.0
    assert p.torque == pytest.approx(ply.twisting_moment, rel=1e-14)  # m·t is uniform along the rod
    assert p.torque * a / B == pytest.approx(math.sin(p.theta) ** 2 * math.tan(2 * p.theta), rel=1e-12)
    # first integral H: (B κ)²/2B + m_t²/2C + n_t in the ply, T + M²/2C in the tail
    M = p.torque
    H_ply = 0.5 * B * ply.curvature**2 + M**2 / (2 * C) + ply.n_t
    assert H_ply == pytest.approx(T + M**2 / (2 * C), rel=1e-12)

    # Maxwell: potential per unit length of rod, ply against tail, at the torque M
    def g_ply(th):
        return 0.5 * B * math.sin(th) ** 4 / a**2 - M**2 / (2 * C) - M * math.sin(2 * th) / (2 * a)

    assert g_ply(p.theta) == pytest.approx(-M**2 / (2 * C) - T, rel=1e-12)
    d = 1e-6
    slope = (g_ply(p.theta + d) - g_ply(p.theta - d)) / (2 * d)
    assert abs(slope) < 1e-7 * (M / a)  # stationary in θ: the ply's θ is the equilibrium one
    assert p.shortening_per_turn == pytest.approx(4 * math.pi * a / math.sin(2 * p.theta), rel=1e-14)
    # small-angle forms: relative error O(θ²)
    assert abs(p.small_angle_theta / p.theta - 1) < p.theta**2
    assert abs(p.small_angle_torque / p.torque - 1) < 3 * p.theta**2


def test_plateau_torque_does_not_depend_on_C_and_grows_with_tension():
    a = 0.01
    assert plectoneme_plateau(50.0, a, 1.0, 1.0).torque == plectoneme_plateau(50.0, a, 1.0, 0.3).torque
    Ms = [plectoneme_plateau(T, a).torque for T in (10.0, 30.0, 100.0)]
    assert Ms[0] < Ms[1] < Ms[2]


@pytest.mark.parametrize("kwargs,match", [
    (dict(tension=-1.0, radius=0.01), "tension"),
    (dict(tension=10.0, radius=0.0), "radius"),
    (dict(tension=10.0, radius=0.01, B=-1.0), "B"),
    (dict(tension=10.0, radius=0.01, C=float("nan")), "C"),
])
def test_bad_plateau_input_names_the_field(kwargs, match):
    with pytest.raises(ValueError, match=match):
        plectoneme_plateau(**kwargs)


def test_bad_ply_input_names_the_field():
    with pytest.raises(ValueError, match="handedness"):
        uniform_ply(0.3, 0.01, handedness=0)
    with pytest.raises(ValueError, match="tension"):
        uniform_ply(0.3, 0.01, tension=float("inf"))
    with pytest.raises(ValueError, match="radius"):
        uniform_ply(0.3, -0.01)


# --- the scene: a plectoneme under tension, twisted (rotation control) ----------------

def _benchmark():
    """``benchmarks/plectoneme_plateau.py`` (the start and the scenes), loaded by path:
    the benchmarks are scripts, not a package."""
    path = Path(__file__).resolve().parents[1] / "benchmarks" / "plectoneme_plateau.py"
    spec = importlib.util.spec_from_file_location("plectoneme_plateau_benchmark", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


N_FAST = 100          # h = a: the coarsest mesh self-contact accepts
PHI_DOWN = (1.0, 0.5)  # turns from the relaxed plectoneme down (Φ = 3 → 2.5)


@pytest.fixture(scope="module")
def plectoneme():
    bm = _benchmark()
    res, twisted, whole, homotopy, lk0 = bm.relaxed_plectoneme(N_FAST, steps=20)
    values = np.round(np.arange(PHI_DOWN[0], PHI_DOWN[1] - 1e-9, -0.1), 10)
    br = R.continuation(twisted, values, N_FAST, initial=res, stability=False, ipopt=dict(CONTACT_WARM_START))
    return bm, res, whole, lk0, br


def test_the_relaxed_start_is_a_plectoneme_with_a_line_of_contact(plectoneme):
    bm, res, whole, lk0, br = plectoneme
    assert res.success and whole == 2
    # twist + writhe kept through the relaxation: a strand passing through another
    # changes it by 2 (the open tails move it by the writhe of their ends, < 0.05)
    assert abs(linking(res) - lk0) < 0.1
    assert int(np.sum(res.contact.pair_forces > 1e-6)) >= 10  # a line, not a point (1–3 pairs)
    X, a = res.positions, bm.RADIUS
    band = int(math.ceil((math.pi * a + 1.0 / N_FAST) * N_FAST))
    closest = min(float(np.min(np.linalg.norm(X[i + band:] - X[i], axis=1))) for i in range(len(X) - band))
    assert closest >= 2 * a - FEASIBILITY_TOL  # no penetration, all pairs (brute force)
    assert np.all(res.contact.pair_forces >= -1e-8)
    # the slide carries nothing along x (the dead tension alone acts there), so the start
    # clamp holds −T: the tension goes through the plectoneme (contact forces are internal)
    assert abs(res.reactions["end"].force[0]) < 1e-6 * bm.TENSION
    assert res.reactions["start"].force[0] == pytest.approx(-bm.TENSION, rel=1e-6)


def test_the_clamp_torque_sits_on_the_plateau_of_the_uniform_ply(plectoneme):
    """Φ from 3 down to 2.5 turns (the ply shortening, the tails growing): the torque
    rises by less than 0.15 of what the straight twisted rod's would (2πC/L per turn)
    and stays near the reference's M_p = 4.863 B/L.

    Tolerances.  The mesh: node–node contact at h = a lets the strands come up to
    1 − √(1 − h²/16a²) = 3.2 % closer than 2a where a node faces an edge's midpoint
    (M_p ∝ a^½: up to −1.6 %; N = 200 measured +1 to +3 % over N = 100).  The finite rod:
    the ply is one to two strand turns between the end loop and the junctions, and the
    tails (0.1–0.2 L each) are not long against √(B/T) = 0.1 L; in
    benchmarks/plectoneme_plateau.py at N = 200 the torque is +2.4 % to +4.9 % above M_p
    for Φ ≤ 2.8 and rises to +6.4 % at Φ = 3 as the tails shorten.  So: within 6 % for
    Φ ≤ 2.8, within 10 % up to Φ = 3."""
    bm, res, whole, lk0, br = plectoneme
    assert br.complete, br.message
    ref = plectoneme_plateau(bm.TENSION, bm.RADIUS, 1.0, bm.TWISTING)
    M = np.array([r.reactions["end"].moment[0] for r in br.results])
    phi = br.parameter + whole
    assert np.all(np.abs(M / ref.torque - 1) < 0.10), M / ref.torque
    long_tails = phi <= 2.8 + 1e-9
    assert long_tails.sum() >= 4 and np.all(np.abs(M[long_tails] / ref.torque - 1) < 0.06), M / ref.torque
    slope = abs(np.polyfit(phi, M, 1)[0])
    assert slope < 0.15 * 2 * math.pi * bm.TWISTING, slope
    # and the branch is the ply's: its end shortens as Φ grows (rod moved into the ply)
    x = np.array([r.positions[-1, 0] for r in br.results])
    assert np.all(np.diff(x) > 0)  # Φ decreasing: the end moves out


LONG_T = 400.0  # L = 20 √(B/T): each tail stays ≥ 3 √(B/T) on Φ = 4 … 5.5


def test_on_a_rod_long_against_sqrt_b_over_t_the_torque_is_flat_on_the_plateau():
    """T = 400 B/L² (L = 20 √(B/T)), a = 0.01 L, N = 100 (h = a), the plectoneme relaxed
    from a start of two turns and twisted from Φ = 4 to 5.5: each added turn goes into
    uniform ply (results/plectoneme-plateau-long.md).

    Tolerances.  The torque: the node–node contact gap at h = a (strands up to 3.2 %
    closer than 2a, M_p ∝ a^½: up to −1.7 %) and the sawtooth of pairs engaging (≈ 1.3 %
    peak to peak), measured together as the N → 2N change of the median, 1.1–2.4 %, with
    ≤ 0.6 % left at N = 200 (h² extrapolation of the medians: 1.002 M_p): within 4 %.
    The slope: the straight rod's is 2πC/L per turn, the sawtooth can tilt a fit by ≈ 0.02
    of it: below 0.03.  The end shortening per turn: 0.96–0.99 of the infinite ply's
    4πa/sin 2θ measured at h = a … a/2 (the contact gap shortens the ply's pitch): within
    10 %."""
    bm = _benchmark()
    res, twisted, whole, homotopy, lk0 = bm.relaxed_plectoneme(N_FAST, T=LONG_T, steps=20, start_turns=2.0)
    values = np.round(np.arange(2.0, 3.5 + 1e-9, 0.1), 10)
    br = R.continuation(twisted, values, N_FAST, initial=res, stability=False, ipopt=dict(CONTACT_WARM_START))
    assert br.complete, br.message
    phi = br.parameter + whole
    assert phi[0] == pytest.approx(4.0)
    lk = np.array([linking(r) for r in br.results])
    assert np.all(np.abs(np.diff(lk - phi)) < 0.05)  # one topology: a passage jumps it by 2
    ref = plectoneme_plateau(LONG_T, bm.RADIUS, 1.0, bm.TWISTING)
    M = np.array([r.reactions["end"].moment[0] for r in br.results])
    assert np.all(np.abs(M / ref.torque - 1) < 0.04), M / ref.torque
    assert abs(np.polyfit(phi, M, 1)[0]) < 0.03 * 2 * math.pi * bm.TWISTING
    x = np.array([r.positions[-1, 0] for r in br.results])
    assert -np.polyfit(phi, x, 1)[0] == pytest.approx(ref.shortening_per_turn, rel=0.10)
    pairs = [int(np.sum(r.contact.pair_forces > 1e-6)) for r in br.results]
    assert pairs[0] >= 8 and pairs[-1] > pairs[0]  # a line of contact that grows with the ply
