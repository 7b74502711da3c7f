"""Distance of a discrete equilibrium from a continuum reference."""
from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np


@dataclass(frozen=True)
class Comparison:
    """Errors of a result against a continuum reference.

    Attributes
    ----------
    energy_error : float
        ``|E_N − E|``, in energy units.
    energy_relative : float
        ``|E_N − E| / max(|E|, B/L)``.
    shape_error : float
        ``max_i |x_i − u(s_i)|`` over the nodes at their arc lengths, in length units.
    tip_error : float
        ``|x_N − u(L)|``.
    reaction_errors : dict
        ``"start.force"``, ``"start.moment"``, ... → norm of the difference, for each
        support that both the result and the reference report.
    """

    energy_error: float
    energy_relative: float
    shape_error: float
    tip_error: float
    reaction_errors: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        return asdict(self)


def compare(result, reference) -> Comparison:
    """Errors of ``result`` (a ``Result``) against ``reference`` (a continuum solution
    with ``energy``, ``shape(s)``, ``tip`` and ``reactions``)."""
    L, B = result.scene.rod.length, result.scene.rod.B2
    u = np.asarray(reference.shape(result.arclengths))
    shape_err = float(np.max(np.linalg.norm(result.positions - u, axis=1)))
    tip_err = float(np.linalg.norm(result.positions[-1] - np.asarray(reference.tip)))
    e_err = float(abs(result.energy - reference.energy))
    e_rel = e_err / max(abs(reference.energy), B / L)
    errs = {}
    ref_r = getattr(reference, "reactions", {}) or {}
    for name, r in result.reactions.items():
        if name in ref_r:
            errs[f"{name}.force"] = float(np.linalg.norm(r.force - np.asarray(ref_r[name]["force"])))
            errs[f"{name}.moment"] = float(np.linalg.norm(r.moment - np.asarray(ref_r[name]["moment"])))
    return Comparison(energy_error=e_err, energy_relative=e_rel, shape_error=shape_err,
                      tip_error=tip_err, reaction_errors=errs)
