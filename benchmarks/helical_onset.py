"""The onset of wall-climbing and helical buckling of a heavy rod in a horizontal tube
(issue 14), measured by rodopt and set beside the published estimates.

Scene (the one of ``tests/test_contact.py::test_onset_of_sinusoidal_buckling_on_the_bottom_of_a_tube``):
a rod (B = 1, radius a = 0.002, length L = 1 or 2) inside a horizontal tube along x whose
clearance is r = 0.01 (centreline within r of the axis), its weight q = 200 per length
(``UniformLoad`` along −y), pinned at both ends on the bottom of the tube (y = −r), the far
pin sliding along x under the axial dead force F (compression), ``model="spatial"``.
Forces are given in units of √(Bq/r) (= 141.4 here), in which the long-rod sinusoidal
onset is Dawson & Paslay's 2.

How it is followed.  ``rodopt.continuation`` in F from 1.9 √(Bq/r) upward, ``seek="stable"``
(a point the reduced Hessian finds unstable is stepped along its negative modes to a
stable one: this is how the straight rod leaves the bottom past the sinusoidal onset, and
how the branch jumps where the equilibrium it follows ends), coarse steps of 0.05 and then
fine steps of 0.002 across each transition, started from the coarse point below it.

Measured along the branch: the angular position of the centreline around the tube axis,
φ = atan2(z, −y) (φ = 0 on the bottom), at the nodes lying on the wall (distance from the
axis ≥ r − 1e-7; near the pins, and between the wall's contact stretches, the rod leaves
the wall and may pass close to the axis, where φ means nothing: a node passing the axis
turns φ by π with no change of shape, so φ over the whole rod counts false turns), and

- F_climb: the first F where a node on the wall is above the tube's mid-height
  (|φ| > π/2: the rod climbs the wall to the side; interpolated linearly in max |φ|
  between the fine points);
- F_turn: the first F where φ, unwrapped along one contiguous stretch of wall contact,
  spans 2π (a full turn on the wall: a helix); it jumps there, so it is given as the
  fine bracket's upper end (bracket width 0.002);
- the stability verdict and the smallest reduced-Hessian eigenvalue at every point, the
  fraction of nodes on the wall, and the jumps (the span changing by more than π between
  neighbouring points);
- the physical checks at every point: no penetration (max distance of a node from the
  axis minus r, which IPOPT's bound relaxation allows up to 1e-8 L), global force balance
  (pins + contact + weight + F, relative to qL), contact forces pointing inward
  (their inward radial component ≥ 0) and normal (their part along the tube's surface).

Published estimates (energy methods with an assumed buckled shape: estimates, not exact
bifurcations of this scene; see results/helical-onset.md for the sources):
Chen, Lin & Cheatham (1990) helical 2√2 ≈ 2.83; Wu & Juvkam-Wold (1993) 2(2√2 − 1) ≈ 3.66
(≈ 1.8 × sinusoidal, 1.3 × Chen's).

Run: ``python benchmarks/helical_onset.py`` (about 10 min on 2 cores); writes
``results/helical-onset.md`` (``--out``).  ``--quick`` runs only L = 1 at N = 100.
"""
from __future__ import annotations

import argparse
import datetime
import math
import os
import platform
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import rodopt as R
from rodopt.atomic import atomic_write_text
from rodopt.nlp.ipopt import CONTACT_WARM_START

#: the scene's numbers (B = 1)
CLEARANCE, RADIUS, WEIGHT = 0.01, 0.002, 200.0
#: the force unit √(Bq/r)
UNIT = math.sqrt(WEIGHT / CLEARANCE)
#: published estimates in units of √(Bq/r)
DAWSON_PASLAY = 2.0
CHEN_LIN_CHEATHAM = 2.0 * math.sqrt(2.0)
WU_JUVKAM_WOLD = 2.0 * (2.0 * math.sqrt(2.0) - 1.0)


def scene(F: float, length: float = 1.0) -> R.Scene:
    """The heavy rod pinned on the bottom of the tube under the axial dead force ``F``.

    Parameters
    ----------
    F : float
        Axial compression at the sliding pin, in units of B/L² of L = 1 (not of √(Bq/r)).
    length : float
        The rod's length; the pins are at x = 0 and x = length.
    """
    tube = R.Cylinder(point=(0, 0, 0), axis=(1, 0, 0), radius=CLEARANCE + RADIUS, inside=True)
    return R.Scene(R.Rod(length=length, radius=RADIUS), R.Pin(position=(0, -CLEARANCE, 0)),
                   R.Pin(position=(length, -CLEARANCE, 0), slide=(1, 0, 0), force=(-F, 0, 0)),
                   loads=(R.UniformLoad((0, -WEIGHT, 0)),), obstacles=(tube,))


def wall_angles(res) -> tuple[float, float, float]:
    """φ = atan2(z, −y) on the nodes lying on the wall.

    Returns
    -------
    max_phi : float
        max |φ| over the nodes on the wall, in [0, π] (rad).
    span : float
        The largest span of φ unwrapped along one contiguous stretch of wall nodes (rad).
    wall : float
        The fraction of nodes on the wall.
    """
    X = res.positions
    phi = np.arctan2(X[:, 2], -X[:, 1])
    on = np.hypot(X[:, 1], X[:, 2]) >= CLEARANCE - 1e-7
    if not on.any():
        return 0.0, 0.0, 0.0
    edges = np.flatnonzero(np.diff(np.concatenate([[0], on.astype(int), [0]])))
    span = max(float(np.ptp(np.unwrap(phi[i:j]))) for i, j in zip(edges[::2], edges[1::2]))
    return float(np.max(np.abs(phi[on]))), span, float(on.mean())


@dataclass
class Point:
    """One equilibrium of the branch and its checks (forces in units of √(Bq/r))."""

    force: float
    max_phi: float
    span: float
    wall: float
    verdict: str
    smallest: float
    iterations: int
    penetration: float
    balance: float
    min_normal: float
    tangential: float

    @property
    def state(self) -> str:
        """straight / sinusoidal / climbing / helical, by the angle criteria."""
        if self.max_phi < 1e-6:
            return "straight"
        if self.span >= 2 * math.pi:
            return "helical"
        return "climbing" if self.max_phi > math.pi / 2 else "sinusoidal"


def checks(res, F: float, length: float) -> dict:
    """The physical checks of one equilibrium.

    Returns
    -------
    dict
        ``penetration``: max over nodes of (distance from the axis − r), length units;
        ``balance``: |pins + contact + weight + F| / (qL); ``min_normal``: the smallest
        inward radial contact force of a node over the largest; ``tangential``: the largest
        part of a node's contact force along the tube's surface over the largest force.
    """
    X = res.positions
    rho = np.hypot(X[:, 1], X[:, 2])
    total = (res.contact.total + res.reactions["start"].force + res.reactions["end"].force
             + [-F, -WEIGHT * length, 0.0])
    f = res.contact.forces
    inward = -np.stack([np.zeros_like(rho), X[:, 1], X[:, 2]], axis=1) / rho[:, None]
    fn = np.sum(f * inward, axis=1)
    scale = max(np.max(np.abs(fn)), 1e-300)
    ft = np.linalg.norm(f - fn[:, None] * inward, axis=1)
    return dict(penetration=float(np.max(rho) - CLEARANCE),
                balance=float(np.linalg.norm(total) / (WEIGHT * length)),
                min_normal=float(np.min(fn) / scale), tangential=float(np.max(ft) / scale))


def follow(length: float, N: int, values, initial=None) -> tuple[list[Point], list]:
    """``rodopt.continuation`` over ``values`` (units of √(Bq/r)), stable points sought.

    A branch started from ``initial`` (a Result of the same structure) solves its first
    point with ``CONTACT_WARM_START`` too (IPOPT's default barrier start would push the
    start off the wall and may land on another equilibrium).

    Returns
    -------
    points : list of Point
    results : list of Result
    """
    extra = {} if initial is None else {"ipopt": dict(CONTACT_WARM_START)}
    br = R.continuation(lambda F: scene(F, length), np.asarray(values) * UNIT, N=N,
                        initial=initial, seek="stable", model="spatial", **extra)
    if not br.complete:
        raise RuntimeError(f"L={length}, N={N}: {br.message}")
    pts = []
    for F, res in zip(br.parameter, br.results):
        max_phi, span, wall = wall_angles(res)
        pts.append(Point(force=F / UNIT, max_phi=max_phi, span=span, wall=wall,
                         verdict=str(getattr(res.stability.verdict, "value", res.stability.verdict)),
                         smallest=float(res.stability.smallest),
                         iterations=res.stats.iterations, **checks(res, F, length)))
    return pts, br.results


@dataclass
class Onsets:
    """The measured onsets of one (L, N), in units of √(Bq/r)."""

    length: float
    N: int
    climb: float
    turn: float
    turn_below: float
    unturn: float = math.nan
    back: float = math.nan
    points: list = field(default_factory=list)
    down: list = field(default_factory=list)
    seconds: float = 0.0


def _first(pts, test) -> int:
    return next(i for i, p in enumerate(pts) if test(p))


def measure(length: float, N: int, top: float = 4.0, coarse: float = 0.05, fine: float = 0.002,
            down_step: float = 0.02) -> Onsets:
    """Coarse branch, then fine branches across the climbing and the full-turn transitions,
    then back down in F from the first helical point (steps ``down_step``)."""
    t0 = time.perf_counter()
    grid = np.round(np.arange(1.9, top + 1e-9, coarse), 6)
    pts, results = follow(length, N, grid)
    all_pts = list(pts)

    def refine(test):
        i = _first(pts, test)
        lo, hi = pts[i - 1].force, pts[i].force
        fine_pts, fine_res = follow(length, N, np.round(np.arange(lo, hi + 1e-9, fine), 6), initial=results[i - 1])
        if abs(fine_pts[0].max_phi - pts[i - 1].max_phi) > 1e-6 or not test(fine_pts[-1]) or test(fine_pts[0]):
            raise RuntimeError(f"L={length}, N={N}: the fine branch from F = {lo} left the coarse one")
        all_pts.extend(fine_pts)
        return fine_pts, fine_res

    fp, _ = refine(lambda p: p.max_phi > math.pi / 2)
    j = _first(fp, lambda p: p.max_phi > math.pi / 2)
    a, b = fp[j - 1], fp[j]
    climb = a.force + (math.pi / 2 - a.max_phi) * (b.force - a.force) / (b.max_phi - a.max_phi)
    fp, fr = refine(lambda p: p.span >= 2 * math.pi)
    j = _first(fp, lambda p: p.span >= 2 * math.pi)
    all_pts.sort(key=lambda p: p.force)
    # back down from the first helical point: where the full turn and the climbing end
    down, _ = follow(length, N, np.round(np.arange(fp[j].force, 2.3 - 1e-9, -down_step), 6), initial=fr[j])
    k = _first(down + [down[-1]], lambda p: p.span < 2 * math.pi)
    if k == 0:
        raise RuntimeError(f"L={length}, N={N}: the downward branch did not start on the helix")
    m = next((i for i, p in enumerate(down) if p.max_phi < math.pi / 2), len(down) - 1)
    return Onsets(length, N, climb, fp[j].force, fp[j - 1].force, down[k - 1].force, down[m].force,
                  all_pts, down, time.perf_counter() - t0)


def _fmt(x: float) -> str:
    return f"{x:.4f}"


def report(runs: list[Onsets], load: str) -> str:
    """The markdown of results/helical-onset.md."""
    sin_exact = {L: min((n * math.pi / L) ** 2 + (WEIGHT / CLEARANCE) * (L / (n * math.pi)) ** 2
                        for n in range(1, 60)) / UNIT for L in {r.length for r in runs}}
    lines = [
        "# Onset of wall-climbing and helical buckling of a heavy rod in a horizontal tube",
        "",
        "Generated by `python benchmarks/helical_onset.py` — do not edit by hand.",
        f"{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC, {platform.machine()}, "
        f"{os.cpu_count()} cores, load before the run: {load}.",
        "",
        "Scene: B = 1, rod radius a = 0.002, clearance r = 0.01, weight q = 200 per length, pins on the",
        "bottom of the tube at both ends, the far one sliding along the axis under the dead",
        "compression F; `model=\"spatial\"`, frictionless wall. Forces in units of √(Bq/r) = 141.42.",
        "Followed by `rodopt.continuation(..., seek=\"stable\")` from F = 1.9 upward (steps 0.05, then",
        "0.002 across each transition). φ(s) = atan2(z, −y): the angular position of the centreline",
        "around the tube axis (0 on the bottom).",
        "",
        "## Measured onsets (rodopt's own measurement)",
        "",
        "| L | N | h/L | sinusoidal onset, exact linear (min_n) | F_climb: max φ = π/2 "
        "| F_turn: φ spans 2π on the wall (bracket) | downward: last full turn | downward: back to "
        "sinusoidal | seconds |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in runs:
        lines.append(f"| {r.length:g} | {r.N} | {1 / r.N:.4f} | {_fmt(sin_exact[r.length])} | {_fmt(r.climb)} | "
                     f"{_fmt(r.turn)} ({_fmt(r.turn_below)} – {_fmt(r.turn)}) | {r.unturn:.2f} | {r.back:.2f} | "
                     f"{r.seconds:.0f} |")
    lines += ["", "Discretisation (N → 2N at the same L) and length (L → 2L at the same h):", ""]
    by = {(r.length, r.N): r for r in runs}
    for r in runs:
        twice = by.get((r.length, 2 * r.N))
        if twice:
            lines.append(f"- L = {r.length:g}, N = {r.N} → {2 * r.N}: F_climb changes by "
                         f"{twice.climb - r.climb:+.4f}, F_turn by {twice.turn - r.turn:+.4f} "
                         f"(the fine step is 0.002).")
    for r in runs:
        longer = next((s for s in runs if s.length == 2 * r.length and s.N == 2 * r.N), None)
        if longer:
            lines.append(f"- L = {r.length:g} → {longer.length:g} (same h): F_climb {_fmt(r.climb)} → "
                         f"{_fmt(longer.climb)}, F_turn {_fmt(r.turn)} → {_fmt(longer.turn)}.")
    lines += [
        "",
        "## Notes on the measurement",
        "",
        "- The rod does not stay on the wall everywhere: past the sinusoidal onset it leaves the wall",
        "  between contact stretches, and near the pins it crosses the tube's interior (the fraction",
        "  of nodes on the wall is in each branch's summary below). The published estimates assume",
        "  a long rod in continuous contact.",
        "- φ over the whole rod misleads: near the pins the rod passes close to the axis, and a node",
        "  passing by the axis turns atan2 by about π with no change of shape. Counted over the whole",
        "  rod this gives false full turns (at L = 1, N = 100 one at F ≈ 3.109, where the shape is",
        "  still the climbing one), so the onsets use the nodes on the wall only.",
        "- F_climb is a smooth crossing (max |φ| on the wall grows continuously). F_turn is a jump:",
        "  the point after it takes tens of IPOPT iterations and has another contact set, while the",
        "  smallest reduced-Hessian eigenvalue just before it is not near zero (see the jump lines",
        "  below): the climbing branch does not end at a smooth fold that the reduced Hessian on the",
        "  active set sees; where exactly it ends (a change of the contact set) is resolved here only",
        "  to the fine step 0.002.",
        "- Hysteresis: followed back down from the first helical point, the rod keeps a full turn on",
        "  the wall down to the 'last full turn' column and returns to the sinusoidal branch only at",
        "  the 'back to sinusoidal' column. The upward F_turn is the end of the climbing branch, not",
        "  the lowest force at which a helical equilibrium exists.",
        "- Every point is 'stable' by construction: `seek=\"stable\"` steps an unstable point along",
        "  its negative modes to a stable one. Which helical state a jump lands on (how many turns)",
        "  depends on the step.",
    ]
    lines += [
        "",
        "## Published estimates (long rods, units of √(Bq/r))",
        "",
        "| source | onset | kind of result |",
        "|---|---|---|",
        f"| Dawson & Paslay (1984), Chen, Lin & Cheatham (1990): sinusoidal | {DAWSON_PASLAY:.3f} | linear "
        "bifurcation of the straight rod on a foundation q/r; the long-rod limit of the exact min_n "
        "above (tested in tests/test_contact.py) |",
        f"| Chen, Lin & Cheatham (1990): helical | 2√2 = {CHEN_LIN_CHEATHAM:.3f} | energy method: a helix "
        "of assumed shape (m full turns) from the straight rod, F = 4m²π²B/L² + L²q/(2m²π²r) minimised |",
        f"| Wu & Juvkam-Wold (1993): helical | 2(2√2 − 1) = {WU_JUVKAM_WOLD:.3f} | energy/load-transfer "
        "argument over the sinusoidal-to-helical development plus experiments (\"about 1.8 × the "
        "sinusoidal, 1.3 × the so-called helical load\") |",
        f"| Qiu et al. (1996, 1998) as summarised by Wicks et al. (2008) | ≈ 1.3 × 2√2 ≈ {1.3 * CHEN_LIN_CHEATHAM:.2f} "
        "| sinusoidal mode unstable (approximate) |",
        f"| Mitchell (1997) as summarised by Wicks et al. (2008) | ≈ 2 × 2√2 ≈ {2 * CHEN_LIN_CHEATHAM:.2f} "
        "| helical displacement field in the equilibrium equations (approximate) |",
        "",
        "None of these is an exact statement for this scene (finite pinned rod; assumed shapes), so",
        "no test compares with them; tests/test_helical_onset.py is a regression guard of the",
        "measurement above plus physical checks.",
        "",
        "Sources: Chen–Lin–Cheatham formulas quoted in Ghalambor & Guo's course notes",
        "(https://www.coursehero.com/file/9092033/As-long-as-the-cemented-axial-tension-load-is-greater-than-the/:",
        "F_cr = 2(EIW/r)^½, helical F = 2.828(EIW/r)^½); Wu & Juvkam-Wold's abstracts",
        "(https://onepetro.org/SPEOKOG/proceedings-abstract/93POS/All-93POS/SPE-25503-MS/55658 and",
        "https://asmedigitalcollection.asme.org/energyresources/article-abstract/115/3/190/442218/):",
        "the ratios 1.8 and 1.3 only; the constant 2√2 − 1 (times the sinusoidal load) is from a",
        "secondary source (a torque-and-drag code's comment citing Wu & Juvkam-Wold 1993), not",
        "from the paper itself; the Chen energy formula with m, the transition range and the Qiu and",
        "Mitchell ratios from a summary of Wicks, Wardle & Pafitis (2008), Int. J. Mech. Sci.,",
        "\"Horizontal cylinder-in-cylinder buckling under compression and torsion\" (not the paper itself).",
        "",
        "## Along the branches",
        "",
    ]
    for r in runs:
        pts = r.points
        lines += [f"### L = {r.length:g}, N = {r.N}", "",
                  f"- stability verdicts: {sorted({p.verdict for p in pts})}; smallest eigenvalue "
                  f"over the branch {min(p.smallest for p in pts):.3g}",
                  "- jumps of the span by more than π between neighbouring points: "
                  + (", ".join(f"{a.force:.3f} → {b.force:.3f} (span {a.span:.2f} → {b.span:.2f}; smallest "
                               f"eigenvalue {a.smallest:.3g} → {b.smallest:.3g}, {b.iterations} IPOPT its)"
                               for a, b in zip(pts, pts[1:]) if abs(b.span - a.span) > math.pi) or "none"),
                  f"- fraction of the nodes on the wall: {min(p.wall for p in pts):.2f} … "
                  f"{max(p.wall for p in pts):.2f}",
                  f"- max penetration {max(p.penetration for p in pts):.2e} (length units; L = {r.length:g}), "
                  f"balance residual ≤ {max(p.balance for p in pts):.1e} qL, smallest inward contact force "
                  f"{min(p.min_normal for p in pts):.1e} × the largest, tangential part ≤ "
                  f"{max(p.tangential for p in pts):.1e} × the largest",
                  "", "| F | state | max abs φ on the wall | span of φ on a wall stretch | on the wall | verdict "
                  "| smallest eigenvalue | IPOPT its |",
                  "|---|---|---|---|---|---|---|---|"]
        for p in pts:
            lines.append(f"| {p.force:.3f} | {p.state} | {p.max_phi:.3f} | {p.span:.3f} | {p.wall:.2f} | "
                         f"{p.verdict} | {p.smallest:.3g} | {p.iterations} |")
        lines += ["", f"Back down from the first helical point (L = {r.length:g}, N = {r.N}):", "",
                  "| F | state | max abs φ on the wall | span of φ on a wall stretch | on the wall | verdict "
                  "| smallest eigenvalue | IPOPT its |", "|---|---|---|---|---|---|---|---|"]
        for p in r.down:
            lines.append(f"| {p.force:.3f} | {p.state} | {p.max_phi:.3f} | {p.span:.3f} | {p.wall:.2f} | "
                         f"{p.verdict} | {p.smallest:.3g} | {p.iterations} |")
        lines.append("")
    return "\n".join(lines) + "\n"


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=Path(__file__).resolve().parents[1] / "results" / "helical-onset.md")
    ap.add_argument("--quick", action="store_true", help="only L = 1 at N = 100")
    args = ap.parse_args(argv)
    load = " ".join(f"{x:.2f}" for x in os.getloadavg())
    cases = [(1.0, 100)] if args.quick else [(1.0, 100), (1.0, 200), (2.0, 200), (2.0, 400)]
    runs = []
    for length, N in cases:
        runs.append(measure(length, N))
        r = runs[-1]
        print(f"L={length:g} N={N}: climb {r.climb:.4f} turn {r.turn:.4f} ({r.seconds:.0f} s)", flush=True)
    atomic_write_text(args.out, report(runs, load))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
