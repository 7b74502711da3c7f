"""Fuzz suite: rodopt never reports a wrong answer as right, and refuses bad input with a
ValueError.

Random scenes (``fuzz_checks.scene_specs``: rods of length and stiffness 1e-3 to 1e3,
C/B 0.1 to 10, clamps with random tangents, normals and turns, pins, slides, free ends
with forces and planar moments, gravity, N from 3 to 200, sometimes richardson=2) are
solved, and every success is checked with physics rodopt does not compute for itself
(``fuzz_checks.check_success``): the end conditions, equal edges, orthonormal
right-handed frames, global force and moment balance, the discrete moment balance at
every interior node, the documented energy of the returned shape, no NaN; then N
against 2N, Richardson against the 2N solve alone, and every "stable" verdict against a
perturbed re-solve.  Random bad calls of the public API must raise ValueError.

Batches (``solve_many``): each random spec becomes a family of 4–6 scenes of one
structure (its end forces, free-end moments and loads scaled by 1, 1 + s, 1 + 2s, ...),
solved in one IPOPT call (``batch=len(family)``, richardson as the spec says, from the
default start or warm from a lone solve of the first scene); every batched success must
pass ``check_success`` and agree with a lone ``solve`` of its scene from the same start,
or be an equilibrium that a lone solve started at it keeps (another branch); the lone
solves' successes are checked too.  ``DEFAULT_FAMILIES`` families by default (≈ 5 s),
``LONG_FAMILIES`` in the long profile (≈ 1.5 min, section "batches" of the report).

Profiles
--------
default (part of the normal test run, ≈ 10–20 s)
    ``DEFAULT_SCENES`` scenes and ``DEFAULT_BAD_CALLS`` bad calls, derandomized; one
    test per kind of failure, so a known rodopt defect is an ``xfail(strict=True)`` of
    its own kind and every other check still runs (and fails) on its own.
long (``pytest -m fuzz tests/test_fuzz.py``)
    ``LONG_FACTOR`` × more of each, every bad value of the tables once, and, if the
    environment variable ``RODOPT_FUZZ_REPORT`` names a file, the counts, failures and
    notes written there as JSON.
"""
import json
import math
import os
import time
import warnings
from typing import Optional

import fuzz_checks as fc
import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

import rodopt as R

DEFAULT_SCENES = 120
DEFAULT_BAD_CALLS = 300
LONG_FACTOR = 10

#: every kind of failure a scene can record (fuzz_checks), one default test each
SCENE_FAILURES = (
    "exception other than ValueError", "status", "verdict of a failure", "verdict", "NaN in a success", "shape",
    "success whose nodes cannot hold the feasibility tolerance", "reactions keys", "default clamp normal",
    "support position", "slide reaction along the slide", "pin moment", "clamp tangent", "clamp director",
    "clamp moment vs its half cell",
    "clamp torque", "edge length", "frames orthonormal", "frames right-handed", "frame tangent along edge",
    "force balance", "moment balance", "energy bookkeeping", "elastic energy of the returned shape",
    "local moment balance", "negative elastic energy", "twist energy without twist",
    "richardson estimates missing", "richardson false success across branches", "richardson N level",
    "richardson verdict vs its N level", "stable verdict but a nearby lower energy",
    "stable verdict but the perturbed solve lands elsewhere",
    "planar stable verdict but a lower energy out of the plane",
    "planar stable verdict but unstable in the framed model",
)
BAD_FAILURES = (
    "bad input: another exception than ValueError", "bad input accepted as a success",
    "bad input not refused (no ValueError)", "extreme input: another exception than ValueError",
    "extreme input: success that fails the physics checks",
)
# --------------------------------------------------------------------------- known defects
# rodopt defects found by this suite, all fixed since; each has a minimal reproduction at the end
# of the file, now a regression test
ENERGY_OF_UNIT_ROWS = (
    "rodopt defect: spatial/framed energies are the NLP objective at unit-vector variables with |t|² − 1 ≠ 0; "
    "the sin² term 1 − t_i·t_{i+1} absorbs it, an error ~N²·(|t|²−1)·B/L that is not the energy of the "
    "returned shape (negative bending energies of straight rods)")
PLANAR_VERDICT = (
    "rodopt defect: the planar model's stability verdict sees in-plane perturbations only; planar equilibria "
    "that are unstable out of the plane are reported 'stable' (framed model at the same point: unstable)")
NOT_VALUEERROR = (
    "rodopt defect: richardson=2.0/3.0 (TypeError from range()), Ring initial=object() (TypeError in "
    "ring_state), a Free.moment scene with model='spatial'/'framed' (TypeError) raise other than ValueError")
FAR_ANCHOR = (
    "rodopt defect: scenes ≳ 1e9 L from the origin are reported as successes although their float64 nodes "
    "cannot hold the rows to 1e-7 L (at 1e15 L the nodes are off by ~L, the frames come from rounded nodes)")
FREE_START_MOMENT = ("rodopt defect: Free(moment=...) at the start is silently ignored "
                     "(success, moment balance off by M)")
COMPLEX_INITIAL = "rodopt defect: a complex initial array is cast to real (ComplexWarning) and solved"
SLIDE_DRIFT = ("rodopt defect: a support sliding along a line the load does not push along (a zero mode) can "
               "drift to ~1e15 L at small N and the success has NaN frames")

#: rodopt defects the default examples hit (kind -> reason); strict: a fix makes the test
#: XPASS, i.e. fail, so the mark is removed with the fix
KNOWN_DEFECTS: dict = {}  # all fixed (their reproductions below are now regression tests)


def _settings(n: int):
    return settings(max_examples=n, deadline=None, derandomize=True, database=None,
                    phases=[Phase.explicit, Phase.generate], suppress_health_check=list(HealthCheck))


def run_scenes(n: int, rec=None) -> "fc.Recorder":
    rec = fc.Recorder() if rec is None else rec
    t0 = time.perf_counter()

    @_settings(n)
    @given(spec=fc.scene_specs())
    def scenes(spec):
        fc.run_scene(spec, rec)

    scenes()
    rec.worst["seconds"] = time.perf_counter() - t0
    return rec


def run_bad_calls(n: int, rec=None, exhaustive: bool = False) -> "fc.Recorder":
    rec = fc.Recorder() if rec is None else rec
    t0 = time.perf_counter()

    @_settings(n)
    @given(call=fc.bad_calls())
    def bad(call):
        fc.run_bad_call(*call, rec)

    bad()
    if exhaustive:
        for label, values, call in fc.BAD_CALLS:
            for v in values:
                fc.run_bad_call(label, v, call, rec)
    for label, values, make in fc.EXTREME_CALLS:
        for v in values:
            fc.run_extreme_call(label, v, make, rec)
    rec.worst["seconds"] = time.perf_counter() - t0
    return rec


def _params(kinds):
    return [pytest.param(k, marks=pytest.mark.xfail(strict=True, reason=KNOWN_DEFECTS[k]))
            if k in KNOWN_DEFECTS else k for k in kinds]


def _listing(rec, kind: str) -> str:
    items = [f for f in rec.failures if f["kind"] == kind]
    n = rec.counts.get("failure: " + kind, 0)
    return f"{n} × {kind}:\n" + "\n\n".join(f"{f['detail']}\n{f['snippet']}" for f in items[:5])


# --------------------------------------------------------------------------- default profile
@pytest.fixture(scope="module")
def scenes_default():
    return run_scenes(DEFAULT_SCENES)


@pytest.fixture(scope="module")
def bad_default():
    return run_bad_calls(DEFAULT_BAD_CALLS)


@pytest.mark.parametrize("kind", _params(SCENE_FAILURES))
def test_fuzz_scenes(scenes_default, kind):
    n = scenes_default.counts.get("failure: " + kind, 0)
    assert n == 0, _listing(scenes_default, kind)


def test_fuzz_scenes_cover_the_checks(scenes_default):
    """Every failure has a kind of its own test, and the examples reach the checks."""
    c = scenes_default.counts
    unknown = {f["kind"] for f in scenes_default.failures} - set(SCENE_FAILURES)
    assert not unknown, unknown
    assert c["scenes"] == DEFAULT_SCENES
    assert c["successes"] >= 0.5 * DEFAULT_SCENES, scenes_default.summary()
    assert c["verdict: stable"] >= 5 and c["stable: returns after perturbation"] >= 1, scenes_default.summary()
    assert c["N vs 2N: one branch"] >= 5 and c["richardson: agrees with 2N alone"] >= 2, scenes_default.summary()
    assert any(k.startswith("success: framed") for k in c), scenes_default.summary()


@pytest.mark.parametrize("kind", _params(BAD_FAILURES))
def test_fuzz_bad_input(bad_default, kind):
    n = bad_default.counts.get("failure: " + kind, 0)
    assert n == 0, _listing(bad_default, kind)


def test_fuzz_bad_input_covered(bad_default):
    unknown = {f["kind"] for f in bad_default.failures} - set(BAD_FAILURES)
    assert not unknown, unknown
    assert bad_default.counts["bad calls"] == DEFAULT_BAD_CALLS
    assert bad_default.counts["extreme calls"] == sum(len(v) for _, v, _ in fc.EXTREME_CALLS)


# --------------------------------------------------------------------------- batches (solve_many)
DEFAULT_FAMILIES = 16
LONG_FAMILIES = 400
#: a family's load factors are 1, 1 + s, 1 + 2s, ...: near points (one branch, the batch
#: case of a sweep) and far ones (a hard point in the batch, which is then solved alone)
FAMILY_STEPS = (0.02, 0.1, 0.5, 2.0)
#: a batched point against the lone solve from the same start, in units of L: both stop at
#: IPOPT's tol = 1e-10 per nondimensional variable, ≤ ~1e-8 over the ≤ 2N ≤ 800 variables
#: of a mode, so δ ≈ 1e-8/λ apart along a mode of reduced eigenvalue λ: 1e-6 L is 100× that
#: for λ ≥ 1e-2; beyond, fc.SOFT_RESIDUAL/|λ| (the bound of the perturbation check), with
#: the energies then equal to fc.ENERGY_DROP_RTOL
AGREE_TOL = 1e-6
#: the most a batched point may lie from the lone solve along a soft mode, in units of L
SOFT_CAP = 1e-3
#: every kind of failure a family can record, one default test each
BATCH_FAILURES = (
    "batch: exception other than ValueError", "batch: ValueError although every scene solves alone",
    "batch: result list", "batch: status", "batch: verdict of a failure", "batch: richardson estimates missing",
    "batch: false success (fails the physics checks)", "lone: false success (fails the physics checks)",
    "batch: success that a lone solve from it does not keep (disagrees with the lone solve)",
)


def scaled_spec(spec: dict, f: float) -> dict:
    """``spec`` with its end forces, free-end moments and uniform loads times ``f`` > 0:
    only NLP parameters change (a zero stays zero, a direction stays), so the scenes of a
    family share one structure (supports, slides, N, model)."""
    def support(s):
        s = {**s, "force": tuple(f * x for x in s["force"])}
        if s["kind"] == "free":
            s["moment"] = f * s["moment"]
        return s
    return {**spec, "start": support(spec["start"]), "end": support(spec["end"]),
            "loads": [tuple(f * x for x in q) for q in spec["loads"]]}


def family_snippet(specs: list, warm: bool, ipopt: Optional[dict] = None) -> str:
    """Python that rebuilds a family (``fc.snippet`` of each scene) and solves it batched."""
    N, rich = specs[0]["N"], specs[0]["richardson"]
    lines = ["scenes = []"]
    for s in specs:
        lines += [fc.snippet(s).rsplit("\nres = ", 1)[0], "scenes.append(scene)"]
    opts = (f", richardson={rich}" if rich else "") + (f", ipopt={ipopt!r}" if ipopt else "")
    if warm:
        lines.append(f"first = R.solve(scenes[0], N={N}{opts})")
    lines.append(f"out = R.solve_many(scenes, N={N}, batch={len(specs)}{opts}{', initial=first' if warm else ''})")
    return "\n".join(lines)


def _call(rec, code: str, what: str, fn):
    """``fn()``; a ValueError gives None, any other exception is a failure (None)."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return fn()
    except ValueError:
        rec.count(f"{what}: ValueError")
    except Exception as exc:  # noqa: BLE001 — any other exception is the failure
        rec.fail("batch: exception other than ValueError", f"{what}: {type(exc).__name__}: {exc}"[:400], code)
    return None


def _softest(res) -> float:
    """|smallest reduced eigenvalue| of a success (nan if unavailable)."""
    try:
        ev = np.asarray(res.stability.eigenvalues, dtype=float)
    except Exception:  # noqa: BLE001 — the tolerance then stays AGREE_TOL
        return float("nan")
    return float(np.min(np.abs(ev))) if ev.size else float("nan")


def _energy(scene, res) -> float:
    E = fc.own_energy(scene, res)
    return res.energy if E is None else E


def _lone_right(scene, lone, opts: dict, rec, code: str, what: str) -> bool:
    """A lone solve's success passes ``check_success`` too (else a false success of the
    lone path, recorded)."""
    sub = fc.Recorder()
    extra = lone.stats.extra.get("richardson") if opts["richardson"] else None
    if opts["richardson"] and extra is None:
        sub.fail("richardson estimates missing", "res.stats.extra has no 'richardson'", code)
    elif fc.check_success(scene, lone, sub, code, extra):
        return True
    for f in sub.failures:
        rec.fail("lone: false success (fails the physics checks)", f"{what}: [{f['kind']}] {f['detail']}", code)
    return False


def _against_lone(scene, res, start, opts: dict, k: int, rec, code: str) -> None:
    """A batched success against the lone solve of its scene from the same start; apart,
    it must be an equilibrium that a lone solve started at it keeps (another branch)."""
    N, L = res.N, scene.rod.length
    more = "".join(f", {key}={v!r}" for key, v in opts.items() if v)
    lcode = code + f"\nlone = R.solve(scenes[{k}], N={N}{', initial=first' if start is not None else ''}{more})"
    lone = _call(rec, lcode, "lone solve", lambda: R.solve(scene, N, initial=start, **opts))
    if lone is None or not lone.success:
        rec.count("vs lone: lone not a success" if lone is not None else "vs lone: lone refused")
        return
    if not _lone_right(scene, lone, opts, rec, lcode + "\nres = lone", f"point {k}, the lone solve"):
        return
    dx = fc._nodes_distance(res.positions, lone.positions)
    rec.worst["batch vs lone / AGREE_TOL L"] = max(rec.worst.get("batch vs lone / AGREE_TOL L", 0.0),
                                                  dx / (AGREE_TOL * L))
    if dx <= AGREE_TOL * L:
        rec.count("vs lone: agree")
        return
    softest = [v for v in (_softest(res), _softest(lone)) if math.isfinite(v)]
    lam = min(softest) if softest else math.nan
    # along a soft mode the two may differ by SOFT_RESIDUAL/λ, but never by more than SOFT_CAP
    tol = (min(max(AGREE_TOL, fc.SOFT_RESIDUAL / lam if lam > 0 else math.inf), SOFT_CAP) if softest
           else AGREE_TOL) * L
    sc = fc.scales(scene, res)
    E_b, E_l = _energy(scene, res), _energy(scene, lone)
    detail = (f"point {k}: node distance batched vs lone {dx:.3e} (L = {L:.3g}, allowed {tol:.3e}), E batched "
              f"{E_b:.12g}, E lone {E_l:.12g} (energy scale {sc.energy:.3g}), softest |λ| {lam:.3e}, verdicts "
              f"{res.stability.verdict}/{lone.stability.verdict}; batch {res.stats.extra.get('batch')}")
    if dx <= tol and abs(E_b - E_l) <= fc.ENERGY_DROP_RTOL * sc.energy:
        rec.note("batched point apart from the lone solve along a soft mode (equal energies)", detail, lcode)
        return
    back = _call(rec, code, "lone solve from the batched point", lambda: R.solve(scene, N, initial=res, **opts))
    moved = fc._nodes_distance(back.positions, res.positions) if back is not None and back.success else math.inf
    detail += f"; a lone solve from the batched point: {getattr(back, 'status', None)}, moves it {moved:.3e}"
    pcode = lcode + f"\nback = R.solve(scenes[{k}], N={N}, initial=out[{k}]{more})"
    if back is not None and back.success and not _lone_right(scene, back, opts, rec, pcode + "\nres = back",
                                                              f"point {k}, the lone solve from the batched point"):
        return
    if back is not None and back.success and moved <= tol:  # a failed re-solve is never "another branch"
        rec.note("batched point on another branch than the lone solve (a lone solve from it keeps it)", detail, pcode)
    else:
        rec.fail("batch: success that a lone solve from it does not keep (disagrees with the lone solve)", detail,
                 pcode)


def run_family(spec: dict, K: int, step: float, warm: bool, rec, multipliers: bool = False) -> None:
    """Solve the family of ``spec`` (K scenes, load factors 1 + k·step) in one batch and
    check every point (see the module doc); ``warm``: from a lone solve of the first
    scene, and with ``multipliers`` from its multipliers too (IPOPT's warm start)."""
    rec.count("families")
    N, rich = spec["N"], spec["richardson"]
    ipopt = {"warm_start_init_point": "yes"} if warm and multipliers else None
    opts = {"richardson": rich, "ipopt": ipopt}
    specs = [scaled_spec(spec, 1.0 + k * step) for k in range(K)]
    code = family_snippet(specs, warm, ipopt)
    scenes = _call(rec, code, "families: construction", lambda: [fc.build_scene(s) for s in specs])
    if scenes is None:
        return
    start = None
    if warm:
        first = _call(rec, code, "families: lone solve of the first", lambda: R.solve(scenes[0], N, **opts))
        if first is None:
            return
        start = first if first.success else None
        rec.count(("families: warm" + (" with multipliers" if ipopt else "")) if first.success
                  else "families: cold (the first alone failed)")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            out = R.solve_many(scenes, N, batch=K, initial=start, **opts)
    except ValueError as exc:
        alone = [_call(rec, code, "families: scene alone after the batch's ValueError",
                       lambda s=s: R.solve(s, N, initial=start, **opts)) for s in scenes]
        if all(r is not None for r in alone):
            rec.fail("batch: ValueError although every scene solves alone", f"{exc}"[:400], code)
        else:
            rec.count("families: refused (ValueError)")
        return
    except Exception as exc:  # noqa: BLE001
        rec.fail("batch: exception other than ValueError", f"solve_many: {type(exc).__name__}: {exc}"[:400], code)
        return
    if not (isinstance(out, list) and len(out) == K and all(isinstance(r, R.Result) for r in out)):
        rec.fail("batch: result list", f"expected {K} Results, got {type(out).__name__} {out!r}"[:400], code)
        return
    rec.count("families: solved" + (" richardson" if rich else ""))
    for k, (scene, res) in enumerate(zip(scenes, out)):
        rec.count("points")
        pcode = code + f"\nres = out[{k}]  # load factor {1.0 + k * step:g}"
        batch = res.stats.extra.get("batch")
        if batch is None:
            rec.count("points: not batched (planned alone)")
        elif batch.get("alone") is not None:
            rec.count("points: re-solved alone inside a batch")
            rec.count("alone: " + str(batch["alone"]).split(": ")[-1])
        if res.status not in R.STATUSES or not res.message or res.N != N:
            rec.fail("batch: status", f"point {k}: status {res.status!r}, N {res.N} (asked {N})", pcode)
        if not res.success:
            rec.count(f"points: not a success ({res.status})")
            if res.stability.verdict != "unknown":
                rec.fail("batch: verdict of a failure", f"point {k}: {res.status}, {res.stability.verdict}", pcode)
            continue
        rec.count("successes")
        rec.count(f"success: {res.stats.model}" + (" richardson" if rich else "") +
                  (" (re-solved alone)" if batch and batch.get("alone") else ""))
        extra = res.stats.extra.get("richardson") if rich else None
        if rich and extra is None:
            rec.fail("batch: richardson estimates missing", f"point {k}: no res.stats.extra['richardson']", pcode)
            continue
        sub = fc.Recorder()
        good = fc.check_success(scene, res, sub, pcode, extra)
        for key, v in sub.worst.items():
            rec.worst[key] = max(rec.worst.get(key, 0.0), v)
        if not good:
            how = f"re-solved alone: {batch['alone']}" if batch and batch.get("alone") else "batched"
            lone = _call(rec, pcode, "lone solve of a false success", lambda: R.solve(scene, N, initial=start, **opts))
            if lone is not None and lone.success:
                again = fc.Recorder()
                fc.check_success(scene, lone, again, "", extra and lone.stats.extra.get("richardson"))
                dx = fc._nodes_distance(lone.positions, res.positions)
                how += f"; the lone solve from the same start is {dx:.3e} away and fails " \
                    f"{sorted({f['kind'] for f in again.failures})}"
            for f in sub.failures:
                rec.fail("batch: false success (fails the physics checks)",
                         f"point {k} ({how}): [{f['kind']}] {f['detail']}", f["snippet"])
            continue
        rec.count("successes: checked")
        _against_lone(scene, res, start, opts, k, rec, pcode)


def run_batches(n: int, rec=None) -> "fc.Recorder":
    rec = fc.Recorder() if rec is None else rec
    t0 = time.perf_counter()
    seen = set()

    @_settings(n)
    @given(spec=fc.scene_specs(), K=st.integers(4, 6), step=st.sampled_from(FAMILY_STEPS), warm=st.booleans(),
           multipliers=st.booleans())
    def families(spec, K, step, warm, multipliers):
        seen.add(json.dumps(spec, sort_keys=True))
        run_family(spec, K, step, warm, rec, multipliers)

    families()
    rec.counts["distinct specs"] = len(seen)
    rec.worst["seconds"] = time.perf_counter() - t0
    return rec


@pytest.fixture(scope="module")
def batches_default():
    return run_batches(DEFAULT_FAMILIES)


@pytest.mark.parametrize("kind", _params(BATCH_FAILURES))
def test_fuzz_batches(batches_default, kind):
    n = batches_default.counts.get("failure: " + kind, 0)
    assert n == 0, _listing(batches_default, kind)


def test_fuzz_batches_cover_the_checks(batches_default):
    c = batches_default.counts
    unknown = {f["kind"] for f in batches_default.failures} - set(BATCH_FAILURES)
    assert not unknown, unknown
    assert c["families"] == DEFAULT_FAMILIES
    assert c["successes: checked"] >= 2 * DEFAULT_FAMILIES, batches_default.summary()
    assert c["vs lone: agree"] >= DEFAULT_FAMILIES, batches_default.summary()
    # the batch path itself ran: most successes came from the batched call, not a lone re-solve
    batched = c["successes"] - sum(v for k, v in c.items() if k.startswith("success: ") and "re-solved alone" in k)
    assert batched >= 2 * DEFAULT_FAMILIES, batches_default.summary()


# --------------------------------------------------------------------------- long profile
def _write_report(section: str, rec) -> None:
    path = os.environ.get("RODOPT_FUZZ_REPORT")
    if not path:
        return
    data = {}
    if os.path.exists(path):
        try:
            with open(path) as f:
                data = json.load(f)
        except (OSError, ValueError):
            data = {}
    data[section] = rec.as_json()
    with open(path, "w") as f:
        json.dump(data, f, indent=1, default=str)


@pytest.mark.fuzz
def test_fuzz_long_scenes():
    rec = run_scenes(LONG_FACTOR * DEFAULT_SCENES)
    _write_report("scenes", rec)
    assert not rec.failures, rec.summary()


@pytest.mark.fuzz
def test_fuzz_long_batches():
    rec = run_batches(LONG_FAMILIES)
    _write_report("batches", rec)
    assert not rec.failures, rec.summary()


@pytest.mark.fuzz
def test_fuzz_long_bad_input():
    rec = run_bad_calls(LONG_FACTOR * DEFAULT_BAD_CALLS, exhaustive=True)
    _write_report("bad_input", rec)
    assert not rec.failures, rec.summary()


# --------------------------------------------------------------------------- minimal reproductions
def _right_or_refused(scene, N, **kw) -> None:
    """The call raises ValueError, or does not succeed, or succeeds with a right answer."""
    try:
        res = R.solve(scene, N, **kw)
    except ValueError:
        return
    rec = fc.Recorder()
    assert not res.success or fc.check_success(scene, res, rec, ""), rec.summary()


def test_defect_energy_is_that_of_the_returned_shape():
    scene = R.Scene(R.Rod(1.0, 1.0, 1.0), R.Pin(), R.Free(), loads=(R.UniformLoad((0.0, 0.3, -1.0)),))
    res = R.solve(scene, 200)  # hangs straight: E_bend = 0
    assert res.success and res.stats.model == "spatial"
    # was -1.5e-8; now round-off only: (1 − t·t')/h summed over N nodes of unit tangents
    # carries ~ε·N² (B/L units)
    assert res.bending_energy >= -10 * np.finfo(float).eps * 200**2, res.bending_energy
    assert abs(res.bending_energy - fc.elastic_energy(scene, res)[0]) <= 1e-10 * abs(res.energy)


def test_defect_planar_stable_verdict_out_of_the_plane():
    scene = R.Scene(R.Rod(1.2383772512794926, 1.2383772512794926, 1.2383772512794926),
                    R.Pin(position=(0.0, -0.9035345208941805, 0.0)),
                    R.Clamp(position=(0.3772826960479862, -0.8684016776816763, 0.0),
                            tangent=(0.6216099682706644, 0.7833269096274834, 0.0)))
    res = R.solve(scene, 40)
    framed = R.solve(scene, 40, model="framed", initial=res)  # the same point, in 3D
    assert res.success and framed.success
    assert np.max(np.abs(framed.positions - res.positions)) < 1e-9
    assert not (res.stability.verdict == "stable" and framed.stability.verdict == "unstable"), \
        (res.stability.eigenvalues[:3], framed.stability.eigenvalues[:3])


def test_defect_free_start_moment():
    _right_or_refused(R.Scene(R.Rod(1.0, 1.0, 1.0), R.Free(moment=1.0), R.Clamp(position=(1.0, 0.0, 0.0))), 20)


@pytest.mark.parametrize("call", [
    lambda: R.solve(R.Scene(R.Rod(), R.Clamp(), R.Free(force=(0.0, -1.0, 0.0))), 10, richardson=2.0),
    lambda: R.solve(R.Ring(R.Rod(), 0.0), 10, initial=object()),
    lambda: R.solve(R.Scene(R.Rod(), R.Clamp(), R.Free(moment=1.0)), 10, model="framed"),
], ids=["richardson=2.0", "Ring initial=object()", "Free.moment model=framed"])
def test_defect_bad_input_raises_value_error(call):
    with pytest.raises(ValueError):
        call()


def test_defect_complex_initial():
    with pytest.raises(ValueError):
        R.solve(R.Scene(R.Rod(), R.Clamp(), R.Free(force=(0.0, -1.0, 0.0))), 10,
                initial=np.array([[0.0, 0.0, 0.0], [1.0 + 1.0j, 0.0, 0.0]]))


def test_defect_far_anchor():
    _right_or_refused(R.Scene(R.Rod(), R.Clamp(position=(1e15, 0.0, 0.0)), R.Free(force=(0.0, -1.0, 0.0))), 10)


def test_defect_slide_drift():
    scene = R.Scene(R.Rod(0.05957075878194552, 0.0010956274752975826, 0.0010956274752975826), R.Free(),
                    R.Pin(position=(0.015940660976778456, 0.08248478169904208, -0.08477020120742003),
                          slide=(0.30791269000607563, 0.23415988533519022, 0.9221490787465078)),
                    loads=(R.UniformLoad((3.804230571552441, 2.8930220264899407, -2.004882526367897)),))
    _right_or_refused(scene, 3)


def test_defect_slide_drift_far_off():
    """A clamp sliding along a line the net load does not push along (a zero mode): IPOPT
    converged with the rod drifted ≈ 4e8 L along it (N = 126, and Richardson at 63/126),
    where double precision cannot hold the rows to 1e-7 L, and rodopt called it a success
    (found by the batch fuzz in its lone re-solves); now ``unrepresentable``, or right."""
    scene = R.Scene(R.Rod(14.618420801420017, 40.75563591369744, 4.556891475292349),
                    R.Clamp(position=(31.343710895923714, -20.27479024226553, 0.0),
                            tangent=(-0.14533731518151008, -0.9893821631785316, 0.0), turns=0.5788956213992207,
                            slide=(-0.95652252380132, 0.2916584671507985, 0.0),
                            force=(-9.008824638049992, 38.61417977951871, 0.0)),
                    R.Free(force=(33.05083790406081, 109.03421446387276, 0.0)),
                    loads=(R.UniformLoad((1.435056438193328, 0.0, 0.0)),))
    _right_or_refused(scene, 126)
    _right_or_refused(scene, 63, richardson=2)


def test_defect_slide_drift_warm_spatial():
    """The same zero mode in 3D (a free start, a sliding clamp at the end, N = 3), warm
    from the neighbouring load: the rod drifted ~1e17 L and succeeded."""
    def scene(f):
        return R.Scene(R.Rod(3.3762198840056663, 0.005180777427739302, 0.005180777427739302), R.Free(),
                       R.Clamp(position=(4.466652903725749, 1.1918730744747692e-274, -7.069453528731302),
                               tangent=(0.1954034108094394, 0.3043160879421669, 0.932313909401556),
                               normal=(0.5037392001684489, 0.7845100661414514, -0.36165007166650365),
                               slide=(0.11994463147696814, 8.962888841641291e-208, -0.9927805826968285)),
                       loads=(R.UniformLoad((f * 0.00013364602292717444, f * 9.986728316837763e-211,
                                             f * 1.6146692680891792e-05)),))
    first = R.solve(scene(1.0), 3, ipopt={"warm_start_init_point": "yes"})
    _right_or_refused(scene(3.0), 3, initial=first)
