"""Regression tests for the defects of the reliability review (issue 12): every one of
them failed on the code before the fix.  The independent checks are physics that rodopt
does not compute for itself: closed forms, the scene's own data, and discretisation
orders (second order in h = L/N)."""
from __future__ import annotations

import math
import os
import stat

import numpy as np
import pytest

import rodopt as R
from rodopt.nlp import compiled, richardson
from rodopt.nlp.cache import clear_cache

ROD = R.Rod()
CANT = R.Scene(ROD, R.Clamp(), R.Free(force=(0, -2, 0)))


# --- 1. Richardson never a success across two branches -------------------------------

def test_richardson_levels_follow_one_branch():
    """The issue's scene: N alone and 2N alone land on different equilibria (11.59 and
    20.88).  The extrapolation used to average them (23.97, "converged").  Now a success
    must be an extrapolation of one branch: the N level's, reached again at 2N from it."""
    sc = R.Scene(ROD, R.Clamp(), R.Pin(position=(0.23, 0.17, 0)))
    base = R.solve(sc, 247)
    alone = R.solve(sc, 494)
    res = R.solve(sc, 247, richardson=2)
    assert base.success and alone.success and res.success
    assert abs(alone.energy - base.energy) > 5.0  # two branches by default: the test's premise
    same = R.solve(sc, 494, initial=base)  # 2N on the N level's branch
    assert same.success
    # the extrapolated energy is within O(h²) of both levels of one branch: |E_N − E_2N|
    # is the size of the correction, so 2× it bounds the distance (second order)
    gap = abs(same.energy - base.energy)
    assert abs(res.energy - same.energy) <= 2 * gap + 1e-9
    assert res.stats.extra["richardson"]["branch_retry"] is True


def test_richardson_reports_mixed_branches_when_levels_stay_apart(monkeypatch):
    """With a zero branch tolerance every level difference counts as a second branch: the
    result is status ``mixed_branches``, never a success, with advice."""
    monkeypatch.setattr(richardson, "BRANCH_FACTOR", 0.0)
    res = R.solve(CANT, 20, richardson=2)
    assert not res.success and res.status == "mixed_branches"
    assert "without richardson" in res.message and res.stability.verdict == "unknown"


def test_branch_check_accepts_one_branch_with_margin():
    """On a smooth scene the level difference is far below ψ²: the check does not refuse
    legitimate extrapolations (α = 2 cantilever, N = 8 to 64)."""
    for N in (8, 16, 64):
        res = R.solve(CANT, N, richardson=2)
        assert res.success and not res.stats.extra["richardson"]["branch_retry"]


# --- 2. a loose tol never returns the initial guess as converged ----------------------

@pytest.mark.parametrize("tol", [0.1, 1.0, 1e10])
def test_loose_tol_is_refused(tol):
    with pytest.raises(ValueError, match=r"tol must be in \(0, 0\.0001\]"):
        R.solve(CANT, 50, tol=tol)


def test_ipopt_accepting_the_start_is_not_a_success():
    """At N = 5000 a tip load α = 0.2 has per-edge gradients α·h = 4e-5 < tol = 1e-4, so
    IPOPT accepts the straight start after 0 iterations; rodopt's own stationarity check
    (residual per unit length against the forces) refuses it.  Also through the raw
    ``ipopt`` options, which bypass the tol check."""
    sc = R.Scene(ROD, R.Clamp(), R.Free(force=(0, -0.2, 0)))
    for res in (R.solve(sc, 5000, tol=1e-4), R.solve(sc, 50, ipopt={"tol": 0.5})):
        assert res.stats.ipopt_status == "Solve_Succeeded"
        assert not res.success and res.status == "inaccurate" and "not stationary" in res.message


# --- 3. frames honour Clamp.turns in the planar and spatial models ---------------------

@pytest.mark.parametrize("force", [(0, -1, 0), (0, -1, 0.5)])
def test_frames_honour_clamp_turns(force):
    """The clamp holds d2 = normal turned by `turns` about the tangent; the first edge's
    director must be that, to O(h) (the first edge turns by half a cell), and equal the
    framed model's (which carries the directors as variables) to solver accuracy."""
    sc = R.Scene(ROD, R.Clamp(turns=0.25), R.Free(force=force))
    res, framed = R.solve(sc, 20), R.solve(sc, 20, model="framed")
    assert res.stats.model in ("planar", "spatial")
    d2 = res.frames[0][:, 1]
    assert d2 @ sc.start.director > 0.99  # (0, −1, 0): not the unturned +z
    np.testing.assert_allclose(res.frames, framed.frames, atol=1e-6)


# --- 4. extreme magnitudes: solved right or refused -------------------------------------

@pytest.mark.parametrize("length", [1e-160, 1e-170, 1e103])
def test_unrepresentable_scales_are_refused(length):
    with pytest.raises(ValueError, match=r"Rod\.length .* too far apart for double precision"):
        R.solve(R.Scene(R.Rod(length=length), R.Clamp(), R.Free(force=(0, -1, 0))), 10)


def test_scenes_too_far_for_double_precision_are_refused():
    """1e15 lengths from the origin gave an energy 11 % wrong; even solved relative to the
    anchor, the returned nodes could not hold 1e-7 L there (spacing ε·1e15 ≈ 0.2 L)."""
    with pytest.raises(ValueError, match=r"held 1e\+15 rod lengths from the origin .* put the origin near"):
        R.solve(R.Scene(ROD, R.Clamp(position=(1e15, 0, 0)), R.Pin(position=(1e15 + 0.5, 0.2, 0))), 40)


@pytest.mark.parametrize("offset", [1e3, 1e6])
def test_far_scenes_are_solved_relative_to_their_anchor(offset):
    """Far scenes (up to 1e7 L) are solved next to their anchor: translation changes no
    elastic energy; with a dead load the energy changes by the work F·d of the
    translation."""
    o = np.array([offset, 0.0, 0.0])
    near = R.solve(R.Scene(ROD, R.Clamp(), R.Pin(position=(0.5, 0.2, 0))), 40)
    far = R.solve(R.Scene(ROD, R.Clamp(position=tuple(o)), R.Pin(position=(offset + 0.5, 0.2, 0))), 40)
    assert far.success and far.energy == pytest.approx(near.energy, rel=1e-10)
    loaded = R.solve(R.Scene(ROD, R.Clamp(position=(0, offset, 0)), R.Free(force=(0, -2, 0))), 40)
    base = R.solve(CANT, 40)
    assert loaded.energy == pytest.approx(base.energy - (-2.0) * offset, rel=1e-12, abs=1e-9 * offset)
    assert loaded.reactions["start"].moment[2] == pytest.approx(base.reactions["start"].moment[2], rel=1e-10)


# --- 5. initial=Result at another N keeps the frames -----------------------------------

def test_initial_result_at_another_N_keeps_the_branch():
    """Framed clamp–clamp scene: seeded from N = 40, the N = 80 solve must stay on that
    branch (the energies of one branch differ by O(h²); the other branch is 2.7 away)."""
    sc = R.Scene(ROD, R.Clamp(), R.Clamp(position=(-0.1, 0.3, -0.4), tangent=(0, 0, -1)))
    coarse = R.solve(sc, 40)
    fine = R.solve(sc, 80, initial=coarse)
    assert coarse.success and fine.success and fine.stats.model == "framed"
    # second order: |E_40 − E_80| ≈ (3/4)·C·h₄₀²; C·h₄₀² ≈ 0.01 here, so 0.05 is ample and
    # far below the 2.7 to the other branch
    assert abs(fine.energy - coarse.energy) < 0.05


# --- 6. stability of a configuration the constraints fix --------------------------------

@pytest.mark.parametrize("scene,N", [
    (R.Scene(ROD, R.Clamp(), R.Pin(position=(0.5, 0.3, 0))), 2),
    (R.Scene(ROD, R.Clamp(), R.Clamp(position=(0.5, 0.3, 0))), 2),
    (R.Scene(ROD, R.Pin(), R.Pin(position=(0.5, 0.3, 0))), 2),
    (R.Scene(ROD, R.Clamp(form="edge"), R.Pin(position=(0.5, 0.3, 0))), 3),
])
def test_stability_with_no_free_direction(scene, N):
    """No direction is left to move: an isolated feasible point, a strict minimum (it
    raised IndexError)."""
    res = R.solve(scene, N)
    assert res.success
    st = res.stability
    assert st.verdict == "stable" and st.eigenvalues.size == 0 and "no free direction" in st.reason


# --- 13. arclength continuation of a ring -----------------------------------------------

def test_arclength_on_a_ring():
    """It raised AttributeError ('Ring' has no 'start').  Below Michell's threshold
    (Tw < √3 for C = B) the circle is the branch: energy 2π²B/L + C(2πTw)²/(2L)."""
    br = R.arclength_continuation(lambda tw: R.Ring(ROD, turns=tw), 0.5, 0.7, N=40, ds=0.05)
    assert br.complete and all(v == "stable" for v in br.verdict)
    exact = 2 * math.pi**2 + 0.5 * (2 * math.pi * br.parameter) ** 2
    # the regular 40-gon's bending energy differs from the circle's by O(h²): 2e-3 relative
    np.testing.assert_allclose(br.energy, exact, rtol=2e-3)


# --- 14 and 16. the compiled cache: keyed on every source, private -----------------------

def test_cache_key_covers_every_graph_source(tmp_path, monkeypatch):
    """The key hashed a fixed list of five files, leaving out _backend.py (inside the
    graph) and richardson.py; now every module of rodopt/discrete and rodopt/nlp."""
    import shutil
    dirs = []
    for d in compiled._SOURCE_DIRS:
        copy = tmp_path / d.name
        shutil.copytree(d, copy, ignore=shutil.ignore_patterns("__pycache__"))
        dirs.append(copy)
    monkeypatch.setattr(compiled, "_SOURCE_DIRS", tuple(dirs))
    before = compiled.source_digest()
    for name in ("nlp/stack.py", "discrete/_backend.py", "nlp/richardson.py"):
        f = tmp_path / name
        f.write_text(f.read_text() + "\n# changed\n")
        after = compiled.source_digest()
        assert after != before, name
        before = after


@pytest.fixture
def cache(tmp_path, monkeypatch):
    d = tmp_path / "cache"
    monkeypatch.setenv("RODOPT_CACHE", str(d))
    clear_cache()
    yield d
    clear_cache()


def test_cache_is_private(cache):
    R.solve(CANT, 10, jit=True)
    assert stat.S_IMODE(cache.stat().st_mode) == 0o700
    files = list(cache.iterdir())
    assert files and all(stat.S_IMODE(f.stat().st_mode) == 0o600 for f in files)


def test_cache_refuses_a_library_others_can_write(cache):
    R.solve(CANT, 10, jit=True)
    lib = next(cache.glob("*.so"))
    lib.chmod(0o666)
    clear_cache()
    with pytest.raises(ValueError, match=r"refusing .*writable by group or others"):
        R.solve(CANT, 10, jit=True)


@pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() != 0, reason="chown needs root")
def test_cache_refuses_a_library_of_another_user(cache):
    R.solve(CANT, 10, jit=True)
    lib = next(cache.glob("*.json"))
    os.chown(lib, 65534, 65534)
    clear_cache()
    with pytest.raises(ValueError, match=r"refusing .*owned by uid 65534"):
        R.solve(CANT, 10, jit=True)


def test_cache_refuses_a_shared_directory(cache):
    cache.mkdir(mode=0o700)
    cache.chmod(0o777)
    with pytest.raises(ValueError, match=r"refusing .*writable by group or others"):
        R.solve(CANT, 10, jit=True)


# --- 10 and 11. lax validation of the Python API -----------------------------------------

@pytest.mark.parametrize("call,match", [
    (lambda: R.Rod(length="1.0"), r"Rod\.length must be a real number"),
    (lambda: R.Rod(length=True), r"Rod\.length must be a real number"),
    (lambda: R.Clamp(position=[[1, 0, 0]]), r"Clamp\.position must be a flat sequence"),
    (lambda: R.solve(CANT, 10, verbose="no"), r"verbose must be True or False"),
    (lambda: R.solve(CANT, 10, jit="no"), r"jit must be True or False"),
    (lambda: R.solve(CANT, 10, initial=object()), r"initial must be an \(M\+1, 3\) array"),
    (lambda: R.solve(CANT, 10, initial={}), r"initial must be an \(M\+1, 3\) array"),
    (lambda: R.solve(CANT, 10, initial="foo"), r"initial must be an \(M\+1, 3\) array"),
    (lambda: R.solve(CANT, 10**12), r"N must be at most 10,000,000"),
    (lambda: R.solve(CANT, 10, max_iter=10**12), r"max_iter must be an integer in \[0, 2147483647\]"),
])
def test_bad_calls_name_the_field(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_convergence_study_follows_one_branch():
    """convergence_table starts every N after the first from the last converged result
    (the issue's clamp–pin scene lands on different branches at N = 247 and 494 from the
    default start)."""
    from rodopt.problems.convergence import convergence_table
    sc = R.Scene(ROD, R.Clamp(), R.Pin(position=(0.23, 0.17, 0)))

    class Recorder:
        name, solve_options, seen = "clamp-pin", {}, []

        def solve(self, N, **opts):
            self.seen.append(opts.get("initial"))
            return R.solve(sc, N, **opts)

        def compare(self, res):  # the errors do not matter here, only the starts
            from types import SimpleNamespace
            return SimpleNamespace(energy_error=1.0, shape_error=1.0, tip_error=1.0, reaction_errors={})

    rec = Recorder()
    table = convergence_table(rec, [247, 494])
    assert rec.seen[0] is None and isinstance(rec.seen[1], R.Result)
    assert all(s == "converged" for s in table.statuses)


def test_richardson_never_extrapolates_an_elastic_energy_below_zero():
    """Found by the long fuzz run: at N = 3 the levels are too coarse and the extrapolated
    twist energy came out −9e-6 ("converged").  Elastic energies are ≥ 0, so that is not
    an extrapolation in the asymptotic range: not a success."""
    scene = R.Scene(R.Rod(1.000000137244776, 0.19790724755506608, 0.4303219774414973),
                    R.Clamp(position=(0.08767178583230197, 0.0, 0.5929900813847797),
                            tangent=(-0.4161468365471424, 0.9092974268256817, 0.0), turns=-0.31348653671680393),
                    R.Clamp(position=(0.1607327131417969, 0.039913366499473274, 0.565506156876434),
                            tangent=(1.0, 0.0, 0.0), normal=(0.0, 1.0, 0.0), form="edge"),
                    loads=(R.UniformLoad((0.1979071660698809, 0.0, 0.0)),))
    res = R.solve(scene, 3, richardson=2)
    assert not res.success and "too coarse to extrapolate" in res.message
