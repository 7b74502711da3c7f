"""IPOPT iterations per step of load sweeps with contact, with and without the
interior-point warm start (``rodopt.nlp.ipopt.CONTACT_WARM_START``: mu_init = 1e-8,
bound_push = bound_frac = 1e-10 and the previous point's multipliers, read by IPOPT's
``warm_start_init_point``, on the warm-started points).

Both runs start every step from the branch's previous points (the secant predictor of
``rodopt.continuation``, the neighbour of ``rodopt.sweep``); they differ only in IPOPT's
barrier start.  Without it IPOPT starts at mu = 0.1 and pushes every active contact's
slack 1e-2 off its bound, so a step costs ~7 iterations even when nothing moves.

Scenes (the named problems, N = 100):

1. ``cantilever-on-floor``, α = PL²/B from 0.2 to 10 (50 values): the tip reaches the
   floor near α = 0.97 (the contact set changes once), then stays on it;
2. the same, α from 10 down to 0.2 (the contact opens);
3. ``lifted-heavy-rod``, the lift d from 0.05 to 0.15 (21 values): the lift-off point
   moves by about 0.7 of a cell per step, so the contact set changes at most steps;
4. ``rodopt.sweep`` of case 1 (in process, ``workers=1``), the options given to every
   point (the sweep has no separate warm-step options);
5. case 3 by direct calls of the NLP's IPOPT solver from the previous point, without and
   with the previous multipliers (``warm_start_init_point``), which ``rodopt.solve`` does
   not pass.

Iterations are counted over every IPOPT call of a step (a warm solve that fails and is
retried with the plain options counts both).  The first point of each run is a cold
start and is left out of the mean and max.

Run: ``python benchmarks/contact_warmstart.py`` (about 20 s); writes
``results/contact-warmstart.md`` (``--out``).
"""
from __future__ import annotations

import argparse
import datetime
import os
import platform
import subprocess
from pathlib import Path

import casadi
import numpy as np

import rodopt
from rodopt.analysis import continuation as cont_module
from rodopt.batch import BATCH_CONTACT
from rodopt.nlp.ipopt import CONTACT_WARM_START
from rodopt.problems.registry import load_problem

ROOT = Path(__file__).resolve().parents[1]
N = 100


class _Counting:
    """Wraps ``rodopt.solve`` as the continuation module calls it, adding up the IPOPT
    iterations of the calls since the last ``take()``."""

    def __init__(self, solve):
        self.solve, self.count = solve, 0

    def __call__(self, *args, **kwargs):
        res = self.solve(*args, **kwargs)
        self.count += int(res.stats.iterations)
        return res

    def take(self) -> int:
        n, self.count = self.count, 0
        return n


def _continuation_iterations(name: str, param: str, values, interior_warm: bool) -> tuple[list, bool]:
    counter = _Counting(cont_module.solve)
    cont_module.solve = counter
    per_step: list = []
    try:
        def scene(v):
            return load_problem(name, **{param: v}).scene

        def progress(done, total):
            per_step.append(counter.take())

        br = rodopt.continuation(scene, values, N=N, stability=False, interior_warm=interior_warm,
                                 progress=progress)
    finally:
        cont_module.solve = counter.solve
    return per_step, br.complete


def _sweep_iterations(values, ipopt: dict) -> tuple[list, bool]:
    prob = load_problem("cantilever-on-floor")
    table = prob.sweep(alpha=list(values), N=N, workers=1, stability=False, ipopt=ipopt)
    df = table.table if hasattr(table, "table") else table
    its = [int(v) for v in df["iterations"]]
    ok = bool(np.all(df["status"].isin(["converged", "acceptable"]))) if "status" in df else True
    return its, ok


def _direct_iterations(name: str, param: str, values, extra: dict, multipliers: bool) -> tuple[list, bool]:
    """IPOPT iterations per step of the same sweep by direct calls of the NLP's solver,
    each step started from the previous point (no predictor), with the previous point's
    constraint multipliers as ``lam_g0`` if ``multipliers`` (what ``rodopt.solve`` does
    not pass today): the experiment behind the last rows of the table."""
    import casadi as ca

    from rodopt.nlp.cache import get_nlp
    from rodopt.nlp.ipopt import ipopt_options
    from rodopt.nlp.parameters import scene_parameters

    def scene(v):
        return load_problem(name, **{param: v}).scene

    first = rodopt.solve(scene(values[0]), N)
    st = first.solution.structure
    nlp, _ = get_nlp(st, ipopt_options(1e-10, 500, False, extra))
    x, lam = first.solution.x, first.solution.lam_g
    its, ok = [int(first.stats.iterations)], bool(first.success)
    lbx, ubx, lbg, ubg = nlp.bounds
    for v in values[1:]:
        out = nlp.solver.call([ca.DM(x), ca.DM(scene_parameters(scene(v), st)), lbx, ubx, lbg, ubg, ca.DM(),
                               ca.DM(lam) if multipliers else ca.DM()])
        stats = nlp.solver.stats()
        its.append(int(stats["iter_count"]))
        ok = ok and stats["return_status"] == "Solve_Succeeded"
        x, lam = out[0].full().ravel(), out[4].full().ravel()
    return its, ok


#: the barrier part of CONTACT_WARM_START alone (no multipliers read)
BARRIER_ONLY = {k: v for k, v in CONTACT_WARM_START.items() if not k.startswith("warm_start")}


def _machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            cpu = next((ln.split(":", 1)[1].strip() for ln in f if ln.startswith("model name")), cpu)
    except OSError:
        pass
    load = os.getloadavg()
    try:
        rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True,
                             text=True, check=False).stdout.strip()
    except OSError:
        rev = "?"
    return (f"{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC, {cpu}, {os.cpu_count()} cores, "
            f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}, Python {platform.python_version()}, "
            f"CasADi {casadi.__version__}, git {rev} (working tree)")


def _row(label: str, its: list, ok: bool) -> str:
    warm = its[1:]
    steps = " ".join(str(i) for i in its)
    return (f"| {label} | {'yes' if ok else 'NO'} | {np.mean(warm):.2f} | {max(warm)} | {its[0]} | "
            f"`{steps}` |")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "results" / "contact-warmstart.md"))
    args = ap.parse_args(argv)
    cases = [
        ("cantilever-on-floor, α 0.2 → 10", "cantilever-on-floor", "alpha", np.linspace(0.2, 10.0, 50)),
        ("cantilever-on-floor, α 10 → 0.2", "cantilever-on-floor", "alpha", np.linspace(10.0, 0.2, 50)),
        ("lifted-heavy-rod, d 0.05 → 0.15", "lifted-heavy-rod", "d", np.linspace(0.05, 0.15, 21)),
    ]
    rows = []
    for label, name, param, values in cases:
        for warm in (False, True):
            its, ok = _continuation_iterations(name, param, values, warm)
            rows.append(_row(f"continuation: {label}, {'with' if warm else 'without'}", its, ok))
            print(rows[-1], flush=True)
    alphas = np.linspace(0.2, 10.0, 50)
    for ipopt, what in (({}, "without"), (dict(CONTACT_WARM_START), "with")):
        its, ok = _sweep_iterations(alphas, ipopt)
        rows.append(_row(f"rodopt.sweep: cantilever-on-floor, α 0.2 → 10, {what}", its, ok))
        print(rows[-1], flush=True)
    lifted = np.linspace(0.05, 0.15, 21)
    for extra, mult, what in (({}, False, "plain options"), (BARRIER_ONLY, False, "mu_init and bound pushes only"),
                              (dict(CONTACT_WARM_START), True, "CONTACT_WARM_START with the multipliers")):
        its, ok = _direct_iterations("lifted-heavy-rod", "d", lifted, extra, mult)
        rows.append(_row(f"direct IPOPT calls: lifted-heavy-rod, d 0.05 → 0.15, previous point, {what}", its, ok))
        print(rows[-1], flush=True)
    text = "\n".join([
        "# Interior-point warm start along contact continuations",
        "",
        "Regenerate: `python benchmarks/contact_warmstart.py` (this file is written by it).",
        "",
        f"Machine: {_machine()}.",
        "",
        f"IPOPT iterations per step at N = {N}; \"with\" = the warm-started points solved with "
        f"`CONTACT_WARM_START` = `{CONTACT_WARM_START}` (rodopt.continuation does this by default "
        "for scenes with contact, `interior_warm=True`; for rodopt.sweep the options are passed to "
        "every point, `ipopt=...`).  Mean and max over the warm-started steps (the first, cold, "
        "point is shown apart).  Iteration counts do not depend on the machine's load.",
        "",
        "| run | all converged | mean | max | first (cold) | iterations per step |",
        "|---|---|---|---|---|---|",
        *rows,
        "",
        "Where the contact set does not change, a warm-started step takes 2 IPOPT iterations "
        "(7 without).  rodopt.continuation also keeps its secant predictor out of the "
        "obstacles (the step is halved until every clearance row is ≥ 0, else the previous "
        "point is the start): without that, the step on which the tip first reaches the floor "
        "(α ≈ 0.97) took 21 iterations from a predicted tip below the floor; rodopt.sweep's secant "
        "starts keep the same guard.  rodopt.sweep solves the first two points of a line alone and "
        f"then {BATCH_CONTACT} points per IPOPT call from the secant through the last two converged points, and "
        "has no separate options for its warm points: "
        f"the `ipopt=` options shown apply to every point ({BATCH_CONTACT} points per IPOPT call by default "
        "for scenes with obstacles: "
        "a batch's iterations are those of its hardest point, here the batch in which the tip "
        "reaches the floor).  The lifted rod's lift-off point crosses a node at most steps, "
        "and an interior-point method has to carry the complementarity of the nodes that "
        "change side across: the barrier start alone leaves about 9 iterations a step (16 "
        "without); `CONTACT_WARM_START` also has IPOPT read the previous point's multipliers "
        "(`warm_start_init_point`; `rodopt.solve` passes a warm start's `lam_g` whenever that "
        "option is on, and the secant predictors keep the last point's), which saves about "
        "two more (the last rows: direct solver calls, for comparison).",
        "",
    ])
    Path(args.out).write_text(text)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
