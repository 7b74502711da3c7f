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
import os
import time

import fuzz_checks as fc
import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, given, settings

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
