"""``rodopt.nlp.numeric.call``: numeric CasADi calls through function buffers give what
``Function.call`` gives (exactly: the same evaluation on the same numbers), one call's
statistics, and CasADi's errors."""
import casadi as ca
import numpy as np
import pytest

from rodopt.nlp import numeric


def _nlp():
    x, p = ca.SX.sym("x", 2), ca.SX.sym("p")
    return ca.nlpsol("t", "ipopt", {"x": x, "p": p, "f": (x[0] - p) ** 2 + x[1] ** 2, "g": x[0] + x[1]},
                     {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes"})


def test_mapped_function_matches_call():
    x, p = ca.SX.sym("x", 3), ca.SX.sym("p", 2)
    f = ca.Function("f", [x, p], [ca.vertcat(ca.sin(x) * p[0], ca.sumsqr(x) + p[1])]).map(4)
    rng = np.random.default_rng(0)
    X, P = rng.normal(size=(4, 3)), rng.normal(size=(4, 2))  # one row per point
    ref = np.asarray(f(X.T, P.T))  # (4 rows, 4 points) through DMs
    (out,) = numeric.call(f, [X, P])
    np.testing.assert_array_equal(out.reshape(4, -1).T, ref)


def test_nlpsol_matches_call_and_reports_this_call():
    S = _nlp()
    args = [np.zeros(2), np.array([1.0]), np.full(2, -np.inf), np.full(2, np.inf), np.array([-1.0]),
            np.array([1.0]), None, None]
    ref = S.call([ca.DM() if a is None else ca.DM(a) for a in args])
    for _ in range(3):
        (x, lam), st = numeric.call(S, args, (0, 4), stats=True)
        assert st["return_status"] == "Solve_Succeeded"
        assert st["iter_count"] == S.stats()["iter_count"] > 0
        # a buffer's memory accumulates its counters over calls: they are left out
        assert not any(k.startswith(numeric.CUMULATIVE) for k in st)
    np.testing.assert_array_equal(x, ref[0].full().ravel())
    np.testing.assert_array_equal(lam, ref[4].full().ravel())


def test_errors():
    S = _nlp()
    good = [np.zeros(2), np.array([1.0]), np.full(2, -1.0), np.full(2, 1.0), np.array([-1.0]), np.array([1.0]),
            None, None]
    with pytest.raises(ValueError, match="input p has 1 entries, got 2"):
        numeric.call(S, [good[0], np.zeros(2), *good[2:]])
    with pytest.raises(ValueError, match="expected 8 inputs"):
        numeric.call(S, good[:6])
    bad = list(good)
    bad[2], bad[3] = np.full(2, 1.0), np.full(2, 0.0)  # lbx > ubx: IPOPT refuses the problem
    numeric.call(S, good, (0,), stats=True)  # a call that succeeds first: its memory has statistics
    with pytest.raises(RuntimeError) as info:
        numeric.call(S, bad, (0,), stats=True)
    assert info.value.ipopt_stats == {}  # not the earlier call's


def test_a_sparse_output_is_refused():
    """The callers read an output's stored entries as its dense matrix: a sparse output
    would be read wrong, so it is refused."""
    x = ca.SX.sym("x", 2)
    f = ca.Function("diag", [x], [ca.diag(x)])  # 2×2 with 2 stored entries
    with pytest.raises(ValueError, match="dense outputs only"):
        numeric.call(f, [np.ones(2)])
