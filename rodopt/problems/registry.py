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
                                        # (with balanced [[loads]]: net force zero)
    [reference]                         # function = a name in rodopt.references
    function = "cantilever_tip_load"
    [reference.args]                    # its keyword arguments
    [solve]                             # N, initial = "default" | "reference", options
    [regression]                        # Ns, order, order_tol, caps for the tests

Here: ``load_problem`` (a file and its parameters to a ``Problem``) and ``Problem``.  Where
files are and how one is read: ``rodopt.problems.files``; the tables as scene objects:
``rodopt.problems.tables``; the ``[reference]``: ``rodopt.problems.reference_table``.
"""
from __future__ import annotations

import functools
import math
import sys
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Optional

import numpy as np

from rodopt.discrete.energy import VARIANTS
from rodopt.nlp.structure import CLAMP_FORMS, LENGTH_MODES, MAX_EDGES, MODELS, classify, support_kind
from rodopt.scene import (
    Clamp,
    Free,
    Pin,
    Ring,
    Rod,
    Scene,
)
from rodopt.solve import SEEK_MODES
from rodopt.validate import choice

from .compare import Comparison, compare
from .files import locate, read_text
from .reference_table import STIFFNESS_RTOL, evaluate_reference, read_reference, solution_types
from .tables import (
    Evaluator,
    array_of_tables,
    load_entry,
    number_pair,
    obstacle_entry,
    point_support_entry,
    support_entry,
)

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

TOP_KEYS = {"description", "notes", "parameters", "derived", "rod", "start", "end", "loads", "ring",
            "reference", "solve", "regression", "supports", "obstacles"}
ROD_KEYS = {"length", "bending", "twisting", "radius", "youngs_modulus", "poisson_ratio",
            "natural_curvature", "natural_twist"}
RING_KEYS = {"turns", "position", "tangent", "normal"}
SOLVE_KEYS = {"N", "initial", "length_mode", "variant", "clamp", "model", "tol", "max_iter", "seek", "prefer"}
REGRESSION_KEYS = {"Ns", "order", "order_tol", "shape_cap", "energy_cap", "tip_cap",
                   "reaction_cap", "skip_energy_order", "skip_shape_order", "note"}
STRING_KEYS = {"type", "form"}
#: the allowed values of the string options of ``[solve]`` (defined by the solver)
SOLVE_CHOICES = {"length_mode": LENGTH_MODES, "variant": VARIANTS, "clamp": CLAMP_FORMS,
                 "model": MODELS, "initial": ("default", "reference"), "seek": SEEK_MODES}
#: a reference whose end positions (tangents) differ from the scene's by more than this
#: times L (in norm) draws a warning (``Problem.reference_warnings``)
GEOMETRY_TOL = 1e-6


def _vec(v, scale: float) -> str:
    """A 3-vector for a message, entries below 1e-12·scale shown as 0."""
    return "(" + ", ".join(f"{(x if abs(x) > 1e-12 * scale else 0.0):.6g}" for x in np.asarray(v)) + ")"


def _arg_text(v) -> str:
    """A reference argument for a message: a number or a vector."""
    return f"({', '.join(f'{x:g}' for x in v)})" if isinstance(v, tuple) else f"{v:g}"


def _describe_ends(kinds) -> str:
    return "a closed ring" if kinds == ("ring", "ring") else f"{kinds[0]}/{kinds[1]} ends"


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
    def has_reference(self) -> bool:
        """Whether the file has a ``[reference]`` (without computing it)."""
        return self._reference_spec is not None

    @property
    def reference(self):
        """The continuum reference solution (computed on first use, cached).

        Raises ``ValueError`` naming the file if it cannot be computed at these parameters
        or does not fit the scene (other ends, another length; see ``problems/README.md``).
        """
        if self._reference_spec is None:
            return None
        fn, args = self._reference_spec
        call = f"{fn}({', '.join(f'{k}={_arg_text(v)}' for k, v in args)})"
        try:
            ref = evaluate_reference(fn, args)
        except (TypeError, ValueError, ArithmeticError, RuntimeError) as exc:
            raise ValueError(f"{self.path.name}: reference: {call} cannot be computed: {exc}") from None
        if not isinstance(ref, solution_types()):
            raise ValueError(f"{self.path.name}: reference: {call} is not a continuum solution")
        self._check_reference(ref, fn)
        return ref

    def _scene_kinds(self) -> tuple:
        if isinstance(self.scene, Ring):
            return ("ring", "ring")
        # a clamp that turns under a torque holds only its tangent: a guided end
        return tuple("guided" if isinstance(s, Clamp) and s.torque is not None else support_kind(s)
                     for s in (self.scene.start, self.scene.end))

    def _check_reference(self, ref, fn: str) -> None:
        """The decidable mismatches between the reference and the scene: the kinds of the
        ends (a planar reference knows them all; a spatial one its clamps) and the length."""
        PlanarSolution, _ = solution_types()
        where = f"{self.path.name}: reference: {fn}"
        L = self.scene.rod.length
        if not math.isclose(ref.L, L, rel_tol=STIFFNESS_RTOL):
            raise ValueError(f"{where} is for a rod of length {ref.L:g}, the scene's rod has length {L:g}")
        kinds = self._scene_kinds()
        if isinstance(ref, PlanarSolution) and kinds == ("ring", "ring"):
            # a loaded ring's planar reference holds it at s = 0 (a clamp at both ends of the
            # closed curve, as rodopt's gauge does): closed, and at rest there
            u = np.asarray(ref.shape([0.0, L]))
            ref_kinds = ("ring", "ring") if tuple(ref.supports) == ("clamp", "clamp") and \
                np.linalg.norm(u[1] - u[0]) <= GEOMETRY_TOL * L else tuple(ref.supports)
            ok = ref_kinds == kinds
        elif isinstance(ref, PlanarSolution):
            # a roller is a pin on a guide (rodopt: Pin(slide=...))
            ref_kinds = tuple("pin" if k == "roller" else k for k in ref.supports)
            ok = ref_kinds == kinds
        elif not ref.clamps and not ref.reactions:  # a closed rod: no supports at all
            ref_kinds, ok = ("ring", "ring"), kinds == ("ring", "ring")
        else:
            ref_kinds = tuple("clamp" if n in ref.clamps else "unclamped" for n in ("start", "end"))
            ok = kinds != ("ring", "ring") and all((r == "clamp") == (k == "clamp")
                                                    for r, k in zip(ref_kinds, kinds))
        if not ok:
            raise ValueError(f"{where} is for a rod with {_describe_ends(ref_kinds)}, but the scene "
                             f"has {_describe_ends(kinds)}; choose the reference of this scene")

    def reference_warnings(self) -> list:
        """Mismatches between the reference and the scene that need not be mistakes (a
        reference used as a start on another branch, say) and are only reported: fixed ends
        or clamp tangents at other places, a planar reference for a spatial scene. Computes
        the reference (``ValueError`` as for ``reference``)."""
        ref = self.reference
        if ref is None or isinstance(self.scene, Ring):
            return []
        PlanarSolution, _ = solution_types()
        fn = self._reference_spec[0]
        L, out = self.scene.rod.length, []
        if isinstance(ref, PlanarSolution):
            try:
                if classify(self.scene) != "planar":
                    out.append(f"{self.path.name}: reference {fn} is planar but the scene is not "
                               "(data out of the xy-plane or imposed twist)")
            except ValueError:
                pass
        for name, s, at in (("start", self.scene.start, 0.0), ("end", self.scene.end, L)):
            if isinstance(s, (Clamp, Pin)) and s.slide is None:
                u = np.asarray(ref.shape([at]))[0]
                if np.linalg.norm(u - np.asarray(s.position)) > GEOMETRY_TOL * L:
                    out.append(f"{self.path.name}: reference {fn} has its {name} at {_vec(u, L)}, "
                               f"the scene's {name}.position is {_vec(s.position, L)}")
            if isinstance(s, Clamp):
                t = np.asarray(ref.tangent([at]) if isinstance(ref, PlanarSolution)
                               else np.asarray(ref.frames([at]))[:, :, 0])[0]
                if np.linalg.norm(t - np.asarray(s.tangent)) > GEOMETRY_TOL:
                    out.append(f"{self.path.name}: reference {fn} has the tangent {_vec(t, 1.0)} at "
                               f"the {name}, the scene's {name}.tangent is {_vec(s.tangent, 1.0)}")
        return out

    def solve(self, N: Optional[int] = None, **options):
        """Solve at ``N`` edges (default from the file) with ``rodopt.solve`` options."""
        from rodopt.solve import solve
        try:
            scene, N, kw = self.solve_call(N, **options)
            return solve(scene, N, **kw)
        except ValueError as exc:  # an option or N the solver refuses: name the file
            msg = str(exc)
            raise ValueError(msg if msg.startswith(self.path.name) else f"{self.path.name}: {msg}") from None

    def solve_call(self, N: Optional[int] = None, **options) -> tuple:
        """``(scene, N, options)``: what ``solve(N, **options)`` passes to ``rodopt.solve``
        — the file's [solve] options and start, with ``options`` over them (a sweep
        batches points whose calls agree but for the scene)."""
        opts = dict(self.solve_options)
        opts.update(options)
        N = int(opts.pop("N", 100) if N is None else N)
        opts.pop("N", None)
        init = opts.pop("initial", "default")
        if isinstance(init, str):
            if init == "reference":
                ref = self.reference
                if ref is None:
                    raise ValueError(f"{self.path.name}: initial = 'reference' needs a [reference]")
                init = ref.shape if not isinstance(self.scene, Ring) else \
                    ref.shape(np.linspace(0, self.scene.rod.length, N + 1))
            elif init == "default":
                init = None
            else:
                raise ValueError(f"{self.path.name}: solve.initial: expected 'default' or "
                                 f"'reference', got {init!r}")
        return self.scene, N, {"initial": init, **opts}

    def compare(self, result) -> Comparison:
        """Errors of ``result`` against this problem's reference."""
        if self.reference is None:
            raise ValueError(f"problem {self.name!r} has no reference")
        return compare(result, self.reference)

    def sweep(self, grid=None, N: Optional[int] = None, **options):
        """A parameter sweep of this problem (``rodopt.sweep``; see
        ``rodopt.analysis.sweep``): ``problem.sweep(alpha=np.linspace(0, 10, 101),
        angle=[-90, -120], out="alpha.parquet")``.

        Keywords that name a parameter of the file are the grid (or give ``grid``: a dict
        or a list of dicts, as for ``rodopt.sweep``); the others are options of
        ``rodopt.sweep`` and of ``solve``.  Parameters not swept keep this problem's
        values; N defaults to the file's.  Each worker rebuilds the problem from its file
        and the point's parameters (nothing but the file name and numbers is sent), and
        solves it with its [solve] options and start.

        The sweep engine is in ``rodopt.analysis``, the layer below the problems
        (``pyproject.toml``); it knows nothing of problems (it calls ``solve`` on what the
        factory returns).
        """
        from rodopt.analysis import sweep as engine
        names = [k for k in tomllib.loads(read_text(self.path)).get("parameters", {})]
        axes = {k: options.pop(k) for k in list(options) if k in names}
        if grid is None:
            if not axes:
                raise ValueError(f"{self.path.name}: sweep: give the values of at least one parameter "
                                 f"({', '.join(names) or 'the file has none'})")
            grid = axes
        elif axes:
            raise ValueError(f"{self.path.name}: sweep: give the grid or parameter keywords "
                             f"({', '.join(axes)}), not both")
        swept = set(grid) if isinstance(grid, dict) else {k for p in grid for k in p}
        fixed = {k: self.parameters[k] for k in names if k not in swept}
        if N is None:
            N = int(self.solve_options.get("N", 100))
        return engine.sweep(functools.partial(load_problem, str(self.path), **fixed), grid, N, **options)


def load_problem(name: str, **overrides) -> Problem:
    """Read a problem by name (``problems/NAME.toml``) or path, with parameter overrides.

    Raises
    ------
    ValueError
        Naming the file and the key, for unknown keys, wrong types, bad expressions,
        unknown parameters in overrides, or an invalid scene.
    """
    path = locate(name)
    try:
        data = tomllib.loads(read_text(path))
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
        try:
            params[k] = float(v)
        except OverflowError:  # an integer beyond the range of a double
            params[k] = math.inf
        if not math.isfinite(params[k]):
            raise ValueError(f"{path.name}: parameters.{k}: expected a finite number, got {v!r}")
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
        params[k] = Evaluator(path, params).scalar(f"derived.{k}", v)
        if not math.isfinite(params[k]):
            raise ValueError(f"{path.name}: derived.{k}: expected a finite number, got {v!r}")
    ev = Evaluator(path, params)
    rod_t = ev.table("rod", data.get("rod", {}), ROD_KEYS)
    # bending may be a pair [B2, B3] and natural_curvature is one [κ̂2, κ̂3]; all else numbers
    rod_kw = {k: (number_pair(ev, f"rod.{k}", v) if k in ("bending", "natural_curvature") and isinstance(v, list)
                  else ev.scalar(f"rod.{k}", v)) for k, v in rod_t.items()}
    try:
        if "youngs_modulus" in rod_kw:
            shape = {k: rod_kw.pop(k) for k in ("natural_curvature", "natural_twist") if k in rod_kw}
            rod = Rod.circular(**rod_kw)
            if shape:
                rod = replace(rod, **shape)
        else:
            rod = Rod(**rod_kw)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{path.name}: rod: {exc}") from None
    if "ring" in data:
        if "start" in data or "end" in data:
            raise ValueError(f"{path.name}: ring: a ring has no start/end supports")
        for key in ("supports", "obstacles"):
            if key in data:
                raise ValueError(f"{path.name}: {key}: a ring takes no [[{key}]] (its rigid motion is held "
                                 "by a gauge at s = 0; see rodopt.Ring)")
        rt = ev.table("ring", data["ring"], RING_KEYS)
        kw = {k: (ev.scalar(f"ring.{k}", v) if k == "turns" else ev.vector(f"ring.{k}", v))
              for k, v in rt.items()}
        kw["loads"] = tuple(load_entry(ev, f"loads[{i}]", t)
                            for i, t in enumerate(array_of_tables(path, data, "loads")))
        try:
            scene = Ring(rod, **kw)
        except ValueError as exc:
            raise ValueError(f"{path.name}: ring: {exc}") from None
    else:
        start = support_entry(ev, "start", data.get("start", {"type": "clamp"}))
        end = support_entry(ev, "end", data.get("end", {"type": "free"}))
        loads_t = data.get("loads", [])
        if not isinstance(loads_t, list):
            raise ValueError(f"{path.name}: loads: expected an array of tables [[loads]]")
        loads = [load_entry(ev, f"loads[{i}]", t) for i, t in enumerate(loads_t)]
        supports = [point_support_entry(ev, f"supports[{i}]", t)
                    for i, t in enumerate(array_of_tables(path, data, "supports"))]
        obstacles = [obstacle_entry(ev, f"obstacles[{i}]", t)
                     for i, t in enumerate(array_of_tables(path, data, "obstacles"))]
        try:
            scene = Scene(rod, start, end, tuple(loads), tuple(supports), tuple(obstacles))
        except ValueError as exc:
            raise ValueError(f"{path.name}: {exc}") from None
        try:
            classify(scene)  # refuses e.g. an end moment out of the plane
        except ValueError as exc:
            keys = [k for k, s in (("start", start), ("end", end))
                    if isinstance(s, Free) and (s.planar_moment != 0.0 or s.moment_kind is not None)]
            raise ValueError(f"{path.name}: {keys[0] + '.moment: ' if keys else ''}{exc}") from None
    ref_spec = read_reference(ev, rod, data["reference"]) if "reference" in data else None
    solve_t = ev.table("solve", data.get("solve", {}), SOLVE_KEYS)
    opts = {}
    for k, v in solve_t.items():
        if k in ("N", "max_iter"):
            lo, hi = 1, (MAX_EDGES if k == "N" else None)
            if isinstance(v, bool) or not isinstance(v, int) or v < lo or (hi is not None and v > hi):
                rng = f"from {lo} to {hi:,}" if hi is not None else f">= {lo}"
                raise ValueError(f"{path.name}: solve.{k}: expected an integer {rng}, got {v!r}")
            opts[k] = v
        elif k == "prefer":
            opts[k] = ev.vector("solve.prefer", v)
        elif k == "tol":
            opts[k] = ev.scalar("solve.tol", v)
            if not opts[k] > 0:
                raise ValueError(f"{path.name}: solve.tol: expected a number > 0, got {v!r}")
        else:
            try:
                opts[k] = choice(f"{path.name}: solve.{k}", v, SOLVE_CHOICES[k])
            except ValueError as exc:
                raise ValueError(str(exc).replace(" must be one of ", ": expected one of ", 1)) from None
    if opts.get("initial") == "reference" and ref_spec is None:
        raise ValueError(f"{path.name}: solve.initial: 'reference' needs a [reference] table")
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
