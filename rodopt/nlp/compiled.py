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
every source file the graph is built from (``rodopt/discrete/`` and ``rodopt/nlp/``), so
a change of any of them compiles anew.  The directory is ``$RODOPT_CACHE`` if set, else
``$XDG_CACHE_HOME/rodopt`` or ``~/.cache/rodopt``; it can be deleted at any time
(entries are written to a temporary name and renamed, so a library a running process has
loaded is never changed in place).  The C compiler is ``$CC`` (default ``cc``).

Security: a library in the cache is native code that rodopt loads and runs.  The
directory is created ``0700`` and entries are written ``0600``; rodopt refuses (with a
``ValueError``) to use a cache directory, library or metadata file that is not owned by
the current user or that group or others may write — as ssh does with its keys.  A cache
shared between the workers of a cluster must therefore be owned by the one user the
workers run as, with mode ``0700`` (e.g. a per-user directory on the shared file
system, ``RODOPT_CACHE=/shared/$USER/rodopt``); never a world-writable scratch folder.
"""
from __future__ import annotations

import hashlib
import json
import os
import shlex
import shutil
import stat
import subprocess
import tempfile
import time
from functools import cached_property
from pathlib import Path
from typing import Optional

import casadi as ca
import numpy as np

from . import numeric
from .build import PostValues, RodNLP
from .fused import Fused, levels_function
from .ipopt import bounds_arrays, solver_options
from .layout import pack, unpack, variable_layout
from .stack import StackedNLP, split_levels, stack_layout
from .structure import Structure

_HERE = Path(__file__).resolve().parent
#: the source folders the compiled graph is built from (all their modules are keyed)
_SOURCE_DIRS = (_HERE, _HERE.parent / "discrete")


def cache_dir() -> Path:
    """Where compiled NLPs are kept (see the module docstring)."""
    env = os.environ.get("RODOPT_CACHE")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "rodopt"


def source_digest() -> str:
    """Digest of every module the NLP graph is built from."""
    h = hashlib.sha256()
    for d in _SOURCE_DIRS:
        for f in sorted(d.glob("*.py")):
            h.update(f.name.encode())
            h.update(f.read_bytes())
    return h.hexdigest()


def _key(structures: list, graph: str) -> str:
    h = hashlib.sha256()
    h.update(repr((tuple(structures), graph, ca.__version__)).encode())
    h.update(source_digest().encode())
    return h.hexdigest()[:24]


def check_private(path: Path) -> None:
    """Refuse a cache entry (or the directory) that another user could have written:
    not owned by us, or writable by group or others."""
    info = path.stat()
    if hasattr(os, "getuid") and info.st_uid != os.getuid():
        raise ValueError(f"jit=True: refusing {path}: it is owned by uid {info.st_uid}, not by the "
                         f"current user ({os.getuid()}); a compiled library is code that rodopt runs "
                         "(set RODOPT_CACHE to a directory of your own)")
    if info.st_mode & (stat.S_IWGRP | stat.S_IWOTH):
        raise ValueError(f"jit=True: refusing {path}: it is writable by group or others "
                         f"(mode {stat.S_IMODE(info.st_mode):o}); a compiled library is code that "
                         "rodopt runs (chmod go-w, or set RODOPT_CACHE to a private directory)")


def _private_dir() -> Path:
    out = cache_dir()
    out.mkdir(mode=0o700, parents=True, exist_ok=True)
    check_private(out)
    return out


def _rows_meta(s: Optional[slice]):
    return None if s is None else [s.start, s.stop]


def _level_meta(lv) -> dict:
    return {"n_var": lv.n_var, "n_con": lv.n_con, "lbg": lv.lbg.tolist(), "ubg": lv.ubg.tolist(),
            "unit_rows": _rows_meta(lv.unit_rows), "contact_rows": _rows_meta(lv.contact_rows),
            "pair_rows": _rows_meta(lv.pair_rows), "post_sizes": lv.post_sizes}


def _generate(folder: str, name: str, functions: list) -> None:
    """Write the C of ``functions`` (CasADi Functions) to ``folder/name``."""
    gen = ca.CodeGenerator(name, {"with_header": False})
    for f in functions:
        gen.add(f)
    gen.generate(str(folder) + os.sep)


def _compile(key: str, solver: ca.Function, post: ca.Function, levels: list, fused: Optional[Fused] = None) -> Path:
    """Generate, compile and store the library and metadata of ``key`` (with ``fused``,
    the stack's levels function too); returns the path of the library."""
    out = _private_dir()
    cc = shlex.split(os.environ.get("CC", "cc")) or ["cc"]
    if shutil.which(cc[0]) is None:
        raise ValueError(f"jit=True needs a C compiler: {cc[0]!r} was not found (set CC)")
    with tempfile.TemporaryDirectory(dir=out) as tmp:
        # the solver's oracle and functions, as ``generate_dependencies`` writes them (the
        # same C), and the others, into ``tmp`` (not the working directory: no chdir, which
        # another thread of the process would see)
        _generate(tmp, "nlp.c", [solver.oracle()] + [solver.get_function(name) for name in solver.get_function()])
        _generate(tmp, "post.c", [post])
        if fused is not None:
            _generate(tmp, "levels.c", [fused.fn])
        sources = ["nlp.c", "post.c"] + (["levels.c"] if fused is not None else [])
        # each source compiled on its own (in parallel: the solver's is the long one), then linked
        jobs = []
        try:
            for c in sources:
                jobs.append(subprocess.Popen([*cc, "-O1", "-fPIC", "-c", c, "-o", c[:-2] + ".o"], cwd=tmp,
                                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True))
            outputs = [(job, job.communicate()[0]) for job in jobs]
        except BaseException as exc:  # a compiler that cannot start, or an interrupt: stop the others
            for job in jobs:
                job.kill()
                job.wait()
                if job.stdout is not None:
                    job.stdout.close()
            if isinstance(exc, OSError):
                raise ValueError(f"jit=True: running the C compiler {' '.join(cc)!r} failed: {exc}") from None
            raise
        failed = [text for job, text in outputs if job.returncode != 0]
        lib = Path(tmp) / f"{key}.so"
        if not failed:
            run = subprocess.run([*cc, "-shared", *[c[:-2] + ".o" for c in sources], "-o", lib.name, "-lm"],
                                 cwd=tmp, capture_output=True, text=True)
            if run.returncode != 0:
                failed = [run.stderr or run.stdout]
        if failed:
            raise ValueError(f"jit=True: compiling the NLP with {' '.join(cc)!r} failed: "
                             f"{failed[0].strip()[-400:]}")
        os.chmod(lib, 0o600)
        os.replace(lib, out / lib.name)  # the library first: the metadata marks completion
        meta = Path(tmp) / f"{key}.json"
        info = {"levels": [_level_meta(lv) for lv in levels]}
        if fused is not None:
            info["fused"] = {"levels": fused.levels,
                             "layout": {name: [sl.start, sl.stop] for name, sl in fused.layout.items()}}
        meta.write_text(json.dumps(info))
        os.chmod(meta, 0o600)
        os.replace(meta, out / meta.name)
    return out / f"{key}.so"


class NumericLevel:
    """One resolution without its symbolic graph: what rodopt needs of a ``RodNLP`` after
    the solve (``pack``, ``unpack``, ``post_values``, the bounds), from the library and
    its metadata.  What needs symbols (the stability analysis, arclength continuation)
    builds the symbolic ``RodNLP`` once, on first use (``symbolic``)."""

    def __init__(self, st: Structure, meta: dict, post: Optional[ca.Function], graph: str) -> None:
        self.st, self._graph = st, graph
        self.slices, self.lbx, self.ubx = variable_layout(st)
        self.n_var, self.n_con = meta["n_var"], meta["n_con"]
        self.lbg = np.array(meta["lbg"], dtype=float)
        self.ubg = np.array(meta["ubg"], dtype=float)
        self.unit_rows = slice(*meta["unit_rows"])
        self.contact_rows, self.pair_rows = (None if meta.get(k) is None else slice(*meta[k])
                                             for k in ("contact_rows", "pair_rows"))
        self.post_sizes = meta["post_sizes"]
        self._post = post

    @cached_property
    def symbolic(self) -> RodNLP:
        """The symbolic graph of this level (built on first use, without a solver)."""
        return RodNLP(self.st, None, graph=self._graph)

    @property
    def post(self) -> ca.Function:
        return self._post if self._post is not None else self.symbolic.post

    def pack(self, s) -> np.ndarray:
        return pack(self, s)

    def unpack(self, x: np.ndarray, p: np.ndarray, x0: Optional[np.ndarray] = None):
        return unpack(self, x, p, x0)

    def post_values(self, x: np.ndarray, p: np.ndarray, lam_g: np.ndarray) -> PostValues:
        return PostValues.split(numeric.call(self.post, [x, p, lam_g])[0], self.post_sizes)

    def constraint_values(self, x: np.ndarray, p: np.ndarray) -> np.ndarray:
        return self.post_values(x, p, np.zeros(self.n_con)).g

    def lagrangian_hessian(self) -> ca.Function:
        return self.symbolic.lagrangian_hessian()

    def kkt_functions(self) -> ca.Function:
        return self.symbolic.kkt_functions()


class CompiledNLP(NumericLevel):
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

    def __init__(self, st: Structure, meta: dict, post: ca.Function, graph: str, solver: ca.Function) -> None:
        super().__init__(st, meta, post, graph)
        self.solver = solver
        self.bounds = bounds_arrays(self.lbx, self.ubx, self.lbg, self.ubg)


class CompiledStack:
    """A ``StackedNLP`` (Richardson levels in one NLP) from a compiled library."""

    def __init__(self, levels: list, solver: ca.Function, post: ca.Function,
                 compiled_levels: Optional[Fused] = None) -> None:
        self.levels, self.solver, self.post = levels, solver, post
        #: the stack's levels function from the library (``rodopt.nlp.fused``), if written
        self.compiled_levels = compiled_levels
        stack_layout(self, levels)

    def post_values(self, x: np.ndarray, p: np.ndarray, lam_g: np.ndarray) -> list:
        return split_levels(self.levels, numeric.call(self.post, [x, p, lam_g])[0])


#: a point's functions a batch maps (``rodopt.nlp.batch.mapped_solver``): CasADi's names
#: for an nlpsol's objective, constraints and their derivatives
POINT_FUNCTIONS = ("nlp_f", "nlp_g", "nlp_grad_f", "nlp_jac_g", "nlp_hess_l")
#: the most SX instructions (of ``POINT_FUNCTIONS``) a compiled NLP is generated from; a
#: larger or planar one is generated from its MX graph.  The 45° bend's Richardson stack
#: (N = 11/22/44, 462 variables; ≈ 230 000 instructions, 30–40 s at -O1 on 2 cores) then
#: evaluates its Lagrangian Hessian in 86 µs, against 600 µs in CasADi's SX virtual
#: machine.  The planar model's derivatives are cheap either way (N = 800: the same warm
#: solve, for 12.6 s of compilation from SX against 0.3 s from MX)
SX_COMPILE_LIMIT = 300_000


def is_compiled(nlp) -> bool:
    """Whether ``nlp`` comes from a compiled library (``CompiledNLP``, ``CompiledStack``)."""
    return isinstance(nlp, (CompiledNLP, CompiledStack))


def library_functions(base) -> tuple:
    """``(functions, post)`` of the compiled point ``base``: its library's
    ``POINT_FUNCTIONS`` by name and its ``post``, which a batch maps
    (``rodopt.nlp.batch.mapped_solver``: nothing is differentiated or compiled again; a
    batch of 8 points of the 45° bend's Richardson stack builds in 3 ms, against 1.8 s
    expanded to SX)."""
    return ({name: ca.external(name, str(base.path)) for name in POINT_FUNCTIONS},
            ca.external("post", str(base.path)))


def _load(key: str, structures: list, ipopt: dict, graph: str):
    out = _private_dir()
    lib, meta_path = out / f"{key}.so", out / f"{key}.json"
    for f in (lib, meta_path):
        check_private(f)
    info = json.loads(meta_path.read_text())
    meta = info["levels"]
    solver = ca.nlpsol("rodopt", "ipopt", str(lib), solver_options(ipopt))
    post = ca.external("post", str(lib))
    if len(structures) == 1:
        nlp = CompiledNLP(structures[0], meta[0], post, graph, solver)
    else:
        fused = info.get("fused")
        nlp = CompiledStack([NumericLevel(st, m, None, graph) for st, m in zip(structures, meta)],
                            solver, post, None if fused is None else Fused(
                                ca.external("rodopt_levels", str(lib)),
                                {name: slice(*ab) for name, ab in fused["layout"].items()}, fused["levels"]))
    nlp.path = lib
    return nlp


def expand_for_compiling(sym, st: Structure) -> bool:
    """Generate the C of ``sym`` (a symbolic ``RodNLP`` or ``StackedNLP`` of structure
    ``st``) from its expanded (SX) graph where that pays (``SX_COMPILE_LIMIT``): a framed
    or spatial NLP whose expanded functions are small enough to compile in well under a
    minute.  True if ``sym`` was expanded."""
    if st.model == "planar":
        return False
    solver, post = sym.solver, sym.post
    if not sym.expand():
        return False
    size = sum(sym.solver.get_function(name).n_instructions() for name in POINT_FUNCTIONS
               if sym.solver.has_function(name))
    if size > SX_COMPILE_LIMIT:  # the MX graph's C instead: seconds to compile, not minutes
        sym.solver, sym.post = solver, post
        sym.__dict__.pop("_expanded", None)  # undone (rodopt.nlp.ipopt.expand_solver)
        return False
    return True


def compiled_levels(sym, expanded: bool) -> Optional[Fused]:
    """The levels function (``rodopt.nlp.fused``) to compile into the library of the
    symbolic stack ``sym``: only with an ``expanded`` NLP (its C is the SX graph's anyway)
    and within ``SX_COMPILE_LIMIT``; a planar stack's, from SX, would take longer to
    compile than its whole NLP from MX (N = 200: 73 000 instructions, 12.8 s against
    0.8 s), and keeps the numpy path."""
    if not expanded:
        return None
    fused = levels_function(sym, 1, built=True)
    return fused if fused is not None and fused.fn.n_instructions() <= SX_COMPILE_LIMIT else None


def compiled_nlp(structures: list, ipopt: dict, graph: str = "mx"):
    """The compiled NLP of one structure (``CompiledNLP``) or of stacked Richardson levels
    (``CompiledStack``): loaded from the cache, or built, compiled and stored first."""
    t0 = time.perf_counter()
    key = _key(structures, graph)

    def build() -> None:
        # the library always has the exact Hessian (its key does not hold IPOPT's options,
        # and a batch maps nlp_hess_l): a limited-memory solve loads it and ignores it
        exact = {k: v for k, v in ipopt.items() if k != "hessian_approximation"}
        if len(structures) == 1:
            sym = RodNLP(structures[0], exact, graph=graph)
            levels = [sym]
        else:
            sym = StackedNLP(structures, exact)
            levels = sym.levels
        expanded = expand_for_compiling(sym, structures[0])
        # a stack's levels function too (rodopt.nlp.fused: its checks and Romberg table)
        _compile(key, sym.solver, sym.post, levels, compiled_levels(sym, expanded) if len(structures) > 1 else None)

    entry = [_private_dir() / f"{key}{ext}" for ext in (".so", ".json")]
    origin = "loaded"
    if not all(f.exists() for f in entry):
        build()
        origin = "compiled"
    try:
        nlp = _load(key, structures, ipopt, graph)
    except (RuntimeError, OSError, KeyError, json.JSONDecodeError):
        if origin == "compiled":
            raise
        for f in entry:  # a damaged entry (e.g. another CasADi build): compile it again
            f.unlink(missing_ok=True)
        build()
        origin = "compiled"
        nlp = _load(key, structures, ipopt, graph)
    nlp.origin, nlp.seconds = origin, time.perf_counter() - t0
    return nlp
