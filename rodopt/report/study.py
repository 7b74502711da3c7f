"""The speed-vs-error study: ``rodopt study`` writes ``speed-vs-error.md|json|png``
(this module) and, unless ``--quick``, ``convergence.md``, ``stability.md`` and the
figures of ``rodopt.report.reports`` into its output folder (default ``results/``).

All timings are medians of repeated whole solves in this one process; ratios are
against peers run in the same process.  "warm" = a repeated solve whose NLP is already
built for that structure (new numbers reuse it); "cold" = the first call, including the
CasADi graph and IPOPT solver creation.

Where the study lives: here, in the package, and it never reaches outside it.  It
measures rodopt against the peers of ``rodopt.references.peers`` (scipy only), so an
installed rodopt can run it.  The repository's benchmark scripts are separate programs,
run from a source checkout, that write into ``results/`` themselves:

* ``python benchmarks/hard_cases.py`` writes ``results/hard-cases.md``;
* ``python benchmarks/peer_pyelastica.py --out results/peer-pyelastica.json`` times
  PyElastica (optional, a few minutes).  The study reads that file from its output
  folder if it is there (``read_pyelastica``) and compares with it; it does not run it.

(``rodopt study`` used to run both scripts by path, ``../benchmarks`` relative to the
package: that only worked in a checkout, ran the hard cases only when the output was
the checkout's own ``results/``, and made a package command depend on files outside the
package.  Moving the study out into ``benchmarks/`` instead would leave ``rodopt study``
a command that works in no installed copy; keeping it here and the scripts as scripts is
the smaller honest change.)

Steps: ``check_output_dir`` (before anything is computed), ``read_pyelastica``,
``measure`` (the timings), ``write_results`` (the markdown from
``rodopt.report.study_tables``); ``run`` does all four.
"""
from __future__ import annotations

import contextlib
import datetime
import json
import math
import os
import platform
import resource
import statistics
import tempfile
import time
from pathlib import Path
from typing import Callable, Iterator, Optional

import numpy as np

from rodopt.analysis.continuation import progress_bar
from rodopt.atomic import atomic_write_text
from rodopt.nlp.cache import clear_cache
from rodopt.references import peers
from rodopt.scene import Clamp, Free, Rod, Scene
from rodopt.solve import solve

from .study_tables import render

TIP = np.array([0.839358279175, -0.493457480397])  # α = 2 (elliptic integrals)
TARGETS = (1e-6, 1e-8, 1e-10)


def machine_info() -> dict:
    """CPU, cores, library versions and date of this run."""
    import casadi
    import scipy
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"cpu": cpu, "cores": os.cpu_count(), "python": platform.python_version(),
            "numpy": np.__version__, "scipy": scipy.__version__, "casadi": casadi.__version__,
            "date": datetime.date.today().isoformat()}


def _median(fn: Callable[[], object], repeat: int) -> tuple[float, object]:
    times, out = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times), out


def _cantilever() -> Scene:
    return Scene(Rod(1.0, 1.0, 1.0), Clamp(), Free(force=(0.0, -2.0, 0.0)))


VARIANTS = {
    # label: (solve options, N sweep)
    "rodopt equal/node": ({}, [50, 100, 200, 400, 800, 1600, 3200, 6400]),
    # √2-spaced N where the cheapest point for a target error is decided
    "rodopt Richardson N,2N": ({"richardson": 2}, [10, 14, 20, 28, 40, 56, 80, 160, 320, 640]),
    "rodopt Richardson N,2N,4N": ({"richardson": 3}, [8, 10, 14, 20, 26, 32, 40, 80, 160, 320]),
    "rodopt paper edge clamp": ({"clamp": "edge"}, [50, 100, 200, 400, 800, 1600]),
    "rodopt Bergou tan²": ({"variant": "tan"}, [50, 100, 200, 280, 400, 800]),
    "rodopt free edges (total)": ({"length_mode": "total"}, [25, 50, 100, 200]),
    "rodopt unit tangents (spatial)": ({"model": "spatial"}, [50, 100, 200, 400, 800]),
    "rodopt SX graph": ({"graph": "sx"}, [50, 200, 800, 3200]),
    # compiled to C and cached on disk (rodopt.nlp.compiled): "cold" = the first call ever
    # (compiles), "cold_loaded" = the first call of a process that finds it cached
    "rodopt compiled C": ({"jit": True}, [200, 800, 3200]),
    "rodopt Richardson N,2N,4N compiled C": ({"richardson": 3, "jit": True}, [8, 10, 14, 20, 26, 32, 40, 80, 160]),
}


def cantilever_study(repeat: int = 7, quick: bool = False) -> list[dict]:
    """Rows (label, N, warm/cold seconds, iterations, tip error) for every variant and peer."""
    scene = _cantilever()
    rows = []
    for label, (opts, Ns) in VARIANTS.items():
        for N in (Ns[:4] if quick else Ns):
            def cold_call():
                clear_cache()
                t = time.perf_counter()
                solve(scene, N, **opts)
                return time.perf_counter() - t
            # the first call: medians of 3 (the compiled rows compile once, on the first)
            cold = cold_call() if opts.get("jit") else statistics.median(cold_call() for _ in range(3))
            loaded = None
            if opts.get("jit"):  # again with nothing in memory: loads the compiled library
                loaded = statistics.median(cold_call() for _ in range(3))
            warm, res = _median(lambda: solve(scene, N, **opts), repeat)
            rows.append({"label": label, "N": N, "seconds": warm, "cold_seconds": cold,
                         "cold_loaded_seconds": loaded,
                         "iterations": res.stats.iterations, "status": res.status,
                         "error": float(np.linalg.norm(res.tip[:2] - TIP))})
    for tol in (1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10):
        sec, tip = _median(lambda: peers.cantilever_solve_bvp(2.0, tol), repeat)
        rows.append({"label": "scipy solve_bvp", "N": None, "tol": tol, "seconds": sec,
                     "cold_seconds": sec, "iterations": None, "status": "converged",
                     "error": float(np.linalg.norm(tip - TIP))})
    for N in ((10, 20, 40) if quick else (10, 20, 40, 80, 160)):
        sec, (tip, nit) = _median(lambda: peers.cantilever_slsqp(2.0, N), max(1, repeat // 3))
        rows.append({"label": "scipy SLSQP (same energy)", "N": N, "seconds": sec,
                     "cold_seconds": sec, "iterations": nit, "status": "converged",
                     "error": float(np.linalg.norm(tip - TIP))})
    return rows


def cheapest(rows: list[dict], label: str, target: float, key: str = "seconds") -> Optional[dict]:
    """The fastest row of ``label`` whose error is at most ``target``."""
    ok = [r for r in rows if r["label"] == label and r["error"] <= target and r["status"] == "converged"
          and r.get(key) is not None]
    return min(ok, key=lambda r: r[key]) if ok else None


def _interleaved(fa: Callable[[], object], fb: Callable[[], object], repeat: int) -> tuple[float, float]:
    """Medians of two workloads timed alternately (a, b, a, b, ...), so that a change of
    machine load affects both alike."""
    ta, tb = [], []
    for _ in range(repeat):
        for f, out in ((fa, ta), (fb, tb)):
            t = time.perf_counter()
            f()
            out.append(time.perf_counter() - t)
    return statistics.median(ta), statistics.median(tb)


def target_table(rows: list[dict], repeat: int = 15) -> list[dict]:
    """Time to reach each target tip error: the cheapest rodopt variant against the
    cheapest solve_bvp tolerance, then both re-timed interleaved for the ratio."""
    out = []
    labels = list(VARIANTS)
    scene = _cantilever()
    for target in TARGETS:
        peer = cheapest(rows, "scipy solve_bvp", target)
        best_warm = min((r for lab in labels if (r := cheapest(rows, lab, target))), key=lambda r: r["seconds"],
                        default=None)
        best_cold = min((r for lab in labels if (r := cheapest(rows, lab, target, "cold_seconds"))),
                        key=lambda r: r["cold_seconds"], default=None)
        best_loaded = min((r for lab in labels if (r := cheapest(rows, lab, target, "cold_loaded_seconds"))),
                          key=lambda r: r["cold_loaded_seconds"], default=None)
        ratio = None
        if peer and best_warm:
            opts, N = VARIANTS[best_warm["label"]][0], best_warm["N"]
            solve(scene, N, **opts)  # make sure the NLP is built
            ipopt_s = []
            a, b = _interleaved(lambda: ipopt_s.append(solve(scene, N, **opts).stats.solve_seconds),
                                lambda: peers.cantilever_solve_bvp(2.0, peer["tol"]), repeat)
            # the IPOPT call alone (inside solve): the floor under any rodopt overhead
            ratio = {"rodopt": a, "solve_bvp": b, "ratio": a / b, "ipopt": statistics.median(ipopt_s)}
        out.append({"target": target, "peer": peer, "warm": best_warm, "cold": best_cold,
                    "cold_loaded": best_loaded, "interleaved": ratio})
    return out


def scaling_study(Ns=(1000, 10000, 100000), quick: bool = False) -> list[dict]:
    """Build, solve and per-iteration time of the planar cantilever up to N = 10⁵."""
    scene = _cantilever()
    rows = []
    for N in (Ns[:2] if quick else Ns):
        clear_cache()
        t = time.perf_counter()
        first = solve(scene, N)
        cold = time.perf_counter() - t
        warm, res = _median(lambda: solve(scene, N), 3)
        comp = solve(scene, N, jit=True).stats.extra["compiled"]  # compile into the cache
        clear_cache()
        loaded = solve(scene, N, jit=True)
        rows.append({"N": N, "build_seconds": first.stats.build_seconds, "cold_seconds": cold,
                     "compile_seconds": comp["build_seconds"] if comp["origin"] == "compiled" else None,
                     "build_loaded_seconds": loaded.stats.build_seconds,
                     "solve_seconds": res.stats.solve_seconds, "warm_total_seconds": warm,
                     "iterations": res.stats.iterations,
                     "per_iteration_ms": 1e3 * res.stats.solve_seconds / max(res.stats.iterations, 1),
                     "error": float(np.linalg.norm(res.tip[:2] - TIP)),
                     "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024})
    return rows


def helix_study(repeat: int = 5, quick: bool = False) -> list[dict]:
    """The 3D twisted case against the peer a user would write: the named ``helix``
    (framed model, both ends clamped) by rodopt, plain and Richardson, and by
    ``solve_bvp`` on the Kirchhoff equations (``peers.kirchhoff_solve_bvp``); warm
    times, shape error and the error of the clamp force against the closed form."""
    from rodopt.problems.registry import load_problem
    prob = load_problem("helix")
    ref, rod = prob.reference, prob.scene.rod
    n_ref = -np.asarray(ref.reactions["start"]["force"])  # internal force n(0)
    rows = []
    cases = [("rodopt framed", {}, N) for N in (50, 100, 200, 400)] + \
            [("rodopt framed, Richardson N,2N,4N", {"richardson": 3}, N) for N in (8, 16, 32, 64)]
    for label, opts, N in (cases[::2] if quick else cases):
        prob.solve(N, **opts)  # build
        sec, res = _median(lambda: prob.solve(N, **opts), repeat)
        c = prob.compare(res)
        rows.append({"label": label, "N": N, "seconds": sec, "iterations": res.stats.iterations,
                     "status": res.status, "shape_error": c.shape_error,
                     "force_error": c.reaction_errors["start.force"]})
    for tol in ((1e-4, 1e-6) if quick else (1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8)):
        peers.kirchhoff_solve_bvp(ref, rod.bending, rod.twisting, rod.length, tol)  # warm-up
        sec, out = _median(lambda: peers.kirchhoff_solve_bvp(ref, rod.bending, rod.twisting,
                                                              rod.length, tol), repeat)
        rows.append({"label": "scipy solve_bvp, Kirchhoff equations", "N": None, "tol": tol,
                     "seconds": sec, "iterations": None,
                     "status": "converged" if out["success"] else "failed",
                     "shape_error": float(np.max(np.linalg.norm(out["positions"] - ref.shape(out["s"]), axis=1))),
                     "force_error": float(np.linalg.norm(out["force"] - n_ref))})
    return rows


#: variants timed on every named problem: (solve options, N sweep)
PROBLEM_VARIANTS = {
    "equal/node": ({}, (25, 50, 100, 200, 400)),
    "Richardson N,2N": ({"richardson": 2}, (12, 25, 50, 100)),
    "Bergou tan²": ({"variant": "tan"}, (25, 50, 100, 200)),
}


def problems_study(quick: bool = False) -> list[dict]:
    """Per named problem and variant: build, solve, iterations and errors over N, and
    the fitted orders."""
    from rodopt.problems.convergence import fitted_order
    from rodopt.problems.files import problem_names
    from rodopt.problems.registry import load_problem
    out = []
    for name in problem_names():
        prob = load_problem(name)
        entry = {"problem": name, "description": prob.description, "variants": []}
        for label, (opts, Ns) in PROBLEM_VARIANTS.items():
            rows, note = [], None
            for N in (Ns[:3] if quick else Ns):
                clear_cache()
                try:
                    first = prob.solve(N, **opts)
                except ValueError as exc:  # e.g. Richardson on a ring
                    note = str(exc)
                    break
                warm, res = _median(lambda: prob.solve(N, **opts), 3)
                c = prob.compare(res) if res.success else None
                rows.append({"N": N, "build_seconds": first.stats.build_seconds,
                             "solve_seconds": res.stats.solve_seconds, "iterations": res.stats.iterations,
                             "status": res.status, "model": res.stats.model,
                             "energy_error": c.energy_error if c else math.nan,
                             "shape_error": c.shape_error if c else math.nan})
            Nl = [r["N"] for r in rows]
            entry["variants"].append({
                "label": label, "rows": rows, "note": note,
                "order_energy": fitted_order(Nl, [r["energy_error"] for r in rows]) if len(rows) > 1 else None,
                "order_shape": fitted_order(Nl, [r["shape_error"] for r in rows]) if len(rows) > 1 else None})
        out.append(entry)
    return out


def check_output_dir(out: Path, what: str = "out") -> None:
    """Make sure results can be written into ``out`` before anything is computed.

    Creates the directory (and its parents) if missing, then creates and deletes a
    temporary file in it.  A full disk is not always caught this way (an empty file
    needs no data blocks); ``write_results`` reports that when it happens.

    Parameters
    ----------
    out : Path
        The output folder.
    what : str
        How the folder is named in the message (``"--out"`` on the command line).

    Raises
    ------
    ValueError
        ``out`` is a file, cannot be created, or is not writable; the message names it.
    """
    if out.exists() and not out.is_dir():
        raise ValueError(f"{what} {str(out)!r}: not a directory (a file of that name exists)")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ValueError(f"{what} {str(out)!r}: cannot create the directory: {exc.strerror or exc}") from None
    try:
        fd, probe = tempfile.mkstemp(dir=out, prefix=".rodopt-write-test-")
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise ValueError(f"{what} {str(out)!r}: cannot write into the directory: {exc.strerror or exc}") from None


@contextlib.contextmanager
def _writing(path: Path) -> Iterator[None]:
    """Turn an ``OSError`` (full disk, permissions ...) into a ``ValueError`` naming ``path``."""
    try:
        yield
    except OSError as exc:
        raise ValueError(f"cannot write {str(path)!r}: {exc.strerror or exc}") from exc


#: TEMPORARY: the environment variable through which ``rodopt.nlp.compiled.cache_dir``
#: finds the compiled-NLP cache; see ``_compiled_cache_at``
_CACHE_ENV = "RODOPT_CACHE"


@contextlib.contextmanager
def _compiled_cache_at(path: Path) -> Iterator[None]:
    """Point the compiled-NLP cache at ``path`` for the ``with`` block, then restore
    ``$RODOPT_CACHE`` exactly (also when the block raises) and drop the NLPs cached in
    memory (those loaded from ``path``).

    TEMPORARY: ``rodopt.nlp.compiled.cache_dir()`` reads only the environment, so the
    study has to override it for the duration of its run.  Once the compiled cache takes
    its directory explicitly (``solve(..., cache_dir=...)`` down to
    ``compiled.cache_dir(override)``), this override goes and ``measure`` passes the
    directory instead.
    """
    saved = os.environ.get(_CACHE_ENV)
    clear_cache()
    os.environ[_CACHE_ENV] = str(path)
    try:
        yield
    finally:
        if saved is None:
            os.environ.pop(_CACHE_ENV, None)
        else:
            os.environ[_CACHE_ENV] = saved
        clear_cache()


def measure(quick: bool = False, repeat: int = 7, progress: bool = False,
            cache_dir: Optional[Path] = None) -> dict:
    """Run every timing of the study (the slow part of ``run``; writes nothing).

    Parameters
    ----------
    quick : bool
        Fewer N per variant (a smoke run).
    repeat : int
        Repetitions per timing of the cantilever variants (medians).
    progress : bool
        A tqdm bar of the steps on stderr (as ``rodopt.sweep`` draws; the command line's
        default).  Default: nothing printed.
    cache_dir : Path, optional
        The compiled-NLP cache of the ``jit=True`` rows.  Default: a fresh temporary
        directory, so that their compiles are timed.

    Returns
    -------
    dict
        ``machine``, ``cantilever``, ``scaling``, ``helix``, ``problems``, ``targets``.
    """
    steps = [("cantilever", "cantilever variants and peers", lambda: cantilever_study(repeat, quick)),
             ("scaling", "scaling to N = 10⁵", lambda: scaling_study(quick=quick)),
             ("helix", "3D helix against solve_bvp on the Kirchhoff equations",
              lambda: helix_study(quick=quick)),
             ("problems", "named problems", lambda: problems_study(quick=quick))]
    data = {"machine": machine_info()}
    bar = progress_bar(progress, len(steps), "study", unit="step")
    with contextlib.ExitStack() as stack:
        if cache_dir is None:  # an empty compiled-NLP cache: compiles are timed
            cache_dir = Path(stack.enter_context(tempfile.TemporaryDirectory()))
        stack.enter_context(_compiled_cache_at(cache_dir))
        if bar is not None:
            stack.callback(bar.close)
        for key, name, fn in steps:
            if bar is not None:
                bar.set_postfix_str(name)
            data[key] = fn()
            if bar is not None:
                bar.update(1)
        data["targets"] = target_table(data["cantilever"])
    return data


#: written by ``benchmarks/peer_pyelastica.py --out DIR/peer-pyelastica.json``
PYELASTICA_FILE = "peer-pyelastica.json"


def read_pyelastica(out: Path) -> Optional[list]:
    """The PyElastica records in ``out/peer-pyelastica.json``, or None if there is none.

    Raises
    ------
    ValueError
        The file exists but cannot be read or is not JSON; the message names it.
    """
    path = out / PYELASTICA_FILE
    if not path.exists():
        return None
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise ValueError(f"cannot read {str(path)!r}: {getattr(exc, 'strerror', None) or exc}") from None


def write_results(out: Path, data: dict, quick: bool = False, progress: bool = False) -> None:
    """Write ``speed-vs-error.md|json|png`` of ``data`` into ``out`` and, unless ``quick``,
    the reports of ``rodopt.report.reports`` (which solve again).

    Raises
    ------
    ValueError
        A file could not be written (full disk, permissions ...); the message names it.
    """
    from .plotting import plot_speed_vs_error
    md, js, png = (out / f"speed-vs-error.{ext}" for ext in ("md", "json", "png"))
    with _writing(md):
        atomic_write_text(md, render(data))
    with _writing(js):
        atomic_write_text(js, json.dumps(data, indent=1, default=str))
    rows = [{"label": r["label"], "seconds": r["seconds"], "error": r["error"]}
            for r in data["cantilever"] if r["status"] == "converged"]
    if isinstance(data.get("pyelastica"), list):
        rows += [{"label": "PyElastica", "seconds": r["seconds"], "error": r["tip_error"]}
                 for r in data["pyelastica"]]
    with _writing(png):
        plot_speed_vs_error(rows, png)
    if not quick:
        from .reports import convergence_report, shape_figures, stability_report
        reports = (("shape figures", shape_figures), ("convergence report", convergence_report),
                   ("stability report", stability_report))
        bar = progress_bar(progress, len(reports), "reports", unit="report")
        try:
            for name, fn in reports:
                if bar is not None:
                    bar.set_postfix_str(name)
                with _writing(out):
                    fn(out)
                if bar is not None:
                    bar.update(1)
        finally:
            if bar is not None:
                bar.close()


def run(out: Path, quick: bool = False, repeat: int = 7, progress: bool = False,
        cache_dir: Optional[Path] = None) -> dict:
    """Run the whole study and write the report, JSON and plot into ``out``.

    ``out`` is checked for writability first (``check_output_dir``) and its
    ``peer-pyelastica.json``, if any, read, before the minutes of timing.

    Parameters
    ----------
    out : Path
        Output folder (created if missing).
    quick, repeat, progress, cache_dir
        As for ``measure``; ``quick`` also skips the reports.

    Returns
    -------
    dict
        The data written to ``speed-vs-error.json``.

    Raises
    ------
    ValueError
        ``out`` is not a writable directory, or writing a result failed; the message
        names the path.
    """
    out = Path(out)
    check_output_dir(out)
    pyelastica = read_pyelastica(out)
    data = measure(quick=quick, repeat=repeat, progress=progress, cache_dir=cache_dir)
    data["pyelastica"] = pyelastica
    write_results(out, data, quick=quick, progress=progress)
    return data
