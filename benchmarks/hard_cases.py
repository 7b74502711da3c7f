"""Issue 5 benchmark: run every hard case once and tabulate what rodopt did.

For each case: rodopt's status, IPOPT iterations, wall time, the error against a
reference where one exists (closed form, solve_bvp elastica, or the discrete closed
form), and the strategy that got there (default guess, perturbation along the critical
mode, continuation, a user guess).  A ValueError raised before IPOPT is a row too.
Writes ``results/hard-cases.md`` atomically (``rodopt._atomic``: a temporary file in
``results/``, then ``os.replace``).

Run: ``python benchmarks/hard_cases.py`` (about 10 s on 2 cores).
"""
from __future__ import annotations

import math
import os
import platform
import tempfile
import time
from pathlib import Path

import casadi
import numpy as np
from scipy.optimize import brentq

import rodopt as R
from rodopt import references as ref
from rodopt.atomic import atomic_write_text

ROD = R.Rod()
ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "results" / "hard-cases.md"
TIP_ALPHA2 = np.array([0.839358279175, -0.493457480397, 0.0])  # elliptic integrals


def _text(value, res) -> str:
    return value(res) if callable(value) else value


class Table:
    """Rows of the hard-case table."""

    def __init__(self) -> None:
        self.rows: list[tuple] = []

    def run(self, case: str, did: str, fn, error="—", note=""):
        """Time ``fn()`` (a Result, or a ValueError before IPOPT) and add its row;
        ``error`` and ``note`` are strings or functions of the Result.  Returns the
        Result, or None if ``fn`` raised ValueError."""
        t0 = time.perf_counter()
        try:
            res = fn()
        except ValueError as exc:
            self.rows.append((case, did, "ValueError", "—", f"{time.perf_counter() - t0:.3f}", "—", "—",
                              f"rejected before IPOPT: {str(exc)[:90]}"))
            return None
        seconds = time.perf_counter() - t0
        if not isinstance(res, R.Result):  # a constructor that should have refused
            self.rows.append((case, did, "accepted", "—", f"{seconds:.3f}", "—", "—", "NOT REJECTED"))
            return None
        self.rows.append((case, did, res.status, res.stats.iterations, f"{seconds:.3f}",
                          _text(error, res), res.stability.verdict, _text(note, res)))
        return res

    def markdown(self) -> str:
        head = ("| hard case | what rodopt did | status | iterations | time s | error vs reference "
                "| stability | note |\n|---|---|---|---|---|---|---|---|\n")
        cell = lambda c: str(c).replace("|", "\\|")  # noqa: E731  (messages contain |a·b|)
        return head + "".join("| " + " | ".join(cell(c) for c in row) + " |\n" for row in self.rows)


def shape_err(exact):
    def text(res) -> str:
        c = R.compare(res, exact)
        return f"shape {c.shape_error:.2e} L, energy rel {c.energy_relative:.1e}"
    return text


def turn(res) -> float:
    return float(res.tangent_angles[-1] - res.tangent_angles[0])


def stadium(gap: float, L: float = 1.0):
    """C¹ U-turn guess: straight, semicircle of diameter ``gap``, straight."""
    a, rr = (L - math.pi * gap / 2) / 2, gap / 2

    def curve(s):
        s = np.asarray(s, dtype=float)
        ph = np.clip((s - a) / rr, 0.0, math.pi)
        x = np.where(s <= a, s, np.where(ph < math.pi, a + rr * np.sin(ph), a - (s - a - math.pi * rr)))
        y = np.where(s <= a, 0.0, rr - rr * np.cos(ph))
        return np.column_stack([x, y, np.zeros_like(s)])
    return curve


def hanging(alpha: float, L: float = 1.0):
    """Cantilever along +x under (0, −α B/L², 0): a quarter arc of length min(L/2, 2L/√α)
    (the clamp boundary layer), then straight down."""
    ell = min(0.5 * L, 2.0 * L / math.sqrt(alpha))
    k = (math.pi / 2) / ell

    def curve(s):
        sa = np.minimum(s, ell)
        return np.column_stack([np.sin(k * sa) / k, -(1.0 - np.cos(k * sa)) / k - np.maximum(s - ell, 0.0),
                                np.zeros_like(s)])
    return curve


def u_turns(t: Table) -> None:
    for gap in (0.3, 1e-4):
        exact = ref.planar_elastica((0.0, gap), math.pi)
        sc = R.Scene(ROD, R.Clamp(), R.Clamp(position=(0, gap, 0), tangent=(-1, 0, 0)))
        for variant in ("sin", "tan"):
            t.run(f"U-turn, opposite clamps {gap:g} L apart, N=100, {variant}²", "default arc guess",
                  lambda: R.solve(sc, N=100, variant=variant), shape_err(exact),
                  lambda r: f"tangent turn {turn(r):+.3f} rad"
                            + (" — another, self-crossing minimum" if abs(turn(r) - math.pi) > 1 else ""))
        if gap < 0.01:
            t.run(f"U-turn {gap:g} L apart, N=100, sin²", "user guess: straight–semicircle–straight",
                  lambda: R.solve(sc, N=100, initial=stadium(gap)), shape_err(exact), "the minimal U")


def rings(t: Table) -> None:
    M = 2 * math.pi
    sc = R.Scene(ROD, R.Clamp(), R.Free(moment=M))
    for N in (4, 5, 6, 7, 10):
        h = 1.0 / N

        def error(res, N=N, h=h):
            if M * h > 1:
                return "no discrete equilibrium (M h/B > 1)"
            th = math.asin(M * h / 2) + np.arange(N) * math.asin(M * h)
            X = np.vstack([[0, 0], np.cumsum(h * np.column_stack([np.cos(th), np.sin(th)]), axis=0)])
            return (f"tip {np.linalg.norm(res.tip):.3f} L from the ring's closure; "
                    f"{np.abs(res.positions[:, :2] - X).max():.1e} from the discrete closed form")
        t.run(f"ring by end moment 2πB/L, N={N}, sin²", "default straight guess", lambda: R.solve(sc, N=N),
              error, "sin² node resists at most B/h: θ_end runs away" if M * h > 1 else "")
    t.run("ring by end moment 2πB/L, N=4, tan²", "default straight guess", lambda: R.solve(sc, N=4, variant="tan"),
          lambda r: f"tip {np.linalg.norm(r.tip):.3f} L from closure", "tan² is unbounded: an equilibrium exists")


def crossed_loop(t: Table) -> None:
    text = (ROOT / "problems" / "clamped-loop.toml").read_text()
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "crossed-loop.toml"
        path.write_text(text.replace('"-0.1*L"', '"0.1*L"'))
        prob = R.problem(str(path))
        exact = ref.planar_elastica((0.1, 0.0), 2 * math.pi)
        t.run("clamped loop, ends crossed (end at +0.1 L), N=200", "default arc guess",
              lambda: prob.solve(N=200, initial="default"),
              lambda r: f"energy {r.energy:.2f} vs loop {exact.energy:.2f} B/L",
              lambda r: f"winding {turn(r) / (2 * math.pi):+.2f}: a double loop")
        prob.reference  # computed (solve_bvp, ~0.5 s) outside the timing
        t.run("clamped loop, ends crossed, N=200", "guess: the −0.1 L loop of the problem file",
              lambda: prob.solve(N=200, initial="reference"), shape_err(exact))


def bifurcation(t: Table) -> None:
    P = 1.05 * math.pi**2
    d = brentq(lambda d: ref.euler_pinned(d).reactions["start"]["force"][0] - P, 1e-9, 1.0, xtol=1e-15)
    exact = ref.euler_pinned(d)
    sc = R.Scene(ROD, R.Pin(), R.Pin(position=(1, 0, 0), slide=(1, 0, 0), force=(-P, 0, 0)))
    for N in (100, 200):
        case = f"pinned strut, dead load 1.05 π²B/L², N={N}"
        straight = t.run(case, "default straight guess", lambda: R.solve(sc, N=N), "straight rod: a KKT point",
                         lambda r: f"{r.stability.negative} negative eigenvalue")
        t.run(case, "perturbed along the critical mode, re-solved",
              lambda: R.solve(sc, N=N, initial=straight.positions + 1e-2 * straight.stability.modes[0]),
              lambda r: f"end shortening {abs(1 - r.tip[0] - exact.delta):.1e} L (Δ/L = {exact.delta:.5f})",
              lambda r: f"ΔE = {r.energy - straight.energy:+.4f} B/L")
    crit = R.Scene(ROD, R.Pin(), R.Pin(position=(1, 0, 0), slide=(1, 0, 0), force=(-math.pi**2, 0, 0)))
    t.run("straight strut at exactly π²B/L², N=50", "default straight guess", lambda: R.solve(crit, N=50),
          lambda r: f"smallest eigenvalue {r.stability.smallest:.2e}", "discrete critical load π²(sin x/x)² < π²")


def twist(t: Table) -> None:
    E0 = (2 * math.pi * 5) ** 2 / 2
    sc = R.Scene(ROD, R.Clamp(), R.Clamp(position=(0.9, 0, 0), turns=5))
    t.run("5 turns, far clamp fixed at 0.9 L, N=60", "default arc guess, turns spread linearly",
          lambda: R.solve(sc, N=60), lambda r: f"E = {r.energy:.1f} < straight twisted {E0:.1f} B/L",
          lambda r: f"bending {r.bending_energy:.1f}")
    branch = {}

    def follow():
        branch["b"] = R.continuation(lambda tw: R.Scene(ROD, R.Clamp(), R.Clamp(position=(0.95, 0, 0), turns=tw)),
                                     np.linspace(0, 5, 21), N=60)
        return branch["b"].results[-1]
    t.run("5 turns, far clamp fixed at 0.95 L, N=60", "continuation in turns (21 steps)", follow,
          lambda r: f"E = {r.energy:.1f} < {E0:.1f} B/L", lambda r: branch["b"].message)
    sc = R.Scene(ROD, R.Clamp(), R.Clamp(position=(1, 0, 0), slide=(1, 0, 0), turns=5))
    straight = t.run("5 turns, far clamp sliding, no force, N=60", "default straight guess", lambda: R.solve(sc, N=60),
                     lambda r: f"E = CΘ²/2L to {abs(r.energy / E0 - 1):.0e}",
                     lambda r: f"{r.stability.negative} negative eigenvalues")
    t.run("5 turns, far clamp sliding, no force, N=60", "perturbed along the critical mode",
          lambda: R.solve(sc, N=60, initial=straight.positions + 1e-2 * straight.stability.modes[0]),
          lambda r: f"E = {r.energy:.2f} B/L", "twist released (no self-contact is modelled)")


def stiffness(t: Table) -> None:
    for C, turns in ((1e-3, 10.0), (1e3, 0.5 * ref.greenhill_critical_twist() / (2 * math.pi * 1e3))):
        sc = R.Scene(R.Rod(1, 1, C), R.Clamp(), R.Clamp(position=(1, 0, 0), slide=(1, 0, 0), turns=turns))
        exact = ref.greenhill(turns, 1, 1, C)
        t.run(f"Greenhill below threshold, C/B = {C:g}, {turns:.3g} turns, N=50", "default straight guess",
              lambda: R.solve(sc, N=50), lambda r: f"energy rel {abs(r.energy / exact.energy - 1):.1e}")
    for C, w in ((1e-3, 3.0), (1e3, 3e-3)):
        h = ref.helix(0.5, 1.0, 1, 1, C, twist_rate=w)
        cs, ce = h.clamps["start"], h.clamps["end"]
        sc = R.Scene(R.Rod(1, 1, C), R.Clamp(position=cs["position"], tangent=cs["tangent"], normal=cs["d2"]),
                     R.Clamp(position=ce["position"], tangent=ce["tangent"], normal=ce["d2"]))
        t.run(f"helix (r 0.5, pitch 1), C/B = {C:g}, ω = {w:g}, N=100", "default arc guess",
              lambda: R.solve(sc, N=100), shape_err(h))
    for turns, N in ((26, 50), (100, 50), (100, 400)):
        sc = R.Scene(R.Rod(1, 1, 1e-3), R.Clamp(), R.Clamp(position=(1, 0, 0), slide=(1, 0, 0), turns=turns))
        exact = ref.greenhill(turns, 1, 1, 1e-3)
        t.run(f"Greenhill C/B = 1e-3, {turns} turns, N={N}", "default straight guess", lambda: R.solve(sc, N=N),
              lambda r: f"energy rel {abs(r.energy / exact.energy - 1):.1e}",
              "SILENT: twist per edge > π aliases (2·turns ≥ N)" if 2 * turns >= N else "resolved")


def large_loads(t: Table) -> None:
    for alpha, N in ((1e3, 100), (1e5, 100), (1e5, 1000)):
        sc = R.Scene(ROD, R.Clamp(), R.Free(force=(0, -alpha, 0)))
        exact = ref.cantilever_tip_load(alpha, -math.pi / 2)
        case = f"cantilever, tip load α = PL²/B = {alpha:g} across it, N={N}"
        t.run(case, "default guess", lambda: R.solve(sc, N=N), shape_err(exact),
              lambda r: f"end angle {r.tangent_angles[-1]:+.3f} (hanging: −1.571)")
        t.run(case, "user guess: quarter arc of length 2L/√α, then straight", lambda: R.solve(sc, N=N,
              initial=hanging(alpha)), shape_err(exact), "the clamp boundary layer is 1/√α")
    sc = lambda a: R.Scene(ROD, R.Clamp(), R.Free(force=(0, -a, 0)))  # noqa: E731
    exact = ref.cantilever_tip_load(1e3, -math.pi / 2)
    branch = {}

    def follow():
        branch["b"] = R.continuation(sc, np.geomspace(1.0, 1e3, 13), N=100, stability=False)
        return branch["b"].results[-1]
    t.run("cantilever, tip load α = 1000, N=100", "continuation in the load (13 steps, geometric)", follow,
          shape_err(exact), lambda r: f"{sum(x.stats.iterations for x in branch['b'].results)} iterations in all")


def resolution_and_scale(t: Table) -> None:
    sc = R.Scene(ROD, R.Clamp(), R.Free(force=(0, -2, 0)))
    t.run("cantilever α = 2, N = 100000", "default straight guess", lambda: R.solve(sc, N=100_000),
          lambda r: f"tip {np.linalg.norm(r.tip - TIP_ALPHA2):.1e} L (elliptic)",
          lambda r: f"build {r.stats.build_seconds:.2f} s")
    framed = R.Scene(ROD, R.Clamp(), R.Clamp(position=(0.5, 0.3, 0.2), tangent=(0, 1, 0), turns=0.3))
    for scene, N, name in ((sc, 2, "cantilever"), (R.Ring(ROD, turns=0.5), 3, "ring ½ turn"),
                           (framed, 2, "framed clamped–clamped")):
        t.run(f"{name} at its smallest N = {N}", "default guess", lambda: R.solve(scene, N=N), "—",
              "N − 1 raises ValueError")
    summary = {}

    def scales():
        base, worst, its = None, 0.0, set()
        for L, E in ((1.0, 1.0), (1e-6, 1e12), (1e-3, 1e7), (1.0, 2e11), (1e3, 1e3), (1e3, 1e12)):
            rod = R.Rod.circular(L, L / 100, E)
            B = rod.bending
            res = R.solve(R.Scene(rod, R.Clamp(), R.Clamp(position=(0.5 * L, 0.3 * L, 0.2 * L), tangent=(0, 1, 0),
                                                          turns=0.3)), N=40)
            out = np.concatenate([res.tip / L, [res.energy * L / B], res.reactions["start"].force * L**2 / B])
            base = out if base is None else base
            worst = max(worst, float(np.max(np.abs(out - base) / np.maximum(np.abs(base), 1e-12))))
            its.add(res.stats.iterations)
        summary.update(worst=worst, its=sorted(its))
        return res
    t.run("framed clamped rod, L = 1 µm … 1 km, E = 1 kPa … 1 TPa (6 solves)", "scaled by L and B internally",
          scales, lambda r: f"max rel difference of scaled outputs {summary['worst']:.1e}",
          lambda r: f"iterations {summary['its']}")
    rod = R.Rod.circular(1e-6, 1e-8, 1e3)
    F = np.array([0.3, -2.0, 1.0]) * rod.bending / 1e-12
    t.run("3D cantilever, L = 1 µm, E = 1 kPa (B/L² = 7.9e-18 N)", "model chosen from the scene",
          lambda: R.solve(R.Scene(rod, R.Clamp(), R.Free(force=F)), N=40),
          lambda r: f"z-reaction {r.reactions['start'].force[2]:.1e} N, should be {-F[2]:.1e} N",
          lambda r: f"model {r.stats.model}" + (": SILENT, out-of-plane load dropped (absolute 1e-12 test)"
                                                if r.stats.model == "planar" else ""))


def poor_starts(t: Table) -> None:
    rng = np.random.default_rng(0)
    cant = R.Scene(ROD, R.Clamp(), R.Free(force=(0.3, -2.0, 1.0)))
    framed = R.Scene(ROD, R.Clamp(), R.Clamp(position=(0.5, 0.3, 0.2), tangent=(0, 1, 0), turns=0.3))
    ref_c, ref_f = R.solve(cant, N=40), R.solve(framed, N=40)
    for k in range(3):
        X = rng.standard_normal((41, 3))
        t.run(f"3D cantilever, random initial nodes (seed 0, draw {k})", "resampled to equal arcs",
              lambda: R.solve(cant, N=40, initial=X),
              lambda r: f"{np.abs(r.positions - ref_c.positions).max():.1e} L from the default solve")
        t.run(f"framed clamped rod, random initial nodes (draw {k})", "resampled to equal arcs",
              lambda: R.solve(framed, N=40, initial=X, max_iter=1000),
              lambda r: f"E = {r.energy:.3f} (default guess: {ref_f.energy:.3f}) B/L", "several minima")
    other = R.solve(R.Scene(ROD, R.Clamp(), R.Free(force=(0, -2, 0))), N=50)
    t.run("framed clamped rod from a planar cantilever Result", "resampled 51 → 41 nodes",
          lambda: R.solve(framed, N=40, initial=other),
          lambda r: f"E = {r.energy:.3f} (default guess: {ref_f.energy:.3f}) B/L")


def bad_input(t: Table) -> None:
    free = R.Scene(ROD, R.Clamp(), R.Free())
    for name, make in [
        ("clamped ends 1.08 L apart", lambda: R.Scene(ROD, R.Clamp(), R.Clamp(position=(0.6, 0.9, 0)))),
        ("clamp normal parallel to its tangent", lambda: R.Clamp(tangent=(0, 0, 1), normal=(0, 0, 2))),
        ("NaN in a pin position", lambda: R.Pin(position=(0, math.nan, 0))),
        ("inf in a distributed load", lambda: R.UniformLoad((0, -math.inf, 0))),
        ("tol = NaN", lambda: R.solve(free, N=10, tol=math.nan)),
        ("N = 0", lambda: R.solve(free, N=0)),
    ]:
        t.run(name, "validation", make)
    t.run("sliding pin pulled along its slide, free end (no equilibrium)", "default straight guess",
          lambda: R.solve(R.Scene(ROD, R.Pin(slide=(1, 0, 0), force=(1, 0, 0)), R.Free()), N=10),
          "—", "accepted by Scene; fails only after 500 iterations")


def main() -> None:
    t = Table()
    t0 = time.perf_counter()
    for section in (u_turns, rings, crossed_loop, bifurcation, twist, stiffness, large_loads,
                    resolution_and_scale, poor_starts, bad_input):
        section(t)
    total = time.perf_counter() - t0
    text = (
        "# Hard cases (issue 5)\n\n"
        "Generated by `python benchmarks/hard_cases.py`; do not edit by hand.  "
        f"Machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}, CasADi {casadi.__version__}; total {total:.1f} s.  "
        "Units: B = L = 1 unless stated; errors in units of L (shape: max node distance "
        "from the reference at equal arc length).  References: solve_bvp elastica "
        "(`rodopt.references.planar_elastica`), Euler's dead-load elastica (`euler_pinned` at "
        "the shortening whose load is P), the elliptic cantilever, Greenhill and helix closed "
        "forms, and the discrete closed form of the end-moment ring.  Rows marked SILENT are "
        "successes that are wrong; the tests for them are `xfail(strict=True)` in "
        "tests/test_hard_cases.py, with patches in the issue note.\n\n" + t.markdown())
    OUT.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(OUT, text)  # temporary file in results/, then os.replace
    print(text)


if __name__ == "__main__":
    main()
