"""Richardson extrapolation over N, 2N, 4N (issue 7) against the elliptic-integral tip of
the α = 2 cantilever.  The error expansion is a₂h² + a₃h³ + O(h⁴) (the h³ term from the
straight half edge at the free end), so two levels give order 3 and three levels order 4."""
import numpy as np
import pytest
from helpers import TIP_ALPHA2, twisted_clamps

import rodopt as R

TIP = TIP_ALPHA2[:2]
SCENE = R.Scene(R.Rod(), R.Clamp(), R.Free(force=(0, -2.0, 0)))


@pytest.mark.parametrize("levels,expected", [(2, 3.0), (3, 4.0)])
def test_richardson_order(levels, expected, order):
    Ns = [10, 20, 40, 80]
    res = [R.solve(SCENE, N, richardson=levels) for N in Ns]
    assert all(r.success for r in res)
    errs = [np.linalg.norm(r.tip[:2] - TIP) for r in res]
    assert order(Ns, errs) == pytest.approx(expected, abs=0.2)
    est = res[-1].stats.extra["richardson"]
    assert est["levels"] == [80 * 2**k for k in range(levels)]
    # the last correction bounds the error of the extrapolated tip here
    assert errs[-1] <= est["position_error_estimate"] * 1.5
    assert res[-1].positions.shape == (81, 3)


def test_richardson_reactions_and_energy():
    r2 = R.solve(SCENE, 40, richardson=2)
    plain = R.solve(SCENE, 160)
    ref = R.problem("cantilever-tip-load").reference
    assert abs(r2.energy - ref.energy) < 0.1 * abs(plain.energy - ref.energy)
    assert np.allclose(r2.reactions["start"].force, [0, 2.0, 0], atol=1e-9)


def test_richardson_validation():
    with pytest.raises(ValueError, match=r"richardson must be None, 2"):
        R.solve(SCENE, 10, richardson=4)
    with pytest.raises(ValueError, match=r"richardson needs length_mode='equal'"):
        R.solve(SCENE, 10, richardson=2, length_mode="total")
    with pytest.raises(ValueError, match=r"richardson is not available for a Ring"):
        R.solve(R.Ring(R.Rod()), 10, richardson=2)


def _romberg(vals):
    """The Romberg table written out independently of rodopt.richardson: weights for
    a₂h² + a₃h³ with h, h/2 (and h/4)."""
    if len(vals) == 2:
        return (4 * vals[1] - vals[0]) / 3
    # r1 = (4b − a)/3, r2 = (4c − b)/3, r = (8 r2 − r1)/7 = (32c − 12b + a)/21
    return (32 * vals[2] - 12 * vals[1] + vals[0]) / 21


@pytest.mark.parametrize("name,levels", [("euler-pinned", 2), ("helix", 3), ("heavy-cantilever", 3)])
def test_stacked_levels_equal_separate_solves(name, levels):
    """One stacked IPOPT call with fused post-processing gives what separate solves at
    N, 2N, 4N combined by hand give: nodes, energy and reactions.  Both solve to
    tol = 1e-10, so they agree to ~1e-9 (the equilibria are the same KKT points)."""
    scene, N = R.problem(name).scene, 16
    res = R.solve(scene, N, richardson=levels)
    sep = [R.solve(scene, N * 2**k) for k in range(levels)]
    assert res.success and all(r.success for r in sep)
    X = _romberg([r.positions[:: 2**k] for k, r in enumerate(sep)])
    np.testing.assert_allclose(res.positions, X, rtol=0, atol=1e-8)
    assert res.energy == pytest.approx(_romberg([r.energy for r in sep]), abs=1e-8)
    for name_ in sep[0].reactions:
        for q in ("force", "moment"):
            want = _romberg([getattr(r.reactions[name_], q) for r in sep])
            np.testing.assert_allclose(getattr(res.reactions[name_], q), want, rtol=0, atol=1e-7)
    # frames: orthonormal, tangent along the extrapolated edges
    F = res.frames
    np.testing.assert_allclose(np.einsum("nij,nik->njk", F, F), np.broadcast_to(np.eye(3), F.shape),
                               atol=1e-12)
    t = np.diff(res.positions, axis=0)
    np.testing.assert_allclose(F[:, :, 0], t / np.linalg.norm(t, axis=1)[:, None], atol=1e-12)
    assert res.stats.variables == sum(r.stats.variables for r in sep)


def test_richardson_failure_is_reported():
    """A stacked solve that stops early is never a success, and says which levels."""
    res = R.solve(SCENE, 10, richardson=3, max_iter=1)
    assert not res.success and res.status == "max_iter"
    assert "richardson levels N = [10, 20, 40]" in res.message
    assert res.positions.shape == (11, 3)


def test_richardson_takes_a_user_guess():
    """A user guess (callable of arc length) seeds every level: the pinned strut buckles
    to the left of its chord from the default arc, and to the right (the mirror image)
    from a mirrored guess."""
    scene = R.problem("euler-pinned").scene
    default = R.solve(scene, 16, richardson=2)
    s_nodes = np.linspace(0.0, scene.rod.length, 17)
    mirror = default.positions * [1, -1, 1]
    def guess(s):
        return np.column_stack([np.interp(s, s_nodes, mirror[:, k]) for k in range(3)])
    res = R.solve(scene, 16, richardson=2, initial=guess)
    assert default.success and res.success
    assert np.max(np.abs(default.positions[:, 1])) > 0.1
    np.testing.assert_allclose(res.positions, mirror, atol=1e-8)


@pytest.mark.parametrize("name", ["cantilever-tip-load", "euler-clamped", "clamped-s-curve"])
def test_richardson_shape_order_against_the_reference(name, order):
    """``compare`` places node i of an equal-edge result at s = i·L/N — for a Richardson
    result too, whose extrapolated chords are unequal (re-parametrising by the polygon's
    own arc length would add an O(h²) shift and hide the gain).  Two levels: order ≥ 3
    in shape (measured 2.9, 2.9 and 4.0 over N = 12…100)."""
    prob = R.problem(name)
    Ns = [12, 25, 50, 100]
    errs = [prob.compare(prob.solve(N, richardson=2)).shape_error for N in Ns]
    assert order(Ns, errs) > 2.7


def test_richardson_levels_start_from_their_multipliers_when_ipopt_reads_them(monkeypatch):
    """With IPOPT's ``warm_start_init_point`` the start's constraint multipliers are
    read: a Richardson solve (framed levels, whose unit-director rows carry multipliers)
    started from its own converged levels is converged where it starts, alone and in a
    batch.  Without them IPOPT reads zero multipliers and has to iterate."""
    import rodopt.nlp.richardson as rich

    warm = {"warm_start_init_point": "yes"}
    first = R.solve(twisted_clamps(0.2), 8, richardson=2)
    again = R.solve(twisted_clamps(0.2), 8, richardson=2, initial=first, ipopt=warm)
    batch = R.solve_many([twisted_clamps(0.2)] * 2, 8, richardson=2, initial=first, ipopt=warm, batch=2)
    assert again.success and again.stats.iterations == 0
    assert [b.stats.iterations for b in batch] == [0, 0] and batch[0].stats.extra["batch"]["alone"] is None
    monkeypatch.setattr(rich, "levels_multipliers", lambda *args: None)
    zeros = R.solve(twisted_clamps(0.2), 8, richardson=2, initial=first, ipopt=warm)
    assert zeros.success and zeros.stats.iterations >= 1
