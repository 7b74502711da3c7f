"""Property: over random valid scenes a reported success is always a finite, feasible
point, checked independently of rodopt's own post-check, and every solve is bounded in
time (issue 5).

Scenes: cantilevers under random 3D tip loads, with distributed loads, clamped–clamped
(random reachable end point, tangents and turns), clamped–pinned, pinned–pinned, and
a sliding clamp; random length, stiffnesses and N.  Examples are derandomized (fixed
seed), so a failure reproduces.

A failed solve is allowed (it must then say so), but a solver that seldom converged
would pass every example, so the share of successes per kind of scene is asserted too
(``MIN_SUCCESS``): all of them for the load-controlled cantilevers, whose equilibrium
branch is continuous from the unloaded rod that the default guess starts on; 80 % for
the position-controlled kinds, whose random end points, tangents and turns give several
equilibria and poor starts.  Today every example of every kind converges (25/25), so
the 80 % leaves room for a few hard examples on another IPOPT release, not for a bug.
"""
import math
import time

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

import rodopt as R
from rodopt.nlp.assemble import FEASIBILITY_TOL

SOLVE_SECONDS = 20.0  # wall-time bound per solve (measured ≤ 0.3 s for these sizes)


def unit_vectors(planar):
    """Uniform on the sphere (azimuth and height, no rejection), or on the xy circle."""
    def to_vector(az_z):
        az, z = az_z
        z = 0.0 if planar else z
        r = math.sqrt(1.0 - z * z)
        return np.array([r * math.cos(az), r * math.sin(az), z])
    return st.tuples(st.floats(0.0, 2 * math.pi), st.floats(-1.0, 1.0)).map(to_vector)


KINDS = ["cantilever", "heavy", "clamped", "clamp-pin", "pinned", "sliding"]
EXAMPLES = 25
#: the least share of the examples of each kind that must converge (see the docstring)
MIN_SUCCESS = {"cantilever": 1.0, "heavy": 1.0, "clamped": 0.8, "clamp-pin": 0.8, "pinned": 0.8,
               "sliding": 0.8}


@st.composite
def scenes(draw, kind):
    planar = draw(st.booleans())
    unit = unit_vectors(planar)
    L = draw(st.floats(0.5, 2.0))
    B = draw(st.floats(0.5, 2.0))
    rod = R.Rod(L, B, B * draw(st.floats(0.3, 3.0)))
    force = draw(unit) * draw(st.floats(0.0, 20.0)) * B / L**2
    load = R.UniformLoad(draw(unit) * draw(st.floats(0.0, 30.0)) * B / L**3)
    start = R.Clamp(tangent=draw(unit))
    # reachable: strictly inside the ball of radius L around the start
    end_at = draw(unit) * draw(st.floats(0.1, 0.95)) * L
    turns = draw(st.floats(-3.0, 3.0))
    if kind == "cantilever":
        sc = R.Scene(rod, start, R.Free(force=force))
    elif kind == "heavy":
        sc = R.Scene(rod, start, R.Free(force=force), loads=(load,))
    elif kind == "clamped":
        sc = R.Scene(rod, start, R.Clamp(position=end_at, tangent=draw(unit), turns=turns))
    elif kind == "clamp-pin":
        sc = R.Scene(rod, start, R.Pin(position=end_at, force=force))
    elif kind == "pinned":
        sc = R.Scene(rod, R.Pin(), R.Pin(position=end_at), loads=(load,))
    else:
        sc = R.Scene(rod, start, R.Clamp(position=end_at, tangent=draw(unit), slide=draw(unit),
                                         force=force, turns=turns))
    # N > 2|turns|: a coarser rod cannot carry the twist (per-edge twist < π; see
    # test_unresolvable_twist_is_value_error)
    return sc, draw(st.integers(max(3, math.floor(2 * abs(turns)) + 1), 24))


def end_miss(sup, x, L):
    """Distance of node ``x`` from where support ``sup`` holds it (on its slide line)."""
    v = x - np.asarray(sup.position)
    if sup.slide is not None:
        v = v - np.dot(v, sup.slide) * np.asarray(sup.slide)
    return float(np.linalg.norm(v)) / L


@pytest.mark.parametrize("kind", KINDS)
def test_success_is_always_finite_and_feasible(kind):
    outcomes = []

    @settings(max_examples=EXAMPLES, deadline=None, derandomize=True, database=None,
              suppress_health_check=[HealthCheck.too_slow])
    @given(data=st.data())
    def example(data):
        scene, N = data.draw(scenes(kind))
        outcomes.append(check_one(scene, N))

    example()
    assert len(outcomes) >= EXAMPLES
    assert sum(outcomes) >= MIN_SUCCESS[kind] * len(outcomes), f"{sum(outcomes)}/{len(outcomes)} converged"


def check_one(scene, N) -> bool:
    """Solve one example; if it claims success, check the point independently.  Returns
    whether it succeeded."""
    L = scene.rod.length
    t0 = time.perf_counter()
    res = R.solve(scene, N=N)
    assert time.perf_counter() - t0 < SOLVE_SECONDS
    assert res.status in R.STATUSES and res.message
    event(f"{res.stats.model}: {res.status}")
    if not res.success:
        assert res.stability.verdict.startswith("unknown")
        return False
    X, F = res.positions, res.frames
    assert np.all(np.isfinite(X)) and np.all(np.isfinite(F))
    assert all(math.isfinite(e) for e in (res.energy, res.bending_energy, res.twist_energy))
    # edge lengths: the rows |t|² − 1 = 0 hold to FEASIBILITY_TOL, so | |e| − L/N | ≤ L·tol
    edges = np.linalg.norm(np.diff(X, axis=0), axis=1)
    assert np.max(np.abs(edges - L / N)) <= FEASIBILITY_TOL * L
    # frames orthonormal, first column along its edge (|t| = 1 to tol, d2 normalised)
    assert np.max(np.abs(np.einsum("nij,nik->njk", F, F) - np.eye(3))) <= 2 * FEASIBILITY_TOL
    assert np.max(np.linalg.norm(F[:, :, 0] - np.diff(X, axis=0) / edges[:, None], axis=1)) \
        <= 2 * FEASIBILITY_TOL
    # supports: each position row holds to tol per component, so √3·tol in norm
    for sup, x in ((scene.start, X[0]), (scene.end, X[-1])):
        if not isinstance(sup, R.Free):
            assert end_miss(sup, x, L) <= math.sqrt(3) * FEASIBILITY_TOL
    # the reported energy is the elastic part minus the work of the end loads
    work = sum(np.dot(s.force, x) for s, x in ((scene.start, X[0]), (scene.end, X[-1])))
    if not scene.loads:
        assert math.isclose(res.energy, res.bending_energy + res.twist_energy - work,
                            rel_tol=1e-9, abs_tol=1e-9 * scene.rod.bending / L)
    return True
