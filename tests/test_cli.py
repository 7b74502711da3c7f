"""The command line, run in-process on small N (issue 3, 6)."""
import json

import pytest

from rodopt.cli import main


def run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_list(capsys):
    code, out, _ = run(capsys, "list")
    assert code == 0 and "cantilever-tip-load" in out and "euler-pinned" in out
    code, out, _ = run(capsys, "list", "--json")
    names = [r["name"] for r in json.loads(out)]
    assert "euler-clamped" in names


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
    f.write_text('description = "x"\n[end]\ntype = "free"\nforce = [0, -50, 0]\n'
                 '[solve]\nmax_iter = 1\n')
    code, out, _ = run(capsys, "solve", str(f), "--N", "30")
    assert code == 1 and "max_iter" in out


def test_bad_input_exit_code(capsys, tmp_path):
    code, _, err = run(capsys, "solve", "no-such-problem")
    assert code == 2 and "unknown problem" in err
    code, _, err = run(capsys, "solve", "cantilever-tip-load", "--set", "alpha")
    assert code == 2 and "--set expects key=value" in err
    f = tmp_path / "bad.toml"
    f.write_text('description = "x"\n[rod]\nlenght = 1\n')
    code, _, err = run(capsys, "solve", str(f))
    assert code == 2 and "bad.toml: rod: unknown key 'lenght'" in err


def test_convergence(capsys):
    code, out, _ = run(capsys, "convergence", "cantilever-tip-load", "--Ns", "20,40,80")
    assert code == 0 and "order" in out
    code, out, _ = run(capsys, "convergence", "cantilever-tip-load", "--Ns", "20,40,80", "--json")
    rec = json.loads(out)
    assert rec["orders"]["shape"] == pytest.approx(2.0, abs=0.15)


def test_help_has_examples(capsys):
    for cmd in ("list", "solve", "convergence"):
        with pytest.raises(SystemExit) as e:
            main([cmd, "--help"])
        assert e.value.code == 0
        assert "example" in capsys.readouterr().out


def test_study_quick(capsys, tmp_path):
    """`rodopt study --quick` writes the speed-vs-error report, JSON and plot."""
    code, out, _ = run(capsys, "study", "--quick", "--repeat", "1", "--out", str(tmp_path))
    assert code == 0 and "speed-vs-error.md" in out
    md = (tmp_path / "speed-vs-error.md").read_text()
    assert "solve_bvp" in md and "rodopt Richardson" in md and "cores" in md
    assert (tmp_path / "speed-vs-error.png").stat().st_size > 1000
    assert json.loads((tmp_path / "speed-vs-error.json").read_text())["targets"]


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
