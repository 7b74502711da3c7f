"""Hard cases: near-180° turns, bifurcations, high twist, extreme stiffness ratios,
extreme resolutions and unit scales, poor starts, and contradictory input (issue 5).

Every solve must either converge to a feasible, finite point or say clearly that it did
not; where a reference exists the error is asserted against it with a tolerance tied to
the order of the method (node clamp: O(h²)).  Gaps found here that need a change in
``rodopt/`` were ``xfail(strict=True)`` until fixed; they now guard the fixes.
"""
import functools
import math
import time
from pathlib import Path

import numpy as np
import pytest

import rodopt as R
from rodopt import references as ref
from rodopt.nlp.assemble import FEASIBILITY_TOL

ROD = R.Rod(length=1.0, bending=1.0, twisting=1.0)
# α = PL²/B = 2 cantilever tip from the elliptic-integral solution (test_solve_core.py)
TIP_ALPHA2 = np.array([0.839358279175, -0.493457480397, 0.0])
PROBLEMS = Path(__file__).resolve().parent.parent / "problems"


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


def solve_or_reject(scene, **options):
    """``R.solve``, or None if it rejects the input with a ValueError before IPOPT."""
    try:
        return R.solve(scene, **options)
    except ValueError:
        return None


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


@pytest.mark.parametrize("N", [4, 5, 6])
def test_end_moment_beyond_discrete_resistance_fails_clearly(N):
    """With sin² bending a node resists at most B/h: for M h/B > 1 (N < 2π) the discrete
    energy has no critical point (θ_end → ∞).  It must not claim success or return NaN
    (today: max_iter; with the proposed check: a ValueError); tan² (unbounded) still has
    an equilibrium."""
    sc = R.Scene(ROD, R.Clamp(), R.Free(moment=2 * math.pi))
    res = solve_or_reject(sc, N=N)
    if res is not None:
        assert not res.success and res.status in R.STATUSES
        assert np.all(np.isfinite(res.positions))
    tan = R.solve(sc, N=N, variant="tan")
    assert_feasible(tan)


def test_end_moment_beyond_discrete_resistance_is_value_error():
    with pytest.raises(ValueError, match=r"no discrete equilibrium"):
        R.solve(R.Scene(ROD, R.Clamp(), R.Free(moment=2 * math.pi)), N=5)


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


@pytest.mark.parametrize("scene,N", [
    (R.Scene(R.Rod(1, 1, 1e-3), R.Clamp(), R.Clamp(position=(1, 0, 0), slide=(1, 0, 0), turns=100)), 50),
    (R.Ring(R.Rod(1, 1, 1e-3), turns=10), 12),
])
def test_unresolvable_twist_is_value_error(scene, N):
    with pytest.raises(ValueError, match=r"twist"):
        R.solve(scene, N=N)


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
    assert time.perf_counter() - t0 < 20.0  # measured 1.4 s (4 iterations)
    assert res.success and res.stats.iterations < 20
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


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_random_initial_guess(seed):
    """(N+1, 3) random nodes (resampled to equal arc length): the cantilever has one
    minimum and must find it; the framed clamped rod has several (measured energies
    9.92, 11.6, 35.3 B/L) — any converged answer must be a feasible equilibrium."""
    rng = np.random.default_rng(seed)
    N = 40
    default = R.solve(CANT3, N=N)
    res = R.solve(CANT3, N=N, initial=rng.standard_normal((N + 1, 3)))
    assert_feasible(res)
    assert np.allclose(res.positions, default.positions, rtol=0, atol=1e-8)  # tol 1e-10 on KKT
    res = R.solve(FRAMED, N=N, initial=rng.standard_normal((N + 1, 3)), max_iter=1000)
    if res.success:
        assert_feasible(res)
        assert res.stability.negative >= 0
    else:
        assert res.status in R.STATUSES and res.stability.verdict.startswith("unknown")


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


@pytest.mark.parametrize("alpha,N,cap", [
    (1e3, 100, 1.5e-3),  # measured 7.5e-4 (boundary layer 1/√α ≈ 3 cells: large O(h²) constant)
    (1e5, 1000, 2e-4),   # measured 7.5e-5 (the same h√α, the layer 10× thinner)
    (1e5, 100, 4e-3),    # measured 3.0e-3: the layer (0.3 cells) is not resolved at N = 100
])
def test_large_tip_load_from_the_straight_start(alpha, N, cap):
    """α = PL²/B ≫ 1 across a straight cantilever: Newton's first steps wind the rod
    around the clamp.  From the default straight start: α = 1e3, N = 100 does not converge
    in 500 iterations (with 3000 it lands after 940 on a stable loop, E = −713.7 instead of
    −962.95 B/L); α = 1e5 'converges' at N = 1000 to a looped minimum (end angle 3π/2)
    and fails at N = 100.  Whatever it returns must be an equilibrium or a failure, never
    below the minimum; the hanging guess and continuation in the load reach the elastica."""
    exact = ref.cantilever_tip_load(alpha, -math.pi / 2)
    res = R.solve(cantilever_down(alpha), N=N)
    if res.success:  # possibly another equilibrium, never well below the minimum
        assert_feasible(res)
        # the discrete minimum lies below the continuum one by its O(h²) error: measured
        # 4.3e-4 relative (α = 1e3, N = 100) and 1.9e-3 (α = 1e5, unresolved at N = 100)
        assert res.energy > exact.energy - 5e-3 * abs(exact.energy)
    else:
        assert res.status in ("max_iter", "failed") and np.all(np.isfinite(res.positions))
    guessed = R.solve(cantilever_down(alpha), N=N, initial=hanging(alpha))
    assert_feasible(guessed)
    assert guessed.stats.iterations <= 10  # measured 3
    assert R.compare(guessed, exact).shape_error < cap
    if N == 100 and alpha == 1e3:
        branch = R.continuation(cantilever_down, np.geomspace(1.0, alpha, 13), N=N, stability=False)
        assert branch.complete
        assert sum(r.stats.iterations for r in branch.results) < 100  # measured 14 + 12 × 3
        assert np.allclose(branch.results[-1].positions, guessed.positions, rtol=0, atol=1e-8)
        assert guessed.energy == pytest.approx(exact.energy, rel=1e-3)  # measured 4.3e-4


@pytest.mark.parametrize("alpha,N,cap", [(1e3, 100, 1.5e-3), (1e5, 1000, 2e-4), (1e5, 100, 4e-3)])
def test_large_tip_load_default_guess_reaches_the_elastica(alpha, N, cap):
    res = R.solve(cantilever_down(alpha), N=N)
    assert res.success and res.stats.iterations <= 10
    assert R.compare(res, ref.cantilever_tip_load(alpha, -math.pi / 2)).shape_error < cap


def test_guess_from_another_problem():
    """A Result of another scene (other supports, other N) as the initial guess.  The
    cantilever has one minimum and must find it again; the framed clamped rod has
    several (from the cantilever shape it lands on E = 11.56 instead of the default's
    9.876 B/L at N = 30), so only feasibility and a computed verdict are asserted."""
    cant = R.solve(R.Scene(ROD, R.Clamp(), R.Free(force=(0, -2, 0))), N=50)
    framed = R.solve(FRAMED, N=30)
    res = R.solve(FRAMED, N=30, initial=cant)  # resampled from 51 to 31 nodes
    assert_feasible(res)
    assert res.stability.negative >= 0
    res = R.solve(R.Scene(ROD, R.Clamp(), R.Free(force=(0, -2, 0))), N=50, initial=framed)
    assert_feasible(res)
    assert np.allclose(res.positions, cant.positions, rtol=0, atol=1e-8)


# --- infeasible or contradictory input: ValueError before IPOPT ----------------------

NAN, INF = math.nan, math.inf


@pytest.mark.parametrize("bad", [NAN, INF, -INF])
@pytest.mark.parametrize("make,match", [
    (lambda v: R.Rod(length=v), r"Rod\.length must be finite"),
    (lambda v: R.Rod(bending=v), r"Rod\.bending must be finite"),
    (lambda v: R.Rod(twisting=v), r"Rod\.twisting must be finite"),
    (lambda v: R.Rod.circular(v, 1e-3, 2e11), r"Rod\.length must be finite"),
    (lambda v: R.Rod.circular(1.0, v, 2e11), r"radius must be finite"),
    (lambda v: R.Rod.circular(1.0, 1e-3, v), r"youngs_modulus must be finite"),
    (lambda v: R.Rod.circular(1.0, 1e-3, 2e11, v), r"poisson_ratio must be finite"),
    (lambda v: R.Clamp(position=(0, v, 0)), r"Clamp\.position must be finite"),
    (lambda v: R.Clamp(tangent=(1, v, 0)), r"Clamp\.tangent must be finite"),
    (lambda v: R.Clamp(normal=(0, v, 1)), r"Clamp\.normal must be finite"),
    (lambda v: R.Clamp(turns=v), r"Clamp\.turns must be finite"),
    (lambda v: R.Clamp(slide=(v, 0, 0)), r"Clamp\.slide must be finite"),
    (lambda v: R.Clamp(force=(0, 0, v)), r"Clamp\.force must be finite"),
    (lambda v: R.Pin(position=(v, 0, 0)), r"Pin\.position must be finite"),
    (lambda v: R.Pin(slide=(0, v, 0)), r"Pin\.slide must be finite"),
    (lambda v: R.Pin(force=(v, 0, 0)), r"Pin\.force must be finite"),
    (lambda v: R.Free(force=(0, v, 0)), r"Free\.force must be finite"),
    (lambda v: R.Free(moment=v), r"Free\.moment must be finite"),
    (lambda v: R.UniformLoad((0, v, 0)), r"UniformLoad\.force_per_length must be finite"),
    (lambda v: R.Ring(ROD, turns=v), r"Ring\.turns must be finite"),
    (lambda v: R.Ring(ROD, position=(v, 0, 0)), r"Ring\.position must be finite"),
    (lambda v: R.Ring(ROD, tangent=(1, v, 0)), r"Ring\.tangent must be finite"),
    (lambda v: R.Ring(ROD, normal=(0, v, 1)), r"Ring\.normal must be finite"),
    (lambda v: R.solve(CANT3, N=10, tol=v), r"tol must be finite"),
    (lambda v: R.solve(CANT3, N=10, length_mode="total", mesh_bound=v), r"mesh_bound must be finite"),
    (lambda v: R.solve(CANT3, N=10, length_mode="penalty", penalty=(v, 0.5)), r"penalty\[0\] \(alpha\) must be finite"),
    (lambda v: R.solve(CANT3, N=10, length_mode="penalty", penalty=(1.0, v)), r"penalty\[1\] \(beta\) must be finite"),
    (lambda v: R.solve(CANT3, N=v), r"N must be an integer"),
    (lambda v: R.solve(CANT3, N=2, initial=np.array([[0, 0, 0], [0.5, v, 0], [1, 0, 0]])),
     r"initial must be .* finite"),
    (lambda v: R.solve(CANT3, N=4, initial=lambda s: np.column_stack([s, np.full_like(s, v), s])),
     r"initial guess produced non-finite"),
])
def test_non_finite_input_is_value_error(make, match, bad):
    with pytest.raises(ValueError, match=match):
        make(bad)


@pytest.mark.parametrize("kwargs", [dict(max_iter=NAN), dict(max_iter=INF), dict(max_iter=1.5),
                                    dict(ipopt={"tol": NAN}), dict(ipopt={"max_wall_time": INF * 0})])
def test_non_finite_solve_option_is_value_error(kwargs):
    with pytest.raises(ValueError, match=r"max_iter must be|ipopt"):
        R.solve(CANT3, N=10, **kwargs)


@pytest.mark.parametrize("opts", [{"no_such_option": 1}, {"mu_strategy": "bogus"}])
def test_bad_ipopt_option_is_value_error(opts):
    with pytest.raises(ValueError, match=r"ipopt"):
        R.solve(CANT3, N=10, ipopt=opts)


def test_short_penalty_tuple_is_value_error():
    with pytest.raises(ValueError, match=r"penalty"):
        R.solve(CANT3, N=10, length_mode="penalty", penalty=(1.0,))


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")
def test_huge_direction_is_normalised_not_zeroed():
    c = R.Clamp(tangent=(1e200, 1e200, 0))
    assert np.allclose(c.tangent, (2**-0.5, 2**-0.5, 0), rtol=1e-15)


@pytest.mark.filterwarnings("ignore:invalid value encountered:RuntimeWarning")
@pytest.mark.parametrize("make", [
    lambda: R.solve(R.Scene(R.Rod(1.0, 1e-320, 1.0), R.Clamp(), R.Free(force=(0, -1, 0))), N=10),
    lambda: R.Rod.circular(1.0, 1e100, 1e300),
])
def test_overflowing_scale_is_value_error(make):
    with pytest.raises(ValueError, match=r"finite|overflow"):
        make()


def test_unresisted_load_along_slide_is_value_error():
    with pytest.raises(ValueError, match=r"no equilibrium"):
        R.Scene(ROD, R.Pin(slide=(1, 0, 0), force=(1, 0, 0)), R.Free())


def test_unresisted_load_along_slide_never_succeeds():
    for start in (R.Pin(slide=(1, 0, 0), force=(1, 0, 0)), R.Clamp(slide=(1, 0, 0), force=(1, 0, 0))):
        try:
            scene = R.Scene(ROD, start, R.Free())
        except ValueError:  # the proposed check
            continue
        res = R.solve(scene, N=10)
        assert not res.success and res.status in ("max_iter", "diverged")


@pytest.mark.parametrize("make,match", [
    (lambda: R.Scene(ROD, R.Clamp(), R.Clamp(position=(0.6, 0.9, 0))),
     r"infeasible scene: the supports are 1\.08167 apart"),
    (lambda: R.Scene(ROD, R.Clamp(), R.Pin(position=(0, 0, 1.0 + 1e-9))), r"infeasible scene"),
    (lambda: R.Scene(R.Rod(length=2e-3), R.Pin(), R.Pin(position=(0, 3e-3, 0))), r"infeasible scene"),
    (lambda: R.Clamp(tangent=(0, 1, 0), normal=(0, -2, 0)), r"Clamp\.normal must be perpendicular"),
    (lambda: R.Clamp(tangent=(0, 0, 1), normal=(0, 0, 1)), r"Clamp\.normal must be perpendicular"),
    (lambda: R.Clamp(tangent=(0, 0, 0)), r"Clamp\.tangent must be a nonzero direction"),
    (lambda: R.solve(CANT3, N=0), r"N must be >= 2"),
    (lambda: R.solve(R.Ring(ROD), N=0), r"N must be >= 3 for a Ring"),
])
def test_contradictory_scene_is_value_error(make, match):
    with pytest.raises(ValueError, match=match):
        make()


@pytest.mark.parametrize("old,new,match", [
    ('N = 200', 'N = 200.5', r"solve\.N: expected an integer"),
    ('N = 200', 'N = "200"', r"solve\.N: expected an integer"),
    ('length = "L"', 'length = true', r"rod\.length: expected a number"),
    ('length = "L"', 'length = [1.0]', r"rod\.length: expected a number or an expression string"),
    ('length = "L"', 'length = nan', r"rod: Rod\.length must be finite"),
    ('tangent = [1, 0, 0]', 'tangent = "x"', r"start\.tangent: expected a list"),
    ('tangent = [1, 0, 0]', 'tangent = [1, 0, 0]\ncolour = "red"', r"start: unknown key 'colour'"),
    ('[rod]', '[rod]\nstiffness = 1', r"rod: unknown key 'stiffness'"),
    ('[solve]', '[solve]\nsolver = "ipopt"', r"solve: unknown key 'solver'"),
    ('description =', 'title = "x"\ndescription =', r"unknown key 'title'"),
    ('type = "free"', 'type = "hinge"', r"end\.type: expected 'clamp', 'pin' or 'free'"),
])
def test_bad_problem_file_is_value_error(tmp_path, old, new, match):
    text = (PROBLEMS / "cantilever-tip-load.toml").read_text()
    assert old in text
    path = tmp_path / "bad.toml"
    path.write_text(text.replace(old, new, 1))
    with pytest.raises(ValueError, match=r"bad\.toml: " + match):
        R.problem(str(path))
