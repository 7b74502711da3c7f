"""A sweep's table: its columns, the checkpoints of finished chunks (``OUT.parts/``, one
JSON file a chunk beside a manifest of the sweep), and the table written as Parquet or
CSV — all through ``rodopt.atomic``.  pandas and pyarrow are imported when a table is
made or written (``require``), never by ``import rodopt``."""
from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

import numpy as np

from rodopt.atomic import atomic_write_bytes

from .chunks import COMPONENTS

#: table formats, by the suffix of ``out``
FORMATS = ("parquet", "csv")
#: the columns before the parameters and after them (reaction columns go between)
HEAD = ("point", "line", "chunk")
BODY = ("status", "success", "energy", "tip_x", "tip_y", "tip_z")
TAIL = ("stability", "smallest_eigenvalue", "iterations", "attempts", "start", "warm_from", "batch",
        "ipopt_seconds", "build_seconds", "seconds", "N", "model", "worker", "message")
MANIFEST = "manifest.json"
EXTRA_HINT = "pip install 'rodopt[sweep]'"


def require(module: str, what: str):
    """Import an optional dependency of sweeps or say how to install it."""
    import importlib
    try:
        return importlib.import_module(module)
    except ImportError:
        raise ImportError(f"{what} needs {module}: {EXTRA_HINT}") from None


def describe(fn) -> str:
    """A stable description of a scene factory (for the manifest)."""
    import functools
    if isinstance(fn, functools.partial):
        args = ", ".join([describe(fn.func)] + [repr(a) for a in fn.args]
                         + [f"{k}={v!r}" for k, v in sorted(fn.keywords.items())])
        return f"partial({args})"
    mod, name = getattr(fn, "__module__", None), getattr(fn, "__qualname__", None)
    return f"{mod}.{name}" if mod and name else type(fn).__qualname__


def _jsonable(v):
    if isinstance(v, dict):
        return {str(k): _jsonable(x) for k, x in sorted(v.items())}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    if isinstance(v, (bool, int, float, str)) or v is None:
        return v
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, np.ndarray):
        return {"array": list(v.shape), "sha256": hashlib.sha256(np.ascontiguousarray(v).tobytes()).hexdigest()}
    if callable(v):
        return describe(v)
    return repr(v)


class Checkpoints:
    """The rows of finished chunks, one JSON file each, in ``OUT.parts/`` beside a
    manifest of the sweep; a different sweep with the same ``out`` is refused."""

    def __init__(self, out: Path, manifest: dict, fresh: bool) -> None:
        self.out, self.dir = out, out.with_name(out.name + ".parts")
        self.manifest = _jsonable(manifest)
        self.digest = hashlib.sha256(json.dumps(self.manifest, sort_keys=True).encode()).hexdigest()[:16]
        mf = self.dir / MANIFEST
        if self.dir.is_dir() and mf.is_file():
            if fresh:
                for f in self.dir.glob("chunk-*.json"):
                    f.unlink()
            else:
                try:
                    old = json.loads(mf.read_text())
                except (OSError, ValueError) as exc:
                    raise ValueError(f"out: cannot read {mf}: {exc}") from None
                if old.get("digest") != self.digest:
                    diff = sorted(k for k in set(old.get("sweep", {})) | set(self.manifest)
                                  if old.get("sweep", {}).get(k) != self.manifest.get(k))
                    raise ValueError(f"out: {out} holds the checkpoints of another sweep ({', '.join(diff)} "
                                     f"differ) in {self.dir}; use another out, or start afresh "
                                     "(resume=False, --fresh)")
        elif out.exists() and not fresh:
            raise ValueError(f"out: {out} exists and is not a sweep's output (no {self.dir.name}/); "
                             "remove it, or replace it (resume=False, --fresh)")
        self.dir.mkdir(exist_ok=True)
        atomic_write_bytes(mf, json.dumps({"digest": self.digest, "sweep": self.manifest}, indent=1).encode())

    def load(self) -> dict:
        """``point -> row`` of every finished point (the first copy of a point)."""
        done = {}
        for f in sorted(self.dir.glob("chunk-*.json")):
            try:
                data = json.loads(f.read_text())
            except (OSError, ValueError):
                continue  # cannot happen through atomic writes; its points are solved again
            if data.get("digest") != self.digest:
                continue
            for row in data["rows"]:
                done.setdefault(int(row["point"]), row)
        return done

    def write(self, rows: list) -> None:
        import uuid
        first = min(int(r["point"]) for r in rows)
        name = f"chunk-{first:08d}-{uuid.uuid4().hex[:8]}.json"
        atomic_write_bytes(self.dir / name, json.dumps({"digest": self.digest, "rows": rows}).encode())


# ------------------------------------------------------------------------------ table

def to_frame(rows: list, names: tuple):
    """The table of ``rows``, sorted by point, columns in a fixed order."""
    pd = require("pandas", "rodopt.sweep")
    rows = sorted(rows, key=lambda r: int(r["point"]))
    fixed = set(HEAD) | set(BODY) | set(TAIL) | set(names)
    supports = sorted({k.rsplit("_", 1)[0] for r in rows for k in r if k not in fixed},
                      key=lambda s: (s != "start", s != "end", s))
    reactions = [f"{s}_{c}" for s in supports for c in COMPONENTS]
    columns = list(HEAD) + list(names) + list(BODY) + reactions + list(TAIL)
    df = pd.DataFrame.from_records(rows, columns=columns) if rows else pd.DataFrame(columns=columns)
    if rows:
        df["success"] = df["success"].astype(bool)
        for k in ("point", "line", "iterations", "attempts", "warm_from", "N"):
            df[k] = df[k].astype("int64")
    return df


def write_table(df, out: Path, fmt: str) -> None:
    """Write the table atomically, as Parquet or CSV."""
    import io
    if fmt == "parquet":
        buf = io.BytesIO()
        df.to_parquet(buf, index=False)
        data = buf.getvalue()
    else:
        data = df.to_csv(index=False).encode()
    atomic_write_bytes(out, data)


def check_out(out) -> tuple:
    """``(Path, format)`` of an output path, checked before any work."""
    p = Path(os.fspath(out))
    fmt = p.suffix[1:].lower()
    if fmt not in FORMATS:
        raise ValueError(f"out {str(p)!r}: expected a file ending in " + " or ".join(f".{f}" for f in FORMATS))
    if not (p.parent if str(p.parent) else Path(".")).is_dir():
        raise ValueError(f"out {str(p)!r}: directory {str(p.parent)!r} does not exist")
    if p.is_dir():
        raise ValueError(f"out {str(p)!r} is a directory")
    if fmt == "parquet":
        require("pyarrow", f"out {str(p)!r} (Parquet)")
    return p, fmt
