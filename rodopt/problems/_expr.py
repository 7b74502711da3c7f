"""Arithmetic expressions in problem files, evaluated without ``eval``: numbers,
parameter names, ``+ - * / **``, unary minus, and a few functions.

Expressions are limited to ``MAX_LENGTH`` characters and ``MAX_DEPTH`` levels of nesting
(an arbitrarily long or deep expression would otherwise exhaust the parser's memory or
Python's recursion limit), and every intermediate value must be a real number."""
from __future__ import annotations

import ast
import math
import operator

from rodopt.references import complete_e, complete_k

_BIN = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul,
        ast.Div: operator.truediv, ast.Pow: operator.pow}
_UNARY = {ast.USub: operator.neg, ast.UAdd: operator.pos}

FUNCTIONS = {"sin": math.sin, "cos": math.cos, "tan": math.tan, "sqrt": math.sqrt,
             "exp": math.exp, "log": math.log, "abs": abs, "radians": math.radians,
             "degrees": math.degrees, "atan2": math.atan2, "asin": math.asin,
             "acos": math.acos, "atan": math.atan,
             # complete elliptic integrals of parameter m = k² (Carlson forms, not scipy's
             # ellipk: the references' own, tested against mpmath)
             "ellipk": lambda m: complete_k(m), "ellipe": lambda m: complete_e(m)}
CONSTANTS = {"pi": math.pi, "e": math.e}
#: the longest expression accepted, in characters
MAX_LENGTH = 1000
#: the deepest nesting accepted, counted in the syntax tree (``-(a + b*c)`` has depth 5:
#: the expression, ``-``, ``+``, ``*`` and a name; a sum of n terms has depth n + 1)
MAX_DEPTH = 100


def _depth(tree: ast.AST) -> int:
    """Depth of the syntax tree, computed without recursion."""
    deepest, stack = 0, [(tree, 1)]
    while stack:
        node, d = stack.pop()
        deepest = max(deepest, d)
        stack.extend((child, d + 1) for child in ast.iter_child_nodes(node)
                     if not isinstance(child, (ast.operator, ast.unaryop, ast.expr_context)))
    return deepest


def _real(value, text: str, where: str) -> float:
    if isinstance(value, complex):
        raise ValueError(f"{where}: {text!r} is not a real number (an intermediate value is "
                         f"complex, {value!r}: e.g. a negative number to a fractional power)")
    return value


def evaluate(text: str, names: dict[str, float], where: str) -> float:
    """Value of the expression ``text`` with parameters ``names``.

    Raises ``ValueError`` mentioning ``where`` (file and key) for syntax errors, unknown
    names, disallowed constructs, an expression longer than ``MAX_LENGTH`` characters or
    nested deeper than ``MAX_DEPTH``, a complex or a non-finite result.
    """
    if len(text) > MAX_LENGTH:
        raise ValueError(f"{where}: expression of {len(text)} characters is too long "
                         f"(at most {MAX_LENGTH}): {text[:40]!r}...")
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except (SyntaxError, RecursionError, MemoryError):
        raise ValueError(f"{where}: cannot parse expression {text!r}") from None
    if _depth(tree) > MAX_DEPTH:
        raise ValueError(f"{where}: expression nested too deeply (more than {MAX_DEPTH} levels): "
                         f"{text[:40]!r}...")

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
            return _real(_BIN[type(node.op)](ev(node.left), ev(node.right)), text, where)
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
    except (ZeroDivisionError, OverflowError, TypeError, RecursionError) as exc:
        raise ValueError(f"{where}: cannot evaluate {text!r}: {exc}") from None
    if not math.isfinite(value):
        raise ValueError(f"{where}: {text!r} evaluates to {value}")
    return value
