"""Helpers of ``tests/test_fuzz.py``: random scene specifications, bad API calls, and the
physics checks of a reported success, computed here from the returned nodes, frames,
energies and reactions only (rodopt's own post-checks are not trusted or reused).

A scene is drawn as a *spec*, a dict of plain numbers, so every failure comes with a
snippet that rebuilds it exactly (``snippet(spec)``).  ``run_scene(spec, rec)`` solves
it and records every check into a ``Recorder``: counts of what happened, failures (a
success that is wrong, or an exception other than ValueError) and notes (cases that are
not failures but are worth listing, e.g. a branch mix between N and 2N).

Units: everything here is in the scene's physical units; a tolerance is always relative
to the scene's own scales (L, B/L² for forces, B/L for energies and moments).
"""
from __future__ import annotations

import math
import time
import warnings
from collections import Counter
from dataclasses import dataclass, field, replace
from typing import Callable, Optional

import numpy as np
from hypothesis import strategies as st

import rodopt as R

# --------------------------------------------------------------------------- tolerances
#: rodopt's documented feasibility tolerance (units of L): every constraint row of a
#: success holds to it (the edge rows are |t|² − 1, so an edge is L/N · (1 ± 1e-7))
ROW_TOL = 1e-7
#: force and moment balance, relative to the force scale F (and F·ℓ for moments, ℓ the
#: lever arm: L plus the distance of the nodes from the origin).  The balances are exact
#: identities of any stationary point (translation / rotation invariance of the discrete
#: energy); what is left is IPOPT's residual, tol = 1e-10 per variable in units B/L, summed
#: over the ≤ 2N ≤ 800 variables that one rigid motion moves: ≤ 8e-8 B/L, so ≤ 1e-7 F.
BALANCE_RTOL = 1e-7
#: what a converged solve promises about an energy: IPOPT's tol = 1e-10, relative to the
#: energy scale |E_bend| + |E_twist| + |work|
ENERGY_RTOL = 1e-10
#: N against 2N on one branch: the energy error is c·ψ²·E (ψ the largest turning or twist
#: angle per edge, E the energy scale) with c ≈ 0.1–0.2 on rodopt's named problems, so a
#: difference above 10 ψ² E is not the discretisation error of one equilibrium.
BRANCH_FACTOR = 10.0
#: stability perturbation: size of the smooth displacement, and what "returns" means: the
#: re-solve stops at IPOPT's tol, 1e-4 L is far above that and far below the perturbation's
#: 1e-3 L; an energy lower by 1e-8 of the energy scale is 100× what ENERGY_RTOL allows
PERTURB = 1e-3          # × L
RETURN_TOL = 1e-4       # × L, max node distance after the re-solve
#: along a soft mode of reduced eigenvalue λ (nondimensional) IPOPT's stopping test
#: (gradient ≈ λδ below its residual, ~1e-8 here) leaves the re-solve δ ≈ 1e-8/λ from the
#: minimum; the allowed distance is that when it exceeds RETURN_TOL (the energy check,
#: no lower energy nearby, stays strict)
SOFT_RESIDUAL = 3e-8
ENERGY_DROP_RTOL = 1e-8  # × energy scale


# --------------------------------------------------------------------------- geometry
def unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def angle(a, b) -> float:
    """Angle between two vectors, accurate near 0 and π."""
    return float(math.atan2(np.linalg.norm(np.cross(a, b)), float(np.dot(a, b))))


def transport(v, ta, tb) -> np.ndarray:
    """Parallel transport of ``v`` from unit ``ta`` to unit ``tb`` (rotation about ta × tb)."""
    k, c = np.cross(ta, tb), float(np.dot(ta, tb))
    if c < -1.0 + 1e-12:
        return -np.asarray(v, dtype=float)  # any half turn; only used where c > -1
    return c * v + np.cross(k, v) + (np.dot(k, v) / (1.0 + c)) * k


def twist(ta, da, tb, db) -> float:
    """Signed angle of ``db`` about ``tb`` away from the transport of ``da``."""
    p = transport(np.asarray(da, float), np.asarray(ta, float), np.asarray(tb, float))
    return float(math.atan2(float(np.dot(np.cross(p, db), tb)), float(np.dot(p, db))))


def turning_angles(X: np.ndarray) -> np.ndarray:
    e = np.diff(X, axis=0)
    return np.arctan2(np.linalg.norm(np.cross(e[:-1], e[1:]), axis=1), np.sum(e[:-1] * e[1:], axis=1))


def twist_angles(F: np.ndarray) -> np.ndarray:
    return np.array([twist(F[i, :, 0], F[i, :, 1], F[i + 1, :, 0], F[i + 1, :, 1]) for i in range(len(F) - 1)])


def held_director(tangent, normal, turns) -> np.ndarray:
    """The d2 a clamp holds: its normal turned by ``turns`` about its tangent (Rodrigues)."""
    t, n = unit(tangent), np.asarray(normal, float)
    n = unit(n - np.dot(n, t) * t)
    a = 2.0 * math.pi * turns
    return math.cos(a) * n + math.sin(a) * np.cross(t, n)


def trapezoid_weights(N: int, L: float) -> np.ndarray:
    """rodopt's quadrature of a uniform load on equal edges (``load_work``): h/2 at the
    end nodes, h inside; exact on the nodes' polygon's trapezoid sum."""
    w = np.full(N + 1, L / N)
    w[[0, -1]] *= 0.5
    return w


def smooth_field(rng: np.random.Generator, n: int, planar: bool, ends: tuple = (0, 0)) -> np.ndarray:
    """A smooth displacement (n, 3), max norm 1: three sine modes along the rod with
    random vector amplitudes and phases (in-plane for a planar model), times the envelope
    s^a (1 − s)^b that keeps the start point (a ≥ 1) and tangent (a = 2) and the end's
    (b), so that the perturbed start meets the supports (to second order in its size)."""
    s = np.linspace(0.0, 1.0, n)
    d = np.zeros((n, 3))
    for k in (1, 2, 3):
        a = rng.normal(size=3) / k
        if planar:
            a[2] = 0.0
        d += np.outer(np.sin(k * math.pi * s + rng.uniform(0, 2 * math.pi)), a)
    d *= (s ** ends[0] * (1.0 - s) ** ends[1])[:, None]
    m = float(np.max(np.linalg.norm(d, axis=1)))
    return d / m if m > 0 else d


# --------------------------------------------------------------------------- scene specs
KINDS = ("clamp-free", "free-clamp", "clamp-clamp", "clamp-pin", "pin-clamp", "pin-pin", "pin-free", "free-pin")


def log_uniform(lo: float, hi: float):
    """10**u with u uniform in [lo, hi]."""
    return st.floats(lo, hi).map(lambda e: float(10.0 ** e))


def unit_vectors(planar: bool):
    """Uniform on the sphere (azimuth and height), or on the xy circle."""
    def to_vector(az_z):
        az, z = az_z
        z = 0.0 if planar else z
        r = math.sqrt(max(0.0, 1.0 - z * z))
        return (r * math.cos(az), r * math.sin(az), z)
    return st.tuples(st.floats(0.0, 2 * math.pi), st.floats(-1.0, 1.0)).map(to_vector)


def _vec(v) -> tuple:
    return tuple(float(x) for x in v)


@st.composite
def scene_specs(draw, kinds=KINDS, max_N: int = 200):
    """A random valid-looking scene (rodopt may still refuse it with a ValueError): rod
    length and stiffness log-uniform in [1e-3, 1e3], C/B in [0.1, 10], supports and
    loads at random, nondimensional loads α = F L²/B, β = q L³/B log-uniform in [1e-2, 1e2]."""
    kind = draw(st.sampled_from(kinds))
    planar = draw(st.booleans())
    u = unit_vectors(planar)
    L, B = draw(log_uniform(-3, 3)), draw(log_uniform(-3, 3))
    C = B * draw(log_uniform(-1, 1))

    def force():
        if draw(st.integers(0, 2)) == 0:
            return (0.0, 0.0, 0.0)
        return _vec(np.array(draw(u)) * draw(log_uniform(-2, 2)) * B / L**2)

    origin = np.array(draw(st.tuples(*[st.floats(-3.0, 3.0)] * 3))) * L
    if planar:
        origin[2] = 0.0
    a_kind, b_kind = kind.split("-")
    both = a_kind != "free" and b_kind != "free"
    pa = origin
    pb = origin + np.array(draw(u)) * draw(st.floats(0.05, 0.97)) * L if both else origin

    def support(k, pos, may_slide):
        s = {"kind": k}
        if k == "free":
            s["force"] = force()
            s["moment"] = 0.0
            if draw(st.integers(0, 3 if planar else 9)) == 0:
                s["moment"] = float(draw(st.floats(-2 * math.pi, 2 * math.pi)) * B / L)
            return s
        s["position"] = _vec(pos)
        s["slide"] = draw(u) if may_slide and draw(st.integers(0, 3)) == 0 else None
        s["force"] = force() if draw(st.integers(0, 2)) == 0 else (0.0, 0.0, 0.0)
        if k == "clamp":
            t = np.array(draw(u))
            s["tangent"] = _vec(t)
            s["normal"] = None
            if draw(st.integers(0, 2)) == 0:
                w = np.array(draw(unit_vectors(False)))
                n = w - np.dot(w, t) * t
                if np.linalg.norm(n) > 1e-3:
                    s["normal"] = _vec(unit(n))
            s["turns"] = 0.0 if draw(st.booleans()) else float(draw(st.floats(-1.0, 1.0)))
            s["form"] = "edge" if draw(st.integers(0, 5)) == 0 else "node"
        return s

    start = support(a_kind, pa, both)
    end = support(b_kind, pb, both)
    loads = []
    if draw(st.integers(0, 4)) < 2:
        loads.append(_vec(np.array(draw(u)) * draw(log_uniform(-2, 2)) * B / L**3))
    if not both:  # the one held end may slide perpendicular to the net dead load
        held = start if a_kind != "free" else end
        if draw(st.integers(0, 5)) == 0:
            total = np.asarray(start["force"]) + np.asarray(end["force"]) + L * sum(
                (np.asarray(q) for q in loads), np.zeros(3))
            d = np.array(draw(u))
            if np.linalg.norm(total) > 0:
                tn = unit(total)
                d = d - np.dot(d, tn) * tn
                if planar:
                    d = np.array([-tn[1], tn[0], 0.0])
            if np.linalg.norm(d) > 1e-3:
                held["slide"] = _vec(unit(d))
    N = draw(st.integers(3, max_N))
    richardson = 2 if draw(st.integers(0, 3)) == 0 else None
    return {"kind": kind, "rod": (L, B, C), "start": start, "end": end, "loads": loads, "N": N,
            "richardson": richardson, "seed": draw(st.integers(0, 2**32 - 1))}


def build_support(s: dict):
    if s["kind"] == "free":
        return R.Free(force=s["force"], moment=s["moment"])
    if s["kind"] == "pin":
        return R.Pin(position=s["position"], slide=s["slide"], force=s["force"])
    return R.Clamp(position=s["position"], tangent=s["tangent"], normal=s["normal"], turns=s["turns"],
                   slide=s["slide"], force=s["force"], form=s["form"])


def build_scene(spec: dict) -> R.Scene:
    return R.Scene(R.Rod(*spec["rod"]), build_support(spec["start"]), build_support(spec["end"]),
                   loads=tuple(R.UniformLoad(q) for q in spec["loads"]))


def _support_code(s: dict) -> str:
    if s["kind"] == "free":
        return f"R.Free(force={s['force']!r}, moment={s['moment']!r})"
    if s["kind"] == "pin":
        return f"R.Pin(position={s['position']!r}, slide={s['slide']!r}, force={s['force']!r})"
    return (f"R.Clamp(position={s['position']!r}, tangent={s['tangent']!r}, normal={s['normal']!r}, "
            f"turns={s['turns']!r}, slide={s['slide']!r}, force={s['force']!r}, form={s['form']!r})")


def snippet(spec: dict, **options) -> str:
    """Python that rebuilds the scene of ``spec`` and solves it."""
    loads = "".join(f"R.UniformLoad({q!r}), " for q in spec["loads"])
    opts = {"richardson": spec.get("richardson")}
    opts.update(options)
    args = "".join(f", {k}={v}" for k, v in opts.items() if v is not None)
    return (f"scene = R.Scene(R.Rod{tuple(spec['rod'])!r},\n    {_support_code(spec['start'])},\n"
            f"    {_support_code(spec['end'])},\n    loads=({loads}))\n"
            f"res = R.solve(scene, N={spec['N']}{args})")


# --------------------------------------------------------------------------- recorder
@dataclass
class Recorder:
    """What a fuzz run saw: ``counts`` (event → n), ``failures`` and ``notes`` (each a
    dict with kind, detail and snippet), ``worst`` (largest ratio of a measured
    quantity to its tolerance, per check, for calibration)."""

    counts: Counter = field(default_factory=Counter)
    failures: list = field(default_factory=list)
    notes: list = field(default_factory=list)
    worst: dict = field(default_factory=dict)
    max_listed: int = 25  # per kind, in failures and notes

    def count(self, what: str, n: int = 1) -> None:
        self.counts[what] += n

    def _add(self, bucket: list, kind: str, detail: str, code: str) -> None:
        if sum(1 for f in bucket if f["kind"] == kind) < self.max_listed:
            bucket.append({"kind": kind, "detail": detail, "snippet": code})

    def fail(self, kind: str, detail: str, code: str) -> None:
        self.counts["failure: " + kind] += 1
        self._add(self.failures, kind, detail, code)

    def note(self, kind: str, detail: str, code: str) -> None:
        self.counts["note: " + kind] += 1
        self._add(self.notes, kind, detail, code)

    def check(self, kind: str, value: float, tol: float, detail: str, code: str) -> bool:
        """Record a failure of ``kind`` if ``value > tol`` (NaN fails); keep the worst ratio."""
        ratio = value / tol if tol > 0 else (math.inf if value > 0 else 0.0)
        if not math.isnan(ratio):
            self.worst[kind] = max(self.worst.get(kind, 0.0), float(ratio))
        if not value <= tol:
            self.fail(kind, f"{detail}: {value:.3e} > tolerance {tol:.3e}", code)
            return False
        return True

    def summary(self) -> str:
        lines = [f"{k}: {v}" for k, v in sorted(self.counts.items())]
        for f in self.failures:
            lines.append(f"\n[{f['kind']}] {f['detail']}\n{f['snippet']}")
        return "\n".join(lines)

    def as_json(self) -> dict:
        return {"counts": dict(self.counts), "failures": self.failures, "notes": self.notes,
                "worst_ratio_to_tolerance": self.worst}


# --------------------------------------------------------------------------- the checks
def _sup_kind(s) -> str:
    return "clamp" if isinstance(s, R.Clamp) else "pin" if isinstance(s, R.Pin) else "free"


@dataclass
class Scales:
    L: float
    h: float
    force: float    # force scale F
    lever: float    # L + max |node|
    energy: float   # |E_bend| + |E_twist| + |work| (+ 1e-12 B/L: a straight unloaded rod has none)
    psi: float      # resolution: largest turning / twist angle per edge (and clamp half cells)


def scales(scene: R.Scene, res) -> Scales:
    L, B = scene.rod.length, scene.rod.bending
    N = len(res.positions) - 1
    q = sum((np.asarray(ld.force_per_length) for ld in scene.loads), np.zeros(3))
    f = [B / L**2, float(np.linalg.norm(q)) * L]
    for s in (scene.start, scene.end):
        f.append(float(np.linalg.norm(s.force)))
        if isinstance(s, R.Free):
            f.append(abs(s.moment) / L)
    for r in res.reactions.values():
        f += [float(np.linalg.norm(r.force)), float(np.linalg.norm(r.moment)) / L]
    work = res.bending_energy + res.twist_energy - res.energy
    X, F = res.positions, res.frames
    psi = float(np.max(turning_angles(X), initial=0.0))
    if res.stats.model == "framed" and N > 1:
        psi = max(psi, float(np.max(np.abs(twist_angles(F)))))
    for s, k in ((scene.start, 0), (scene.end, -1)):
        if isinstance(s, R.Clamp):
            psi = max(psi, angle(s.tangent, F[k, :, 0]))
        if isinstance(s, R.Free) and s.moment:
            psi = max(psi, abs(s.moment) * (L / N) / B)
    return Scales(L=L, h=L / N, force=max(f), lever=L + float(np.max(np.abs(X))),
                  energy=abs(res.bending_energy) + abs(res.twist_energy) + abs(work) + 1e-12 * B / L, psi=psi)


def _check_clamp_moment(scene, res, rec: Recorder, code: str, name: str, s, k: int, sc: "Scales", u: float) -> bool:
    """A node clamp's reported moment is the elastic moment of its ghost half cell (the
    documented 2B/h (1 − t_c·t_e) + C m_c²/h): rotating the clamp frame (t_c, D) by ω
    changes it by ω·M with, at the start,
        M = −(2B/h) t_c × t_1 − (2C m_c/h) (t_c + t_1)/(1 + t_c·t_1)
    and at the end M = (2B/h) t_N × t_c + (2C m_c/h) (t_N + t_c)/(1 + t_N·t_c) (twist in
    the framed model only).  Together with the balances this makes the returned shape a
    discrete equilibrium clamped along t_c with d2 = D."""
    X, F = np.asarray(res.positions), np.asarray(res.frames)
    N = len(X) - 1
    B, C, h = scene.rod.bending, scene.rod.twisting, scene.rod.length / N
    t_c = unit(s.tangent)
    D = held_director(t_c, s.normal, s.turns)
    t_e = unit(X[1] - X[0]) if k == 0 else unit(X[-1] - X[-2])
    c1 = 1.0 + float(np.dot(t_c, t_e))
    M = -(2 * B / h) * np.cross(t_c, t_e) if k == 0 else (2 * B / h) * np.cross(t_e, t_c)
    if res.stats.model == "framed":
        if c1 < 1e-12:
            return True  # a 180° half cell: the twist is undefined there
        m = twist(t_c, D, t_e, F[k, :, 1]) if k == 0 else twist(t_e, F[k, :, 1], t_c, D)
        M = M + (-1.0 if k == 0 else 1.0) * (2 * C * m / h) * (t_c + t_e) / c1
    Mr = res.reactions[name].moment
    scale = max(float(np.linalg.norm(M)), float(np.linalg.norm(Mr)), sc.force * scene.rod.length)
    tol = BALANCE_RTOL * scale + 8 * max(B, C) * u / h**2
    return rec.check("clamp moment vs its half cell", float(np.linalg.norm(Mr - M)), tol,
                     f"{name} clamp reaction moment {Mr} vs the ghost half cell's elastic moment {M}", code)


def check_success(scene: R.Scene, res, rec: Recorder, code: str, rich: Optional[dict] = None) -> bool:
    """Checks (1)–(5) of one reported success; True if all hold.  ``rich``: the
    Richardson error estimates (``res.stats.extra["richardson"]``) for an extrapolated
    result, whose nodes are a (4 X_2N − X_N)/3 combination and not a discrete solution."""
    ok = True
    code += f"\n# model {res.stats.model}, status {res.status}"
    X, F = np.asarray(res.positions), np.asarray(res.frames)
    N = len(X) - 1
    L, B = scene.rod.length, scene.rod.bending
    # (5) no NaN anywhere in what a user reads
    vals = [X, F, res.energy, res.bending_energy, res.twist_energy]
    vals += [v for r in res.reactions.values() for v in (r.force, r.moment)]
    if not all(np.all(np.isfinite(np.asarray(v, dtype=float))) for v in vals):
        rec.fail("NaN in a success", "non-finite positions, frames, energies or reactions", code)
        return False
    if X.shape != (N + 1, 3) or F.shape != (N, 3, 3) or N != res.N:
        rec.fail("shape", f"positions {X.shape}, frames {F.shape}, N = {res.N}", code)
        return False
    sc = scales(scene, res)
    h = sc.h
    perr = rich["position_error_estimate"] if rich else 0.0
    # round-off of a returned node: ~ε|x| for storing it, and a node is a cumulative sum of
    # N ≤ 400 edges (≤ 400 ε |x|): 4ε|x| for the stored value, 1e-12 |x| for the sums
    u = 4 * np.finfo(float).eps * float(np.max(np.abs(X)))
    roundoff = 1e-12 * sc.lever + u
    if u > ROW_TOL * L:
        # the float64 nodes cannot even hold the support and length rows to rodopt's own
        # feasibility tolerance (ROW_TOL·L): the returned shape is not the equilibrium
        rec.fail("success whose nodes cannot hold the feasibility tolerance",
                 f"nodes at |x| = {np.max(np.abs(X)):.3g} = {np.max(np.abs(X)) / L:.3g} L: their round-off "
                 f"4ε|x| = {u:.3g} exceeds ROW_TOL·L = {ROW_TOL * L:.3g}", code)
        return False
    # (1) end conditions
    expected_keys = {name for name, s in (("start", scene.start), ("end", scene.end)) if not isinstance(s, R.Free)}
    if set(res.reactions) != expected_keys:
        rec.fail("reactions keys", f"reactions for {sorted(res.reactions)}, supports {sorted(expected_keys)}", code)
        ok = False
    psi_int = float(np.max(turning_angles(X), initial=0.0))
    tau = float(np.max(np.abs(twist_angles(F)), initial=0.0)) if N > 1 else 0.0
    for name, s, k in (("start", scene.start, 0), ("end", scene.end, -1)):
        if isinstance(s, R.Free):
            continue
        p = np.asarray(s.position)
        v = X[k] - p
        if s.slide is not None:
            d = unit(s.slide)
            v = v - np.dot(v, d) * d
        # a position row holds to ROW_TOL·L per component (Richardson: combinations of
        # levels that each hold it, so the same plus round-off)
        ok &= rec.check("support position", float(np.linalg.norm(v)),
                        (math.sqrt(3) * ROW_TOL * L + roundoff) if not rich else 1e-9 * L + roundoff,
                        f"{name} node misses its {_sup_kind(s)} (slide {s.slide})", code)
        if s.slide is not None:
            R_ = res.reactions.get(name)
            if R_ is not None:  # a frictionless slide pushes only across its line
                ok &= rec.check("slide reaction along the slide", abs(float(np.dot(R_.force, unit(s.slide)))),
                                BALANCE_RTOL * sc.force * (10 if rich else 1),
                                f"{name} reaction force has a component along the slide", code)
        if isinstance(s, R.Pin):
            ok &= rec.check("pin moment", float(np.linalg.norm(res.reactions[name].moment)),
                            BALANCE_RTOL * sc.force * L, f"{name} pin (ball joint) exerts a moment", code)
            continue
        # clamp: tangent along the end edge; d2 = normal turned by turns about the tangent
        t_c = unit(s.tangent)
        t_e = F[k, :, 0]
        a = angle(t_c, t_e)
        if rich:
            # the first/last edge of the extrapolated nodes: a (4·2 edges − 1 edge)/3
            # combination, each within ~ψ of the clamp tangent, plus the node error
            a_tol = 4 * psi_int + 10 * perr / h + 1e-6
        elif s.form == "edge":
            a_tol = 1e-9  # the paper's edge clamp: the end edge *is* the clamp tangent
        else:
            # node clamp: the ghost half cell turns by κ(0)h/2 ≈ ψ/2 of an interior node on a
            # resolved rod (factor 4 margin for the curvature changing over the end edge);
            # on an unresolved one only the moment identity below holds: ψ > 0.5, or the
            # boundary layer of the largest force, √(B/F), shorter than an edge (the half
            # cell then takes the whole turn the layer makes: up to π at N = 3 under
            # F L²/B ~ 1e3 with ψ ~ 1e-2)
            resolved = psi_int < 0.5 and math.sqrt(B / sc.force) >= h
            a_tol = 2 * psi_int + 1e-6 if resolved else math.pi
            if math.isfinite(max(B, scene.rod.twisting) / h**2 * N):  # else B/h² overflows here
                ok &= _check_clamp_moment(scene, res, rec, code, name, s, k, sc, u)
        a_tol += 2 * u / h  # the edge direction from two rounded nodes
        ok &= rec.check("clamp tangent", a, a_tol, f"{name} edge tangent vs the clamp tangent (rad)", code)
        normal = s.normal
        D = held_director(t_c, normal, s.turns)
        off = abs(twist(t_c, D, t_e, F[k, :, 1])) if k == 0 else abs(twist(t_e, F[k, :, 1], t_c, D))
        if rich:
            off_tol = tau + a + 10 * perr / h + 1e-6
        elif a_tol == 1e-9:
            off_tol = 1e-6
        else:
            # the half cell twists by ≈ τ h/2 (≤ the interior per-edge twist); a Bishop
            # frame taken by projection instead of transport differs by O(a²)
            off_tol = tau + a * a + 1e-6
        if scene.rod.twisting < 1e-6 * B:
            continue  # no twist stiffness to speak of: any frame is an equilibrium (to IPOPT's tol)
        ok &= rec.check("clamp director", off, off_tol,
                        f"{name} edge d2 vs the clamp's normal turned by turns={s.turns} (rad)", code)
        other = scene.end if k == 0 else scene.start
        if res.stats.model != "framed" and not isinstance(other, R.Clamp):
            # one clamp, isotropic rod, untwisted model: no torque along the clamp tangent
            m = res.reactions[name].moment
            ok &= rec.check("clamp torque", abs(float(np.dot(m, t_c))), BALANCE_RTOL * sc.force * L,
                            f"{name} clamp torque about its tangent with no twist", code)
    # (2) equal edges L/N
    e = np.linalg.norm(np.diff(X, axis=0), axis=1)
    e_tol = (10 * perr + 1e-9 * L) if rich else ROW_TOL * h + roundoff
    ok &= rec.check("edge length", float(np.max(np.abs(e - h))), e_tol + roundoff, "max |edge − L/N|", code)
    # (3) frames: orthonormal, right-handed, first column along the edge
    G = np.einsum("nij,nik->njk", F, F) - np.eye(3)
    ok &= rec.check("frames orthonormal", float(np.max(np.abs(G))), 3 * ROW_TOL, "max |FᵀF − I|", code)
    det = np.linalg.det(F)
    ok &= rec.check("frames right-handed", float(np.max(np.abs(det - 1.0))), 3 * ROW_TOL, "max |det F − 1|", code)
    d3 = np.cross(F[:, :, 0], F[:, :, 1])
    ok &= rec.check("frames right-handed", float(np.max(np.abs(d3 - F[:, :, 2]))), 3 * ROW_TOL,
                    "max |t × d2 − d3|", code)
    te = np.diff(X, axis=0) / np.maximum(e, 1e-300)[:, None]
    ok &= rec.check("frame tangent along edge", float(np.max(np.linalg.norm(te - F[:, :, 0], axis=1))),
                    2 * ROW_TOL + roundoff / h, "max |t − edge/|edge||", code)
    # (4) global balance of forces and of moments about the origin
    q = sum((np.asarray(ld.force_per_length) for ld in scene.loads), np.zeros(3))
    w = trapezoid_weights(N, L)
    Ftot = q * L
    Mtot = np.cross(np.sum(w[:, None] * X, axis=0), q)
    for name, s, k in (("start", scene.start, 0), ("end", scene.end, -1)):
        Fs = np.asarray(s.force, dtype=float)
        if name in res.reactions:
            Fs = Fs + res.reactions[name].force
            Mtot = Mtot + res.reactions[name].moment
        Ftot = Ftot + Fs
        Mtot = Mtot + np.cross(X[k], Fs)
        if isinstance(s, R.Free):
            Mtot = Mtot + np.array([0.0, 0.0, s.moment])
    f_tol = BALANCE_RTOL * sc.force
    m_tol = BALANCE_RTOL * sc.force * sc.lever
    if rich:
        # forces: linear in the levels, still exact.  Moments: X × R of the combinations
        # differs from the combination of X × R by (4/9)·ΔX × ΔR (ΔX = 3·perr, ΔR =
        # 3·rerr), and the trapezoid on the extrapolated nodes differs from the levels'
        # by ≤ h²/6 |q| (Euler–Maclaurin, |x'| = 1): factor 10 on both
        rerr = sum(rich.get("reaction_error_estimate", {}).values())
        m_tol += 10 * (4 * perr * rerr + float(np.linalg.norm(q)) * h * h / 6 + perr * sc.force)
        f_tol *= 10
    ok &= rec.check("force balance", float(np.linalg.norm(Ftot)), f_tol,
                    "|Σ reactions + end forces + q L|", code)
    ok &= rec.check("moment balance", float(np.linalg.norm(Mtot)), m_tol,
                    "|Σ x × F + reaction moments + ∫ x × q ds + end moments| about the origin", code)
    # energy bookkeeping: E = E_bend + E_twist − work of the dead loads (own work sum)
    if not any(isinstance(s, R.Free) and s.moment for s in (scene.start, scene.end)):
        work = sum(float(np.dot(s.force, X[k])) for s, k in ((scene.start, 0), (scene.end, -1)))
        work += float(np.dot(q, np.sum(w[:, None] * X, axis=0)))
        e_tol = 1e-9 * sc.energy + 1e-12 * sc.force * sc.lever
        if rich:
            e_tol += 10 * (perr * sc.force + float(np.linalg.norm(q)) * h * h / 6 * sc.lever)
        ok &= rec.check("energy bookkeeping", abs(res.energy - (res.bending_energy + res.twist_energy - work)),
                        e_tol, "E − (E_bend + E_twist − work of the loads at the returned nodes)", code)
    if not rich and math.isfinite(max(B, scene.rod.twisting) / h * N):
        # the energy of the returned shape, from the documented formulas: exact up to the
        # round-off of 1 − t_i·t_{i+1} (ε per node, N² ε B/L in all) and 1e-9 relative
        # the energy of the returned shape, from the documented formulas: the nodes' edges
        # are L/N (1 ± ROW_TOL/2), which moves each term by ≤ ROW_TOL of itself (2× margin),
        # 1 − t_i·t_{i+1} carries a round-off of ε per node (N² ε B/L in all, 10×), and a
        # converged solve promises no more than IPOPT's tol = 1e-10 of the energy scale
        Eb, Et = elastic_energy(scene, res)
        roundoff_E = 10 * N * N * np.finfo(float).eps * max(B, scene.rod.twisting) / L + ENERGY_RTOL * sc.energy
        moment_end = any(isinstance(s, R.Free) and s.moment for s in (scene.start, scene.end))
        # a moment-loaded free end adds a ghost half cell (angle not returned): a lower bound
        dEb = (Eb - res.bending_energy) if moment_end else abs(res.bending_energy - Eb)
        key = "elastic energy error / energy scale"
        rec.worst[key] = max(rec.worst.get(key, 0.0), abs(res.bending_energy - Eb) / sc.energy)
        # rounded nodes move each turning angle by ≤ 4u/h: (B/h) sin ψ δψ per node
        roundoff_E += N * (max(B, scene.rod.twisting) / h) * (sc.psi + 4 * u / h) * 4 * u / h
        ok &= rec.check("elastic energy of the returned shape", dEb, 2 * ROW_TOL * Eb + roundoff_E,
                        f"reported bending energy {res.bending_energy!r} vs the documented energy of the "
                        f"returned nodes {Eb!r}", code)
        ok &= rec.check("elastic energy of the returned shape", abs(res.twist_energy - Et),
                        2 * ROW_TOL * Et + roundoff_E,
                        f"reported twist energy {res.twist_energy!r} vs that of the returned frames {Et!r}", code)
        loc = local_moment_residual(scene, res) if math.isfinite(max(B, scene.rod.twisting) / h**2 * N) else None
        if loc is not None:
            # rounded nodes: edge directions off by 2u/h, so (B/h)·t × t' by 4Bu/h² (and C alike)
            loc_tol = BALANCE_RTOL * max(loc[1], sc.force * L) + 4 * max(B, scene.rod.twisting) * u / h**2 \
                + sc.force * u
            ok &= rec.check("local moment balance", loc[0], loc_tol,
                            "max over interior nodes |elastic moment − moment of the loads beyond the node|",
                            code)
    neg_tol = 10 * N * N * np.finfo(float).eps * max(B, scene.rod.twisting) / L + ENERGY_RTOL * sc.energy  # as above
    if res.bending_energy < -neg_tol or res.twist_energy < -neg_tol:
        rec.fail("negative elastic energy", f"E_bend = {res.bending_energy}, E_twist = {res.twist_energy}", code)
        ok = False
    if res.stats.model != "framed" and res.twist_energy != 0.0:
        rec.fail("twist energy without twist", f"model {res.stats.model}, E_twist = {res.twist_energy}", code)
        ok = False
    return bool(ok)


def _node_clamp_cells(scene, F: np.ndarray):
    """(side, a, m) of each node clamp: the angle between the clamp tangent and its end
    edge, and the twist from the clamp frame to the end edge's frame (along s)."""
    out = []
    for side, s, k in (("start", scene.start, 0), ("end", scene.end, -1)):
        if isinstance(s, R.Clamp) and s.form == "node":
            t_c = unit(s.tangent)
            D = held_director(t_c, s.normal, s.turns)
            t_e, d_e = unit(F[k, :, 0]), F[k, :, 1]
            m = twist(t_c, D, t_e, d_e) if k == 0 else twist(t_e, d_e, t_c, D)
            out.append((side, angle(t_c, t_e), m))
    return out


def elastic_energy(scene, res) -> tuple:
    """The documented discrete energy of the returned nodes and frames (sin² variant,
    equal edges h; ``rodopt.discrete.energy``'s formulas, evaluated here from unit edge
    vectors): interior nodes (B/h)(1 − cos ψ) + (C/2h) m², node-clamp half cells
    (2B/h)(1 − cos a) + (C/h) m_c² (twist only in the framed model)."""
    X, F = np.asarray(res.positions), np.asarray(res.frames)
    N = len(X) - 1
    L, B, C = scene.rod.length, scene.rod.bending, scene.rod.twisting
    h = L / N
    psi = turning_angles(X)
    framed = res.stats.model == "framed"
    sb = float(np.sum(2.0 * np.sin(0.5 * psi) ** 2))
    st_ = 0.5 * float(np.sum(twist_angles(F) ** 2)) if framed and N > 1 else 0.0
    for _, a, m in _node_clamp_cells(scene, F):
        sb += 2.0 * 2.0 * math.sin(0.5 * a) ** 2
        if framed:
            st_ += m * m
    return sb * (B / h), st_ * (C / h)


def own_energy(scene, res) -> Optional[float]:
    """Total energy of the returned shape from the documented formulas and the dead loads'
    work on the returned nodes (None with a moment-loaded free end, whose ghost angle is
    not returned)."""
    if any(isinstance(s, R.Free) and s.moment for s in (scene.start, scene.end)):
        return None
    X = np.asarray(res.positions)
    N = len(X) - 1
    Eb, Et = elastic_energy(scene, res)
    q = sum((np.asarray(ld.force_per_length) for ld in scene.loads), np.zeros(3))
    work = float(np.dot(q, np.sum(trapezoid_weights(N, scene.rod.length)[:, None] * X, axis=0)))
    work += float(np.dot(scene.start.force, X[0])) + float(np.dot(scene.end.force, X[-1]))
    return Eb + Et - work


def local_moment_residual(scene, res) -> tuple:
    """Largest violation of the discrete moment balance at the interior nodes (and the
    moment scale it is measured against).

    Rotating the part of the rod beyond node k rigidly about x_k is a virtual motion of
    the NLP (it keeps every edge a unit vector); stationarity along it says that the
    elastic moment transmitted at node k, from the documented energy
        M_k = (B/h) t_k × t_{k+1} + (C m_k / h) (t_k + t_{k+1}) / (1 + t_k·t_{k+1}),
    equals the moment about x_k of everything acting on that part: its end's reaction
    (force and moment), dead force and couple, and the uniform load on its nodes.  The
    part towards a Free, Pin or node-clamp end is used (an edge clamp fixes its end edge,
    which then cannot be rotated with the part); None if both ends are edge clamps."""
    X, F = np.asarray(res.positions), np.asarray(res.frames)
    N = len(X) - 1
    if N < 2:
        return None
    L, B, C = scene.rod.length, scene.rod.bending, scene.rod.twisting
    h = L / N
    q = sum((np.asarray(ld.force_per_length) for ld in scene.loads), np.zeros(3))
    wq = trapezoid_weights(N, L)[:, None] * q
    e = np.diff(X, axis=0)
    t = e / np.linalg.norm(e, axis=1)[:, None]
    Mel = (B / h) * np.cross(t[:-1], t[1:])
    if res.stats.model == "framed":
        m = twist_angles(F)
        c1 = 1.0 + np.sum(t[:-1] * t[1:], axis=1)
        if np.any(c1 < 1e-12):
            return None  # a 180° turn: the twist and its moment are undefined there
        Mel = Mel + (C / h) * m[:, None] * (t[:-1] + t[1:]) / c1[:, None]
    edge = [isinstance(s, R.Clamp) and s.form == "edge" for s in (scene.start, scene.end)]
    if edge[0] and edge[1]:
        return None
    side = "start" if edge[1] else "end"
    sup, kend = (scene.end, N) if side == "end" else (scene.start, 0)
    Fend = np.asarray(sup.force, dtype=float) + (res.reactions[side].force if side in res.reactions else 0.0)
    Mend = (res.reactions[side].moment if side in res.reactions else np.zeros(3)) + (
        np.array([0.0, 0.0, sup.moment]) if isinstance(sup, R.Free) else 0.0)
    worst, scale = 0.0, B / L
    # moments of the load on the part beyond node k, for all k at once: with
    # S_k = Σ_{i>k} w_i q and P_k = Σ_{i>k} x_i × w_i q the moment about x_k is P_k − x_k × S_k
    xq = np.cross(X, wq)
    if side == "end":
        S = np.cumsum(wq[::-1], axis=0)[::-1]
        P = np.cumsum(xq[::-1], axis=0)[::-1]
        ks = np.arange(1, N)
        S_out, P_out = S[ks + 1], P[ks + 1]
        sign = 1.0
    else:
        S = np.cumsum(wq, axis=0)
        P = np.cumsum(xq, axis=0)
        ks = np.arange(1, N)
        S_out, P_out = S[ks - 1], P[ks - 1]
        sign = -1.0  # rotating the part before node k turns t_k against t_{k+1}
    Mext = (P_out - np.cross(X[ks], S_out) + np.cross(X[kend] - X[ks], Fend) + Mend)
    resid = sign * Mel - Mext
    worst = float(np.max(np.linalg.norm(resid, axis=1)))
    scale = max(scale, float(np.max(np.linalg.norm(Mel, axis=1))), float(np.max(np.linalg.norm(Mext, axis=1))))
    return worst, scale


# --------------------------------------------------------------------------- one scene
def usable(res) -> bool:
    """Finite results whose nodes hold the rows to ROW_TOL (the deep checks compare them)."""
    X = np.asarray(res.positions)
    vals = [X, res.frames, res.energy] + [v for r in res.reactions.values() for v in (r.force, r.moment)]
    if not all(np.all(np.isfinite(np.asarray(v, dtype=float))) for v in vals):
        return False
    return 4 * np.finfo(float).eps * float(np.max(np.abs(X))) <= ROW_TOL * res.scene.rod.length



def _solve(rec: Recorder, code: str, what: str, scene, N, **kw):
    """``R.solve`` that records anything but a ValueError as a failure (None then)."""
    try:
        return R.solve(scene, N, **kw)
    except ValueError:
        rec.count(f"{what}: rejected (ValueError)")
    except Exception as exc:  # noqa: BLE001 — any other exception is the failure
        rec.fail("exception other than ValueError", f"{what}: {type(exc).__name__}: {exc}"[:400], code)
    return None


def _nodes_distance(A: np.ndarray, B: np.ndarray) -> float:
    return float(np.max(np.linalg.norm(A - B, axis=1)))


def run_scene(spec: dict, rec: Recorder, deep: bool = True) -> None:
    """Solve the scene of ``spec`` and run every check; ``deep``: also the N/2N,
    Richardson and stability cross-checks."""
    t0 = time.perf_counter()
    rec.count("scenes")
    code = snippet(spec)
    try:
        scene = build_scene(spec)
    except ValueError:
        rec.count("rejected input (ValueError at construction)")
        return
    except Exception as exc:  # noqa: BLE001
        rec.fail("exception other than ValueError", f"construction: {type(exc).__name__}: {exc}"[:400], code)
        return
    N, rich = spec["N"], spec["richardson"]
    try:
        res = R.solve(scene, N, richardson=rich)
    except ValueError:
        rec.count("rejected input (ValueError at solve)")
        return
    except Exception as exc:  # noqa: BLE001
        rec.fail("exception other than ValueError", f"solve: {type(exc).__name__}: {exc}"[:400], code)
        return
    rec.count("solved")
    for name, sp, sup in (("start", spec["start"], scene.start), ("end", spec["end"], scene.end)):
        t = np.asarray(sp.get("tangent", (1.0, 0.0, 0.0)))
        if sp["kind"] == "clamp" and sp["normal"] is None and abs(t[2]) < 0.9:
            # documented default: +z made perpendicular to the tangent
            z = np.array([0.0, 0.0, 1.0]) - t[2] * unit(t)
            rec.check("default clamp normal", float(np.linalg.norm(np.asarray(sup.normal) - unit(z))), 1e-12,
                      f"{name} Clamp.normal default vs +z made perpendicular to the tangent", code)
    if res.status not in R.STATUSES or not res.message:
        rec.fail("status", f"status {res.status!r} not in STATUSES or empty message", code)
    if not res.success:
        rec.count(f"not a success: {res.status}")
        if res.stability.verdict != "unknown":
            rec.fail("verdict of a failure", f"status {res.status}, verdict {res.stability.verdict}", code)
        return
    rec.count("successes")
    rec.count(f"success: {res.stats.model}" + (" richardson" if rich else ""))
    extra = res.stats.extra.get("richardson") if rich else None
    if rich and extra is None:
        rec.fail("richardson estimates missing", "res.stats.extra has no 'richardson'", code)
        return
    if not check_success(scene, res, rec, code, extra) and not usable(res):
        return  # the deep checks need finite, representable nodes; others go on after a failure
    try:
        verdict = str(res.stability.verdict)
    except Exception as exc:  # noqa: BLE001
        rec.fail("exception other than ValueError", f"stability: {type(exc).__name__}: {exc}"[:400], code)
        return
    rec.count(f"verdict: {verdict}")
    if verdict not in ("stable", "unstable", "degenerate", "unknown"):
        rec.fail("verdict", f"unknown verdict {verdict!r}", code)
    if not deep:
        return
    sc = scales(scene, res)
    if rich:
        _richardson_cross_check(scene, spec, res, extra, sc, rec, code)
    else:
        _n_against_2n(scene, spec, res, sc, rec, code)
    if verdict == "stable":
        _perturb(scene, spec, res, sc, rec, code)
    rec.worst["seconds per scene"] = max(rec.worst.get("seconds per scene", 0.0), time.perf_counter() - t0)


def _n_against_2n(scene, spec, res, sc: Scales, rec: Recorder, code: str) -> None:
    """(6): the 2N solve from the default guess; more than BRANCH_FACTOR·ψ²·E apart is a
    branch mix (noted, then confirmed by solving 2N from the N shape)."""
    N = spec["N"]
    r2 = _solve(rec, code, "2N solve", scene, 2 * N)
    if r2 is None or not r2.success:
        rec.count("N vs 2N: 2N solve not a success")
        return
    if not check_success(scene, r2, rec, snippet({**spec, "N": 2 * N, "richardson": None})) and not usable(r2):
        return
    # the documented energies of the two shapes (rodopt's own numbers are checked apart)
    E1, E2 = own_energy(scene, res), own_energy(scene, r2)
    if E1 is None or E2 is None:
        E1, E2 = res.energy, r2.energy
    de = abs(E2 - E1)
    bound = BRANCH_FACTOR * sc.psi**2 * sc.energy + 1e-9 * sc.energy + 40 * N * N * np.finfo(float).eps * max(
        scene.rod.bending, scene.rod.twisting) / sc.L  # + round-off of the 2N energy (check_success)
    h, B, C = sc.h, scene.rod.bending, scene.rod.twisting
    for name, s in (("start", scene.start), ("end", scene.end)):
        if isinstance(s, R.Clamp) and s.form == "edge":
            # the paper's edge clamp is first order: its fixed edge moves the clamp by h along
            # its tangent, which changes the energy by h·|½Bκ² + ½Cτ² + n·t| at the clamp
            # (the conserved Hamiltonian of the rod), with κ, τ ≲ ψ/h and |n| ≤ |reaction|
            n_t = float(np.linalg.norm(res.reactions[name].force))
            bound += BRANCH_FACTOR * ((B + C) * sc.psi**2 / (2 * h) + n_t * h)
    if de <= bound:
        rec.count("N vs 2N: one branch")
        return
    # confirm: the 2N solve warm-started from the N shape should follow its branch
    r3 = _solve(rec, code, "2N from N", scene, 2 * N, initial=res)  # nodes and directors: the same winding
    E3 = None if r3 is None or not r3.success else (own_energy(scene, r3) if own_energy(scene, res) is not None
                                                     else r3.energy)
    follows = E3 is not None and abs(E3 - E1) <= bound
    kind = "branch mix at N vs 2N" + ("" if follows else " (2N from the N shape does not follow it)")
    rec.note(kind, f"|E_N − E_2N| = {de:.3e} > {BRANCH_FACTOR:g}·ψ²·E = {bound:.3e} (ψ = {sc.psi:.3g}); "
             f"E_N = {E1:.10g}, E_2N = {E2:.10g}" + (f", E_2N from N's shape = {E3:.10g}" if E3 is not None else ""),
             code)


def _richardson_cross_check(scene, spec, res, extra, sc: Scales, rec: Recorder, code: str) -> None:
    """(8): the Richardson energy against the 2N solve alone from the same (default) start;
    if they differ by more than 10× the estimates, the extrapolation must at least be one
    branch: N and 2N solved alone from its own shape must reproduce it."""
    N = spec["N"]
    eerr, perr = extra["energy_error_estimate"], extra["position_error_estimate"]
    r2 = _solve(rec, code, "richardson: 2N alone", scene, 2 * N)
    if r2 is None or not r2.success:
        rec.count("richardson: 2N alone not a success")
        return
    de = abs(res.energy - r2.energy)
    dx = _nodes_distance(res.positions, r2.positions[::2])
    # + the round-off of 1 − t_i·t_{i+1} summed over the 2N level (see check_success)
    e_tol = 10 * eerr + 1e-9 * sc.energy + 40 * N * N * np.finfo(float).eps * max(
        scene.rod.bending, scene.rod.twisting) / sc.L
    x_tol = 10 * perr + 1e-9 * sc.L
    if de <= e_tol and dx <= x_tol:
        rec.count("richardson: agrees with 2N alone")
        return
    degenerate = str(res.stability.verdict) == "degenerate"
    if de <= e_tol and degenerate:
        # a zero mode (e.g. sliding along a slide the load does not push along): the
        # levels and the 2N solve sit on one family of equal energy
        rec.count("richardson: same energy as 2N alone on a degenerate family")
        return
    # different from the 2N solve from the same start: is it one branch at least?
    # (initial=res: the exact N level, and its nodes and directors resampled for 2N, so the
    # winding of the twist is kept; a bare node array would restart the twist)
    a = _solve(rec, code, "richardson: N from its shape", scene, N, initial=res)
    b = _solve(rec, code, "richardson: 2N from its shape", scene, 2 * N, initial=res)
    detail = (f"E_rich = {res.energy:.10g}, E_2N alone = {r2.energy:.10g} (|ΔE| = {de:.3e} vs 10·est "
              f"{e_tol:.3e}; node distance {dx:.3e} L-units vs {x_tol:.3e})")
    if a is not None and b is not None and a.success and b.success:
        E_ex = b.energy + (b.energy - a.energy) / 3.0
        X_ex = b.positions[::2] + (b.positions[::2] - a.positions) / 3.0
        if abs(E_ex - res.energy) <= e_tol + 1e-8 * sc.energy and (
                degenerate or _nodes_distance(X_ex, res.positions) <= x_tol + 1e-6 * sc.L):
            rec.note("richardson on another branch than 2N alone (the extrapolation is one branch)", detail, code)
            return
        detail += f"; N and 2N from its shape extrapolate to E = {E_ex:.10g}"
    rec.fail("richardson false success across branches", detail, code)


def perturbed_start(res, d: np.ndarray, size: float):
    """A copy of ``res`` with its nodes moved by ``size·d`` and its directors carried onto
    the moved edges (projected and normalised), and no NLP point: as ``initial=`` it
    seeds the solve with this shape *and* its twist (the winding of the original)."""
    X = np.asarray(res.positions) + size * d
    e = np.diff(X, axis=0)
    t = e / np.linalg.norm(e, axis=1)[:, None]
    d2 = np.asarray(res.frames)[:, :, 1]
    d2 = d2 - np.sum(d2 * t, axis=1)[:, None] * t
    d2 /= np.linalg.norm(d2, axis=1)[:, None]
    F = np.stack([t, d2, np.cross(t, d2)], axis=2)
    return replace(res, positions=X, frames=F, solution=None)


def _perturb(scene, spec, res, sc: Scales, rec: Recorder, code: str) -> None:
    """(7): a stable equilibrium is a strict local minimum: from a smooth 1e-3 L
    perturbation that keeps the supports (envelope s^a (1 − s)^b: a, b = 2 at a clamp, 1
    at a pin, 0 at a free end), with the directors carried along, the solver returns to
    it and finds no lower energy.  Energies are compared as the documented energy of the
    returned shapes (rodopt's own numbers are checked separately), the reported ones where
    that is not available.  A Richardson result is tested through its N level (the
    verdict is that of its levels, and a perturbed N-node start would be a coarse
    polygon for the 2N level)."""
    N = spec["N"]
    base = res
    if spec["richardson"] is not None:
        base = _solve(rec, code, "richardson: its N level", scene, N, initial=res)  # warm: exact N level
        if base is None or not base.success:
            rec.fail("richardson N level", "the N level warm-started from the result is not a success", code)
            return
        if str(base.stability.verdict) != "stable":
            rec.fail("richardson verdict vs its N level",
                     f"stable with richardson=2, {base.stability.verdict} at N alone from the same point", code)
            return
    rng = np.random.default_rng(spec["seed"])
    X = np.asarray(base.positions)
    order = {"clamp": 2, "pin": 1, "free": 0}
    ends = (order[spec["start"]["kind"]], order[spec["end"]["kind"]])
    d = smooth_field(rng, len(X), base.stats.model == "planar", ends)
    start = perturbed_start(base, d, PERTURB * sc.L)
    r = _solve(rec, code, "perturbed re-solve", scene, N, initial=start)
    if r is None or not r.success:
        rec.count("stable: perturbed re-solve not a success")
        return
    E0, E1 = own_energy(scene, base), own_energy(scene, r)
    if E0 is None or E1 is None:
        E0, E1 = base.energy, r.energy
    lam = base.stability.smallest
    drop = E0 - E1
    dist = _nodes_distance(r.positions, X)
    detail = (f"E = {E0:.12g}, after the perturbation E' = {E1:.12g}, node distance {dist:.3e} "
              f"(L = {sc.L:.3g}); smallest reduced eigenvalue {lam:.3e} (method "
              f"{base.stability.method}); seed {spec['seed']}")
    pcode = (snippet({**spec, "richardson": None}) +
             f"\nd = fuzz_checks.smooth_field(np.random.default_rng({spec['seed']}), {len(X)}, "
             f"{base.stats.model == 'planar'}, {ends})\n"
             f"res2 = R.solve(scene, N={N}, initial=fuzz_checks.perturbed_start(res, d, {PERTURB}*{sc.L!r}))")
    if drop > ENERGY_DROP_RTOL * sc.energy:
        rec.fail("stable verdict but a nearby lower energy", detail, pcode)
    elif dist > max(RETURN_TOL, SOFT_RESIDUAL / max(lam, 1e-300)) * sc.L:
        rec.fail("stable verdict but the perturbed solve lands elsewhere", detail, pcode)
    else:
        rec.count("stable: returns after perturbation")
    moment = any(isinstance(s, R.Free) and s.moment for s in (scene.start, scene.end))
    if base.stats.model == "planar" and not moment:  # a dead end moment exists only in the plane
        _out_of_plane(scene, spec, base, sc, rec, code, ends, E0)


def _out_of_plane(scene, spec, base, sc: Scales, rec: Recorder, code: str, ends: tuple, E0: float) -> None:
    """A planar scene's rod lives in 3D: its "stable" planar equilibrium must also be a
    minimum against out-of-plane perturbations.  Solved in the framed model (allowed:
    ``model=`` may be richer than the scene needs) at the same point, and from a 3D
    perturbation of the same size as in ``_perturb``; a failure needs both: the framed
    verdict at the point is not "stable", and the perturbed framed solve finds a lower
    energy (or the verdict there is "unstable")."""
    N = spec["N"]
    same = _solve(rec, code, "framed at the planar point", scene, N, model="framed", initial=base)
    rng = np.random.default_rng(spec["seed"] + 1)
    d = smooth_field(rng, len(base.positions), False, ends)
    r = _solve(rec, code, "out-of-plane re-solve", scene, N, model="framed",
               initial=perturbed_start(base, d, PERTURB * sc.L))
    if same is None or not same.success or r is None or not r.success:
        rec.count("planar stable: framed re-solve not a success")
        return
    v0 = str(same.stability.verdict) if _nodes_distance(same.positions, base.positions) <= RETURN_TOL * sc.L \
        else "moved"
    E1 = own_energy(scene, r)
    if E1 is None or E0 is None:
        E0, E1 = base.energy, r.energy
    dist = _nodes_distance(r.positions, base.positions)
    detail = (f"planar: E = {E0:.12g}, stable (smallest eigenvalue {base.stability.smallest:.3e}); framed model "
              f"at that point: {v0} (eigenvalues {np.round(same.stability.eigenvalues[:3], 6)}); framed from a 3D "
              f"perturbation: E' = {E1:.12g}, node distance {dist:.3e} (L = {sc.L:.3g})")
    pcode = (snippet({**spec, "richardson": None}) +
             f"\nsame = R.solve(scene, N={N}, model='framed', initial=res)  # verdict {v0}"
             f"\nd = fuzz_checks.smooth_field(np.random.default_rng({spec['seed'] + 1}), {N + 1}, False, {ends})\n"
             f"res3 = R.solve(scene, N={N}, model='framed', initial=fuzz_checks.perturbed_start(res, d, "
             f"{PERTURB}*{sc.L!r}))")
    lower = E0 - E1 > ENERGY_DROP_RTOL * sc.energy
    if v0 == "unstable" and lower:
        rec.fail("planar stable verdict but a lower energy out of the plane", detail, pcode)
    elif v0 == "unstable":
        rec.fail("planar stable verdict but unstable in the framed model", detail, pcode)
    elif v0 == "stable" and not lower:
        rec.count("planar stable: also stable out of the plane")
    else:
        rec.note(f"planar stable verdict: framed {v0}" + (", lower energy elsewhere" if lower else ""), detail, pcode)


# --------------------------------------------------------------------------- bad calls
NAN, INF = float("nan"), float("inf")
ROD = R.Rod(1.0, 1.0, 1.0)
_SCENE = R.Scene(ROD, R.Clamp(), R.Free(force=(0.0, -1.0, 0.0)))


class _Opaque:
    def __repr__(self) -> str:
        return "object()"


SCALAR_BAD = ["1.0", "abc", True, False, None, [1.0], [[1.0]], NAN, INF, -INF, _Opaque(), {}, 1j,
              np.array([1.0, 2.0]), b"1"]
POSITIVE_BAD = SCALAR_BAD + [0, 0.0, -1.0, -1e-300, -1e308]
VECTOR_BAD = ["abc", "1,0,0", 1.0, None, [1, 2, 3, 4], [1], [], [[1, 0, 0]], [1, [2], 3], [NAN, 0, 0],
              [0, INF, 0], [0, 0, -INF], [True, False, True], ["1", "0", "0"], {}, _Opaque(), [1j, 0, 0],
              {"x": 1}, [None, 0, 0], (1e308, 1e308, 1e308 * 10)]
DIRECTION_BAD = VECTOR_BAD + [(0, 0, 0), [0.0, 0.0], np.zeros(3), (0.0, -0.0, 0.0)]
OPTIONAL_DIRECTION_BAD = [v for v in DIRECTION_BAD if v is not None]
NAME_BAD = ["", "EQUAL", "foo", 1, True, ["equal"], b"equal", NAN]


def _clamp_free(**clamp):
    return R.solve(R.Scene(ROD, R.Clamp(**clamp), R.Free(force=(0.0, -1.0, 0.0))), 10)


def _two_clamps(**clamp):
    return R.solve(R.Scene(ROD, R.Clamp(), R.Clamp(position=(0.5, 0.2, 0.1), **clamp)), 10)


def _pin_pin(position=(0.6, 0.0, 0.0), **pin):
    return R.solve(R.Scene(ROD, R.Pin(), R.Pin(position=position, **pin),
                           loads=(R.UniformLoad((0.0, -1.0, 0.0)),)), 10)


def _solve_opt(**kw):
    return R.solve(_SCENE, 10, **kw)


#: (label, values, call(v)): every call must raise ValueError
BAD_CALLS: list = [
    ("Rod.length", POSITIVE_BAD, lambda v: R.solve(R.Scene(R.Rod(v, 1.0, 1.0)), 10)),
    # (a pair (B2, B3) is a valid bending stiffness: only scalars that are bad, and bad pairs)
    ("Rod.bending", [v for v in POSITIVE_BAD if not isinstance(v, np.ndarray)]
     + [(1.0, -1.0), (1.0, NAN), (1.0, 2.0, 3.0)],
     lambda v: R.solve(R.Scene(R.Rod(1.0, v, 1.0)), 10)),
    ("Rod.twisting", POSITIVE_BAD, lambda v: R.solve(R.Scene(R.Rod(1.0, 1.0, v)), 10)),
    ("Rod.circular radius", POSITIVE_BAD + [1e308, 1e100], lambda v: R.Rod.circular(1.0, v, 2e11)),
    ("Rod.circular youngs_modulus", POSITIVE_BAD, lambda v: R.Rod.circular(1.0, 1e-3, v)),
    ("Rod.circular poisson_ratio", SCALAR_BAD + [0.6, -1.0, -1.5, 1e308], lambda v: R.Rod.circular(1.0, 1e-3, 2e11, v)),
    ("Clamp.position", VECTOR_BAD, lambda v: _clamp_free(position=v)),
    ("Clamp.tangent", DIRECTION_BAD, lambda v: _clamp_free(tangent=v)),
    ("Clamp.normal", OPTIONAL_DIRECTION_BAD + [(1.0, 0.0, 0.0), (1.0, 1e-6, 0.0)],
     lambda v: _clamp_free(tangent=(1.0, 0.0, 0.0), normal=v)),
    ("Clamp.turns", SCALAR_BAD, lambda v: _two_clamps(turns=v)),
    ("Clamp.turns unresolvable", [5.0, -5.0, 1e6, 1e300], lambda v: _two_clamps(turns=v)),
    ("Clamp.slide", OPTIONAL_DIRECTION_BAD, lambda v: _two_clamps(slide=v)),
    ("Clamp.force", VECTOR_BAD, lambda v: _clamp_free(force=v)),
    ("Clamp.form", NAME_BAD + [None], lambda v: _clamp_free(form=v)),
    ("Pin.position", VECTOR_BAD + [(5.0, 0.0, 0.0), (1e308, 0.0, 0.0)], lambda v: _pin_pin(position=v)),
    ("Pin.slide", OPTIONAL_DIRECTION_BAD + [(1.0, 0.0, 0.0)],
     lambda v: R.solve(R.Scene(ROD, R.Pin(slide=(1.0, 0.0, 0.0)), R.Pin(position=(0.5, 0.0, 0.0), slide=v)), 10)),
    ("Pin.force", VECTOR_BAD, lambda v: _pin_pin(force=v)),
    ("Free.force", VECTOR_BAD, lambda v: R.solve(R.Scene(ROD, R.Clamp(), R.Free(force=v)), 10)),
    ("Free.moment", SCALAR_BAD + [1e308, 1e3], lambda v: R.solve(R.Scene(ROD, R.Clamp(), R.Free(moment=v)), 10)),
    ("Free.moment with a richer model", ["spatial", "framed"],
     lambda v: R.solve(R.Scene(ROD, R.Clamp(), R.Free(moment=1.0)), 10, model=v)),
    ("Free.moment in 3D", [0.5, -1.0],
     lambda v: R.solve(R.Scene(ROD, R.Clamp(), R.Free(force=(0.0, 0.0, -1.0), moment=v)), 10)),
    ("UniformLoad", VECTOR_BAD, lambda v: R.solve(R.Scene(ROD, loads=(R.UniformLoad(v),)), 10)),
    ("Scene.rod", [None, "rod", 1.0, R.Clamp(), {}, _Opaque(), [ROD]], lambda v: R.solve(R.Scene(v), 10)),
    ("Scene.start", [None, "clamp", ROD, 1, R.UniformLoad(), R.Free, [R.Clamp()]],
     lambda v: R.solve(R.Scene(ROD, v, R.Free()), 10)),
    ("Scene.end", [None, "free", ROD, 1.5, R.Ring(ROD)], lambda v: R.solve(R.Scene(ROD, R.Clamp(), v), 10)),
    ("Scene.loads", [1.0, "g", None, [None], [ROD], [(0, -1, 0)], [R.Free()]],
     lambda v: R.solve(R.Scene(ROD, R.Clamp(), R.Free(), loads=v), 10)),
    ("Scene both free", [R.Free(), R.Free(force=(1.0, 0.0, 0.0))], lambda v: R.solve(R.Scene(ROD, R.Free(), v), 10)),
    ("Scene out of reach", [(1.5, 0.0, 0.0), (0.0, 1.0 + 1e-9, 0.0), (1.0, 0.0, 0.0)],
     lambda v: R.solve(R.Scene(ROD, R.Clamp(), R.Pin(position=v)), 10)),
    ("Scene parallel slides", [(1.0, 0.0, 0.0), (-1.0, 0.0, 0.0), (0.0, 2.0, 0.0)],
     lambda v: R.solve(R.Scene(ROD, R.Pin(slide=v), R.Pin(position=(0.5, 0.0, 0.0), slide=v)), 10)),
    ("Scene load along the only slide", [(1.0, 0.0, 0.0), (0.0, -1.0, 0.0)],
     lambda v: R.solve(R.Scene(ROD, R.Clamp(slide=v), R.Free(force=(1.0, -1.0, 0.0))), 10)),
    ("Ring", [None, "x", 1.0], lambda v: R.solve(R.Ring(v, 0.0), 10)),
    ("Ring.turns", SCALAR_BAD, lambda v: R.solve(R.Ring(ROD, v), 10)),
    ("Ring.position", VECTOR_BAD, lambda v: R.solve(R.Ring(ROD, 0.0, position=v), 10)),
    ("Ring.tangent", DIRECTION_BAD + [(0.0, 0.0, 1.0)], lambda v: R.solve(R.Ring(ROD, 0.0, tangent=v), 10)),
    ("Ring.normal", DIRECTION_BAD + [(1.0, 0.0, 0.0)], lambda v: R.solve(R.Ring(ROD, 0.0, normal=v), 10)),
    ("Ring N", [0, 1, 2, -3, 10**12], lambda v: R.solve(R.Ring(ROD, 0.0), v)),
    ("Ring richardson", [2, 3], lambda v: R.solve(R.Ring(ROD, 0.0), 10, richardson=v)),
    ("Ring initial", [np.zeros((5, 3)), _Opaque(), "foo", np.ones((11, 2))],
     lambda v: R.solve(R.Ring(ROD, 0.0), 10, initial=v)),
    ("solve scene", [None, "scene", ROD, R.Clamp(), {}, 1, [_SCENE]], lambda v: R.solve(v, 10)),
    ("solve N", [0, 1, -1, -10**12, 10**12, 10**400, 2.5, 10.0, "10", None, True, False, NAN, INF, 1e308,
                 np.float64(10.0), [10], _Opaque(), 10 + 0j],
     lambda v: R.solve(_SCENE, v)),
    ("solve N below the supports' minimum", [0, 1, 2, 3],
     lambda v: R.solve(R.Scene(ROD, R.Clamp(form="edge"), R.Clamp(position=(0.5, 0.0, 0.0), form="edge")), v)),
    ("solve length_mode", NAME_BAD + [None], lambda v: _solve_opt(length_mode=v)),
    ("solve variant", NAME_BAD + [None, "cos"], lambda v: _solve_opt(variant=v)),
    ("solve clamp", NAME_BAD + ["free"], lambda v: _solve_opt(clamp=v)),
    ("solve model", NAME_BAD + ["3d"], lambda v: _solve_opt(model=v)),
    ("solve model too poor", ["planar"],
     lambda v: R.solve(R.Scene(ROD, R.Clamp(), R.Free(force=(0.0, 0.0, -1.0))), 10, model=v)),
    ("solve graph", NAME_BAD + [None, "MX"], lambda v: _solve_opt(graph=v)),
    ("solve initial", [_Opaque(), {}, "foo", b"foo", 1.0, True, 1j, [1, 2, 3], [[1, 2, 3]],
                       [[NAN, 0, 0], [1, 0, 0]], np.zeros((5, 3)), np.zeros((5, 4)), np.ones((3, 3, 3)),
                       np.array([[0.0, 0.0, 0.0], [1e308, 0.0, 0.0], [-1e308, 0.0, 0.0]]),
                       np.array([[0, 0, 0], [1, 0, 0]]) * (1 + 1j), [[0, 0, 0], [1, 0]],
                       lambda s: "x", lambda s: np.zeros(3), lambda s: np.full((len(s), 3), NAN),
                       lambda s: None, lambda s: s + "x"],
     lambda v: _solve_opt(initial=v)),
    ("solve tol", [0, 0.0, -1, -1e-10, 1, 1e10, 1e-3, NAN, INF, "1e-8", None, True, [1e-8], 1e308],
     lambda v: _solve_opt(tol=v)),
    ("solve max_iter", [10**12, -1, 1.5, "100", None, True, NAN, 2**31, 10**400, 100.0],
     lambda v: _solve_opt(max_iter=v)),
    ("solve verbose", ["no", "yes", 1, 0, None, "False", [], NAN], lambda v: _solve_opt(verbose=v)),
    # jit: only strings may be truthy here (a truthy jit that got through would compile C)
    ("solve jit", ["no", "yes", "False", "True", "", 0, None, [], 0.0], lambda v: _solve_opt(jit=v)),
    ("solve ipopt", ["tol=1", [("tol", 1)], {1: 2}, {"tol": NAN}, {"tol": [1]}, {"no_such_option": 1},
                     {"max_iter": "abc"}, {"tol": -1.0}, {"print_level": 99}, {"tol": True}, 1.0,
                     {"hessian_approximation": "nonsense"}, {"tol": INF}, {"max_iter": -5}],
     lambda v: _solve_opt(ipopt=v)),
    ("solve mesh_bound", [NAN, INF, "2", None, 0.5, -1.0, 0, True, 1j],
     lambda v: _solve_opt(length_mode="total", mesh_bound=v)),
    ("solve penalty", [(3, 0.5), (1, 1.5), "ab", (NAN, 0.5), (1,), None, (1, 0.5, 2), ("1", 0.5), (True, 0.5),
                       1.0, (0, 0.5), (1, INF)],
     lambda v: _solve_opt(length_mode="penalty", penalty=v)),
    ("solve richardson", [1, 4, 0, True, False, "2", 2.0, 3.0, NAN, [2], -2, 2.5, np.float64(2.0)],
     lambda v: _solve_opt(richardson=v)),
    ("solve richardson needs equal edges", ["total", "penalty"],
     lambda v: _solve_opt(richardson=2, length_mode=v)),
]

#: (label, values, call(v)): extreme but representable inputs — a ValueError, a result
#: that is not a success, or a success that passes the physics checks
EXTREME_CALLS: list = [
    ("Clamp.position far from the origin", [(1e308, 0.0, 0.0), (1e300, 1e300, 0.0), (1e200, 0.0, 0.0),
                                            (1e17, 0.0, 0.0), (1e15, 0.0, 0.0), (1e12, 0.0, 0.0),
                                            (0.0, 1e9, 0.0), (1e6, 0.0, 0.0)],
     lambda v: R.Scene(ROD, R.Clamp(position=v), R.Free(force=(0.0, -1.0, 0.0)))),
    ("Pin.position far from the origin", [(1e308, 0.0, 0.0), (1e20, 0.0, 0.0)],
     lambda v: R.Scene(ROD, R.Pin(position=v), R.Free(force=(0.0, -1.0, 0.0)))),
    ("Free.force huge", [(0.0, -1e308, 0.0), (0.0, -1e300, 0.0), (0.0, -1e20, 0.0)],
     lambda v: R.Scene(ROD, R.Clamp(), R.Free(force=v))),
    ("UniformLoad huge", [(0.0, -1e308, 0.0), (0.0, -1e300, 0.0)],
     lambda v: R.Scene(ROD, R.Clamp(), R.Free(), loads=(R.UniformLoad(v),))),
    ("Rod.bending extreme", [1e308, 1e-308, 1e300, 1e-300],
     lambda v: R.Scene(R.Rod(1.0, v, v), R.Clamp(), R.Free(force=(0.0, -1.0, 0.0)))),
    ("Rod.twisting extreme", [1e308, 1e-308, 1e-300],
     lambda v: R.Scene(R.Rod(1.0, 1.0, v), R.Clamp(), R.Clamp(position=(0.5, 0.2, 0.1), turns=0.25))),
    ("Rod.length extreme", [1e-308, 1e-150, 1e150, 1e308],
     lambda v: R.Scene(R.Rod(v, 1.0, 1.0), R.Clamp(), R.Free())),
    ("Clamp.tangent huge components", [(1e308, 1e308, 0.0), (1e-308, 0.0, 0.0), (5e-324, 5e-324, 0.0)],
     lambda v: R.Scene(ROD, R.Clamp(tangent=v), R.Free(force=(0.0, -1.0, 0.0)))),
    ("Clamp.turns huge, one clamp", [1e15, 1e300],
     lambda v: R.Scene(ROD, R.Clamp(turns=v), R.Free(force=(0.0, 0.0, -1.0)))),
]


@st.composite
def bad_calls(draw, table=None):
    """(label, value, call) drawn from ``BAD_CALLS`` (default) or another table."""
    label, values, call = draw(st.sampled_from(BAD_CALLS if table is None else table))
    i = draw(st.integers(0, len(values) - 1))
    return label, values[i], call


def run_bad_call(label: str, value, call: Callable, rec: Recorder) -> None:
    """A bad call must raise ValueError: any other exception, or a returned result
    (success or not), is a failure."""
    rec.count("bad calls")
    code = f"# {label} = {value!r}"
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            out = call(value)
    except ValueError:
        rec.count("bad calls: ValueError")
        return
    except Exception as exc:  # noqa: BLE001
        rec.fail("bad input: another exception than ValueError",
                 f"{label} = {value!r}: {type(exc).__name__}: {exc}"[:400], code)
        return
    if isinstance(out, R.Result) and out.success:
        rec.fail("bad input accepted as a success", f"{label} = {value!r}: status {out.status}", code)
    else:
        status = getattr(out, "status", type(out).__name__)
        rec.fail("bad input not refused (no ValueError)", f"{label} = {value!r}: returned {status}", code)


def run_extreme_call(label: str, value, make: Callable, rec: Recorder) -> None:
    """An extreme input: ValueError, or not a success, or a success that is right."""
    rec.count("extreme calls")
    code = f"# {label} = {value!r}\nscene = ...; res = R.solve(scene, 10)"
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            scene = make(value)
            res = R.solve(scene, 10)
    except ValueError:
        rec.count("extreme calls: ValueError")
        return
    except Exception as exc:  # noqa: BLE001
        rec.fail("extreme input: another exception than ValueError",
                 f"{label} = {value!r}: {type(exc).__name__}: {exc}"[:400], code)
        return
    if not res.success:
        rec.count(f"extreme calls: not a success ({res.status})")
        return
    rec.count("extreme calls: success")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sub = Recorder()
        good = check_success(scene, res, sub, code)
    if not good:
        first = sub.failures[0]
        rec.fail("extreme input: success that fails the physics checks",
                 f"{label} = {value!r}: [{first['kind']}] {first['detail']}", code)
