"""A sweep's grid: its points in order, the lines they are walked along (warm starts from
neighbour to neighbour), and the chunks of lines sent to the workers."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

from .chunks import COMPONENTS
from .table import BODY, HEAD, TAIL

#: default chunk sizes stay within these bounds (see ``default_chunk_size``) ... (the
#: upper one was 250: on 10 000 planar points it bound the optimum ≈ 600 of two local
#: workers, whose two cold first points a chunk then cost 10–20 % of the sweep)
CHUNK_BOUNDS = (4, 1000)
#: ... and below this many seconds of work; with batching, at least this many batches
CHUNK_SECONDS = 30.0
CHUNK_BATCHES = 4
#: in this process (no task overhead) a chunk is about this many seconds of work, so
#: that each chunk's cold first points are a small share (250-point chunks of the planar
#: cantilever cost 6 % of a 1000-point sweep), and its checkpoint and the progress bar
#: still move that often ...
INLINE_CHUNK_SECONDS = 5.0
#: ... but at least this many points (where ``CHUNK_SECONDS`` allows): fewer cold
#: starts cutting a grid line, each of which may also land on another branch
INLINE_CHUNK_POINTS = 250
#: the tail of a sweep on workers, as a fraction of a chunk's time: chunks are equal and a
#: whole number per worker, so the last one ends with the spread of their times, not half
#: a chunk (the 1000-point planar cantilever on a kept pool of 2, one core's time over
#: the pool's in three runs: 1.49–1.73× at the 125-point chunks that a tail of 1/2 gave,
#: 1.66–1.70× at 250, 1.75–1.95× at 500; the 10 000-point sweep 1.73× at this tail's 715,
#: 1.79× at 500)
TAIL_FRACTION = 0.0625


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
    ``o`` seconds of overhead a task, a sweep takes about ``n t / W + (n / c) o / W + f c t``
    (the last: the tail, ``f = TAIL_FRACTION`` of a chunk), least at ``c = √(n o / (f W t))``; at
    most ``n / W`` (every worker gets work), ``CHUNK_SECONDS`` of work (an interrupt or a
    lost worker costs at most that) and ``CHUNK_BOUNDS``, then made equal in a number of
    chunks that is a multiple of ``W``.  With ``batch`` > 1 a chunk is
    also at least ``CHUNK_BATCHES`` batches (up to ``n / W``): its first two points are
    solved alone, the first from the default start, at several times a batched point's
    cost (the sweep counts that cost in ``o``).  In this process (``o = 0``) chunks only
    bound what an interrupt loses and how often the checkpoint and the progress move:
    about ``INLINE_CHUNK_SECONDS`` of work each (``t`` the probe's point, solved alone,
    so a batched sweep's chunks take less), but at least ``INLINE_CHUNK_POINTS`` (within
    ``CHUNK_SECONDS`` of work) and at most ``CHUNK_BOUNDS``' upper bound — except that a
    chunk always holds ``CHUNK_BATCHES`` batches where the points allow (batches of more
    than 250 points)."""
    lo, hi = CHUNK_BOUNDS
    t = max(point_seconds, 1e-4)
    share = -(-points // max(1, workers))
    if task_seconds > 0:
        c = min(math.sqrt(points * task_seconds / (TAIL_FRACTION * workers * t)), share, CHUNK_SECONDS / t, hi)
    else:
        c = min(share, hi, max(INLINE_CHUNK_SECONDS / t, min(INLINE_CHUNK_POINTS, CHUNK_SECONDS / t)))
    if batch > 1:
        c = max(c, min(CHUNK_BATCHES * batch, share))
    # a whole number of chunks per worker, of equal size: with 7 chunks for 2 workers one
    # worker solved 4 of them while the other waited (measured: 1.67× one core against
    # 1.96× with 4 chunks)
    m = max(1, -(-points // max(1, int(round(c)))))
    m = -(-m // max(1, workers)) * max(1, workers)
    c = -(-points // m)
    return int(max(lo, c))
