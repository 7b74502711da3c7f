"""Several NLPs of one scene in a single NLP with a block-diagonal Hessian: the
Richardson levels N, 2N, 4N solved by one IPOPT call, paying its fixed cost once."""
from __future__ import annotations

import casadi as ca
import numpy as np

from . import numeric
from .build import PostValues, RodNLP
from .ipopt import bounds_arrays, expand_solver, solver_options
from .parameters import natural_size, shared_size


def stack_layout(stack, levels: list) -> None:
    """Sizes, slices and bounds of the stacked variables and constraints of ``levels``
    (set on ``stack``: a StackedNLP or rodopt.nlp.compiled.CompiledStack)."""
    n = [lv.n_var for lv in levels]
    m = [lv.n_con for lv in levels]
    stack.n_var, stack.n_con = int(sum(n)), int(sum(m))
    stack.x_slices = [slice(a, a + b) for a, b in zip(np.cumsum([0] + n[:-1]), n)]
    stack.g_slices = [slice(a, a + b) for a, b in zip(np.cumsum([0] + m[:-1]), m)]
    for name in ("lbx", "ubx", "lbg", "ubg"):
        setattr(stack, name, np.concatenate([getattr(lv, name) for lv in levels]))
    stack.bounds = bounds_arrays(stack.lbx, stack.ubx, stack.lbg, stack.ubg)


def combine(values: list):
    """Romberg table for an error ``a₂h² + a₃h³ + …``: two levels cancel h², three
    levels h² and h³.  Returns (estimate, last correction) — the correction is signed.
    Plain arithmetic: numpy arrays of the levels' values (``rodopt.nlp.richardson``) or
    CasADi expressions (``rodopt.nlp.fused``)."""
    if len(values) == 2:
        a, b = values
        return b + (b - a) / 3.0, (b - a) / 3.0
    a, b, c = values
    r1 = b + (b - a) / 3.0
    r2 = c + (c - b) / 3.0
    return r2 + (r2 - r1) / 7.0, (c - b) / 3.0 + (r2 - r1) / 7.0


def split_levels(levels: list, v: np.ndarray) -> list:
    """The flat stacked ``post`` output ``v`` as one ``PostValues`` per level."""
    out, k = [], 0
    for lv in levels:
        n = sum(lv.post_sizes)
        out.append(PostValues.split(v[k:k + n], lv.post_sizes))
        k += n
    return out


class StackedNLP:
    """Several resolutions of one scene in a single NLP (block-diagonal Hessian).

    The levels share one parameter symbol and the stacked variables are the concatenation
    of their symbols, so the NLP is one graph (a call node per level would cost 3× in
    ``nlpsol`` construction and 20 % per solve).

    Parameters
    ----------
    structures : list of Structure
    ipopt : dict

    Attributes
    ----------
    levels : list of RodNLP
        One graph per resolution (no solver of their own).
    x, p, f, g, lam_g : casadi.MX
        The stacked symbols and expressions (a ``rodopt.nlp.batch.BatchNLP`` maps the
        solver's functions of them).
    post : casadi.Function
        ``(x, p, lam_g)`` → the flat ``RodNLP.post`` outputs of every level, in order:
        one call for all levels (split by ``post_values``).
    """

    def __init__(self, structures: list, ipopt: dict) -> None:
        sizes = [natural_size(st) for st in structures]
        shared = shared_size(structures[0])
        p = ca.MX.sym("p", shared + sum(sizes))
        # one shared p: the fixed and interior-points blocks, then each level's natural shape
        offsets = shared + np.cumsum([0] + sizes[:-1])
        self.levels = [RodNLP(st, None, p=p, natural_offset=int(o)) for st, o in zip(structures, offsets)]
        stack_layout(self, self.levels)
        # the stacked variables are the concatenation of the levels' own symbols (valid
        # Function inputs): one graph, no call nodes, nothing copied
        self.p = p
        self.x = x = ca.vertcat(*[lv.x for lv in self.levels])
        self.lam_g = lam = ca.vertcat(*[lv.lam_g for lv in self.levels])
        self.f = f = sum(lv.f for lv in self.levels)
        self.g = g = ca.vertcat(*[lv.g for lv in self.levels])
        self.ipopt = ipopt
        self.solver = ca.nlpsol("rodopt_stack", "ipopt", {"x": x, "p": p, "f": f, "g": g},
                                solver_options(ipopt))
        self.post = ca.Function("post", [x, p, lam], [ca.vertcat(*[lv.post_flat for lv in self.levels])])

    def expand(self) -> bool:
        """Rebuild the solver and ``post`` on the SX graph (``rodopt.nlp.ipopt.EXPAND_AFTER``:
        the cache does it for an NLP that is reused); False if not done."""
        return expand_solver(self, "rodopt_stack")

    def post_values(self, x: np.ndarray, p: np.ndarray, lam_g: np.ndarray) -> list:
        """``PostValues`` of every level, by one CasADi call."""
        return split_levels(self.levels, numeric.call(self.post, [x, p, lam_g])[0])
