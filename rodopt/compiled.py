"""Compiled NLPs, cached on disk between runs (``solve(..., jit=True)``).

Building an NLP symbolically costs CasADi's graph, its symbolic Hessian and ``nlpsol``
(10 ms at N = 10 to 0.6 s at N = 10⁵) in every new process.  With ``jit=True`` the
first build of a structure also writes the solver's functions (``nlp_f``, ``nlp_g``,
their derivatives, the Lagrangian Hessian) and rodopt's ``post`` function as C, compiles
them into one shared library, and stores it with the bounds and sizes rodopt needs in a
cache directory.  Any later build of the same structure — in this process or another —
loads the library (1–3 ms) instead of differentiating anything.  The symbolic graph is
only rebuilt, lazily, for what needs symbols (stability, arclength continuation).

The cache key covers the structure(s), the graph type, CasADi's version and a digest of
the rodopt modules that define the NLP, so a change of any of them compiles anew.  The
directory is ``$RODOPT_CACHE`` if set, else ``$XDG_CACHE_HOME/rodopt`` or
``~/.cache/rodopt``; it can be deleted at any time (entries are written to a temporary
name and renamed, so a library a running process has loaded is never changed in place).
The C compiler is ``$CC`` (default ``cc``).
"""
from __future__ import annotations

import hashlib
import json
import os
import shlex
import shutil
import subprocess
import tempfile
import time
from pathlib import Path
from typing import Optional

import casadi as ca
import numpy as np

from .model import Structure
from .nlp import RodNLP
from .richardson import StackedNLP, stack_layout

_SOURCES = ("nlp.py", "energy.py", "geometry.py", "model.py", "compiled.py")
_OPTS = {"print_time": False, "calc_lam_p": False, "calc_lam_x": False}
#: RodNLP attributes that need the symbolic graph
_SYMBOLIC = frozenset({"x", "p", "g", "f", "_lam_g_sym", "_lagr", "post", "post_flat", "theta",
                       "end_angle", "_S"})


def cache_dir() -> Path:
    """Where compiled NLPs are kept (see the module docstring)."""
    env = os.environ.get("RODOPT_CACHE")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "rodopt"


def _key(structures: list, graph: str) -> str:
    here = Path(__file__).resolve().parent
    h = hashlib.sha256()
    h.update(repr((tuple(structures), graph, ca.__version__)).encode())
    for name in _SOURCES:
        h.update((here / name).read_bytes())
    return h.hexdigest()[:24]


def _level_meta(lv) -> dict:
    return {"n_var": lv.n_var, "n_con": lv.n_con, "lbg": lv.lbg.tolist(), "ubg": lv.ubg.tolist(),
            "unit_rows": [lv.unit_rows.start, lv.unit_rows.stop], "post_sizes": lv.post_sizes}


def _compile(key: str, solver: ca.Function, post: ca.Function, levels: list) -> Path:
    """Generate, compile and store the library and metadata of ``key``; returns the path
    of the library."""
    out = cache_dir()
    out.mkdir(parents=True, exist_ok=True)
    cc = shlex.split(os.environ.get("CC", "cc")) or ["cc"]
    if shutil.which(cc[0]) is None:
        raise ValueError(f"jit=True needs a C compiler: {cc[0]!r} was not found (set CC)")
    with tempfile.TemporaryDirectory(dir=out) as tmp:
        cwd = os.getcwd()
        try:  # CasADi writes the generated files into the working directory (not
            # thread-safe: do not compile from several threads of one process at once)
            os.chdir(tmp)
            solver.generate_dependencies("nlp.c", {"with_header": False})
            post.generate("post.c", {"with_header": False})
        finally:
            os.chdir(cwd)
        lib = Path(tmp) / f"{key}.so"
        run = subprocess.run([*cc, "-O1", "-fPIC", "-shared", "nlp.c", "post.c", "-o", lib.name, "-lm"],
                             cwd=tmp, capture_output=True, text=True)
        if run.returncode != 0:
            raise ValueError(f"jit=True: compiling the NLP with {' '.join(cc)!r} failed: "
                             f"{(run.stderr or run.stdout).strip()[-400:]}")
        os.replace(lib, out / lib.name)  # the library first: the metadata marks completion
        meta = Path(tmp) / f"{key}.json"
        meta.write_text(json.dumps({"levels": [_level_meta(lv) for lv in levels]}))
        os.replace(meta, out / meta.name)
    return out / f"{key}.so"


class _Level:
    """What rodopt needs of one resolution without its symbolic graph (``RodNLP``'s
    numeric methods work on it); symbolic attributes build the graph on first use."""

    pack = RodNLP.pack
    unpack = RodNLP.unpack
    post_values = RodNLP.post_values
    lagrangian_hessian = RodNLP.lagrangian_hessian

    def __init__(self, st: Structure, meta: dict, post: Optional[ca.Function], graph: str) -> None:
        self.st, self._graph = st, graph
        self.slices, self.lbx, self.ubx = RodNLP._layout(st)
        self.n_var, self.n_con = meta["n_var"], meta["n_con"]
        self.lbg = np.array(meta["lbg"], dtype=float)
        self.ubg = np.array(meta["ubg"], dtype=float)
        self.unit_rows = slice(*meta["unit_rows"])
        self.post_sizes = meta["post_sizes"]
        if post is not None:
            self.post = post

    def __getattr__(self, name: str):
        # only called for attributes not set above: the symbols and the level post of a
        # stacked library come from a symbolic RodNLP built once, on first use
        if name not in _SYMBOLIC:
            raise AttributeError(name)
        if "_sym" not in self.__dict__:
            self.__dict__["_sym"] = RodNLP(self.st, None, graph=self._graph)
        return getattr(self.__dict__["_sym"], name)


class CompiledNLP(_Level):
    """A ``RodNLP`` whose solver and ``post`` come from the compiled library.

    Attributes
    ----------
    origin : {"compiled", "loaded"}
        Whether this build compiled the library or loaded it from the cache.
    seconds : float
        Time of this build (compilation included when ``origin == "compiled"``).
    path : Path
        The library.
    """


class CompiledStack:
    """A ``StackedNLP`` (Richardson levels in one NLP) from a compiled library."""

    def __init__(self, levels: list, solver: ca.Function, post: ca.Function) -> None:
        self.levels, self.solver, self.post = levels, solver, post
        stack_layout(self, levels)

    post_values = StackedNLP.post_values


def _load(key: str, structures: list, ipopt: dict, graph: str):
    out = cache_dir()
    lib, meta_path = out / f"{key}.so", out / f"{key}.json"
    meta = json.loads(meta_path.read_text())["levels"]
    solver = ca.nlpsol("rodopt", "ipopt", str(lib), {"ipopt": dict(ipopt), **_OPTS})
    post = ca.external("post", str(lib))
    if len(structures) == 1:
        nlp = CompiledNLP(structures[0], meta[0], post, graph)
        nlp.solver = solver
    else:
        nlp = CompiledStack([_Level(st, m, None, graph) for st, m in zip(structures, meta)], solver, post)
    nlp.path = lib
    return nlp


def compiled_nlp(structures: list, ipopt: dict, graph: str = "mx"):
    """The compiled NLP of one structure (``CompiledNLP``) or of stacked Richardson levels
    (``CompiledStack``): loaded from the cache, or built, compiled and stored first."""
    t0 = time.perf_counter()
    key = _key(structures, graph)

    def build() -> None:
        if len(structures) == 1:
            sym = RodNLP(structures[0], ipopt, graph=graph)
            levels = [sym]
        else:
            sym = StackedNLP(structures, ipopt)
            levels = sym.levels
        _compile(key, sym.solver, sym.post, levels)

    entry = [cache_dir() / f"{key}{ext}" for ext in (".so", ".json")]
    origin = "loaded"
    if not all(f.exists() for f in entry):
        build()
        origin = "compiled"
    try:
        nlp = _load(key, structures, ipopt, graph)
    except (RuntimeError, OSError, ValueError, KeyError):
        if origin == "compiled":
            raise
        for f in entry:  # a damaged entry (e.g. another CasADi build): compile it again
            f.unlink(missing_ok=True)
        build()
        origin = "compiled"
        nlp = _load(key, structures, ipopt, graph)
    nlp.origin, nlp.seconds = origin, time.perf_counter() - t0
    return nlp
