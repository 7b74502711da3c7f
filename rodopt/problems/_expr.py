"""Arithmetic expressions in problem files, evaluated without ``eval``: numbers,
parameter names, ``+ - * / **``, unary minus, and a few functions."""
from __future__ import annotations

import ast
import math
import operator

_BIN = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul,
        ast.Div: operator.truediv, ast.Pow: operator.pow}
_UNARY = {ast.USub: operator.neg, ast.UAdd: operator.pos}
FUNCTIONS = {"sin": math.sin, "cos": math.cos, "tan": math.tan, "sqrt": math.sqrt,
             "exp": math.exp, "log": math.log, "abs": abs, "radians": math.radians,
             "degrees": math.degrees, "atan2": math.atan2, "asin": math.asin,
             "acos": math.acos, "atan": math.atan}
CONSTANTS = {"pi": math.pi, "e": math.e}


def evaluate(text: str, names: dict[str, float], where: str) -> float:
    """Value of the expression ``text`` with parameters ``names``.

    Raises ``ValueError`` mentioning ``where`` (file and key) for syntax errors, unknown
    names, disallowed constructs, or a non-finite result.
    """
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError:
        raise ValueError(f"{where}: cannot parse expression {text!r}") from None

    def ev(node):
        if isinstance(node, ast.Expression):
            return ev(node.body)
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) \
                and not isinstance(node.value, bool):
            return float(node.value)
        if isinstance(node, ast.Name):
            if node.id in names:
                return float(names[node.id])
            if node.id in CONSTANTS:
                return CONSTANTS[node.id]
            raise ValueError(f"{where}: unknown name {node.id!r} in {text!r} "
                             f"(parameters: {', '.join(sorted(names)) or 'none'})")
        if isinstance(node, ast.BinOp) and type(node.op) in _BIN:
            return _BIN[type(node.op)](ev(node.left), ev(node.right))
        if isinstance(node, ast.UnaryOp) and type(node.op) in _UNARY:
            return _UNARY[type(node.op)](ev(node.operand))
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) \
                and node.func.id in FUNCTIONS and not node.keywords:
            args = [ev(a) for a in node.args]
            try:
                return float(FUNCTIONS[node.func.id](*args))
            except (ValueError, TypeError) as exc:
                raise ValueError(f"{where}: cannot evaluate {text!r}: {exc}") from None
        raise ValueError(f"{where}: {text!r} is not a plain arithmetic expression "
                         f"(allowed: numbers, parameters, + - * / **, {', '.join(FUNCTIONS)})")

    try:
        value = ev(tree)
    except (ZeroDivisionError, OverflowError, TypeError) as exc:
        raise ValueError(f"{where}: cannot evaluate {text!r}: {exc}") from None
    if not math.isfinite(value):
        raise ValueError(f"{where}: {text!r} evaluates to {value}")
    return value
