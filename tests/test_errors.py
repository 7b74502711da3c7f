"""Bad input raises ValueError naming the field, before IPOPT runs (issues 2 and 5):
rods, supports, scenes, solve options, IPOPT options and problem files, including
non-finite numbers and scenes that cannot have an equilibrium.

Grouping: every test here checks input handling before IPOPT runs (a ValueError with
the message, or a valid extreme input accepted); solves of hard but valid scenes are in
test_hard_cases.py.
"""
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import rodopt as R

ROD = R.Rod()
CANT3 = R.Scene(ROD, R.Clamp(), R.Free(force=(0.3, -2.0, 1.0)))
PROBLEMS = Path(__file__).resolve().parent.parent / "problems"


@pytest.mark.parametrize("kwargs,match", [
    (dict(length=0.0), r"Rod\.length must be > 0"),
    (dict(length=-1.0), r"Rod\.length must be > 0"),
    (dict(bending=-2.0), r"Rod\.bending must be > 0"),
    (dict(twisting=0.0), r"Rod\.twisting must be > 0"),
    (dict(length=math.nan), r"Rod\.length must be finite"),
    (dict(bending=math.inf), r"Rod\.bending must be finite"),
    (dict(length="long"), r"Rod\.length must be a real number"),
])
def test_rod_validation(kwargs, match):
    with pytest.raises(ValueError, match=match):
        R.Rod(**kwargs)


@pytest.mark.parametrize("make,match", [
    (lambda: R.Clamp(tangent=(0, 0, 0)), r"Clamp\.tangent must be a nonzero direction"),
    (lambda: R.Clamp(tangent=(1, 0, 0), normal=(1, 1, 0)), r"Clamp\.normal must be perpendicular"),
    (lambda: R.Clamp(tangent=(1, 0, 0), normal=(1, 0, 0)), r"Clamp\.normal must be perpendicular"),
    (lambda: R.Clamp(position=(0, math.nan, 0)), r"Clamp\.position must be finite"),
    (lambda: R.Clamp(position=(0, 0, 0, 0)), r"Clamp\.position must have 2 or 3 components"),
    (lambda: R.Clamp(turns=math.inf), r"Clamp\.turns must be finite"),
    (lambda: R.Clamp(form="middle"), r"Clamp\.form must be one of"),
    (lambda: R.Pin(slide=(0, 0, 0)), r"Pin\.slide must be a nonzero direction"),
    (lambda: R.Free(force=(math.inf, 0, 0)), r"Free\.force must be finite"),
    (lambda: R.UniformLoad((0, "x", 0)), r"UniformLoad\.force_per_length"),
])
def test_support_validation(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_scene_validation():
    with pytest.raises(ValueError, match=r"Scene\.rod must be a rodopt\.Rod"):
        R.Scene(rod=1.0)
    with pytest.raises(ValueError, match=r"Scene\.end must be a rodopt\.Clamp, Pin or Free"):
        R.Scene(ROD, R.Clamp(), end=(0, 0, 1))
    with pytest.raises(ValueError, match=r"both Free"):
        R.Scene(ROD, R.Free(), R.Free())
    with pytest.raises(ValueError, match=r"infeasible scene: the supports are 1\.5 apart"):
        R.Scene(ROD, R.Clamp(), R.Clamp(position=(1.5, 0, 0)))
    with pytest.raises(ValueError, match=r"infeasible scene"):
        R.Scene(ROD, R.Pin(), R.Pin(position=(0, 2, 0), slide=(1, 0, 0)))
    with pytest.raises(ValueError, match=r"exactly the rod length"):
        R.Scene(ROD, R.Clamp(), R.Clamp(position=(1, 0, 0)))
    with pytest.raises(ValueError, match=r"parallel"):
        R.Scene(ROD, R.Pin(slide=(1, 0, 0)), R.Pin(position=(0.5, 0, 0), slide=(-1, 0, 0)))


def test_solve_validation():
    sc = R.Scene(ROD, R.Clamp(), R.Free(force=(0, -1, 0)))
    for N in (0, 1, -5):
        with pytest.raises(ValueError, match=r"N must be >= 2"):
            R.solve(sc, N=N)
    with pytest.raises(ValueError, match=r"N must be an integer"):
        R.solve(sc, N=10.5)
    with pytest.raises(ValueError, match=r"length_mode must be one of"):
        R.solve(sc, N=10, length_mode="stretchy")
    with pytest.raises(ValueError, match=r"variant must be one of"):
        R.solve(sc, N=10, variant="cos")
    with pytest.raises(ValueError, match=r"tol must be > 0"):
        R.solve(sc, N=10, tol=0.0)
    with pytest.raises(ValueError, match=r"penalty=\(alpha, beta\)"):
        R.solve(sc, N=10, length_mode="penalty", penalty=(3.0, 0.5))
    with pytest.raises(ValueError, match=r"model='planar' cannot represent"):
        R.solve(R.Scene(ROD, R.Clamp(), R.Free(force=(0, 0, 1))), N=10, model="planar")
    with pytest.raises(ValueError, match=r"scene must be a rodopt\.Scene"):
        R.solve("cantilever", N=10)
    with pytest.raises(ValueError, match=r"initial must be an \(M\+1, 3\) array"):
        R.solve(sc, N=10, initial=np.array([1.0, 2.0]))


def test_moment_needs_planar_scene():
    with pytest.raises(ValueError, match=r"Free\.moment is supported only in planar scenes"):
        R.solve(R.Scene(ROD, R.Clamp(), R.Free(force=(0, 0, 1), moment=1.0)), N=10)


def test_edge_clamp_reach_checked_before_ipopt():
    sc = R.Scene(ROD, R.Clamp(), R.Clamp(position=(0.9, 0, 0), tangent=(0, 1, 0)))
    with pytest.raises(ValueError, match=r"infeasible scene at N=4"):
        R.solve(sc, N=4, clamp="edge")


@pytest.mark.parametrize("scene,N", [
    (R.Scene(R.Rod(1, 1, 1e-3), R.Clamp(), R.Clamp(position=(1, 0, 0), slide=(1, 0, 0), turns=100)), 50),
    (R.Ring(R.Rod(1, 1, 1e-3), turns=10), 12),
])
def test_unresolvable_twist_is_value_error(scene, N):
    with pytest.raises(ValueError, match=r"twist"):
        R.solve(scene, N=N)


# --- non-finite, contradictory and unresolvable input --------------------------------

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


@pytest.mark.parametrize("make,match", [
    (lambda: R.Scene(ROD, R.Clamp(), R.Clamp(position=(0.6, 0.9, 0))),
     r"infeasible scene: the supports are 1\.08167 apart"),
    (lambda: R.Scene(ROD, R.Clamp(), R.Pin(position=(0, 0, 1.0 + 1e-9))), r"infeasible scene"),
    (lambda: R.Scene(R.Rod(length=2e-3), R.Pin(), R.Pin(position=(0, 3e-3, 0))), r"infeasible scene"),
    (lambda: R.Clamp(tangent=(0, 1, 0), normal=(0, -2, 0)), r"Clamp\.normal must be perpendicular"),
    (lambda: R.Clamp(tangent=(0, 0, 1), normal=(0, 0, 1)), r"Clamp\.normal must be perpendicular"),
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


@pytest.mark.parametrize("start", [R.Pin(slide=(1, 0, 0)), R.Clamp(slide=(1, 0, 0))])
@pytest.mark.parametrize("load", [
    dict(start_force=(1, 0, 0)),               # on the sliding support itself
    dict(end_force=(0.5, -2, 0)),              # at the free end, with a component along the slide
    dict(loads=(R.UniformLoad((-1, 0, 0)),)),  # distributed
])
def test_unresisted_load_along_slide_is_value_error(start, load):
    """The only support slides along x and the net dead load has a component along x:
    there is no equilibrium (before the check IPOPT reported Diverging_Iterates), so the
    Scene itself refuses it and names the remedy."""
    start = replace(start, force=load.get("start_force", (0, 0, 0)))
    with pytest.raises(ValueError, match=r"no equilibrium: the only support slides along \(1\.0, 0\.0, 0\.0\) "
                                         r"and the net dead load has a component .* along it.*"
                                         r"fix the support \(slide=None\) or balance the load"):
        R.Scene(ROD, start, R.Free(force=load.get("end_force", (0, 0, 0))), loads=load.get("loads", ()))
