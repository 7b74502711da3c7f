"""Writing a ``Result`` to files other programs read: CSV (spreadsheets, pandas), NPZ
(numpy) and VTK XML PolyData ``.vtp`` (ParaView, VisIt, PyVista).

All writes are atomic (temporary file in the same directory, then ``os.replace``).

Per-node frames
---------------
rodopt's material frame lives on the *edges* (``Result.frames``, (N, 3, 3), columns
tangent, d2, d3).  CSV and VTP are per node, so each node gets the frame of its
adjacent edge(s) (:func:`node_frames`): the end nodes of an open rod take the frame of
their one edge; an interior node (and, on a ``Ring``, the closing node) takes the
midpoint frame of its two edges: ``t = normalise(t₋ + t₊)``, ``d2`` the normalised
component of ``d2₋ + d2₊`` perpendicular to ``t``, ``d3 = t × d2`` — orthonormal and
right-handed, and within O(1/N) of both edge frames.  The NPZ file keeps the edge frames
unchanged and adds the node frames.

Arc length ``s`` is the cumulative length of the polygon from the first node, in length
units.
"""
from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Union

import numpy as np

from rodopt.atomic import atomic_open

__all__ = ["node_frames", "to_csv", "to_npz", "to_vtp", "write", "FORMATS"]

FORMATS = ("csv", "npz", "vtp")
PathLike = Union[str, "os.PathLike[str]"]


def _midpoint_frame(Fa: np.ndarray, Fb: np.ndarray) -> np.ndarray:
    t = Fa[:, 0] + Fb[:, 0]
    nt = np.linalg.norm(t)
    if nt < 1e-8:                  # a hairpin between two edges: no midpoint frame
        return Fb.copy()
    t /= nt
    d2 = Fa[:, 1] + Fb[:, 1]
    d2 -= np.dot(d2, t) * t
    nd = np.linalg.norm(d2)
    if nd < 1e-8:                  # directors half a turn apart
        return Fb.copy()
    d2 /= nd
    return np.column_stack([t, d2, np.cross(t, d2)])


def node_frames(result) -> np.ndarray:
    """Material frame at each node, (N+1, 3, 3), columns (tangent, d2, d3).

    End nodes of an open rod take their edge's frame; other nodes the midpoint frame of
    their two edges (see the module docstring).  On a ``Ring`` the first and last node
    (the same point) both get the midpoint frame of the last and the first edge.
    """
    from rodopt.scene import Ring
    F = np.asarray(result.frames, float)
    N = F.shape[0]
    out = np.empty((N + 1, 3, 3))
    out[0], out[N] = F[0], F[N - 1]
    for i in range(1, N):
        out[i] = _midpoint_frame(F[i - 1], F[i])
    if isinstance(result.scene, Ring):
        out[0] = out[N] = _midpoint_frame(F[N - 1], F[0])
    return out


def _metadata(result) -> dict:
    from dataclasses import asdict, is_dataclass

    from rodopt import __version__
    st = result.stats
    stats = {k: v for k, v in asdict(st).items() if k != "extra"} if is_dataclass(st) else {}
    scene = result.scene
    rod = scene.rod
    meta = {
        "rodopt_version": __version__,
        "status": result.status, "success": bool(result.success), "message": result.message,
        "N": int(result.N), "energy": float(result.energy),
        "bending_energy": float(result.bending_energy), "twist_energy": float(result.twist_energy),
        "rod": {"length": rod.length, "bending": rod.bending, "twisting": rod.twisting},
        "scene": repr(scene),
        "reactions": {k: {"force": np.asarray(v.force, float).tolist(),
                          "moment": np.asarray(v.moment, float).tolist()}
                      for k, v in result.reactions.items()},
        "stats": stats,
        "frames_convention": "edge frames (N,3,3), columns (tangent, d2, d3 = tangent x d2)",
    }
    return json.loads(json.dumps(meta, default=_jsonable))


def _jsonable(v):
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, np.ndarray):
        return v.tolist()
    return repr(v)


def _rows(result) -> tuple[list[str], np.ndarray]:
    X = np.asarray(result.positions, float)
    Fn = node_frames(result)
    cols = ["s", "x", "y", "z"] + [f"{v}_{c}" for v in ("t", "d2", "d3") for c in "xyz"]
    data = np.column_stack([result.arclengths, X, Fn[:, :, 0], Fn[:, :, 1], Fn[:, :, 2]])
    return cols, data


def to_csv(result, path: PathLike) -> Path:
    """One row per node: ``s, x, y, z, t_x, t_y, t_z, d2_x, d2_y, d2_z, d3_x, d3_y, d3_z``.

    A single header row, then N+1 rows of floats written with 17 significant digits
    (round-trip exact).  Frames are node frames (:func:`node_frames`).  Status and
    energy are not in the CSV; use ``to_npz`` to keep them.

    Returns
    -------
    Path
    """
    cols, data = _rows(result)
    with atomic_open(path, "w", newline="") as fh:
        fh.write(",".join(cols) + "\n")
        for row in data:
            fh.write(",".join(f"{v:.17g}" for v in row) + "\n")
    return Path(os.fspath(path))


def to_npz(result, path: PathLike) -> Path:
    """A numpy ``.npz`` archive, readable with ``np.load(path)`` (no pickles).

    Arrays: ``positions`` (N+1, 3); ``frames`` (N, 3, 3) edge frames, columns (tangent,
    d2, d3); ``node_frames`` (N+1, 3, 3); ``s`` (N+1,) arc length; ``energy``,
    ``bending_energy``, ``twist_energy`` (scalars); ``N`` (int); ``tangent_angles``
    (N,) for planar results; ``metadata``: a JSON string (status, message, rod, scene,
    reactions, solver statistics, rodopt version) — ``json.loads(str(npz["metadata"]))``.

    Returns
    -------
    Path
    """
    arrays = {
        "positions": np.asarray(result.positions, float),
        "frames": np.asarray(result.frames, float),
        "node_frames": node_frames(result),
        "s": result.arclengths,
        "energy": np.float64(result.energy),
        "bending_energy": np.float64(result.bending_energy),
        "twist_energy": np.float64(result.twist_energy),
        "N": np.int64(result.N),
        "metadata": np.array(json.dumps(_metadata(result))),
    }
    if result.tangent_angles is not None:
        arrays["tangent_angles"] = np.asarray(result.tangent_angles, float)
    with atomic_open(path, "wb") as fh:
        np.savez(fh, **arrays)
    return Path(os.fspath(path))


def _ascii(a: np.ndarray, fmt: str = "{:.17g}", per_line: int = 6) -> str:
    flat = np.asarray(a).reshape(-1)
    words = [fmt.format(v) for v in flat]
    return "\n".join(" ".join(words[i:i + per_line]) for i in range(0, len(words), per_line))


def _data_array(name: str, a: np.ndarray, components: int, kind: str = "Float64",
                indent: str = "        ") -> str:
    fmt = "{:.17g}" if kind.startswith("Float") else "{:d}"
    head = f'{indent}<DataArray type="{kind}"'
    if name:
        head += f' Name="{name}"'
    head += f' NumberOfComponents="{components}" format="ascii">'
    body = _ascii(a, fmt, per_line=max(components, 1) * 2)
    return f"{head}\n{body}\n{indent}</DataArray>"


def to_vtp(result, path: PathLike) -> Path:
    """VTK XML PolyData (ASCII): the N+1 nodes and one polyline cell through them.

    Point data: ``tangent``, ``d2``, ``d3`` (3 components each, node frames) and
    ``arc_length``; field data: ``energy`` and ``N``.  Open it in ParaView (File → Open)
    and apply e.g. *Tube* to the line and *Glyph* (orientation array ``d2``) to the
    points.  Written with the standard library and numpy only.

    Returns
    -------
    Path
    """
    X = np.asarray(result.positions, float)
    Fn = node_frames(result)
    n = X.shape[0]
    ids = np.arange(n, dtype=np.int64)
    arrays = [
        _data_array("tangent", Fn[:, :, 0], 3),
        _data_array("d2", Fn[:, :, 1], 3),
        _data_array("d3", Fn[:, :, 2], 3),
        _data_array("arc_length", result.arclengths, 1),
    ]
    if getattr(result, "contact", None) is not None:  # the force the obstacles (and the rod) exert
        arrays.append(_data_array("contact_force", np.asarray(result.contact.forces, float), 3))
    pd = "\n".join(arrays)
    fd = "\n".join([
        _data_array("energy", np.array([result.energy], float), 1, indent="      "),
        _data_array("N", np.array([result.N], np.int64), 1, kind="Int64", indent="      "),
    ])
    text = f"""<?xml version="1.0"?>
<!-- rodopt equilibrium: status {_xml_comment(result.status)}, N = {int(result.N)} -->
<VTKFile type="PolyData" version="1.0" byte_order="LittleEndian" header_type="UInt64">
  <PolyData>
    <FieldData>
{fd}
    </FieldData>
    <Piece NumberOfPoints="{n}" NumberOfVerts="0" NumberOfLines="1" NumberOfStrips="0" NumberOfPolys="0">
      <PointData Scalars="arc_length" Vectors="tangent">
{pd}
      </PointData>
      <Points>
{_data_array("", X, 3)}
      </Points>
      <Lines>
{_data_array("connectivity", ids, 1, kind="Int64")}
{_data_array("offsets", np.array([n], np.int64), 1, kind="Int64")}
      </Lines>
    </Piece>
  </PolyData>
</VTKFile>
"""
    with atomic_open(path, "w", newline="\n") as fh:
        fh.write(text)
    return Path(os.fspath(path))


def _xml_comment(text: str) -> str:
    return str(text).replace("--", "- -")


def write(result, path: PathLike) -> Path:
    """Write ``result`` in the format given by the suffix of ``path`` (.csv, .npz, .vtp).

    Raises
    ------
    ValueError
        For any other suffix.
    """
    fmt = Path(os.fspath(path)).suffix[1:].lower()
    writers = {"csv": to_csv, "npz": to_npz, "vtp": to_vtp}
    if fmt not in writers:
        raise ValueError(f"cannot export to {str(path)!r}: expected a .csv, .npz or .vtp file")
    return writers[fmt](result, path)
