"""A problem's ``[reference]``: the functions of ``rodopt.references`` a file may name (a
continuum solution from numbers only), their checked arguments, and the evaluated
reference (cached)."""
from __future__ import annotations

import functools
import inspect
import math
import typing
from typing import Optional

from numpy.typing import ArrayLike

from rodopt.scene import Rod

from .tables import Evaluator

#: relative tolerance of the reference's L, B, C against the rod's (load time)
STIFFNESS_RTOL = 1e-9


def solution_types() -> tuple:
    """The continuum solution types a reference function returns (planar, spatial)."""
    from rodopt.references import PlanarSolution, SpatialSolution
    return PlanarSolution, SpatialSolution


@functools.lru_cache(maxsize=None)
def _reference_signature(function: str) -> Optional[dict]:
    """``{argument: (is_number, default or Parameter.empty)}`` of a reference function: a function of
    ``rodopt.references.__all__`` returning a continuum solution whose required arguments
    are all numbers (None for any other name)."""
    from rodopt import references
    if function not in getattr(references, "__all__", ()):
        return None
    fn = getattr(references, function)
    if not inspect.isfunction(fn):
        return None
    try:
        hints = typing.get_type_hints(fn)
    except Exception:  # an annotation that does not resolve: not one of ours
        return None
    ret = hints.get("return")
    if not (isinstance(ret, type) and issubclass(ret, solution_types())):
        return None
    out = {}
    for p in inspect.signature(fn).parameters.values():
        if p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD):
            return None
        number = _accepts_number(hints.get(p.name))
        if p.default is p.empty and not number:
            return None  # needs e.g. a support object: cannot be given in a file
        out[p.name] = (number, p.default)
    return out


def _accepts_number(hint) -> bool:
    """Whether an annotation admits a plain number (``float``, ``int``, or a union with
    one of them, e.g. ``float | None`` or ``float | Callable``) or a vector of numbers
    (``numpy.typing.ArrayLike``: a list in the file, e.g. end_moment_helix's couple)."""
    if hint in (float, int) or hint == ArrayLike:
        return True
    return any(a in (float, int) for a in typing.get_args(hint))


def reference_functions() -> tuple:
    """The names a ``[reference] function`` may take: functions of
    ``rodopt.references`` that return a continuum solution and take numbers only."""
    from rodopt import references
    return tuple(n for n in references.__all__ if _reference_signature(n) is not None)


@functools.lru_cache(maxsize=64)
def evaluate_reference(function: str, args: tuple):
    """The continuum solution ``function(**dict(args))`` (cached: a problem's reference is
    computed once per arguments)."""
    from rodopt import references
    if _reference_signature(function) is None:
        raise ValueError(f"unknown reference function {function!r}; known: "
                         f"{', '.join(reference_functions())}")
    return getattr(references, function)(**dict(args))


def read_reference(ev: Evaluator, rod: Rod, data) -> tuple:
    """``(function, ((arg, value), ...))`` of a ``[reference]`` table, checked against the
    function's signature and the rod's L, B and C."""
    rt = ev.table("reference", data, {"function", "args"})
    fn = rt.get("function")
    known = ", ".join(reference_functions())
    if not isinstance(fn, str):
        raise ValueError(f"{ev.where('reference.function')}: expected the name of a reference "
                         f"function, one of: {known}")
    sig = _reference_signature(fn)
    if sig is None:
        raise ValueError(f"{ev.where('reference.function')}: {fn!r} is not a reference function "
                         f"(expected one of: {known})")
    args_t = rt.get("args", {})
    if not isinstance(args_t, dict):
        raise ValueError(f"{ev.where('reference.args')}: expected a table")
    numeric = [k for k, (number, _) in sig.items() if number]
    for k in args_t:
        if k not in sig:
            raise ValueError(f"{ev.where(f'reference.args.{k}')}: {fn} has no argument {k!r} "
                             f"(its arguments: {', '.join(numeric)})")
        if not sig[k][0]:
            raise ValueError(f"{ev.where(f'reference.args.{k}')}: {fn}'s argument {k!r} is not "
                             "a number and cannot be given in a problem file")
    missing = [k for k, (_, default) in sig.items() if default is inspect.Parameter.empty and k not in args_t]
    if missing:
        raise ValueError(f"{ev.where('reference.args')}: {fn} needs {', '.join(map(repr, missing))} "
                         f"(its arguments: {', '.join(numeric)})")
    # a list is a vector argument (e.g. end_moment_helix's couple M), kept as a tuple
    args = {k: ev.vector(f"reference.args.{k}", v) if isinstance(v, list) else ev.scalar(f"reference.args.{k}", v)
            for k, v in args_t.items()}
    # the reference's rod must be the scene's: cheap to check before anything is computed
    for k, attr, what in (("L", "length", "rod length"), ("B", "bending", "bending stiffness"),
                          ("C", "twisting", "twist stiffness")):
        if k not in sig:
            continue
        value = args.get(k, sig[k][1])
        ours = getattr(rod, attr)
        if isinstance(value, (int, float)) and not math.isclose(value, ours, rel_tol=STIFFNESS_RTOL):
            given = f"reference.args.{k} = {value:g}" if k in args else f"{fn}'s default {k} = {value:g}"
            raise ValueError(f"{ev.where('reference')}: {given} differs from the {what} rod.{attr} = "
                             f"{ours:g}; the reference must describe the same rod")
    return fn, tuple(sorted(args.items()))
