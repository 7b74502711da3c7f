"""Point loads and interior supports (issue 13): nodes are placed at the points, with
edges equal within each span between them.  References: linear beam theory at loads so
small that the nonlinear correction (relative (PL²/B)²) is far below the tolerances, and
global equilibrium.  Second order is measured where the points are not on a uniform mesh."""
from __future__ import annotations

import numpy as np
import pytest

import rodopt as R
from rodopt.nlp.structure import span_counts

ROD = R.Rod()


def _order(errors, Ns) -> float:
    return float(-np.polyfit(np.log(Ns), np.log(errors), 1)[0])


def test_span_counts_put_nodes_at_the_points():
    assert span_counts([0.5, 0.5], 20) == [10, 10]
    assert span_counts([0.3, 0.7], 10) == [3, 7]
    c = span_counts([0.31, 0.69], 41)
    assert sum(c) == 41 and min(c) >= 1 and abs(c[0] - 0.31 * 41) <= 1
    with pytest.raises(ValueError, match=r"cannot put a node at each of the 2 interior points"):
        span_counts([0.2, 0.3, 0.5], 2)


def _simply_supported(P: float, at: float) -> R.Scene:
    return R.Scene(ROD, R.Pin(), R.Pin(position=(1, 0, 0), slide=(1, 0, 0)),
                   loads=(R.PointLoad(at=at, force=(0, -P, 0)),))


@pytest.mark.parametrize("at", [0.5, 0.31])
def test_point_load_on_a_simply_supported_beam(at):
    """δ(a) = P a² b²/(3 B L) at the load (a + b = L; Timoshenko), P = 1e-4 so that the
    nonlinear correction is ~1e-8 relative; the reactions are P b/L and P a/L.  At
    at = 0.31 the spans are unequal (N = 23, 47, 95: no uniform mesh has a node there)
    and the error still falls at second order."""
    P = 1e-4
    a, b = at, 1 - at
    exact = P * a * a * b * b / 3.0
    Ns = (20, 40, 80) if at == 0.5 else (23, 47, 95)
    errs = []
    for N in Ns:
        res = R.solve(_simply_supported(P, at), N)
        assert res.success
        j = res.solution.structure.point_loads[0]
        assert res.arclengths[j] == pytest.approx(at, abs=1e-14)
        errs.append(abs(-res.positions[j, 1] - exact) / exact)
        np.testing.assert_allclose(res.reactions["start"].force[1], P * b, rtol=1e-6)
        np.testing.assert_allclose(res.reactions["end"].force[1], P * a, rtol=1e-6)
    assert errs[-1] < 2e-3
    assert _order(errs, Ns) == pytest.approx(2.0, abs=0.2)


def test_richardson_with_a_point_load():
    """The spans double with N, so the N-mesh nodes are 2N-mesh nodes: Richardson works,
    and its error at N = 12 is far below plain N = 24's."""
    P, at = 1e-4, 0.31
    exact = P * at**2 * (1 - at) ** 2 / 3.0
    rich = R.solve(_simply_supported(P, at), 12, richardson=2)
    plain = R.solve(_simply_supported(P, at), 24)
    j, jp = rich.solution.structure.point_loads[0], plain.solution.structure.point_loads[0]
    assert rich.success and rich.arclengths[j] == pytest.approx(at, abs=1e-14)
    assert abs(-rich.positions[j, 1] - exact) < 0.2 * abs(-plain.positions[jp, 1] - exact)


def test_continuous_beam_middle_reaction():
    """Two equal spans (pins at the ends, a roller in the middle) under a uniform load
    q: the middle support carries 5/8 q L (Clapeyron's three moments), the ends 3/16 q L
    each; q = 0.01, second order towards it."""
    q = 0.01
    sc = R.Scene(ROD, R.Pin(), R.Pin(position=(1, 0, 0), slide=(1, 0, 0)), loads=(R.UniformLoad((0, -q, 0)),),
                 supports=(R.PointSupport(at=0.5, position=(0.5, 0, 0), slide=(1, 0, 0)),))
    errs, Ns = [], (10, 20, 40)
    for N in Ns:
        res = R.solve(sc, N)
        assert res.success
        errs.append(abs(res.reactions["support1"].force[1] - 0.625 * q))
        total = sum(r.force for r in res.reactions.values())
        np.testing.assert_allclose(total, [0, q, 0], atol=1e-12)  # global balance
        np.testing.assert_allclose(res.reactions["start"].force[1], 3 / 16 * q, rtol=0.02)
    assert _order(errs, Ns) == pytest.approx(2.0, abs=0.2)


def test_interior_support_checks():
    with pytest.raises(ValueError, match=r"PointSupport\.at must be strictly between 0 and the rod length"):
        R.Scene(ROD, R.Pin(), R.Free(), supports=(R.PointSupport(at=1.0),))
    with pytest.raises(ValueError, match=r"PointLoad\.at must be strictly between"):
        R.Scene(ROD, R.Clamp(), R.Free(), loads=(R.PointLoad(at=0.0, force=(0, -1, 0)),))
    with pytest.raises(ValueError, match=r"degenerate scene: the supports at arc lengths 0 and 0\.5"):
        R.Scene(ROD, R.Pin(), R.Pin(position=(1, 0, 0), slide=(1, 0, 0)),
                supports=(R.PointSupport(at=0.5, position=(0.5, 0, 0)),))
    with pytest.raises(ValueError, match=r"infeasible scene: the supports at arc lengths 0 and 0\.5"):
        R.Scene(ROD, R.Pin(), R.Free(), supports=(R.PointSupport(at=0.5, position=(0.6, 0, 0)),))
    with pytest.raises(ValueError, match=r"need length_mode='equal'"):
        R.solve(_simply_supported(1e-3, 0.5), 10, length_mode="total")
