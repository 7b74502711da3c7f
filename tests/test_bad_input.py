"""Bad input never ends in a traceback: the Python API raises ``ValueError`` naming the
file and the field; the CLI exits with 2 and a one-line message naming the file or
option (1 is reserved for "a solve did not converge"). One test per defect found."""
import functools
import json
import os
import pathlib
import stat
from pathlib import Path

import pytest

from rodopt.cli import main
from rodopt.problems import files, reference_table
from rodopt.problems.convergence import convergence_table
from rodopt.problems.registry import load_problem

PROBLEMS = Path(__file__).resolve().parent.parent / "problems"
CANTILEVER = 'description = "x"\n[end]\ntype = "free"\nforce = [0, -1, 0]\n'


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, out.err


def bad_file(capsys, path, *extra):
    """``rodopt solve path``: exit 2, one line on stderr naming the file, no solve."""
    code, out, err = run(capsys, "solve", path, "--N", 10, *extra)
    assert code == 2, (code, out, err)
    assert err.startswith("rodopt: error: ") and err.count("\n") == 1, err
    assert Path(path).name in err and "Traceback" not in err
    return err


def write(tmp_path, text, name="bad.toml"):
    f = tmp_path / name
    f.write_text(text)
    return f


# ------------------------------------------------------------------ expressions (_expr)

def test_complex_valued_expression(capsys, tmp_path):
    """(-8)**(1/3) is complex in Python: was a TypeError traceback, exit 1."""
    f = write(tmp_path, 'description = "x"\n[rod]\nlength = "(-8)**(1/3)"\n')
    err = bad_file(capsys, f)
    assert "rod.length" in err and "not a real number" in err
    with pytest.raises(ValueError, match=r"bad\.toml: rod\.length: .* not a real number"):
        load_problem(str(f))


@pytest.mark.parametrize("expr,match", [
    ("+".join(["1"] * 50_000), "too long"),           # was RecursionError in the parser
    ("-" * 100_000 + "1", "too long"),                # was MemoryError in the parser
    ("-" * 900 + "1", "nested too deeply"),           # short, but RecursionError when evaluated
])
def test_long_or_deep_expression(capsys, tmp_path, expr, match):
    f = write(tmp_path, f'description = "x"\n[rod]\nlength = "{expr}"\n')
    err = bad_file(capsys, f)
    assert "rod.length" in err and match in err and len(err) < 400


def test_expression_limits_are_generous():
    from rodopt.problems import _expr
    assert _expr.evaluate("+".join(["1"] * 90), {}, "f") == 90.0
    assert _expr.evaluate("-" * 98 + "2", {}, "f") == 2.0
    assert _expr.evaluate("(" * 150 + "1" + ")" * 150, {}, "f") == 1.0
    with pytest.raises(ValueError, match="f: expression of 1001 characters is too long"):
        _expr.evaluate("1" * 1001, {}, "f")


# ----------------------------------------------------------------------- values and types

@pytest.mark.parametrize("value", ['["free"]', '{ kind = "free" }'])
def test_list_or_table_as_type(capsys, tmp_path, value):
    """Was TypeError: unhashable type, exit 1."""
    f = write(tmp_path, f'description = "x"\n[end]\ntype = {value}\n')
    err = bad_file(capsys, f)
    assert "end.type" in err and "expected 'clamp', 'pin' or 'free'" in err


@pytest.mark.parametrize("value", ["nan", "inf", "-inf"])
def test_non_finite_parameter_even_if_unused(capsys, tmp_path, value):
    """Was accepted (and solved) when the parameter was not used."""
    f = write(tmp_path, f'description = "x"\n[parameters]\nunused = {value}\n')
    err = bad_file(capsys, f)
    assert "parameters.unused" in err and "finite" in err


def test_non_finite_derived_value_even_if_unused(tmp_path):
    f = write(tmp_path, 'description = "x"\n[derived]\nunused = nan\n')
    with pytest.raises(ValueError, match=r"bad\.toml: derived\.unused: expected a finite number"):
        load_problem(str(f))


def test_huge_N_in_the_file_and_on_the_command_line(capsys, tmp_path):
    """N = 10¹²: the solver refuses N > 10⁷; the message now names the file and field."""
    f = write(tmp_path, 'description = "x"\n[solve]\nN = 1000000000000\n')
    code, _, err = run(capsys, "solve", f)
    assert code == 2 and "bad.toml: solve.N: expected an integer from 1 to 10,000,000" in err
    code, _, err = run(capsys, "solve", "cantilever-tip-load", "--N", 10**12)
    assert code == 2 and "cantilever-tip-load.toml: N must be at most 10,000,000" in err


@pytest.mark.parametrize("key,value", [("length_mode", '"bogus"'), ("variant", '"cos"'),
                                       ("clamp", '"glue"'), ("model", '"4d"'),
                                       ("initial", '"random"'), ("tol", "-1"), ("max_iter", "0")])
def test_bad_solve_option_in_the_file(capsys, tmp_path, key, value):
    """Refused when the file is read, naming file and field (was: the solver's message
    without the file, or accepted)."""
    f = write(tmp_path, CANTILEVER + f"[solve]\n{key} = {value}\n")
    err = bad_file(capsys, f)
    assert f"bad.toml: solve.{key}: expected" in err


def test_solver_errors_name_the_file(capsys):
    code, _, err = run(capsys, "solve", "cantilever-tip-load", "--N", 1)
    assert code == 2 and "cantilever-tip-load.toml: N must be >= 2" in err


def test_free_moment_in_3d_names_the_file(capsys, tmp_path):
    """Was "Free.moment is supported only in planar scenes" without the file name."""
    f = write(tmp_path, 'description = "x"\n[end]\ntype = "free"\nforce = [0, 0, -1]\nmoment = 1\n')
    err = bad_file(capsys, f)
    assert "bad.toml: end.moment: Free.moment is supported only in planar scenes" in err
    with pytest.raises(ValueError, match=r"bad\.toml: end\.moment"):
        load_problem(str(f))


# -------------------------------------------------------------------------------- files

def test_unreadable_file(capsys, tmp_path):
    f = write(tmp_path, CANTILEVER)
    f.chmod(0)
    try:
        if os.access(f, os.R_OK):
            pytest.skip("running as root: a mode-000 file is still readable")
        err = bad_file(capsys, f)
        assert "cannot read" in err
    finally:
        f.chmod(0o644)


def test_unreadable_file_even_as_root(capsys, tmp_path, monkeypatch):
    """The same through a failing open (runs as root too): was a PermissionError traceback."""
    f = write(tmp_path, CANTILEVER)
    real_open = pathlib.Path.open

    def deny(self, *args, **kwargs):
        if self.name == f.name:
            raise PermissionError(13, "Permission denied", str(self))
        return real_open(self, *args, **kwargs)

    monkeypatch.setattr(pathlib.Path, "open", deny)
    err = bad_file(capsys, f)
    assert "bad.toml: cannot read the file: Permission denied" in err


def test_invalid_utf8_names_the_file(capsys, tmp_path):
    """Was "'utf-8' codec can't decode byte 0xff ..." without the file name."""
    f = tmp_path / "latin1.toml"
    f.write_bytes('description = "Stab nach Euler, Länge 1"\n'.encode("latin-1"))
    err = bad_file(capsys, f)
    assert "latin1.toml: not valid UTF-8" in err and "line 1" in err


def test_name_too_long_for_the_file_system(capsys):
    """Was an OSError traceback (File name too long)."""
    code, _, err = run(capsys, "solve", "a" * 5000)
    assert code == 2 and "cannot look it up" in err and len(err) < 300


# ---------------------------------------------------------------------------- references

@pytest.mark.parametrize("args,match", [
    ("[reference.args]\nalpha = 1\nbeta = 1\n", "reference.args.beta: cantilever_tip_load has no argument 'beta'"),
    ("", "reference.args: cantilever_tip_load needs 'alpha'"),
    ("[reference.args]\nalpha = 1\nmethod = 1\n", "'method' is not a number"),
])
def test_unknown_or_missing_reference_args(capsys, tmp_path, args, match):
    """Was TypeError (unexpected / missing keyword argument) after the solve, exit 1."""
    f = write(tmp_path, CANTILEVER + '[reference]\nfunction = "cantilever_tip_load"\n' + args)
    err = bad_file(capsys, f)
    assert match in err
    with pytest.raises(ValueError, match=r"bad\.toml: reference\.args"):
        load_problem(str(f))


@pytest.mark.parametrize("function,args", [("complete_k", "m = 0.5"), ("euler_critical_load", ""),
                                           ("ClampedEnd", ""), ("solve_planar_bvp", ""),
                                           ("os", "")])
def test_not_a_reference_function(capsys, tmp_path, function, args):
    """complete_k / euler_critical_load return a float: was AttributeError after the solve."""
    f = write(tmp_path, CANTILEVER + f'[reference]\nfunction = "{function}"\n[reference.args]\n{args}\n')
    err = bad_file(capsys, f)
    assert f"bad.toml: reference.function: '{function}' is not a reference function" in err
    assert "cantilever_tip_load" in err          # the list of the valid ones


def test_reference_functions_are_the_documented_ones():
    readme = (PROBLEMS / "README.md").read_text()
    names = reference_table.reference_functions()
    assert {"cantilever_tip_load", "euler_pinned", "michell_ring"} <= set(names)
    assert not {"complete_k", "euler_critical_load", "ClampedEnd", "solve_planar_bvp"} & set(names)
    for n in names:
        assert f"`{n}`" in readme, n


def test_initial_reference_without_reference(capsys, tmp_path):
    """Was AttributeError: 'NoneType' object has no attribute 'shape'."""
    f = write(tmp_path, CANTILEVER + '[solve]\ninitial = "reference"\n')
    err = bad_file(capsys, f)
    assert "bad.toml: solve.initial: 'reference' needs a [reference]" in err
    prob = load_problem(str(write(tmp_path, CANTILEVER, "ok.toml")))
    with pytest.raises(ValueError, match=r"ok\.toml: initial = 'reference' needs a \[reference\]"):
        prob.solve(10, initial="reference")


def test_reference_that_cannot_be_computed(capsys, monkeypatch):
    """A reference whose numerics fail (RuntimeError, e.g. solve_bvp beyond its mesh for a
    huge load) was a traceback; now exit 2 naming the file, before solving."""
    from rodopt import references
    original = references.heavy_cantilever

    @functools.wraps(original)
    def failing(*args, **kwargs):
        raise RuntimeError("solve_bvp did not converge (status 1)")

    monkeypatch.setattr(references, "heavy_cantilever", failing)
    reference_table.evaluate_reference.cache_clear()
    try:
        code, out, err = run(capsys, "solve", "heavy-cantilever", "--N", 10, "--set", "w=12.5")
    finally:
        reference_table.evaluate_reference.cache_clear()
    assert code == 2 and out == ""
    assert "heavy-cantilever.toml: reference: heavy_cantilever(" in err and "solve_bvp" in err


def test_reference_of_another_scene_is_refused(capsys, tmp_path):
    """euler_pinned on a cantilever ran with exit 0 and huge 'errors'; now exit 2 before
    anything is solved, naming the file."""
    f = write(tmp_path, CANTILEVER + '[reference]\nfunction = "euler_pinned"\n[reference.args]\ndelta = 0.5\n')
    code, out, err = run(capsys, "solve", f, "--N", 10)
    assert code == 2 and out == ""
    assert "bad.toml: reference: euler_pinned is for a rod with pin/pin ends, but the scene has " \
           "clamp/free ends" in err
    with pytest.raises(ValueError, match="pin/pin ends"):
        load_problem(str(f)).reference
    for cmd in ("plot", "convergence"):
        code, _, err = run(capsys, cmd, f, *(("--out", tmp_path / "x.png") if cmd == "plot" else ()))
        assert code == 2 and "pin/pin ends" in err
    assert not (tmp_path / "x.png").exists()


@pytest.mark.parametrize("ring_ref", [False, True])
def test_ring_reference_and_open_scene_do_not_mix(tmp_path, ring_ref):
    if ring_ref:   # a ring reference on a cantilever
        text = CANTILEVER + '[reference]\nfunction = "michell_ring"\n[reference.args]\ntwist_turns = 0.5\n'
    else:          # a clamped-clamped reference on a ring
        text = ('description = "x"\n[ring]\nturns = 0.5\n[solve]\nlength_mode = "equal"\n'
                '[reference]\nfunction = "greenhill"\n[reference.args]\nturns = 0.5\n')
    with pytest.raises(ValueError, match=r"bad\.toml: reference: .*(closed ring|clamp/clamp)"):
        load_problem(str(write(tmp_path, text))).reference


def test_reference_of_another_rod_is_refused_at_load_time(tmp_path):
    """The reference's L, B (and C) are known from its arguments without computing it."""
    base = 'description = "x"\n[rod]\nlength = 2.0\n[end]\ntype = "free"\nforce = [0, -1, 0]\n' \
           '[reference]\nfunction = "cantilever_tip_load"\n[reference.args]\nalpha = 4\n'
    with pytest.raises(ValueError, match=r"bad\.toml: reference: cantilever_tip_load's default L = 1 "
                                         r"differs from the rod length rod\.length = 2"):
        load_problem(str(write(tmp_path, base)))
    with pytest.raises(ValueError, match=r"reference\.args\.B = 3 differs from the bending stiffness"):
        load_problem(str(write(tmp_path, base + "L = 2\nB = 3\n")))
    assert load_problem(str(write(tmp_path, base + "L = 2\n"))).reference.L == 2.0


def test_reference_at_other_end_positions_is_a_warning(capsys, tmp_path):
    """Not decidable as an error (tests/test_hard_cases.py starts the crossed loop from the
    uncrossed reference on purpose): solved, with a warning on stderr."""
    text = (PROBLEMS / "clamped-loop.toml").read_text().replace('"-0.1*L"', '"0.1*L"')
    f = write(tmp_path, text, "crossed.toml")
    assert load_problem(str(f)).reference is not None       # the API still gives it
    code, out, err = run(capsys, "solve", f, "--N", 20, "--set", "L=1")
    assert code == 0 and "converged" in out
    assert "rodopt: warning: crossed.toml: reference clamped_loop has its end at (-0.1, 0, 0), " \
           "the scene's end.position is (0.1, 0, 0)" in err


def test_builtin_problems_match_their_references():
    for name in files.problem_names():
        prob = load_problem(name)
        assert prob.reference_warnings() == [], name


# ---------------------------------------------------------------------------- rodopt list

def test_list_survives_a_broken_user_file(capsys, tmp_path, monkeypatch):
    """One broken file in $RODOPT_PROBLEMS made `rodopt list` fail for all (traceback or
    exit 2): now the others are listed, the broken one reported on stderr, exit 0."""
    write(tmp_path, 'description = "x"\n[rod]\nlength = "(-8)**(1/3)"\n', "broken.toml")
    write(tmp_path, 'description = "x"\n[rod]\nlenght = 1\n', "typo.toml")
    write(tmp_path, 'description = "my own problem"\n', "mine.toml")
    monkeypatch.setenv("RODOPT_PROBLEMS", str(tmp_path))
    code, out, err = run(capsys, "list")
    assert code == 0
    assert "mine" in out and "my own problem" in out and "cantilever-tip-load" in out
    assert "broken" not in out and "typo" not in out
    lines = err.splitlines()
    assert len(lines) == 2 and all(ln.startswith("rodopt: warning: problem '") for ln in lines)
    assert "'broken'" in lines[0] and "not a real number" in lines[0]
    assert "'typo'" in lines[1] and "unknown key 'lenght'" in lines[1]
    code, out, err = run(capsys, "list", "--json")
    names = [r["name"] for r in json.loads(out)]
    assert code == 0 and "mine" in names and "broken" not in names and "'broken'" in err


def test_list_with_a_broken_builtin_file_exits_2(capsys, tmp_path, monkeypatch):
    write(tmp_path, 'description = "fine"\n', "fine.toml")
    write(tmp_path, "description = \n", "broken.toml")
    monkeypatch.delenv("RODOPT_PROBLEMS", raising=False)
    monkeypatch.setattr(files, "problem_dirs", lambda: [tmp_path])
    code, out, err = run(capsys, "list")
    assert code == 2 and "fine" in out and "rodopt: error: problem 'broken'" in err


# --------------------------------------------------------------------- rodopt convergence

@pytest.mark.parametrize("Ns,match", [("10,10", "10 repeats"), ("20,10", "smaller than the one before"),
                                      ("10", "at least 2 distinct"), ("10,20,20", "20 repeats"),
                                      ("0,10", "positive integers")])
def test_convergence_refuses_repeated_or_decreasing_N(capsys, Ns, match):
    """--Ns 10,10 printed a 'fitted order' from one N; now exit 2 before solving."""
    code, out, err = run(capsys, "convergence", "cantilever-tip-load", "--Ns", Ns)
    assert code == 2 and out == "" and "--Ns" in err and match in err


@pytest.mark.parametrize("Ns", [[10, 10], [20, 10], [10], []])
def test_convergence_table_refuses_repeated_or_decreasing_N(Ns):
    with pytest.raises(ValueError, match=r"^Ns "):
        convergence_table(load_problem("cantilever-tip-load"), Ns)


# ------------------------------------------------------------------------- rodopt export

def test_export_does_not_replace_an_existing_file(capsys, tmp_path):
    """`rodopt export` silently replaced an existing (even read-only) file."""
    out = tmp_path / "shape.csv"
    out.write_text("precious\n")
    code, text, err = run(capsys, "export", "--N", 10, "--out", out)
    assert code == 2 and text == "" and str(out) in err and "--force" in err
    assert out.read_text() == "precious\n"
    code, text, err = run(capsys, "export", "--N", 10, "--out", out, "--force")
    assert code == 0 and f"wrote {out}" in text and out.read_text().startswith("s,x,y,z")


def test_export_does_not_replace_a_read_only_file_even_with_force(capsys, tmp_path):
    out = tmp_path / "shape.npz"
    out.write_bytes(b"precious")
    out.chmod(stat.S_IRUSR | stat.S_IRGRP)
    try:
        for extra in ((), ("--force",)):
            code, text, err = run(capsys, "export", "--N", 10, "--out", out, *extra)
            assert code == 2 and text == "" and str(out) in err, err
            assert out.read_bytes() == b"precious"
        assert "read-only" in err
    finally:
        out.chmod(0o644)


# ------------------------------------------------------------------ options and choices

def test_cli_choices_come_from_where_they_are_defined():
    """No copies of the allowed sets in the CLI: the very tuples of the lower layers."""
    from rodopt import cli
    from rodopt.discrete.energy import VARIANTS
    from rodopt.nlp.structure import CLAMP_FORMS, LENGTH_MODES, MODELS
    from rodopt.report import export
    parser = cli.build_parser()
    sub = next(a for a in parser._actions if a.dest == "command").choices
    for cmd in ("solve", "convergence", "plot", "export"):
        actions = {a.dest: a for a in sub[cmd]._actions}
        assert actions["length_mode"].choices is LENGTH_MODES
        assert actions["variant"].choices is VARIANTS
        assert actions["clamp"].choices is CLAMP_FORMS
        assert actions["model"].choices is MODELS
    from rodopt.cli import commands
    assert commands.EXPORT_FORMATS is export.FORMATS


def test_model_option(capsys):
    code, out, _ = run(capsys, "solve", "--N", 10, "--model", "spatial", "--json")
    assert code == 0 and json.loads(out)["model"] == "spatial"
    with pytest.raises(SystemExit) as e:
        main(["solve", "--model", "4d"])
    assert e.value.code == 2
    assert "invalid choice" in capsys.readouterr().err
