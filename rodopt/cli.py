"""Command line: ``rodopt list | solve | convergence | plot | export | study | sweep``.

Exit codes: 0 success, 1 a solve did not converge, 2 bad input (a one-line message on
stderr naming the file or option, never a traceback). ``plot`` and ``export`` still write
their file when the solve did not converge (the plot's title and the export's metadata
say so) and then exit with 1. ``list`` reports broken files of ``$RODOPT_PROBLEMS`` on
stderr and still exits with 0 (see ``LIST_HELP``).

The allowed values of the options come from where they are defined: length modes, clamp
forms and models from ``rodopt.nlp.structure``, bending variants from
``rodopt.discrete.energy``, export formats from ``rodopt.report.export``.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import textwrap
from typing import Optional

import numpy as np

from rodopt.batch import BATCH, BATCH_3D, BATCH_3D_JIT, BATCH_3D_LONG, LONG_3D
from rodopt.discrete.energy import VARIANTS
from rodopt.nlp.structure import CLAMP_FORMS, LENGTH_MODES, MODELS
from rodopt.report.export import FORMATS as EXPORT_FORMATS
from rodopt.report.figure import FORMATS as FIGURE_FORMATS
from rodopt.solve import SEEK_MODES

DEFAULT_PROBLEM = "cantilever-tip-load"

EXIT_CODES = ("exit codes: 0 success, 1 a solve did not converge, 2 bad input (a one-line "
              "message naming the file or option)")
LIST_HELP = ("Lists the problems of $RODOPT_PROBLEMS, problems/ and the installed copy. A file that "
             "does not load is reported on stderr (name, file and reason) and left out; the exit "
             "code is still 0 if the problems shipped with rodopt all load (a broken file of your "
             "own in $RODOPT_PROBLEMS does not hide the others), 2 if one of those is broken or "
             "nothing could be listed.")
REFERENCE_HELP = ("A problem's [reference] is checked against its scene before solving: another "
                  "rod length or stiffness, or other ends (e.g. euler_pinned on a cantilever), is "
                  "refused with exit 2; end positions or tangents that differ are only warned about "
                  "on stderr (a reference may be a start on another branch).")

EXAMPLES = {
    "list": "example:\n  rodopt list\n  rodopt list --json\n",
    "solve": ("examples:\n  rodopt solve                                  # default: cantilever-tip-load\n"
              "  rodopt solve euler-pinned --N 400 --set delta=0.5\n"
              "  rodopt solve cantilever-tip-load --set alpha=10 --json\n"
              "  rodopt solve path/to/my-problem.toml\n"
              "  rodopt solve cantilever-tip-load --N 20 --richardson 3   # N, 2N, 4N extrapolated\n"
              "  rodopt solve helix --jit              # compiled NLP, cached on disk for later runs\n"),
    "convergence": ("examples:\n  rodopt convergence cantilever-tip-load\n"
                    "  rodopt convergence euler-clamped --Ns 20,40,80,160 --json\n"
                    "  rodopt convergence heavy-cantilever --plot convergence.png\n"),
    "plot": ("examples:\n  rodopt plot                                   # cantilever-tip-load.png\n"
             "  rodopt plot euler-pinned --N 100 --set delta=0.5 --out strut.png\n"
             "  rodopt plot clamped-loop --out loop.svg --json\n"
             "  rodopt plot path/to/my-problem.toml --out mine.png\n"),
    "study": ("examples:\n  rodopt study                 # regenerate results/ (about 10 minutes)\n"
              "  rodopt study --quick --out /tmp/r   # a fast smoke run\n"
              "in a source checkout, the benchmark scripts write into results/ themselves:\n"
              "  python benchmarks/hard_cases.py\n"
              "  python benchmarks/peer_pyelastica.py --out results/peer-pyelastica.json  # read by study\n"),
    "sweep": ("examples:\n"
              "  rodopt sweep cantilever-tip-load --set alpha=0:10:101 --set angle=-90,-120 --out alpha.parquet\n"
              "  rodopt sweep euler-pinned --set delta=0.05:0.6:56 --N 100 --out strut.csv \\\n"
              "      --plot strut.png --y start_fx\n"
              "  rodopt sweep cantilever-tip-load --set alpha=0.5:10:40 --set angle=-180:0:37 --out map.csv \\\n"
              "      --map map.png\n"
              "  rodopt sweep cantilever-tip-load --set alpha=0:10:1001 --out a.parquet --scheduler tcp://host:8786\n"
              "the same command again resumes (finished points are kept in OUT.parts/); --fresh starts afresh\n"),
    "export": ("examples:\n  rodopt export cantilever-tip-load --out shape.csv\n"
               "  rodopt export euler-clamped --N 400 --out strut.vtp     # open in ParaView\n"
               "  rodopt export euler-pinned --set delta=0.5 --out strut.npz --json\n"),
}

#: the image formats the CLI writes (rodopt.report.plotting writes whatever matplotlib
#: does; the CLI offers the three that need nothing beyond matplotlib and are checked before
#: solving)

def _parse_sets(items: Optional[list]) -> dict:
    out = {}
    for item in items or []:
        if "=" not in item:
            raise ValueError(f"--set expects key=value, got {item!r}")
        k, v = item.split("=", 1)
        try:
            out[k.strip()] = float(v)
        except ValueError:
            raise ValueError(f"--set {k.strip()}: expected a number, got {v!r}") from None
    return out


def _solve_options(args) -> dict:
    opts = {}
    for k in ("length_mode", "variant", "clamp", "model", "richardson", "seek"):
        v = getattr(args, k, None)
        if v is not None:
            opts[k] = v
    for k in ("verbose", "jit"):
        if getattr(args, k, False):
            opts[k] = True
    return opts


def result_record(res, cmp=None) -> dict:
    """A JSON-friendly summary of a result (and its comparison with a reference)."""
    rec = {"status": res.status, "success": res.success, "message": res.message, "N": res.N,
           "energy": res.energy, "bending_energy": res.bending_energy,
           "twist_energy": res.twist_energy, "tip": res.tip.tolist(),
           "reactions": {k: {"force": v.force.tolist(), "moment": v.moment.tolist()}
                         for k, v in res.reactions.items()},
           "iterations": res.stats.iterations, "build_seconds": res.stats.build_seconds,
           "solve_seconds": res.stats.solve_seconds, "model": res.stats.model,
           "variables": res.stats.variables, "constraints": res.stats.constraints}
    for k in ("richardson", "compiled", "seek"):  # error estimates; compiled or loaded (jit); escapes
        if k in res.stats.extra:
            rec[k] = res.stats.extra[k]
    if res.contact is not None:
        rec["contact"] = {"total_force": res.contact.total.tolist(),
                          "nodes_in_contact": [int(j) for j in np.flatnonzero(res.contact.active.any(axis=0))]}
    if cmp is not None:
        rec["errors"] = cmp.as_dict()
    return rec


def cmd_list(args) -> int:
    from rodopt.problems.files import problem_files, user_problem_dir
    from rodopt.problems.registry import load_problem
    user = user_problem_dir()
    rows, broken_builtin = [], False
    for name, path in problem_files().items():
        try:
            rows.append((name, load_problem(str(path)).description))
        except ValueError as exc:
            mine = user is not None and path.resolve().parent == user.resolve()
            broken_builtin |= not mine
            print(f"rodopt: {'warning' if mine else 'error'}: problem {name!r} ({path}) does not "
                  f"load, not listed: {exc}", file=sys.stderr)
    if args.json:
        print(json.dumps([{"name": n, "description": d} for n, d in rows], indent=2))
    elif rows:
        w = max(len(n) for n, _ in rows)
        for n, d in rows:
            print(f"{n:<{w}}  {d}")
    if not rows:
        print("rodopt: error: no problems found (looked in: $RODOPT_PROBLEMS, problems/, "
              "rodopt/_problems)", file=sys.stderr)
        return 2
    return 2 if broken_builtin else 0


def _load(args):
    """The problem of ``args.name`` with the ``--set`` overrides, its reference (if any)
    computed and checked against the scene before anything is solved."""
    from rodopt.problems.registry import load_problem
    prob = load_problem(args.name, **_parse_sets(args.set))
    if prob.has_reference:
        for warning in prob.reference_warnings():  # ValueError for a mismatch
            print(f"rodopt: warning: {warning}", file=sys.stderr)
    return prob


def cmd_solve(args) -> int:
    prob = _load(args)
    res = prob.solve(args.N, **_solve_options(args))
    cmp = prob.compare(res) if prob.reference is not None and res.success else None
    if args.json:
        print(json.dumps({"problem": prob.name, **result_record(res, cmp)}, indent=2))
        return 0 if res.success else 1
    print(f"{prob.name}: {prob.description}")
    if prob.parameters:
        print("  parameters " + ", ".join(f"{k}={v:g}" for k, v in prob.parameters.items()))
    print(f"  status     {res.status} — {res.message}")
    print(f"  energy     {res.energy:.12g}  (bending {res.bending_energy:.6g}, twist {res.twist_energy:.6g})")
    print(f"  tip        ({res.tip[0]:.10f}, {res.tip[1]:.10f}, {res.tip[2]:.10f})")
    for name, r in res.reactions.items():
        print(f"  reaction   {name}: force {np.array2string(r.force, precision=6)}, "
              f"moment {np.array2string(r.moment, precision=6)}")
    if res.contact is not None:
        n_on = int(res.contact.active.any(axis=0).sum())
        print(f"  contact    {n_on} node(s) in contact, total force "
              f"{np.array2string(res.contact.total, precision=6)}")
    if cmp is not None:
        print(f"  vs reference: energy {cmp.energy_error:.3e}, shape (max over nodes) "
              f"{cmp.shape_error:.3e}, tip {cmp.tip_error:.3e}")
        for k, v in cmp.reaction_errors.items():
            print(f"                reaction {k} {v:.3e}")
    st = res.stats
    print(f"  IPOPT      {st.iterations} iterations, build {st.build_seconds * 1e3:.1f} ms, "
          f"solve {st.solve_seconds * 1e3:.1f} ms")
    print(f"  model      {st.model} ({st.length_mode} edges, clamp {st.clamp}), "
          f"{st.variables} variables, {st.constraints} constraints, N = {res.N}")
    if "richardson" in st.extra:
        r = st.extra["richardson"]
        print(f"  Richardson levels N = {r['levels']}: estimated errors energy "
              f"{r['energy_error_estimate']:.2e}, nodes {r['position_error_estimate']:.2e}")
    if "compiled" in st.extra:
        c = st.extra["compiled"]
        print(f"  compiled   {c['origin']} in {c['build_seconds'] * 1e3:.1f} ms ({c['path']})")
    return 0 if res.success else 1


def _check_out(path: str, formats: tuple, what: str, force: Optional[bool] = None) -> str:
    """Validate an output path before any work is done: known suffix, existing directory;
    with ``force`` given (``export``), an existing file is refused unless ``force`` and it
    is writable (not read-only, and writable by the user)."""
    from pathlib import Path
    p = Path(path)
    fmt = p.suffix[1:].lower()
    if fmt not in formats:
        raise ValueError(f"{what} {path!r}: expected a file ending in "
                         + ", ".join(f".{f}" for f in formats))
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise ValueError(f"{what} {path!r}: directory {str(parent)!r} does not exist")
    if force is not None and (p.exists() or p.is_symlink()):
        if p.is_dir():
            raise ValueError(f"{what} {path!r} is a directory")
        if not force:
            raise ValueError(f"{what} {path!r} exists; give --force to replace it")
        read_only = not os.access(p, os.W_OK) or (p.stat().st_mode & 0o222) == 0
        if read_only:
            raise ValueError(f"{what} {path!r} is read-only; not replaced even with --force "
                             "(make it writable or remove it first)")
    return fmt


def _write(fn, path: str, *args) -> None:
    try:
        fn(*args, path)
    except OSError as exc:
        raise ValueError(f"cannot write {path!r}: {exc.strerror or exc}") from None


def cmd_plot(args) -> int:
    from rodopt.report.plotting import plot_result
    out = args.out
    prob = _load(args)
    if out is None:
        out = f"{prob.name}.png"
    _check_out(out, FIGURE_FORMATS, "--out")
    if args.frames_every is not None and args.frames_every < 0:
        raise ValueError(f"--frames-every must be >= 0, got {args.frames_every}")
    res = prob.solve(args.N, **_solve_options(args))
    # the Problem itself: its name goes in the title, its reference (if any) is drawn
    _write(lambda r, path: plot_result(r, prob, path, frames_every=args.frames_every), out, res)
    return _report_written(args, prob, res, {"plot": out}, f"wrote {out}", "")


def cmd_export(args) -> int:
    from rodopt.report import export
    fmt = _check_out(args.out, EXPORT_FORMATS, "--out", force=args.force)
    prob = _load(args)
    res = prob.solve(args.N, **_solve_options(args))
    _write(export.write, args.out, res)
    return _report_written(args, prob, res, {"export": args.out, "format": fmt},
                           f"wrote {args.out} ({res.N + 1} nodes)",
                           "\n  (the file holds the unconverged point)")


def _report_written(args, prob, res, fields: dict, wrote: str, unconverged_note: str) -> int:
    """Output of the commands that solve and then write a file (plot, export)."""
    if args.json:
        cmp = prob.compare(res) if prob.reference is not None and res.success else None
        print(json.dumps({"problem": prob.name, **fields, **result_record(res, cmp)}, indent=2))
    else:
        print(f"{prob.name}: {res.status}, energy {res.energy:.12g}, N = {res.N}")
        if not res.success:
            print(f"  {res.message}{unconverged_note}")
        print(wrote)
    return 0 if res.success else 1


def cmd_convergence(args) -> int:
    from rodopt.problems.convergence import check_Ns, convergence_table
    if args.plot:
        _check_out(args.plot, FIGURE_FORMATS, "--plot")
    try:
        Ns = [int(n) for n in args.Ns.split(",")] if args.Ns else None
    except ValueError:
        raise ValueError(f"--Ns expects comma-separated integers, got {args.Ns!r}") from None
    if Ns is not None:
        Ns = check_Ns(Ns, "--Ns")
    prob = _load(args)
    if not prob.has_reference:
        raise ValueError(f"{prob.path.name}: no [reference]: convergence needs a continuum reference")
    table = convergence_table(prob, Ns, progress=not args.json, **_solve_options(args))
    if args.json:
        print(json.dumps(table.as_dict(), indent=2))
    else:
        print(table.render())
    if args.plot:
        from rodopt.report.plotting import plot_convergence
        _write(plot_convergence, args.plot, table)
        if not args.json:
            print(f"wrote {args.plot}")
    return 0 if table.all_success else 1


def cmd_study(args) -> int:
    from pathlib import Path

    from rodopt.report.study import check_output_dir, run
    if args.repeat < 1:
        raise ValueError(f"--repeat must be >= 1, got {args.repeat}")
    out = Path(args.out)
    check_output_dir(out, "--out")  # before minutes of timing: a file, read-only, ... -> exit 2
    # a failed write: ValueError naming the file
    run(out, quick=args.quick, repeat=args.repeat, progress=not args.no_progress)
    print(f"wrote {args.out}/speed-vs-error.md"
          + ("" if args.quick else f", {args.out}/convergence.md, {args.out}/stability.md"))
    return 0


SWEEP_HELP = ("Solves the problem at every point of the grid given by --set: NAME=START:STOP:COUNT (COUNT "
              "values from START to STOP), NAME=V1,V2,... (a list) or NAME=V (a fixed value); several swept "
              "parameters make the Cartesian product. Points are solved along the lines of the first parameter, "
              "each warm-started from its neighbour, in chunks on local processes (--workers, default all "
              "cores) or on a Dask cluster (--scheduler). Each finished chunk is written to OUT.parts/ at once; "
              "the same command again resumes (finished points skipped), --fresh starts afresh.",
              "The table (.parquet or .csv) has a row per point: parameters, status, energy, tip, reactions, "
              "stability verdict and smallest eigenvalue, iterations, times, the point it was started from.",
              "Exit codes: 0 every point converged, 1 the sweep completed but some points did not (their rows "
              "say why) or it stopped unfinished (a Dask cluster with no worker for 60 s; finished points "
              "kept: run again to resume), 2 bad input, 130 interrupted (finished points kept).")
SWEEP_FORMATS = ("parquet", "csv")
#: columns --y accepts before the sweep has run (reaction columns are SUPPORT_fx ... _mz)
SWEEP_COLUMNS = ("energy", "tip_x", "tip_y", "tip_z", "smallest_eigenvalue", "iterations", "attempts",
                 "ipopt_seconds", "build_seconds", "seconds")


def _parse_grid(items: Optional[list]) -> tuple:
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
    grid, fixed = _parse_grid(args.set)
    if not grid:
        raise ValueError("sweep: give at least one swept parameter, --set NAME=START:STOP:COUNT or "
                         "--set NAME=V1,V2,... (two or more values)")
    _check_out(args.out, SWEEP_FORMATS, "--out")
    for opt, path in (("--plot", args.plot), ("--map", args.map)):
        if path:
            _check_out(path, FIGURE_FORMATS, opt)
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
                           progress=not args.json, batch=args.batch, **_solve_options(args))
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
        _write(lambda t, path: plot_sweep(t, x, args.y, path, title=f"{prob.name}: {args.y} against {x}"),
               args.plot, table)
        written.append(args.plot)
    if args.map:
        from rodopt.report.sweep_plot import plot_sweep_map
        a, b = (x, *[k for k in grid if k != x])
        _write(lambda t, path: plot_sweep_map(t, a, b, path, title=f"{prob.name}: stability over {a} and {b}"),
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


def _para(*texts: str) -> str:
    """Paragraphs for a (raw) description, wrapped to the terminal's usual width."""
    return "\n\n".join(textwrap.fill(t, 79) for t in texts)


def _problem_arguments(p: argparse.ArgumentParser) -> None:
    """The optional problem name (default: the built-in problem) and ``--N``."""
    p.add_argument("name", nargs="?", default=DEFAULT_PROBLEM,
                   help=f"problem name or .toml path (default {DEFAULT_PROBLEM})")
    p.add_argument("--N", type=int, default=None, help="number of edges (default: the problem's)")


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="override a problem parameter (repeatable)")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.add_argument("--verbose", action="store_true", help="show IPOPT's log")
    p.add_argument("--length-mode", dest="length_mode", choices=LENGTH_MODES,
                   help="edge lengths (default: the file's [solve] value, else equal)")
    p.add_argument("--variant", choices=VARIANTS, help="bending term (paper and default: sin)")
    p.add_argument("--clamp", choices=CLAMP_FORMS, help="form of all clamps (default: each clamp's, node)")
    p.add_argument("--model", choices=MODELS,
                   help="NLP variables (default: the simplest that fits the scene)")
    p.add_argument("--richardson", type=int, choices=(2, 3),
                   help="also solve at 2N (3: and 4N) in one IPOPT call and extrapolate")
    p.add_argument("--jit", action="store_true",
                   help="use the NLP compiled to C, cached on disk (compiles once per structure)")
    p.add_argument("--seek", choices=SEEK_MODES,
                   help="stable: if the equilibrium found is unstable, step along its negative mode "
                        "and solve again until it is stable")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="rodopt", description="Equilibria of elastic Kirchhoff rods "
                                "from the discrete energy of Dondl, Hounkpe & Jesenko, by IPOPT.",
                                epilog=EXIT_CODES)
    sub = p.add_subparsers(dest="command")
    fmt = argparse.RawDescriptionHelpFormatter
    s = sub.add_parser("list", help="list the named problems", description=_para(LIST_HELP),
                       epilog=EXAMPLES["list"], formatter_class=fmt)
    s.add_argument("--json", action="store_true", help="machine-readable output")
    s.set_defaults(func=cmd_list)
    s = sub.add_parser("solve", help="solve a named problem and compare with its reference",
                       description=_para(REFERENCE_HELP, EXIT_CODES + "."),
                       epilog=EXAMPLES["solve"], formatter_class=fmt)
    _problem_arguments(s)
    _common(s)
    s.set_defaults(func=cmd_solve)
    s = sub.add_parser("convergence", help="errors against the reference over a sequence of N",
                       description=_para(REFERENCE_HELP), epilog=EXAMPLES["convergence"], formatter_class=fmt)
    s.add_argument("name", help="problem name or .toml path")
    s.add_argument("--Ns", help="comma-separated N values, at least 2, strictly increasing "
                   "(default 25,50,100,200,400)")
    s.add_argument("--plot", metavar="PNG", help="also write a log-log plot")
    _common(s)
    s.set_defaults(func=cmd_convergence)
    s = sub.add_parser("plot", help="solve a named problem and plot it over its reference",
                       description=_para(REFERENCE_HELP), epilog=EXAMPLES["plot"], formatter_class=fmt)
    _problem_arguments(s)
    s.add_argument("--out", metavar="FILE", help="image to write, "
                   + "/".join(f".{f}" for f in FIGURE_FORMATS)
                   + " (default NAME.png in the current directory; an existing file is replaced)")
    s.add_argument("--frames-every", dest="frames_every", type=int, metavar="K",
                   help="draw the material frame at every K-th edge (default: ~12 frames; 0: none)")
    _common(s)
    s.set_defaults(func=cmd_plot)
    s = sub.add_parser("export", help="solve a named problem and write the shape to "
                       + "/".join(f".{f}" for f in EXPORT_FORMATS),
                       description=_para("An existing --out file is not replaced unless --force is "
                                         "given, and a read-only one not even then (exit 2, before "
                                         "solving).", REFERENCE_HELP),
                       epilog=EXAMPLES["export"], formatter_class=fmt)
    _problem_arguments(s)
    s.add_argument("--out", metavar="FILE", required=True,
                   help="file to write, by its suffix: "
                   + ", ".join(f".{f}" for f in EXPORT_FORMATS) + " (csv: per node, npz: numpy, vtp: ParaView)")
    s.add_argument("--force", action="store_true",
                   help="replace an existing --out file (only if it is writable)")
    _common(s)
    s.set_defaults(func=cmd_export)
    s = sub.add_parser("study", help="regenerate results/: speed vs error, convergence, stability",
                       epilog=EXAMPLES["study"], formatter_class=fmt)
    s.add_argument("--out", default="results", help="output folder (default results)")
    s.add_argument("--quick", action="store_true", help="fewer N and no reports (smoke run)")
    s.add_argument("--repeat", type=int, default=7, help="repetitions per timing (median)")
    s.add_argument("--no-progress", dest="no_progress", action="store_true",
                   help="draw no progress bar on stderr (convergence and sweep draw none with --json)")
    s.set_defaults(func=cmd_study)
    s = sub.add_parser("sweep", help="solve a named problem over a grid of parameters, in parallel, resumable",
                       description=_para(*SWEEP_HELP), epilog=EXAMPLES["sweep"], formatter_class=fmt)
    _problem_arguments(s)
    s.add_argument("--out", metavar="FILE", required=True,
                   help="the table, .parquet or .csv (the same --out again resumes the sweep)")
    where = s.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, metavar="K", help="local processes (default: all cores; 1: this process)")
    where.add_argument("--scheduler", metavar="ADDR", help="a Dask scheduler, e.g. tcp://host:8786")
    s.add_argument("--chunk-size", dest="chunk_size", type=int, metavar="K",
                   help="points per task (default: from the time of the first point and the overhead of a task)")
    s.add_argument("--batch", type=int, metavar="K",
                   help=f"points of a line per IPOPT call (default {BATCH} for planar scenes, {BATCH_3D_JIT} for 3D "
                   f"ones with --jit, else {BATCH_3D}, or {BATCH_3D_LONG} from {LONG_3D} points per worker; "
                   "1: one point per call)")
    s.add_argument("--fresh", action="store_true", help="discard the checkpoints of an earlier sweep to --out")
    s.add_argument("--no-stability", dest="no_stability", action="store_true",
                   help="skip the stability verdicts (faster)")
    s.add_argument("--plot", metavar="FILE", help="also draw --y against the first swept parameter (--x), "
                   "stable solid, unstable dashed, failed points marked")
    s.add_argument("--map", metavar="FILE", help="also draw the stable/unstable/failed regions over the two "
                   "swept parameters")
    s.add_argument("--x", metavar="PARAM", help="the swept parameter on the x axis (default: the first)")
    s.add_argument("--y", metavar="COLUMN", default="energy", help="the column --plot draws (default energy)")
    _common(s)
    s.set_defaults(func=cmd_sweep)
    return p


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "command", None):
        parser.print_help()
        return 2
    try:
        return args.func(args)
    except ValueError as exc:
        print(f"rodopt: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("rodopt: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # output piped into e.g. `head`, which closed early: exit quietly with the
        # status of a process killed by SIGPIPE (128 + 13), as other command-line tools do;
        # stdout goes to devnull so that the interpreter's final flush stays quiet
        import os
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141


if __name__ == "__main__":
    sys.exit(main())
