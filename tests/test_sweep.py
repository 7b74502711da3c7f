"""Parameter sweeps (``rodopt.sweep``, ``Problem.sweep``, ``rodopt sweep``): the table
against independent references, warm starts, failures as rows, checkpoints and resume,
interrupts, killed workers (local pool and a real Dask LocalCluster), the command line
and the figures."""
import concurrent.futures as cf
import functools
import json
import multiprocessing
import os
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from test_plotting import assert_image_not_blank

import rodopt
from rodopt.analysis import chunks as C
from rodopt.analysis import grid as G
from rodopt.analysis import sweep as S
from rodopt.cli import main
from rodopt.references import cantilever_tip_load
from rodopt.result import Result, Solution

COLUMNS = {"point", "line", "chunk", "status", "success", "energy", "tip_x", "tip_y", "tip_z",
           "start_fx", "start_fy", "start_fz", "start_mx", "start_my", "start_mz", "stability",
           "smallest_eigenvalue", "iterations", "attempts", "start", "warm_from", "ipopt_seconds",
           "build_seconds", "seconds", "N", "model", "worker", "message"}


# ----------------------------------------------------------- factories (module level: picklable)

def cantilever(alpha, angle=-90.0):
    """Unit planar cantilever, tip load alpha at ``angle`` degrees from +x."""
    a = np.radians(angle)
    return rodopt.Scene(rodopt.Rod(1.0, 1.0, 1.0), start=rodopt.Clamp((0, 0, 0), (1, 0, 0), (0, 0, 1)),
                        end=rodopt.Free(force=(alpha * np.cos(a), alpha * np.sin(a), 0.0)))


def refusing(bad, alpha):
    if alpha == bad:
        raise ValueError(f"no scene at alpha = {alpha}")
    return cantilever(alpha)


CALLS = []


def counted(alpha):
    CALLS.append(alpha)
    return cantilever(alpha)


def killer(marker, driver, kill_at, alpha):
    """Kills the worker process running ``kill_at`` the first time (no marker yet)."""
    if os.getpid() != driver and alpha == kill_at and not os.path.exists(marker):
        Path(marker).write_text("killed")
        os._exit(1)
    return cantilever(alpha)


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, out.err


# ------------------------------------------------------------------------- the table

def test_table_against_the_elastica_at_second_order():
    """Tip, energy and clamp reactions against the elliptic-integral reference (O(h²):
    the error drops 4× from N = 20 to 40) and against statics (exact at the discrete
    level: the clamp holds the load and its moment about the clamp)."""
    alphas = [0.5, 1.0, 2.0, 4.0]
    tabs = {N: rodopt.sweep(cantilever, {"alpha": alphas}, N, workers=1) for N in (20, 40)}
    df = tabs[40]
    assert COLUMNS | {"alpha"} <= set(df.columns)
    assert list(df["point"]) == [0, 1, 2, 3] and list(df["alpha"]) == alphas
    assert df["success"].all() and set(df["status"]) == {"converged"} and df.attrs["complete"]
    assert set(df["stability"]) == {"stable"} and (df["smallest_eigenvalue"] > 0).all()
    assert (df["iterations"] > 0).all() and (df["ipopt_seconds"] > 0).all()
    assert (df["seconds"] >= df["ipopt_seconds"]).all()
    refs = [cantilever_tip_load(a) for a in alphas]
    for N, t in tabs.items():
        tip_err = np.hypot(t["tip_x"] - [r.tip[0] for r in refs], t["tip_y"] - [r.tip[1] for r in refs])
        assert (tip_err < 1.0 / N**2).all(), (N, tip_err)
        assert (np.abs(t["energy"] - [r.energy for r in refs]) < 2.0 / N**2).all()
    ratio = (np.hypot(tabs[20]["tip_x"] - [r.tip[0] for r in refs], tabs[20]["tip_y"] - [r.tip[1] for r in refs])
             / np.hypot(df["tip_x"] - [r.tip[0] for r in refs], df["tip_y"] - [r.tip[1] for r in refs]))
    assert ((ratio > 3.3) & (ratio < 4.7)).all(), ratio
    np.testing.assert_allclose(df["start_fy"], alphas, rtol=1e-9)
    np.testing.assert_allclose(df["start_fx"], 0.0, atol=1e-9)
    np.testing.assert_allclose(df["start_mz"], df["alpha"] * df["tip_x"], rtol=1e-8)  # M = −tip × F


def test_cartesian_grid_lines_and_snake_order():
    g = G.make_grid({"alpha": [1, 2, 3], "angle": [-90, -120]})
    assert g.lines == ((0, 1, 2), (3, 4, 5)) and g.points[4] == {"alpha": 2, "angle": -120}
    assert G.plan_chunks(g, range(6), 6) == [[0, 1, 2, 5, 4, 3]]  # the next line walked back
    assert G.plan_chunks(g, range(6), 2) == [[0, 1], [2], [3, 4], [5]]
    assert G.plan_chunks(g, [0, 2, 3, 4, 5], 10) == [[0, 2, 5, 4, 3]]  # a gap (point 1 done) cuts the line
    assert G.plan_chunks(g, [0, 2, 3, 4, 5], 3) == [[0, 2], [3, 4, 5]]
    g = G.make_grid({"alpha": [1, 2], "angle": [-90, -120]}, along="angle")
    assert g.points[1] == {"alpha": 1, "angle": -120}
    df = rodopt.sweep(cantilever, [{"alpha": 2.0, "angle": -90.0}, {"alpha": 2.5, "angle": -100.0}], 20, workers=1)
    assert list(df["alpha"]) == [2.0, 2.5] and df["success"].all()


@pytest.mark.parametrize("grid, field", [
    ({}, "grid"), ({"alpha": []}, "alpha"), ({"alpha": [1.0, np.nan]}, "alpha"), ([], "grid"),
    ([{"alpha": 1.0}, {"angle": 2.0}], "grid[1]"), ({"energy": [1.0, 2.0]}, "energy"), ("alpha", "grid"),
])
def test_bad_grids_name_the_field(grid, field):
    with pytest.raises(ValueError, match=field.replace("[", r"\[")):
        rodopt.sweep(cantilever, grid, 10, workers=1)


def test_bad_options_refused_before_solving(tmp_path):
    with pytest.raises(ValueError, match="along"):
        rodopt.sweep(cantilever, {"alpha": [1.0]}, 10, along="beta", workers=1)
    with pytest.raises(ValueError, match="out"):
        rodopt.sweep(cantilever, {"alpha": [1.0]}, 10, out=tmp_path / "x.txt", workers=1)
    with pytest.raises(ValueError, match="not both"):
        rodopt.sweep(cantilever, {"alpha": [1.0]}, 10, workers=2, scheduler="tcp://127.0.0.1:1")
    with pytest.raises(ValueError, match="make_scene"):  # a parameter the factory does not take
        rodopt.sweep(cantilever, {"beta": [1.0]}, 10, workers=1)
    with pytest.raises(ValueError, match="richardson"):  # an option the solver refuses
        rodopt.sweep(cantilever, {"alpha": [1.0, 2.0]}, 10, richardson=5, workers=1)
    with pytest.raises(ValueError, match="pickle|worker processes"):
        rodopt.sweep(lambda alpha: cantilever(alpha), {"alpha": [1.0, 2.0]}, 10, workers=2)


# ------------------------------------------------------------------- warm starts, retries

def test_warm_starts_from_the_neighbours_cut_iterations():
    grid = {"alpha": np.linspace(1.0, 8.0, 8)}
    warm = rodopt.sweep(cantilever, grid, 40, workers=1, stability=False, batch=1)
    cold = rodopt.sweep(cantilever, grid, 40, workers=1, stability=False, warm=False, batch=1)
    assert warm["success"].all() and cold["success"].all()
    assert list(warm["start"]) == ["default", "neighbour"] + ["secant"] * 6
    assert list(warm["warm_from"]) == [-1, 0, 1, 2, 3, 4, 5, 6]
    assert set(cold["start"]) == {"default"}
    assert warm["iterations"][1:].mean() < cold["iterations"][1:].mean()
    np.testing.assert_allclose(warm["tip_y"], cold["tip_y"], atol=1e-9)


def test_a_failed_point_is_retried_from_the_neighbour_then_the_default(monkeypatch):
    real = C.solve

    def flaky(scene, N, initial=None, **kw):
        alpha = -scene.end.force[1]
        if alpha == 3.0 and isinstance(initial, Solution):  # the secant start "does not converge"
            res = real(scene, N, initial=initial, **kw)
            return replace(res, success=False, status="max_iter")
        if alpha == 5.0 and initial is not None:  # every warm start raises
            raise ValueError("refused warm start")
        return real(scene, N, initial=initial, **kw)

    monkeypatch.setattr(C, "solve", flaky)
    df = rodopt.sweep(cantilever, {"alpha": [1.0, 2.0, 3.0, 4.0, 5.0]}, 20, workers=1, stability=False, batch=1)
    assert df["success"].all()
    row3, row5 = df.iloc[2], df.iloc[4]
    assert (row3["start"], row3["attempts"], row3["warm_from"]) == ("neighbour", 2, 1)
    assert (row5["start"], row5["attempts"], row5["warm_from"]) == ("default", 3, -1)


def test_failures_are_rows_and_never_abort_the_sweep():
    df = rodopt.sweep(functools.partial(refusing, 0.5), {"alpha": [0.2, 0.5, 2.0]}, 20, workers=1)
    assert len(df) == 3 and df.attrs["complete"]
    bad = df.iloc[1]
    assert bad["status"] == "error" and not bad["success"] and "make_scene" in bad["message"]
    assert np.isnan(bad["energy"]) and np.isnan(bad["tip_y"]) and bad["stability"] == "unknown"
    assert df["success"].iloc[[0, 2]].all()
    unconverged = rodopt.sweep(cantilever, {"alpha": [1.0, 2.0]}, 20, workers=1, max_iter=1)
    assert set(unconverged["status"]) == {"max_iter"} and not unconverged["success"].any()
    assert unconverged["energy"].isna().all() and (unconverged["message"] != "").all()


def test_a_chunk_that_keeps_failing_becomes_error_rows(monkeypatch):
    real, seen = S.run_chunk, []

    def crashing(task):
        seen.append(task.key)
        if task.points[0][0] == 2:  # the second chunk's worker "dies" every time
            raise RuntimeError("worker lost")
        return real(task)

    monkeypatch.setattr(S, "run_chunk", crashing)
    df = rodopt.sweep(cantilever, {"alpha": [1.0, 2.0, 3.0, 4.0]}, 20, workers=1, chunk_size=2, retries=2)
    assert seen == ["c000000", "c000002", "c000002", "c000002"]  # tried 1 + 2 times
    assert list(df["status"]) == ["converged", "converged", "error", "error"] and df.attrs["complete"]
    assert "3 times" in df["message"].iloc[2] and "worker lost" in df["message"].iloc[2]


# ------------------------------------------------------------ checkpoints, resume, interrupts

def test_interrupt_keeps_finished_chunks_and_a_rerun_resumes(tmp_path):
    out = tmp_path / "a.csv"
    grid = {"alpha": np.linspace(0.5, 6.0, 12)}

    def stop(done, total):
        raise KeyboardInterrupt

    CALLS.clear()
    part = rodopt.sweep(counted, grid, 20, out=out, workers=1, chunk_size=4, progress=stop)
    assert not part.attrs["complete"] and "interrupted" in part.attrs["message"]
    assert list(part["point"]) == [0, 1, 2, 3] and len(pd.read_csv(out)) == 4
    assert len(list((tmp_path / "a.csv.parts").glob("chunk-*.json"))) == 1
    CALLS.clear()
    full = rodopt.sweep(counted, grid, 20, out=out, workers=1, chunk_size=4)
    assert len(CALLS) == 1 + 8  # the driver's check of the first point, then only the 8 not done
    assert full.attrs["complete"] and list(full["point"]) == list(range(12)) and full["success"].all()
    pd.testing.assert_frame_equal(full.iloc[:4].reset_index(drop=True), part.reset_index(drop=True))
    disk = pd.read_csv(out)
    assert len(disk) == 12 and disk["point"].is_unique
    CALLS.clear()
    again = rodopt.sweep(counted, grid, 20, out=out, workers=1, chunk_size=4)
    assert len(CALLS) == 1 and len(again) == 12
    with pytest.raises(ValueError, match="another sweep.*N"):
        rodopt.sweep(counted, grid, 30, out=out, workers=1)
    fresh = rodopt.sweep(cantilever, {"alpha": [1.0, 2.0]}, 30, out=out, workers=1, resume=False)
    assert len(fresh) == 2 and len(pd.read_csv(out)) == 2
    (tmp_path / "other.csv").write_text("x\n1\n")
    with pytest.raises(ValueError, match="not a sweep's output"):
        rodopt.sweep(cantilever, {"alpha": [1.0]}, 10, out=tmp_path / "other.csv", workers=1)


def test_interrupted_process_pool_keeps_rows_and_stops_its_workers(tmp_path):
    out = tmp_path / "b.parquet"
    calls = []

    def stop(done, total):
        calls.append(done)
        raise KeyboardInterrupt

    df = rodopt.sweep(cantilever, {"alpha": np.linspace(0.5, 6.0, 40)}, 20, out=out, workers=2, chunk_size=5,
                      stability=False, progress=stop)
    assert not df.attrs["complete"] and len(df) == calls[0] == 5
    assert len(pd.read_parquet(out)) == 5
    assert multiprocessing.active_children() == []


def test_killed_local_worker_leaves_its_chunk_retried(tmp_path):
    alphas = np.linspace(0.5, 6.0, 24)
    marker = tmp_path / "killed"
    make = functools.partial(killer, str(marker), os.getpid(), float(alphas[13]))
    df = rodopt.sweep(make, {"alpha": alphas}, 20, out=tmp_path / "k.csv", workers=2, chunk_size=4,
                      stability=False)
    assert marker.exists()  # a worker did die
    assert df.attrs["complete"] and len(df) == 24 and df["point"].is_unique and df["success"].all()
    assert df["worker"].nunique() >= 3  # the pool was replaced
    assert len(pd.read_csv(tmp_path / "k.csv")) == 24


def _running_children() -> list:
    """The child processes that still run.  ``multiprocessing.active_children()`` also
    lists a worker that has exited if another thread reaped it first (the executor's
    manager thread joining a pool it found broken): its ``is_alive()`` stays True with no
    exit code, so on Linux the kernel is asked (/proc: gone, or a zombie)."""
    out = []
    for child in multiprocessing.active_children():
        status = Path(f"/proc/{child.pid}/status")
        if not Path("/proc").is_dir():
            out.append(child)
        elif status.exists() and "\tZ" not in next((ln for ln in status.read_text().splitlines()
                                                     if ln.startswith("State")), ""):
            out.append(child)
    return out


def test_a_local_pool_serves_several_sweeps_and_survives_a_killed_worker(tmp_path):
    """``workers=LocalPool(2)``: the same two processes run two sweeps (kept between them,
    stopped when the pool closes), each table equal to the one computed in this process;
    a worker killed in the second sweep leaves its chunk retried on a replaced pool, and
    an interrupted sweep stops the pool's workers, which the pool then starts again."""
    alphas = np.linspace(0.5, 6.0, 24)
    alone = rodopt.sweep(cantilever, {"alpha": alphas}, 20, workers=1, stability=False)
    with pytest.raises(ValueError, match="workers must be an integer >= 2"):
        rodopt.LocalPool(1)
    marker = tmp_path / "killed"
    with rodopt.LocalPool(2) as pool:
        first = rodopt.sweep(cantilever, {"alpha": alphas}, 20, workers=pool, chunk_size=4, stability=False)
        second = rodopt.sweep(cantilever, {"alpha": alphas}, 20, workers=pool, chunk_size=4, stability=False)
        assert len(multiprocessing.active_children()) == 2  # kept for the next sweep
        assert set(first["worker"]) == set(second["worker"]) and first["worker"].nunique() == 2
        with pytest.raises(ValueError, match="cannot be sent"):  # refused input leaves the pool running
            rodopt.sweep(lambda alpha: cantilever(alpha), {"alpha": alphas}, 20, workers=pool)
        after = rodopt.sweep(cantilever, {"alpha": alphas[:8]}, 20, workers=pool, chunk_size=4, stability=False)
        assert set(after["worker"]) <= set(second["worker"])
        import signal
        os.kill(int(sorted(second["worker"])[0].rsplit(":", 1)[1]), signal.SIGKILL)  # dies while the pool idles
        idle_kill = rodopt.sweep(cantilever, {"alpha": alphas}, 20, workers=pool, chunk_size=4, stability=False)
        assert idle_kill.attrs["complete"] and len(idle_kill) == 24 and idle_kill["success"].all()
        for df in (first, second):  # warm starts cross chunks differently: second order holds either way
            np.testing.assert_allclose(df["tip_y"], alone["tip_y"], atol=1e-7)
        make = functools.partial(killer, str(marker), os.getpid(), float(alphas[13]))
        third = rodopt.sweep(make, {"alpha": alphas}, 20, workers=pool, chunk_size=4, stability=False)
        assert marker.exists() and third.attrs["complete"] and len(third) == 24 and third["success"].all()
        assert not set(third["worker"]) <= set(idle_kill["worker"])  # a new pool took over

        def stop(done, total):
            raise KeyboardInterrupt
        rodopt.sweep(cantilever, {"alpha": alphas}, 20, workers=pool, chunk_size=4, stability=False, progress=stop)
        assert _running_children() == []
        again = rodopt.sweep(cantilever, {"alpha": alphas}, 20, workers=pool, chunk_size=4, stability=False)
        assert again.attrs["complete"] and again["success"].all()
    assert _running_children() == []
    with pytest.raises(ValueError, match="LocalPool is closed"):
        rodopt.sweep(cantilever, {"alpha": alphas}, 20, workers=pool)


def test_killed_dask_worker_on_a_local_cluster(tmp_path):
    """A real ``distributed.LocalCluster`` of 2 worker processes; one is killed (os._exit)
    while it runs a chunk: the chunk is run again, the table complete, no duplicates."""
    distributed = pytest.importorskip("distributed")
    alphas = np.linspace(0.5, 6.0, 24)
    marker = tmp_path / "killed"
    make = functools.partial(killer, str(marker), os.getpid(), float(alphas[13]))
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                  silence_logs=50) as cluster:
        df = rodopt.sweep(make, {"alpha": alphas}, 20, out=tmp_path / "d.parquet", scheduler=cluster.scheduler_address,
                          chunk_size=4, stability=False)
        with distributed.Client(cluster) as client:  # a Client of one's own: used, and left open
            small = rodopt.sweep(cantilever, {"alpha": alphas[:4]}, 20, scheduler=client, chunk_size=2)
            assert client.status == "running"
    assert small["success"].all() and set(small["stability"]) == {"stable"}
    assert marker.exists()
    assert df.attrs["complete"] and df.attrs["runner"].startswith("Dask")
    assert len(df) == 24 and df["point"].is_unique and df["success"].all()
    disk = pd.read_parquet(tmp_path / "d.parquet")
    assert sorted(disk["point"]) == list(range(24))
    cold = rodopt.sweep(cantilever, {"alpha": alphas}, 20, workers=1, stability=False)
    np.testing.assert_allclose(df["tip_y"], cold["tip_y"], atol=1e-8)


# ------------------------------------------------------------------------ named problems

def test_problem_sweep_rebuilds_the_problem_per_point():
    prob = rodopt.problem("cantilever-tip-load", B=1.0)
    df = prob.sweep(alpha=[1.0, 2.0], angle=[-90.0, -120.0], N=20, workers=1)
    assert list(df["angle"]) == [-90.0, -90.0, -120.0, -120.0] and df["success"].all()
    direct = rodopt.sweep(cantilever, {"alpha": [1.0, 2.0], "angle": [-90.0, -120.0]}, 20, workers=1)
    np.testing.assert_allclose(df["tip_y"], direct["tip_y"], atol=1e-9)
    with pytest.raises(ValueError, match="unknown parameter 'beta'"):
        prob.sweep(grid={"beta": [1.0, 2.0]}, N=10, workers=1)
    with pytest.raises(ValueError, match="at least one parameter"):
        prob.sweep(N=10)


# -------------------------------------------------------------------------- command line

def test_cli_sweep_writes_the_table(capsys, tmp_path):
    out = tmp_path / "s.csv"
    code, stdout, _ = run(capsys, "sweep", "cantilever-tip-load", "--set", "alpha=0.5:2:4", "--set",
                          "angle=-90,-120", "--set", "B=1", "--N", 20, "--workers", 1, "--out", out, "--json",
                          "--plot", tmp_path / "s.png", "--y", "tip_y", "--map", tmp_path / "m.png")
    assert code == 0
    rec = json.loads(stdout)
    assert rec["points"] == rec["converged"] == 8 and rec["complete"]
    df = pd.read_csv(out)
    assert len(df) == 8 and set(df["angle"]) == {-90.0, -120.0}
    assert_image_not_blank(tmp_path / "s.png")
    assert_image_not_blank(tmp_path / "m.png")
    code, stdout, _ = run(capsys, "sweep", "cantilever-tip-load", "--set", "alpha=0.5:2:4", "--set",
                          "angle=-90,-120", "--set", "B=1", "--N", 20, "--workers", 1, "--out", out)
    assert code == 0 and "8 points" in stdout  # resumed: nothing left to solve


@pytest.mark.parametrize("sets, message", [
    (["alpha=0:10"], "--set alpha=0:10: expected START:STOP:COUNT"),
    (["alpha=0:10:x"], "--set alpha=0:10:x: COUNT must be an integer"),
    (["alpha=0:10:1"], "COUNT must be an integer >= 2"),
    (["alpha=1,,2"], "--set alpha=1,,2: expected numbers"),
    (["alpha=1,inf"], "finite"),
    (["alpha"], "--set expects NAME=VALUES"),
    (["alpha=1,2", "alpha=3,4"], "given twice"),
    (["alpha=2"], "at least one swept parameter"),
    (["beta=1,2"], "unknown parameter 'beta'"),
])
def test_cli_bad_set_exits_2_naming_the_field(capsys, tmp_path, sets, message):
    args = ["sweep", "cantilever-tip-load", "--out", tmp_path / "x.csv", "--workers", 1]
    for s in sets:
        args += ["--set", s]
    code, _, err = run(capsys, *args)
    assert code == 2 and message in err, err
    assert not (tmp_path / "x.csv").exists()


def test_cli_other_bad_input_exits_2(capsys, tmp_path):
    base = ["sweep", "cantilever-tip-load", "--set", "alpha=1,2"]
    for extra, message in ((["--out", tmp_path / "x.txt"], "--out"),
                           (["--out", tmp_path / "x.csv", "--workers", 0], "--workers"),
                           (["--out", tmp_path / "x.csv", "--batch", 0], "--batch"),
                           (["--out", tmp_path / "x.csv", "--map", tmp_path / "m.png"], "--map needs exactly two"),
                           (["--out", tmp_path / "x.csv", "--plot", tmp_path / "p.png", "--y", "nope"], "--y"),
                           (["--out", tmp_path / "x.csv", "--x", "angle"], "--x")):
        code, _, err = run(capsys, *base, *extra)
        assert code == 2 and message in err, (extra, err)


def test_cli_exit_1_when_a_point_does_not_converge(capsys, tmp_path):
    f = tmp_path / "hard.toml"
    f.write_text('description = "x"\n[parameters]\nP = 50.0\n[end]\ntype = "free"\nforce = [0, "-P", 0]\n'
                 '[solve]\nmax_iter = 1\n')
    code, stdout, _ = run(capsys, "sweep", f, "--set", "P=40,50", "--N", 10, "--workers", 1,
                          "--out", tmp_path / "h.csv")
    assert code == 1 and "max_iter 2" in stdout
    assert len(pd.read_csv(tmp_path / "h.csv")) == 2


def test_cli_sweep_help_has_examples(capsys):
    with pytest.raises(SystemExit) as e:
        main(["sweep", "--help"])
    assert e.value.code == 0
    out = capsys.readouterr().out
    assert "examples:" in out and "--scheduler" in out and "resumes" in out


# ------------------------------------------------------------------------------- figures

def test_sweep_figures_show_stability(tmp_path):
    from rodopt.report.sweep_plot import plot_sweep, plot_sweep_map, point_classes
    df = rodopt.sweep(cantilever, {"alpha": [1.0, 3.0, 5.0], "angle": [-180.0, -150.0]}, 20, workers=1)
    cls = point_classes(df)
    assert "unstable" in cls and "stable" in cls  # the straight column beyond π²/4 is unstable
    plot_sweep(df, "alpha", "tip_y", tmp_path / "line.png")
    plot_sweep_map(df, "alpha", "angle", tmp_path / "map.png", value="tip_y")
    assert_image_not_blank(tmp_path / "line.png")
    assert_image_not_blank(tmp_path / "map.png")
    with pytest.raises(ValueError, match="'nope' is not a column"):
        plot_sweep(df, "alpha", "nope")


def test_import_rodopt_loads_no_sweep_dependency():
    code = ("import sys, rodopt; print([m for m in ('pandas', 'pyarrow', 'dask', 'distributed', 'tqdm', "
            "'threadpoolctl', 'concurrent.futures.process') if m in sys.modules])")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
    assert Result is rodopt.Result and rodopt.sweep is S.sweep


def test_the_batch_predictor_is_exact_on_a_quadratic_path_and_the_secant_on_a_line():
    """``chunks._quadratic`` extrapolates through three points of a line (unevenly
    spaced, as a resumed or refined line may be): exact for variables quadratic in the
    parameter, where the secant is off by the curvature term; the multipliers of the
    equality rows are extrapolated the same way (IPOPT reads them with
    ``warm_start_init_point``: the last point's, 1 to 8 points behind, cost the 45° bend's
    batch twice its iterations), an inequality row's is the last point's (its sign is
    its meaning), and without the NLP's bounds nothing is extrapolated."""
    from types import SimpleNamespace

    from rodopt.analysis.chunks import _quadratic, _secant
    from rodopt.nlp.structure import structure_of
    from rodopt.result import Solution
    st = structure_of(rodopt.Scene(rodopt.Rod(1.0, 1.0, 1.0), start=rodopt.Clamp()), 8)

    def point(a):
        x = np.array([1.0 + 2.0 * a + 3.0 * a * a, -a * a])
        lam = np.array([0.5 - a * a, 4.0 * a, -1.0 - a])  # rows: two equalities, an inequality
        sol = Solution(st, x, np.array([a]), lam, rows)
        return {"alpha": a, "angle": -90}, SimpleNamespace(levels=(), solution=sol)
    rows = SimpleNamespace(lbg=np.array([0.0, 1.0, 0.0]), ubg=np.array([0.0, 1.0, np.inf]))
    names, scales = ("alpha", "angle"), {"alpha": 1.0}
    pts = [point(a) for a in (0.1, 0.25, 0.3)]
    exact = point(0.7)[1].solution.x
    ahead = [0.35, 0.7, 1.3]  # a batch: every point predicted at once
    q = _quadratic(*pts, [{"alpha": a, "angle": -90} for a in ahead], names, scales)
    assert len(q) == len(ahead)
    for a, guess in zip(ahead, q):
        np.testing.assert_allclose(guess.x, point(a)[1].solution.x, rtol=0, atol=1e-12)
        np.testing.assert_allclose(guess.p, [a], atol=1e-14)
        np.testing.assert_allclose(guess.lam_g[:2], point(a)[1].solution.lam_g[:2], rtol=0, atol=1e-12)
        assert guess.lam_g[2] == pts[-1][1].solution.lam_g[2]  # the inequality row: the last point's
    lin = _secant(pts[1], pts[2], {"alpha": 0.7, "angle": -90}, names, scales)
    assert np.max(np.abs(lin.x - exact)) > 0.1  # the curvature the secant leaves out
    # the secant's multipliers on its line: 4α exactly, the quadratic one off as x is, the
    # inequality row's left as it was
    np.testing.assert_allclose(lin.lam_g[1], 4.0 * 0.7, rtol=0, atol=1e-12)
    assert abs(lin.lam_g[0] - point(0.7)[1].solution.lam_g[0]) > 0.1
    assert lin.lam_g[2] == pts[-1][1].solution.lam_g[2]
    rows = None  # points without their NLP: the last point's multipliers
    bare = [point(a) for a in (0.1, 0.25, 0.3)]
    assert all(q.lam_g is bare[-1][1].solution.lam_g
               for q in _quadratic(*bare, [{"alpha": a, "angle": -90} for a in ahead], names, scales))
    assert _secant(bare[1], bare[2], {"alpha": 0.7, "angle": -90}, names, scales).lam_g is bare[-1][1].solution.lam_g
    off = [{"alpha": 0.7, "angle": -90}, {"alpha": 0.7, "angle": -120}]
    assert _quadratic(*pts, off, names, scales) is None  # a point not on the line


def test_default_chunks_are_equal_and_a_whole_number_per_worker():
    """``default_chunk_size``: the model's optimum √(n o / (f W t)), then made equal in a
    number of chunks that is a multiple of W (7 chunks on 2 workers left one waiting for
    the other's fourth); a chunk's cold first points count in ``o``."""
    for n, W, t, o in ((1000, 2, 4e-4, 1.5e-3), (1000, 2, 4e-4, 6.5e-3), (37, 3, 1e-3, 1e-2), (900, 4, 1e-3, 5e-3)):
        c = G.default_chunk_size(n, W, t, o, 16)
        chunks = -(-n // c)
        assert chunks % W == 0, (n, W, c)  # where a chunk more or less matters: a few per worker
        assert n <= chunks * c < n + chunks  # equal chunks, the last at most one point short each
    assert G.default_chunk_size(1000, 2, 4e-4, 6.5e-3, 16) > G.default_chunk_size(1000, 2, 4e-4, 1.5e-3, 16)
    assert G.default_chunk_size(0, 2, 4e-4, 1.5e-3, 16) >= G.CHUNK_BOUNDS[0]  # nothing left (a resumed sweep)
    # in this process (no task overhead): about INLINE_CHUNK_SECONDS of work, so that each
    # chunk's cold first points are a small share, up to CHUNK_BOUNDS' upper bound ...
    assert G.default_chunk_size(1000, 1, 1e-3, 0.0, 16) == 1000 > G.INLINE_CHUNK_POINTS
    assert G.default_chunk_size(10_000, 1, 1e-3, 0.0, 16) == G.CHUNK_BOUNDS[1]
    # ... and never fewer than INLINE_CHUNK_POINTS where CHUNK_SECONDS allows
    assert G.default_chunk_size(1000, 1, 0.03, 0.0, 1) == G.INLINE_CHUNK_POINTS
    assert G.default_chunk_size(1000, 1, 1.0, 0.0, 1) == int(G.CHUNK_SECONDS / 1.0)


def test_the_blas_limit_holds_inside_and_is_undone_after():
    """``blas_limit``: one BLAS thread while a chunk runs, the previous count after, also
    once the process keeps its ThreadpoolController (after CasADi's OpenBLAS is loaded by
    a first IPOPT solver)."""
    threadpoolctl = pytest.importorskip("threadpoolctl")
    from rodopt.analysis.chunks import BLAS_THREADS, blas_limit
    rodopt.solve(cantilever(1.0), 8)  # loads CasADi's OpenBLAS
    with blas_limit():  # registers it with threadpoolctl (so that `before` lists it too)
        pass
    for _ in range(2):  # the second time through the kept controller
        before = {i["filepath"]: i["num_threads"] for i in threadpoolctl.threadpool_info() if i["user_api"] == "blas"}
        with blas_limit():
            inside = [i for i in threadpoolctl.threadpool_info() if i["user_api"] == "blas"]
            assert any(i["prefix"] == "libcasadi-tp-openblas" for i in inside)
            assert all(i["num_threads"] == BLAS_THREADS for i in inside)
        after = {i["filepath"]: i["num_threads"] for i in threadpoolctl.threadpool_info() if i["user_api"] == "blas"}
        assert after == before


def _blas_threads_after_a_solve() -> list:
    """In a worker: solve a point, then every BLAS library's (prefix, threads)."""
    import threadpoolctl

    from rodopt.analysis.chunks import blas_limit
    rodopt.solve(cantilever(1.0), 8)
    with blas_limit():  # registers CasADi's OpenBLAS with threadpoolctl (the limit is already held)
        pass
    return [(i["prefix"], i["num_threads"]) for i in threadpoolctl.threadpool_info() if i["user_api"] == "blas"]


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="OpenBLAS starts one thread on one core: nothing to limit")
def test_a_spawned_pool_worker_holds_casadis_openblas_to_one_thread():
    """A local pool worker started by spawn (forkserver, Python 3.14's default on Linux,
    starts as fresh) has not loaded CasADi's OpenBLAS when its initializer holds the BLAS
    limit: the initializer loads it first, so that the limit covers it (it ran with one
    thread per core before)."""
    pytest.importorskip("threadpoolctl")
    from rodopt.analysis import executors
    with cf.ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn"),
                                initializer=executors._worker_init) as ex:
        got = ex.submit(_blas_threads_after_a_solve).result(timeout=120)
    assert ("libcasadi-tp-openblas", 1) in got and all(n == 1 for _, n in got)


def test_a_point_whose_reactions_fail_is_a_row_that_says_so(monkeypatch):
    """A single-level result computes its reactions when the row reads them: an error
    there is the row's message (the equilibrium itself was checked), never the end of
    the chunk."""
    import rodopt.nlp.assemble as A

    def broken(*args):
        raise RuntimeError("no reactions today")
    monkeypatch.setattr(A, "reactions_of", broken)
    df = rodopt.sweep(cantilever, {"alpha": [1.0, 1.5, 2.0]}, 20, workers=1, stability=False, batch=1)
    assert len(df) == 3 and df["success"].all() and df.attrs["complete"]
    assert all("reactions failed: RuntimeError: no reactions today" in m for m in df["message"])
    assert "start_fx" not in df.columns


def test_a_dask_sweep_whose_workers_all_leave_stops_incomplete_and_resumes(tmp_path, monkeypatch):
    """A real ``LocalCluster`` whose only worker leaves after the first chunk and is never
    replaced: the sweep stops after ``WORKERLESS_SECONDS`` without a worker (incomplete,
    saying why) instead of waiting for ever; run again with the same output, the rest is
    solved here, no point missing or twice."""
    distributed = pytest.importorskip("distributed")
    from rodopt.analysis import executors
    monkeypatch.setattr(executors, "WORKERLESS_SECONDS", 1.0)
    alphas = np.linspace(0.5, 6.0, 24)
    out = tmp_path / "left.parquet"
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None,
                                  silence_logs=50) as cluster, distributed.Client(cluster) as client:
        def leave(done, total):  # after the first chunk: the worker goes, none comes back
            if client.nthreads():
                cluster.scale(0)
                deadline = time.monotonic() + 20
                while client.nthreads() and time.monotonic() < deadline:
                    time.sleep(0.05)
        df = rodopt.sweep(cantilever, {"alpha": alphas}, 20, out=out, scheduler=client, chunk_size=2,
                          stability=False, progress=leave)
        assert client.status == "running"  # the user's Client is left open
    assert not df.attrs["complete"] and "no worker for 1 s" in df.attrs["message"]
    assert "no worker for 1 s" in df.attrs["stopped"] and "same out= to resume" in df.attrs["message"]
    assert 2 <= len(df) < 24 and df["point"].is_unique and df["success"].all()
    rest = rodopt.sweep(cantilever, {"alpha": alphas}, 20, out=out, workers=1, stability=False)
    assert rest.attrs["complete"] and sorted(rest["point"]) == list(range(24)) and rest["success"].all()
    assert rest.attrs["stopped"] == ""
    assert sorted(pd.read_parquet(out)["point"]) == list(range(24))


def test_the_workerless_count_starts_again_when_a_chunk_finishes():
    """The check counts only an unbroken stretch without a worker: a chunk that finishes
    (``progressed``) starts it again, so an earlier gap does not shorten a later one, and a
    stretch of ``WORKERLESS_SECONDS`` stops the sweep."""
    from rodopt.analysis import executors
    alive, now = [False], [0.0]

    class Client:
        def nthreads(self):
            return {"w": 1} if alive[0] else {}
    check = executors.Workerless(Client(), "tcp://x:1", clock=lambda: now[0])
    wait, poll = executors.WORKERLESS_SECONDS, executors.POLL_SECONDS
    while now[0] < wait - 10.0:  # 50 s without a worker ...
        assert check() is None
        now[0] += poll
    now[0] += 0.3
    check.progressed()  # ... then a chunk finishes (its worker came back for it) ...
    t0 = now[0]
    while now[0] < t0 + wait:  # ... and the next stretch counts from the first poll after it
        now[0] += poll
        assert check() is None, now[0] - t0
    now[0] = t0 + poll + wait
    assert "no worker for" in check()
    alive[0] = True  # a worker: no stop, and the count starts again
    now[0] += poll
    assert check() is None and check.since is None


def test_the_workerless_stretch_starts_when_the_scheduler_answers():
    """A slow scheduler (its first answer after 30 s, then 1 s each) does not shorten the
    stretch: it counts from the first answer that found no worker."""
    from rodopt.analysis import executors
    now = [0.0]
    delays = iter([30.0] + [1.0] * 1000)

    class SlowClient:
        def nthreads(self):
            now[0] += next(delays)
            return {}
    check = executors.Workerless(SlowClient(), "tcp://x:1", clock=lambda: now[0])
    while (why := check()) is None:
        assert now[0] < 30.0 + executors.WORKERLESS_SECONDS
    assert now[0] == 30.0 + executors.WORKERLESS_SECONDS and "no worker for" in why


class _Stalling(cf.Executor):
    """Runs the first ``ready`` tasks at once, then hands out futures that never finish
    (a cluster whose workers are gone)."""

    def __init__(self, ready: int) -> None:
        self.ready = ready

    def submit(self, fn, /, *args, **kwargs):
        future = cf.Future()
        if self.ready > 0:
            self.ready -= 1
            future.set_result(fn(*args, **kwargs))
        return future

    def shutdown(self, wait=True, **kwargs):
        pass


def _stalled_runner(monkeypatch, nthreads):
    """``open_runner`` replaced by a Dask-like runner over ``_Stalling`` whose no-worker
    check asks ``nthreads`` (a fake client), on a fast clock."""
    from rodopt.analysis import executors
    now = [0.0]

    class Client:
        def nthreads(self):
            now[0] += 10.0
            return nthreads()
    monkeypatch.setattr(executors, "POLL_SECONDS", 0.01)
    ex = _Stalling(ready=2)
    runner = executors.Runner("dask", 1, lambda: ex, description="a fake cluster",
                              stall_reason=executors.Workerless(Client(), "tcp://fake:1", clock=lambda: now[0]))
    monkeypatch.setattr(executors, "open_runner", lambda workers=None, scheduler=None: runner)


def test_cli_sweep_stopped_by_a_cluster_without_workers_exits_1_and_says_why(capsys, tmp_path, monkeypatch):
    _stalled_runner(monkeypatch, dict)
    out = tmp_path / "s.csv"
    code, stdout, err = run(capsys, "sweep", "cantilever-tip-load", "--set", "alpha=0.5:2:6", "--N", 10,
                            "--chunk-size", 2, "--no-stability", "--out", out, "--json")
    reason = "the Dask cluster at tcp://fake:1 has had no worker for 60 s"
    assert code == 1 and f"rodopt: stopped: {reason}: 4 of 6 points kept" in err
    rec = json.loads(stdout)
    assert rec["stopped"] == reason and not rec["complete"] and rec["finished"] == 4
    monkeypatch.undo()  # the real runner again: the same command resumes in this process
    code, stdout, _ = run(capsys, "sweep", "cantilever-tip-load", "--set", "alpha=0.5:2:6", "--N", 10,
                          "--chunk-size", 2, "--no-stability", "--out", out, "--json", "--workers", 1)
    assert code == 0 and json.loads(stdout)["stopped"] == "" and len(pd.read_csv(out)) == 6  # resumed


def test_cli_sweep_interrupted_exits_130(capsys, tmp_path, monkeypatch):
    def interrupt():
        raise KeyboardInterrupt
    _stalled_runner(monkeypatch, interrupt)
    code, _, err = run(capsys, "sweep", "cantilever-tip-load", "--set", "alpha=0.5:2:6", "--N", 10,
                       "--chunk-size", 2, "--no-stability", "--out", tmp_path / "s.csv")
    assert code == 130 and "rodopt: interrupted: 4 of 6 points kept" in err and "stopped" not in err


def test_a_chunk_lost_with_its_worker_does_not_count_as_progress(monkeypatch):
    """Only a chunk a worker ran restarts the no-worker count: one that failed because its
    worker was lost (Dask's KilledWorker) says the opposite."""
    from rodopt.analysis import executors

    class KilledWorker(Exception):
        pass

    class Lost(cf.Executor):
        def submit(self, fn, /, *args, **kwargs):
            future = cf.Future()
            future.set_exception(KilledWorker("gone"))
            return future

    class Check:
        calls = 0

        def __call__(self):
            return None

        def progressed(self):
            Check.calls += 1
    for executor, ran in ((Lost(), False), (_Stalling(ready=10**6), True)):
        Check.calls = 0
        runner = executors.Runner("dask", 1, lambda ex=executor: ex, stall_reason=Check())
        monkeypatch.setattr(executors, "open_runner", lambda workers=None, scheduler=None, r=runner: r)
        df = rodopt.sweep(cantilever, {"alpha": [1.0, 1.5, 2.0, 2.5]}, 10, stability=False, chunk_size=2, retries=0)
        assert df.attrs["complete"] and len(df) == 4 and df["success"].all() == ran
        assert (Check.calls > 0) == ran, (ran, Check.calls)


def test_a_dask_scheduler_without_workers_is_refused_not_waited_on(monkeypatch):
    """A scheduler that no worker joins within ``CONNECT_TIMEOUT`` is bad input (a
    ValueError that says what to start), not a sweep that waits for ever; a Client of the
    user's own is left open."""
    distributed = pytest.importorskip("distributed")
    from rodopt.analysis import executors
    monkeypatch.setattr(executors, "CONNECT_TIMEOUT", 1)
    with distributed.LocalCluster(n_workers=0, processes=False, dashboard_address=None, silence_logs=50) as cluster:
        with pytest.raises(ValueError, match="no worker joined within 1 s"):
            rodopt.sweep(cantilever, {"alpha": [1.0, 2.0]}, 20, scheduler=cluster.scheduler_address)
        with distributed.Client(cluster) as client:
            with pytest.raises(ValueError, match="no worker joined"):
                rodopt.sweep(cantilever, {"alpha": [1.0, 2.0]}, 20, scheduler=client)
            assert client.status == "running"
