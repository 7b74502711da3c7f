"""Command line: ``rodopt list | solve | convergence | plot | export | study``.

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
    from rodopt.problems.registry import load_problem, problem_files, user_problem_dir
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
    run(out, quick=args.quick, repeat=args.repeat)  # a failed write: ValueError naming the file
    print(f"wrote {args.out}/speed-vs-error.md"
          + ("" if args.quick else f", {args.out}/convergence.md, {args.out}/stability.md"))
    return 0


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
    s.set_defaults(func=cmd_study)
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
