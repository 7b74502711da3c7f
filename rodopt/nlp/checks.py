"""The fixed scales of rodopt's own checks of an NLP point (``rodopt.nlp.assemble``, and
the same checks written in CasADi, ``rodopt.nlp.fused``)."""
from __future__ import annotations

import numpy as np

from .parameters import param_slices

#: the parameters that are forces and moments (a point's force scale, see
#: ``rodopt.nlp.assemble.STATIONARITY_RTOL``)
FORCE_PARAMS = ("force_s", "force_e", "moment_e", "load")
#: their entries in the parameter vector
FORCE_INDEX = np.concatenate([np.arange(param_slices()[k].start, param_slices()[k].stop) for k in FORCE_PARAMS])
#: ten machine epsilons: the round-off unit of the stationarity check
EPS10 = 10.0 * np.finfo(float).eps


def bound_flags(nlp) -> tuple:
    """Whether ``nlp`` has a finite variable bound, and constraint rows (computed once
    per NLP: the checks run at every point of a sweep)."""
    flags = nlp.__dict__.get("_bound_flags")
    if flags is None:
        flags = nlp.__dict__["_bound_flags"] = (bool(np.isfinite(nlp.lbx).any() or np.isfinite(nlp.ubx).any()),
                                                len(nlp.lbg) > 0)
    return flags
