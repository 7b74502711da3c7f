"""The commands ``list``, ``solve``, ``plot``, ``export``, ``convergence`` and ``study``."""
from __future__ import annotations

import json
import sys

import numpy as np

from rodopt.report.export import FORMATS as EXPORT_FORMATS
from rodopt.report.figure import FORMATS as FIGURE_FORMATS

from .common import check_out, load_problem_of, report_written, result_record, solve_options, write_file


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


def cmd_solve(args) -> int:
    prob = load_problem_of(args)
    res = prob.solve(args.N, **solve_options(args))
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


def cmd_plot(args) -> int:
    from rodopt.report.plotting import plot_result
    out = args.out
    prob = load_problem_of(args)
    if out is None:
        out = f"{prob.name}.png"
    check_out(out, FIGURE_FORMATS, "--out")
    if args.frames_every is not None and args.frames_every < 0:
        raise ValueError(f"--frames-every must be >= 0, got {args.frames_every}")
    res = prob.solve(args.N, **solve_options(args))
    # the Problem itself: its name goes in the title, its reference (if any) is drawn
    write_file(lambda r, path: plot_result(r, prob, path, frames_every=args.frames_every), out, res)
    return report_written(args, prob, res, {"plot": out}, f"wrote {out}", "")


def cmd_export(args) -> int:
    from rodopt.report import export
    fmt = check_out(args.out, EXPORT_FORMATS, "--out", force=args.force)
    prob = load_problem_of(args)
    res = prob.solve(args.N, **solve_options(args))
    write_file(export.write, args.out, res)
    return report_written(args, prob, res, {"export": args.out, "format": fmt},
                           f"wrote {args.out} ({res.N + 1} nodes)",
                           "\n  (the file holds the unconverged point)")


def cmd_convergence(args) -> int:
    from rodopt.problems.convergence import check_Ns, convergence_table
    if args.plot:
        check_out(args.plot, FIGURE_FORMATS, "--plot")
    try:
        Ns = [int(n) for n in args.Ns.split(",")] if args.Ns else None
    except ValueError:
        raise ValueError(f"--Ns expects comma-separated integers, got {args.Ns!r}") from None
    if Ns is not None:
        Ns = check_Ns(Ns, "--Ns")
    prob = load_problem_of(args)
    if not prob.has_reference:
        raise ValueError(f"{prob.path.name}: no [reference]: convergence needs a continuum reference")
    table = convergence_table(prob, Ns, progress=not args.json, **solve_options(args))
    if args.json:
        print(json.dumps(table.as_dict(), indent=2))
    else:
        print(table.render())
    if args.plot:
        from rodopt.report.plotting import plot_convergence
        write_file(plot_convergence, args.plot, table)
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
