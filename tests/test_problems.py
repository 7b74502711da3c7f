"""Regression tests over the named problems (issue 3): each is solved at the N of its
``[regression]`` table and compared with its continuum reference (closed form or
solve_bvp, never rodopt's own output).

The equal-edge discretisation with node clamps is second order, so the fitted order of
the energy and shape errors must be 2 ± 0.15 (a problem file may state another order
with a justification); quantities at round-off level (e.g. the tip of a
position-controlled end) have no order and are only capped.
"""

import numpy as np
import pytest

import rodopt as R
from rodopt.problems.convergence import convergence_table
from rodopt.problems.files import problem_names
from rodopt.problems.registry import load_problem

ROUNDOFF = 1e-10


@pytest.mark.parametrize("name", problem_names())
def test_problem_converges_to_reference(name, order):
    prob = load_problem(name)
    reg = prob.regression
    Ns = reg.get("Ns", [25, 50, 100])
    expected = reg.get("order", 2.0)
    tol = reg.get("order_tol", 0.15)
    table = convergence_table(prob, Ns)
    assert table.all_success, table.statuses
    for q in ("energy", "shape"):
        e = np.array(table.errors[q])
        if reg.get(f"skip_{q}_order") or e[-1] < ROUNDOFF:
            continue
        assert order(Ns, e) == pytest.approx(expected, abs=tol), (q, e)
    assert table.errors["shape"][-1] < reg.get("shape_cap", 1e-3)
    for q in ("energy", "tip", "reaction"):
        if f"{q}_cap" in reg:
            assert table.errors[q][-1] < reg[f"{q}_cap"], q


def test_every_problem_has_description_and_reference():
    names = problem_names()
    assert len(names) >= 7
    for n in names:
        p = load_problem(n)
        assert p.description and p.reference is not None and p.reference.source


def test_euler_pinned_load_from_reaction(order):
    """The Euler load P = 4K(k)²B/L² comes out of the pin reaction (issue 3)."""
    prob = load_problem("euler-pinned", delta=0.5)
    P = prob.reference.reactions["start"]["force"][0]
    Ns = [50, 100, 200]
    errs = [abs(prob.solve(N).reactions["start"].force[0] - P) / P for N in Ns]
    assert order(Ns, errs) == pytest.approx(2.0, abs=0.15)
    assert errs[-1] < 1e-4


def test_euler_clamped_published_values():
    """Δ/L = 0.1: P = 41.57025579, bending energy 4.050408892, mid-span 0.1949243114."""
    res = load_problem("euler-clamped").solve(400)
    assert -res.reactions["end"].force[0] == pytest.approx(41.57025579, rel=1e-4)
    assert res.bending_energy == pytest.approx(4.050408892, rel=1e-4)
    assert res.positions[200, 1] == pytest.approx(0.1949243114, rel=1e-4)


def test_euler_pinned_large_shortening_by_continuation():
    """Δ/L up to 1, followed by continuation in Δ from the default start at Δ = 0.3.  At
    Δ = L the pins coincide and the shape is unique only up to a rotation about them, so
    energy and load are compared there, the shape elsewhere."""
    deltas = [0.3, 0.5, 0.7, 0.9, 1.0]
    branch = R.continuation(lambda d: load_problem("euler-pinned", delta=d).scene, deltas, N=200)
    assert branch.complete, branch.message
    assert np.allclose(branch.parameter, deltas)
    assert branch.verdict[:4] == ["stable"] * 4
    for d, res in zip(branch.parameter, branch.results):
        prob = load_problem("euler-pinned", delta=d)
        c = prob.compare(res)
        assert c.energy_relative < 1e-3, d  # ≈ 1e-4 at N = 200 (second order)
        P_ref = np.linalg.norm(prob.reference.reactions["start"]["force"])
        assert np.linalg.norm(res.reactions["start"].force) == pytest.approx(P_ref, rel=1e-3)
        if d != 1.0:
            assert c.shape_error < 1e-3, d


def test_euler_pinned_beyond_crossing_is_unstable():
    """Past Δ = L (pins crossed) the first-mode elastica is an in-plane saddle: rodopt
    converges to it from the reference shape and says so, with the eigenvalue of the
    reference's independent Ritz analysis."""
    prob = load_problem("euler-pinned", delta=1.3)
    res = prob.solve(200, initial="reference")
    assert res.success and prob.compare(res).shape_error < 1e-3
    assert res.stability.verdict == "unstable"
    assert res.stability.smallest == pytest.approx(prob.reference.stability_eigenvalue(), rel=2e-3)


@pytest.mark.parametrize("name,params", [
    ("cantilever-tip-load", {"alpha": 5.0}), ("euler-pinned", {"delta": 0.5}),
    ("euler-clamped", {}), ("clamped-s-curve", {}), ("clamped-loop", {}),
])
def test_smallest_eigenvalue_matches_reference(name, params):
    """The reduced-Hessian eigenvalue (L² metric) against the reference's Ritz estimate of
    the continuum in-plane second variation; both O(h²)/spectrally accurate."""
    prob = load_problem(name, **params)
    res = prob.solve(200)
    ref_eig = prob.reference.stability_eigenvalue()
    assert res.stability.smallest == pytest.approx(ref_eig, rel=3e-3)
    assert res.stability.verdict == ("stable" if ref_eig > 0 else "unstable")


def test_overrides_and_errors(tmp_path):
    p = load_problem("cantilever-tip-load", alpha=5.0)
    assert p.parameters["alpha"] == 5.0
    assert np.allclose(p.scene.end.force, (0, -5.0, 0), atol=1e-12)
    with pytest.raises(ValueError, match=r"cantilever-tip-load\.toml: unknown parameter 'beta'"):
        load_problem("cantilever-tip-load", beta=1.0)
    with pytest.raises(ValueError, match=r"unknown problem 'no-such-problem'"):
        load_problem("no-such-problem")
    bad = tmp_path / "bad.toml"
    bad.write_text('description = "x"\n[rod]\nlength = 1.0\nstiffness = 2.0\n')
    with pytest.raises(ValueError, match=r"bad\.toml: rod: unknown key 'stiffness'"):
        load_problem(str(bad))
    bad.write_text('description = "x"\n[start]\ntype = "clamp"\nposition = "origin"\n')
    with pytest.raises(ValueError, match=r"bad\.toml: start\.position: expected a list"):
        load_problem(str(bad))
    bad.write_text('description = "x"\n[end]\ntype = "free"\nforce = [0, "__import__(1)", 0]\n')
    with pytest.raises(ValueError, match=r"bad\.toml: end\.force\[1\]: .* not a plain arithmetic"):
        load_problem(str(bad))
    bad.write_text('description = "x"\ncolour = "red"\n')
    with pytest.raises(ValueError, match=r"bad\.toml: unknown key 'colour'"):
        load_problem(str(bad))
    bad.write_text('description = "x"\n[end]\ntype = "hinge"\n')
    with pytest.raises(ValueError, match=r"bad\.toml: end\.type: expected 'clamp', 'pin' or 'free'"):
        load_problem(str(bad))
    bad.write_text('description = "x"\n[parameters]\na = "two"\n')
    with pytest.raises(ValueError, match=r"bad\.toml: parameters\.a: expected a number"):
        load_problem(str(bad))
    bad.write_text("description = \n")
    with pytest.raises(ValueError, match=r"bad\.toml: not valid TOML"):
        load_problem(str(bad))


def test_user_problem_file(tmp_path):
    f = tmp_path / "mine.toml"
    f.write_text("""
description = "my cantilever"
[parameters]
P = 1.0
[rod]
length = 2.0
bending = 4.0
[end]
type = "free"
force = [0, "-P", 0]
[reference]
function = "cantilever_tip_load"
[reference.args]
alpha = "P*2.0**2/4.0"
L = 2.0
B = 4.0
""")
    prob = R.problem(str(f))
    res = prob.solve(100)
    assert res.success and prob.compare(res).tip_error < 1e-4


def test_physical_units_equal_nondimensional():
    """The steel wire in SI units equals the unit cantilever with α = PL²/B after scaling
    (rodopt nondimensionalises internally: same NLP, same iterates)."""
    wire = load_problem("steel-wire")
    L, B, P = wire.parameters["L"], wire.parameters["B"], wire.parameters["P"]
    unit = load_problem("cantilever-tip-load", alpha=P * L**2 / B)
    a, b = wire.solve(100), unit.solve(100)
    assert a.stats.iterations == b.stats.iterations
    assert np.allclose(a.positions / L, b.positions, rtol=1e-9, atol=1e-12)
    assert a.energy * L / B == pytest.approx(b.energy, rel=1e-9)
    assert np.allclose(a.reactions["start"].force * L**2 / B, b.reactions["start"].force,
                       rtol=1e-9, atol=1e-10)
