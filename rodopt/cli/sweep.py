"""The ``sweep`` command: a grid from ``--set``, the sweep on local processes or a Dask cluster,
its table, figures and exit code."""
from __future__ import annotations

import json
import sys
from typing import Optional

import numpy as np

from rodopt.analysis.executors import WORKERLESS_SECONDS
from rodopt.report.figure import FORMATS as FIGURE_FORMATS

from .common import check_out, solve_options, write_file

SWEEP_HELP = ("Solves the problem at every point of the grid given by --set: NAME=START:STOP:COUNT (COUNT "
              "values from START to STOP), NAME=V1,V2,... (a list) or NAME=V (a fixed value); several swept "
              "parameters make the Cartesian product. Points are solved along the lines of the first parameter, "
              "each warm-started from its neighbour, in chunks on local processes (--workers, default all "
              "cores) or on a Dask cluster (--scheduler). Each finished chunk is written to OUT.parts/ at once; "
              "the same command again resumes (finished points skipped), --fresh starts afresh.",
              "The table (.parquet or .csv) has a row per point: parameters, status, energy, tip, reactions, "
              "stability verdict and smallest eigenvalue, iterations, times, the point it was started from.",
              "Exit codes: 0 every point converged, 1 the sweep completed but some points did not (their rows "
              "say why) or it stopped unfinished (a Dask cluster with no worker for "
              f"{WORKERLESS_SECONDS:g} s; finished points kept: run again to resume), 2 bad input, 130 "
              "interrupted (finished points kept).")


SWEEP_FORMATS = ("parquet", "csv")


#: columns --y accepts before the sweep has run (reaction columns are SUPPORT_fx ... _mz)
SWEEP_COLUMNS = ("energy", "tip_x", "tip_y", "tip_z", "smallest_eigenvalue", "iterations", "attempts",
                 "ipopt_seconds", "build_seconds", "seconds")


def parse_grid(items: Optional[list]) -> tuple:
    """``(grid, fixed)`` of the ``--set`` items of ``sweep``: swept values (two or more)
    and fixed overrides; ``ValueError`` naming the item."""
    grid, fixed = {}, {}
    for item in items or []:
        if "=" not in item:
            raise ValueError(f"--set expects NAME=VALUES, got {item!r}")
        k, v = (t.strip() for t in item.split("=", 1))
        if not k:
            raise ValueError(f"--set {item!r}: no parameter name before '='")
        if k in grid or k in fixed:
            raise ValueError(f"--set {k}: given twice")
        try:
            if ":" in v:
                parts = v.split(":")
                if len(parts) != 3:
                    raise ValueError("expected START:STOP:COUNT")
                a, b = float(parts[0]), float(parts[1])
                try:
                    n = int(parts[2])
                except ValueError:
                    raise ValueError(f"COUNT must be an integer >= 2, got {parts[2]!r}") from None
                if n < 2:
                    raise ValueError(f"COUNT must be an integer >= 2, got {n}")
                values = np.linspace(a, b, n).tolist()
            else:
                values = [float(x) for x in v.split(",")]
        except ValueError as exc:
            msg = str(exc)
            if msg.startswith("could not convert"):
                msg = "expected numbers: START:STOP:COUNT, V1,V2,... or V"
            raise ValueError(f"--set {k}={v}: {msg}") from None
        if not all(np.isfinite(values)):
            raise ValueError(f"--set {k}={v}: values must be finite")
        if len(values) == 1:
            fixed[k] = values[0]
        else:
            grid[k] = values
    return grid, fixed


def cmd_sweep(args) -> int:
    from collections import Counter

    from rodopt.problems.registry import load_problem
    grid, fixed = parse_grid(args.set)
    if not grid:
        raise ValueError("sweep: give at least one swept parameter, --set NAME=START:STOP:COUNT or "
                         "--set NAME=V1,V2,... (two or more values)")
    check_out(args.out, SWEEP_FORMATS, "--out")
    for opt, path in (("--plot", args.plot), ("--map", args.map)):
        if path:
            check_out(path, FIGURE_FORMATS, opt)
    for opt, v in (("--workers", args.workers), ("--chunk-size", args.chunk_size), ("--batch", args.batch)):
        if v is not None and v < 1:
            raise ValueError(f"{opt} must be >= 1, got {v}")
    if args.x is not None and args.x not in grid:
        raise ValueError(f"--x {args.x!r}: not a swept parameter (swept: {', '.join(grid)})")
    if args.map and len(grid) != 2:
        raise ValueError(f"--map needs exactly two swept parameters, got {len(grid)} ({', '.join(grid)})")
    if args.plot and args.y not in SWEEP_COLUMNS and args.y.rsplit("_", 1)[-1] not in (
            "fx", "fy", "fz", "mx", "my", "mz"):
        raise ValueError(f"--y {args.y!r}: expected one of {', '.join(SWEEP_COLUMNS)} or a reaction "
                         "column SUPPORT_fx ... SUPPORT_mz (e.g. start_fy)")
    prob = load_problem(args.name, **fixed)
    try:
        table = prob.sweep(grid, args.N, out=args.out, workers=args.workers, scheduler=args.scheduler,
                           chunk_size=args.chunk_size, stability=not args.no_stability, resume=not args.fresh,
                           progress=not args.json, batch=args.batch, **solve_options(args))
    except ImportError as exc:  # an optional dependency of sweeps is missing
        raise ValueError(str(exc)) from None
    attrs = table.attrs
    statuses = Counter(table["status"])
    verdicts = Counter(table.loc[table["success"], "stability"])
    ok = int(table["success"].sum())
    rate = len(table) / attrs["seconds"] if attrs["seconds"] > 0 else float("nan")
    written = [args.out]
    x = args.x or next(iter(grid))
    if args.plot:
        from rodopt.report.sweep_plot import plot_sweep
        if args.y not in table.columns:
            raise ValueError(f"--y {args.y!r}: not a column of the table (columns: {', '.join(table.columns)})")
        write_file(lambda t, path: plot_sweep(t, x, args.y, path, title=f"{prob.name}: {args.y} against {x}"),
               args.plot, table)
        written.append(args.plot)
    if args.map:
        from rodopt.report.sweep_plot import plot_sweep_map
        a, b = (x, *[k for k in grid if k != x])
        write_file(lambda t, path: plot_sweep_map(t, a, b, path, title=f"{prob.name}: stability over {a} and {b}"),
               args.map, table)
        written.append(args.map)
    if args.json:
        print(json.dumps({"problem": prob.name, "out": args.out, "complete": attrs["complete"],
                          "stopped": attrs.get("stopped", ""),
                          "points": attrs["points"], "finished": len(table), "converged": ok,
                          "statuses": dict(statuses), "stability": dict(verdicts),
                          "seconds": attrs["seconds"], "points_per_second": rate, "runner": attrs["runner"],
                          "written": written}, indent=2))
    else:
        axes = ", ".join(f"{k} {min(v):g}..{max(v):g} ({len(v)})" for k, v in grid.items())
        print(f"{prob.name}: {attrs['points']} points ({axes}) on {attrs['runner']} in "
              f"{attrs['seconds']:.1f} s ({rate:.0f} points/s)")
        print(f"  converged  {ok} of {len(table)}" + "".join(
            f", {s} {n}" for s, n in sorted(statuses.items()) if s != "converged"))
        if verdicts:
            print("  stability  " + ", ".join(f"{v} {n}" for v, n in sorted(verdicts.items())))
        print(f"  wrote      {', '.join(written)} (checkpoints in {args.out}.parts/)")
    if not attrs["complete"]:
        why = attrs.get("stopped") or "interrupted"
        print(f"rodopt: {'interrupted' if why == 'interrupted' else 'stopped: ' + why}: {len(table)} of "
              f"{attrs['points']} points kept in {args.out}; run the same command again to resume", file=sys.stderr)
        return 130 if why == "interrupted" else 1  # stopped (a cluster left without workers): not done
    return 0 if ok == len(table) else 1
