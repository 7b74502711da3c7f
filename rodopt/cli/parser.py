"""The argument parser of every command and ``main``, which maps bad input to exit code 2."""
from __future__ import annotations

import argparse
import sys
import textwrap

from rodopt.batch import BATCH, BATCH_3D, BATCH_CONTACT
from rodopt.discrete.energy import VARIANTS
from rodopt.nlp.structure import CLAMP_FORMS, LENGTH_MODES, MODELS
from rodopt.report.export import FORMATS as EXPORT_FORMATS
from rodopt.report.figure import FORMATS as FIGURE_FORMATS
from rodopt.solve import SEEK_MODES

from .commands import cmd_convergence, cmd_export, cmd_list, cmd_plot, cmd_solve, cmd_study
from .common import DEFAULT_PROBLEM, EXIT_CODES
from .sweep import SWEEP_HELP, cmd_sweep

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
                   help=f"points of a line per IPOPT call (default {BATCH} for planar scenes, {BATCH_3D} for 3D "
                   f"ones, {BATCH_CONTACT} with obstacles; 1: one point per call)")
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
