"""The peers of the speed-vs-error study solve the same problems correctly (against the
closed forms), so that the timings compare like with like."""
import numpy as np
import pytest
from helpers import TIP_ALPHA2

import rodopt as R
from rodopt.references import peers as _peers

TIP = TIP_ALPHA2[:2]  # α = 2, elliptic integrals


@pytest.mark.parametrize("tol,cap", [(1e-4, 1e-5), (1e-8, 1e-10)])
def test_solve_bvp_cantilever(tol, cap):
    # measured 1.3e-6 and 1.1e-11 (results/speed-vs-error.md)
    assert np.linalg.norm(_peers.cantilever_solve_bvp(2.0, tol) - TIP) < cap


def test_slsqp_minimises_rodopts_discrete_energy():
    """SLSQP on the same discrete energy reaches rodopt's discrete tip (not the
    continuum one): the peer and rodopt solve one problem."""
    tip, _ = _peers.cantilever_slsqp(2.0, 20)
    res = R.solve(R.Scene(R.Rod(), R.Clamp(), R.Free(force=(0, -2.0, 0))), 20)
    assert np.linalg.norm(tip - res.tip[:2]) < 1e-6  # SLSQP ftol 1e-12 on an O(1) energy


def test_kirchhoff_solve_bvp_helix():
    """The 3D peer (13-state Kirchhoff collocation) reproduces the exact helix: shape
    and internal force n(0) = −(start reaction)."""
    prob = R.problem("helix")
    ref, rod = prob.reference, prob.scene.rod
    out = _peers.kirchhoff_solve_bvp(ref, rod.bending, rod.twisting, rod.length, 1e-6)
    assert out["success"]
    assert np.max(np.linalg.norm(out["positions"] - ref.shape(out["s"]), axis=1)) < 1e-8  # measured 1.3e-9
    np.testing.assert_allclose(out["force"], -np.asarray(ref.reactions["start"]["force"]), atol=1e-6)
