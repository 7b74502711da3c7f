"""Progress bars (issue 15, item 5): ``continuation``, ``arclength_continuation``,
``convergence_table`` and the study draw the same tqdm bar on stderr as ``rodopt.sweep``
when asked (``progress=True``), call a callable with ``(done, total)``, and print nothing
by default; the command line draws them unless ``--json`` (``study``: ``--no-progress``).

These tests check what is printed and that drawing it changes no result (the branch with
a bar is the branch without one, to the last bit), on a cantilever at N = 10 whose tip is
also checked against the elliptic-integral reference (O(h²): 2e-2 at h = 0.1 bounds the
measured ≈ 3e-3 with room)."""
import numpy as np
import pytest

import rodopt as R
import rodopt.references as ref
from rodopt.cli import main
from rodopt.problems.convergence import convergence_table
from rodopt.problems.registry import Problem
from rodopt.report import study

ROD = R.Rod()
ALPHAS = [0.5, 1.0, 1.5]


def cantilever(a):
    return R.Scene(ROD, R.Clamp(), R.Free(force=(0, -a, 0)))


def bar_lines(err: str) -> list[str]:
    """The states a tqdm bar wrote (it redraws with carriage returns)."""
    return [s.strip() for s in err.replace("\n", "\r").split("\r") if s.strip()]


def test_continuation_bar_only_when_asked(capsys):
    quiet = R.continuation(cantilever, ALPHAS, N=10, stability=False)
    assert capsys.readouterr().err == ""  # the default prints nothing
    loud = R.continuation(cantilever, ALPHAS, N=10, stability=False, progress=True)
    states = bar_lines(capsys.readouterr().err)
    assert states and states[-1].startswith("continuation: 100%") and "3/3" in states[-1]
    assert "value=1.5" in states[-1]
    assert loud.complete and np.array_equal(loud.tip, quiet.tip)  # the bar changes nothing
    for a, tip in zip(ALPHAS, loud.tip):
        assert np.linalg.norm(tip - ref.cantilever_tip_load(a).tip) < 2e-2


def test_continuation_callable_gets_done_and_total(capsys):
    calls = []
    R.continuation(cantilever, ALPHAS, N=10, stability=False, progress=lambda i, n: calls.append((i, n)))
    assert calls == [(1, 3), (2, 3), (3, 3)] and capsys.readouterr().err == ""


def test_arclength_bar_only_when_asked(capsys):
    kw = dict(N=10, ds=0.5, ds_max=1.0)
    quiet = R.arclength_continuation(cantilever, 0.5, 1.5, **kw)
    assert capsys.readouterr().err == ""
    loud = R.arclength_continuation(cantilever, 0.5, 1.5, progress=True, **kw)
    states = bar_lines(capsys.readouterr().err)
    steps = len(loud.parameter) - 1  # points after the first (IPOPT) solve
    assert states and states[-1].startswith(f"arclength: {steps}pt") and "folds []" in states[-1]
    assert loud.complete and np.array_equal(loud.parameter, quiet.parameter)


class SlowProblem:
    """A named problem whose solves take 0.6 s: the convergence bar appears only after
    the table has taken a second (tqdm's ``delay``)."""

    def __init__(self, name: str):
        self._p = R.problem(name)
        self.name, self.solve_options = self._p.name, self._p.solve_options

    def solve(self, N, **kw):
        import time
        time.sleep(0.6)
        return self._p.solve(N, **kw)

    def compare(self, res):
        return self._p.compare(res)


def test_convergence_bar_after_a_second(capsys):
    prob = R.problem("cantilever-tip-load")
    calls = []
    convergence_table(prob, [10, 20], progress=lambda i, n: calls.append((i, n)))
    assert calls == [(1, 2), (2, 2)] and capsys.readouterr().err == ""
    slow = convergence_table(SlowProblem("cantilever-tip-load"), [10, 20, 40], progress=True)
    states = bar_lines(capsys.readouterr().err)
    assert states and states[-1].startswith("cantilever-tip-load: 100%") and "3/3" in states[-1]
    assert "N=40 converged" in states[-1] and slow.all_success


def test_cli_convergence_json_prints_no_bar(capsys, monkeypatch):
    monkeypatch.setattr(Problem, "solve", _slowed(Problem.solve))
    assert main(["convergence", "cantilever-tip-load", "--Ns", "10,20", "--json"]) == 0
    assert capsys.readouterr().err == ""
    assert main(["convergence", "cantilever-tip-load", "--Ns", "10,20"]) == 0
    assert "cantilever-tip-load: 100%" in capsys.readouterr().err


def _slowed(fn):
    def slow(*a, **kw):
        import time
        time.sleep(0.6)
        return fn(*a, **kw)
    return slow


@pytest.fixture
def instant_study(monkeypatch):
    """The study's steps replaced by instant ones (the bar is what is tested)."""
    for name in ("cantilever_study", "scaling_study", "helix_study", "problems_study"):
        monkeypatch.setattr(study, name, lambda *a, **k: [])
    monkeypatch.setattr(study, "target_table", lambda rows: [])


def test_study_bar_only_when_asked(capsys, tmp_path, instant_study):
    data = study.measure(quick=True, repeat=1, cache_dir=tmp_path)
    assert capsys.readouterr().err == "" and data["helix"] == []
    study.measure(quick=True, repeat=1, progress=True, cache_dir=tmp_path)
    states = bar_lines(capsys.readouterr().err)
    assert states and states[-1].startswith("study: 100%") and "4/4" in states[-1]
    assert "named problems" in states[-1]


@pytest.mark.parametrize("flag, expected", [((), True), (("--no-progress",), False)])
def test_cli_study_progress_flag(capsys, monkeypatch, tmp_path, flag, expected):
    calls = []
    monkeypatch.setattr(study, "run", lambda out, **kw: calls.append(kw))
    assert main(["study", "--quick", "--out", str(tmp_path), *flag]) == 0
    assert calls == [{"quick": True, "repeat": 7, "progress": expected}]
