"""Continuation branches against continuum references along the whole branch, and the
snap-through fold located by pseudo-arclength continuation (issue 4)."""
import math

import numpy as np
import pytest
from helpers import second_order_cap

import rodopt as R
import rodopt.references as ref
from rodopt.analysis.arclength import arclength_continuation

ROD = R.Rod()


def test_cantilever_branch_matches_bisshopp_drucker():
    """Energy and tip along α = PL²/B from 0.5 to 20 against the elliptic-integral
    reference, at every point of the branch.  Caps tied to the order: the branch is
    followed at N = 100 and N = 200, and at each α the N = 200 error must be the N = 100
    error divided by 2^(2 ± 0.1) (second order; measured 1.98–2.00 for both quantities
    over the whole branch), i.e. C·h² with C from the coarser level's error."""
    alphas = [0.5, 1, 2, 4, 7, 10, 14, 20]
    errors = {}
    for N in (100, 200):
        branch = R.continuation(lambda a: R.Scene(ROD, R.Clamp(), R.Free(force=(0, -a, 0))), alphas, N=N)
        assert branch.complete and all(branch.stable)
        assert np.allclose(branch.parameter, alphas)
        exact = [ref.cantilever_tip_load(a) for a in alphas]
        errors[N] = [(np.linalg.norm(tip - c.tip), abs(E - c.energy))
                     for c, E, tip in zip(exact, branch.energy, branch.tip)]
    for a, coarse, fine in zip(alphas, errors[100], errors[200]):
        for what, e1, e2 in zip(("tip", "energy"), coarse, fine):
            assert 0 < e2 and math.log2(e1 / e2) == pytest.approx(2.0, abs=0.1), (a, what, e1, e2)


def test_clamped_loop_branch_in_gap():
    """The loop between clamps, following the gap g = −x_end from 0.1 to 0.4 L; the
    reference follows the same branch with solve_bvp from its previous solution."""
    gaps = [0.1, 0.15, 0.2, 0.3, 0.4]
    start = R.problem("clamped-loop")
    def scene(g):
        return R.Scene(ROD, R.Clamp(), R.Clamp(position=(-g, 0, 0)))
    branch = R.continuation(scene, gaps, N=200, initial=start.reference.shape)
    assert branch.complete
    prev = start.reference
    for g, res in zip(gaps, branch.results):
        prev = ref.planar_elastica((-g, 0.0), 2 * math.pi, guess=prev.angle,
                                   force_guess=tuple(prev.reactions["end"]["force"][:2]))
        assert res.energy == pytest.approx(prev.energy, rel=2e-3)  # O(h²), N = 200
        assert np.allclose(res.reactions["end"].force, prev.reactions["end"]["force"], atol=0.05)
        assert res.stability.verdict == ("stable" if prev.stability_eigenvalue() > 0 else "unstable")


def _arch(beta):
    return R.Scene(ROD, R.Clamp(), R.Clamp(position=(0.9, 0, 0), tangent=(math.cos(beta), math.sin(beta), 0)))


def _reference_fold() -> float:
    """The fold of the reference branch: follow it with solve_bvp towards the fold and
    extrapolate the Ritz eigenvalue, which vanishes like √(β_f − β), linearly in λ²."""
    prev = None
    pts = []
    for b in (0, 10, 20, 28, 31, 32, 32.3, 32.34, 32.355):
        g = prev.angle if prev is not None else (lambda s: 0.8 * np.sin(2 * np.pi * s))
        fg = tuple(prev.reactions["end"]["force"][:2]) if prev is not None else (-41.6, 0.0)
        prev = ref.planar_elastica((0.9, 0.0), math.radians(b), guess=g, force_guess=fg)
        pts.append((b, prev.stability_eigenvalue()))
    (b1, l1), (b2, l2) = pts[-2:]
    return b2 + l2**2 * (b2 - b1) / (l1**2 - l2**2)


def test_snap_through_fold(order):
    """A buckled clamped strut (Δ = 0.1 L) whose end tangent is rotated by β snaps at a
    fold; arclength continuation passes it, labels the branch beyond it unstable in the
    plane, and locates the fold with an O(N⁻²) error.  (In 3D, with C = B, the arch with a
    rotated end is unstable out of the plane already: the planar snap-through is the
    in-plane verdict, ``stability.in_plane``.)"""
    bf = _reference_fold()
    Ns = [40, 80, 160]
    folds = []
    for N in Ns:
        br = arclength_continuation(_arch, 0.0, 1.0, N=N, ds=0.05, ds_max=0.1)
        assert br.complete and len(br.folds) == 1
        folds.append(math.degrees(br.folds[0]))
        k = int(np.argmax(br.parameter))
        plane = [r.stability.in_plane.verdict for r in br.results]
        assert all(v == "stable" for v in plane[:k - 1])
        assert all(v == "unstable" for v in plane[k + 1:])
    errs = [abs(f - bf) for f in folds]
    assert order(Ns, errs) == pytest.approx(2.0, abs=0.2)
    # C·h² with C from the N = 40 error against the reference fold (≈ 0.011° at N = 160)
    assert errs[-1] <= second_order_cap(Ns, errs, slack=0.2)
    # Richardson on the two finest folds agrees with the reference to ~1e-4 degrees
    assert folds[-1] + (folds[-1] - folds[-2]) / 3 == pytest.approx(bf, abs=5e-4)
