"""The IPOPT side of an NLP: its options (validated), the ``nlpsol`` options shared by
every build, the one call path ``run_solver``, and the guard that turns CasADi's
construction errors into a ``ValueError``."""
from __future__ import annotations

import math
from typing import Callable, Optional, TypeVar

import casadi as ca
import numpy as np

from rodopt.validate import finite_scalar, flag

from . import numeric
from .status import from_ipopt
from .status import make as make_status

#: nlpsol options of every rodopt solver: rodopt computes ∂L/∂p itself (the reactions),
#: so CasADi's lam_p/lam_x post-computation is skipped
NLPSOL_OPTIONS = {"print_time": False, "calc_lam_p": False, "calc_lam_x": False}
#: IPOPT's iteration counter is a C int
MAX_ITER_LIMIT = 2**31 - 1
#: the loosest IPOPT tolerance rodopt accepts: IPOPT's ``tol`` bounds its *scaled* KKT
#: error, and per-edge gradients are O(h), so a loose tol lets the initial guess pass as
#: converged (rodopt's own stationarity check catches what gets through)
MAX_TOL = 1e-4

#: IPOPT options of a solve warm-started from a neighbouring equilibrium of a scene with
#: inequality rows (contact): start the barrier parameter near its final value and keep
#: the start's slacks where they are (with the default mu_init = 0.1 and bound_push =
#: bound_frac = 0.01, which IPOPT also uses for the slacks, an active contact row's slack
#: starts 1e-2 off its bound and a warm step takes ~7 iterations, against 2; measured in
#: benchmarks/contact_warmstart.py)
CONTACT_WARM_START = {"mu_init": 1e-8, "bound_push": 1e-10, "bound_frac": 1e-10,
                      "warm_start_init_point": "yes", "warm_start_bound_push": 1e-10,
                      "warm_start_bound_frac": 1e-10, "warm_start_slack_bound_push": 1e-10,
                      "warm_start_slack_bound_frac": 1e-10, "warm_start_mult_bound_push": 1e-10}

T = TypeVar("T")


#: an NLP (``RodNLP``, ``StackedNLP``) solved more than this many times in a process is
#: rebuilt on CasADi's scalar SX graph (``expand_solver``): its derivatives then run in
#: the SX virtual machine, which halves a warm 3D solve (the 45° bend, N = 12/24/48: IPOPT
#: call 12.8 → 5.7 ms) for ≈ 0.1 s of build, paid only by runs that reuse the NLP
EXPAND_AFTER = 2
#: the largest NLP (variables) that is expanded: bigger graphs cost more to expand than
#: a run of solves would save, and their SX form takes much more memory
EXPAND_LIMIT = 20_000


def expand_solver(nlp, name: str) -> bool:
    """Rebuild ``nlp.solver`` (IPOPT options ``nlp.ipopt``) and ``nlp.post`` from the
    same symbols, expanded to SX (see ``EXPAND_AFTER``); False if ``nlp`` is too large
    or its graph does not expand (it is then left as it was).  Tried once per ``nlp``:
    the answer is kept (a batch of every new K asks again)."""
    if "_expanded" in nlp.__dict__:
        return nlp.__dict__["_expanded"]
    nlp.__dict__["_expanded"] = False
    if nlp.n_var > EXPAND_LIMIT:
        return False
    try:
        solver = ca.nlpsol(name, "ipopt", {"x": nlp.x, "p": nlp.p, "f": nlp.f, "g": nlp.g},
                           {**solver_options(nlp.ipopt), "expand": True})
        post = nlp.post.expand()
    except RuntimeError:  # an MX operation without an SX form: keep the MX graph
        return False
    nlp.solver, nlp.post = solver, post
    nlp.__dict__["_expanded"] = True
    return True


def load_ipopt() -> None:
    """Load CasADi's IPOPT plugin, and with it the OpenBLAS CasADi ships (under MUMPS),
    if this process has not yet: a trivial ``nlpsol`` is built (milliseconds), not solved."""
    x = ca.MX.sym("x")
    ca.nlpsol("rodopt_load", "ipopt", {"x": x, "f": x * x}, solver_options({"print_level": 0, "sb": "yes"}))


def solver_options(ipopt: dict) -> dict:
    """The ``nlpsol`` options for IPOPT options ``ipopt`` (without the ``ipopt.`` prefix)."""
    return {"ipopt": dict(ipopt), **NLPSOL_OPTIONS}


def ipopt_options(tol: float, max_iter: int, verbose: bool, extra: Optional[dict]) -> dict:
    """IPOPT's options for a solve, checked: ``ValueError`` naming the option otherwise."""
    tol = finite_scalar("tol", tol, positive=True)
    if tol > MAX_TOL:
        raise ValueError(f"tol must be in (0, {MAX_TOL:g}] (IPOPT's tolerance on its scaled KKT error; a "
                         f"looser one can accept a point that is not an equilibrium), got {tol:g}")
    if isinstance(max_iter, bool) or not isinstance(max_iter, (int, np.integer)) or not 0 <= max_iter <= MAX_ITER_LIMIT:
        raise ValueError(f"max_iter must be an integer in [0, {MAX_ITER_LIMIT}], got {max_iter!r}")
    flag("verbose", verbose)
    # the watchdog after one shortened step: near convergence the objective's round-off
    # (~1e-14) can exceed the decrease a correct Newton step predicts, and the filter line
    # search then backtracks for 15 iterations to the 'acceptable' level (seen with
    # natural curvature and an end moment); a tentative full step converges in 1–2 more
    opts = {"tol": tol, "acceptable_tol": max(1e-6, tol), "max_iter": int(max_iter),
            "print_level": 5 if verbose else 0, "sb": "yes", "watchdog_shortened_iter_trigger": 1}
    if extra is not None and not isinstance(extra, dict):
        raise ValueError(f"ipopt must be a dict of IPOPT options, got {type(extra).__name__}")
    for k, v in (extra or {}).items():
        if not isinstance(k, str):
            raise ValueError(f"ipopt: option names must be strings, got {k!r}")
        if isinstance(v, float) and not math.isfinite(v):
            raise ValueError(f"ipopt: option {k!r} must be finite, got {v!r}")
        if not isinstance(v, (str, int, float)) or isinstance(v, bool):
            raise ValueError(f"ipopt: option {k!r} must be a number or a string, got {v!r}")
    opts.update(extra or {})
    return opts


def bounds_arrays(lbx: np.ndarray, ubx: np.ndarray, lbg: np.ndarray, ubg: np.ndarray) -> tuple:
    """The four bound vectors as contiguous float arrays (made once per NLP, not per call)."""
    return tuple(np.ascontiguousarray(b, dtype=float).reshape(-1) for b in (lbx, ubx, lbg, ubg))


def run_solver(nlp, x0: np.ndarray, p: np.ndarray, lam_g0: Optional[np.ndarray] = None) -> tuple:
    """One IPOPT call of ``nlp`` (anything with ``solver``, ``bounds``, ``n_var`` and
    ``n_con``) from ``x0`` under parameters ``p``: ``(x, lam_g, ipopt_stats, status)``.

    ``lam_g0``: the constraint multipliers to start from (IPOPT reads them only with
    ``warm_start_init_point = "yes"``).  An IPOPT/CasADi error becomes status ``error``
    with NaN ``x`` (reported, never a crash of the session).  The call goes through a
    CasADi buffer (``rodopt.nlp.numeric.call``), without CasADi's keyword dictionaries
    or DM conversions (≈ 0.5 ms for a 16-point batch's vectors).
    """
    lbx, ubx, lbg, ubg = nlp.bounds
    try:  # through a buffer: no DM conversions (``rodopt.nlp.numeric``); outputs x and lam_g
        (x, lam), ipstats = numeric.call(nlp.solver, [x0, p, lbx, ubx, lbg, ubg, None, lam_g0], (0, 4), stats=True)
    except RuntimeError as exc:
        ipstats = getattr(exc, "ipopt_stats", {})
        status = make_status("error", str(exc).splitlines()[0][:200], ipstats.get("return_status", ""))
        return np.full(nlp.n_var, np.nan), np.zeros(nlp.n_con), ipstats, status
    return x, lam, ipstats, from_ipopt(ipstats.get("return_status", "unknown"))


def guarded_build(make: Callable[[], T]) -> T:
    """Build (or fetch) an NLP; CasADi's construction errors (e.g. an unknown IPOPT
    option) become a ValueError that says so."""
    try:
        return make()
    except RuntimeError as exc:
        lines = [ln for ln in str(exc).splitlines() if ln.strip()]
        raise ValueError("ipopt: building the solver failed (an unknown or invalid IPOPT option?): "
                         + (lines[-1][:300] if lines else "")) from None
