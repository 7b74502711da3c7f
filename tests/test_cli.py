"""The command line, run in-process on small N (issue 3, 6): every test of ``rodopt``'s
commands lives here (the bad-input regressions are in test_bad_input.py)."""
import json
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from test_plotting import assert_image_not_blank

import rodopt as R
from rodopt.cli import build_parser, main

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "my-problem.toml"
N = 30
COMMANDS = ("list", "solve", "convergence", "plot", "export", "study", "sweep")
HARD = ('description = "x"\n[end]\ntype = "free"\nforce = [0, -50, 0]\n'
        '[solve]\nmax_iter = 1\n')


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, out.err


def entries(directory):
    return sorted(p.name for p in Path(directory).iterdir())


# ----------------------------------------------------------------------------- help

def test_every_command_is_tested_for_help():
    sub = next(a for a in build_parser()._actions if a.dest == "command").choices
    assert set(sub) == set(COMMANDS)


@pytest.mark.parametrize("cmd", COMMANDS)
def test_help_has_examples(capsys, cmd):
    with pytest.raises(SystemExit) as e:
        main([cmd, "--help"])
    assert e.value.code == 0
    text = capsys.readouterr().out
    assert "example" in text and f"rodopt {cmd} " in text


def test_help_documents_exit_codes_and_choices(capsys):
    for argv, phrases in ((["--help"], ["exit codes: 0 success, 1 a solve did not converge, 2 bad"]),
                          (["list", "--help"], ["broken file", "still 0", "$RODOPT_PROBLEMS"]),
                          (["solve", "--help"], ["[reference] is checked", "warned", "exit codes"]),
                          (["export", "--help"], ["--force", "read-only", ".csv, .npz, .vtp"])):
        with pytest.raises(SystemExit):
            main(argv)
        text = " ".join(capsys.readouterr().out.split())
        for phrase in phrases:
            assert phrase in text, (argv, phrase)


def test_no_command_prints_help(capsys):
    assert main([]) == 2
    assert "usage: rodopt" in capsys.readouterr().out


# ----------------------------------------------------------------------------- list

def test_list(capsys):
    code, out, err = run(capsys, "list")
    assert code == 0 and "cantilever-tip-load" in out and "euler-pinned" in out and err == ""
    code, out, _ = run(capsys, "list", "--json")
    names = [r["name"] for r in json.loads(out)]
    assert "euler-clamped" in names


# ---------------------------------------------------------------------------- solve

def test_solve_default_and_json(capsys):
    code, out, _ = run(capsys, "solve", "--N", "50")
    assert code == 0
    assert "cantilever-tip-load" in out and "converged" in out and "vs reference" in out
    code, out, _ = run(capsys, "solve", "euler-pinned", "--N", "40", "--set", "delta=0.2", "--json")
    rec = json.loads(out)
    assert code == 0 and rec["success"] and rec["problem"] == "euler-pinned"
    assert rec["errors"]["shape_error"] < 1e-3 and rec["model"] == "planar"


def test_solve_failure_exit_code(capsys, tmp_path):
    f = tmp_path / "hard.toml"
    f.write_text(HARD)
    code, out, _ = run(capsys, "solve", f, "--N", "30")
    assert code == 1 and "max_iter" in out


def test_bad_input_exit_code(capsys, tmp_path):
    code, _, err = run(capsys, "solve", "no-such-problem")
    assert code == 2 and "unknown problem" in err
    code, _, err = run(capsys, "solve", "cantilever-tip-load", "--set", "alpha")
    assert code == 2 and "--set expects key=value" in err
    f = tmp_path / "bad.toml"
    f.write_text('description = "x"\n[rod]\nlenght = 1\n')
    code, _, err = run(capsys, "solve", f)
    assert code == 2 and "bad.toml: rod: unknown key 'lenght'" in err


def test_solve_richardson_and_jit(capsys, tmp_path, monkeypatch):
    """--richardson extrapolates (smaller error than the plain solve at the same N, with
    the estimates in the JSON); --jit compiles into $RODOPT_CACHE."""
    from rodopt.nlp.cache import clear_cache
    code, out, _ = run(capsys, "solve", "--N", "20", "--json")
    plain = json.loads(out)
    code, out, _ = run(capsys, "solve", "--N", "20", "--richardson", "3", "--json")
    rich = json.loads(out)
    assert code == 0 and rich["richardson"]["levels"] == [20, 40, 80]
    assert rich["errors"]["tip_error"] < 1e-3 * plain["errors"]["tip_error"]
    monkeypatch.setenv("RODOPT_CACHE", str(tmp_path))
    clear_cache()
    code, out, _ = run(capsys, "solve", "--N", "16", "--jit")
    assert code == 0 and "compiled   compiled in" in out and str(tmp_path) in out
    clear_cache()
    code, _, err = run(capsys, "solve", "michell-ring", "--richardson", "2")
    assert code == 2 and "richardson is not available for a Ring" in err


def test_example_problem_file_solves(capsys):
    """`rodopt solve examples/my-problem.toml` (documented in problems/README.md)."""
    assert EXAMPLE.is_file()
    code, text, err = run(capsys, "solve", EXAMPLE, "--N", N)
    assert code == 0 and "my-problem: Steel wire cantilever" in text and "vs reference" in text
    assert err == ""                              # its reference fits its scene: no warning
    code, text, _ = run(capsys, "solve", EXAMPLE, "--N", N, "--set", "L=0.5", "--json")
    rec = json.loads(text)
    assert code == 0 and rec["success"] and rec["errors"]["shape_error"] < 1e-3 * 0.5
    prob = R.problem(str(EXAMPLE))
    B = 200e9 * np.pi * 0.0005 ** 4 / 4
    assert prob.scene.rod.bending == pytest.approx(B, rel=1e-12)
    assert prob.parameters["B"] == pytest.approx(B, rel=1e-12)


# ---------------------------------------------------------------------- convergence

def test_convergence(capsys):
    code, out, _ = run(capsys, "convergence", "cantilever-tip-load", "--Ns", "20,40,80")
    assert code == 0 and "order" in out
    code, out, _ = run(capsys, "convergence", "cantilever-tip-load", "--Ns", "20,40,80", "--json")
    rec = json.loads(out)
    assert rec["orders"]["shape"] == pytest.approx(2.0, abs=0.15)


def test_convergence_plot(capsys, tmp_path):
    out = tmp_path / "conv.png"
    code, text, _ = run(capsys, "convergence", "cantilever-tip-load", "--Ns", "10,20,40",
                        "--plot", out)
    assert code == 0 and f"wrote {out}" in text
    assert_image_not_blank(out)
    code, _, err = run(capsys, "convergence", "cantilever-tip-load", "--plot", tmp_path / "c.txt")
    assert code == 2 and "--plot" in err


def test_convergence_needs_a_reference(capsys, tmp_path):
    f = tmp_path / "mine.toml"
    f.write_text('description = "x"\n')
    code, _, err = run(capsys, "convergence", f, "--Ns", "10,20")
    assert code == 2 and "mine.toml: no [reference]" in err


# ----------------------------------------------------------------------------- plot

def test_plot(capsys, tmp_path):
    out = tmp_path / "shape.png"
    code, text, _ = run(capsys, "plot", "euler-pinned", "--N", "30", "--set", "delta=0.5",
                        "--out", out)
    assert code == 0 and f"wrote {out}" in text
    assert_image_not_blank(out)
    code, text, _ = run(capsys, "plot", "--N", "30", "--out", tmp_path / "j.svg", "--json")
    rec = json.loads(text)
    assert code == 0 and rec["plot"] == str(tmp_path / "j.svg") and rec["success"]
    assert (tmp_path / "j.svg").read_text().lstrip().startswith("<?xml")


def test_plot_default_name(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, text, _ = run(capsys, "plot", "--N", "30")
    assert code == 0 and "wrote cantilever-tip-load.png" in text
    assert_image_not_blank(tmp_path / "cantilever-tip-load.png")


def test_plot_failed_solve_still_plots(capsys, tmp_path):
    f = tmp_path / "hard.toml"
    f.write_text(HARD)
    out = tmp_path / "hard.png"
    code, text, _ = run(capsys, "plot", f, "--N", "30", "--out", out)
    assert code == 1 and "max_iter" in text and f"wrote {out}" in text
    assert_image_not_blank(out)


def test_plot_bad_input(capsys, tmp_path):
    code, _, err = run(capsys, "plot", "no-such-problem", "--out", tmp_path / "x.png")
    assert code == 2 and "unknown problem" in err
    code, _, err = run(capsys, "plot", "--N", "30", "--out", tmp_path / "x.jpg")
    assert code == 2 and "expected a file ending in .png, .pdf, .svg" in err
    code, _, err = run(capsys, "plot", "--N", "30", "--out", tmp_path / "nodir" / "x.png")
    assert code == 2 and "does not exist" in err
    code, _, err = run(capsys, "plot", "--set", "alpha", "--out", tmp_path / "x.png")
    assert code == 2 and "--set expects key=value" in err
    assert list(tmp_path.iterdir()) == []


# --------------------------------------------------------------------------- export

@pytest.mark.parametrize("fmt", ["csv", "npz", "vtp"])
def test_export(capsys, tmp_path, fmt):
    out = tmp_path / f"strut.{fmt}"
    code, text, _ = run(capsys, "export", "euler-pinned", "--N", N, "--set", "delta=0.5",
                        "--out", out)
    assert code == 0 and f"wrote {out} ({N + 1} nodes)" in text
    if fmt == "csv":
        assert len(out.read_text().splitlines()) == N + 2
    elif fmt == "npz":
        with np.load(out) as z:
            assert z["positions"].shape == (N + 1, 3)
    else:
        assert ET.parse(out).getroot().find("PolyData/Piece").get("NumberOfPoints") == str(N + 1)


def test_export_json_and_failure(capsys, tmp_path):
    code, text, _ = run(capsys, "export", "--N", N, "--out", tmp_path / "a.npz", "--json")
    rec = json.loads(text)
    assert code == 0 and rec["format"] == "npz" and rec["problem"] == "cantilever-tip-load"
    f = tmp_path / "hard.toml"
    f.write_text(HARD)
    code, text, _ = run(capsys, "export", f, "--N", N, "--out", tmp_path / "hard.npz")
    assert code == 1 and "max_iter" in text and "unconverged" in text
    with np.load(tmp_path / "hard.npz") as z:
        assert json.loads(str(z["metadata"]))["status"] == "max_iter"


def test_export_bad_input(capsys, tmp_path):
    code, _, err = run(capsys, "export", "--out", tmp_path / "a.txt")
    assert code == 2 and "expected a file ending in .csv, .npz, .vtp" in err
    code, _, err = run(capsys, "export", "--out", tmp_path / "no" / "a.csv")
    assert code == 2 and "does not exist" in err
    code, _, err = run(capsys, "export", "no-such-problem", "--out", tmp_path / "a.csv")
    assert code == 2 and "unknown problem" in err
    (tmp_path / "d.csv").mkdir()
    code, _, err = run(capsys, "export", "--out", tmp_path / "d.csv", "--force")
    assert code == 2 and "is a directory" in err
    (tmp_path / "d.csv").rmdir()
    with pytest.raises(SystemExit) as e:             # --out is required (argparse: 2)
        main(["export", "cantilever-tip-load"])
    assert e.value.code == 2
    assert "--out" in capsys.readouterr().err
    assert entries(tmp_path) == []
