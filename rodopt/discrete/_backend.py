"""Array primitives that work on numpy arrays (batched along the first axes, vectors in
the last axis) and on CasADi symbols (3×1 columns), so the energy is written once and
unit-tested in numpy, then reused symbolically."""
from __future__ import annotations

import casadi as ca
import numpy as np

_CASADI = (ca.SX, ca.MX, ca.DM)


def symbolic(*args) -> bool:
    """True if any argument is a CasADi matrix."""
    return any(isinstance(a, _CASADI) for a in args)


def dot(a, b):
    """Inner product over the vector axis."""
    if symbolic(a, b):
        return ca.dot(a, b)
    return np.sum(np.asarray(a) * np.asarray(b), axis=-1)


def cross(a, b):
    """Cross product over the vector axis (numpy: written out, ~6 µs against
    ``np.cross``'s ~20 µs of overhead per call)."""
    if symbolic(a, b):
        return ca.cross(a, b)
    a, b = np.asarray(a), np.asarray(b)
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def scale(s, v):
    """Scalar (per vector) times vector."""
    if symbolic(s, v):
        return s * v
    return np.asarray(s)[..., None] * np.asarray(v)


def atan2(y, x):
    return ca.atan2(y, x) if symbolic(y, x) else np.arctan2(y, x)


def cos(x):
    return ca.cos(x) if symbolic(x) else np.cos(x)


def sin(x):
    return ca.sin(x) if symbolic(x) else np.sin(x)
