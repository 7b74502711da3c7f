"""The plectoneme's torque plateau under tension control (issue 14), against the
uniform ply's coexistence torque ``rodopt.references.plectoneme_plateau``.

Scene: a rod (L = B = 1, C = 1, radius a = 0.01) clamped at the origin along +x, the far
clamp sliding along x under a dead tension T = 100 B/L² and turned by ``turns``
(rotation control), ``self_contact=True``.

How the plectoneme is reached.  Twisting the straight rod does not lead to it on a
branch rodopt can follow: the straight rod stays straight up to the clamped–guided
Greenhill torque (≈ 2√(BT)), and the looped states reached from a slack, end-held rod
(twisted, then pulled and switched to the dead tension) keep a point contact (a clasp,
three node pairs) whose torque rises past the plateau (6.3 → 8.6 B/L from Φ = 2 to 2.58
turns) to a fold, where the next solve jumps through the rod.  IPOPT started cold from a
hand-made plectoneme (straight tails, a ply of the reference's angle, an end loop) also
carries strands through each other in its first iterations (its iterates are not
feasible), and twist + writhe comes out 2 turns lower.  So the start is made an exact
equilibrium first and relaxed by continuation:

1. ``ply_start``: the hand-made centreline (tails along x, ply along +y with one strand
   turn at 1.05 a, a teardrop end loop), and the frame ``rodopt`` builds for a guess
   (Bishop frame from the start clamp's normal plus a uniform twist meeting the end
   clamp at ``turns``): its material curvatures ``κ2, κ3`` and twist rate;
2. a rod whose natural shape is λ × that framed curve, under the tension (1 − λ) T: at
   λ = 1 the start is an equilibrium (to O(h²)); ``rodopt.continuation`` in λ from 1 to 0
   (interior-point warm start, twist + writhe checked step by step) ends on the straight
   rod's plectoneme at T with the start's twist + writhe (Lk ≈ 2.97 turns);
3. ``rodopt.continuation`` in ``turns`` up and down from there.  The clamp's ``turns``
   fixes the end frame modulo whole turns; the clamp's rotation Φ is ``turns`` plus the
   whole turns of the start (twist + writhe, ``rodopt.analysis.continuation.linking``).

Measured: the clamp torque (the end reaction's moment about x), the end position (the
shortening is L − x_end), the number of node pairs pressed together (a line of contact
is many pairs), the energy identity dE/dΦ = 2π M (frictionless contact does no work);
at N = 100 (h = a) and N = 200 (h = a/2: node–node distances then miss the segment
distance by at most 1 − √(1 − h²/16a²) = 0.8 %).

Run: ``python benchmarks/plectoneme_plateau.py`` (about 3 min on 2 cores); writes
``results/plectoneme-plateau.md`` (``--out``).  Other scenes: ``--tension``, ``--radius``,
``--start-turns``, ``--up``/``--down`` (the clamp's turns), ``--step``, ``--jump``, ``--Ns``;
e.g. the rod of 20 √(B/T) in ``results/plectoneme-plateau-long.md``: ``--tension 400
--start-turns 2 --up 5 --down 0.6 --jump 0.1 --out /tmp/long.md`` (a stiffer tension
needs more twist at the plateau, M_p/2πC, so a start with more twist + writhe).
"""
from __future__ import annotations

import argparse
import datetime
import math
import os
import platform
import time
from pathlib import Path

import numpy as np

import rodopt as R
from rodopt.analysis.continuation import linking
from rodopt.nlp.ipopt import CONTACT_WARM_START
from rodopt.references import plectoneme_plateau

#: the scene's numbers (L = B = 1)
TENSION, RADIUS, TWISTING = 100.0, 0.01, 1.0
#: the start clamp's turns; the start carries two more whole turns of writhe
START_TURNS = 1.0


def _hermite(P0, T0, P1, T1, n: int) -> np.ndarray:
    u = np.linspace(0.0, 1.0, n)[:, None]
    return ((2 * u**3 - 3 * u**2 + 1) * P0 + (u**3 - 2 * u**2 + u) * T0
            + (-2 * u**3 + 3 * u**2) * P1 + (u**3 - u**2) * T1)


def _chain(points, tangents, n: int = 800) -> np.ndarray:
    """Cubic Hermite pieces through ``points`` with unit ``tangents`` (scale 1.2 × chord)."""
    out = [np.asarray(points[0], float)[None]]
    for k in range(len(points) - 1):
        P0, P1 = np.asarray(points[k], float), np.asarray(points[k + 1], float)
        d = 1.2 * np.linalg.norm(P1 - P0)
        out.append(_hermite(P0, d * np.asarray(tangents[k]), P1, d * np.asarray(tangents[k + 1]), n)[1:])
    return np.vstack(out)


def ply_start(L: float, a: float, theta: float, half_turns: int = 2, *, opening: float = 1.05,
              junction: float = 0.05, loop: float = 0.04, n: int = 3000) -> np.ndarray:
    """A hand-made plectoneme centreline, a dense polyline (M, 3) of length ``L`` from the
    origin: a tail along +x, a quarter-turn junction, strand 1 up the ply axis (+y, at
    x = the middle) as a left-handed helix of radius ``opening·a`` and angle ``theta``
    over ``half_turns`` half turns, a teardrop end loop of radius ``loop`` in the xy
    plane, strand 2 (strand 1 turned by π about the axis) down, a junction and a tail
    along +x.  Lengths in the units of ``L``."""
    r = opening * a
    Zp = math.pi * half_turns * r / math.tan(theta)
    Z = np.linspace(0.0, Zp, n)
    psi = -math.pi / 2 - Z * math.tan(theta) / r  # left-handed: ψ falls as the strand rises
    S1 = np.column_stack([r * np.sin(psi), junction + Z, r * np.cos(psi)])
    t1 = np.gradient(S1, axis=0)
    t1 /= np.linalg.norm(t1, axis=1)[:, None]
    flip = np.array([-1.0, 1.0, -1.0])  # the half turn about the ply's axis (+y)
    S2, t2 = (S1 * flip)[::-1], (-t1 * flip)[::-1]
    ex, ey = np.array([1.0, 0, 0]), np.array([0, 1.0, 0])
    jun1 = _chain([np.array([-r - junction, 0, 0]), S1[0]], [ex, t1[0]])
    jun2 = _chain([S2[-1], np.array([r + junction, 0, 0])], [t2[-1], ex])
    side = float(np.sign(S1[-1, 0])) or 1.0
    top = S1[-1, 1]
    end_loop = _chain([S1[-1], [side * loop, top + loop, 0], [0, top + 2 * loop, 0], [-side * loop, top + loop, 0],
                       S2[0]], [t1[-1], ey, -side * ex, -ey, t2[0]])
    mid = np.vstack([jun1, S1[1:], end_loop[1:], S2[1:], jun2[1:]])
    tail = 0.5 * (L - np.linalg.norm(np.diff(mid, axis=0), axis=1).sum())
    if tail <= 0:
        raise ValueError(f"the hand-made plectoneme is longer than the rod (L = {L:g}): fewer half_turns")
    zeros = np.zeros(n)
    tail1 = np.column_stack([np.linspace(-tail, 0, n), zeros, zeros]) + jun1[0]
    tail2 = np.column_stack([np.linspace(0, tail, n), zeros, zeros]) + jun2[-1]
    P = np.vstack([tail1, mid[1:], tail2[1:]])
    return P - P[0]


def resample(P: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Points (len(s), 3) of the polyline ``P`` at arc lengths ``s``."""
    d = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(P, axis=0), axis=1))])
    return np.column_stack([np.interp(s, d, P[:, k]) for k in range(3)])


def framed_curvatures(P: np.ndarray, turns: float, samples: int = 20001):
    """The material curvatures of the frame rodopt builds on a guess (Bishop frame from
    d2 = +z at the start, turned uniformly to meet the end clamp's d2 = +z at ``turns``):
    arc lengths (samples,), ``κ2``, ``κ3`` (samples,) [1/L] and the twist rate [rad/L]."""
    S = np.linspace(0.0, 1.0, samples)
    X = resample(P, S * np.linalg.norm(np.diff(P, axis=0), axis=1).sum())
    t = np.gradient(X, axis=0)
    t /= np.linalg.norm(t, axis=1)[:, None]
    b = np.zeros_like(t)
    b[0] = [0.0, 0.0, 1.0]
    for i in range(1, len(t)):
        v = b[i - 1] - np.dot(b[i - 1], t[i]) * t[i]
        b[i] = v / np.linalg.norm(v)
    c = np.cross(t, b)
    ez = np.array([0.0, 0.0, 1.0])
    v = ez - np.dot(ez, t[-1]) * t[-1]
    total = math.atan2(float(np.dot(v, c[-1])), float(np.dot(v, b[-1]))) + 2 * math.pi * turns
    phi = total * S
    d2 = np.cos(phi)[:, None] * b + np.sin(phi)[:, None] * c
    d3 = np.cross(t, d2)
    dt = np.gradient(t, S, axis=0)
    return S, -np.einsum("ij,ij->i", dt, d3), np.einsum("ij,ij->i", dt, d2), total  # t' = κ3 d2 − κ2 d3


def make_scenes(P: np.ndarray, turns: float, T: float = TENSION, a: float = RADIUS, C: float = TWISTING):
    """``(homotopy(λ), twisted(turns))``: the scene of the relaxation in λ (natural shape
    λ × the framed start, tension (1 − λ) T, the clamp at ``turns``) and the plain rod's
    scene at any ``turns`` (natural shape 0: the same NLP as λ = 0)."""
    S, k2, k3, tau = framed_curvatures(P, turns)
    x_end = float(P[-1, 0])

    def homotopy(lam: float) -> R.Scene:
        rod = R.Rod(radius=a, twisting=C, natural_twist=lam * tau,
                    natural_curvature=lambda s: lam * np.column_stack([np.interp(s, S, k2), np.interp(s, S, k3)]))
        return R.Scene(rod, R.Clamp(), R.Clamp(position=(x_end, 0, 0), turns=turns, slide=(1, 0, 0),
                                               force=((1 - lam) * T, 0, 0)), self_contact=True)

    def twisted(tn: float) -> R.Scene:
        rod = R.Rod(radius=a, twisting=C, natural_twist=0.0, natural_curvature=lambda s: np.zeros((len(s), 2)))
        return R.Scene(rod, R.Clamp(), R.Clamp(position=(x_end, 0, 0), turns=tn, slide=(1, 0, 0),
                                               force=(T, 0, 0)), self_contact=True)

    return homotopy, twisted


def relaxed_plectoneme(N: int, T: float = TENSION, a: float = RADIUS, C: float = TWISTING,
                       steps: int = 40, start_turns: float = START_TURNS, half_turns: int = 2):
    """The plectoneme at ``start_turns`` (+ the start's whole turns): (Result, twisted,
    whole turns, branch of the homotopy, start's twist + writhe).  ``half_turns``: the
    hand-made ply's (``ply_start``); a stiffer tension (a larger M_p/2πC of twist at the
    same twist + writhe) needs a larger ``start_turns`` for the writhe of a ply."""
    ref = plectoneme_plateau(T, a, 1.0, C)
    P = ply_start(1.0, a, ref.theta, half_turns)
    homotopy, twisted = make_scenes(P, start_turns, T, a, C)
    opts = dict(ipopt=dict(CONTACT_WARM_START))  # a cold barrier start moves strands through each other
    first = R.solve(homotopy(1.0), N, initial=lambda s: resample(P, s), **opts)
    if not first.success:
        raise RuntimeError(f"the framed start is not solved at λ = 1: {first.status} ({first.message})")
    br = R.continuation(homotopy, np.linspace(1.0, 0.0, steps + 1), N, initial=first, stability=False, **opts)
    if not br.complete:
        raise RuntimeError(f"the relaxation stopped: {br.message}")
    res = br.results[-1]
    return res, twisted, round(linking(res) - start_turns), br, linking(first)


def branch_rows(N: int, up: float, down: float, step: float = 0.05, start_turns: float = START_TURNS, **kw):
    """Rows (Φ, Lk, x_end, M_x, active pairs, E) along the branch from the relaxed
    plectoneme, up to ``up`` and down to ``down`` (values of ``turns``), sorted by Φ,
    and the seconds each part took."""
    t0 = time.perf_counter()
    res, twisted, whole, _, _ = relaxed_plectoneme(N, start_turns=start_turns, **kw)
    t1 = time.perf_counter()
    rows, messages = [], []
    for stop, sign in ((up, 1.0), (down, -1.0)):
        values = np.round(np.arange(start_turns, stop + sign * 1e-9, sign * step), 10)
        b = R.continuation(twisted, values, N, initial=res, stability=False, ipopt=dict(CONTACT_WARM_START))
        messages.append(b.message)
        for tn, r in zip(b.parameter, b.results):
            if sign < 0 and tn == start_turns:
                continue
            rows.append((tn + whole, linking(r), r.positions[-1, 0], r.reactions["end"].moment[0],
                         int(np.sum(r.contact.pair_forces > 1e-6)), r.energy))
    rows.sort()
    return np.array(rows), messages, (t1 - t0, time.perf_counter() - t1)


def plateau_window(rows: np.ndarray, jump: float = 0.2) -> np.ndarray:
    """The rows from just above the torque's drop (a step where M changes by more than
    ``jump`` × M: the ply unwinding into a point-contact loop) upward."""
    M = rows[:, 3]
    drops = np.nonzero(np.abs(np.diff(M)) > jump * np.abs(M[1:]))[0]
    return rows[drops[-1] + 1:] if len(drops) else rows


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=str(Path(__file__).resolve().parents[1] / "results" / "plectoneme-plateau.md"))
    ap.add_argument("--Ns", default="100,200")
    ap.add_argument("--tension", type=float, default=TENSION, help="T [B/L²]")
    ap.add_argument("--radius", type=float, default=RADIUS, help="a [L]; keep h = L/N ≤ a")
    ap.add_argument("--start-turns", type=float, default=START_TURNS,
                    help="the clamp's turns of the start (T = 400: 2, for the writhe of a ply)")
    ap.add_argument("--half-turns", type=int, default=2, help="the hand-made ply's half turns")
    ap.add_argument("--up", type=float, default=2.0, help="the clamp's turns the branch goes up to")
    ap.add_argument("--down", type=float, default=-0.6, help="the clamp's turns the branch goes down to")
    ap.add_argument("--step", type=float, default=0.05, help="turns per continuation step")
    ap.add_argument("--jump", type=float, default=0.2, help="the relative torque drop where the ply unwinds")
    args = ap.parse_args(argv)
    T, a = args.tension, args.radius
    default = (T, a) == (TENSION, RADIUS)  # the closing reading is the default scene's
    ref = plectoneme_plateau(T, a, 1.0, TWISTING)
    load0 = os.getloadavg()
    lines = [
        "# The plectoneme's torque plateau against the uniform ply",
        "",
        f"Generated by `benchmarks/plectoneme_plateau.py` on {datetime.date.today()} "
        f"({platform.machine()}, {os.cpu_count()} cores, load {load0[0]:.2f} at the start).",
        "",
        f"Scene: L = B = C = 1, radius a = {a}, dead tension T = {T:g} B/L² on the far clamp "
        "(sliding along x), rotation Φ (turns) imposed; self-contact.  The start: the relaxation of a "
        "hand-made plectoneme (see the script's docstring).",
        "",
        f"Reference (`rodopt.references.plectoneme_plateau`): θ = {ref.theta:.4f} rad, "
        f"**M_p = {ref.torque:.4f} B/L**, contact force {ref.contact_force:.1f} B/L³ per length, "
        f"shortening {ref.shortening_per_turn:.4f} L per turn; the straight rod's torque would rise by "
        f"2πC/L = {2 * math.pi * TWISTING:.3f} B/L per turn.",
        "",
    ]
    summary = []
    for N in [int(v) for v in args.Ns.split(",")]:
        rows, messages, (t_relax, t_branch) = branch_rows(N, up=args.up, down=args.down, step=args.step,
                                                          start_turns=args.start_turns, T=T, a=a,
                                                          half_turns=args.half_turns)
        win = plateau_window(rows, args.jump)
        slope = np.polyfit(win[:, 0], win[:, 3], 1)[0]
        short = -np.polyfit(win[:, 0], win[:, 2], 1)[0]
        lo, hi = (100 * (v / ref.torque - 1) for v in (win[:, 3].min(), win[:, 3].max()))
        rate = 100 * (short / ref.shortening_per_turn - 1)
        lines += [f"## N = {N} (h = {1 / N / a:.2f} a)", "",
                  f"Relaxation {t_relax:.1f} s, branch {t_branch:.1f} s.  Up: {messages[0]}.  "
                  f"Down: {messages[1]}.", "",
                  f"On the plectoneme (Φ = {win[0, 0]:.2f} … {win[-1, 0]:.2f}, above the drop): M from "
                  f"{win[:, 3].min():.4f} to {win[:, 3].max():.4f} B/L ({lo:+.1f} % to {hi:+.1f} % of M_p), "
                  f"slope dM/dΦ = {slope:.3f} B/L per turn ({slope / (2 * math.pi * TWISTING):.3f} of the "
                  f"straight rod's), shortening {short:.4f} L per turn ({rate:+.0f} % of the reference's).", "",
                  "| Φ (turns) | twist + writhe | x_end / L | M_x (B/L) | M_x / M_p | pairs pressed "
                  "| (E₊ − E₋)/(2πΔΦ) |",
                  "|---:|---:|---:|---:|---:|---:|---:|"]
        k = int(np.searchsorted(rows[:, 0], win[0, 0]))
        if k > 0:
            lines += [f"Below Φ = {win[0, 0]:.2f} the ply unwinds: the torque jumps from {win[0, 3]:.4f} to "
                      f"{rows[k - 1, 3]:.4f} B/L at Φ = {rows[k - 1, 0]:.2f} and follows a loop held by "
                      f"{int(rows[k - 1, 4])} node pairs (a clasp) down, rising like the straight rod's "
                      f"({np.polyfit(rows[:k, 0], rows[:k, 3], 1)[0]:.3f} B/L per turn).", ""]
        summary.append((N, win[:, 3].min(), float(np.median(win[:, 3])), win[0, 0]))
        dE = np.full(len(rows), np.nan)
        dE[1:-1] = (rows[2:, 5] - rows[:-2, 5]) / (2 * math.pi * (rows[2:, 0] - rows[:-2, 0]))
        for k, (phi, lk, x, M, act, _) in enumerate(rows):
            lines.append(f"| {phi:.2f} | {lk:.3f} | {x:.4f} | {M:.4f} | {M / ref.torque:.3f} | {int(act)} | "
                         + ("" if np.isnan(dE[k]) else f"{dE[k]:.4f}") + " |")
        lines.append("")
    lines += ["## Summary", "",
              "| N | smallest M on the ply (B/L) | / M_p | median M on the ply | / M_p | ply from Φ = |",
              "|---:|---:|---:|---:|---:|---:|"]
    lines += [f"| {N} | {lo:.4f} | {lo / ref.torque:.4f} | {med:.4f} | {med / ref.torque:.4f} | {phi:.2f} |"
              for N, lo, med, phi in summary]
    closing = ("The torque on the ply is nearly constant against the twisted rod's 2πC/L per turn, and "
               "closest to M_p where the ply has just formed and the tails are longest; it rises as the "
               "ply takes up the rod and the tails (here L − the plectoneme ≈ 0.1–0.4 L) become short "
               "against √(B/T) = 0.1 L.  The end shortens more slowly than the infinite ply's "
               "4πa/sin 2θ per turn: part of each added turn goes into the end loop and the junctions, "
               "which change shape as the tails shorten.  A longer rod (L ≫ √(B/T), more strand turns) "
               "would be needed for a plateau independent of the rod's ends; this one is 1–2 strand turns.")
    if not default:
        closing = f"√(B/T) = {1 / math.sqrt(T):.3f} L; the reading: results/plectoneme-plateau-long.md."
    lines += ["", closing,
              "", f"Load at the end: {os.getloadavg()[0]:.2f}.", ""]
    Path(args.out).write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
