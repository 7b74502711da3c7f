"""Throughput of parameter sweeps (``rodopt.sweep``): a 1000-point sweep of the planar
cantilever under a tip load, α = PL²/B from 0.1 to 10, at a tip error ≤ 1e-6 against the
elliptic-integral reference (``rodopt.references.cantilever_tip_load``).

Measured, each as interleaved repeats in one process (this machine's speed drifts):

1. points/s on one core (``workers=1``, the sweep in this process; ``batch`` = ``rodopt.batch.BATCH`` points
   per IPOPT call, the default, and 1) against a warm-started
   ``scipy.integrate.solve_bvp`` loop at equal error (each α started from the previous
   α's mesh and solution; its tolerance the largest of a ladder that meets 1e-6); the
   headline ratio from ``PAIRS`` adjacent pairs of the two runs, in alternating order;
2. 2 local worker processes against 1 (target ≥ 1.8×): a pool started for each sweep
   (``workers=2``) and a ``rodopt.LocalPool(2)`` kept between the sweeps (its workers
   fork once);
3. a Dask ``LocalCluster`` with 2 single-threaded worker processes against the local
   pool of 2 (target: within 15 %), the cluster started beforehand;
4. Dask's and the local pool's overhead per task against the chunk size (cold starts at
   every point, ``warm=False``, so that a point costs the same in every chunk): the time
   the workers did not spend on points, per task.

Run: ``python benchmarks/sweep_scaling.py`` (about 3 minutes on 2 cores; ``--quick``:
fewer repeats, for a smoke run); writes ``results/sweep-scaling.md`` (``--out``).
"""
from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_bvp

import rodopt
from rodopt.batch import BATCH
from rodopt.references import cantilever_tip_load

ROOT = Path(__file__).resolve().parents[1]
ALPHAS = np.linspace(0.1, 10.0, 1000)
TARGET = 1e-6
#: the discretisation: three Richardson levels N, 2N, 4N, N the smallest of this ladder
#: whose tip error meets TARGET on every 10th α (as solve_bvp's tolerance is chosen)
N_LADDER, RICHARDSON = (12, 14, 16, 18, 20, 24), 3
N = 20
#: IPOPT's tolerance: the loosest of this ladder whose sweep still meets TARGET at N (as
#: solve_bvp's ``tol`` is chosen from ``BVP_TOLS``); rodopt's own checks stay as they are
IPOPT_TOLS = (1e-6, 1e-7, 1e-8, 1e-10)
TOL = 1e-10
BVP_TOLS = (1e-4, 3e-5, 1e-5, 3e-6, 1e-6, 3e-7, 1e-7)
CHUNKS = (1, 2, 5, 10, 25, 50, 125, 250)
#: points of the long sweep (the two-worker scaling without the fixed costs of a short one)
LONG = 10_000
#: adjacent pairs of the long sweep on one core and on the kept LocalPool of 2
LONG_PAIRS = 6
#: the throughput with stability verdicts is measured on the first this many points
STABILITY_POINTS = 200
#: the headline ratio: this many adjacent pairs of a one-core sweep and the solve_bvp
#: loop, in alternating order (this VM's speed moves by ±30 % from one 0.3 s run to the
#: next, so runs seconds apart in a repeat of six disagree more than adjacent ones)
PAIRS = 12


def cantilever(alpha: float):
    """The planar cantilever, unit rod, clamped along +x, tip load α straight down."""
    return rodopt.Scene(rodopt.Rod(1.0, 1.0, 1.0), start=rodopt.Clamp((0, 0, 0), (1, 0, 0), (0, 0, 1)),
                        end=rodopt.Free(force=(0.0, -alpha, 0.0)))


def machine() -> dict:
    info = {"python": platform.python_version(), "date": datetime.date.today().isoformat(),
            "cores": os.cpu_count()}
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True, check=True).stdout.splitlines()
        info["lscpu"] = out[:12]
        info["cpu"] = next((ln.split(":", 1)[1].strip() for ln in out if ln.startswith("Model name")), "?")
    except (OSError, subprocess.CalledProcessError):
        info["cpu"] = platform.processor() or platform.machine()
    import casadi
    import dask
    import distributed
    import pandas
    import scipy
    info.update(numpy=np.__version__, scipy=scipy.__version__, casadi=casadi.__version__,
                pandas=pandas.__version__, dask=dask.__version__, distributed=distributed.__version__)
    return info


def reference_tips(alphas) -> np.ndarray:
    return np.array([np.asarray(cantilever_tip_load(float(a)).tip)[:2] for a in alphas])


# ----------------------------------------------------------------------- solve_bvp peer

def bvp_loop(alphas, tol: float) -> np.ndarray:
    """Tips of the elastica θ'' = α cos θ (θ(0) = 0, θ'(1) = 0) by ``solve_bvp``, each α
    started from the previous α's mesh and solution (the first from the straight rod)."""
    def bc(ya, yb):
        return np.array([ya[0], ya[1], ya[2], yb[3]])

    x = np.linspace(0.0, 1.0, 11)
    y = np.vstack([x, np.zeros_like(x), np.zeros_like(x), np.zeros_like(x)])
    tips = []
    for a in alphas:
        def f(s, y, a=a):
            return np.vstack([np.cos(y[2]), np.sin(y[2]), y[3], a * np.cos(y[2])])
        sol = solve_bvp(f, bc, x, y, tol=tol, bc_tol=tol, max_nodes=100000)
        if not sol.success:
            raise RuntimeError(f"solve_bvp failed at alpha={a}, tol={tol}: {sol.message}")
        x, y = sol.x, sol.y
        tips.append(sol.sol(1.0)[:2])
    return np.array(tips)


# ---------------------------------------------------------------------------- helpers

def cpu_busy(seconds: float = 2.0) -> float:
    """Fraction of the machine's CPU time that was busy over ``seconds`` (/proc/stat)."""
    def sample():
        with open("/proc/stat") as fh:
            v = [float(x) for x in fh.readline().split()[1:]]
        return v[3] + v[4], sum(v)  # idle + iowait, total
    try:
        i0, t0 = sample()
        time.sleep(seconds)
        i1, t1 = sample()
    except OSError:
        return float("nan")
    return 1.0 - (i1 - i0) / max(t1 - t0, 1e-9)


def wait_idle(limit: float) -> float:
    """Wait (at most ``limit`` s) until other jobs leave the cores idle (< 10 % busy);
    returns the busy fraction last measured."""
    end = time.time() + limit
    busy = cpu_busy()
    while busy > 0.10 and time.time() < end:
        time.sleep(5.0)
        busy = cpu_busy()
    return busy


def _busy_jiffies() -> float:
    with open("/proc/stat") as fh:
        v = [float(x) for x in fh.readline().split()[1:]]
    return sum(v) - v[3] - v[4]  # all but idle and iowait


def timed_own(fn):
    """``(wall, external, out)``: ``external`` is the CPU time other jobs took on this
    machine during ``fn``, as a fraction of wall × cores (machine busy time from
    /proc/stat minus this process's and its reaped children's, e.g. a local pool's)."""
    import psutil  # comes with distributed

    def alive():  # CPU seconds of the children still running (a Dask cluster's workers)
        out = {}
        for c in psutil.Process().children(recursive=True):
            try:
                t = c.cpu_times()
                out[c.pid] = t.user + t.system
            except psutil.Error:
                pass
        return out

    hz = os.sysconf("SC_CLK_TCK")
    b0, o0, a0, t0 = _busy_jiffies(), os.times(), alive(), time.perf_counter()
    out = fn()
    wall, b1, o1, a1 = time.perf_counter() - t0, _busy_jiffies(), os.times(), alive()
    own = (o1.user + o1.system + o1.children_user + o1.children_system
           - o0.user - o0.system - o0.children_user - o0.children_system)
    own += sum(v - a0.get(pid, 0.0) for pid, v in a1.items())
    return wall, max(0.0, ((b1 - b0) / hz - own) / (wall * (os.cpu_count() or 1))), out


def logger() -> tuple:
    """``(log, say)``: ``say(msg)`` prints ``msg`` with the load average and keeps it in
    ``log`` (the report's log)."""
    log = []

    def say(msg):
        msg = f"{msg}  [load average {os.getloadavg()[0]:.2f}]"
        print(msg, flush=True)
        log.append(msg)
    return log, say


def _control_work(n: int = 3_000_000) -> float:
    """A fixed CPU-bound workload with no rodopt in it (pure Python: no BLAS, whose own
    threads would oversubscribe the cores), the control for what two processes get
    from this machine."""
    t = time.perf_counter()
    acc = 0
    for i in range(n):
        acc += i * i
    return time.perf_counter() - t


def _solves_work(n: int = 300) -> float:
    """rodopt without the sweep: ``n`` warm lone solves of one cantilever point (its NLP
    built first), BLAS limited to one thread as in a sweep's worker."""
    from rodopt.analysis.chunks import blas_limit
    sc = cantilever(2.0)
    with blas_limit():
        first = rodopt.solve(sc, N, richardson=RICHARDSON, tol=TOL)
        t = time.perf_counter()
        for _ in range(n):
            rodopt.solve(sc, N, richardson=RICHARDSON, tol=TOL, initial=first)
    return time.perf_counter() - t


def machine_scaling(work=_control_work, n=3_000_000) -> float:
    """Speed-up of two processes running ``work(n)`` at once over one alone (2 × t_alone
    / t_both, each process timing itself): what two processes get here for that work."""
    from concurrent.futures import ProcessPoolExecutor
    with ProcessPoolExecutor(2) as ex:
        list(ex.map(work, [5, 5]))  # start both workers (and import what the work needs)
        alone = ex.submit(work, n).result()
        both = max(ex.map(work, [n, n]))
    return 2.0 * alone / both


def timed(fn):
    t = time.perf_counter()
    out = fn()
    return time.perf_counter() - t, out


def run_sweep(**kw):
    return rodopt.sweep(cantilever, {"alpha": ALPHAS}, N, richardson=RICHARDSON, stability=False, tol=TOL, **kw)


def task_overhead(df, wall: float, workers: int) -> float:
    """Seconds per task the workers were not solving points (wall × workers − Σ points)."""
    tasks = df["chunk"].nunique()
    return (wall * workers - float(df["seconds"].sum())) / tasks


def fmt_range(xs, f="{:.0f}") -> str:
    if not xs:  # every repeat of it ran on a busy machine
        return "not measured (machine busy)"
    return f"{f.format(statistics.median(xs))} ({f.format(min(xs))}–{f.format(max(xs))})"


# ------------------------------------------------------------------------------- main

def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "results" / "sweep-scaling.md"))
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--quick", action="store_true", help="one repeat, fewer chunk sizes")
    ap.add_argument("--wait-idle", type=float, default=0.0, metavar="S",
                    help="before each block of measurements, wait up to S seconds for idle cores")
    args = ap.parse_args()
    rep = 1 if args.quick else args.repeat
    chunks = (1, 10, 100) if args.quick else CHUNKS
    info = machine()
    log, say = logger()

    def idle(what):
        if args.wait_idle > 0:
            say(f"before {what}: other jobs kept the cores {100 * wait_idle(args.wait_idle):.0f} % busy")

    ref = reference_tips(ALPHAS)
    # --- accuracy of the discretisation and of the peer, each the cheapest that meets TARGET
    global N, TOL
    sub = slice(None, None, 10)
    for n in N_LADDER:
        d = rodopt.sweep(cantilever, {"alpha": ALPHAS[sub]}, n, richardson=RICHARDSON, stability=False, workers=1)
        e = float(np.max(np.linalg.norm(d[["tip_x", "tip_y"]].to_numpy() - ref[sub], axis=1)))
        say(f"rodopt N={n} richardson={RICHARDSON}: max tip error (every 10th alpha) {e:.2e}")
        N = n
        if e <= TARGET:
            break
    for tol in IPOPT_TOLS:
        TOL = tol
        df = run_sweep(workers=1)
        err_rodopt = float(np.max(np.linalg.norm(df[["tip_x", "tip_y"]].to_numpy() - ref, axis=1)))
        say(f"rodopt N={N} richardson={RICHARDSON} tol={tol:g}: max tip error over the 1000 alphas "
            f"{err_rodopt:.2e}, {int(df.success.sum())} converged, mean iterations {df.iterations.mean():.2f}")
        if err_rodopt <= TARGET and df.success.all():
            break
    bvp_tol = None
    for tol in BVP_TOLS:
        e = float(np.max(np.linalg.norm(bvp_loop(ALPHAS[sub], tol) - ref[sub], axis=1)))
        say(f"solve_bvp warm loop tol={tol:g}: max tip error (every 10th alpha) {e:.2e}")
        if e <= TARGET:
            bvp_tol = tol
            break
    err_bvp = float(np.max(np.linalg.norm(bvp_loop(ALPHAS, bvp_tol) - ref, axis=1)))
    say(f"solve_bvp tol={bvp_tol:g}: max tip error over the 1000 alphas {err_bvp:.2e}")

    # --- 1. one core vs solve_bvp, 2. two workers vs one (interleaved); a repeat during
    # which other jobs took more than 10 % of the machine is logged and not counted
    one, two, bvp, one_stab, slowdown, single, control, solves = [], [], [], [], [], [], [], []
    kept = []  # 2 workers of a LocalPool kept between the sweeps (forked at its first sweep, here)
    pool = rodopt.LocalPool(2)
    t_pool_first, _ = timed(lambda: run_sweep(workers=pool))
    say(f"LocalPool(2): its first sweep {1000 / t_pool_first:.0f} points/s (the workers forked)")
    attempts = 0
    while len(one) < rep and attempts < 4 * rep:
        attempts += 1
        idle("a repeat of 1 vs 2 workers vs solve_bvp")
        runs = [timed_own(lambda: run_sweep(workers=1)), timed_own(lambda: run_sweep(workers=2)),
                timed_own(lambda: bvp_loop(ALPHAS, bvp_tol)),
                timed_own(lambda: rodopt.sweep(cantilever, {"alpha": ALPHAS[:STABILITY_POINTS]}, N,
                                               richardson=RICHARDSON, workers=1, tol=TOL)),
                timed_own(lambda: run_sweep(workers=1, batch=1)), timed_own(lambda: run_sweep(workers=pool))]
        ext = max(r[1] for r in runs)
        rates = [n / r[0] for n, r in zip((1000, 1000, 1000, STABILITY_POINTS, 1000, 1000), runs)]
        slow = float(runs[1][2]["seconds"].mean() / runs[0][2]["seconds"].mean())  # a point, 2 workers vs 1
        say(f"repeat {attempts}: one core {rates[0]:.0f}, 2 workers {rates[1]:.0f}, solve_bvp {rates[2]:.0f}, "
            f"one core with stability {rates[3]:.0f}, one core one point per call {rates[4]:.0f}, "
            f"2 workers of a kept LocalPool {rates[5]:.0f} points/s; "
            f"other jobs took up to {100 * ext:.0f} % of the "
            f"machine{' — not counted' if ext > 0.10 else ''}; a point took {slow:.2f}× as long in the 2 workers")
        if ext <= 0.10:
            for lst, r in zip((one, two, bvp, one_stab, single, kept, slowdown), (*rates, slow)):
                lst.append(r)
            control.append(machine_scaling())
            solves.append(machine_scaling(_solves_work, 300))
            say(f"repeat {attempts}: in 2 processes / 1: the control workload (pure Python) {control[-1]:.2f}, "
                f"300 warm lone solves (no sweep) {solves[-1]:.2f}")
    if not one:
        raise SystemExit("no repeat ran on an idle machine; try again with --wait-idle")
    long_ratio = []
    long_alphas = np.linspace(0.1, 10.0, LONG)
    for _ in range(2 if rep > 1 else 1):
        idle("a repeat of the long sweep")
        t1, _ = timed(lambda: rodopt.sweep(cantilever, {"alpha": long_alphas}, N, richardson=RICHARDSON,
                                           stability=False, tol=TOL, workers=1))
        t2, _ = timed(lambda: rodopt.sweep(cantilever, {"alpha": long_alphas}, N, richardson=RICHARDSON,
                                           stability=False, tol=TOL, workers=2))
        long_ratio.append(t1 / t2)
        say(f"long sweep ({LONG} points): one core {LONG / t1:.0f}, 2 workers {LONG / t2:.0f} points/s, "
            f"ratio {t1 / t2:.2f}")
    # the kept pool on the long sweep: adjacent pairs with one core, alternating which runs first
    long_kept, kept_skipped = [], 0

    def long_sweep(w):
        return timed_own(lambda: rodopt.sweep(cantilever, {"alpha": long_alphas}, N, richardson=RICHARDSON,
                                              stability=False, tol=TOL, workers=w))
    while len(long_kept) < (LONG_PAIRS if rep > 1 else 1) and kept_skipped < 2 * LONG_PAIRS:
        idle("a pair of the long sweep on one core and on the kept pool")
        first_one = (len(long_kept) + kept_skipped) % 2 == 0
        a = long_sweep(1) if first_one else long_sweep(pool)
        b = long_sweep(pool) if first_one else long_sweep(1)
        (r1, r2) = (a, b) if first_one else (b, a)
        if max(r1[1], r2[1]) > 0.10:
            kept_skipped += 1
            continue
        long_kept.append(r1[0] / r2[0])
        say(f"long sweep ({LONG} points): one core {LONG / r1[0]:.0f}, kept LocalPool of 2 {LONG / r2[0]:.0f} "
            f"points/s, ratio {long_kept[-1]:.2f}")
    # --- the headline: adjacent pairs, alternating which runs first
    adjacent, adjacent_one, adjacent_bvp, skipped = [], [], [], 0
    pairs = PAIRS if rep > 1 else 2
    n = len(ALPHAS)
    jobs = (lambda: run_sweep(workers=1), lambda: bvp_loop(ALPHAS, bvp_tol))
    while len(adjacent) < pairs and skipped < 2 * pairs:  # pairs on a busy machine are retried
        idle("a pair of one core and solve_bvp")
        order = (0, 1) if (len(adjacent) + skipped) % 2 == 0 else (1, 0)
        runs = {k: timed_own(jobs[k]) for k in order}
        if max(r[1] for r in runs.values()) > 0.10:
            skipped += 1
            continue
        adjacent_one.append(n / runs[0][0])
        adjacent_bvp.append(n / runs[1][0])
        adjacent.append(runs[1][0] / runs[0][0])
    if not adjacent:
        raise SystemExit("no pair of one core and solve_bvp ran on an idle machine; try again with --wait-idle")
    say(f"adjacent pairs: one core {fmt_range(adjacent_one)}, solve_bvp {fmt_range(adjacent_bvp)} points/s, "
        f"ratio {fmt_range(adjacent, '{:.2f}')} ({len(adjacent)} pairs, {skipped} not counted: other jobs > 10 %)")
    ratio_bvp = [a / b for a, b in zip(one, bvp)]
    ratio_two = [b / a for a, b in zip(one, two)]
    ratio_kept = [b / a for a, b in zip(one, kept)]
    ratio_single = [a / b for a, b in zip(single, bvp)]
    gain = [a / b for a, b in zip(one, single)]
    say(f"one core: {fmt_range(one)} points/s; solve_bvp loop {fmt_range(bvp)} points/s; "
        f"ratio {fmt_range(ratio_bvp, '{:.2f}')}")
    say(f"one core with stability: {fmt_range(one_stab)} points/s")
    say(f"2 workers: {fmt_range(two)} points/s, speed-up over 1: {fmt_range(ratio_two, '{:.2f}')}")

    # --- 3. Dask LocalCluster vs the local pool, 4. per-task overhead
    from distributed import Client, LocalCluster
    t_cluster, cluster = timed(lambda: LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                                    dashboard_address=None))
    client = Client(cluster, set_as_default=False)
    try:
        t_cold, _ = timed(lambda: run_sweep(scheduler=client))
        say(f"LocalCluster(2 workers) started in {t_cluster:.1f} s; first sweep (workers build the NLP) "
            f"{1000 / t_cold:.0f} points/s")
        dask_r, local_r, kept_r = [], [], []
        attempts = 0
        while len(dask_r) < rep and attempts < 4 * rep:
            attempts += 1
            idle("a repeat of Dask vs local")
            runs = [timed_own(lambda: run_sweep(scheduler=client)), timed_own(lambda: run_sweep(workers=2)),
                    timed_own(lambda: run_sweep(workers=pool))]
            ext = max(r[1] for r in runs)
            say(f"repeat {attempts}: Dask {1000 / runs[0][0]:.0f}, local pool {1000 / runs[1][0]:.0f}, "
                f"kept LocalPool {1000 / runs[2][0]:.0f} points/s; "
                f"other jobs took up to {100 * ext:.0f} % of the machine{' — not counted' if ext > 0.10 else ''}")
            if ext <= 0.10:
                dask_r.append(1000 / runs[0][0])
                local_r.append(1000 / runs[1][0])
                kept_r.append(1000 / runs[2][0])
        if not dask_r:
            raise SystemExit("no Dask repeat ran on an idle machine; try again with --wait-idle")
        ratio_dask = [a / b for a, b in zip(dask_r, local_r)]
        ratio_dask_kept = [a / b for a, b in zip(dask_r, kept_r)]
        say(f"Dask: {fmt_range(dask_r)} points/s; local pool {fmt_range(local_r)} points/s; "
            f"Dask / local {fmt_range(ratio_dask, '{:.2f}')}")
        # a no-op round trip
        ex = client.get_executor(pure=False)
        ex.submit(int).result()
        t_noop, _ = timed(lambda: [ex.submit(int).result() for _ in range(100)])
        say(f"Dask no-op task, submitted and awaited one at a time: {t_noop / 100 * 1e3:.2f} ms")
        pts = ALPHAS[:500]
        rows = []
        idle("the chunk sizes")
        for c in chunks:
            res = {}
            for name, kw in (("dask", {"scheduler": client}), ("local", {"workers": 2})):
                wall, d = timed(lambda: rodopt.sweep(cantilever, {"alpha": pts}, N, richardson=RICHARDSON, tol=TOL,
                                                     stability=False, warm=False, chunk_size=c, **kw))
                res[name] = (len(pts) / wall, task_overhead(d, wall, 2), d["chunk"].nunique())
            rows.append((c, res))
            say(f"chunk {c}: {res['dask'][2]} tasks; Dask {res['dask'][0]:.0f} points/s, "
                f"{res['dask'][1] * 1e3:.1f} ms/task idle; local {res['local'][0]:.0f} points/s, "
                f"{res['local'][1] * 1e3:.1f} ms/task idle")
    finally:
        client.close()
        cluster.close()
        pool.close()

    # idle time of a sweep = fixed + per_task × tasks (least squares over the chunk sizes)
    fits = {}
    for name in ("dask", "local"):
        tasks = np.array([res[name][2] for _, res in rows], float)
        idle_s = np.array([res[name][1] * res[name][2] for _, res in rows])
        (per_task, fixed), *_ = np.linalg.lstsq(np.vstack([tasks, np.ones_like(tasks)]).T, idle_s, rcond=None)
        fits[name] = (float(per_task), float(fixed))
        say(f"{name}: idle = {fixed:.3f} s + {per_task * 1e3:.2f} ms × tasks (least squares over the chunk sizes)")

    # --- the report
    L = [f"# Sweep throughput (`benchmarks/sweep_scaling.py`, {info['date']})", "",
         f"Machine: {info['cpu']}, {info['cores']} cores; Python {info['python']}, CasADi {info['casadi']}, "
         f"numpy {info['numpy']}, scipy {info['scipy']}, pandas {info['pandas']}, dask/distributed "
         f"{info['dask']}/{info['distributed']}.  Medians (min–max) of interleaved repeats ({len(one)} for one "
         f"core / 2 workers / solve_bvp, {len(dask_r)} for Dask / local), counting only those during which other "
         "jobs on this shared machine took ≤ 10 % of its CPU (measured from /proc/stat minus this benchmark's "
         "own processes; the others are in the log); this machine's speed also drifts by up to 2× from minute "
         "to minute, so ratios are taken pairwise.", "",
         "```", *info.get("lscpu", []), "```", "",
         f"The sweep: planar cantilever, tip load α = PL²/B at 1000 values from 0.1 to 10, N = {N} with "
         f"Richardson over N, 2N, 4N (`richardson={RICHARDSON}`), IPOPT's `tol={TOL:g}` (the loosest of "
         f"{', '.join(f'{t:g}' for t in IPOPT_TOLS)} whose sweep meets the target, as solve_bvp's tolerance "
         "is the loosest of its ladder that does; rodopt's own feasibility and stationarity checks are "
         "unchanged), warm-started along α (the secant "
         f"predictor through the last two converged points, for all three levels), {BATCH} points per IPOPT call "
         f"(`batch={BATCH}`, the default; `rodopt.solve_many`) unless said, stability not computed unless said.", "",
         "| what | result |", "|---|---|",
         f"| rodopt max tip error over the 1000 α (vs elliptic integrals) | {err_rodopt:.2e} |",
         f"| solve_bvp warm loop: tolerance, max tip error | {bvp_tol:g}, {err_bvp:.2e} |",
         f"| one core (`workers=1`), points/s | {fmt_range(one)} |",
         f"| one core with stability verdicts (first {STABILITY_POINTS} α), points/s | {fmt_range(one_stab)} |",
         f"| warm-started solve_bvp loop, points/s | {fmt_range(bvp)} |",
         f"| rodopt / solve_bvp, {len(adjacent)} adjacent pairs of runs (alternating order; target ≥ 2, "
         f"goal 3) | **{fmt_range(adjacent, '{:.2f}')}** |",
         f"| the same pairs: one core; solve_bvp, points/s | {fmt_range(adjacent_one)}; {fmt_range(adjacent_bvp)} |",
         f"| rodopt / solve_bvp within the repeats above (runs up to six apart) | {fmt_range(ratio_bvp, '{:.2f}')} |",
         f"| one core, one point per IPOPT call (`batch=1`), points/s | {fmt_range(single)} |",
         f"| `batch=1` / solve_bvp (pairwise) | {fmt_range(ratio_single, '{:.2f}')} |",
         f"| `batch={BATCH}` / `batch=1` (pairwise) | {fmt_range(gain, '{:.2f}')} |",
         f"| 2 local workers, points/s | {fmt_range(two)} |",
         f"| 2 workers / 1 (pairwise; target ≥ 1.8) | {fmt_range(ratio_two, '{:.2f}')} |",
         f"| 2 workers of a `rodopt.LocalPool` kept between sweeps (its first sweep: "
         f"{1000 / t_pool_first:.0f} points/s), points/s | {fmt_range(kept)} |",
         f"| kept LocalPool of 2 / 1 (pairwise; target ≥ 1.8) | {fmt_range(ratio_kept, '{:.2f}')} |",
         f"| time of a point in the 2 workers / alone (both cores computing) | {fmt_range(slowdown, '{:.2f}')} |",
         f"| control: a fixed pure-Python workload, 2 processes / 1 (this machine's own "
         f"two-process scaling) | {fmt_range(control, '{:.2f}')} |",
         f"| control: 300 warm lone solves of one point (rodopt without the sweep), 2 processes / 1 "
         f"| {fmt_range(solves, '{:.2f}')} |",
         f"| a sweep 10× longer ({LONG} points, α 0.1 … 10), 2 workers / 1 (pairwise) "
         f"| {fmt_range(long_ratio, '{:.2f}')} |",
         f"| the same long sweep, the kept LocalPool of 2 / one core, {len(long_kept)} adjacent pairs "
         f"(alternating order; target ≥ 1.8) | **{fmt_range(long_kept, '{:.2f}')}** |",
         f"| Dask LocalCluster, 2 workers × 1 thread, points/s | {fmt_range(dask_r)} |",
         f"| local pool of 2, same runs, points/s | {fmt_range(local_r)} |",
         f"| Dask / local pool (pairwise; target ≥ 0.85) | {fmt_range(ratio_dask, '{:.2f}')} |",
         f"| kept LocalPool of 2, same runs, points/s | {fmt_range(kept_r)} |",
         f"| Dask / kept LocalPool (pairwise; both kept between sweeps) | {fmt_range(ratio_dask_kept, '{:.2f}')} |",
         f"| LocalCluster start; its first sweep (NLPs built on the workers) | {t_cluster:.1f} s; "
         f"{1000 / t_cold:.0f} points/s |",
         f"| Dask no-op task round trip (one at a time) | {t_noop / 100 * 1e3:.2f} ms |", "",
         "Overhead per task against the chunk size (500 points, every point cold so that its cost does "
         "not depend on the chunk; 2 workers; overhead = wall × workers − Σ point times, per task):", "",
         "| points per task | tasks | Dask points/s | Dask overhead ms/task | local points/s "
         "| local overhead ms/task |",
         "|---|---|---|---|---|---|"]
    for c, res in rows:
        L.append(f"| {c} | {res['dask'][2]} | {res['dask'][0]:.0f} | {res['dask'][1] * 1e3:.1f} | "
                 f"{res['local'][0]:.0f} | {res['local'][1] * 1e3:.1f} |")
    L += ["", "The idle time of a whole sweep, fitted as fixed + per task × tasks over these runs: "
          f"Dask {fits['dask'][1]:.2f} s + {fits['dask'][0] * 1e3:.1f} ms per task, the local pool "
          f"{fits['local'][1]:.2f} s + {fits['local'][0] * 1e3:.1f} ms per task (the fixed part: the driver's "
          "check of the first point, starting the pool, the table; for a few big chunks the last task's tail "
          "dominates).  A point here costs "
          f"{1e3 / statistics.median(one):.1f} ms, so chunks of ≥ 25 points keep Dask's per-task cost under "
          "a tenth of the work.", "", "Log:", "", "```", *log, "```", ""]
    Path(args.out).write_text("\n".join(L))
    Path(args.out).with_suffix(".json").write_text(json.dumps(
        {"machine": info, "adjacent_ratio": adjacent, "adjacent_one": adjacent_one, "adjacent_bvp": adjacent_bvp,
         "one": one, "single": single, "two": two, "point_slowdown": slowdown,
         "control_scaling": control, "solves_scaling": solves, "long_ratio": long_ratio,
         "long_kept": long_kept, "bvp": bvp,
         "one_stability": one_stab,
         "dask": dask_r,
         "local": local_r, "kept_pool": kept, "kept_pool_dask_runs": kept_r,
         "bvp_tol": bvp_tol, "N": N, "ipopt_tol": TOL, "err_rodopt": err_rodopt, "err_bvp": err_bvp,
         "chunks": [[c, res] for c, res in rows], "fits": fits}, indent=1))
    print(f"wrote {args.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
