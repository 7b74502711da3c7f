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

**Layers.**  Checkpoints and the table are written by ``rodopt.atomic``, the bottom
layer every writer shares.  pandas, pyarrow and dask are imported when a sweep runs,
never by ``import rodopt``.
"""
from __future__ import annotations

import hashlib
import json
import math
import os
import sys
import time
from collections import Counter, deque
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Optional

import numpy as np

from rodopt.atomic import atomic_write_bytes
from rodopt.batch import default_batch
from rodopt.solve import solve
from rodopt.validate import integer

from .chunks import COMPONENTS, ChunkTask, blas_limit, error_rows, is_problem, make_target, run_chunk, solve_target

#: table formats, by the suffix of ``out``
FORMATS = ("parquet", "csv")
#: ``predictor`` choices: extrapolate the last two points, or restart from the last one
PREDICTORS = ("secant", "previous")
#: default chunk sizes stay within these bounds (see ``default_chunk_size``) ...
CHUNK_BOUNDS = (4, 250)
#: ... and below this many seconds of work; with batching, at least this many batches
CHUNK_SECONDS = 30.0
CHUNK_BATCHES = 4
#: the driver refuses the sweep as bad input if the scenes or solves of this many first
#: points are all refused (ValueError); otherwise refused points are rows (status error)
PROBE_POINTS = 25
#: the columns before the parameters and after them (reaction columns go between)
HEAD = ("point", "line", "chunk")
BODY = ("status", "success", "energy", "tip_x", "tip_y", "tip_z")
TAIL = ("stability", "smallest_eigenvalue", "iterations", "attempts", "start", "warm_from", "batch",
        "ipopt_seconds", "build_seconds", "seconds", "N", "model", "worker", "message")
MANIFEST = "manifest.json"
#: solve options that do not change a result, left out of the manifest (resuming with
#: another value is allowed)
UNKEYED = ("verbose", "jit")
EXTRA_HINT = "pip install 'rodopt[sweep]'"


def require(module: str, what: str):
    """Import an optional dependency of sweeps or say how to install it."""
    import importlib
    try:
        return importlib.import_module(module)
    except ImportError:
        raise ImportError(f"{what} needs {module}: {EXTRA_HINT}") from None


# --------------------------------------------------------------------------- the grid

@dataclass(frozen=True)
class Grid:
    """The points of a sweep in order.

    Attributes
    ----------
    names : tuple of str
        Parameter names (the table's parameter columns).
    points : tuple of dict
        ``name -> value`` of each point; a point's index is its position here.
    lines : tuple of tuple of int
        Point indices of each grid line, in the order a line is walked.
    along : str or None
        The parameter that varies along a line (None for a list of points).
    scales : dict
        ``name -> range`` of each numeric parameter (distances between points).
    """

    names: tuple
    points: tuple
    lines: tuple
    along: Optional[str]
    scales: dict


def _value(name: str, v):
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, bool) or isinstance(v, str):
        return v
    if isinstance(v, (int, float)):
        if not math.isfinite(v):
            raise ValueError(f"grid: {name}: values must be finite, got {v!r}")
        return v
    raise ValueError(f"grid: {name}: expected numbers (or strings), got {type(v).__name__} {v!r}")


def _values(name: str, vs) -> list:
    if isinstance(vs, (str, bytes)) or np.ndim(vs) == 0:
        return [_value(name, vs)]
    out = [_value(name, v) for v in np.asarray(vs, dtype=object).ravel()]
    if not out:
        raise ValueError(f"grid: {name}: no values")
    return out


def make_grid(grid, along: Optional[str] = None) -> Grid:
    """The ``Grid`` of a dict ``name -> values`` (Cartesian product, lines along
    ``along``, default the first name) or of a list of parameter dicts (one line, in
    the list's order).  ``ValueError`` naming the field for a malformed grid."""
    if isinstance(grid, dict):
        if not grid:
            raise ValueError("grid: no parameters")
        names = tuple(grid)
        for k in names:
            if not isinstance(k, str) or not k:
                raise ValueError(f"grid: parameter names must be non-empty strings, got {k!r}")
        axes = {k: _values(k, grid[k]) for k in names}
        along = names[0] if along is None else along
        if along not in axes:
            raise ValueError(f"along: {along!r} is not a parameter of the grid ({', '.join(names)})")
        others = [k for k in names if k != along]
        points, lines = [], []
        for combo in _product([axes[k] for k in others]):
            line = []
            for v in axes[along]:
                line.append(len(points))
                points.append({**dict(zip(others, combo)), along: v})
            lines.append(tuple(line))
        points = [{k: p[k] for k in names} for p in points]
    elif isinstance(grid, (list, tuple)):
        if along is not None:
            raise ValueError("along: only for a dict grid (a list of points is walked in its order)")
        if not grid:
            raise ValueError("grid: no points")
        if not all(isinstance(p, dict) for p in grid):
            raise ValueError("grid: a list grid must hold dicts of parameter values")
        names = tuple(grid[0])
        if not names:
            raise ValueError("grid[0]: no parameters")
        points = []
        for i, p in enumerate(grid):
            if tuple(p) != names and set(p) != set(names):
                raise ValueError(f"grid[{i}]: parameters {sorted(p)} differ from grid[0]'s {sorted(names)}")
            points.append({k: _value(f"grid[{i}].{k}", p[k]) for k in names})
        lines = [tuple(range(len(points)))]
    else:
        raise ValueError(f"grid: expected a dict name -> values or a list of dicts, got {type(grid).__name__}")
    for k in names:
        if k in HEAD + BODY + TAIL or any(k.endswith("_" + c) for c in COMPONENTS):
            raise ValueError(f"grid: parameter name {k!r} clashes with a column of the table")
    scales = {}
    for k in names:
        vals = [p[k] for p in points]
        if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in vals):
            span = max(vals) - min(vals)
            scales[k] = float(span) if span > 0 else 1.0
    return Grid(names, tuple(points), tuple(lines), along, scales)


def _product(axes):
    if not axes:
        yield ()
        return
    for v in axes[0]:
        for rest in _product(axes[1:]):
            yield (v, *rest)


def plan_chunks(grid: Grid, remaining, chunk_size: int) -> list:
    """The chunks (lists of point indices, in solving order) over the ``remaining``
    points: the lines cut where points are already done; whole lines grouped into
    snakes when ``chunk_size`` holds the longest, else each line split evenly."""
    remaining = set(remaining)
    segments = []  # (line, run of remaining points)
    for k, line in enumerate(grid.lines):
        run = []
        for i in line:
            if i in remaining:
                run.append(i)
            elif run:
                segments.append((k, run))
                run = []
        if run:
            segments.append((k, run))
    if not segments:
        return []
    chunks = []
    if chunk_size >= max(len(s) for _, s in segments):
        cur, flip, last = [], True, None
        for k, seg in segments:
            if cur and len(cur) + len(seg) > chunk_size:
                chunks.append(cur)
                cur, last = [], None
            if k != last:  # a new line: walk it the other way
                flip, last = (False if not cur else not flip), k
            cur.extend(reversed(seg) if flip else seg)
        chunks.append(cur)
    else:
        for _, seg in segments:
            m = -(-len(seg) // chunk_size)
            cuts = np.linspace(0, len(seg), m + 1).round().astype(int)
            chunks.extend(seg[a:b] for a, b in zip(cuts[:-1], cuts[1:]) if b > a)
    return chunks


def default_chunk_size(points: int, workers: int, point_seconds: float, task_seconds: float,
                       batch: int = 1) -> int:
    """Points per chunk.  With ``n`` points, ``W`` workers, ``t`` seconds a point and
    ``o`` seconds of overhead a task, a sweep takes about ``n t / W + (n / c) o / W + c t / 2``
    (the last: the tail, half a chunk on average), least at ``c = √(2 n o / (W t))``; at
    most ``n / W`` (every worker gets work), ``CHUNK_SECONDS`` of work (an interrupt or a
    lost worker costs at most that) and ``CHUNK_BOUNDS``, then made equal in a number of
    chunks that is a multiple of ``W``.  With ``batch`` > 1 a chunk is
    also at least ``CHUNK_BATCHES`` batches (up to ``n / W``): its first two points are
    solved alone, the first from the default start, at several times a batched point's
    cost (the sweep counts that cost in ``o``).  In this process (``o = 0``) chunks only
    bound what an interrupt loses."""
    lo, hi = CHUNK_BOUNDS
    t = max(point_seconds, 1e-4)
    share = -(-points // max(1, workers))
    c = math.sqrt(2.0 * points * task_seconds / (workers * t)) if task_seconds > 0 else hi
    c = min(c, share, CHUNK_SECONDS / t, hi)
    if batch > 1:
        c = max(c, min(CHUNK_BATCHES * batch, share))
    # a whole number of chunks per worker, of equal size: with 7 chunks for 2 workers one
    # worker solved 4 of them while the other waited (measured: 1.67× one core against
    # 1.96× with 4 chunks)
    m = max(1, -(-points // max(1, int(round(c)))))
    m = -(-m // max(1, workers)) * max(1, workers)
    c = -(-points // m)
    return int(max(lo, c))


# ------------------------------------------------------------------------- checkpoints

def describe(fn) -> str:
    """A stable description of a scene factory (for the manifest)."""
    import functools
    if isinstance(fn, functools.partial):
        args = ", ".join([describe(fn.func)] + [repr(a) for a in fn.args]
                         + [f"{k}={v!r}" for k, v in sorted(fn.keywords.items())])
        return f"partial({args})"
    mod, name = getattr(fn, "__module__", None), getattr(fn, "__qualname__", None)
    return f"{mod}.{name}" if mod and name else type(fn).__qualname__


def _jsonable(v):
    if isinstance(v, dict):
        return {str(k): _jsonable(x) for k, x in sorted(v.items())}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    if isinstance(v, (bool, int, float, str)) or v is None:
        return v
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, np.ndarray):
        return {"array": list(v.shape), "sha256": hashlib.sha256(np.ascontiguousarray(v).tobytes()).hexdigest()}
    if callable(v):
        return describe(v)
    return repr(v)


class Checkpoints:
    """The rows of finished chunks, one JSON file each, in ``OUT.parts/`` beside a
    manifest of the sweep; a different sweep with the same ``out`` is refused."""

    def __init__(self, out: Path, manifest: dict, fresh: bool) -> None:
        self.out, self.dir = out, out.with_name(out.name + ".parts")
        self.manifest = _jsonable(manifest)
        self.digest = hashlib.sha256(json.dumps(self.manifest, sort_keys=True).encode()).hexdigest()[:16]
        mf = self.dir / MANIFEST
        if self.dir.is_dir() and mf.is_file():
            if fresh:
                for f in self.dir.glob("chunk-*.json"):
                    f.unlink()
            else:
                try:
                    old = json.loads(mf.read_text())
                except (OSError, ValueError) as exc:
                    raise ValueError(f"out: cannot read {mf}: {exc}") from None
                if old.get("digest") != self.digest:
                    diff = sorted(k for k in set(old.get("sweep", {})) | set(self.manifest)
                                  if old.get("sweep", {}).get(k) != self.manifest.get(k))
                    raise ValueError(f"out: {out} holds the checkpoints of another sweep ({', '.join(diff)} "
                                     f"differ) in {self.dir}; use another out, or start afresh "
                                     "(resume=False, --fresh)")
        elif out.exists() and not fresh:
            raise ValueError(f"out: {out} exists and is not a sweep's output (no {self.dir.name}/); "
                             "remove it, or replace it (resume=False, --fresh)")
        self.dir.mkdir(exist_ok=True)
        atomic_write_bytes(mf, json.dumps({"digest": self.digest, "sweep": self.manifest}, indent=1).encode())

    def load(self) -> dict:
        """``point -> row`` of every finished point (the first copy of a point)."""
        done = {}
        for f in sorted(self.dir.glob("chunk-*.json")):
            try:
                data = json.loads(f.read_text())
            except (OSError, ValueError):
                continue  # cannot happen through atomic writes; its points are solved again
            if data.get("digest") != self.digest:
                continue
            for row in data["rows"]:
                done.setdefault(int(row["point"]), row)
        return done

    def write(self, rows: list) -> None:
        import uuid
        first = min(int(r["point"]) for r in rows)
        name = f"chunk-{first:08d}-{uuid.uuid4().hex[:8]}.json"
        atomic_write_bytes(self.dir / name, json.dumps({"digest": self.digest, "rows": rows}).encode())


# ------------------------------------------------------------------------------ table

def to_frame(rows: list, names: tuple):
    """The table of ``rows``, sorted by point, columns in a fixed order."""
    pd = require("pandas", "rodopt.sweep")
    rows = sorted(rows, key=lambda r: int(r["point"]))
    fixed = set(HEAD) | set(BODY) | set(TAIL) | set(names)
    supports = sorted({k.rsplit("_", 1)[0] for r in rows for k in r if k not in fixed},
                      key=lambda s: (s != "start", s != "end", s))
    reactions = [f"{s}_{c}" for s in supports for c in COMPONENTS]
    columns = list(HEAD) + list(names) + list(BODY) + reactions + list(TAIL)
    df = pd.DataFrame.from_records(rows, columns=columns) if rows else pd.DataFrame(columns=columns)
    if rows:
        df["success"] = df["success"].astype(bool)
        for k in ("point", "line", "iterations", "attempts", "warm_from", "N"):
            df[k] = df[k].astype("int64")
    return df


def write_table(df, out: Path, fmt: str) -> None:
    """Write the table atomically, as Parquet or CSV."""
    import io
    if fmt == "parquet":
        buf = io.BytesIO()
        df.to_parquet(buf, index=False)
        data = buf.getvalue()
    else:
        data = df.to_csv(index=False).encode()
    atomic_write_bytes(out, data)


def check_out(out) -> tuple:
    """``(Path, format)`` of an output path, checked before any work."""
    p = Path(os.fspath(out))
    fmt = p.suffix[1:].lower()
    if fmt not in FORMATS:
        raise ValueError(f"out {str(p)!r}: expected a file ending in " + " or ".join(f".{f}" for f in FORMATS))
    if not (p.parent if str(p.parent) else Path(".")).is_dir():
        raise ValueError(f"out {str(p)!r}: directory {str(p.parent)!r} does not exist")
    if p.is_dir():
        raise ValueError(f"out {str(p)!r} is a directory")
    if fmt == "parquet":
        require("pyarrow", f"out {str(p)!r} (Parquet)")
    return p, fmt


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


def _probe(make_scene, grid: Grid, N: int, options: dict, initial, stability: bool) -> float:
    """Bad input is refused before the sweep starts (``ValueError``): the factory is
    called and a point solved here, in the driver (this also builds the NLP, which forked
    local workers then share).  A point whose scene or solve is refused is skipped (it
    becomes a row with status ``error``) unless the first ``PROBE_POINTS`` all are: then
    the input is bad (an unknown parameter, an option the solver refuses).  Returns the
    seconds of a point (the solve without the build, and the stability analysis), which
    sizes the chunks, and the model it was solved in (which sets the default batch)."""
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
            return time.perf_counter() - t1 + res.stats.solve_seconds, res.stats.model
        return max(time.perf_counter() - t0 - res.stats.build_seconds, res.stats.solve_seconds), res.stats.model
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
        (``rodopt.batch.default_batch``): 16 for planar scenes, whose points are cheap
        enough that IPOPT's fixed cost per call dominates; for 3D ones 1, or 4 where each
        worker gets at least ``rodopt.batch.LONG_3D`` (4000) points (a 3D batch's NLP
        takes seconds to build, 1.1–1.8 s for 4 points of the 45° bend, against ≈ 0.8 ms
        saved a point; ``results/sweep-3d.md``).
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
        ``df.attrs``: ``complete`` (False if interrupted), ``message``, ``seconds``,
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
    complete, message, clean = False, "", False
    try:
        check_picklable("make_scene", make_scene, runner.kind)
        check_picklable("initial", initial, runner.kind)
        point_seconds, model = _probe(make_scene, g, N, solve_options, initial, stability)
        if batch is None:
            batch = default_batch(model, len(g.points) / runner.workers, bool(solve_options.get("jit")))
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
    df.attrs.update(complete=complete, message=(message + "; " if message else "") + summary,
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
    queue, inflight, failures = deque(tasks), {}, Counter()
    try:
        while queue or inflight:
            while queue and len(inflight) < runner.window:
                task = queue.popleft()
                fut, gen = runner.submit(run_chunk, task)
                inflight[fut] = (task, gen)
            finished, _ = cf.wait(list(inflight), return_when=cf.FIRST_COMPLETED)
            for fut in finished:
                task, gen = inflight.pop(fut)
                try:
                    rows = fut.result()
                except Exception as exc:  # noqa: BLE001 - a lost worker, a broken pool, a crash
                    lost = runner.lost(exc, gen)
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
    except KeyboardInterrupt:
        return False, "interrupted"
    finally:
        if bar is not None:
            bar.close()
    return True, ""
