"""The compiled NLP cache (``solve(..., jit=True)``, rodopt.compiled): the same
equilibria as the symbolic NLP, compiled once, loaded from disk afterwards, and a clear
error without a compiler.  Each compile takes about half a second."""
import numpy as np
import pytest
from helpers import twisted_clamps

import rodopt as R
from rodopt.nlp import compiled
from rodopt.nlp.cache import clear_cache

SCENE = R.Scene(R.Rod(), R.Clamp(), R.Free(force=(0, -2.0, 0)))


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("RODOPT_CACHE", str(tmp_path))
    clear_cache()
    yield tmp_path
    clear_cache()


@pytest.mark.parametrize("kw", [dict(N=30), dict(N=8, richardson=3)])
def test_compiled_equals_symbolic_and_is_reused_from_disk(cache, kw):
    kw = dict(kw)
    N = kw.pop("N")
    sym = R.solve(SCENE, N, **kw)
    first = R.solve(SCENE, N, jit=True, **kw)
    assert first.stats.extra["compiled"]["origin"] == "compiled"
    assert len(list(cache.glob("*.so"))) == 1 and len(list(cache.glob("*.json"))) == 1
    clear_cache()  # a new process would start here: nothing in memory
    again = R.solve(SCENE, N, jit=True, **kw)
    assert again.stats.extra["compiled"]["origin"] == "loaded"
    for res in (first, again):
        assert res.success and res.stats.iterations == sym.stats.iterations
        # the same functions, compiled: the same IPOPT iterates up to round-off
        np.testing.assert_allclose(res.positions, sym.positions, rtol=0, atol=1e-12)
        assert res.energy == pytest.approx(sym.energy, abs=1e-12)
        np.testing.assert_allclose(res.reactions["start"].force, sym.reactions["start"].force, atol=1e-10)


def test_loaded_nlp_builds_symbols_only_when_needed(cache):
    """A loaded NLP has no symbolic graph until the stability analysis asks for one."""
    R.solve(SCENE, 20, jit=True)
    clear_cache()
    res = R.solve(R.problem("euler-pinned").scene, 20, jit=True)
    nlp = res.solution.nlp
    assert "symbolic" not in nlp.__dict__
    sym = R.solve(R.problem("euler-pinned").scene, 20)
    assert res.stability.verdict == sym.stability.verdict == "stable"
    assert res.stability.eigenvalues[0] == pytest.approx(sym.stability.eigenvalues[0], rel=1e-9)
    assert "symbolic" in nlp.__dict__


def test_structures_get_their_own_library(cache):
    R.solve(SCENE, 10, jit=True)
    R.solve(SCENE, 12, jit=True)
    R.solve(SCENE, 10, jit=True, variant="tan")
    assert len(list(cache.glob("*.so"))) == 3


def test_incomplete_entry_is_rebuilt(cache):
    """The metadata file is written last: a library without it (an interrupted
    compile) is compiled again."""
    R.solve(SCENE, 10, jit=True)
    for f in cache.glob("*.json"):
        f.unlink()
    clear_cache()
    res = R.solve(SCENE, 10, jit=True)
    assert res.success and res.stats.extra["compiled"]["origin"] == "compiled"


def test_damaged_entry_is_rebuilt(cache):
    """A library that cannot be loaded (truncated, or from another CasADi) is compiled
    again instead of failing the solve.  (The entry is planted before any load: a
    library this process has loaded stays mapped under its name.)"""
    from rodopt.nlp.structure import structure_of
    key = compiled._key([structure_of(SCENE, 11)], "mx")
    (cache / f"{key}.so").write_bytes(b"not a library")
    (cache / f"{key}.json").write_text('{"levels": []}')
    res = R.solve(SCENE, 11, jit=True)
    assert res.success and res.stats.extra["compiled"]["origin"] == "compiled"
    assert (cache / f"{key}.so").stat().st_size > 1000


def test_missing_compiler_is_a_clear_error(cache, monkeypatch):
    monkeypatch.setenv("CC", "no-such-compiler-rodopt")
    with pytest.raises(ValueError, match=r"jit=True needs a C compiler: 'no-such-compiler-rodopt'"):
        R.solve(SCENE, 10, jit=True)


def test_cache_dir_defaults(monkeypatch, tmp_path):
    monkeypatch.delenv("RODOPT_CACHE", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert compiled.cache_dir() == tmp_path / "rodopt"


def test_a_compiled_richardson_result_warm_starts_the_next_framed_point(cache):
    """The levels of a compiled stack take the stacked parameter vector only through the
    stack's post: a framed warm start (whose retwist unpacks each level) must not hand a
    level the whole vector (it raised a CasADi shape error, and a sweep fell back to cold
    starts).  The warm point must equal the cold one (the same NLP, IPOPT tol 1e-10)."""
    first = R.solve(twisted_clamps(0.2), 6, richardson=2, jit=True)
    warm = R.solve(twisted_clamps(0.25), 6, richardson=2, jit=True, initial=first)
    cold = R.solve(twisted_clamps(0.25), 6, richardson=2, jit=True)
    assert first.success and warm.success and warm.stats.warm_start and warm.stats.model == "framed"
    np.testing.assert_allclose(warm.positions, cold.positions, atol=1e-8)
    assert warm.twist_energy == pytest.approx(cold.twist_energy, rel=1e-7)


def test_a_compiled_batch_maps_the_point_library_and_gives_the_symbolic_batch(cache):
    """A batch of compiled points (``library_functions``, mapped) calls the point's own compiled
    functions and derivatives, placed block-diagonally: no second library is compiled, and
    the batch's points are the symbolic batch's (the same NLP and IPOPT iterates, up to
    the round-off of compiled against interpreted evaluation), framed Richardson levels
    and one planar level alike."""

    def planar(alpha):
        return R.Scene(R.Rod(), R.Clamp(), R.Free(force=(0, -alpha, 0)))

    for make, N, kw, values in ((twisted_clamps, 6, {"richardson": 2}, (0.22, 0.24, 0.26)),
                                (planar, 20, {}, (2.1, 2.2, 2.3))):
        first = R.solve(make(values[0] - 0.02), N, **kw)
        scenes = [make(v) for v in values]
        sym = R.solve_many(scenes, N, initial=first, batch=3, **kw)
        jit = R.solve_many(scenes, N, initial=first, batch=3, jit=True, **kw)
        for s, j in zip(sym, jit):
            assert s.success and j.success and j.stats.extra["batch"] == s.stats.extra["batch"] | {
                "ipopt_seconds": j.stats.extra["batch"]["ipopt_seconds"]}
            assert j.stats.extra["batch"]["alone"] is None and "compiled" in j.stats.extra
            assert j.stats.iterations == s.stats.iterations
            np.testing.assert_allclose(j.positions, s.positions, rtol=0, atol=1e-11)
            assert j.energy == pytest.approx(s.energy, abs=1e-12)
            np.testing.assert_allclose(j.reactions["start"].force, s.reactions["start"].force, atol=1e-9)
    # one library per point structure (the framed stack and the planar level), none per batch
    assert len(list(cache.glob("*.so"))) == 2


@pytest.mark.parametrize("make", [
    lambda: R.Scene(R.Rod(1.0, (1.0, 1.3), 0.7, natural_curvature=(0.0, 0.8)),
                    start=R.Clamp((0, 0, 0), (1, 0, 0), (0, 1, 0)), end=R.Free(force=(0.0, 0.0, 1.5))),
    lambda: R.Scene(R.Rod(1.0, 1.0, 1.0, natural_curvature=(1.5, 0.0)), start=R.Clamp((0, 0, 0), (1, 0, 0), (0, 0, 1)),
                    end=R.Pin((0.8, 0.2, 0.0)))], ids=["framed, curved, anisotropic", "planar, pinned"])
def test_a_compiled_stack_checks_its_levels_with_its_compiled_levels_function(cache, make):
    """A compiled framed Richardson stack carries the fused levels function
    (``rodopt.nlp.fused``) in its library: its numbers at a point are the symbolic
    function's to round-off, and a jit solve checks its levels with it (the same Result
    as the symbolic solve).  A planar stack's library does not (its NLP is compiled from
    MX, in a fraction of the time the SX levels function would take): the numpy path,
    the same Result."""
    from rodopt.batch import SOLVE_OPTIONS
    from rodopt.nlp import numeric
    from rodopt.nlp.cache import get_stacked
    from rodopt.nlp.fused import fields, levels_function
    from rodopt.nlp.ipopt import ipopt_options
    scene = make()
    sym = R.solve(scene, 6, richardson=3)
    jit = R.solve(scene, 6, richardson=3, jit=True)
    sts = [sol.structure for sol in sym.levels]
    ipopt = ipopt_options(*(SOLVE_OPTIONS[k] for k in ("tol", "max_iter", "verbose", "ipopt")))
    stack, reused = get_stacked(sts, ipopt, jit=True)
    assert reused
    if sts[0].model == "planar":
        assert stack.compiled_levels is None and levels_function(stack) is None
        assert jit.success and sym.success
        np.testing.assert_allclose(jit.positions, sym.positions, rtol=0, atol=1e-11)
        return
    assert stack.compiled_levels is not None and levels_function(stack) is stack.compiled_levels
    x = np.concatenate([s.x for s in jit.levels])
    lam = np.concatenate([s.lam_g for s in jit.levels])
    p = jit.levels[0].p
    symbolic = get_stacked(sts, ipopt)[0]
    one = levels_function(symbolic, built=True)
    a = fields(stack.compiled_levels, numeric.call(stack.compiled_levels.fn, [x, p, lam])[0].reshape(1, -1).T)
    b = fields(one, numeric.call(one.fn, [x, p, lam])[0].reshape(1, -1).T)
    assert a.keys() == b.keys()
    for k in a:
        np.testing.assert_allclose(a[k], b[k], rtol=1e-12, atol=1e-14, err_msg=k)
    assert jit.success and sym.success
    np.testing.assert_allclose(jit.positions, sym.positions, rtol=0, atol=1e-11)


def test_only_small_non_planar_nlps_are_compiled_from_their_sx_graph(monkeypatch):
    """``expand_for_compiling``: a framed NLP is generated from its expanded graph (its C
    evaluates the Hessian several times faster), a planar one and one over
    ``SX_COMPILE_LIMIT`` instructions from the MX graph (the solver left as it was)."""
    from rodopt.nlp.build import RodNLP
    from rodopt.nlp.structure import structure_of
    framed = twisted_clamps(0.2)
    ipopt = {"print_level": 0, "sb": "yes"}
    st = structure_of(framed, 8)
    sym = RodNLP(st, ipopt)
    assert st.model == "framed" and compiled.expand_for_compiling(sym, st)
    assert sym.solver.get_function("nlp_hess_l").is_a("SXFunction")
    planar = structure_of(SCENE, 8)
    sym = RodNLP(planar, ipopt)
    before = sym.solver
    assert not compiled.expand_for_compiling(sym, planar) and sym.solver is before
    monkeypatch.setattr(compiled, "SX_COMPILE_LIMIT", 10)
    sym = RodNLP(st, ipopt)
    before, post = sym.solver, sym.post
    assert not compiled.expand_for_compiling(sym, st) and sym.solver is before and sym.post is post


def test_a_compiled_3d_sweep_batches_its_points_by_default(cache):
    """A 3D sweep batches ``BATCH_3D`` points per call by default, compiled (``jit``) or
    not, and the compiled sweep gives the points of the uncompiled one (the same NLP,
    IPOPT tol 1e-10)."""
    from rodopt.batch import BATCH_3D

    grid = {"turns": np.linspace(0.2, 0.3, 12)}
    jit = R.sweep(twisted_clamps, grid, 8, workers=1, stability=False, jit=True)
    sym = R.sweep(twisted_clamps, grid, 8, workers=1, stability=False)
    assert jit["success"].all() and sym["success"].all()
    assert list(jit["batch"]) == list(sym["batch"]) == [1, 1] + [BATCH_3D] * 8 + [2, 2]
    for c in ("tip_x", "tip_y", "tip_z", "energy", "start_mx"):
        np.testing.assert_allclose(jit[c], sym[c], atol=1e-8)


def test_a_failed_compile_leaves_nothing_and_a_library_serves_every_hessian_option(cache, monkeypatch):
    """A compiler that fails, or cannot start, gives a ValueError naming it and leaves no
    cache entry; a library compiled for a limited-memory solve still holds the exact Hessian (its key
    does not hold IPOPT's options), so an exact solve of the same structure loads it."""
    monkeypatch.setenv("CC", "false")  # found, but every compile fails
    with pytest.raises(ValueError, match="compiling the NLP with 'false' failed"):
        R.solve(SCENE, 10, jit=True)
    assert list(cache.iterdir()) == []
    junk = cache.parent / "not-a-compiler"  # executable, but not a program: it cannot start
    junk.write_bytes(b"\x00\x01\x02")
    junk.chmod(0o755)
    monkeypatch.setenv("CC", str(junk))
    with pytest.raises(ValueError, match="running the C compiler .* failed"):
        R.solve(SCENE, 10, jit=True)
    assert list(cache.iterdir()) == []
    monkeypatch.delenv("CC")
    framed = twisted_clamps(0.2)
    lbfgs = R.solve(framed, 6, jit=True, ipopt={"hessian_approximation": "limited-memory"})
    exact = R.solve(framed, 6, jit=True)
    sym = R.solve(framed, 6)
    assert lbfgs.stats.extra["compiled"]["origin"] == "compiled" and exact.stats.extra["compiled"]["origin"] == "loaded"
    # the quasi-Newton solve runs (it ends 'inaccurate' here: L-BFGS does not reach IPOPT's
    # tol 1e-10 in rodopt's scaling, which rodopt reports rather than calls a success)
    assert lbfgs.status != "error" and lbfgs.stats.iterations > 0
    assert exact.success and exact.stats.iterations == sym.stats.iterations
    np.testing.assert_allclose(exact.positions, sym.positions, atol=1e-11)
