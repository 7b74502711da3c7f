"""Input checks shared by the scene dataclasses and the solver options: every failure is
a ``ValueError`` that names the field and says what was expected."""
from __future__ import annotations

import math
import numbers
from typing import Sequence, Tuple

import numpy as np

#: a 3-vector as the scene dataclasses hold it (what ``vector3`` returns)
Vec3 = Tuple[float, float, float]


def finite_scalar(name: str, value: float, *, positive: bool = False) -> float:
    """Return ``value`` as a float, or raise ``ValueError`` naming ``name``.

    Only real numbers are accepted: a string (``"1.0"``) or a bool (``True``) is an
    error, not a number.
    """
    if value.__class__ is not float and value.__class__ is not int:  # (a bool's class is bool)
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
            raise ValueError(f"{name} must be a real number, got {value!r}")
    try:
        v = float(value)
    except (TypeError, ValueError, OverflowError):
        raise ValueError(f"{name} must be a real number, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {v!r}")
    if positive and v <= 0.0:
        raise ValueError(f"{name} must be > 0, got {v!r}")
    return v


def vector3(name: str, value: Sequence[float], *, unit: bool = False) -> Vec3:
    """Return a 3-vector as a tuple of floats (normalised if ``unit``).

    Accepts 2-vectors for planar input (z = 0).  Raises ``ValueError`` naming ``name``
    for a wrong shape, non-numbers, non-finite entries, or a zero vector where a direction
    is needed.
    """
    if type(value) is tuple and len(value) == 3 and not unit:  # the commonest case: three floats
        x, y, z = value
        if (type(x) is float and type(y) is float and type(z) is float
                and math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
            return value
    if (isinstance(value, tuple) and len(value) in (2, 3)
            and all(v.__class__ is float or v.__class__ is int
                    or (isinstance(v, (float, int)) and not isinstance(v, bool)) for v in value)):
        try:
            v = tuple(map(float, value)) + ((0.0,) if len(value) == 2 else ())
        except OverflowError:  # a huge int: the checks below say what is wrong
            v = (math.inf,)
        if all(math.isfinite(x) for x in v):  # the common case, without numpy
            if not unit:
                return v
            big = max(abs(x) for x in v)
            if big > 0.0:
                w = tuple(x / big for x in v)  # scale first, as below
                n = math.hypot(*w)
                return (w[0] / n, w[1] / n, w[2] / n)
    if isinstance(value, (str, bytes)):
        raise ValueError(f"{name} must be a sequence of 2 or 3 real numbers, got {value!r}")
    try:
        a = np.asarray(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a sequence of 2 or 3 real numbers, got {value!r}") from None
    if a.ndim != 1 or a.dtype.kind not in "iuf":
        raise ValueError(f"{name} must be a flat sequence of 2 or 3 real numbers, got {value!r}")
    a = a.astype(float)
    if a.size == 2:
        a = np.append(a, 0.0)
    if a.size != 3:
        raise ValueError(f"{name} must have 2 or 3 components, got {a.size}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite, got {tuple(float(x) for x in a)}")
    if unit:
        big = float(np.max(np.abs(a)))
        if big == 0.0:
            raise ValueError(f"{name} must be a nonzero direction, got {tuple(float(x) for x in a)}")
        a = a / big  # scale first: the norm of (1e200, 1e200, 0) overflows
        a = a / float(np.linalg.norm(a))
    return (float(a[0]), float(a[1]), float(a[2]))


def choice(name: str, value: str, allowed: Sequence[str]) -> str:
    """Check that ``value`` is one of ``allowed``."""
    if not isinstance(value, str) or value not in allowed:
        raise ValueError(f"{name} must be one of {', '.join(map(repr, allowed))}; got {value!r}")
    return value


def flag(name: str, value) -> bool:
    """Check that ``value`` is a bool (``"no"`` is not False)."""
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name} must be True or False, got {value!r}")
    return bool(value)


def integer(name: str, value, *, minimum: int = 0) -> int:
    """``value`` as an int ≥ ``minimum`` (not a bool, not a float), else ``ValueError``
    naming the field."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise ValueError(f"{name} must be an integer ≥ {minimum}, got {value!r}")
    return int(value)
