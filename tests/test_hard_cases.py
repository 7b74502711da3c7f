"""Hard cases: near-180° turns, bifurcations, high twist, extreme stiffness ratios,
extreme resolutions and unit scales, poor starts, and loads along a sliding support (issue 5).

Grouping: every test here runs IPOPT on a difficult scene, grouped by the kind of
difficulty.  Input that is rejected with a ValueError before IPOPT runs is tested in
test_errors.py, and the status mapping in test_statuses.py.

Every solve must either converge to a feasible, finite point or say clearly that it did
not; where a reference exists the error is asserted against it with a tolerance tied to
the order of the method (node clamp: O(h²)).  Gaps found here that needed a change in
``rodopt/`` were ``xfail(strict=True)`` until fixed; they now guard the fixes.  Bounds on
IPOPT iteration counts are 2× today's count (stated at each), so that a new IPOPT release
does not fail them without a bug.
"""
import functools
import math
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from helpers import TIP_ALPHA2, second_order_cap

import rodopt as R
from rodopt import references as ref
from rodopt.nlp.assemble import FEASIBILITY_TOL

ROD = R.Rod(length=1.0, bending=1.0, twisting=1.0)
PROBLEMS = Path(__file__).resolve().parent.parent / "problems"
#: rodopt's failure statuses (all but converged)
FAILURES = set(R.STATUSES) - {"converged"}


def assert_feasible(res, L=1.0):
    """Independent check of a successful result: finite, equal edges L/N, unit frames."""
    assert res.success
    X = res.positions
    assert np.all(np.isfinite(X)) and np.isfinite(res.energy)
    edges = np.linalg.norm(np.diff(X, axis=0), axis=1)
    # the unit-tangent rows are |t|² − 1 = 0 to FEASIBILITY_TOL: |r − h| ≤ h·tol/2 < L·tol
    assert np.allclose(edges, L / res.N, rtol=0, atol=FEASIBILITY_TOL * L)
    F = res.frames
    assert np.allclose(np.einsum("nij,nik->njk", F, F), np.eye(3), rtol=0, atol=2 * FEASIBILITY_TOL)


@functools.lru_cache(maxsize=None)
def elastica(end, end_angle):
    """Planar clamped–clamped elastica from solve_bvp (tol 1e-10), origin along +x."""
    return ref.planar_elastica(end, end_angle)


def stadium(gap, L=1.0):
    """A C¹ U-turn guess meeting both clamps: straight, semicircle of diameter gap, straight."""
    a, rr = (L - math.pi * gap / 2) / 2, gap / 2

    def curve(s):
        s = np.asarray(s, dtype=float)
        ph = np.clip((s - a) / rr, 0.0, math.pi)
        x = np.where(s <= a, s, np.where(ph < math.pi, a + rr * np.sin(ph), a - (s - a - math.pi * rr)))
        y = np.where(s <= a, 0.0, rr - rr * np.cos(ph))
        return np.column_stack([x, y, np.zeros_like(s)])
    return curve


# --- near-180° turns ---------------------------------------------------------------

@pytest.mark.parametrize("variant,cap", [("sin", 1e-4), ("tan", 2e-4)])
def test_u_turn_opposite_clamps(variant, cap):
    """Clamp at 0 along +x, clamp at (0, 0.3) along −x: the tangent turns by π."""
    sc = R.Scene(ROD, R.Clamp(), R.Clamp(position=(0, 0.3, 0), tangent=(-1, 0, 0)))
    res = R.solve(sc, N=100, variant=variant)
    assert_feasible(res)
    assert res.stability.verdict == "stable"
    assert res.tangent_angles[-1] - res.tangent_angles[0] == pytest.approx(math.pi, abs=0.05)  # ±h·turn
    c = R.compare(res, elastica((0.0, 0.3), math.pi))
    # measured 3.4e-5 (sin) / 5.9e-5 (tan) at N = 100, i.e. 0.34/N², 0.59/N² (second order)
    assert c.shape_error < cap
    assert c.energy_relative < 1e-3  # measured 5.1e-4 / 3.7e-4: O(h²) node-clamp energy


def test_u_turn_nearly_closed():
    """Gap 1e-4 between opposite clamps.  The default arc starts 90° off both clamp
    tangents; at N = 100 (sin²) it lands on a U that winds the other way (tangent turn
    −3π, energy ≈ 48 B/L, self-crossing) — a legitimate in-plane minimum of the discrete
    problem — but whatever it finds must be feasible and finite.  The
    stadium guess (straight–semicircle–straight) reaches the minimal U."""
    gap = 1e-4
    sc = R.Scene(ROD, R.Clamp(), R.Clamp(position=(0, gap, 0), tangent=(-1, 0, 0)))
    for variant in ("sin", "tan"):
        res = R.solve(sc, N=100, variant=variant)
        assert_feasible(res)
        assert res.stability.verdict in ("stable", "unstable", "degenerate")
    res = R.solve(sc, N=100, initial=stadium(gap))
    assert_feasible(res)
    c = R.compare(res, elastica((0.0, gap), math.pi))
    assert c.shape_error < 2e-4  # measured 1.0e-4 = 1.0/N² at N = 100 (tighter U, larger constant)
    assert c.energy_relative < 2e-3  # measured 1.0e-3


@pytest.mark.parametrize("N", [7, 8, 9, 10])
def test_end_moment_ring_small_N(N):
    """M = 2πB/L rolls a cantilever into a ring.  The discrete equilibrium is known in
    closed form: the half cells give sin θ₁ = Mh/2B, every interior node sin ψ = Mh/B."""
    M, h = 2 * math.pi, 1.0 / N
    res = R.solve(R.Scene(ROD, R.Clamp(), R.Free(moment=M)), N=N)
    assert_feasible(res)
    th = math.asin(M * h / 2) + np.arange(N) * math.asin(M * h)
    X = np.vstack([[0, 0], np.cumsum(h * np.column_stack([np.cos(th), np.sin(th)]), axis=0)])
    assert np.allclose(res.positions[:, :2], X, rtol=0, atol=1e-9)  # IPOPT tol 1e-10
    # against the continuum ring (tip at the origin): second order, measured |tip| =
    # 0.186, 0.130, 0.097, 0.076 for N = 7..10, i.e. 9.1/N² → 7.6/N²
    assert np.linalg.norm(res.tip) < 10.0 / N**2


def _cubic_root(c):
    """The real root u of u + u³ = c (monotone, so unique)."""
    return float(np.real(next(r for r in np.roots([1.0, 0.0, 1.0, -c]) if abs(r.imag) < 1e-12)))


@pytest.mark.parametrize("N", [4, 5, 6])
def test_end_moment_beyond_discrete_resistance(N):
    """M = 2πB/L at N < 2π.  With sin² bending a node resists at most B/h (the node energy
    (B/h)(1 − cos ψ) has slope (B/h) sin ψ ≤ B/h), so for M h/B > 1 the discrete energy
    has no critical point (θ_end → ∞): ``solve`` says so with a ValueError before IPOPT.
    With tan² bending (unbounded) the equilibrium exists and is known in closed form:
    the node energy (2B/h) tan²(ψ/2) has slope (2B/h)(u + u³), u = tan(ψ/2), so every
    interior turn solves u + u³ = Mh/2B and the clamp's half cell (4B/h) tan²(θ₁/2)
    solves u + u³ = Mh/4B; each angle variable is convex, so it is stable."""
    M, h = 2 * math.pi, 1.0 / N
    sc = R.Scene(ROD, R.Clamp(), R.Free(moment=M))
    with pytest.raises(ValueError, match=rf"no discrete equilibrium: the end moment \|M\|h/B = "
                                         rf"{M * h:.3g} exceeds 1, the most a sin² node resists at N = {N}"):
        R.solve(sc, N=N)
    tan = R.solve(sc, N=N, variant="tan")
    assert_feasible(tan)
    th = 2 * math.atan(_cubic_root(M * h / 4)) + np.arange(N) * 2 * math.atan(_cubic_root(M * h / 2))
    X = np.vstack([[0, 0], np.cumsum(h * np.column_stack([np.cos(th), np.sin(th)]), axis=0)])
    assert np.allclose(tan.positions[:, :2], X, rtol=0, atol=1e-9)  # IPOPT tol 1e-10 (measured 1e-12)
    assert tan.stability.verdict == "stable"


def test_clamped_loop_with_crossed_ends(tmp_path):
    """problems/clamped-loop.toml with the far clamp at (+0.1, 0): the ends have crossed."""
    text = (PROBLEMS / "clamped-loop.toml").read_text().replace('"-0.1*L"', '"0.1*L"')
    assert '"0.1*L"' in text
    path = tmp_path / "crossed-loop.toml"
    path.write_text(text)
    prob = R.problem(str(path))
    assert prob.scene.end.position == (0.1, 0.0, 0.0)
    # default arc: some loop equilibrium (measured: a double loop, turn −4π, E ≈ 80.5)
    res = prob.solve(N=200, initial="default")
    assert_feasible(res)
    winding = (res.tangent_angles[-1] - res.tangent_angles[0]) / (2 * math.pi)
    assert abs(winding - round(winding)) < 0.01 and round(winding) != 0
    # started on the loop of the problem's own reference (ends at −0.1): the +0.1 loop
    exact = elastica((0.1, 0.0), 2 * math.pi)
    res = prob.solve(N=200, initial="reference")
    assert_feasible(res)
    c = R.compare(res, exact)
    assert c.shape_error < 3e-5  # measured 1.4e-5 = 0.58/N² at N = 200
    assert c.energy_relative < 2e-4  # measured 9.2e-5
    assert res.stability.verdict == "stable"


# --- bifurcation -------------------------------------------------------------------

def pinned_strut(P):
    return R.Scene(ROD, R.Pin(), R.Pin(position=(1, 0, 0), slide=(1, 0, 0), force=(-P, 0, 0)))


@functools.lru_cache(maxsize=None)
def dead_load_elastica(P):
    """Pinned elastica under dead load P: the end shortening whose Euler load is P."""
    from scipy.optimize import brentq
    d = brentq(lambda d: ref.euler_pinned(d).reactions["start"]["force"][0] - P, 1e-9, 1.0,
               xtol=1e-15, rtol=4 * np.finfo(float).eps)
    return ref.euler_pinned(d)


def test_bifurcation_just_above_euler_load(order):
    """P = 1.05 π²B/L²: the straight strut is a KKT point (0 iterations) but unstable;
    perturbed along the critical mode the solver finds the buckled minimum."""
    P = 1.05 * math.pi**2
    exact = dead_load_elastica(P)
    E_exact = exact.energy - P * exact.delta  # work of the dead load: −(−P)·(x_N − 1)
    Ns, tip_err, e_err = [50, 100, 200], [], []
    for N in Ns:
        straight = R.solve(pinned_strut(P), N=N)
        assert straight.success and np.allclose(straight.positions[:, 1:], 0.0, atol=1e-12)
        st = straight.stability
        assert st.verdict == "unstable" and st.negative == 1
        for sign in (1, -1):
            res = R.solve(pinned_strut(P), N=N, initial=straight.positions + sign * 1e-2 * st.modes[0])
            assert_feasible(res)
            assert res.stability.verdict == "stable"
            assert res.energy < straight.energy - 0.02  # E_straight − E_buckled ≈ 0.0238 B/L
            assert np.sign(res.positions[N // 2, 1]) == sign * np.sign(st.modes[0][N // 2, 1])
        tip_err.append(abs(res.tip[0] - (1 - exact.delta)))
        e_err.append(abs(res.energy - (P + E_exact)))  # energy relative to the unloaded line x_N = 1
    assert order(Ns, tip_err) == pytest.approx(2.0, abs=0.15)
    assert tip_err[-1] < 1e-4  # measured 6.2e-5 = 2.5/N² at N = 200
    assert e_err[-1] < 1e-4  # measured ~1.6e-5


def test_straight_strut_at_exactly_the_critical_load():
    """At P = π²B/L² the discrete strut is already past its own critical load
    π²(sin x/x)², x = π/2N, so the straight start must be 'unstable', never a stable
    success; at the discrete critical load the verdict is 'degenerate'."""
    N = 50
    res = R.solve(pinned_strut(math.pi**2), N=N)
    assert res.success and res.stats.iterations == 0
    assert res.stability.verdict == "unstable"
    x = math.pi / (2 * N)
    res = R.solve(pinned_strut(math.pi**2 * (math.sin(x) / x) ** 2), N=N)
    assert res.stability.verdict == "degenerate"
    assert abs(res.stability.smallest) < 1e-9  # the exact discrete eigenvalue is 0


# --- high twist and stiffness ratios -------------------------------------------------

def test_five_turns_fixed_end_writhes():
    """Far clamp at (0.9, 0, 0) turned by 5 turns: converged writhed shape with less
    energy than the straight twisted rod C(2π·5)²/(2L) = 493.48; verdict computed
    (degenerate: rotating the shape about the clamp axis is a symmetry)."""
    sc = R.Scene(ROD, R.Clamp(), R.Clamp(position=(0.9, 0, 0), turns=5))
    res = R.solve(sc, N=60)
    assert_feasible(res)
    assert res.energy < (2 * math.pi * 5) ** 2 / 2
    assert res.bending_energy > 1.0  # it writhed
    assert res.stability.verdict in ("stable", "degenerate")
    assert res.stability.negative == 0


def test_five_turns_sliding_end_leaves_the_unstable_straight_rod():
    """Far clamp sliding axially, zero force, 5 turns (5.5× Greenhill): the straight
    rod is an unstable KKT point; from the critical mode the rod releases its twist."""
    sc = R.Scene(ROD, R.Clamp(), R.Clamp(position=(1, 0, 0), slide=(1, 0, 0), turns=5))
    straight = R.solve(sc, N=60)
    assert straight.success and straight.energy == pytest.approx((10 * math.pi) ** 2 / 2, rel=1e-9)
    assert straight.stability.verdict == "unstable"
    res = R.solve(sc, N=60, initial=straight.positions + 1e-2 * straight.stability.modes[0])
    assert_feasible(res)
    assert res.energy < 0.5 * straight.energy
    assert not res.stability.verdict.startswith("unknown")


@pytest.mark.parametrize("C,turns", [(1e-3, 10.0), (1e3, 0.5 * 8.986818916 / (2 * math.pi * 1e3))])
def test_greenhill_extreme_stiffness_ratio(C, turns):
    """C/B = 1e-3 (threshold 1430 turns) and 1e3 (threshold 1.43e-3 turns), below the
    threshold: straight, E = CΘ²/(2L) exactly (uniform twist is exact), stable."""
    sc = R.Scene(R.Rod(1, 1, C), R.Clamp(), R.Clamp(position=(1, 0, 0), slide=(1, 0, 0), turns=turns))
    res = R.solve(sc, N=50)
    assert_feasible(res)
    exact = ref.greenhill(turns, 1, 1, C)
    assert exact.stable
    assert res.energy == pytest.approx(exact.energy, rel=1e-9)  # IPOPT tol 1e-10
    assert res.stability.verdict == "stable"


@pytest.mark.parametrize("C,w", [(1e-3, 3.0), (1e3, 3e-3)])
def test_helix_extreme_stiffness_ratio(C, w, order):
    """A third of a helix turn (radius 0.5, pitch 1) between its own clamp frames, with
    material twist rate ω: the closed-form helix (Love §270), second order."""
    h = ref.helix(0.5, 1.0, 1, 1, C, twist_rate=w)
    cs, ce = h.clamps["start"], h.clamps["end"]
    sc = R.Scene(R.Rod(1, 1, C), R.Clamp(position=cs["position"], tangent=cs["tangent"], normal=cs["d2"]),
                 R.Clamp(position=ce["position"], tangent=ce["tangent"], normal=ce["d2"]))
    Ns, errs = [25, 50, 100], []
    for N in Ns:
        res = R.solve(sc, N=N)
        assert_feasible(res)
        assert res.stats.model == "framed"
        errs.append(R.compare(res, h).shape_error)
    assert order(Ns, errs) == pytest.approx(2.0, abs=0.15)
    assert errs[-1] < 2e-5  # measured 1.43e-5 = 0.143/N² for both ratios
    assert R.compare(res, h).energy_relative < 1e-4  # measured 3.0e-5 / 1.6e-6
    assert res.stability.verdict == "stable"


# --- resolution and scale ------------------------------------------------------------

def test_hundred_thousand_edges():
    t0 = time.perf_counter()
    res = R.solve(R.Scene(ROD, R.Clamp(), R.Free(force=(0, -2, 0))), N=100_000)
    assert time.perf_counter() - t0 < 20.0  # measured 1.4 s
    assert res.success and res.stats.iterations <= 8  # 2× today's 4
    # discretisation 0.3/N² = 3e-11; IPOPT tol 1e-10 and the sum of 1e5 edges (~1e-11)
    assert np.linalg.norm(res.tip - TIP_ALPHA2) < 1e-9


@pytest.mark.parametrize("scene,minimum", [
    (R.Scene(ROD, R.Clamp(), R.Free(force=(0, -2, 0))), 2),
    (R.Scene(ROD, R.Clamp(form="edge"), R.Free(force=(0, -2, 0))), 2),
    (R.Scene(ROD, R.Free(force=(0.3, -2, 1)), R.Clamp()), 2),
    (R.Scene(ROD, R.Clamp(), R.Clamp(position=(0.5, 0.3, 0.2), tangent=(0, 1, 0), turns=0.3)), 2),
    (R.Scene(ROD, R.Clamp(form="edge"), R.Clamp(position=(0.5, 0.3, 0), tangent=(0, 1, 0), form="edge")), 4),
    (R.Scene(ROD, R.Pin(), R.Pin(position=(0.5, 0.3, 0))), 2),
    (R.Ring(ROD, turns=0.5), 3),
])
def test_smallest_N(scene, minimum):
    """The smallest N the supports allow solves to a feasible point; one less is a
    ValueError naming the minimum; N = 3 and 4 work wherever they are allowed."""
    with pytest.raises(ValueError, match=rf"N must be >= {minimum}"):
        R.solve(scene, N=minimum - 1)
    for N in sorted({minimum, 3, 4}):
        if N >= minimum:
            assert_feasible(R.solve(scene, N=N), scene.rod.length)


SCALES = [(1e-6, 1e12), (1e-3, 1e7), (1.0, 2e11), (1e3, 1e3), (1e3, 1e12)]


def scaled_run(kind, L, E):
    """Solve one scene in the units (L [m], E [Pa], wire radius L/100); return the
    nondimensional outputs (tip/L, energy·L/B, reaction·L²/B, iterations)."""
    rod = R.Rod.circular(L, L / 100, E)
    B = rod.bending
    if kind == "cantilever-3d":
        sc = R.Scene(rod, R.Clamp(), R.Free(force=np.array([0.3, -2.0, 1.0]) * B / L**2))
    elif kind == "cantilever-planar":
        sc = R.Scene(rod, R.Clamp(), R.Free(force=(0.0, -2.0 * B / L**2, 0.0)))
    else:  # framed clamped–clamped with twist
        sc = R.Scene(rod, R.Clamp(), R.Clamp(position=(0.5 * L, 0.3 * L, 0.2 * L), tangent=(0, 1, 0), turns=0.3))
    res = R.solve(sc, N=40)
    assert res.success
    return (res.tip / L, res.energy * L / B, res.reactions["start"].force * L**2 / B,
            res.stats.iterations, res.stats.model)



@pytest.mark.parametrize("kind,L,E", [
    pytest.param(kind, L, E)
    for kind in ("cantilever-planar", "cantilever-3d", "clamped-framed")
    for L, E in SCALES + [(1e-6, 1e3)]])
def test_unit_scales_identical_after_nondimensionalisation(kind, L, E):
    """1 µm to 1 km, E = 1 kPa to 1 TPa: the NLP is the same after scaling by L and B, so
    the scaled outputs agree to rounding (rtol 1e-9: IPOPT sees parameters that differ
    only by the rounding of L²/B, and stops at tol 1e-10), with the same iterations."""
    tip, energy, force, its, model = scaled_run(kind, L, E)
    tip1, energy1, force1, its1, model1 = scaled_run(kind, 1.0, 1.0)
    assert model == model1 and its == its1
    assert np.allclose(tip, tip1, rtol=1e-9, atol=1e-12)
    assert energy == pytest.approx(energy1, rel=1e-9)
    assert np.allclose(force, force1, rtol=1e-9, atol=1e-9)


def test_tiny_out_of_plane_load_is_kept():
    L = 1e-6
    rod = R.Rod.circular(L, L / 100, 1e3)
    F = np.array([0.3, -2.0, 1.0]) * rod.bending / L**2
    res = R.solve(R.Scene(rod, R.Clamp(), R.Free(force=F)), N=40)
    assert res.stats.model == "spatial"
    assert np.allclose(res.reactions["start"].force, -F, rtol=1e-8, atol=0)


# --- poor starts -----------------------------------------------------------------------

CANT3 = R.Scene(ROD, R.Clamp(), R.Free(force=(0.3, -2.0, 1.0)))
FRAMED = R.Scene(ROD, R.Clamp(), R.Clamp(position=(0.5, 0.3, 0.2), tangent=(0, 1, 0), turns=0.3))


def assert_balanced(res, tol=1e-8):
    """Global equilibrium of a load-free clamped–clamped rod: the two support reactions
    sum to zero force and zero moment about the origin (multipliers at tol 1e-10)."""
    a, b = res.reactions["start"], res.reactions["end"]
    X = res.positions
    assert np.allclose(a.force + b.force, 0.0, rtol=0, atol=tol)
    moment = a.moment + b.moment + np.cross(X[0], a.force) + np.cross(X[-1], b.force)
    assert np.allclose(moment, 0.0, rtol=0, atol=tol)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_random_initial_guess(seed):
    """(N+1, 3) random nodes (resampled to equal arc length).  The cantilever has one
    minimum and must find it.  The framed clamped rod has several (measured energies
    9.90, 11.6, 35.3, 47.5 B/L); every one of 8 seeds converges within 72 iterations, so
    with max_iter = 1000 (14×) convergence is required, to whichever equilibrium: it must
    be feasible, in global equilibrium, and its verdict honest — 'stable' only if the
    solver, restarted from a random perturbation of it, comes back to it."""
    rng = np.random.default_rng(seed)
    N = 40
    default = R.solve(CANT3, N=N)
    res = R.solve(CANT3, N=N, initial=rng.standard_normal((N + 1, 3)))
    assert_feasible(res)
    assert np.allclose(res.positions, default.positions, rtol=0, atol=1e-8)  # tol 1e-10 on KKT
    res = R.solve(FRAMED, N=N, initial=rng.standard_normal((N + 1, 3)), max_iter=1000)
    assert_feasible(res)
    assert_balanced(res)
    st = res.stability
    assert st.verdict in ("stable", "unstable", "degenerate")
    assert (st.verdict == "stable") == (st.negative == 0 and st.smallest > 0)
    if st.verdict == "stable":
        # a Result without its NLP point seeds nodes and directors (not a warm start);
        # a kick of 1e-3 L is far inside the basin (the minima differ by O(L) in shape)
        kicked = replace(res, positions=res.positions + 1e-3 * rng.standard_normal(res.positions.shape),
                         solution=None)
        back = R.solve(FRAMED, N=N, initial=kicked)
        assert back.stats.iterations > 0  # it did move back
        assert back.success and back.energy == pytest.approx(res.energy, rel=1e-8)
        assert np.allclose(back.positions, res.positions, rtol=0, atol=1e-6)


def hanging(alpha, L=1.0):
    """Guess for a cantilever along +x under the tip load (0, −α B/L², 0): a quarter arc
    of length ℓ = min(L/2, 2L/√α) (the clamp boundary layer), then straight down."""
    ell = min(0.5 * L, 2.0 * L / math.sqrt(alpha))
    k = (math.pi / 2) / ell

    def curve(s):
        sa = np.minimum(s, ell)
        x = np.sin(k * sa) / k
        y = -(1.0 - np.cos(k * sa)) / k - np.maximum(s - ell, 0.0)
        return np.column_stack([x, y, np.zeros_like(s)])
    return curve


def cantilever_down(alpha):
    return R.Scene(ROD, R.Clamp(), R.Free(force=(0, -alpha, 0)))


# regression guards (not a reference), measured shape errors against the elastica: 7.5e-4
# at α = 1e3, N = 100 (boundary layer 1/√α ≈ 3 cells: a large O(h²) constant); 7.5e-5 at
# α = 1e5, N = 1000 (the same h√α, the layer 10× thinner); 3.0e-3 at α = 1e5, N = 100
# (the layer, 0.3 cells, is not resolved).  Caps 2×, 2.7× and 1.3× those.
LARGE_TIP_LOADS = [(1e3, 100, 1.5e-3), (1e5, 1000, 2e-4), (1e5, 100, 4e-3)]


@pytest.mark.parametrize("alpha,N,cap", LARGE_TIP_LOADS)
def test_large_tip_load_default_guess_reaches_the_elastica(alpha, N, cap):
    """α = PL²/B ≫ 1: rodopt's default guess hangs the rod along the load beyond the
    clamp's boundary layer, and reaches the elastica in a few iterations; so do the
    hand-made hanging guess and continuation in the load from α = 1."""
    exact = ref.cantilever_tip_load(alpha, -math.pi / 2)
    res = R.solve(cantilever_down(alpha), N=N)
    assert_feasible(res)
    assert res.stats.iterations <= 6  # 2× today's 3
    assert res.stability.verdict == "stable"
    assert R.compare(res, exact).shape_error < cap
    guessed = R.solve(cantilever_down(alpha), N=N, initial=hanging(alpha))
    assert_feasible(guessed)
    assert guessed.stats.iterations <= 6  # 2× today's 3
    assert np.allclose(guessed.positions, res.positions, rtol=0, atol=1e-8)  # one minimum, tol 1e-10
    if N == 100 and alpha == 1e3:
        branch = R.continuation(cantilever_down, np.geomspace(1.0, alpha, 13), N=N, stability=False)
        assert branch.complete
        assert sum(r.stats.iterations for r in branch.results) <= 100  # 2× today's 14 + 12 × 3
        assert np.allclose(branch.results[-1].positions, res.positions, rtol=0, atol=1e-8)
        # the discrete minimum lies below the continuum one by its O(h²) error (measured
        # 4.3e-4 relative, the same boundary-layer constant as the shape)
        assert exact.energy * (1 + 1e-3) < res.energy < exact.energy


@pytest.mark.parametrize("alpha,N", [(a, N) for a, N, _ in LARGE_TIP_LOADS])
def test_large_tip_load_from_the_straight_start(alpha, N):
    """The straight rod as the initial guess under α ≫ 1: Newton's first steps wind the
    rod around the clamp.  Today α = 1e3, N = 100 stops at max_iter; α = 1e5, N = 1000
    converges to a looped local minimum (end angle 3π/2, E = −97137 B/L against −99634
    at the minimum); α = 1e5, N = 100 reports 'failed' (IPOPT: Search_Direction_Becomes_Too_Small) on the
    hanging minimum itself.  Both outcomes are legitimate for a start this poor, so the
    test asserts that whichever occurs is reported honestly: the hanging minimum from
    the default guess is the global minimum of the discrete energy, so no feasible point
    lies below it — a success must be a feasible equilibrium at or above it, with a
    computed verdict, and a point below it must be infeasible and not a success."""
    sc = cantilever_down(alpha)
    minimum = R.solve(sc, N=N)
    assert_feasible(minimum)
    s = np.linspace(0.0, 1.0, N + 1)
    res = R.solve(sc, N=N, initial=np.column_stack([s, 0 * s, 0 * s]))
    assert res.status in R.STATUSES and res.message
    tol = 1e-9 * abs(minimum.energy)  # IPOPT tol 1e-10 on the scaled problem
    if res.success:
        assert_feasible(res)
        assert res.energy >= minimum.energy - tol
        assert res.stability.verdict in ("stable", "unstable", "degenerate")
        if res.stability.verdict == "stable":  # it hangs along the load past the layer:
            # the end tangent angle is −π/2 mod 2π (within exp(−√α·L/2), i.e. round-off)
            winding = (res.tangent_angles[-1] + math.pi / 2) / (2 * math.pi)
            assert abs(winding - round(winding)) < 1e-3
    else:
        assert res.status in FAILURES
        assert res.stability.verdict == "unknown" and res.stability.reason == res.status
        assert np.all(np.isfinite(res.positions))
        if res.energy < minimum.energy - tol:  # below the global minimum: cannot be feasible
            assert res.stats.max_violation > FEASIBILITY_TOL


def test_guess_from_another_problem():
    """A Result of another scene (other supports, other N) as the initial guess.  The
    cantilever has one minimum and must find it again; the framed clamped rod has
    several (from the cantilever shape it lands on E = 11.56 instead of the default's
    9.876 B/L at N = 30), so feasibility, global equilibrium of the reactions and a
    computed verdict are asserted."""
    cant = R.solve(R.Scene(ROD, R.Clamp(), R.Free(force=(0, -2, 0))), N=50)
    framed = R.solve(FRAMED, N=30)
    res = R.solve(FRAMED, N=30, initial=cant)  # resampled from 51 to 31 nodes
    assert_feasible(res)
    assert_balanced(res)
    assert res.stability.verdict in ("stable", "unstable", "degenerate")
    res = R.solve(R.Scene(ROD, R.Clamp(), R.Free(force=(0, -2, 0))), N=50, initial=framed)
    assert_feasible(res)
    assert np.allclose(res.positions, cant.positions, rtol=0, atol=1e-8)


# --- loads along a sliding support ---------------------------------------------------
# A single sliding support whose net load has a component along the slide has no
# equilibrium and is rejected when the Scene is built (test_errors.py).  These scenes pass
# that check — the net load along the slide is zero — and reach the solver: equilibria
# exist, but only up to the translation along the slide, which the verdict must report.

def test_sliding_clamp_with_load_across_the_slide(order):
    """Clamp sliding along x, tip load (0, −2, 0): the α = 2 cantilever up to a
    translation along the slide.  Shape relative to the clamp: second order against the
    elliptic-integral tip; the translation is a zero mode, so the verdict is
    'degenerate', with no negative eigenvalue."""
    sc = R.Scene(ROD, R.Clamp(slide=(1, 0, 0)), R.Free(force=(0, -2, 0)))
    Ns, errs = [25, 50, 100], []
    for N in Ns:
        res = R.solve(sc, N=N)
        assert_feasible(res)
        assert abs(res.positions[0, 1]) < FEASIBILITY_TOL and abs(res.positions[0, 2]) < FEASIBILITY_TOL
        errs.append(np.linalg.norm(res.tip - res.positions[0] - TIP_ALPHA2))
        st = res.stability
        assert st.verdict == "degenerate" and st.negative == 0
        # the clamp resists the load across the slide and nothing along it
        assert np.allclose(res.reactions["start"].force, [0, 2, 0], rtol=0, atol=1e-8)
    assert order(Ns, errs) == pytest.approx(2.0, abs=0.15)
    assert errs[-1] <= second_order_cap(Ns, errs, slack=0.15)  # C from N = 25


def test_sliding_pin_with_balanced_compression_is_unstable():
    """Pin sliding along x pushed by (1, 0, 0), the free end by (−1, 0, 0): the straight
    rod is in equilibrium, but free to turn about the pin under the compressive dead
    loads.  The second variation in the tangent angle θ (L² metric) is
    ∫ Bθ'² − Pθ² ds with free ends, whose lowest eigenvalue, of the rigid rotation
    θ = const, is exactly −P: the discrete one too (the straight discrete rod bends by
    nothing under a rigid rotation), so the verdict is 'unstable' with one negative
    eigenvalue (the next, Bπ²/L² − P, is positive)."""
    P = 1.0
    sc = R.Scene(ROD, R.Pin(slide=(1, 0, 0), force=(P, 0, 0)), R.Free(force=(-P, 0, 0)))
    res = R.solve(sc, N=20)
    assert_feasible(res)
    assert np.allclose(res.positions[:, 1:], 0.0, rtol=0, atol=1e-12)
    assert res.energy == pytest.approx(P * 1.0, rel=1e-12)  # −F·x: −P·x₀ + P·(x₀ + L)
    st = res.stability
    assert st.verdict == "unstable" and st.negative == 1
    assert st.smallest == pytest.approx(-P, rel=1e-9)
