"""Command line: ``rodopt solve`` (more commands arrive with the named problems)."""
from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from . import solve as _solve
from .scene import Clamp, Free, Rod, Scene

EPILOG_SOLVE = """example:
  rodopt solve --N 200 --alpha 2      # cantilever, tip load P = alpha·B/L² downwards
  rodopt solve --json
"""


def default_scene(alpha: float = 2.0) -> Scene:
    """The built-in default: a unit cantilever (L = B = 1) under a downward tip load α."""
    return Scene(Rod(length=1.0, bending=1.0, twisting=1.0),
                 start=Clamp(position=(0, 0, 0), tangent=(1, 0, 0), normal=(0, 0, 1)),
                 end=Free(force=(0.0, -alpha, 0.0)))


def _report(res) -> dict:
    return {"status": res.status, "success": res.success, "message": res.message,
            "N": res.N, "energy": res.energy, "bending_energy": res.bending_energy,
            "twist_energy": res.twist_energy, "tip": res.tip.tolist(),
            "reactions": {k: {"force": v.force.tolist(), "moment": v.moment.tolist()}
                          for k, v in res.reactions.items()},
            "iterations": res.stats.iterations, "build_seconds": res.stats.build_seconds,
            "solve_seconds": res.stats.solve_seconds, "model": res.stats.model,
            "variables": res.stats.variables, "constraints": res.stats.constraints}


def cmd_solve(args) -> int:
    res = _solve(default_scene(args.alpha), N=args.N, verbose=args.verbose)
    rep = _report(res)
    if args.json:
        print(json.dumps(rep, indent=2))
    else:
        print(f"cantilever, tip load alpha = {args.alpha:g}, N = {res.N}")
        print(f"  status     {res.status}: {res.message}")
        print(f"  energy     {res.energy:.12g}  (bending {res.bending_energy:.12g})")
        print(f"  tip        ({res.tip[0]:.12f}, {res.tip[1]:.12f})")
        print(f"  IPOPT      {res.stats.iterations} iterations, build {res.stats.build_seconds*1e3:.1f} ms, "
              f"solve {res.stats.solve_seconds*1e3:.1f} ms")
        print(f"  model      {res.stats.model}, {res.stats.variables} variables, "
              f"{res.stats.constraints} constraints")
    return 0 if res.success else 1


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="rodopt", description="Equilibria of elastic Kirchhoff rods.")
    sub = p.add_subparsers(dest="command")
    s = sub.add_parser("solve", help="solve the default cantilever", epilog=EPILOG_SOLVE,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    s.add_argument("--N", type=int, default=200, help="number of edges (default 200)")
    s.add_argument("--alpha", type=float, default=2.0, help="tip load PL²/B (default 2)")
    s.add_argument("--json", action="store_true", help="machine-readable output")
    s.add_argument("--verbose", action="store_true", help="show IPOPT's log")
    s.set_defaults(func=cmd_solve)
    return p


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "command", None):
        args = parser.parse_args(["solve"] + list(argv or sys.argv[1:]))
    try:
        return args.func(args)
    except ValueError as exc:
        print(f"rodopt: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
