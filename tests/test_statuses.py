"""Every rodopt status, forced end to end where a scene or an IPOPT option can force it,
and IPOPT's return strings through ``rodopt.nlp.status.from_ipopt`` (issue 5).

``interrupted`` cannot be forced through ``solve``: Ctrl-C during IPOPT propagates as
``KeyboardInterrupt`` by design (``solve`` re-raises it; ``continuation`` turns it into a
partial branch, tested below), and IPOPT's ``User_Requested_Stop`` needs an intermediate
callback, which ``solve`` does not expose.  It is tested through the mapping only.
"""

import numpy as np
import pytest

import rodopt as R
from rodopt.nlp import status as S
from rodopt.nlp.assemble import FEASIBILITY_TOL

ROD = R.Rod()
CANT = R.Scene(ROD, R.Clamp(), R.Free(force=(0, -2, 0)))
CLAMPED = R.Scene(ROD, R.Clamp(), R.Clamp(position=(0.5, 0.3, 0), tangent=(0, 1, 0)))

#: every IPOPT ApplicationReturnStatus string (IpReturnCodes.inc) and its rodopt status
IPOPT_STRINGS = {
    "Solve_Succeeded": "converged",
    "Solved_To_Acceptable_Level": "inaccurate",
    "Feasible_Point_Found": "inaccurate",
    "Maximum_Iterations_Exceeded": "max_iter",
    "Infeasible_Problem_Detected": "infeasible",
    "Not_Enough_Degrees_Of_Freedom": "infeasible",
    "Diverging_Iterates": "diverged",
    "Restoration_Failed": "failed",
    "Search_Direction_Becomes_Too_Small": "failed",
    "Error_In_Step_Computation": "failed",
    "Invalid_Number_Detected": "invalid_number",
    "User_Requested_Stop": "interrupted",
    "Maximum_CpuTime_Exceeded": "time_limit",
    "Maximum_WallTime_Exceeded": "time_limit",
    "Invalid_Problem_Definition": "error",
    "Invalid_Option": "error",
    "Unrecoverable_Exception": "error",
    "NonIpopt_Exception_Thrown": "error",
    "Insufficient_Memory": "error",
    "Internal_Error": "error",
    "unknown": "error",  # what solve() passes when CasADi reports no status
}

#: a phrase of each status's advice, so that a test fails if a message loses its hint
ADVICE = {
    "converged": "KKT conditions hold",
    "inaccurate": "loosen tol",
    "max_iter": "raise max_iter",
    "infeasible": "locally infeasible",
    "diverged": "iterates diverged",
    "failed": "could not make progress",
    "invalid_number": "NaN or Inf",
    "interrupted": "interrupted",
    "time_limit": "max_wall_time",
    "error": "internal error",
    "mixed_branches": "different equilibria",
}


# --- the mapping -----------------------------------------------------------------

@pytest.mark.parametrize("ipopt,name", sorted(IPOPT_STRINGS.items()))
def test_from_ipopt_maps_every_return_string(ipopt, name):
    st = S.from_ipopt(ipopt, "detail text")
    assert st.name == name and st.ipopt == ipopt
    assert st.success == (name == "converged")
    assert ADVICE[name] in st.message
    assert st.message.endswith(f"(detail text) [IPOPT: {ipopt}]")


def test_every_status_has_advice_and_a_mapping_test():
    assert set(ADVICE) == set(R.STATUSES)
    # mixed_branches is decided by rodopt (Richardson levels on two branches), never by IPOPT
    assert set(IPOPT_STRINGS.values()) == set(R.STATUSES) - {"mixed_branches"}
    for name in R.STATUSES:
        st = S.make(name, "why")
        assert st.name == name and st.message.endswith("(why)") and ADVICE[name] in st.message
    with pytest.raises(ValueError, match=r"unknown status 'nope'"):
        S.make("nope")


# --- end to end ------------------------------------------------------------------

def hairpin_guess():
    """Nodes out and straight back: adjacent edges at exactly 180° after resampling."""
    return np.array([[0.0, 0.0, 0.0], [0.5, 0.0, 0.0], [0.0, 0.0, 0.0]])


def branch_factor_zero():
    """Richardson with a zero branch tolerance: any difference between the levels counts
    as two branches, so the result must be ``mixed_branches``."""
    from rodopt.nlp import richardson
    old = richardson.BRANCH_FACTOR
    richardson.BRANCH_FACTOR = 0.0
    try:
        return R.solve(CANT, N=20, richardson=2)
    finally:
        richardson.BRANCH_FACTOR = old


FORCED = {
    "mixed_branches": branch_factor_zero,
    "converged": lambda: R.solve(CANT, N=20),
    "inaccurate": lambda: R.solve(CANT, N=50, ipopt={"tol": 1e-30, "acceptable_iter": 1,
                                                     "acceptable_tol": 1e30}),
    "max_iter": lambda: R.solve(R.Scene(ROD, R.Clamp(), R.Free(force=(0, -20, 0))), N=50, max_iter=1),
    # two edges pointing away from a pin at 0.999 L: the Jacobian of the end position is
    # rank 1 and orthogonal to the residual, a stationary point of the infeasibility
    "infeasible": lambda: R.solve(R.Scene(ROD, R.Pin(), R.Pin(position=(0.999, 0, 0))), N=2,
                                  initial=np.array([[0, 0, 0], [-0.5, 0, 0], [-1, 0, 0.0]])),
    # two edges pointing away from a clamp at 0.999 L: the first Newton step from this
    # degenerate start (rank-1 Jacobian, 90° half-cell kinks) overshoots beyond 1e20
    "diverged": lambda: R.solve(R.Scene(ROD, R.Clamp(), R.Clamp(position=(0.999, 0, 0))), N=2,
                                initial=np.array([[0, 0, 0], [-0.5, 0, 0], [-1, 0, 0.0]])),
    # a tolerance below round-off: IPOPT's step shrinks to nothing
    "failed": lambda: R.solve(CLAMPED, N=50, tol=1e-300, ipopt={"acceptable_iter": 0}),
    # tan² bending is infinite at a 180° turn
    "invalid_number": lambda: R.solve(CANT, N=10, variant="tan", initial=hairpin_guess()),
    "time_limit": lambda: R.solve(CANT, N=50, ipopt={"max_wall_time": 1e-9}),
    # a valid option value IPOPT cannot honour at solve time (no custom linear solver)
    "error": lambda: R.solve(CANT, N=20, ipopt={"linear_solver": "custom"}),
}
IPOPT_OF = {"converged": "Solve_Succeeded", "inaccurate": "Solved_To_Acceptable_Level",
            "max_iter": "Maximum_Iterations_Exceeded", "infeasible": "Infeasible_Problem_Detected",
            "diverged": "Diverging_Iterates", "failed": "Search_Direction_Becomes_Too_Small",
            "invalid_number": "Invalid_Number_Detected", "time_limit": "Maximum_WallTime_Exceeded",
            "error": "Invalid_Option", "mixed_branches": "Solve_Succeeded"}


def test_every_status_but_interrupted_is_forced():
    assert set(FORCED) == set(R.STATUSES) - {"interrupted"}


@pytest.mark.parametrize("name", sorted(FORCED))
def test_forced_status(name):
    res = FORCED[name]()
    assert res.status == name and res.stats.ipopt_status == IPOPT_OF[name]
    assert res.success == (name == "converged")
    assert ADVICE[name] in res.message and f"[IPOPT: {IPOPT_OF[name]}]" in res.message
    if res.success:
        assert np.all(np.isfinite(res.positions)) and res.stats.max_violation <= FEASIBILITY_TOL
        assert res.stability.verdict == "stable"
    else:
        assert res.stability.verdict == "unknown" and res.stability.reason == name
        # a failure carries either the finite last iterate or NaN everywhere, never a mix
        X = res.positions
        assert np.all(np.isfinite(X)) or np.all(np.isnan(X))
        assert np.isfinite(res.energy) == bool(np.all(np.isfinite(X)))


def test_cpu_time_limit():
    res = R.solve(CANT, N=50, ipopt={"max_cpu_time": 1e-9})
    assert res.status == "time_limit" and res.stats.ipopt_status == "Maximum_CpuTime_Exceeded"


def test_converged_with_violated_constraints_is_inaccurate():
    """IPOPT's own Solve_Succeeded at loose tolerances is not a rodopt success: the
    constraint violation is checked against FEASIBILITY_TOL afterwards."""
    res = R.solve(CLAMPED, N=10, ipopt={"tol": 1e-1, "constr_viol_tol": 1e-1, "dual_inf_tol": 1e3,
                                        "compl_inf_tol": 1.0})
    assert res.stats.ipopt_status == "Solve_Succeeded"
    assert not res.success and res.status == "inaccurate"
    assert res.stats.max_violation > FEASIBILITY_TOL
    assert f"> {FEASIBILITY_TOL:g}" in res.message
    # the independent check agrees: the end misses its clamp by more than the tolerance
    miss = np.linalg.norm(res.tip - np.asarray(CLAMPED.end.position))
    assert miss > FEASIBILITY_TOL


def test_framed_hairpin_gives_invalid_number_not_nan_success():
    """A 180° turn in a framed guess: the Bishop transport is undefined (NaN directors)."""
    sc = R.Scene(ROD, R.Clamp(), R.Clamp(position=(0, 0.3, 0), tangent=(-1, 0, 0), turns=0.5))
    with np.errstate(invalid="ignore"):
        res = R.solve(sc, N=10, initial=hairpin_guess())
    assert res.status == "invalid_number" and not res.success
    assert "180°" in res.message
    # the default guess solves the same scene
    assert R.solve(sc, N=10).success


# --- fault handling --------------------------------------------------------------

def test_keyboard_interrupt_in_continuation_returns_partial_branch():
    calls = []

    def make_scene(P):
        calls.append(P)
        if len(calls) == 4:
            raise KeyboardInterrupt
        return R.Scene(ROD, R.Clamp(), R.Free(force=(0, -P, 0)))

    branch = R.continuation(make_scene, [1.0, 2.0, 3.0, 4.0, 5.0], N=30)
    assert not branch.complete
    assert branch.message.startswith("interrupted")
    assert list(branch.parameter) == [1.0, 2.0, 3.0]
    assert all(r.success for r in branch.results) and len(branch.energy) == 3
    # the process stays usable: the next solve works and matches the branch point
    res = R.solve(make_scene(2.0), N=30)
    assert res.success
    assert res.energy == pytest.approx(branch.energy[1], rel=1e-9)  # same NLP, tol 1e-10


def test_keyboard_interrupt_in_arclength_continuation_returns_partial_branch():
    calls = []

    def make_scene(P):
        calls.append(P)
        if len(calls) > 12:
            raise KeyboardInterrupt
        return R.Scene(ROD, R.Clamp(), R.Free(force=(0, -P, 0)))

    branch = R.arclength_continuation(make_scene, 1.0, 3.0, N=30, ds=0.05)
    assert not branch.complete and branch.message.startswith("interrupted")
    assert len(branch.results) >= 1 and all(r.success for r in branch.results)
    assert R.solve(CANT, N=30).success  # the process stays usable


def test_nodes_too_far_for_double_precision_are_never_a_success():
    """``too_far``: nodes whose float64 spacing (4ε|x|) exceeds FEASIBILITY_TOL · L cannot
    hold the rows rodopt checks, so such a point is not a success: the bound is
    FEASIBILITY_TOL / (4ε) ≈ 1.1e8 rod lengths, for one result (N+1, 3) or K of them
    (K, N+1, 3) with their lengths (K,); NaN nodes are left to the finiteness check."""
    from rodopt.nlp.assemble import NODE_ROUNDOFF, too_far

    bound = FEASIBILITY_TOL / (4.0 * np.finfo(float).eps)
    assert NODE_ROUNDOFF == 4.0 * np.finfo(float).eps and 1.0e8 < bound < 1.2e8
    L = 2.5
    X = np.zeros((5, 3))
    for reach, far in ((0.0, False), (1e7, False), (0.99 * bound, False), (1.01 * bound, True), (1e17, True)):
        X[2, 1] = -reach * L
        assert bool(too_far(X, L)) is far
    many = np.zeros((3, 5, 3))
    many[1, 4, 0] = 2.0 * bound
    many[2, 0, 2] = np.nan
    assert too_far(many, np.array([1.0, 1.0, 1.0])).tolist() == [False, True, False]
    status = S.make("unrepresentable", "nodes up to 4e+08 L from the origin")
    assert status.name == "inaccurate" and not status.success and "zero mode" in status.message
