"""Errors against the continuum reference over a sequence of N, with fitted orders."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Optional, Sequence

import numpy as np

from rodopt.analysis.continuation import progress_bar

DEFAULT_NS = (25, 50, 100, 200, 400)
QUANTITIES = ("energy", "shape", "tip", "reaction")


def check_Ns(Ns, name: str = "Ns") -> list:
    """``Ns`` as a list of ints, or ``ValueError`` naming ``name`` unless they are at least
    two positive integers in strictly increasing order (a fitted order needs distinct N;
    repeated N would fit a slope to one point)."""
    try:
        values = list(Ns)
    except TypeError:
        raise ValueError(f"{name} must be a sequence of integers, got {Ns!r}") from None
    for n in values:
        if isinstance(n, (bool, np.bool_)) or not isinstance(n, (int, np.integer)) or n < 1:
            raise ValueError(f"{name} must be positive integers, got {n!r} in {values!r}")
    values = [int(n) for n in values]
    if len(values) < 2:
        raise ValueError(f"{name} needs at least 2 distinct values to fit an order, got {values!r}")
    bad = next((i for i in range(1, len(values)) if values[i] <= values[i - 1]), None)
    if bad is not None:
        what = "repeats" if values[bad] == values[bad - 1] else "is smaller than the one before it"
        raise ValueError(f"{name} must be strictly increasing, but {values[bad]} {what} "
                         f"(got {', '.join(map(str, values))})")
    return values


def fitted_order(Ns: Sequence[int], errors: Sequence[float]) -> float:
    """Minus the least-squares slope of log(error) against log(N) (nan if < 2 points)."""
    e = np.asarray(errors, float)
    n = np.asarray(Ns, float)
    ok = np.isfinite(e) & (e > 0)
    if ok.sum() < 2:
        return float("nan")
    return -float(np.polyfit(np.log(n[ok]), np.log(e[ok]), 1)[0])


@dataclass
class ConvergenceTable:
    """Errors of one problem at several N.

    Attributes
    ----------
    problem : str
    Ns : list of int
    errors : dict
        ``"energy" | "shape" | "tip" | "reaction"`` → list of errors (reaction: the largest
        force/moment difference over the supports).
    iterations, seconds : list
        IPOPT iterations and solve seconds per N.
    statuses : list of str
    orders : dict
        Fitted order per quantity.
    """

    problem: str
    Ns: list
    errors: dict
    iterations: list
    seconds: list
    statuses: list
    orders: dict = field(default_factory=dict)

    @property
    def all_success(self) -> bool:
        return all(s == "converged" for s in self.statuses)

    def as_dict(self) -> dict:
        return {"problem": self.problem, "Ns": self.Ns, "errors": self.errors,
                "orders": self.orders, "iterations": self.iterations,
                "seconds": self.seconds, "statuses": self.statuses}

    def render(self, markdown: bool = False) -> str:
        head = ["N", "energy err", "shape err", "tip err", "reaction err", "iter", "solve s", "status"]
        rows = []
        for i, N in enumerate(self.Ns):
            rows.append([str(N)] + [f"{self.errors[q][i]:.3e}" for q in QUANTITIES]
                        + [str(self.iterations[i]), f"{self.seconds[i]:.4f}", self.statuses[i]])
        rows.append(["order"] + [f"{self.orders[q]:.2f}" for q in QUANTITIES] + ["", "", ""])
        if markdown:
            lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
            lines += ["| " + " | ".join(r) + " |" for r in rows]
            return "\n".join(lines)
        w = [max(len(head[j]), *(len(r[j]) for r in rows)) for j in range(len(head))]
        def fmt(r):
            return "  ".join(c.rjust(w[j]) for j, c in enumerate(r))
        return "\n".join([f"{self.problem}", fmt(head)] + [fmt(r) for r in rows])


def convergence_table(problem, Ns: Optional[Sequence[int]] = None, progress: bool | Callable = False,
                      **solve_options) -> ConvergenceTable:
    """Solve ``problem`` (a ``rodopt.problems.Problem``) at each N and compare.

    ``Ns`` (default ``DEFAULT_NS``) must be at least two strictly increasing positive
    integers (``ValueError`` otherwise, before anything is solved).  Unless an initial
    guess is given (by the caller or the problem file), each N after the first starts
    from the last converged N's result, so the table follows one branch: a default start
    can land on different equilibria at N and 2N, and their errors would not measure the
    order.

    ``progress``: True draws a tqdm bar on stderr (a step per N, shown once the table has
    taken a second); a callable gets ``(Ns done, len(Ns))`` after each N.  Default:
    nothing printed.
    """
    Ns = check_Ns(DEFAULT_NS if Ns is None else Ns)
    errs = {q: [] for q in QUANTITIES}
    its, secs, stats = [], [], []
    bar = progress_bar(progress, len(Ns), problem.name, unit="N", delay=1.0)
    follow = "initial" not in solve_options and problem.solve_options.get("initial", "default") == "default"
    prev = None
    for i, N in enumerate(Ns):
        opts = dict(solve_options) if prev is None else {**solve_options, "initial": prev}
        res = problem.solve(N, **opts)
        if follow and res.success:
            prev = res
        stats.append(res.status)
        its.append(res.stats.iterations)
        secs.append(res.stats.solve_seconds)
        if res.success:
            c = problem.compare(res)
            errs["energy"].append(c.energy_error)
            errs["shape"].append(c.shape_error)
            errs["tip"].append(c.tip_error)
            errs["reaction"].append(max(c.reaction_errors.values(), default=float("nan")))
        else:
            for q in QUANTITIES:
                errs[q].append(float("nan"))
        if bar is not None:
            bar.set_postfix_str(f"N={N} {res.status}", refresh=False)
            bar.update(1)
        elif callable(progress):
            progress(i + 1, len(Ns))
    if bar is not None:
        bar.close()
    orders = {q: fitted_order(Ns, errs[q]) for q in QUANTITIES}
    return ConvergenceTable(problem.name, Ns, errs, its, secs, stats, orders)
