"""Named boundary-value problems, one declarative TOML file each (read with ``tomllib``,
values are numbers or arithmetic expressions in the file's parameters — never ``eval``).

File format (every key; see ``problems/README.md`` for units and an example)::

    description = "one line"            # required
    notes = "..."                       # optional: saddles, non-uniqueness, contact
    [parameters]                        # defaults, overridden by --set k=v / problem(**kw)
    alpha = 2.0
    [derived]                           # expressions in the parameters, evaluated in
    P = "alpha*B/L**2"                  # order, usable below (not overridable)
    [rod]                               # length, bending, twisting — or
    length = "L"                        # length, radius, youngs_modulus, poisson_ratio
    [start] / [end]                     # type = "clamp" | "pin" | "free" and the
    type = "clamp"                      # fields of rodopt.Clamp / Pin / Free
    [[loads]]                           # force_per_length = [qx, qy, qz]
    [ring]                              # instead of start/end: turns, position, tangent, normal
    [reference]                         # function = a name in rodopt.references
    function = "cantilever_tip_load"
    [reference.args]                    # its keyword arguments
    [solve]                             # N, initial = "default" | "reference", options
    [regression]                        # Ns, order, order_tol, caps for the tests
"""
from __future__ import annotations

import functools
import math
import os
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Optional

import numpy as np

from rodopt.scene import Clamp, Free, Pin, Ring, Rod, Scene, UniformLoad

from . import _expr
from .compare import Comparison, compare

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

TOP_KEYS = {"description", "notes", "parameters", "derived", "rod", "start", "end", "loads", "ring",
            "reference", "solve", "regression"}
ROD_KEYS = {"length", "bending", "twisting", "radius", "youngs_modulus", "poisson_ratio"}
SUPPORT_KEYS = {"clamp": {"type", "position", "tangent", "normal", "turns", "slide", "force", "form"},
                "pin": {"type", "position", "slide", "force"},
                "free": {"type", "force", "moment"}}
RING_KEYS = {"turns", "position", "tangent", "normal"}
SOLVE_KEYS = {"N", "initial", "length_mode", "variant", "clamp", "model", "tol", "max_iter"}
REGRESSION_KEYS = {"Ns", "order", "order_tol", "shape_cap", "energy_cap", "tip_cap",
                   "reaction_cap", "skip_energy_order", "skip_shape_order", "note"}
STRING_KEYS = {"type", "form"}


def problem_dirs() -> list[Path]:
    """Where named problems are looked up: ``$RODOPT_PROBLEMS``, the repository's
    ``problems/``, and the copy installed with the package."""
    dirs = []
    if os.environ.get("RODOPT_PROBLEMS"):
        dirs.append(Path(os.environ["RODOPT_PROBLEMS"]))
    package = Path(__file__).resolve().parent.parent  # rodopt/
    dirs.append(package.parent / "problems")  # a source checkout
    dirs.append(package / "_problems")        # installed (pyproject maps problems/ there)
    return [d for d in dirs if d.is_dir()]


def problem_names() -> list[str]:
    """Names of the built-in problems (file stems of ``problems/*.toml``)."""
    names = set()
    for d in problem_dirs():
        names.update(p.stem for p in d.glob("*.toml") if not p.stem.startswith("_"))
    return sorted(names)


def _locate(name: str) -> Path:
    p = Path(name)
    if p.suffix == ".toml" or p.exists():
        if not p.is_file():
            raise ValueError(f"problem file {name!r} does not exist")
        return p
    for d in problem_dirs():
        f = d / f"{name}.toml"
        if f.is_file():
            return f
    raise ValueError(f"unknown problem {name!r}; known: {', '.join(problem_names())} "
                     "(or give a path to a .toml file)")


class _Eval:
    """Evaluates values of one file against its parameters, naming file and key."""

    def __init__(self, path: Path, params: dict[str, float]) -> None:
        self.path, self.params = path, params

    def where(self, key: str) -> str:
        return f"{self.path.name}: {key}"

    def scalar(self, key: str, v) -> float:
        if isinstance(v, bool):
            raise ValueError(f"{self.where(key)}: expected a number or an expression, got {v!r}")
        if isinstance(v, (int, float)):
            return float(v)
        if isinstance(v, str):
            return _expr.evaluate(v, self.params, self.where(key))
        raise ValueError(f"{self.where(key)}: expected a number or an expression string, "
                         f"got {type(v).__name__}")

    def vector(self, key: str, v) -> tuple:
        if not isinstance(v, list):
            raise ValueError(f"{self.where(key)}: expected a list of 2 or 3 numbers, got {v!r}")
        return tuple(self.scalar(f"{key}[{i}]", x) for i, x in enumerate(v))

    def table(self, key: str, t, allowed: set) -> dict:
        if not isinstance(t, dict):
            raise ValueError(f"{self.where(key)}: expected a table, got {type(t).__name__}")
        bad = sorted(set(t) - allowed)
        if bad:
            raise ValueError(f"{self.where(key)}: unknown key {bad[0]!r} "
                             f"(expected one of: {', '.join(sorted(allowed))})")
        return t


def _support(ev: _Eval, key: str, t) -> Any:
    if not isinstance(t, dict) or "type" not in t:
        raise ValueError(f"{ev.where(key)}: expected a table with type = 'clamp' | 'pin' | 'free'")
    kind = t["type"]
    if kind not in SUPPORT_KEYS:
        raise ValueError(f"{ev.where(key + '.type')}: expected 'clamp', 'pin' or 'free', got {kind!r}")
    ev.table(key, t, SUPPORT_KEYS[kind])
    kw = {}
    for k, v in t.items():
        if k == "type":
            continue
        if k == "form":
            if not isinstance(v, str):
                raise ValueError(f"{ev.where(key + '.form')}: expected 'node' or 'edge', got {v!r}")
            kw[k] = v
        elif k in ("turns", "moment"):
            kw[k] = ev.scalar(f"{key}.{k}", v)
        else:
            kw[k] = ev.vector(f"{key}.{k}", v)
    cls = {"clamp": Clamp, "pin": Pin, "free": Free}[kind]
    try:
        return cls(**kw)
    except ValueError as exc:
        raise ValueError(f"{ev.where(key)}: {exc}") from None


@functools.lru_cache(maxsize=64)
def _reference(function: str, args: tuple):
    from rodopt import references
    if function not in getattr(references, "__all__", ()):
        raise ValueError(f"unknown reference function {function!r}; known: "
                         f"{', '.join(getattr(references, '__all__', ()))}")
    return getattr(references, function)(**dict(args))


@dataclass
class Problem:
    """A named boundary-value problem with its continuum reference.

    Attributes
    ----------
    name, description, notes : str
    path : Path
    parameters : dict
        The parameter values in use (defaults updated by overrides).
    scene : Scene or Ring
    solve_options : dict
        Defaults for ``solve`` from the file's ``[solve]`` table.
    regression : dict
        Expectations for the regression tests (``[regression]``).
    """

    name: str
    path: Path
    description: str
    notes: str
    parameters: dict
    scene: Any
    solve_options: dict
    regression: dict
    _reference_spec: Optional[tuple] = field(default=None, repr=False)

    @property
    def reference(self):
        """The continuum reference solution (computed on first use, cached)."""
        if self._reference_spec is None:
            return None
        fn, args = self._reference_spec
        return _reference(fn, args)

    def solve(self, N: Optional[int] = None, **options):
        """Solve at ``N`` edges (default from the file) with ``rodopt.solve`` options."""
        from rodopt.solve import solve
        opts = dict(self.solve_options)
        opts.update(options)
        N = int(opts.pop("N", 100) if N is None else N)
        opts.pop("N", None)
        init = opts.pop("initial", "default")
        if isinstance(init, str):
            if init == "reference":
                ref = self.reference
                init = ref.shape if not isinstance(self.scene, Ring) else \
                    ref.shape(np.linspace(0, self.scene.rod.length, N + 1))
            elif init == "default":
                init = None
            else:
                raise ValueError(f"{self.path.name}: solve.initial: expected 'default' or "
                                 f"'reference', got {init!r}")
        return solve(self.scene, N, initial=init, **opts)

    def compare(self, result) -> Comparison:
        """Errors of ``result`` against this problem's reference."""
        if self.reference is None:
            raise ValueError(f"problem {self.name!r} has no reference")
        return compare(result, self.reference)


def load_problem(name: str, **overrides) -> Problem:
    """Read a problem by name (``problems/NAME.toml``) or path, with parameter overrides.

    Raises
    ------
    ValueError
        Naming the file and the key, for unknown keys, wrong types, bad expressions,
        unknown parameters in overrides, or an invalid scene.
    """
    path = _locate(name)
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{path.name}: not valid TOML: {exc}") from None
    bad = sorted(set(data) - TOP_KEYS)
    if bad:
        raise ValueError(f"{path.name}: unknown key {bad[0]!r} (expected one of: "
                         f"{', '.join(sorted(TOP_KEYS))})")
    desc = data.get("description")
    if not isinstance(desc, str) or not desc.strip():
        raise ValueError(f"{path.name}: description: expected a one-line string")
    raw_params = data.get("parameters", {})
    if not isinstance(raw_params, dict):
        raise ValueError(f"{path.name}: parameters: expected a table")
    params: dict[str, float] = {}
    for k, v in raw_params.items():
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise ValueError(f"{path.name}: parameters.{k}: expected a number, got {v!r}")
        params[k] = float(v)
    for k, v in overrides.items():
        if k not in params:
            raise ValueError(f"{path.name}: unknown parameter {k!r} "
                             f"(parameters: {', '.join(sorted(params)) or 'none'})")
        try:
            params[k] = float(v)
        except (TypeError, ValueError):
            raise ValueError(f"{path.name}: parameter {k!r}: expected a number, got {v!r}") from None
        if not math.isfinite(params[k]):
            raise ValueError(f"{path.name}: parameter {k!r} must be finite, got {v!r}")
    derived_t = data.get("derived", {})
    if not isinstance(derived_t, dict):
        raise ValueError(f"{path.name}: derived: expected a table")
    for k, v in derived_t.items():
        if k in params:
            raise ValueError(f"{path.name}: derived.{k}: shadows a parameter of the same name")
        params[k] = _Eval(path, params).scalar(f"derived.{k}", v)
    ev = _Eval(path, params)
    rod_t = ev.table("rod", data.get("rod", {}), ROD_KEYS)
    rod_kw = {k: ev.scalar(f"rod.{k}", v) for k, v in rod_t.items()}
    try:
        if "radius" in rod_kw:
            rod = Rod.circular(**rod_kw)
        else:
            rod = Rod(**rod_kw)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{path.name}: rod: {exc}") from None
    if "ring" in data:
        if "start" in data or "end" in data:
            raise ValueError(f"{path.name}: ring: a ring has no start/end supports")
        if "loads" in data:
            raise ValueError(f"{path.name}: loads: a ring carries no loads")
        rt = ev.table("ring", data["ring"], RING_KEYS)
        kw = {k: (ev.scalar(f"ring.{k}", v) if k == "turns" else ev.vector(f"ring.{k}", v))
              for k, v in rt.items()}
        try:
            scene = Ring(rod, **kw)
        except ValueError as exc:
            raise ValueError(f"{path.name}: ring: {exc}") from None
    else:
        start = _support(ev, "start", data.get("start", {"type": "clamp"}))
        end = _support(ev, "end", data.get("end", {"type": "free"}))
        loads_t = data.get("loads", [])
        if not isinstance(loads_t, list):
            raise ValueError(f"{path.name}: loads: expected an array of tables [[loads]]")
        loads = []
        for i, t in enumerate(loads_t):
            ev.table(f"loads[{i}]", t, {"force_per_length"})
            loads.append(UniformLoad(ev.vector(f"loads[{i}].force_per_length",
                                               t.get("force_per_length", [0, 0, 0]))))
        try:
            scene = Scene(rod, start, end, tuple(loads))
        except ValueError as exc:
            raise ValueError(f"{path.name}: {exc}") from None
    ref_spec = None
    if "reference" in data:
        rt = ev.table("reference", data["reference"], {"function", "args"})
        fn = rt.get("function")
        if not isinstance(fn, str):
            raise ValueError(f"{path.name}: reference.function: expected a name in rodopt.references")
        args_t = rt.get("args", {})
        if not isinstance(args_t, dict):
            raise ValueError(f"{path.name}: reference.args: expected a table")
        ref_spec = (fn, tuple(sorted((k, ev.scalar(f"reference.args.{k}", v))
                                     for k, v in args_t.items())))
    solve_t = ev.table("solve", data.get("solve", {}), SOLVE_KEYS)
    opts = {}
    for k, v in solve_t.items():
        if k in ("N", "max_iter"):
            if isinstance(v, bool) or not isinstance(v, int):
                raise ValueError(f"{path.name}: solve.{k}: expected an integer, got {v!r}")
            opts[k] = v
        elif k == "tol":
            opts[k] = ev.scalar("solve.tol", v)
        else:
            if not isinstance(v, str):
                raise ValueError(f"{path.name}: solve.{k}: expected a string, got {v!r}")
            opts[k] = v
    reg = ev.table("regression", data.get("regression", {}), REGRESSION_KEYS)
    notes = data.get("notes", "")
    if not isinstance(notes, str):
        raise ValueError(f"{path.name}: notes: expected a string")
    return Problem(name=path.stem, path=path, description=desc.strip(), notes=notes.strip(),
                   parameters=params, scene=scene, solve_options=opts, regression=dict(reg),
                   _reference_spec=ref_spec)


def problem(name: str, **params) -> Problem:
    """``rodopt.problem(name, **params)``: a named (or file) problem with overrides."""
    return load_problem(name, **params)
