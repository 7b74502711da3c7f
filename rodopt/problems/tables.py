"""The tables of a problem file as scene objects: values checked against the allowed keys
and evaluated in the file's parameters (``Evaluator``), supports, loads, interior supports
and obstacles, each error naming the file and the key."""
from __future__ import annotations

from pathlib import Path
from typing import Any

from rodopt.scene import Clamp, Cylinder, Free, Pin, Plane, PointLoad, PointSupport, Sphere, UniformLoad

from . import _expr

#: [[loads]]: type = "uniform" (default) or "point"
LOAD_KEYS = {"uniform": {"type", "force_per_length"}, "point": {"type", "at", "force"}}
SUPPORT_POINT_KEYS = {"at", "position", "slide"}
OBSTACLE_KEYS = {"plane": {"type", "point", "normal"},
                 "cylinder": {"type", "point", "axis", "radius", "inside"},
                 "sphere": {"type", "center", "radius", "inside"}}
SUPPORT_KEYS = {"clamp": {"type", "position", "tangent", "normal", "turns", "slide", "force", "form", "torque"},
                "pin": {"type", "position", "slide", "force"},
                "free": {"type", "force", "moment", "moment_kind", "arm"}}


class Evaluator:
    """Evaluates values of one file against its parameters, naming file and key."""

    def __init__(self, path: Path, params: dict[str, float]) -> None:
        self.path, self.params = path, params

    def where(self, key: str) -> str:
        """``"file.toml: key"``, the start of every message about ``key``."""
        return f"{self.path.name}: {key}"

    def scalar(self, key: str, v) -> float:
        """A number, or an expression string in the file's parameters, as a float."""
        if isinstance(v, bool):
            raise ValueError(f"{self.where(key)}: expected a number or an expression, got {v!r}")
        if isinstance(v, (int, float)):
            return float(v)
        if isinstance(v, str):
            return _expr.evaluate(v, self.params, self.where(key))
        raise ValueError(f"{self.where(key)}: expected a number or an expression string, "
                         f"got {type(v).__name__}")

    def vector(self, key: str, v) -> tuple:
        """A list of numbers or expressions as a tuple of floats."""
        if not isinstance(v, list):
            raise ValueError(f"{self.where(key)}: expected a list of 2 or 3 numbers, got {v!r}")
        return tuple(self.scalar(f"{key}[{i}]", x) for i, x in enumerate(v))

    def table(self, key: str, t, allowed: set) -> dict:
        """``t`` itself, checked to be a table whose keys are all in ``allowed``."""
        if not isinstance(t, dict):
            raise ValueError(f"{self.where(key)}: expected a table, got {type(t).__name__}")
        bad = sorted(set(t) - allowed)
        if bad:
            raise ValueError(f"{self.where(key)}: unknown key {bad[0]!r} "
                             f"(expected one of: {', '.join(sorted(allowed))})")
        return t


def support_entry(ev: Evaluator, key: str, t) -> Any:
    """A ``[start]`` / ``[end]`` table: a ``Clamp``, ``Pin`` or ``Free`` (``type``) of its fields."""
    if not isinstance(t, dict) or "type" not in t:
        raise ValueError(f"{ev.where(key)}: expected a table with type = 'clamp' | 'pin' | 'free'")
    kind = t["type"]
    if not isinstance(kind, str) or kind not in SUPPORT_KEYS:
        raise ValueError(f"{ev.where(key + '.type')}: expected 'clamp', 'pin' or 'free', got {kind!r}")
    ev.table(key, t, SUPPORT_KEYS[kind])
    kw = {}
    for k, v in t.items():
        if k == "type":
            continue
        if k == "form":
            if not isinstance(v, str):
                raise ValueError(f"{ev.where(key + '.form')}: expected 'node' or 'edge', got {v!r}")
            kw[k] = v
        elif k == "moment_kind":
            if not isinstance(v, str):
                raise ValueError(f"{ev.where(key + '.moment_kind')}: expected 'semi-tangential', got {v!r}")
            kw[k] = v
        elif k == "moment" and isinstance(v, list):  # a semi-tangential moment (mx, my, mz)
            kw[k] = ev.vector(f"{key}.{k}", v)
        elif k in ("turns", "moment", "torque"):
            kw[k] = ev.scalar(f"{key}.{k}", v)
        else:
            kw[k] = ev.vector(f"{key}.{k}", v)
    cls = {"clamp": Clamp, "pin": Pin, "free": Free}[kind]
    try:
        return cls(**kw)
    except ValueError as exc:
        raise ValueError(f"{ev.where(key)}: {exc}") from None


def number_pair(ev: Evaluator, key: str, v: list) -> tuple:
    """Two numbers (e.g. anisotropic bending stiffnesses), evaluated."""
    if len(v) != 2:
        raise ValueError(f"{ev.where(key)}: expected a pair of numbers, got {v!r}")
    return tuple(ev.scalar(f"{key}[{i}]", x) for i, x in enumerate(v))


def array_of_tables(path, data: dict, key: str) -> list:
    """The ``[[key]]`` entries of a file (empty if absent), checked to be an array."""
    t = data.get(key, [])
    if not isinstance(t, list):
        raise ValueError(f"{path.name}: {key}: expected an array of tables [[{key}]]")
    return t


def load_entry(ev: Evaluator, key: str, t) -> Any:
    """A ``[[loads]]`` entry: ``type = "uniform"`` (default, force_per_length) or
    ``"point"`` (at, force)."""
    if not isinstance(t, dict):
        raise ValueError(f"{ev.where(key)}: expected a table")
    kind = t.get("type", "uniform")
    if not isinstance(kind, str) or kind not in LOAD_KEYS:
        raise ValueError(f"{ev.where(key + '.type')}: expected 'uniform' or 'point', got {kind!r}")
    ev.table(key, t, LOAD_KEYS[kind])
    try:
        if kind == "uniform":
            return UniformLoad(ev.vector(f"{key}.force_per_length", t.get("force_per_length", [0, 0, 0])))
        return PointLoad(at=ev.scalar(f"{key}.at", t.get("at", 0.0)),
                         force=ev.vector(f"{key}.force", t.get("force", [0, 0, 0])))
    except ValueError as exc:
        raise ValueError(f"{ev.where(key)}: {exc}") from None


def point_support_entry(ev: Evaluator, key: str, t) -> PointSupport:
    """A ``[[supports]]`` entry: an interior ``PointSupport`` (at, position, slide)."""
    ev.table(key, t, SUPPORT_POINT_KEYS)
    try:
        return PointSupport(at=ev.scalar(f"{key}.at", t.get("at", 0.0)),
                            position=ev.vector(f"{key}.position", t.get("position", [0, 0, 0])),
                            slide=ev.vector(f"{key}.slide", t["slide"]) if "slide" in t else None)
    except ValueError as exc:
        raise ValueError(f"{ev.where(key)}: {exc}") from None


def obstacle_entry(ev: Evaluator, key: str, t) -> Any:
    """An ``[[obstacles]]`` entry: type = "plane" | "cylinder" | "sphere"."""
    if not isinstance(t, dict) or not isinstance(t.get("type"), str) or t["type"] not in OBSTACLE_KEYS:
        raise ValueError(f"{ev.where(key + '.type')}: expected 'plane', 'cylinder' or 'sphere'")
    kind = t["type"]
    ev.table(key, t, OBSTACLE_KEYS[kind])
    kw = {}
    for k, v in t.items():
        if k == "type":
            continue
        if k == "inside":
            if not isinstance(v, bool):
                raise ValueError(f"{ev.where(key + '.inside')}: expected true or false, got {v!r}")
            kw[k] = v
        elif k == "radius":
            kw[k] = ev.scalar(f"{key}.radius", v)
        else:
            kw[k] = ev.vector(f"{key}.{k}", v)
    try:
        return {"plane": Plane, "cylinder": Cylinder, "sphere": Sphere}[kind](**kw)
    except ValueError as exc:
        raise ValueError(f"{ev.where(key)}: {exc}") from None
