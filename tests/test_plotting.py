"""Figures (rodopt.plotting): every figure is written as a non-blank image, atomically,
without pyplot. (`rodopt plot` and `rodopt convergence --plot`: tests/test_cli.py.)"""
import os
import subprocess
import sys

import numpy as np
import pytest

import rodopt as R
from rodopt.problems.convergence import ConvergenceTable, convergence_table
from rodopt.problems.registry import load_problem
from rodopt.report.plotting import plot_branch, plot_convergence, plot_result, plot_speed_vs_error


def assert_image_not_blank(path):
    """A non-empty PNG whose pixels vary and are not all the background colour."""
    from matplotlib.image import imread
    assert os.path.getsize(path) > 1000
    img = imread(str(path))[..., :3]
    assert img.ndim == 3 and img.shape[0] > 100 and img.shape[1] > 100
    assert img.var() > 0
    background = img[0, 0]
    differs = np.any(np.abs(img - background) > 1e-3, axis=-1)
    assert differs.mean() > 0.01


def no_temp_files(directory):
    return [p.name for p in directory.iterdir() if p.name.endswith(".tmp")] == []


@pytest.fixture(scope="module")
def cantilever():
    prob = load_problem("cantilever-tip-load")
    return prob, prob.solve(30)


@pytest.fixture(scope="module")
def branch():
    return R.continuation(lambda d: load_problem("euler-pinned", delta=d).scene,
                          [0.3, 0.6, 0.9, 1.1, 1.3], N=30)


def test_plot_result_planar(cantilever, tmp_path):
    prob, res = cantilever
    out = tmp_path / "shape.png"
    fig = plot_result(res, prob, out)
    assert_image_not_blank(out)
    assert no_temp_files(tmp_path)
    ax = fig.axes[0]
    assert ax.name != "3d" and ax.get_aspect() == 1.0
    title = ax.get_title(loc="left")
    assert "cantilever-tip-load" in title and "converged" in title and "stable" in title
    assert "vs reference: shape" in title
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "continuum reference" in labels and "d3" in labels
    # d2 is the +z normal of a planar rod: marked, not drawn; d3 drawn at 12 edges
    assert "d2 ⊥ plane (⊙ +z, ⊗ −z)" in labels
    from matplotlib.collections import LineCollection
    segs = [c for c in ax.collections if isinstance(c, LineCollection)]
    assert len(segs) == 1 and len(segs[0].get_segments()) == 12


def test_plot_result_accepts_a_bare_reference_and_frames_every(cantilever, tmp_path):
    prob, res = cantilever
    fig = plot_result(res, prob.reference, tmp_path / "a.png", frames_every=5, title="mine")
    title = fig.axes[0].get_title(loc="left")
    assert title.startswith("mine") and "vs reference" in title
    fig = plot_result(res, None, tmp_path / "b.png", frames_every=0)
    assert "vs reference" not in fig.axes[0].get_title(loc="left")
    assert_image_not_blank(tmp_path / "b.png")
    with pytest.raises(ValueError, match="frames_every must be a non-negative integer"):
        plot_result(res, None, frames_every=-1)
    with pytest.raises(ValueError, match="unknown image format 'xyz'"):
        plot_result(res, None, tmp_path / "c.xyz")


def test_plot_result_spatial(tmp_path):
    scene = R.Scene(R.Rod(), R.Clamp(), R.Free(force=(0, -1.5, -1.5)))
    res = R.solve(scene, 30)
    assert res.success and res.stats.model == "spatial"
    fig = plot_result(res, None, tmp_path / "s.png", title="3D")
    assert fig.axes[0].name == "3d"
    assert_image_not_blank(tmp_path / "s.png")


def test_plot_result_of_a_failed_solve_says_so(tmp_path):
    scene = R.Scene(R.Rod(), R.Clamp(), R.Free(force=(0, -50, 0)))
    res = R.solve(scene, 30, max_iter=1)
    assert not res.success
    fig = plot_result(res, None, tmp_path / "f.png")
    title = fig.axes[0].get_title(loc="left")
    assert "max_iter" in title and "unknown" in title
    assert_image_not_blank(tmp_path / "f.png")


def test_plot_convergence(tmp_path):
    table = convergence_table(load_problem("cantilever-tip-load"), [10, 20, 40])
    fig = plot_convergence(table, tmp_path / "c.png")
    assert_image_not_blank(tmp_path / "c.png")
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert any(s.startswith("shape (order 1.9") for s in labels), labels
    assert "N⁻² guide" in labels and len(labels) == 5
    assert fig.axes[0].get_xscale() == "log" and fig.axes[0].get_yscale() == "log"


def test_plot_convergence_skips_nan_and_zero_series(tmp_path):
    Ns = [10, 20, 40]
    table = ConvergenceTable("t", Ns, {"energy": [1e-2, 2.5e-3, 6.25e-4], "shape": [0.0] * 3,
                                       "tip": [np.nan] * 3, "reaction": [4e-3, np.nan, 2.5e-4]},
                             [1] * 3, [0.1] * 3, ["converged", "max_iter", "converged"],
                             {"energy": 2.0, "shape": np.nan, "tip": np.nan, "reaction": 2.0})
    fig = plot_convergence(table, tmp_path / "c.png")
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert not any(s.startswith(("shape", "tip")) for s in labels)
    assert "energy (order 2.00)" in labels and "not converged" in labels
    assert_image_not_blank(tmp_path / "c.png")


@pytest.mark.parametrize("quantity", ["energy", "tip", "reaction"])
def test_plot_branch(branch, tmp_path, quantity):
    assert branch.verdict == ["stable"] * 3 + ["unstable"] * 2
    out = tmp_path / f"{quantity}.png"
    fig = plot_branch(branch, out, quantity=quantity, parameter_label="delta")
    assert_image_not_blank(out)
    ax = fig.axes[0]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "stable" in labels and "unstable" in labels
    styles = {ln.get_linestyle() for ln in ax.get_lines() if len(ln.get_xdata()) > 1}
    assert {"-", "--"} <= styles
    if quantity == "reaction":
        assert "start force x" in labels


def test_plot_branch_fold_degenerate_and_unknown(tmp_path):
    """A synthetic branch through a fold: stable → degenerate → unstable, then points of
    unknown stability."""
    t = np.linspace(0, np.pi, 9)
    p = np.sin(t)                                   # turns back at the fold p = 1
    verdict = ["stable"] * 4 + ["degenerate"] + ["unstable"] * 2 + ["unknown (max_iter)"] * 2
    reactions = [{"start": R.Reaction(np.array([v, 0, 0]), np.zeros(3))} for v in t]
    br = R.Branch(parameter=p, energy=np.cos(t), stable=np.array([v == "stable" for v in verdict]),
                  verdict=verdict, smallest_eigenvalue=np.cos(t), tip=np.c_[t, t ** 2, 0 * t],
                  reactions=reactions, results=[], complete=False, message="stopped at t = pi",
                  folds=[1.0])
    fig = plot_branch(br, tmp_path / "fold.png", quantity="tip")
    assert_image_not_blank(tmp_path / "fold.png")
    ax = fig.axes[0]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert {"tip x", "tip y", "fold", "stable", "unstable", "degenerate",
            "stability unknown"} <= set(labels)
    assert "tip z" not in labels and "incomplete: stopped at t = pi" in ax.get_title()
    fig = plot_branch(br, None, quantity="reaction")
    assert "start force x" in [t.get_text() for t in fig.axes[0].get_legend().get_texts()]


def test_plot_branch_errors(branch):
    with pytest.raises(ValueError, match="quantity must be one of"):
        plot_branch(branch, None, quantity="twist")
    with pytest.raises(ValueError, match="support must be one of"):
        plot_branch(branch, None, quantity="reaction", support="middle")


def test_plot_speed_vs_error(tmp_path):
    rows = [{"label": "sin", "seconds": 0.002 * k, "error": 1e-3 / k ** 2, "N": 25 * k}
            for k in (1, 2, 4)]
    rows += [{"label": "tan", "seconds": 0.003 * k, "error": 2e-3 / k ** 2} for k in (4, 1, 2)]
    rows.append({"label": "peer", "seconds": 0.5, "error": 0.0})     # not drawable: skipped
    fig = plot_speed_vs_error(rows, tmp_path / "sp.png")
    assert_image_not_blank(tmp_path / "sp.png")
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert labels == ["sin", "tan"]
    tan = [ln for ln in fig.axes[0].get_lines() if ln.get_label() == "tan"][0]
    assert np.all(np.diff(tan.get_xdata()) > 0)
    with pytest.raises(ValueError, match=r"rows\[0\]: missing key 'error'"):
        plot_speed_vs_error([{"label": "a", "seconds": 1.0}], None)


def _series(fig) -> dict:
    """label -> (colour as RGBA, marker, linestyle, marker face colour) of the drawn series."""
    from matplotlib.colors import to_rgba
    return {ln.get_label(): (to_rgba(ln.get_color()), ln.get_marker(), ln.get_linestyle(),
                             ln.get_markerfacecolor())
            for ln in fig.axes[0].get_lines() if not ln.get_label().startswith("_")}


def test_plot_speed_vs_error_styles_are_distinct_and_peers_dashed():
    """The study's figure: every series its own (colour, marker, linestyle); rodopt's
    variants solid with filled markers, the peers dashed with hollow markers and colours
    none of rodopt's variants use; the same label keeps its style whatever the row order."""
    from matplotlib.colors import to_rgba

    from rodopt.report.study import VARIANTS
    peers = ["scipy solve_bvp", "scipy SLSQP (same energy)", "PyElastica"]
    labels = list(VARIANTS) + peers
    rows = [{"label": lab, "seconds": 1e-3 * (i + 1) * k, "error": 1e-4 / k ** 2}
            for i, lab in enumerate(labels) for k in (1, 2)]
    styles = _series(plot_speed_vs_error(rows))
    assert sorted(styles) == sorted(labels)
    assert len({s[:3] for s in styles.values()}) == len(labels)
    for lab, (color, _, ls, face) in styles.items():
        if lab in peers:
            assert ls == "--" and face == "none", lab
        else:
            assert ls == "-" and to_rgba(face) == color, lab
    assert not {styles[p][0] for p in peers} & {styles[v][0] for v in VARIANTS}
    assert _series(plot_speed_vs_error(rows[::-1])) == styles
    # a label keeps its style in another figure when no other label there wants its slot
    alone = _series(plot_speed_vs_error([r for r in rows if r["label"] == "scipy solve_bvp"]))
    assert alone["scipy solve_bvp"] == styles["scipy solve_bvp"]


def test_plot_speed_vs_error_custom_ours():
    rows = [{"label": lab, "seconds": 1e-3 * k, "error": 1e-4 / k} for lab in ("mine", "theirs")
            for k in (1, 2)]
    styles = _series(plot_speed_vs_error(rows, ours=lambda lab: lab == "mine"))
    assert styles["mine"][2] == "-" and styles["theirs"][2] == "--"


def test_failed_write_keeps_the_old_file(cantilever, tmp_path, monkeypatch):
    """A savefig that dies half-way leaves the previous image and no temporary file."""
    prob, res = cantilever
    out = tmp_path / "shape.png"
    out.write_bytes(b"old image")
    from matplotlib.figure import Figure

    def broken(self, fh, **kw):
        fh.write(b"\x89PNG half an image")
        raise RuntimeError("disk on fire")

    monkeypatch.setattr(Figure, "savefig", broken)
    with pytest.raises(RuntimeError, match="disk on fire"):
        plot_result(res, prob, out)
    assert out.read_bytes() == b"old image"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["shape.png"]


def test_import_is_lazy_and_pyplot_untouched(tmp_path):
    code = ("import sys, rodopt, rodopt.report.plotting\n"
            "assert 'matplotlib' not in sys.modules, 'solving must not import matplotlib'\n"
            "from rodopt.problems.registry import load_problem\n"
            "p = load_problem('cantilever-tip-load')\n"
            f"rodopt.report.plotting.plot_result(p.solve(20), p, {str(tmp_path / 'x.png')!r})\n"
            "assert 'matplotlib.pyplot' not in sys.modules\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert_image_not_blank(tmp_path / "x.png")
