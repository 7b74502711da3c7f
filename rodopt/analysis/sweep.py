"""Parameter sweeps: one equilibrium per point of a grid of scene parameters, solved
along the grid's lines with warm starts, in chunks on an executor, every finished chunk
checkpointed to disk, returned as a table (a pandas ``DataFrame``, one row per point).

**Order and warm starts.**  A dict grid ``{"alpha": [...], "angle": [...]}`` is the
Cartesian product; its *lines* run along one parameter (``along``, default the first)
with the others fixed.  A chunk is a piece of a line, or several whole lines walked as a
snake (the next line backwards, so consecutive points stay neighbours).  Each point is
started from a secant predictor of the two points before it on its line (the exact NLP
variables extrapolated, as ``continuation`` does), else from the nearest converged point
of its chunk; if that solve fails it is retried from the nearest converged neighbour,
then from the default start.  The first point of a chunk starts from the default (or
``initial``), so splitting a line into chunks can land it on another branch where the
default start does: give ``chunk_size`` ≥ the line's length to keep whole lines.

**Nothing lost.**  With ``out``, the rows of each finished chunk are written atomically
(temporary file and ``os.replace``) to ``OUT.parts/``, next to a manifest of the sweep
(grid, N, options); the table itself (``.parquet`` or ``.csv``) is written when the
sweep ends.  Running the same sweep again with the same ``out`` resumes: finished points
are skipped, the points of chunks that never finished (a worker killed, an interrupt)
are solved.  A point that did not converge is a finished point: a row with its status.

**Modules.**  The grid, its lines and chunks are ``rodopt.analysis.grid``; the table, its
checkpoints and files ``rodopt.analysis.table`` (written by ``rodopt.atomic``, the
bottom layer every writer shares); a chunk's points are solved by
``rodopt.analysis.chunks``.  pandas, pyarrow and dask are imported when a sweep runs,
never by ``import rodopt``.
"""
from __future__ import annotations

import sys
import time
from collections import Counter, deque
from typing import Any, Callable, Optional

import numpy as np

from rodopt.batch import default_batch
from rodopt.solve import solve
from rodopt.validate import integer

from .chunks import ChunkTask, blas_limit, error_rows, is_problem, make_target, run_chunk, solve_target
from .grid import Grid, default_chunk_size, make_grid, plan_chunks
from .table import Checkpoints, check_out, describe, require, to_frame, write_table

#: ``predictor`` choices: extrapolate the last two points, or restart from the last one
PREDICTORS = ("secant", "previous")
#: the driver refuses the sweep as bad input if the scenes or solves of this many first
#: points are all refused (ValueError); otherwise refused points are rows (status error)
PROBE_POINTS = 25
#: solve options that do not change a result, left out of the manifest (resuming with
#: another value is allowed)
UNKEYED = ("verbose", "jit")


# ----------------------------------------------------------------------------- driver

def _batched_point_seconds(grid: Grid, make_scene, N: int, options: dict, stability: bool, predictor: str,
                           initial, batch: int, cold: float) -> float:
    """The seconds of a warm point in a batch, which size the chunks where a task costs
    something (``_probe``'s point is solved alone from the default start: several times
    a batched point, so chunks came out too small and a Dask sweep lost a fifth of its
    time to task overhead): the first line's first ``2 + batch`` points solved here as a
    chunk is (two alone, then one batch; this also builds the batch's NLP before local
    workers fork), the median of the batched points; ``cold`` if there are too few.
    The rows are not kept: the first chunk solves those points again, so that the line
    stays warm-started from its start (a chunk cut after them would start cold)."""
    line = grid.lines[0][:2 + batch] if grid.lines else ()
    if len(line) < 2 + batch:
        return cold
    probe = ChunkTask("probe", [(i, 0, grid.points[i]) for i in line], make_scene, N, options, stability, True,
                      predictor, initial, grid.names, grid.scales, batch)
    rows = [r for r in run_chunk(probe) if r["success"] and r["batch"] > 1]  # less their share of the build
    return float(np.median([r["seconds"] - r["build_seconds"] for r in rows])) if rows else cold


def _has_obstacles(res) -> bool:
    """Whether the scene of the result ``res`` has obstacles (contact rows)."""
    return bool(getattr(res.scene, "obstacles", ()))


def _probe(make_scene, grid: Grid, N: int, options: dict, initial, stability: bool) -> tuple:
    """Bad input is refused before the sweep starts (``ValueError``): the factory is
    called and a point solved here, in the driver (this also builds the NLP, which forked
    local workers then share).  A point whose scene or solve is refused is skipped (it
    becomes a row with status ``error``) unless the first ``PROBE_POINTS`` all are: then
    the input is bad (an unknown parameter, an option the solver refuses).  Returns the
    seconds of a point (the solve without the build, and the stability analysis), which
    sizes the chunks, the model it was solved in and whether its scene has obstacles
    (which set the default batch)."""
    import inspect
    if not callable(make_scene):
        raise ValueError(f"make_scene must be callable, got {type(make_scene).__name__}")
    first = None
    for params in grid.points[:PROBE_POINTS]:
        try:
            target = make_target(make_scene, params)
        except TypeError as exc:
            raise ValueError(f"make_scene(**{{{', '.join(map(repr, grid.names))}}}) failed: {exc}") from None
        except ValueError as exc:
            first = first or exc
            continue
        if not is_problem(target):
            try:
                inspect.signature(solve).bind(target, N, **options)
            except TypeError as exc:
                raise ValueError(f"solve options: {exc}") from None
        t0 = time.perf_counter()
        try:
            res = solve_target(target, N, options, initial)
        except ValueError as exc:
            first = first or exc
            continue
        if stability and res.success:
            with blas_limit():
                _ = res.stability  # builds the Hessian function too, before workers fork
            t1 = time.perf_counter()
            res.__dict__.pop("stability", None)
            with blas_limit():  # again, for the time of a point without the builds
                _ = res.stability
            return time.perf_counter() - t1 + res.stats.solve_seconds, res.stats.model, _has_obstacles(res)
        return (max(time.perf_counter() - t0 - res.stats.build_seconds, res.stats.solve_seconds), res.stats.model,
                _has_obstacles(res))
    shown = min(len(grid.points), PROBE_POINTS)
    raise ValueError(f"{first}" + (f" (and at each of the first {shown} points)" if shown > 1 else "")) from None


def sweep(make_scene: Callable[..., Any], grid, N: int = 100, *, out=None, workers: Optional[int] = None,
          scheduler=None, chunk_size: Optional[int] = None, along: Optional[str] = None,
          stability: bool = True, warm: bool = True, predictor: str = "secant", initial=None,
          resume: bool = True, progress=False, retries: int = 2, batch: Optional[int] = None,
          **solve_options):
    """Solve ``make_scene(**params)`` at every point of ``grid``; one table row per point.

    Parameters
    ----------
    make_scene : callable
        ``make_scene(**params) -> Scene`` (or ``Ring``, or a ``rodopt.Problem``, whose own
        [solve] options and start are then used).  Sent to the workers: a module-level
        function or a ``functools.partial`` of one (``workers=1`` takes anything; Dask
        pickles closures too, but its workers must import what the function uses).
    grid : dict or list of dict
        ``{"alpha": np.linspace(0, 10, 101), "angle": [-90, -120]}``: the Cartesian
        product, lines along ``along`` (default the first name); or a list of parameter
        dicts, walked in order.
    N : int
    out : str or path-like, optional
        ``.parquet`` or ``.csv``: the table, with checkpoints in ``OUT.parts/``; the same
        sweep run again resumes (see the module docstring).
    workers : int or LocalPool, optional
        Local processes (default: all cores; 1: in this process, no pickling), started for
        this sweep; or a ``rodopt.LocalPool``, whose processes are kept for the next
        sweeps (a fresh pool's workers each pay ≈ 0.1 s for their fork, see ``LocalPool``).
    scheduler : str or distributed.Client, optional
        Run on a Dask cluster instead: ``"tcp://host:8786"`` or a ``Client``.
    chunk_size : int, optional
        Points per task (default: ``default_chunk_size``, from the time of the first point
        and the runner's overhead per task: about 20 points for 1000 points of 4 ms on 2
        local processes, 50 on Dask).
    along : str, optional
        The parameter the lines run along.
    stability : bool
        Compute each point's stability verdict and smallest reduced eigenvalue.
    warm : bool
        Warm-start from the neighbours (False: every point from ``initial``).
    batch : int, optional
        Points of a line solved together in one IPOPT call (``rodopt.solve_many``), from
        the secant through the last two converged points (the quadratic through the last
        three where the line has them: a batch is predicted up to K points ahead); each
        is still checked on its own, and a point that fails in a batch is solved alone
        (secant, neighbour, default).  1: one point per call.  Default
        (``rodopt.batch.default_batch``): 32 for planar scenes, whose points are cheap
        enough that IPOPT's fixed cost per call dominates, 8 for 3D ones and for scenes
        with obstacles (a batch takes the iterations of its hardest point, and a contact
        set that changes costs several); a batch NLP of any size builds in milliseconds
        (the point's own functions, mapped).
    predictor : {"secant", "previous"}
        Start from the secant through the last two points of the line (for every
        Richardson level), or from the last point.
    initial : optional
        The default start of every point (see ``solve``); None: the default curve.
    resume : bool
        False discards the checkpoints of an earlier sweep to ``out`` (and replaces it).
    progress : bool or callable
        True: a tqdm bar on stderr; a callable gets ``(points done, points in all)``
        after each chunk.
    retries : int
        How often a chunk whose worker was lost (or that raised) is submitted again;
        after that its points are rows with status ``error``.
    **solve_options
        Passed to ``solve`` (``richardson``, ``jit``, ``tol``, ...).

    Returns
    -------
    pandas.DataFrame
        Columns: ``point``, ``line``, ``chunk``, the parameters, ``status``, ``success``,
        ``energy``, ``tip_x/y/z``, ``<support>_fx … _mz`` (force and moment of each
        support), ``stability``, ``smallest_eigenvalue``, ``iterations`` (of the solve
        kept), ``attempts``, ``start`` (secant / neighbour / default), ``warm_from`` (the
        point it started from, −1 if none), ``batch`` (points in the IPOPT call that
        solved it: 1 alone, 0 for none), ``ipopt_seconds`` (the IPOPT call kept, or the
        point's share of its batch's),
        ``build_seconds``, ``seconds`` (the point in all: scene, attempts, stability),
        ``N``, ``model``, ``worker`` (host:pid), ``message``.  Physical values are NaN
        where the point did not converge.  ``status`` is the solve's, or ``error`` (the
        scene or the solver raised), or ``self_passage`` (a self-contact point every
        start of which converged onto another branch: twist + writhe jumped from the
        neighbour's, the rod passed through itself; ``chunks.SELF_PASSAGE``).
        ``df.attrs``: ``complete`` (False if interrupted or stopped), ``stopped`` (why:
        ``"interrupted"``, or the runner's reason, e.g. a Dask cluster without workers;
        ``""`` if complete), ``message``, ``seconds``,
        ``runner``.  On ``KeyboardInterrupt`` the finished points are returned (and
        written), as ``continuation`` does.
    """
    require("pandas", "rodopt.sweep")
    from .executors import check_picklable, open_runner
    t0 = time.perf_counter()
    g = make_grid(grid, along)
    if isinstance(N, bool) or not isinstance(N, (int, np.integer)) or N < 1:
        raise ValueError(f"N must be an integer >= 1, got {N!r}")
    N = int(N)
    if predictor not in PREDICTORS:
        raise ValueError(f"predictor must be one of {', '.join(PREDICTORS)}, got {predictor!r}")
    if chunk_size is not None and (isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1):
        raise ValueError(f"chunk_size must be an integer >= 1, got {chunk_size!r}")
    if isinstance(retries, bool) or not isinstance(retries, int) or retries < 0:
        raise ValueError(f"retries must be an integer >= 0, got {retries!r}")
    if "initial" in solve_options:
        raise ValueError("initial is a keyword of sweep itself")
    if batch is not None:
        batch = integer("batch", batch, minimum=1)
    path, fmt = check_out(out) if out is not None else (None, None)
    runner = open_runner(workers, scheduler)  # a pool starts its processes at the first chunk
    complete, message, clean, stopped = False, "", False, "interrupted"
    try:
        check_picklable("make_scene", make_scene, runner.kind)
        check_picklable("initial", initial, runner.kind)
        point_seconds, model, contact = _probe(make_scene, g, N, solve_options, initial, stability)
        if batch is None:
            batch = default_batch(model, contact)
        manifest = {"grid": [[p[k] for k in g.names] for p in g.points], "names": list(g.names),
                    "along": g.along, "N": N,
                    "options": {k: v for k, v in solve_options.items() if k not in UNKEYED},
                    "make_scene": describe(make_scene), "stability": stability, "warm": warm,
                    "predictor": predictor, "initial": initial}
        store = Checkpoints(path, manifest, fresh=not resume) if path is not None else None
        done = store.load() if store is not None else {}
        remaining = [i for i in range(len(g.points)) if i not in done]
        overhead = runner.task_seconds
        if chunk_size is None and runner.task_seconds > 0 and batch > 1 and warm:
            cold = point_seconds
            point_seconds = _batched_point_seconds(g, make_scene, N, solve_options, stability, predictor, initial,
                                                   batch, cold)
            # a chunk's first two points are solved alone (from the default start, then
            # from it): a cost of each task like the executor's own
            overhead += 2.0 * max(0.0, cold - point_seconds)
        size = chunk_size or default_chunk_size(len(remaining), runner.workers, point_seconds, overhead, batch)
        # a chunk is named by its first point: unique across resumed runs too
        tasks = [ChunkTask(f"c{chunk[0]:06d}", [(i, _line_of(g, i), g.points[i]) for i in chunk], make_scene, N,
                           solve_options, stability, warm, predictor, initial, g.names, g.scales, batch)
                 for chunk in plan_chunks(g, remaining, size)]
        complete, message = _run(runner, tasks, store, done, len(g.points), progress, retries)
        stopped = message
        clean = True
    finally:
        if clean and complete:
            runner.close()
        else:  # interrupted, bad input, or an error of the driver: stop the workers now
            runner.abort()
            runner.close_client()
    df = to_frame(list(done.values()), g.names)
    ok = int(df["success"].sum()) if len(df) else 0
    counts = Counter(df["status"]) if len(df) else Counter()
    summary = f"{len(df)} of {len(g.points)} points: {ok} converged" + "".join(
        f", {n} {s}" for s, n in sorted(counts.items()) if s != "converged")
    if not complete and message != "interrupted":  # stopped by the runner: say so, and how to go on
        message = f"stopped: {message} (the finished chunks are kept" + (
            "; run the sweep again with the same out= to resume)" if path is not None else ")")
    df.attrs.update(complete=complete, stopped="" if complete else stopped or "interrupted",
                    message=(message + "; " if message else "") + summary,
                    seconds=time.perf_counter() - t0, runner=runner.description, points=len(g.points))
    if path is not None:
        write_table(df, path, fmt)
    return df


def _line_of(g: Grid, i: int) -> int:
    if g.along is None:
        return 0
    return i // len(g.lines[0])


def _run(runner, tasks: list, store, done: dict, total: int, progress, retries: int) -> tuple:
    """Submit the chunks (at most ``runner.window`` at once), record each as it finishes,
    resubmit those whose worker was lost.  Returns ``(complete, message)``."""
    bar = None
    if progress is True:
        tqdm = require("tqdm", "progress=True").tqdm
        bar = tqdm(total=total, initial=len(done), unit="pt", desc="sweep", file=sys.stderr, dynamic_ncols=True)
    import concurrent.futures as cf

    from .executors import POLL_SECONDS
    queue, inflight, failures = deque(tasks), {}, Counter()
    try:
        while queue or inflight:
            while queue and len(inflight) < runner.window:
                task = queue.popleft()
                fut, gen = runner.submit(run_chunk, task)
                inflight[fut] = (task, gen)
            finished, _ = cf.wait(list(inflight), timeout=POLL_SECONDS if runner.stall_reason else None,
                                  return_when=cf.FIRST_COMPLETED)
            if not finished:
                why = runner.stall_reason()
                if why:
                    return False, why
                continue
            ran = False  # whether a worker ran one of them (a lost worker's chunk says the opposite)
            for fut in finished:
                task, gen = inflight.pop(fut)
                try:
                    rows = fut.result()
                    ran = True
                except Exception as exc:  # noqa: BLE001 - a lost worker, a broken pool, a crash
                    lost = runner.lost(exc, gen)
                    ran = ran or not lost
                    failures[task.key] += 1
                    if failures[task.key] <= retries:
                        queue.appendleft(task)
                        continue
                    why = "worker lost" if lost else "task failed"
                    rows = error_rows(task, f"{why} {failures[task.key]} times running this chunk: "
                                             f"{type(exc).__name__}: {exc}")
                if store is not None:
                    store.write(rows)
                for r in rows:
                    done.setdefault(int(r["point"]), r)
                if bar is not None:
                    bar.update(len(rows))
                elif callable(progress):
                    progress(len(done), total)
            if ran and hasattr(runner.stall_reason, "progressed"):
                runner.stall_reason.progressed()
    except KeyboardInterrupt:
        return False, "interrupted"
    finally:
        if bar is not None:
            bar.close()
    return True, ""
