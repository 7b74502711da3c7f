"""Natural-parameter continuation that stays on one branch of equilibria.

The references follow the branch continuous from the unloaded state. A Newton (solve_bvp)
step started from the previous solution can land on another branch when the step is too
large (e.g. jump over a fold to an unstable equilibrium); every step here is therefore
accepted only if the tangent angle moved by at most ``max_jump`` radians anywhere, else
the step is halved (and grown again by 1.5 after a success).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from ._results import Array

Guess = tuple[Callable[[Array], Array], Any]


def follow(solve: Callable[[float, Guess], Guess], target: float, guess: Guess, L: float,
           first_step: float, max_step: float, max_jump: float = 0.5) -> Guess:
    """Continue ``solve(load, guess) -> (theta, extra)`` from load 0 to ``target``.

    ``guess = (theta, extra)`` holds the tangent angle ``theta(s)`` on ``[0, L]`` (and any
    extra start data, e.g. a force guess) at load 0. Returns the pair at ``target``
    (``target`` may be negative). Raises RuntimeError if the step falls below
    ``1e-4 |target|``.
    """
    s = np.linspace(0.0, L, 101)
    sign, target = (1.0 if target >= 0 else -1.0), abs(target)
    done, h = 0.0, min(first_step, target)
    theta_old = np.asarray(guess[0](s))
    while done < target:
        nxt = min(target, done + h)
        try:
            new = solve(sign * nxt, guess)
            theta_new = np.asarray(new[0](s))
            ok = bool(np.max(np.abs(theta_new - theta_old)) <= max_jump)
        except RuntimeError:
            ok = False
        if ok:
            done, guess, theta_old, h = nxt, new, theta_new, min(max_step, 1.5 * h)
        else:
            h *= 0.5
            if h < 1e-4 * target:
                raise RuntimeError("continuation failed: the step fell below 1e-4 of the load")
    return guess
