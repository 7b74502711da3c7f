"""Richardson extrapolation over N, 2N, 4N (issue 7) against the elliptic-integral tip of
the α = 2 cantilever.  The error expansion is a₂h² + a₃h³ + O(h⁴) (the h³ term from the
straight half edge at the free end), so two levels give order 3 and three levels order 4."""
import numpy as np
import pytest

import rodopt as R

TIP = np.array([0.839358279175, -0.493457480397])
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
