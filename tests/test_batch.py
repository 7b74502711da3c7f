"""K points in one IPOPT call (``rodopt.solve_many``, ``sweep(batch=K)``): the batched
points against the elliptic-integral elastica and against the same points solved alone
(the same NLP to the same tolerance), a hard point that must not poison its neighbours,
mixed structures, 3D (framed) points, the warm start a Richardson result carries, and
bad input."""
import numpy as np
import pytest
from helpers import twisted_clamps

import rodopt
from rodopt.references import cantilever_tip_load


def cantilever(alpha, angle=-90.0):
    a = np.radians(angle)
    return rodopt.Scene(rodopt.Rod(1.0, 1.0, 1.0), start=rodopt.Clamp((0, 0, 0), (1, 0, 0), (0, 0, 1)),
                        end=rodopt.Free(force=(alpha * np.cos(a), alpha * np.sin(a), 0.0)))


def pinned(alpha):
    """A cantilever whose tip slides on the vertical line x = 0.8 (another structure)."""
    return rodopt.Scene(rodopt.Rod(1.0, 1.0, 1.0), start=rodopt.Clamp((0, 0, 0), (1, 0, 0), (0, 0, 1)),
                        end=rodopt.Pin((0.8, -0.3, 0.0), slide=(0, 1, 0), force=(0.0, -alpha, 0.0)))


ALPHAS = np.linspace(0.5, 4.0, 12)


@pytest.mark.parametrize("richardson", [None, 3])
def test_batched_points_match_the_elastica_and_the_points_alone(richardson):
    N = 20 if richardson else 80
    first = rodopt.solve(cantilever(ALPHAS[0]), N, richardson=richardson)
    scenes = [cantilever(a) for a in ALPHAS]
    many = rodopt.solve_many(scenes, N, initial=first, batch=6, richardson=richardson)
    alone = [rodopt.solve(s, N, richardson=richardson, initial=first) for s in scenes]
    # Richardson over N, 2N, 4N leaves O(h⁴): 3e-7 L measured at N = 20 (1.5e-5 at N = 10,
    # order 4.0 in test_richardson); one level at N = 80 leaves 0.12 α (h/L)² (order 2.0)
    tol = 2e-6 if richardson else 3e-5 * ALPHAS.max()
    for a, m, s in zip(ALPHAS, many, alone):
        assert m.success and m.stats.extra["batch"] == {"size": 6, "ipopt_seconds": m.stats.extra["batch"]
                                                        ["ipopt_seconds"], "alone": None}
        ref = cantilever_tip_load(alpha=a, angle=-np.pi / 2)
        assert np.max(np.abs(m.tip[:2] - ref.tip[:2])) < tol
        # the same NLP and IPOPT tolerance 1e-10 as alone: equal to round-off times the
        # conditioning (κ(H) ~ N² = 6400 at N = 80)
        np.testing.assert_allclose(m.positions, s.positions, atol=1e-8)
        assert m.energy == pytest.approx(s.energy, abs=1e-9)
        np.testing.assert_allclose(m.reactions["start"].force, s.reactions["start"].force, atol=1e-7)
        np.testing.assert_allclose(m.reactions["start"].moment, s.reactions["start"].moment, atol=1e-7)
        assert m.stability.verdict == "stable"
    if richardson:  # a Richardson result carries its levels: the exact warm start of the next
        assert [s.structure.N for s in many[-1].levels] == [20, 40, 80]
        nxt = rodopt.solve(cantilever(4.1), N, richardson=3, initial=many[-1])
        assert nxt.success and nxt.stats.warm_start and nxt.stats.iterations <= 3


def test_a_short_group_is_padded_to_the_batch_size_and_builds_no_second_nlp():
    """Six points at batch = 4 with ``pad=True``: a call of four, then the last two padded
    with copies to four (one batch NLP for both calls, not one more for K = 2); the
    padded points are the points alone, and the copies are not returned.  Without
    ``pad`` (as a sweep asks) the last two are a call of two."""
    from rodopt.nlp.cache import _CACHE, clear_cache
    clear_cache()

    def batch_sizes():  # the batch NLPs kept on the stack of the levels (rodopt.nlp.cache.get_batch)
        stacks = [obj for k, obj in _CACHE.items() if k[0] == "stack" and k[1] == levels]
        assert len(stacks) == 1
        return sorted(K for K, _ in stacks[0].__dict__.get("_batches", {}))  # keyed (K, max_iter)

    first = rodopt.solve(cantilever(1.0), 20, richardson=3)
    alphas = [1.1, 1.2, 1.3, 1.4, 1.5, 1.6]
    many = rodopt.solve_many([cantilever(a) for a in alphas], 20, initial=first, batch=4, richardson=3, pad=True)
    assert len(many) == 6 and all(m.success for m in many)
    assert [m.stats.extra["batch"].get("padded", 0) for m in many] == [0, 0, 0, 0, 2, 2]
    assert [m.stats.extra["batch"]["size"] for m in many] == [4, 4, 4, 4, 2, 2]
    levels = tuple(s.structure for s in first.levels)
    assert batch_sizes() == [4]
    for a, m in zip(alphas[4:], many[4:]):
        alone = rodopt.solve(cantilever(a), 20, richardson=3, initial=first)
        np.testing.assert_allclose(m.positions, alone.positions, atol=1e-8)
    # the two real points carry the padded call's time between them
    call = many[4].stats.extra["batch"]["ipopt_seconds"]
    assert many[4].stats.solve_seconds + many[5].stats.solve_seconds == pytest.approx(call, rel=1e-9)
    unpadded = rodopt.solve_many([cantilever(a) for a in alphas], 20, initial=first, batch=4, richardson=3)
    assert [m.stats.extra["batch"].get("padded", 0) for m in unpadded] == [0] * 6
    assert batch_sizes() == [2, 4]


def test_a_batch_stops_at_its_own_iteration_limit_and_its_points_are_solved_alone(monkeypatch):
    """A batch takes its hardest point's iterations, K times a point's work each: it stops
    at ``BATCH_MAX_ITER`` (made 2 here; cold starts need more), and its points are then
    solved alone with the caller's ``max_iter`` (the default), each a success equal to a
    lone solve."""
    import rodopt.batch as B
    monkeypatch.setattr(B, "BATCH_MAX_ITER", 2)
    alphas = (1.0, 1.5, 2.0)
    many = rodopt.solve_many([cantilever(a) for a in alphas], 20, batch=3)
    for a, res in zip(alphas, many):
        assert res.success and res.stats.extra["batch"]["alone"] == "the batch of 3: max_iter"
        assert res.stats.iterations > 2  # solved alone, beyond the batch's limit
        alone = rodopt.solve(cantilever(a), 20)
        np.testing.assert_allclose(res.positions, alone.positions, atol=1e-9)


def test_a_point_that_fails_in_a_batch_is_solved_alone_and_its_neighbours_are_not_poisoned():
    first = rodopt.solve(cantilever(1.0), 40)
    alphas = [1.05, 1.1, 1000.0, 1.15]  # α = 1000 from α = 1's shape needs more than 4 iterations
    many = rodopt.solve_many([cantilever(a) for a in alphas], 40, initial=first, batch=4, max_iter=4)
    for a, res in zip(alphas, many):
        info = res.stats.extra["batch"]
        assert info["size"] == 4 and "the batch of 4" in info["alone"]  # IPOPT stopped the whole call
        if a == 1000.0:
            assert not res.success and res.status == "max_iter"
        else:  # solved alone from the same start: converged, and right
            ref = cantilever_tip_load(alpha=a, angle=-np.pi / 2)
            assert res.success and np.max(np.abs(res.tip[:2] - ref.tip[:2])) < 3e-5 * a * (80 / 40) ** 2


def test_mixed_structures_are_grouped_and_each_matches_a_lone_solve():
    scenes = [cantilever(1.0), cantilever(1.2), pinned(1.0), pinned(1.3), pinned(1.6), cantilever(1.4)]
    many = rodopt.solve_many(scenes, 30, batch=8)
    sizes = [(r.stats.extra.get("batch") or {}).get("size", 1) for r in many]
    assert sizes == [2, 2, 3, 3, 3, 1]
    for s, m in zip(scenes, many):
        alone = rodopt.solve(s, 30)
        assert m.success and alone.success
        np.testing.assert_allclose(m.positions, alone.positions, atol=1e-8)
        assert set(m.reactions) == set(alone.reactions)


def test_framed_points_in_a_batch():
    """3D points (the framed model: a twisted clamped-clamped rod under end rotations)."""
    scenes = [twisted_clamps(t) for t in (0.2, 0.25, 0.3, 0.35)]
    first = rodopt.solve(scenes[0], 24)
    many = rodopt.solve_many(scenes, 24, initial=first, batch=4)
    for s, m in zip(scenes, many):
        alone = rodopt.solve(s, 24, initial=first)
        assert m.stats.model == "framed" and m.success and m.stats.extra["batch"]["alone"] is None
        np.testing.assert_allclose(m.positions, alone.positions, atol=1e-7)
        assert m.twist_energy == pytest.approx(alone.twist_energy, rel=1e-7)


def test_sweep_batches_give_the_points_alone():
    grid = {"alpha": np.linspace(0.5, 5.0, 14)}
    one = rodopt.sweep(cantilever, grid, 20, workers=1, stability=False, batch=1, richardson=2)
    many = rodopt.sweep(cantilever, grid, 20, workers=1, stability=False, batch=5, richardson=2)
    assert many["success"].all() and one["success"].all()
    # two points alone (a secant needs two), then batches of 5 from the secant through the
    # last two converged points
    assert list(many["batch"]) == [1, 1] + [5] * 10 + [2, 2]
    assert list(many["start"]) == ["default", "neighbour"] + ["secant"] * 12
    for c in ("tip_x", "tip_y", "energy", "start_fy", "start_mz"):
        np.testing.assert_allclose(many[c], one[c], atol=1e-8)


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match="batch must be an integer"):
        rodopt.solve_many([cantilever(1.0)], 20, batch=0)
    with pytest.raises(ValueError, match="unknown option"):
        rodopt.solve_many([cantilever(1.0)], 20, richardsn=2)
    with pytest.raises(ValueError, match="one start per scene"):
        rodopt.solve_many([cantilever(1.0), cantilever(2.0)], 20, initial=[None])
    with pytest.raises(ValueError, match="batch must be an integer"):
        rodopt.sweep(cantilever, {"alpha": [1.0, 2.0]}, 20, workers=1, batch=1.5)


def test_the_sweep_batches_planar_and_3d_lines_by_default():
    """Planar points 32 per call by default (here the 18 after the two that start the
    secant, in one call of their own size); 3D ones and those with obstacles 8, or as
    asked; the batched points
    are the points solved one per call (IPOPT tol 1e-10).  A short group is not padded:
    the one batch NLP built is of its own size."""
    from rodopt.nlp.cache import _CACHE, clear_cache
    clear_cache()
    planar = rodopt.sweep(cantilever, {"alpha": np.linspace(0.5, 3.0, 20)}, 20, workers=1, stability=False)
    assert list(planar["batch"]) == [1, 1] + [18] * 18 and planar["success"].all()
    assert sorted(K for nlp in _CACHE.values() for K, _ in nlp.__dict__.get("_batches", {})) == [18]

    turns = [0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5, 0.55, 0.6, 0.65]
    framed = rodopt.sweep(twisted_clamps, {"turns": turns}, 10, workers=1, stability=False)
    assert set(framed["model"]) == {"framed"} and framed["success"].all()
    assert list(framed["batch"]) == [1, 1] + [8] * 8 + [2, 2]
    # asked for: the first two points alone (the secant needs two), then calls of four
    asked = rodopt.sweep(twisted_clamps, {"turns": turns}, 10, workers=1, stability=False, batch=4)
    alone = rodopt.sweep(twisted_clamps, {"turns": turns}, 10, workers=1, stability=False, batch=1)
    assert list(asked["batch"]) == [1, 1] + [4] * 8 + [2, 2] and asked["success"].all()
    assert set(alone["batch"]) == {1} and alone["success"].all()
    for df in (asked, framed):
        np.testing.assert_allclose(df["energy"], alone["energy"], rtol=1e-9)
        np.testing.assert_allclose(df[["tip_x", "tip_y", "tip_z"]], alone[["tip_x", "tip_y", "tip_z"]], atol=1e-9)
    # a planar scene with an obstacle: 8 per call (a batch takes its hardest point's iterations)
    from rodopt.problems.registry import load_problem
    floor = load_problem("cantilever-on-floor").sweep(alpha=np.linspace(0.5, 3.0, 12), workers=1, stability=False)
    assert list(floor["batch"]) == [1, 1] + [8] * 8 + [2, 2] and floor["success"].all()


def test_a_point_refused_by_rodopts_checks_in_a_converged_batch_is_solved_alone(monkeypatch):
    """IPOPT solves the batch, but rodopt's own stationarity check refuses one point (made
    to here: its residual is reported huge, in the numpy and the fused path alike): that
    point, and only it, is solved alone."""
    import rodopt.nlp.richardson as Rich
    real = Rich.stationarity_many

    def refusing_the_third(nlp, x, p, dLdx, dLdp):
        r, force, roundoff = real(nlp, x, p, dLdx, dLdp)
        if len(r) == 4:
            r = r.copy()
            r[2] = 1e9
        return r, force, roundoff
    monkeypatch.setattr(Rich, "stationarity_many", refusing_the_third)
    real_fields = Rich.fields

    def fused_refusing_the_third(fused, out):  # the same residual, in the fused function's numbers
        f = real_fields(fused, out)
        if len(f["r"]) == 4:
            f["r"] = f["r"].copy()
            f["r"][2] = 1e9
        return f
    monkeypatch.setattr(Rich, "fields", fused_refusing_the_third)
    first = rodopt.solve(cantilever(1.0), 16, richardson=3)
    many = rodopt.solve_many([cantilever(a) for a in (1.1, 1.2, 1.3, 1.4)], 16, initial=first, batch=4,
                             richardson=3)
    alone = [m.stats.extra["batch"]["alone"] for m in many]
    assert alone[2] == "in the batch of 4: refused by rodopt's checks"
    assert alone[:2] + alone[3:] == [None, None, None]
    ref = cantilever_tip_load(alpha=1.3, angle=-np.pi / 2)
    assert many[2].success and np.max(np.abs(many[2].tip[:2] - ref.tip[:2])) < 2e-6  # as in the first test


def test_framed_richardson_points_and_contact_multipliers_in_a_batch():
    """The per-point path of non-planar Richardson levels (``check_levels``,
    ``branch_mismatch``, ``extrapolated`` per point) gives the lone solve's result; and a
    batch of contact points warm-started with IPOPT's multipliers
    (``CONTACT_WARM_START``) gives the lone solves' contact forces."""
    first = rodopt.solve(twisted_clamps(0.2), 8, richardson=2)
    many = rodopt.solve_many([twisted_clamps(t) for t in (0.22, 0.24, 0.26)], 8, initial=first, batch=3, richardson=2)
    for t, m in zip((0.22, 0.24, 0.26), many):
        alone = rodopt.solve(twisted_clamps(t), 8, richardson=2, initial=first)
        assert m.success and m.stats.extra["batch"]["alone"] is None and len(m.levels) == 2
        np.testing.assert_allclose(m.positions, alone.positions, atol=1e-7)

    from rodopt.nlp.ipopt import CONTACT_WARM_START

    def floor(alpha):  # the cantilever pushed onto a floor 0.3 below it (tests/test_contact.py)
        return rodopt.Scene(rodopt.Rod(1.0, 1.0, 1.0, radius=0.01),
                            start=rodopt.Clamp((0, 0, 0), (1, 0, 0), (0, 0, 1)),
                            end=rodopt.Free(force=(0.0, -alpha, 0.0)),
                            obstacles=[rodopt.Plane((0, -0.31, 0), (0, 1, 0))])
    start = rodopt.solve(floor(5.0), 40)
    assert start.contact.active.any()
    many = rodopt.solve_many([floor(a) for a in (5.2, 5.4, 5.6)], 40, initial=start, batch=3,
                             ipopt=dict(CONTACT_WARM_START))
    for a, m in zip((5.2, 5.4, 5.6), many):
        alone = rodopt.solve(floor(a), 40)
        assert m.success and m.stats.extra["batch"]["alone"] is None
        np.testing.assert_allclose(m.contact.forces, alone.contact.forces, atol=1e-6)


def _levels_scenes():
    """Scenes whose Richardson levels take the vectorised path, framed: twisted clamps,
    a torque clamp (its rotation a variable), the paper's edge clamps (fixed edges), both, and
    a naturally curved anisotropic rod under an out-of-plane load (the 45° bend's kind)."""
    rod = rodopt.Rod(1.0, 1.0, 0.8)
    yield "twisted clamps", rodopt.Scene(rod, start=rodopt.Clamp((0, 0, 0), (1, 0, 0), (0, 1, 0)),
                                         end=rodopt.Clamp((0.9, 0.1, 0.05), (1, 0, 0), (0, 1, 0), turns=0.2)), {}
    yield "torque clamp", rodopt.Scene(rod, start=rodopt.Clamp((0, 0, 0), (1, 0, 0), (0, 1, 0)),
                                       end=rodopt.Clamp((0.95, 0, 0.05), (1, 0, 0), (0, 1, 0), torque=2.0)), {}
    yield "edge clamps", rodopt.Scene(rod, start=rodopt.Clamp((0, 0, 0), (1, 0, 0), (0, 1, 0)),
                                      end=rodopt.Clamp((0.9, 0.1, 0.05), (1, 0, 0), (0, 1, 0), turns=0.2)), \
        {"clamp": "edge"}
    yield "edge clamps, torque", rodopt.Scene(rod, start=rodopt.Clamp((0, 0, 0), (1, 0, 0), (0, 1, 0)),
                                              end=rodopt.Clamp((0.95, 0, 0.05), (1, 0, 0), (0, 1, 0), torque=2.0)), \
        {"clamp": "edge"}  # the fixed end edge's director turned by the clamp's rotation
    curved = rodopt.Rod(1.0, (1.0, 1.3), 0.7, natural_curvature=(0.0, 0.8))
    yield "curved, anisotropic", rodopt.Scene(curved, start=rodopt.Clamp((0, 0, 0), (1, 0, 0), (0, 1, 0)),
                                              end=rodopt.Free(force=(0.0, 0.0, 1.5))), {}
    yield "planar cantilever", cantilever(2.0), {}
    yield "planar, pinned and edge clamped", rodopt.Scene(
        rodopt.Rod(1.0, 1.0, 1.0, natural_curvature=(1.5, 0.0)), start=rodopt.Clamp((0, 0, 0), (1, 0, 0), (0, 0, 1)),
        end=rodopt.Pin((0.8, 0.2, 0.0))), {"clamp": "edge"}


@pytest.mark.parametrize("name, scene, opts", list(_levels_scenes()), ids=[s[0] for s in _levels_scenes()])
def test_vectorised_levels_give_the_per_point_result(monkeypatch, name, scene, opts):
    """``levels_many`` (all points' checks and combination at once, in numpy for a stack
    solved once and by the fused CasADi function ``rodopt.nlp.fused`` once it is reused)
    gives, for planar and framed levels, the Result of the per-point path
    (``check_levels``, ``level_shapes``, ``branch_mismatch``, ``extrapolated``) to
    round-off: the same numbers computed in another order (1e-12 relative; the levels are
    the same IPOPT point)."""
    import rodopt.batch as Batch
    import rodopt.nlp.richardson as Rich
    taken = []
    monkeypatch.setattr(Rich, "levels_many", lambda *a: taken.append(1) or Batch.levels_many(*a))
    from rodopt.nlp.cache import clear_cache
    clear_cache()  # the numpy path is the first solve's, before the stack is expanded
    fast = rodopt.solve(scene, 8, richardson=3, **opts)
    assert fast.success and fast.stats.model in ("planar", "framed") and taken == [1]
    monkeypatch.setattr(Rich, "vectorised", lambda st: False)
    slow = rodopt.solve(scene, 8, richardson=3, initial=fast, **opts)  # the same levels from the same point
    again = rodopt.solve(scene, 8, richardson=3, initial=fast, **opts)
    monkeypatch.undo()
    fused, real = [], Rich._fused_levels
    def spy(*a):
        out = real(*a)
        fused.append(out[0] is not None)
        return out
    monkeypatch.setattr(Rich, "_fused_levels", spy)
    fast2 = rodopt.solve(scene, 8, richardson=3, initial=fast, **opts)
    assert fused == [True]  # the stack was reused (expanded): the fused function, which accepted it
    monkeypatch.setattr(Rich, "levels_function", lambda *a: None)
    numpy_path = rodopt.solve(scene, 8, richardson=3, initial=fast, **opts)
    assert fused == [True]  # levels_function refused: the numpy path
    assert slow.success and fast2.success and numpy_path.success and slow.status == fast2.status
    for a, b in ((fast2, slow), (numpy_path, slow), (slow, again)):
        np.testing.assert_allclose(a.positions, b.positions, rtol=1e-12, atol=1e-13)
        np.testing.assert_allclose(a.frames, b.frames, rtol=1e-12, atol=1e-13)
        for k in ("energy", "bending_energy", "twist_energy"):
            assert getattr(a, k) == pytest.approx(getattr(b, k), rel=1e-12, abs=1e-13)
        assert a.reactions.keys() == b.reactions.keys()
        for r in a.reactions:
            np.testing.assert_allclose(a.reactions[r].force, b.reactions[r].force, rtol=1e-12, atol=1e-12)
            np.testing.assert_allclose(a.reactions[r].moment, b.reactions[r].moment, rtol=1e-12, atol=1e-12)
        ea, eb = a.stats.extra["richardson"], b.stats.extra["richardson"]
        assert ea["energy_error_estimate"] == pytest.approx(eb["energy_error_estimate"], rel=1e-6, abs=1e-14)
        assert ea["position_error_estimate"] == pytest.approx(eb["position_error_estimate"], rel=1e-6, abs=1e-14)
        assert a.stats.max_violation == pytest.approx(b.stats.max_violation, abs=1e-14)


def test_the_fused_checks_refuse_a_nan_the_maxima_would_hide():
    """CasADi's ``fmax`` drops a NaN, so a NaN multiplier (∇ₓL not finite while the point
    is) would vanish from the fused function's stationarity maximum: its finiteness
    sentinel must carry it, as the numpy path's comparisons do."""
    from rodopt.nlp.cache import get_stacked
    from rodopt.nlp.fused import fields, levels_function
    from rodopt.nlp.ipopt import ipopt_options
    from rodopt.nlp.numeric import call
    res = rodopt.solve(pinned(1.0), 8, richardson=3)  # its end position: constraint rows
    sts = [sol.structure for sol in res.levels]
    stack, _ = get_stacked(sts, ipopt_options(1e-10, 3000, False, None))
    fused = levels_function(stack, built=True)
    x, p = np.concatenate([s.x for s in res.levels]), res.levels[0].p
    lam = np.concatenate([s.lam_g for s in res.levels])
    ok = fields(fused, call(fused.fn, [x, p, lam])[0].reshape(-1, 1))
    assert np.isfinite(ok["sentinel"]).all() and np.isfinite(ok["r"]).all() and len(lam)
    lam[0] = np.nan
    bad = fields(fused, call(fused.fn, [x, p, lam])[0].reshape(-1, 1))
    assert np.isfinite(bad["r"]).all()  # the maximum hides it ...
    assert not np.isfinite(bad["sentinel"]).all()  # ... the sentinel does not


def test_a_batch_maps_the_point_functions_block_diagonally_and_builds_nothing_per_point():
    """``BatchNLP``: IPOPT's functions of K points are the point's own, mapped: the
    batch's objective, constraints, gradient, Jacobian and Lagrangian Hessian at random
    points, parameters and multipliers equal the point's evaluated point by point (the
    Jacobian and Hessian as the block-diagonal matrix of the point's blocks), for a planar
    point and for the framed Richardson stack of two levels; the batch's graph is the same
    few nodes for 3 and 40 points (nothing is expanded or differentiated per point).  The
    sweep's defaults: 32 planar points per call, 8 3D ones, 8 with obstacles."""
    import scipy.linalg

    from rodopt.batch import BATCH, BATCH_3D, BATCH_CONTACT, default_batch
    from rodopt.nlp.cache import get_batch
    from rodopt.nlp.ipopt import ipopt_options
    from rodopt.nlp.structure import structure_of

    assert default_batch("planar") == BATCH == 32
    assert default_batch("framed") == default_batch("spatial") == BATCH_3D == 8
    assert default_batch("planar", contact=True) == default_batch("framed", contact=True) == BATCH_CONTACT == 8
    ip = ipopt_options(1e-10, 3000, False, None)
    twisted = rodopt.Scene(rodopt.Rod(1.0, 1.0, 0.7), rodopt.Clamp(),
                           rodopt.Clamp((0.6, 0.2, 0.3), (0, 1, 0), (0, 0, 1), turns=0.3))
    rng = np.random.default_rng(3)
    for scene, levels in ((cantilever(2.0), 1), (twisted, 2)):
        st = structure_of(scene, 6)
        assert st.model == ("planar" if levels == 1 else "framed")
        sts = [st.refined(2**k) for k in range(levels)]
        K = 3
        batch, _ = get_batch(sts, K, ip)
        n, m, q = batch.point_sizes
        x, p, lam = rng.normal(size=(K, n)), rng.normal(size=(K, q)), rng.normal(size=(K, m))
        point, many = batch.base.solver, batch.solver
        f1 = [float(point.get_function("nlp_f")(x[k], p[k])) for k in range(K)]
        assert float(many.get_function("nlp_f")(x.ravel(), p.ravel())) == pytest.approx(sum(f1), rel=1e-12)
        g = np.concatenate([np.asarray(point.get_function("nlp_g")(x[k], p[k])).ravel() for k in range(K)])
        np.testing.assert_allclose(np.asarray(many.get_function("nlp_g")(x.ravel(), p.ravel())).ravel(), g,
                                   rtol=1e-12, atol=1e-12)
        grad = np.concatenate([np.asarray(point.get_function("nlp_grad_f")(x[k], p[k])[1]).ravel()
                               for k in range(K)])
        np.testing.assert_allclose(np.asarray(many.get_function("nlp_grad_f")(x.ravel(), p.ravel())[1]).ravel(),
                                   grad, rtol=1e-12, atol=1e-12)
        jac = scipy.linalg.block_diag(*[np.asarray(point.get_function("nlp_jac_g")(x[k], p[k])[1].full())
                                        for k in range(K)])
        np.testing.assert_allclose(many.get_function("nlp_jac_g")(x.ravel(), p.ravel())[1].full(), jac,
                                   rtol=1e-12, atol=1e-12)
        hess = scipy.linalg.block_diag(*[point.get_function("nlp_hess_l")(x[k], p[k], 1.5, lam[k]).full()
                                         for k in range(K)])
        np.testing.assert_allclose(many.get_function("nlp_hess_l")(x.ravel(), p.ravel(), 1.5, lam.ravel()).full(),
                                   hess, rtol=1e-12, atol=1e-12)
        big, _ = get_batch(sts, 40, ip)
        assert many.get_function("nlp_hess_l").name() == "hess_lag"  # the mapped one, not CasADi's own
        assert big.solver.get_function("nlp_hess_l").n_nodes() == many.get_function("nlp_hess_l").n_nodes()


def test_a_batch_of_a_point_that_does_not_expand_maps_its_mx_functions_and_expansion_is_tried_once(monkeypatch):
    """A point whose graph does not expand to SX (made to here: every expanding nlpsol
    raises, as CasADi does for an MX operation without an SX form) is batched from its
    MX graph's functions: the batched points are the points alone, and the expansion was
    tried once for batches of two sizes (not once per K)."""
    import casadi as ca

    from rodopt.nlp.cache import _CACHE, clear_cache

    clear_cache()
    real, tried = ca.nlpsol, []

    def no_sx(*args):
        if len(args) > 3 and args[3].get("expand"):
            tried.append(args[0])
            raise RuntimeError("no SX form (made to fail here)")
        return real(*args)

    monkeypatch.setattr(ca, "nlpsol", no_sx)
    first = rodopt.solve(cantilever(1.0), 12)
    many = rodopt.solve_many([cantilever(a) for a in (1.1, 1.2, 1.3)], 12, initial=first, batch=3)
    more = rodopt.solve_many([cantilever(a) for a in (1.4, 1.5)], 12, initial=first, batch=2)
    bases = [nlp for nlp in _CACHE.values() if nlp.__dict__.get("_batches")]
    assert len(bases) == 1 and sorted(K for K, _ in bases[0]._batches) == [2, 3]
    assert not any(b.expanded for b in bases[0]._batches.values()) and not bases[0].post.is_a("SXFunction")
    assert len(tried) == 1
    for a, res in zip((1.1, 1.2, 1.3, 1.4, 1.5), many + more):
        assert res.success and res.stats.extra["batch"]["alone"] is None
        alone = rodopt.solve(cantilever(a), 12, initial=first)
        np.testing.assert_allclose(res.positions, alone.positions, atol=1e-8)
