"""Bad input raises ValueError naming the field, before IPOPT runs (issue 2)."""
import math

import numpy as np
import pytest

import rodopt as R

ROD = R.Rod()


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
