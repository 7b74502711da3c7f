"""Peer benchmark with contact: a cantilever pushed onto a rigid floor, rodopt against
PyElastica's ``RodPlaneContact`` (dynamic relaxation with a penalty floor), at equal error.

Scene (the one of ``tests/test_contact.py``)
--------------------------------------------
Length L = 1, bending stiffness B = EI = 1, rod radius a = 0.01, clamped at the origin
with tangent +x, dead tip force (0, -P, 0) with P = 5, no gravity, a rigid frictionless
floor y >= -d with d = 0.3 (the half-space below the plane through (0, -d, 0) with normal
+y).  The free cantilever under P = 5 would take its tip to y ~ -0.6: the tip rests on the
floor (its centreline at y = -(d - a) = -0.29) and the floor carries R of the load.

Reference (neither code computes it): the elliptic cantilever under the tip load P - R
whose tip is at y = -(d - a) (Bisshopp & Drucker's closed form, R by brentq:
``rodopt.references.contact.cantilever_on_floor``, or the same computation here if that
module is absent), cross-checked by this script's own ``scipy.integrate.solve_bvp`` of
B theta'' = (P - R) cos theta with theta(0) = 0, theta'(L) = 0, y(L) = -(d - a) and R
unknown.  R = 4.04655, tip x = 0.948001, tip angle -0.4428 rad.

Errors: tip error |tip - tip_ref| / L (the 2-D tip vector), force error
|R_code - R_ref| / R_ref (the resultant floor force).  A configuration "reaches" a
tolerance when both are at or below it.

PyElastica model (the same inextensible, unshearable rod as ``peer_pyelastica.py``)
-----------------------------------------------------------------------------------
* ``CosseratRod.straight_rod`` with radius r = a = 0.01, E = 4B/(pi r^4) (so EI = 1),
  G = E/3 (Poisson 0.5), density 1/(pi r^2) (mass per length 1: time unit
  L^2 sqrt(rho A/B) = 1).  EA = 4e4: the axial strain under these loads is ~1e-4, a model
  difference below every tolerance used (reported);
* ``OneEndFixedBC`` on node 0 and element 0 (clamp); ``EndpointForces`` on the last node
  ramped over ``ramp``; ``AnalyticalLinearDamper(uniform_damping_constant=gamma)``;
* ``Plane(origin (0, -d, 0), normal +y)`` and ``RodPlaneContact(k, nu)``: a penalty
  spring k per unit penetration of an *element centre* below the plane (distance < r),
  a dashpot nu, and a response force cancelling the element's net force into the plane
  (Gazzola et al. 2018, eq. 4.8).  The contact is registered after the forcing so that
  response sees the tip load.  The floor force is read from the contact's own increment
  of ``external_forces`` (a thin subclass records it), summed over the rod;
* ``PositionVerlet``, dt = safety * min(dx, 1.5 r) / c (c = sqrt(E/rho) = 200), safety
  0.75 (``peer_pyelastica.py`` measured the stability limit at ~0.8-0.9 of this);
* a scan at n = 50 picks gamma and the ramp (gamma in {4, 8, 16, 32, 64}, ramp 0.1 or 0.5),
  then k in {1e4, 1e5}, nu in {1, 30} and a step safety of 0.85 (unstable); the n-sweep
  uses the fastest to 1e-2.  Softened sweeps (``--soft``, default s = 4 and 16) divide the
  shear and axial stiffness by s and multiply the rotational inertia by s: the step grows
  by sqrt(s), the model error by ~s * 1e-4 (a user's speed-up; reported separately);
* stopping: the error is sampled every ``SAMPLE_DT``; ``time_to_tol`` is the first sample
  after which both errors stay below the tolerance (an oracle that knows the reference:
  the most favourable stopping rule PyElastica could have); ``time_to_rest`` is when the
  largest nodal speed first drops below 1e-4 L/T (a rule a user without the reference
  could apply).  Wall time to a sample = seconds * t / T (the step cost is constant).

Why it is the same static problem: the rod is planar, the section circular, the material
nearly inextensible and unshearable (errors ~1e-4, reported), the floor frictionless in
both (RodPlaneContact has no friction), the load dead and reaching its full value at
t = ramp, and the damping vanishes at rest (linear in the velocities), so PyElastica's
rest state is the static equilibrium of its discrete model.  One difference is
PyElastica's own discretisation: it tests contact at element centres, so the tip node
(h/2 beyond the last centre, on a rod sloping at 25 degrees) sits ~0.2 h below the
height where it touches in the continuum; this O(h) error is what PyElastica's contact
model gives and is counted, as is its O(h) error without contact (peer_pyelastica.py).

rodopt: ``R.solve(Scene(Rod(radius=a), Clamp(), Free(force=(0, -P, 0)),
obstacles=(Plane((0, -d, 0), (0, 1, 0)),)), N)``, default options (tol 1e-10).  *warm*:
the NLP of that structure is cached (a second solve, default start, no warm start from a
solution); *cold*: ``rodopt.nlp.cache.clear_cache()`` first, so it includes building the
CasADi NLP; medians of repeats interleaved with the PyElastica runs.

Run (PyElastica is not a rodopt dependency; use a separate venv)::

    python3 -m venv /tmp/pe-venv
    /tmp/pe-venv/bin/pip install pyelastica mpmath -e /path/to/rodopt
    /tmp/pe-venv/bin/python benchmarks/peer_pyelastica_contact.py \\
        --out results/peer-pyelastica-contact.json --md results/peer-pyelastica-contact.md

(about 10 minutes on 2 shared cores; ``--quick`` for a smoke run).  Without pyelastica it prints
``{"skipped": ...}``.
"""
from __future__ import annotations

import argparse
import contextlib
import io
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np
from scipy.integrate import solve_bvp
from scipy.optimize import brentq

import rodopt as R
import rodopt.references as ref
from rodopt.atomic import atomic_write_text
from rodopt.nlp.cache import clear_cache

try:  # PyElastica is an optional peer, not a dependency of rodopt
    import elastica as ea

    HAVE_ELASTICA = True
except Exception:  # pragma: no cover - depends on the environment
    ea = None
    HAVE_ELASTICA = False

LENGTH, EI, P, D, A = 1.0, 1.0, 5.0, 0.3, 0.01
DEPTH = D - A  # the tip centreline's lowest height below the clamp
YOUNGS = 4.0 * EI / (math.pi * A**4)
SHEAR = YOUNGS / 3.0
DENSITY = 1.0 / (math.pi * A**2)
WAVE_SPEED = math.sqrt(YOUNGS / DENSITY)
SAMPLE_DT = 0.02
REST_SPEED = 1e-4
TOLERANCES = (1e-2, 3e-3, 1e-3)
RODOPT_NS = (4, 5, 6, 8, 10, 12, 16, 20, 24, 32, 40, 48, 64, 80, 128)


# ----------------------------------------------------------------------------- reference
def reference() -> dict:
    """Floor force R, tip and tip angle of the continuum scene, two independent ways."""
    try:
        from rodopt.references.contact import cantilever_on_floor

        c = cantilever_on_floor(P * LENGTH**2 / EI, DEPTH)
        floor, tip, source = float(c.floor_force[1]), np.array(c.tip[:2]), "rodopt.references.contact"
    except ImportError:  # the module is newer than this script's rodopt
        carried = brentq(lambda al: ref.cantilever_tip_load(al, -math.pi / 2).tip[1] + DEPTH, 0.0, P, xtol=1e-15)
        floor, tip = P - carried, np.array(ref.cantilever_tip_load(carried, -math.pi / 2).tip[:2])
        source = "brentq on rodopt.references.cantilever_tip_load"

    def rhs(s, y, p):  # theta, theta', x, y; p = P - R (the load the clamp carries)
        return np.vstack([y[1], p[0] * np.cos(y[0]), np.cos(y[0]), np.sin(y[0])])

    def bc(ya, yb, p):
        return np.array([ya[0], ya[2], ya[3], yb[1], yb[3] + DEPTH])

    s = np.linspace(0.0, LENGTH, 101)
    sol = solve_bvp(rhs, bc, s, np.vstack([-0.5 * s, -0.5 + 0 * s, s, -0.3 * s**2]), p=[1.0], tol=1e-12,
                    max_nodes=200_000)
    bvp_tip = sol.y[2:4, -1]
    return {"floor_force": floor, "tip": tip.tolist(), "source": source, "tip_angle": float(sol.y[0, -1]),
            "solve_bvp": {"success": bool(sol.success), "floor_force": P - float(sol.p[0]),
                          "tip": bvp_tip.tolist(), "floor_diff": abs(P - float(sol.p[0]) - floor),
                          "tip_diff": float(np.linalg.norm(bvp_tip - tip))}}


def errors(tip, floor, rf: dict) -> tuple[float, float]:
    return (float(np.linalg.norm(np.asarray(tip[:2]) - rf["tip"])) / LENGTH,
            abs(float(floor) - rf["floor_force"]) / rf["floor_force"])


# ----------------------------------------------------------------------------- rodopt
SCENE = R.Scene(R.Rod(radius=A), R.Clamp(), R.Free(force=(0, -P, 0)),
                obstacles=(R.Plane(point=(0, -D, 0), normal=(0, 1, 0)),))


def rodopt_accuracy(rf: dict) -> list[dict]:
    rows = []
    for N in RODOPT_NS:
        res = R.solve(SCENE, N)
        e_tip, e_f = errors(res.tip, res.contact.total[1], rf)
        rows.append({"N": N, "success": bool(res.success), "tip_error": e_tip, "force_error": e_f,
                     "min_gap": float(np.nanmin(res.contact.gaps)), "iterations": int(res.stats.iterations)})
    return rows


def rodopt_times(N: int, warm: int = 5, cold: int = 3) -> dict:
    """Seconds of ``R.solve(SCENE, N)``: ``cold`` with the NLP cache cleared, then ``warm``."""
    tc, tw = [], []
    for _ in range(cold):
        clear_cache()
        t0 = time.perf_counter()
        res = R.solve(SCENE, N)
        tc.append(time.perf_counter() - t0)
        assert res.success
    for _ in range(warm):
        t0 = time.perf_counter()
        R.solve(SCENE, N)
        tw.append(time.perf_counter() - t0)
    return {"cold": tc, "warm": tw}


def rodopt_first_in_process(N: int) -> dict:
    """Import + first solve in a fresh interpreter (everything cold but the OS's file cache)."""
    code = ("import time; t0 = time.perf_counter(); import rodopt as R; t1 = time.perf_counter(); "
            f"sc = R.Scene(R.Rod(radius={A}), R.Clamp(), R.Free(force=(0, -{P}, 0)), "
            f"obstacles=(R.Plane(point=(0, -{D}, 0), normal=(0, 1, 0)),)); r = R.solve(sc, {N}); "
            "t2 = time.perf_counter(); print(t1 - t0, t2 - t1, r.success)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    return {"N": N, "import_seconds": float(out[0]), "first_solve_seconds": float(out[1]), "success": out[2] == "True"}


# ----------------------------------------------------------------------------- PyElastica
if HAVE_ELASTICA:

    class _Simulator(ea.BaseSystemCollection, ea.Constraints, ea.Forcing, ea.Damping, ea.CallBacks, ea.Contact):
        pass

    class _RecordedPlaneContact(ea.RodPlaneContact):
        """``RodPlaneContact`` that keeps the force it adds to the rod (the floor force)."""

        def __init__(self, k: float, nu: float, store: dict) -> None:
            super().__init__(k, nu)
            self.store = store

        def apply_contact(self, system_one, system_two, time=0.0) -> None:
            before = system_one.external_forces.copy()
            super().apply_contact(system_one, system_two, time)
            self.store["force"] = system_one.external_forces - before

    class _Recorder(ea.CallBackBaseClass):
        def __init__(self, step_skip: int, history: list, store: dict) -> None:
            super().__init__()
            self.step_skip, self.history, self.store = step_skip, history, store

        def make_callback(self, system, time, current_step: int) -> None:
            if current_step % self.step_skip == 0:
                f = self.store.get("force")
                self.history.append((float(time), float(system.position_collection[0, -1]),
                                     float(system.position_collection[1, -1]),
                                     0.0 if f is None else float(f[1].sum()),
                                     float(np.abs(system.velocity_collection).max())))


def stable_dt(n: int, safety: float = 0.75, soft: float = 1.0) -> float:
    """Explicit step: the axial CFL and the element shear-rotation limits, both ∝ 1/c."""
    return safety * min(LENGTH / n, 1.5 * A) * math.sqrt(soft) / WAVE_SPEED


def _stays_below(times, err, tol):
    above = np.nonzero(err > tol)[0]
    if above.size == 0:
        return float(times[0])
    return None if above[-1] == len(err) - 1 else float(times[above[-1] + 1])


def pyelastica_run(rf: dict, n: int, final_time: float, gamma: float, k: float, nu: float, ramp: float,
                   safety: float = 0.75, soft: float = 1.0) -> dict:
    """Relax the floor scene with PyElastica and measure errors along the way.

    ``soft`` > 1 divides the shear and axial stiffnesses (not the bending) by ``soft`` and
    multiplies the sections' rotational inertia by it: a more extensible rod (model error
    ~soft·1e-4) whose fast axial, shear and rotation modes are √soft slower, so the
    explicit step grows by √soft while the slow bending modes keep their frequencies (a
    user's trick to relax faster; the rotational inertia does not enter the statics)."""
    dt = stable_dt(n, safety, soft)
    sim = _Simulator()
    rod = ea.CosseratRod.straight_rod(n, np.zeros(3), np.array([1.0, 0, 0]), np.array([0, 0, 1.0]), LENGTH, A,
                                      DENSITY, youngs_modulus=YOUNGS, shear_modulus=SHEAR)
    rod.shear_matrix[...] /= soft
    rod.inv_mass_second_moment_of_inertia[...] /= soft
    plane = ea.Plane(plane_origin=np.array([0.0, -D, 0.0]), plane_normal=np.array([0.0, 1.0, 0.0]))
    sim.append(rod)
    sim.append(plane)
    sim.constrain(rod).using(ea.OneEndFixedBC, constrained_position_idx=(0,), constrained_director_idx=(0,))
    sim.add_forcing_to(rod).using(ea.EndpointForces, np.zeros(3), np.array([0.0, -P, 0.0]), ramp_up_time=ramp)
    store: dict = {}
    sim.detect_contact_between(rod, plane).using(_RecordedPlaneContact, k=k, nu=nu, store=store)
    sim.dampen(rod).using(ea.AnalyticalLinearDamper, uniform_damping_constant=gamma, time_step=dt)
    history: list = []
    sim.collect_diagnostics(rod).using(_Recorder, step_skip=max(1, round(SAMPLE_DT / dt)), history=history,
                                       store=store)
    sim.finalize()
    steps = max(1, round(final_time / dt))
    with contextlib.redirect_stdout(io.StringIO()):  # integrate() prints the final time
        t0 = time.perf_counter()
        ea.integrate(ea.PositionVerlet(), sim, steps * dt, n_steps=steps, progress_bar=False)
        seconds = time.perf_counter() - t0
    pos = rod.position_collection
    floor = float(store["force"][1].sum())
    e_tip, e_f = errors(pos[:2, -1], floor, rf)
    centres = 0.5 * (pos[1, 1:] + pos[1, :-1])
    strain = np.abs(rod.lengths / rod.rest_lengths - 1.0)
    final = steps * dt
    h = np.array(history + [(final, pos[0, -1], pos[1, -1], floor, np.abs(rod.velocity_collection).max())])
    et = np.linalg.norm(h[:, 1:3] - rf["tip"], axis=1) / LENGTH
    ef = np.abs(h[:, 3] - rf["floor_force"]) / rf["floor_force"]
    both = np.maximum(et, ef)
    rest = np.nonzero((h[:, 4] < REST_SPEED) & (h[:, 0] > ramp))[0]
    t_rest = float(h[rest[0], 0]) if rest.size else None
    to_tol = {}
    for tol in TOLERANCES:
        t = _stays_below(h[:, 0], both, tol)
        to_tol[f"{tol:g}"] = None if t is None else {"sim_time": t, "seconds": seconds * t / final}
    stable = bool(np.all(np.isfinite(pos)) and strain.max() < 1e-2)
    return {
        "n_elem": n, "dt": dt, "dt_safety": safety, "soft": soft, "damping": gamma, "k": k, "nu": nu, "ramp": ramp,
        "final_time": final, "steps": steps, "seconds": seconds, "us_per_step": 1e6 * seconds / steps,
        "stable": stable, "tip": pos[:2, -1].tolist(), "floor_force": floor, "tip_error": e_tip,
        "force_error": e_f,
        # what its contact model sees: element centres below y = -d + a
        "centre_penetration": float(max(0.0, (-D + A) - centres.min())),
        # the rod's end: its centreline below the height where it would touch the floor
        "tip_node_below_contact_height": float((-D + A) - pos[1, -1]),
        "axial_strain_max": float(strain.max()), "max_speed_final": float(h[-1, 4]),
        "time_to_rest": t_rest, "seconds_to_rest": None if t_rest is None else seconds * t_rest / final,
        "time_to_tol": to_tol,
    }


# ----------------------------------------------------------------------------- driver
def _load() -> list[float]:
    return [round(x, 2) for x in os.getloadavg()]


def machine() -> dict:
    from importlib.metadata import version

    try:
        lscpu = subprocess.run(["lscpu"], capture_output=True, text=True).stdout
        model = next(line.split(":", 1)[1].strip() for line in lscpu.splitlines() if line.startswith("Model name"))
    except Exception:
        model = platform.processor() or platform.machine()
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                                cwd=os.path.dirname(os.path.abspath(__file__))).stdout.strip()
    except Exception:
        commit = None
    vers = {}
    for pkg in ("pyelastica", "numba", "numpy", "scipy", "casadi"):
        try:
            vers[pkg] = version(pkg)
        except Exception:
            vers[pkg] = None
    return {"cpu": model, "cores": os.cpu_count(), "python": platform.python_version(), "rodopt_commit": commit,
            **vers}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", help="write the JSON here (atomically)")
    ap.add_argument("--md", help="write the Markdown summary here (atomically)")
    ap.add_argument("--n-elem", type=int, nargs="+", default=[25, 50, 75, 100, 125, 150, 200, 250, 300, 400])
    ap.add_argument("--soft", type=float, nargs="+", default=[4.0, 16.0],
                    help="stiffness divisors of the softened sweeps (see pyelastica_run)")
    ap.add_argument("--scan-n", type=int, default=50)
    ap.add_argument("--final-time", type=float, default=2.5)
    ap.add_argument("--quick", action="store_true", help="smoke run: tiny scan, n = 25, 50, T = 2")
    args = ap.parse_args()
    if not HAVE_ELASTICA:
        text = json.dumps({"skipped": "pyelastica not installed"})
        print(text)
        if args.out:
            atomic_write_text(args.out, text + "\n")
        return
    if args.quick:
        args.n_elem, args.soft, args.final_time = [25, 50], [4.0], 2.0

    out = {"machine": machine(), "load_start": _load(), "reference": reference()}
    rf = out["reference"]
    log = lambda msg: print(msg, file=sys.stderr, flush=True)  # noqa: E731
    log(f"reference R = {rf['floor_force']:.9f} tip = {rf['tip']}  (solve_bvp diff {rf['solve_bvp']['tip_diff']:.1e})")

    acc = rodopt_accuracy(rf)
    out["rodopt_accuracy"] = acc
    need = {}
    for tol in TOLERANCES + (1e-4,):
        ok = [r["N"] for r in acc if r["success"] and max(r["tip_error"], r["force_error"]) <= tol]
        need[f"{tol:g}"] = min(ok) if ok else None
    out["rodopt_N_for_tol"] = need
    out["rodopt_first_in_process"] = rodopt_first_in_process(need["0.001"])
    code = "import time; t0 = time.perf_counter(); import elastica; print(time.perf_counter() - t0)"
    out["pyelastica_import_seconds"] = float(subprocess.run([sys.executable, "-c", code], capture_output=True,
                                                            text=True, check=True).stdout)
    timing_Ns = sorted({N for N in need.values() if N is not None})
    samples = {N: {"cold": [], "warm": []} for N in timing_Ns}

    def time_rodopt() -> dict:
        """Time rodopt at every N needed; keep the samples, return this round's."""
        now = {}
        for N in timing_Ns:
            t = now[N] = rodopt_times(N)
            samples[N]["cold"] += t["cold"]
            samples[N]["warm"] += t["warm"]
        return now

    # JIT warm-up: numba compiles every kernel, or loads it from its on-disk cache
    t0 = time.perf_counter()
    pyelastica_run(rf, 10, 0.001, 8.0, 1e4, 1.0, 0.5)
    out["pyelastica_warmup_seconds"] = time.perf_counter() - t0

    # the same first call in a fresh interpreter with an empty numba cache: the compilation itself
    with tempfile.TemporaryDirectory() as cache:
        code = (f"import sys, time; sys.path.insert(0, {os.path.dirname(os.path.abspath(__file__))!r}); "
                "import peer_pyelastica_contact as B; rf = B.reference(); t0 = time.perf_counter(); "
                "B.pyelastica_run(rf, 10, 0.001, 8.0, 1e4, 1.0, 0.5); print(time.perf_counter() - t0)")
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        out["pyelastica_first_call_empty_cache_seconds"] = float(subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env).stdout.split()[-1])

    # a small scan at one n: damping x ramp, then contact stiffness / dashpot and the step
    n0 = args.scan_n
    grid = [(g, 1e4, 1.0, rp, 0.75) for g in (4.0, 8.0, 16.0, 32.0, 64.0) for rp in (0.1, 0.5)]
    if args.quick:
        grid = [(8.0, 1e4, 1.0, 0.5, 0.75), (16.0, 1e4, 1.0, 0.1, 0.75)]
    scan = []

    def score(r):  # time to the loosest tolerance, then to rest
        t = r["time_to_tol"]["0.01"]
        return (not r["stable"], math.inf if t is None else t["sim_time"], r["time_to_rest"] or math.inf)

    for g, k, nu, rp, sf in grid:
        time_rodopt()
        scan.append(pyelastica_run(rf, n0, args.final_time, g, k, nu, rp, sf))
        log(f"scan n={n0} gamma={g} ramp={rp}: t_tol(1e-2)={scan[-1]['time_to_tol']['0.01']} "
            f"rest={scan[-1]['time_to_rest']} err={scan[-1]['tip_error']:.2e}/{scan[-1]['force_error']:.2e}")
    best = min(scan, key=score)
    if not args.quick:
        g, rp = best["damping"], best["ramp"]
        for k, nu, sf in ((1e5, 1.0, 0.75), (1e4, 30.0, 0.75), (1e5, 30.0, 0.75), (1e4, 1.0, 0.85)):
            time_rodopt()
            scan.append(pyelastica_run(rf, n0, args.final_time, g, k, nu, rp, sf))
            log(f"scan k={k} nu={nu} safety={sf}: t_tol={scan[-1]['time_to_tol']['0.01']} "
                f"stable={scan[-1]['stable']} pen={scan[-1]['centre_penetration']:.1e}")
        best = min(scan, key=score)
    out["scan"] = scan
    chosen = {key: best[key] for key in ("damping", "k", "nu", "ramp", "dt_safety")}
    out["pyelastica_chosen"] = chosen
    log(f"chosen {chosen}")

    sweep, rounds = [], []
    for soft in [1.0] + [x for x in args.soft if x != 1.0]:
        for n in args.n_elem:
            rounds.append(time_rodopt())
            la = _load()
            r = pyelastica_run(rf, n, args.final_time, chosen["damping"], chosen["k"], chosen["nu"], chosen["ramp"],
                               chosen["dt_safety"], soft)
            r["load_before"], r["load_after"] = la, _load()
            sweep.append(r)
            log(f"soft={soft:g} n={n} {r['seconds']:.1f}s err tip {r['tip_error']:.2e} force {r['force_error']:.2e} "
                f"pen {r['centre_penetration']:.1e} tip below {r['tip_node_below_contact_height']:.1e}")
    rounds.append(time_rodopt())
    for i, r in enumerate(sweep):  # rodopt's seconds measured just before and just after this run
        r["rodopt_adjacent"] = {str(N): {kind: statistics.median(rounds[i][N][kind] + rounds[i + 1][N][kind])
                                         for kind in ("cold", "warm")} for N in timing_Ns}
    out["pyelastica_sweep"] = sweep
    out["rodopt_times"] = {str(N): {"cold_median": statistics.median(s["cold"]),
                                    "warm_median": statistics.median(s["warm"]),
                                    "repeats": [len(s["cold"]), len(s["warm"])], **s} for N, s in samples.items()}

    table = []
    for tol in TOLERANCES + (1e-4,):
        key = f"{tol:g}"
        row = {"tol": tol, "rodopt_N": need[key]}
        rt = out["rodopt_times"].get(str(need[key])) if need[key] else None
        row.update(rodopt_warm=rt and rt["warm_median"], rodopt_cold=rt and rt["cold_median"])
        for tag, pool in (("pyelastica", [r for r in sweep if r["soft"] == 1.0]), ("pyelastica_soft", sweep)):
            hits = [(r["time_to_tol"][key]["seconds"], r) for r in pool if r["stable"] and r["time_to_tol"].get(key)]
            pe = min(hits, key=lambda x: x[0]) if hits else None
            row[tag] = pe and {"n": pe[1]["n_elem"], "soft": pe[1]["soft"], "seconds": pe[0],
                               "sim_time": pe[1]["time_to_tol"][key]["sim_time"],
                               "seconds_to_rest": pe[1]["seconds_to_rest"],
                               "centre_penetration": pe[1]["centre_penetration"],
                               "tip_below": pe[1]["tip_node_below_contact_height"],
                               "ratio_warm": rt and pe[0] / pe[1]["rodopt_adjacent"][str(need[key])]["warm"],
                               "ratio_cold": rt and pe[0] / pe[1]["rodopt_adjacent"][str(need[key])]["cold"],
                               "ratio_warm_global": rt and pe[0] / rt["warm_median"],
                               "ratio_cold_global": rt and pe[0] / rt["cold_median"]}
        table.append(row)
    out["equal_error"] = table
    # PyElastica's error against n and its cost per element-step (the stiff material's runs,
    # n >= 100, where the step is the axial CFL dx/c): an extrapolation, labelled as such
    ok = [r for r in sweep if r["stable"] and r["soft"] == 1.0 and r["n_elem"] >= 100]
    if len(ok) >= 3:
        ns = np.array([r["n_elem"] for r in ok], float)
        err = np.array([max(r["tip_error"], r["force_error"]) for r in ok])
        slope, icpt = np.polyfit(np.log(ns), np.log(err), 1)
        per = statistics.median(r["seconds"] / (r["n_elem"] * r["steps"]) for r in ok)
        t_settle = statistics.median(r["time_to_tol"]["0.001"]["sim_time"] for r in ok if r["time_to_tol"]["0.001"]) \
            if any(r["time_to_tol"]["0.001"] for r in ok) else 1.0
        n4 = math.exp((math.log(1e-4) - icpt) / slope)
        out["pyelastica_fit"] = {"error_order": -slope, "seconds_per_element_step": per, "n_for_1e-4": n4,
                                 "sim_time_to_tol": t_settle,
                                 "seconds_to_1e-4": per * n4 * t_settle / stable_dt(round(n4), chosen["dt_safety"])}
    out["load_end"] = _load()
    text = json.dumps(out, indent=1)
    if args.out:
        atomic_write_text(args.out, text + "\n")
    else:
        print(text)
    if args.md:
        atomic_write_text(args.md, markdown(out))


def _f(x, fmt="{:.3g}"):
    return "—" if x is None else fmt.format(x)


def markdown(o: dict) -> str:
    m, rf, ch = o["machine"], o["reference"], o["pyelastica_chosen"]
    L = ["# rodopt vs PyElastica with contact: a cantilever pushed onto a rigid floor", "",
         "Generated by `benchmarks/peer_pyelastica_contact.py` (its docstring states the scene, both models, "
         "the stopping rules and why it is the same static problem).", "",
         f"Machine: {m['cpu']}, {m['cores']} cores, Python {m['python']}; pyelastica {m['pyelastica']}, "
         f"numba {m['numba']}, numpy {m['numpy']}, scipy {m['scipy']}, casadi {m['casadi']}; rodopt "
         f"{m['rodopt_commit']} (working tree).  Load average (1, 5, 15 min): start {o['load_start']}, "
         f"end {o['load_end']} — the machine is shared with other jobs.", "",
         "Scene: L = 1, B = 1, radius a = 0.01, clamp at the origin along +x, dead tip load (0, −5, 0), "
         "frictionless floor y ≥ −0.3.  Reference: floor force R = "
         f"{rf['floor_force']:.9f}, tip ({rf['tip'][0]:.9f}, {rf['tip'][1]:.9f}) ({rf['source']}); "
         f"this script's own solve_bvp agrees to {rf['solve_bvp']['tip_diff']:.1e} (tip) and "
         f"{rf['solve_bvp']['floor_diff']:.1e} (R).", "",
         "Error = max(|tip − tip_ref| / L, |R − R_ref| / R_ref).", "",
         f"PyElastica model: `CosseratRod.straight_rod`, radius {A:g}, E = {YOUNGS:.6g} (EI = 1), G = E/3, "
         f"density {DENSITY:.6g} (ρA = 1), `OneEndFixedBC` (clamp), `EndpointForces` ramped over "
         f"{ch['ramp']:g}, `AnalyticalLinearDamper` γ = {ch['damping']:g}, `Plane` + `RodPlaneContact` "
         f"k = {ch['k']:g}, ν = {ch['nu']:g} (registered after the forcing), `PositionVerlet` with "
         f"dt = {ch['dt_safety']:g}·min(dx, 1.5r)/c, c = {WAVE_SPEED:g}; run to t = "
         f"{o['pyelastica_sweep'][0]['final_time']:.2f}, errors sampled every {SAMPLE_DT:g}.  rodopt: "
         "`Scene(Rod(radius=0.01), Clamp(), Free(force=(0, -5, 0)), obstacles=(Plane((0, -0.3, 0), (0, 1, 0)),))`, "
         "`solve(scene, N)` with default options.", "",
         "## At equal error", "",
         "rodopt: the smallest N reaching the tolerance, median seconds of `R.solve` (warm: NLP cached; cold: "
         "NLP cache cleared, so building the CasADi NLP is included).  PyElastica: the cheapest n of the sweep "
         "whose sampled error stays below the tolerance from some time on, the wall time up to that time "
         "(oracle stopping rule, the most favourable to PyElastica), with "
         f"damping γ = {ch['damping']:g}, ramp {ch['ramp']:g}, k = {ch['k']:g}, ν = {ch['nu']:g}, "
         f"dt = {ch['dt_safety']:g}·min(dx, 1.5r)/c (best of the scan below).", "",
         "Two PyElastica columns: the rod of the stated material (EA = 4e4), and the best of that and the "
         "softened rods (shear and axial stiffness / s, rotational inertia × s: a √s larger step, a ~s·1e-4 "
         "model error; see `pyelastica_run`).  Ratio = PyElastica seconds / the median of rodopt's seconds "
         "measured just before and just after that PyElastica run (pairwise, under the same load); rodopt's "
         "columns are the medians over the whole run.", "",
         "| tol | rodopt N | rodopt warm [s] | rodopt cold [s] | PyElastica n | PyE [s] (sim time) "
         "| ratio warm / cold | PyE [s] to rest | best PyE n, s | its [s] | ratio warm / cold "
         "| PyE centre penetration | PyE tip node below contact height |",
         "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in o["equal_error"]:
        p, q = r["pyelastica"] or {}, r["pyelastica_soft"] or {}
        L.append(f"| {r['tol']:g} | {_f(r['rodopt_N'], '{}')} | {_f(r['rodopt_warm'], '{:.4f}')} | "
                 f"{_f(r['rodopt_cold'], '{:.4f}')} | {_f(p.get('n'), '{}')} | "
                 f"{_f(p.get('seconds'), '{:.2f}')} ({_f(p.get('sim_time'), '{:.2f}')}) | "
                 f"{_f(p.get('ratio_warm'), '{:.0f}')} / {_f(p.get('ratio_cold'), '{:.0f}')} | "
                 f"{_f(p.get('seconds_to_rest'), '{:.2f}')} | "
                 f"{_f(q.get('n'), '{}')}, {_f(q.get('soft'), '{:g}')} | {_f(q.get('seconds'), '{:.2f}')} | "
                 f"{_f(q.get('ratio_warm'), '{:.0f}')} / {_f(q.get('ratio_cold'), '{:.0f}')} | "
                 f"{_f(p.get('centre_penetration'), '{:.1e}')} | {_f(p.get('tip_below'), '{:.1e}')} |")
    L += ["", "What the numbers show (regenerated with them):", ""]
    for r in o["equal_error"]:
        p, q = r["pyelastica"], r["pyelastica_soft"]
        if p and q:
            L.append(f"* error {r['tol']:g}: rodopt needs N = {r['rodopt_N']}, PyElastica n = {p['n']}; rodopt is "
                     f"{p['ratio_warm']:.0f}× (warm) / {p['ratio_cold']:.0f}× (cold) faster than PyElastica with "
                     f"the stated material and {q['ratio_warm']:.0f}× / {q['ratio_cold']:.0f}× faster than its best "
                     "softened run.")
        elif r["rodopt_N"]:
            L.append(f"* error {r['tol']:g}: rodopt needs N = {r['rodopt_N']} ({r['rodopt_warm']:.4f} s warm); no "
                     "PyElastica run of the sweep reached it.")
    pens = {(r["k"], f"{r['centre_penetration']:.1e}") for r in o["scan"] if r["stable"]}
    L += ["* PyElastica's error is first order in h (the tip-node offset below the contact height, ≈ "
          "(h/2) sin 25°, is most of its tip error); rodopt's is second order (both errors fall 4× per halving "
          "of h, table below), so the gap widens as the tolerance tightens.",
          "* Penetration: PyElastica's element centres sit below the contact height by (k, depth) = "
          + ", ".join(f"({k:g}, {d})" for k, d in sorted(pens)) + " (∝ 1/k: the penalty spring carries part of "
          "the floor force, the response force the rest), and its tip node O(h) below it (last column); "
          "rodopt's nodes are at the contact height to IPOPT's bound relaxation (1e-8).",
          "* PyElastica's run is the oracle time to the tolerance; a user without the reference would stop at "
          "rest (the 'to rest' column), later still."]
    fp = o["rodopt_first_in_process"]
    L += ["", f"rodopt in a fresh interpreter (N = {fp['N']}): import {fp['import_seconds']:.2f} s, first solve "
          f"{fp['first_solve_seconds']:.3f} s.  PyElastica: import {o['pyelastica_import_seconds']:.2f} s in a "
          "fresh interpreter; its first (JIT) call in this process: "
          f"{o['pyelastica_warmup_seconds']:.1f} s with numba's on-disk cache, "
          f"{o['pyelastica_first_call_empty_cache_seconds']:.1f} s with an empty one (the JIT compilation).  "
          "rodopt's non-penetration: min gap "
          f"{min(r['min_gap'] for r in o['rodopt_accuracy']):.1e} (IPOPT's bound relaxation).", ""]
    if "pyelastica_fit" in o:
        f = o["pyelastica_fit"]
        L += [f"PyElastica's error (stated material, n ≥ 100) falls like n^-{f['error_order']:.2f}; at "
              f"{1e6 * f['seconds_per_element_step']:.2f} µs per element-step (median) and dt ∝ 1/n, an error of "
              f"1e-4 would need n ≈ {f['n_for_1e-4']:.0f} and ≈ {f['seconds_to_1e-4']:.0f} s to reach it "
              f"(sim time {f['sim_time_to_tol']:.2f}): an extrapolation, not a measurement.", ""]
    L += ["## rodopt: error against N", "", "| N | tip error | force error | min gap | iterations |",
          "|---|---|---|---|---|"]
    L += [f"| {r['N']} | {r['tip_error']:.2e} | {r['force_error']:.2e} | {r['min_gap']:.1e} | {r['iterations']} |"
          for r in o["rodopt_accuracy"]]
    L += ["", "## PyElastica: the sweep over n", "",
          "| s | n | dt | steps | seconds | µs/step | tip error | force error | centre penetration | tip node below "
          "| axial strain | time to 1e-2 / 3e-3 / 1e-3 | time to rest | load before→after |",
          "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in o["pyelastica_sweep"]:
        tt = " / ".join(_f(r["time_to_tol"][f"{t:g}"] and r["time_to_tol"][f"{t:g}"]["sim_time"], "{:.2f}")
                        for t in TOLERANCES)
        L.append(f"| {r['soft']:g} | {r['n_elem']} | {r['dt']:.3g} | {r['steps']} | {r['seconds']:.1f} | "
                 f"{r['us_per_step']:.0f} | "
                 f"{r['tip_error']:.2e} | {r['force_error']:.2e} | {r['centre_penetration']:.1e} | "
                 f"{r['tip_node_below_contact_height']:.1e} | {r['axial_strain_max']:.1e} | {tt} | "
                 f"{_f(r['time_to_rest'], '{:.2f}')} | {r['load_before'][0]}→{r['load_after'][0]} |")
    L += ["", f"## PyElastica: the scan at n = {o['scan'][0]['n_elem']}", "",
          "| γ | ramp | k | ν | dt safety | stable | time to 1e-2 | time to rest | tip error | force error "
          "| centre penetration |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in o["scan"]:
        t = r["time_to_tol"]["0.01"]
        L.append(f"| {r['damping']:g} | {r['ramp']:g} | {r['k']:g} | {r['nu']:g} | {r['dt_safety']:g} | "
                 f"{r['stable']} | {_f(t and t['sim_time'], '{:.2f}')} | {_f(r['time_to_rest'], '{:.2f}')} | "
                 f"{r['tip_error']:.2e} | {r['force_error']:.2e} | {r['centre_penetration']:.1e} |")
    return "\n".join(L) + "\n"


if __name__ == "__main__":
    main()
