"""Throughput of a 3D sweep (issue 15, "Throughput, 3D"): ``rodopt.sweep`` along the load
path of the 45° bend (Bathe & Bolourchi 1979, ``problems/bend-45.toml``: a cantilever
whose rest shape is a 45° arc of radius 100, natural curvature, under a dead
out-of-plane tip force P e_z), against a warm-started ``scipy.integrate.solve_bvp`` loop
on the 3D Kirchhoff equations at equal error.  Target: rodopt ≥ 3× the loop's points/s.

* The family: P at ``POINTS`` values from 3 to 600 (the benchmark's load), J = 0.1406.
* The error of a point: the distance of its tip from the reference tip, over the rod's
  length L = 25π (the worst over the family is reported).
* The reference: ``solve_bvp`` at tol = bc_tol = 1e-10 along the same path (each P
  started from the previous P's mesh and solution), checked against
  ``rodopt.references.bend45`` (an independent cold solve from the rest shape) at three
  loads.
* The peer: the same equations — the reference's own formulation,
  ``rodopt.references.kirchhoff3d`` (13 states: position, unit quaternion, material
  force and moment; its load factor ``scale`` carries P) — by ``solve_bvp`` called once
  per P, each call from the previous P's mesh and solution, no analytic Jacobian (as a
  user would write it), at the largest tolerance of a ladder whose worst error meets the
  target.
* rodopt: ``rodopt.sweep(bend, {"P": ...}, N, workers=1, stability=False, ...)`` in this
  process (warm starts along P, NLP built before the timed runs), at the candidate
  settings of ``CANDIDATES``; the ``TIMED`` fastest of those that meet the target (in
  an untimed pass) are timed.

Timings are interleaved repeats in this one process (solve_bvp, a setting, solve_bvp,
the next setting, …), each rodopt rate divided by the geometric mean of the solve_bvp
rates just before and after it; medians (min–max) over the repeats.  Then one warm
point of the fastest setting is profiled (cProfile, and CasADi's own per-function
timers on the one-level NLP of the same size) to show where its time goes.

Run: ``python benchmarks/sweep_3d.py`` (about 10 minutes on 2 cores; ``--quick``: 50
loads, 2 repeats); writes ``results/sweep-3d.md`` and ``.json`` (``--out``).
"""
from __future__ import annotations

import argparse
import cProfile
import io
import json
import math
import os
import pstats
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

import casadi as ca
import numpy as np
from scipy.integrate import solve_bvp
from sweep_scaling import fmt_range, logger, machine, timed_own, wait_idle  # benchmarks/, the script's folder

import rodopt
from rodopt.references import bend45

# the reference's own formulation of the Kirchhoff equations (private to the references:
# a benchmark reuses it rather than writing the same 13 equations a second time)
from rodopt.references.kirchhoff3d import SpatialClamp, SpatialFreeEnd, _natural_guess, _Problem, _strain_function

ROOT = Path(__file__).resolve().parents[1]
#: the 45° bend of problems/bend-45.toml (its defaults): R = 100, E = 1e7, ν = 0, J = 0.1406
R, E, J = 100.0, 1e7, 0.1406
L, B, C = R * math.pi / 4, E / 12, E / 2 * J
POINTS, P_MIN, P_MAX = 200, 3.0, 600.0
#: the worst tip error over the family, relative to L (the planar benchmark's 1e-6 on a unit rod)
TARGET = 1e-6
#: how many of the settings that meet the target are timed (the fastest of an untimed pass,
#: one of them the fastest without jit)
TIMED = 4
REFERENCE_TOL = 1e-10
BVP_TOLS = (1e-2, 3e-3, 1e-3, 3e-4, 1e-4, 3e-5, 1e-5, 3e-6, 1e-6)
#: IPOPT reads the start's multipliers (the sweep's predictors extrapolate them too)
WARM = {"warm_start_init_point": "yes"}
#: rodopt settings tried: (N, sweep and solve options); Richardson over N, 2N (, 4N), one
#: point per IPOPT call (``batch=1``) or 8 (the sweep's default for 3D scenes), 16;
#: IPOPT's ``tol`` (default 1e-10) loosened as solve_bvp's is, where the target allows
#: (rodopt's own feasibility and stationarity checks are unchanged); the start's
#: multipliers read (``WARM``); the NLP compiled (``jit``: into a cache directory made
#: for this run, so the first pass pays the compilation)
CANDIDATES = ((12, {"richardson": 3, "batch": 1}), (32, {"richardson": 2, "batch": 1}), (128, {"batch": 1}),
              (16, {"richardson": 3, "batch": 1}),
              (12, {"richardson": 3, "batch": 1, "tol": 1e-7}), (12, {"richardson": 3, "batch": 8, "tol": 1e-7}),
              (11, {"richardson": 3, "batch": 8, "tol": 1e-7}),
              (11, {"richardson": 3, "batch": 8, "tol": 1e-7, "ipopt": WARM}),
              (12, {"richardson": 3, "batch": 8, "tol": 1e-7, "ipopt": WARM}),
              (11, {"richardson": 3, "batch": 1, "tol": 1e-7, "jit": True, "ipopt": WARM}),
              (11, {"richardson": 3, "batch": 8, "tol": 1e-7, "jit": True}),
              (11, {"richardson": 3, "batch": 8, "tol": 1e-7, "jit": True, "ipopt": WARM}),
              (11, {"richardson": 3, "batch": 16, "tol": 1e-7, "jit": True, "ipopt": WARM}),
              (12, {"richardson": 3, "batch": 8, "tol": 1e-7, "jit": True, "ipopt": WARM}))


def bend(P: float) -> rodopt.Scene:
    """The 45° bend under the tip force P e_z (the scene of ``problems/bend-45.toml``)."""
    return rodopt.Scene(rodopt.Rod(L, B, C, natural_curvature=(0.0, 1.0 / R)),
                        start=rodopt.Clamp((0, 0, 0), (1, 0, 0), (0, 1, 0)),
                        end=rodopt.Free(force=(0.0, 0.0, float(P))))


def label(N: int, opts: dict) -> str:
    r = opts.get("richardson")
    text = f"N = {N}" + (f", Richardson {'N, 2N' if r == 2 else 'N, 2N, 4N'}" if r else "")
    return (text + f", batch {opts.get('batch', 'default')}" + (", jit" if opts.get("jit") else "")
            + (", warm multipliers" if (opts.get("ipopt") or {}).get("warm_start_init_point") == "yes" else "")
            + (f", tol {opts['tol']:g}" if "tol" in opts else ""))


# ----------------------------------------------------------------------- solve_bvp peer

def bvp_loop(loads, tol: float) -> tuple[np.ndarray, list]:
    """Tips (len(loads), 3) [m] and mesh sizes by ``solve_bvp`` on the Kirchhoff
    equations, each load started from the previous load's mesh and solution (the first
    from the rest shape on 11 nodes)."""
    natural = (_strain_function("kappa2", 0.0, L), _strain_function("kappa3", 1.0 / R, L),
               _strain_function("tau", 0.0, L))
    prob = _Problem(L, B, B, C, natural, SpatialClamp(), SpatialFreeEnd(force=(0.0, 0.0, P_MAX)), (0.0, 0.0, 0.0))
    x = np.linspace(0.0, 1.0, 11)
    y = _natural_guess(prob, x, False)
    tips, nodes = [], []
    for P in loads:
        prob.scale = float(P) / P_MAX  # the tip force is scale · P_MAX e_z
        sol = solve_bvp(prob.rhs, prob.bc, x, y, tol=tol, bc_tol=tol, max_nodes=100000)
        if not sol.success:
            raise RuntimeError(f"solve_bvp failed at P = {P}, tol = {tol}: {sol.message}")
        x, y = sol.x, sol.y
        tips.append(sol.sol(1.0)[:3] * L)
        nodes.append(int(x.size))
    return np.array(tips), nodes


def worst(tips: np.ndarray, ref: np.ndarray) -> float:
    return float(np.max(np.linalg.norm(tips - ref, axis=1)) / L)


def run_sweep(loads, N: int, opts: dict):
    return rodopt.sweep(bend, {"P": loads}, N, workers=1, stability=False, **opts)


def tips_of(df) -> np.ndarray:
    return df[["tip_x", "tip_y", "tip_z"]].to_numpy()


# ---------------------------------------------------------------------------- profile

def profile_point(N: int, opts: dict, loads) -> dict:
    """Where a warm point's time goes: cProfile over 20 warm solves of the setting (one
    point per IPOPT call, ``rodopt.solve``), and
    CasADi's own timers of IPOPT's callbacks on the one-level NLP with as many edges as
    the setting's levels together (the stacked NLP is not reachable from a Result)."""
    a, b = float(loads[len(loads) // 2]), float(loads[len(loads) // 2 + 1])
    opts = {k: v for k, v in opts.items() if k != "batch"}  # one point per IPOPT call
    prev = rodopt.solve(bend(a), N, **opts)
    rodopt.solve(bend(b), N, initial=prev, **opts)
    walls = []
    pr = cProfile.Profile()
    for _ in range(20):
        t = time.perf_counter()
        pr.enable()
        res = rodopt.solve(bend(b), N, initial=prev, **opts)
        pr.disable()
        walls.append(time.perf_counter() - t)
    s = io.StringIO()
    pstats.Stats(pr, stream=s).sort_stats("tottime").print_stats(12)
    stats = pstats.Stats(pr).stats
    total = sum(v[2] for v in stats.values())
    casadi_call = sum(v[3] for k, v in stats.items() if k[0].endswith("numeric.py") and k[2] == "call")
    r = opts.get("richardson") or 1
    n_all = N * (2 ** r - 1)
    one = {k: v for k, v in opts.items() if k != "richardson"}
    p1 = rodopt.solve(bend(a), n_all, **one)
    rodopt.solve(bend(b), n_all, initial=p1, **one)
    r1 = rodopt.solve(bend(b), n_all, initial=p1, **one)
    # rodopt calls IPOPT through a buffer, whose counters and timers accumulate: the same
    # warm call again through Function.call, which resets them, for this call's timers
    nlp, (lbx, ubx, lbg, ubg) = r1.solution.nlp, r1.solution.nlp.bounds
    nlp.solver.call([ca.DM(p1.solution.x), ca.DM(r1.solution.p), *(ca.DM(b) for b in (lbx, ubx, lbg, ubg)),
                     ca.DM(), ca.DM()])
    st = nlp.solver.stats()
    timers = {k[len("t_wall_"):]: {"ms": 1e3 * v, "calls": int(st.get("n_call_" + k[len("t_wall_"):], 0))}
              for k, v in st.items() if k.startswith("t_wall_") and v > 0}
    return {"setting": label(N, opts), "wall_ms": 1e3 * statistics.median(walls),
            "iterations": res.stats.iterations, "ipopt_ms": 1e3 * res.stats.solve_seconds,
            "casadi_call_share": casadi_call / total, "cprofile": s.getvalue(),
            "one_level": {"N": n_all, "iterations": r1.stats.iterations, "variables": r1.stats.variables,
                          "constraints": r1.stats.constraints, "solve_ms": 1e3 * r1.stats.solve_seconds,
                          "timers": timers}}


# ------------------------------------------------------------------------------- main

def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "results" / "sweep-3d.md"))
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--quick", action="store_true", help=f"50 loads instead of {POINTS}, 2 repeats")
    ap.add_argument("--wait-idle", type=float, default=0.0, metavar="S",
                    help="before each repeat, wait up to S seconds for other jobs to leave the cores idle")
    args = ap.parse_args()
    points = 50 if args.quick else POINTS
    # compiled NLPs (jit) into a new cache: the build column then includes each compilation
    os.environ["RODOPT_CACHE"] = cache = tempfile.mkdtemp(prefix="rodopt-sweep-3d-")
    try:
        run(args, points)
    finally:
        shutil.rmtree(cache, ignore_errors=True)


def run(args, points: int) -> None:
    """The benchmark, for ``main``'s arguments (compiled NLPs into ``$RODOPT_CACHE``)."""
    rep = 2 if args.quick else args.repeat
    loads = np.linspace(P_MIN, P_MAX, points)
    info = machine()
    log, say = logger()

    say(f"machine: {info['cpu']}, {info['cores']} cores")
    # --- the reference, checked against an independent cold solve
    t, (ref, ref_nodes) = time.perf_counter(), bvp_loop(loads, REFERENCE_TOL)
    say(f"reference: solve_bvp tol {REFERENCE_TOL:g} along P in {time.perf_counter() - t:.0f} s, "
        f"up to {max(ref_nodes)} nodes")
    check = []
    for i in (0, points // 2, points - 1):
        d = float(np.linalg.norm(bend45(float(loads[i]), J=J).tip - ref[i]) / L)
        check.append((float(loads[i]), d))
        say(f"reference at P = {loads[i]:.4g} against rodopt.references.bend45 (cold, from the rest shape): "
            f"{d:.1e} L")
    if max(d for _, d in check) > 1e-3 * TARGET:
        raise SystemExit("the reference does not agree with bend45: not accurate enough to measure the target")
    scene = rodopt.problem("bend-45", P=float(loads[-1])).scene
    if scene != bend(loads[-1]):
        raise SystemExit("bend() is not the scene of problems/bend-45.toml")

    # --- accuracy of each setting and of the peer's tolerances
    acc = []
    for N, opts in CANDIDATES:
        t = time.perf_counter()
        run_sweep(loads[:2 + 2 * opts.get("batch", 1)], N, opts)  # builds the NLPs (a batch's too)
        build = time.perf_counter() - t
        t = time.perf_counter()
        df = run_sweep(loads, N, opts)
        wall = time.perf_counter() - t
        e = worst(tips_of(df), ref) if df["success"].all() else float("nan")
        acc.append({"N": N, "options": opts, "label": label(N, opts), "error": e,
                    "converged": int(df["success"].sum()), "iterations": float(df["iterations"].mean()),
                    "points_per_second": points / wall,
                    "ipopt_ms": 1e3 * float(df["ipopt_seconds"].median()),
                    "point_ms": 1e3 * float(df["seconds"].median()), "model": str(df["model"].iloc[0]),
                    "build_seconds": build})
        say(f"rodopt {label(N, opts)}: worst tip error {e:.2e} L, {acc[-1]['converged']}/{points} converged, "
            f"{acc[-1]['iterations']:.2f} iterations, {points / wall:.0f} points/s (untimed pass)")
    bvp_acc = []
    bvp_tol = None
    for tol in BVP_TOLS:
        t = time.perf_counter()
        tips, nodes = bvp_loop(loads, tol)
        wall = time.perf_counter() - t
        e = worst(tips, ref)
        bvp_acc.append({"tol": tol, "error": e, "max_nodes": max(nodes), "points_per_second": points / wall})
        say(f"solve_bvp warm loop tol {tol:g}: worst tip error {e:.2e} L, up to {max(nodes)} nodes, "
            f"{points / wall:.0f} points/s (untimed pass)")
        if e <= TARGET:
            bvp_tol = tol
            bvp_err = e
            break
    if bvp_tol is None:
        raise SystemExit("no solve_bvp tolerance of the ladder meets the target")
    meeting = sorted((a for a in acc if a["error"] <= TARGET), key=lambda a: -a["points_per_second"])
    if not meeting:
        raise SystemExit("no rodopt setting meets the target")
    # the fastest in the untimed pass, and the fastest without a C compiler (no jit)
    plain = next((a for a in meeting if not a["options"].get("jit")), None)
    timed_settings = meeting[:TIMED - 1] + ([plain] if plain is not None and plain not in meeting[:TIMED - 1]
                                            else meeting[TIMED - 1:TIMED])

    # --- interleaved repeats: solve_bvp, setting 1, solve_bvp, setting 2, ..., solve_bvp;
    # each rodopt rate over the geometric mean of the solve_bvp rates just before and after
    # it (this machine's speed drifts with the other jobs)
    rates = {a["label"]: [] for a in timed_settings}
    bvp_rates, ratios, external, loadavg = [], {a["label"]: [] for a in timed_settings}, [], []

    def bvp_rate(ext):
        w, x, _ = timed_own(lambda: bvp_loop(loads, bvp_tol))
        ext.append(x)
        bvp_rates.append(points / w)
        return points / w

    for k in range(rep):
        if args.wait_idle > 0:
            say(f"before repeat {k + 1}: other jobs kept the cores {100 * wait_idle(args.wait_idle):.0f} % busy")
        ext = []
        before = bvp_rate(ext)
        for a in timed_settings:
            w, x, df = timed_own(lambda a=a: run_sweep(loads, a["N"], a["options"]))
            if not df["success"].all():
                raise SystemExit(f"{a['label']}: not every point converged in repeat {k + 1}")
            ext.append(x)
            after = bvp_rate(ext)
            rates[a["label"]].append(points / w)
            ratios[a["label"]].append(points / w / math.sqrt(before * after))
            before = after
        external.append(max(ext))
        loadavg.append(os.getloadavg()[0])
        say(f"repeat {k + 1}: solve_bvp {bvp_rates[-1]:.0f} points/s (last run); "
            + "; ".join(f"{n} {rates[n][-1]:.0f} ({ratios[n][-1]:.2f}×)" for n in rates)
            + f"; other jobs took up to {100 * external[-1]:.0f} % of the machine")
    best = max(rates, key=lambda n: statistics.median(rates[n]))
    best_setting = next(a for a in timed_settings if a["label"] == best)
    say(f"fastest rodopt setting at the target: {best}, {fmt_range(rates[best])} points/s against "
        f"solve_bvp {fmt_range(bvp_rates)}: ratio {fmt_range(ratios[best], '{:.2f}')}")
    prof = profile_point(best_setting["N"], best_setting["options"], loads)
    one = prof["one_level"]
    hess = one["timers"].get("nlp_hess_l", {"ms": float("nan"), "calls": 0})
    say(f"profile of a warm point ({best}): {prof['wall_ms']:.1f} ms, {prof['iterations']} iterations, "
        f"IPOPT call {prof['ipopt_ms']:.1f} ms, {100 * prof['casadi_call_share']:.0f} % of the profiled time "
        f"inside CasADi calls; one-level N = {one['N']}: IPOPT {one['solve_ms']:.1f} ms of which the "
        f"Hessian of the Lagrangian {hess['ms']:.1f} ms in {hess['calls']} evaluations")

    # --- the report
    med = statistics.median
    L_ = [f"# 3D sweep throughput (`benchmarks/sweep_3d.py`, {info['date']})", "",
          f"Machine: {info['cpu']}, {info['cores']} cores, shared with other jobs (load average "
          f"{min(loadavg):.2f}–{max(loadavg):.2f} during the timed repeats; other jobs took up to "
          f"{100 * max(external):.0f} % of its CPU, measured from /proc/stat minus this benchmark's own "
          f"time); Python {info['python']}, CasADi {info['casadi']}, numpy {info['numpy']}, scipy "
          f"{info['scipy']}, pandas {info['pandas']}.", "",
          "```", *info.get("lscpu", []), "```", "",
          f"The family: the 45° bend of `problems/bend-45.toml` (arc of radius {R:g}, L = {L:.4g}, "
          f"B = {B:.4g}, C = {C:.4g}: J = {J}), its dead tip force P e_z at {points} values of P from "
          f"{P_MIN:g} to {P_MAX:g}.  Error of a point: |tip − reference tip| / L; the worst over the "
          f"family is given.  Reference: solve_bvp at tol {REFERENCE_TOL:g} along the same path "
          "(up to " f"{max(ref_nodes)} nodes), which agrees with `rodopt.references.bend45` (a cold solve "
          f"from the rest shape) to {max(d for _, d in check):.0e} L at P = "
          + ", ".join(f"{p:g}" for p, _ in check) + ".", "",
          "The peer: `scipy.integrate.solve_bvp` on the 3D Kirchhoff equations in the reference's own "
          "formulation (13 states; no analytic Jacobian), one call per P, each started from the previous "
          "P's mesh and solution; its tolerance (tol = bc_tol) the largest of the ladder "
          f"{', '.join(f'{t:g}' for t in BVP_TOLS)} that meets the target.  rodopt: `rodopt.sweep(bend, "
          "{'P': loads}, N, workers=1, stability=False, ...)` in this process, warm-started along P, its "
          "NLP built before the timed runs (with `jit`, compiled into a cache directory made for the run: "
          "the first points' build time includes the compilation).", "",
          f"Target error: worst tip error ≤ {TARGET:g} L.  Throughput target: rodopt ≥ 3× the solve_bvp "
          "loop's points/s.", "",
          "## Result", "",
          "| what | result |", "|---|---|",
          f"| solve_bvp warm loop: tol, worst tip error | {bvp_tol:g}, {bvp_err:.2e} L |",
          f"| solve_bvp warm loop, points/s | {fmt_range(bvp_rates)} |"]
    for a in timed_settings:
        n = a["label"]
        L_.append(f"| rodopt {n} (worst error {a['error']:.2e} L), points/s | {fmt_range(rates[n])} |")
        L_.append(f"| rodopt {n} / solve_bvp (pairwise, target ≥ 3) | **{fmt_range(ratios[n], '{:.2f}')}** |")
    verdict = med(ratios[best]) >= 3
    L_ += ["", f"{rep} repeats, interleaved: solve_bvp, a rodopt setting, solve_bvp, the next setting, …, "
           "each rodopt rate divided by the geometric mean of the solve_bvp rates measured just before and "
           f"after it; medians (min–max).  Timed: the {len(timed_settings)} settings that met the target "
           "fastest in the untimed pass below.  The fastest rodopt setting (by median points/s) that "
           f"meets the error target, {best}, runs at {med(ratios[best]):.2f}× the solve_bvp loop's rate: the "
           f"3× target is {'met' if verdict else 'NOT met'}."
           + (f"  Without a C compiler (no `jit`) the fastest, {plain['label']}, runs at "
              f"{med(ratios[plain['label']]):.2f}× ({fmt_range(ratios[plain['label']], '{:.2f}')})."
              if plain is not None else ""), "",
           "## Accuracy and untimed rates of every setting tried", "",
           "| setting | model | worst tip error / L | mean IPOPT iterations | IPOPT call, median ms | "
           "point, median ms | points/s (one untimed pass, NLPs built) | first points, building the NLPs, s |",
           "|---|---|---|---|---|---|---|---|"]
    for a in acc:
        L_.append(f"| rodopt {a['label']} | {a['model']} | {a['error']:.2e} | {a['iterations']:.2f} | "
                  f"{a['ipopt_ms']:.1f} | {a['point_ms']:.1f} | {a['points_per_second']:.0f} | "
                  f"{a['build_seconds']:.2f} |")
    for b in bvp_acc:
        L_.append(f"| solve_bvp tol {b['tol']:g} (up to {b['max_nodes']} nodes) | Kirchhoff ODE | "
                  f"{b['error']:.2e} | | | | {b['points_per_second']:.0f} | |")
    timers = sorted(one["timers"].items(), key=lambda kv: -kv[1]["ms"])
    L_ += ["", f"## Where a rodopt point's time goes ({best})", "",
           "Profiled as `rodopt.solve` from the previous load's result, one point per IPOPT call.  "
           f"A warm point: {prof['wall_ms']:.1f} ms (median of 20), {prof['iterations']} IPOPT iterations, "
           f"the IPOPT call {prof['ipopt_ms']:.1f} ms; {100 * prof['casadi_call_share']:.0f} % of the "
           "profiled time is inside CasADi's evaluations (`rodopt.nlp.numeric.call`: the IPOPT call and "
           "the post-processing), the rest is rodopt's own Python.", "",
           f"CasADi's timers of IPOPT's callbacks on the one-level NLP with as many edges as the levels "
           f"together (N = {one['N']}, {one['variables']} variables, {one['constraints']} constraints, "
           f"{one['iterations']} iterations, IPOPT call {one['solve_ms']:.1f} ms):", "",
           "| callback | ms | calls |", "|---|---|---|",
           *[f"| {k} | {v['ms']:.2f} | {v['calls']} |" for k, v in timers],
           f"| IPOPT's own work (the call less its callbacks: KKT factorisations, line search) | "
           f"{one['solve_ms'] - sum(v['ms'] for _, v in timers):.2f} | |", "",
           "cProfile of 20 warm solves (by own time):", "", "```", prof["cprofile"].strip(), "```", "",
           "Log:", "", "```", *log, "```", ""]
    out = Path(args.out)
    out.write_text("\n".join(L_))
    out.with_suffix(".json").write_text(json.dumps(
        {"machine": info, "points": points, "loads": [P_MIN, P_MAX], "target": TARGET,
         "reference": {"tol": REFERENCE_TOL, "max_nodes": max(ref_nodes), "check_bend45": check},
         "bvp_tol": bvp_tol, "bvp_error": bvp_err, "bvp_rates": bvp_rates, "accuracy": acc, "bvp_accuracy": bvp_acc,
         "rates": rates, "ratios": ratios, "best": best, "external": external, "loadavg": loadavg,
         "profile": prof, "log": log}, indent=1, default=str))
    print(f"wrote {out}", file=sys.stderr)


if __name__ == "__main__":
    main()
