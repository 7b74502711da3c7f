"""What the commands share: the default problem, the exit codes, the problem of the arguments
(with its reference checked), the solve options, a result as JSON, checked output paths."""
from __future__ import annotations

import json
import os
import sys
from typing import Optional

import numpy as np

DEFAULT_PROBLEM = "cantilever-tip-load"


EXIT_CODES = ("exit codes: 0 success, 1 a solve did not converge, 2 bad input (a one-line "
              "message naming the file or option)")


def parse_sets(items: Optional[list]) -> dict:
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


def solve_options(args) -> dict:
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


def load_problem_of(args):
    """The problem of ``args.name`` with the ``--set`` overrides, its reference (if any)
    computed and checked against the scene before anything is solved."""
    from rodopt.problems.registry import load_problem
    prob = load_problem(args.name, **parse_sets(args.set))
    if prob.has_reference:
        for warning in prob.reference_warnings():  # ValueError for a mismatch
            print(f"rodopt: warning: {warning}", file=sys.stderr)
    return prob


def check_out(path: str, formats: tuple, what: str, force: Optional[bool] = None) -> str:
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


def write_file(fn, path: str, *args) -> None:
    try:
        fn(*args, path)
    except OSError as exc:
        raise ValueError(f"cannot write {path!r}: {exc.strerror or exc}") from None


def report_written(args, prob, res, fields: dict, wrote: str, unconverged_note: str) -> int:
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
