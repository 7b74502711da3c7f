"""The layout is checked, not hoped for: no import cycles between rodopt's modules, no
private name used outside its own subpackage, and the layers of ``pyproject.toml``
(import-linter, also run by ``.ci/run``) kept."""
from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import grimp

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "rodopt"


def _graph() -> dict:
    g = grimp.build_graph("rodopt", include_external_packages=False)
    return {m: set(g.find_modules_directly_imported_by(m)) for m in g.modules}


def _cycles(edges: dict) -> list:
    """Strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in edges.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    sys.setrecursionlimit(max(sys.getrecursionlimit(), 10_000))
    for v in sorted(edges):
        if v not in index:
            visit(v)
    return out


def test_no_import_cycles():
    assert _cycles(_graph()) == []


def test_cycle_finder_finds_a_cycle():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def _subpackage(module: str) -> str:
    """The folder a module lives in (``rodopt`` for the top-level modules)."""
    return module.rsplit(".", 1)[0]


def _module_of(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _private_imports() -> list:
    bad = []
    for path in sorted(PACKAGE.rglob("*.py")):
        mod = _module_of(path)
        here = mod if path.name == "__init__.py" else _subpackage(mod)
        for node in ast.walk(ast.parse(path.read_text())):
            if not isinstance(node, ast.ImportFrom):
                continue
            if node.level:
                base = here.split(".")
                base = base[: len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if not target.startswith("rodopt"):
                continue
            for alias in node.names:
                full = f"{target}.{alias.name}"
                private = [p for p in full.split(".") if p.startswith("_") and not p.startswith("__")]
                if not private:
                    continue
                owner = full.split("." + private[0])[0]  # the package that holds the private part
                if not here.startswith(owner):
                    bad.append(f"{mod}: from {target} import {alias.name}")
    return bad


def test_no_private_name_outside_its_subpackage():
    assert _private_imports() == []


def test_import_contracts_kept():
    """import-linter comes with the test extra; run it as .ci/run does."""
    exe = Path(sys.executable).parent / "lint-imports"
    run = subprocess.run([str(exe) if exe.exists() else "lint-imports"], cwd=ROOT, capture_output=True, text=True)
    assert run.returncode == 0, run.stdout[-2000:]


#: the distributions of pyproject's ``dependencies``, by the name they are imported as
CORE = {"casadi", "numpy", "scipy", "matplotlib", "tqdm", "mpmath", "tomli"}


def _module_level_imports(tree: ast.Module) -> set:
    """Top-level package names imported when the module is imported: its module-level
    statements (and the bodies of module-level if/try blocks), not function bodies."""
    out, todo = set(), list(tree.body)
    while todo:
        node = todo.pop()
        if isinstance(node, ast.Import):
            out |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            out.add(node.module.split(".")[0])
        elif isinstance(node, (ast.If, ast.Try)):
            todo += node.body + node.orelse + getattr(node, "finalbody", [])
            todo += [s for h in getattr(node, "handlers", []) for s in h.body]
    return out


def test_import_rodopt_needs_only_the_core_dependencies():
    """Everything a module imports at import time is the standard library, rodopt or a
    core dependency (``pip install rodopt`` without extras must import): optional
    packages (pandas, dask, pyarrow, threadpoolctl, ...) are imported where they are used.
    The pyproject list is checked against ``CORE`` too."""
    text = (ROOT / "pyproject.toml").read_text()
    for name in CORE:
        assert f'"{name}>=' in text.split("[project.optional-dependencies]")[0], name
    allowed = set(sys.stdlib_module_names) | CORE | {"rodopt"}
    bad = {}
    for path in PACKAGE.rglob("*.py"):
        extra = _module_level_imports(ast.parse(path.read_text())) - allowed
        if extra:
            bad[str(path.relative_to(ROOT))] = sorted(extra)
    assert bad == {}


def test_every_subpackage_is_installed():
    """Each folder of rodopt with an ``__init__.py`` is in pyproject's ``packages`` (an
    editable install finds a missing one; the README's ``pip install .`` would not)."""
    import tomllib
    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    found = {".".join(p.parent.relative_to(ROOT).parts) for p in PACKAGE.rglob("__init__.py")
             if "__pycache__" not in p.parts}
    assert found - listed == set()
