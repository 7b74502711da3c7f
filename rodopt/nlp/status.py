"""IPOPT's return status mapped, in one place, to rodopt's own small set of statuses,
each with a message that says what to try next."""
from __future__ import annotations

from dataclasses import dataclass

#: rodopt statuses; only ``converged`` is a success.
STATUSES = ("converged", "inaccurate", "max_iter", "infeasible", "diverged", "failed",
            "invalid_number", "interrupted", "time_limit", "error", "mixed_branches")

_ADVICE = {
    "converged": "converged: the KKT conditions hold to the requested tolerance",
    "inaccurate": ("IPOPT stopped at its 'acceptable' level, not the requested tolerance: "
                   "raise max_iter, loosen tol, or start from a nearby solution (initial=...)"),
    "infeasible_point": ("IPOPT reported success but the returned point violates the constraints "
                         "beyond rodopt's check (rodopt.assemble.FEASIBILITY_TOL): tighten tol or "
                         "refine N; reported as status 'inaccurate'"),
    "not_stationary": ("IPOPT reported success but the returned point is not stationary in rodopt's "
                       "own scaling (the residual of the equilibrium equations is not small against "
                       "the forces acting; rodopt.nlp.assemble.STATIONARITY_RTOL): tighten tol; "
                       "reported as status 'inaccurate'"),
    "unrepresentable": ("IPOPT reported success but the returned nodes lie so far from the origin that "
                        "double precision cannot hold the constraints there to rodopt's feasibility "
                        "tolerance (rodopt.nlp.assemble.FEASIBILITY_TOL) — typically a support sliding "
                        "along a line no load pushes along (a zero mode), along which the rod drifted: "
                        "hold that support or load it along its slide; reported as status 'inaccurate'"),
    "not_asymptotic": ("the Richardson levels are too coarse to extrapolate (an extrapolated elastic "
                       "energy, which cannot be negative, is): refine N; reported as status 'inaccurate'"),
    "mixed_branches": ("the Richardson levels converged to different equilibria (their difference "
                       "is not the O(h²) of one branch), so no extrapolation is made: solve without "
                       "richardson, refine N, or start from a solution of the branch you want "
                       "(initial=...), which seeds every level"),
    "max_iter": ("maximum iterations reached: raise max_iter, or solve by continuation from a "
                 "smaller load (rodopt.continuation) and pass the previous result as initial="),
    "infeasible": ("IPOPT found the constraints locally infeasible: check that the supports can be "
                   "reached by a rod of this length, or give a better initial guess (initial=...)"),
    "diverged": ("the iterates diverged: the scene may have no equilibrium (e.g. an unbounded load "
                 "direction); check the supports and loads"),
    "failed": ("IPOPT could not make progress (restoration failed or the step became too small): "
               "try another initial guess, a finer N, or continuation from an easier scene"),
    "invalid_number": ("a NaN or Inf appeared in the energy or its derivatives — typically a 180° "
                       "turn between adjacent edges (twist or tan² bending undefined): refine N or "
                       "start from a smoother initial guess"),
    "interrupted": "the solve was interrupted (Ctrl-C or a callback); nothing was lost but this solve",
    "time_limit": "the time limit was reached: raise max_wall_time or reduce N",
    "error": "IPOPT raised an internal error; see the message for details",
}

_IPOPT = {
    "Solve_Succeeded": "converged",
    "Solved_To_Acceptable_Level": "inaccurate",
    "Feasible_Point_Found": "inaccurate",
    "Maximum_Iterations_Exceeded": "max_iter",
    "Infeasible_Problem_Detected": "infeasible",
    "Not_Enough_Degrees_Of_Freedom": "infeasible",
    "Diverging_Iterates": "diverged",
    "Restoration_Failed": "failed",
    "Search_Direction_Becomes_Too_Small": "failed",
    "Error_In_Step_Computation": "failed",
    "Invalid_Number_Detected": "invalid_number",
    "User_Requested_Stop": "interrupted",
    "Maximum_CpuTime_Exceeded": "time_limit",
    "Maximum_WallTime_Exceeded": "time_limit",
}


@dataclass(frozen=True)
class Status:
    """A rodopt status: ``name`` is one of ``STATUSES``; ``success`` only for converged."""

    name: str
    message: str
    ipopt: str

    @property
    def success(self) -> bool:
        return self.name == "converged"


def from_ipopt(return_status: str, detail: str = "") -> Status:
    """Map IPOPT's ``return_status`` string to a ``Status``."""
    name = _IPOPT.get(return_status, "error")
    msg = _ADVICE[name] + (f" ({detail})" if detail else "") + f" [IPOPT: {return_status}]"
    return Status(name, msg, return_status)


def make(name: str, detail: str = "", ipopt: str = "") -> Status:
    """A status decided by rodopt itself (e.g. a post-check that failed); advice keys that
    are not statuses (``infeasible_point``) map to the status ``inaccurate``."""
    if name not in _ADVICE:
        raise ValueError(f"unknown status {name!r}")
    status = name if name in STATUSES else "inaccurate"
    return Status(status, _ADVICE[name] + (f" ({detail})" if detail else "")
                  + (f" [IPOPT: {ipopt}]" if ipopt else ""), ipopt)
