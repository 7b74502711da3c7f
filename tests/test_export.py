"""Export of results (rodopt.export), atomic writes (rodopt._atomic), and the user problem
file examples/my-problem.toml against its documentation. (`rodopt export` and solving the
example file: tests/test_cli.py.)"""
import json
import os
import stat
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

import rodopt as R
from rodopt.atomic import atomic_open, atomic_write_bytes, atomic_write_text
from rodopt.problems.registry import load_problem
from rodopt.report import export

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "my-problem.toml"
N = 30


@pytest.fixture(scope="module")
def strut():
    """A planar result whose end frames differ from the clamp frame (node clamps)."""
    return load_problem("euler-clamped").solve(N)


@pytest.fixture(scope="module")
def ring():
    return R.solve(R.Ring(R.Rod(), turns=0.5), N)


def entries(directory):
    return sorted(p.name for p in Path(directory).iterdir())


def test_node_frames(strut, ring):
    for res in (strut, ring):
        Fn = export.node_frames(res)
        assert Fn.shape == (res.N + 1, 3, 3)
        np.testing.assert_allclose(np.einsum("nij,nik->njk", Fn, Fn),
                                   np.broadcast_to(np.eye(3), Fn.shape), atol=1e-12)
        np.testing.assert_allclose(np.linalg.det(Fn), 1.0, atol=1e-12)
        # within O(1/N) of both adjacent edge frames
        assert np.max(np.abs(Fn[1:-1] - res.frames[1:])) < 10.0 / res.N
    np.testing.assert_array_equal(export.node_frames(strut)[0], strut.frames[0])
    np.testing.assert_array_equal(export.node_frames(strut)[-1], strut.frames[-1])
    Fr = export.node_frames(ring)
    np.testing.assert_allclose(Fr[0], Fr[-1], atol=0)


def test_csv(strut, tmp_path):
    out = export.to_csv(strut, tmp_path / "shape.csv")
    lines = out.read_text().splitlines()
    assert lines[0].split(",") == ["s", "x", "y", "z", "t_x", "t_y", "t_z",
                                   "d2_x", "d2_y", "d2_z", "d3_x", "d3_y", "d3_z"]
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    assert data.shape == (N + 1, 13)
    np.testing.assert_array_equal(data[:, 1:4], strut.positions)      # 17 digits: exact
    np.testing.assert_allclose(data[:, 0], np.linspace(0, 1, N + 1), atol=1e-9)
    np.testing.assert_array_equal(data[:, 4:].reshape(-1, 3, 3).transpose(0, 2, 1),
                                  export.node_frames(strut))
    assert entries(tmp_path) == ["shape.csv"]


def test_npz_round_trip(strut, tmp_path):
    out = export.to_npz(strut, tmp_path / "shape.npz")
    with np.load(out, allow_pickle=False) as z:
        np.testing.assert_array_equal(z["positions"], strut.positions)
        np.testing.assert_array_equal(z["frames"], strut.frames)
        np.testing.assert_array_equal(z["node_frames"], export.node_frames(strut))
        assert float(z["energy"]) == strut.energy and int(z["N"]) == N
        np.testing.assert_array_equal(z["tangent_angles"], strut.tangent_angles)
        meta = json.loads(str(z["metadata"]))
    assert meta["status"] == "converged" and meta["success"] is True and meta["N"] == N
    assert meta["rod"] == {"length": 1.0, "bending": 1.0, "twisting": 1.0}
    assert meta["stats"]["model"] == "planar"
    np.testing.assert_allclose(meta["reactions"]["end"]["force"], strut.reactions["end"].force)


def test_vtp_is_polydata_with_frames(strut, ring, tmp_path):
    for res, name in ((strut, "strut.vtp"), (ring, "ring.vtp")):
        out = export.to_vtp(res, tmp_path / name)
        root = ET.parse(out).getroot()
        assert root.tag == "VTKFile" and root.get("type") == "PolyData"
        piece = root.find("PolyData/Piece")
        n = res.N + 1
        assert int(piece.get("NumberOfPoints")) == n and int(piece.get("NumberOfLines")) == 1
        arrays = {a.get("Name"): a for a in piece.find("PointData")}
        assert set(arrays) == {"tangent", "d2", "d3", "arc_length"}
        Fn = export.node_frames(res)
        for k, key in enumerate(("tangent", "d2", "d3")):
            a = arrays[key]
            assert a.get("NumberOfComponents") == "3" and a.get("format") == "ascii"
            vals = np.array(a.text.split(), float).reshape(n, 3)
            np.testing.assert_array_equal(vals, Fn[:, :, k])
        assert len(arrays["arc_length"].text.split()) == n
        pts = np.array(piece.find("Points/DataArray").text.split(), float).reshape(n, 3)
        np.testing.assert_array_equal(pts, res.positions)
        lines = {a.get("Name"): np.array(a.text.split(), int) for a in piece.find("Lines")}
        np.testing.assert_array_equal(lines["connectivity"], np.arange(n))
        np.testing.assert_array_equal(lines["offsets"], [n])
        field = {a.get("Name"): a.text.split() for a in root.find("PolyData/FieldData")}
        assert float(field["energy"][0]) == res.energy and int(field["N"][0]) == res.N


def test_write_by_suffix(strut, tmp_path):
    for fmt in export.FORMATS:
        assert export.write(strut, tmp_path / f"a.{fmt}").is_file()
    with pytest.raises(ValueError, match=r"expected a \.csv, \.npz or \.vtp file"):
        export.write(strut, tmp_path / "a.txt")
    assert entries(tmp_path) == ["a.csv", "a.npz", "a.vtp"]


# ------------------------------------------------------------------------- atomic writes

def test_atomic_write_creates_and_replaces(tmp_path):
    f = tmp_path / "f.txt"
    atomic_write_text(f, "one\r\n")
    assert f.read_bytes() == b"one\r\n"             # no newline translation
    atomic_write_bytes(f, b"two")
    assert f.read_bytes() == b"two" and entries(tmp_path) == ["f.txt"]
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(f.stat().st_mode) == 0o666 & ~umask
    f.chmod(0o600)
    atomic_write_bytes(f, b"three")
    assert stat.S_IMODE(f.stat().st_mode) == 0o600
    with pytest.raises(FileNotFoundError, match="does not exist"):
        atomic_write_bytes(tmp_path / "nodir" / "g", b"x")
    with pytest.raises(ValueError, match="mode must be"):
        with atomic_open(f, "ab"):
            pass


def test_atomic_open_failing_producer_keeps_original(tmp_path):
    f = tmp_path / "data.bin"
    f.write_bytes(b"original")

    def producer():
        yield b"first half "
        raise RuntimeError("producer failed")

    with pytest.raises(RuntimeError, match="producer failed"):
        with atomic_open(f) as fh:
            for chunk in producer():
                fh.write(chunk)
    assert f.read_bytes() == b"original" and entries(tmp_path) == ["data.bin"]
    g = tmp_path / "new.txt"                        # a file that did not exist stays absent
    with pytest.raises(KeyboardInterrupt):
        with atomic_open(g, "w") as fh:
            fh.write("partial")
            raise KeyboardInterrupt
    assert entries(tmp_path) == ["data.bin"]


def test_export_failing_mid_way_keeps_original(strut, tmp_path, monkeypatch):
    out = tmp_path / "shape.csv"
    export.to_csv(strut, out)
    before = out.read_bytes()
    cols, data = export._rows(strut)

    def half_rows(result):
        def rows():
            yield from data[:10]
            raise RuntimeError("producer failed at row 10")
        return cols, rows()

    monkeypatch.setattr(export, "_rows", half_rows)
    with pytest.raises(RuntimeError, match="row 10"):
        export.to_csv(strut, out)
    assert out.read_bytes() == before and entries(tmp_path) == ["shape.csv"]
    monkeypatch.setattr(export, "node_frames", lambda r: 1 / 0)
    for fmt in ("npz", "vtp"):
        with pytest.raises(ZeroDivisionError):
            export.write(strut, tmp_path / f"shape.{fmt}")
    assert entries(tmp_path) == ["shape.csv"]


# ------------------------------------------------------------------ the user problem file

def test_readme_example_matches_the_file():
    """The complete example in problems/README.md is examples/my-problem.toml (minus the
    leading comment block), so the documentation cannot drift from a file that runs."""
    readme = (Path(__file__).resolve().parent.parent / "problems" / "README.md").read_text()
    block = readme.split("```toml\n", 1)[1].split("```", 1)[0]
    body = "".join(line + "\n" for line in EXAMPLE.read_text().splitlines()
                   if not line.startswith("#")).strip()
    assert block.strip() == body
