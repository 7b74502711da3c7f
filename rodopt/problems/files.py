"""Where named problems live (``$RODOPT_PROBLEMS``, the repository's ``problems/``, the
installed copy) and how a problem file is found and read."""
from __future__ import annotations

import os
from pathlib import Path
from typing import Optional


def user_problem_dir() -> Optional[Path]:
    """The folder named by ``$RODOPT_PROBLEMS`` (None if unset or not a folder)."""
    d = os.environ.get("RODOPT_PROBLEMS")
    return Path(d) if d and Path(d).is_dir() else None


def problem_dirs() -> list[Path]:
    """Where named problems are looked up: ``$RODOPT_PROBLEMS``, the repository's
    ``problems/``, and the copy installed with the package."""
    dirs = []
    if os.environ.get("RODOPT_PROBLEMS"):
        dirs.append(Path(os.environ["RODOPT_PROBLEMS"]))
    package = Path(__file__).resolve().parent.parent  # rodopt/
    dirs.append(package.parent / "problems")  # a source checkout
    dirs.append(package / "_problems")        # installed (pyproject maps problems/ there)
    return [d for d in dirs if d.is_dir()]


def problem_names() -> list[str]:
    """Names of the built-in problems (file stems of ``problems/*.toml``)."""
    return list(problem_files())


def problem_files() -> dict[str, Path]:
    """``name -> file`` of the listed problems, the file a name resolves to (first match in
    ``problem_dirs()`` order)."""
    files: dict[str, Path] = {}
    for d in problem_dirs():
        for p in sorted(d.glob("*.toml")):
            if not p.stem.startswith("_"):
                files.setdefault(p.stem, p)
    return dict(sorted(files.items()))


def locate(name: str) -> Path:
    """The file of a problem: a path to a ``.toml`` file, or a name looked up in
    ``problem_dirs()``; ``ValueError`` naming the known problems otherwise."""
    try:
        p = Path(name)
        if p.suffix == ".toml" or p.exists():
            if not p.is_file():
                raise ValueError(f"problem file {name!r} does not exist")
            return p
        for d in problem_dirs():
            f = d / f"{name}.toml"
            if f.is_file():
                return f
    except OSError as exc:  # e.g. a name longer than the file system allows
        raise ValueError(f"problem {name[:60]!r}{'...' if len(name) > 60 else ''}: "
                         f"cannot look it up: {exc.strerror or exc}") from None
    raise ValueError(f"unknown problem {name!r}; known: {', '.join(problem_names())} "
                     "(or give a path to a .toml file)")


def read_text(path: Path) -> str:
    """The text of a problem file; ``ValueError`` naming it if unreadable or not UTF-8."""
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise ValueError(f"{path.name}: cannot read the file: {exc.strerror or exc}") from None
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[:exc.start].count(b"\n") + 1
        raise ValueError(f"{path.name}: not valid UTF-8 text (line {line}, byte {exc.start}: "
                         f"{exc.reason}); TOML files must be UTF-8") from None
