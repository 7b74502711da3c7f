"""A self-contacting rod must not pass through itself between two points of a branch
(issue 14): ``arclength_continuation`` and the sweep refuse a step whose twist + writhe
jumps (``rodopt.analysis.continuation.linking``; continuous in the clamps' turns except
at a self-passage, where it jumps by ±2).

The scene is tests/test_plectoneme.py's: a rod (L = B = C = 1, radius a = 0.02 L)
clamped at both ends along +x, the far clamp at 0.3 L and turned by ``turns``,
``self_contact=True``, N = 60 (h = L/60 < a).  Its first self-contact is at ≈ 0.896
turns (measured there).  Each scenario is also run with the guard switched off, to show
that it really passes through itself then (so the guarded tests can fail).

The references are brute force: all node pairs and all segment pairs outside the
excluded band, and twist + writhe of every point kept (writhe: Klenin–Langowski, tested
against crossing numbers in tests/test_geometry.py).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

import rodopt as R
import rodopt.analysis.arclength as arclength_module
import rodopt.analysis.chunks as chunks_module
import rodopt.analysis.continuation as continuation_module
from rodopt.analysis.continuation import linking

A = 0.02      # radius, units of L
GAP = 0.3     # end-to-end distance, units of L
N = 60
#: the rod's penetration allowed by brute force (units of L): rodopt's own contact check
#: refuses pairs closer than (1 − 1e-7)·2a, i.e. 4e-9 L here
PENETRATION = 1e-8
#: arclength steps (nondimensional): long enough to carry the phantom rod (no clearance
#: rows: none is near contact at the start) through itself within a few steps
DS = 0.3


def _scene(turns: float) -> R.Scene:
    return R.Scene(R.Rod(radius=A), R.Clamp(), R.Clamp(position=(GAP, 0, 0), turns=turns), self_contact=True)


def _band() -> int:
    """Node-index distance beyond which a pair counts (π a plus one cell, as the solver's
    arc-length band of π a; tests/test_plectoneme.py's ``_closest``)."""
    return int(math.ceil((math.pi * A + 1.0 / N) * N))


def _closest_nodes(X: np.ndarray) -> float:
    """Smallest distance between nodes farther apart than the band (all pairs)."""
    b = _band()
    return min(float(np.min(np.linalg.norm(X[i + b:] - X[i], axis=1))) for i in range(len(X) - b))


def _point_segment(p, a, d):
    t = np.clip(np.sum((p - a) * d, axis=1) / np.sum(d * d, axis=1), 0.0, 1.0)
    return np.linalg.norm(a + t[:, None] * d - p, axis=1)


def _closest_segments(X: np.ndarray) -> float:
    """Smallest distance between edges whose four node pairs are all farther apart than
    the band: the minimum of the convex |P(s) − Q(u)| over the unit square is at its
    interior stationary point or on its boundary (point–segment distances)."""
    b = _band()
    i, j = np.triu_indices(len(X) - 1, k=b + 1)
    a1, d1, a2, d2 = X[i], X[i + 1] - X[i], X[j], X[j + 1] - X[j]
    dist = np.min([_point_segment(a1, a2, d2), _point_segment(a1 + d1, a2, d2),
                   _point_segment(a2, a1, d1), _point_segment(a2 + d2, a1, d1)], axis=0)
    r = a1 - a2
    aa, bb, cc = np.sum(d1 * d1, 1), np.sum(d1 * d2, 1), np.sum(d2 * d2, 1)
    e, f = np.sum(d1 * r, 1), np.sum(d2 * r, 1)
    den = aa * cc - bb * bb
    ok = den > 1e-12 * aa * cc  # parallel edges: the boundary holds the minimum
    s = np.where(ok, (bb * f - cc * e) / np.where(ok, den, 1.0), -1.0)
    u = np.where(ok, (aa * f - bb * e) / np.where(ok, den, 1.0), -1.0)
    inside = ok & (s >= 0) & (s <= 1) & (u >= 0) & (u <= 1)
    mid = np.linalg.norm(r + s[:, None] * d1 - u[:, None] * d2, axis=1)
    return float(np.min(np.where(inside, mid, dist)))


def _assert_no_penetration(res) -> None:
    X = res.positions
    h = float(np.max(np.linalg.norm(np.diff(X, axis=0), axis=1)))
    d0 = 2 * A - PENETRATION
    assert _closest_nodes(X) >= d0
    # edges between nodes ≥ d0 apart: |P − Q|² is the bilinear interpolant of the corner
    # values less |d1|² s(1−s) + |d2|² u(1−u) ≤ h²/2, so edges keep √(d0² − h²/2)
    # (≈ 2a − h²/(8a) = 2a − 1.7e-3 L: the node distances' resolution, O(h²/a))
    assert _closest_segments(X) >= math.sqrt(d0**2 - h**2 / 2)


def test_segment_distance_against_known_configurations():
    """The brute-force edge distance of the checks above, on polylines whose answer is
    known: two straight strands crossing at a right angle, 2a apart (their nodes farther)."""
    s = np.linspace(-1.0, 1.0, 2 * N + 1)[:, None] * np.array([1.0, 0.0, 0.0])
    far = np.array([[3.0, 3.0, 3.0]])  # one node far away between the two strands
    t = np.linspace(1.0, -1.0, 2 * N + 1)[:, None] * np.array([0.0, 1.0, 0.0]) + np.array([0.05, 0.0, 2 * A])
    t[:, :2] += [0.25 / N, 0.5 / N]  # the closest points are inside an edge of each strand
    X = np.vstack([s, far, t])
    assert _closest_segments(X) == pytest.approx(2 * A, rel=1e-12)
    assert _closest_nodes(X) > 2 * A * (1 + 1e-6)


def _arclength(monkeypatch, link: bool = True, contact: bool = True, steps: int = 40) -> R.Branch:
    if not link:
        monkeypatch.setattr(continuation_module, "LINK_JUMP", math.inf)
    if not contact:  # no pair counts as in contact
        monkeypatch.setattr(arclength_module, "CONTACT_FACTOR", 0.0)
    return R.arclength_continuation(_scene, 0.6, 3.0, N, ds=DS, ds_max=DS, max_steps=steps)


def _jumps(results) -> np.ndarray:
    return np.abs(np.diff([linking(r) for r in results]))


def test_unguarded_arclength_passes_through_itself(monkeypatch):
    """Without its checks the scenario is what the guard is for: the branch (no clearance
    rows) penetrates and passes through itself (twist + writhe jumps by ≈ −2 at 1.0
    turns; measured −1.90), and would go on to the other topology."""
    br = _arclength(monkeypatch, link=False, contact=False, steps=6)
    assert np.max(_jumps(br.results)) > 1.5
    assert min(_closest_nodes(r.positions) for r in br.results) < 2 * A - 0.01


def test_arclength_stops_at_self_contact_and_keeps_one_topology(monkeypatch):
    br = _arclength(monkeypatch)
    assert not br.complete and "reaches self-contact" in br.message, br.message
    assert br.parameter.max() > 0.88  # it followed the branch up to contact (≈ 0.896)
    assert np.all(_jumps(br.results) < 1.0)
    for res in br.results:
        assert res.success
        _assert_no_penetration(res)


def test_arclength_refuses_the_passage_by_twist_and_writhe_alone(monkeypatch):
    """The contact check off, the twist + writhe check alone stops the branch at the
    passage (1.0 turns): not complete, the passage named, no jump among the points kept."""
    br = _arclength(monkeypatch, contact=False)
    assert not br.complete and "passed through itself" in br.message, br.message
    assert np.all(_jumps(br.results) < 1.0)
    assert br.parameter.max() > 0.99  # up to the passage at 1.0 turns


def test_arclength_refuses_a_start_near_contact():
    with pytest.raises(ValueError, match="near contact"):
        R.arclength_continuation(_scene, 1.0, 2.0, N)  # 48 node pairs near contact


def _sweep(monkeypatch, link: bool = True):
    """A sweep over turns on a coarse grid (0.25 turns), with every solve's result kept
    (``solve_target`` wrapped) so that the test computes twist + writhe itself."""
    if not link:
        monkeypatch.setattr(continuation_module, "LINK_JUMP", math.inf)
    solved: dict = {}
    plain = chunks_module.solve_target

    def keep(target, N, options, guess):
        res = plain(target, N, options, guess)
        if res.success:  # the last converged solve of a point is the one its row keeps
            solved[round(float(target.end.turns), 10)] = res
        return res

    monkeypatch.setattr(chunks_module, "solve_target", keep)
    turns = np.round(np.arange(0.0, 3.0 + 1e-9, 0.25), 10)
    df = R.sweep(lambda turns: _scene(turns), {"turns": turns}, N, workers=1, stability=False)
    return df.sort_values("turns"), solved


def _row_jumps(df, solved) -> tuple[np.ndarray, np.ndarray]:
    """|Δ twist + writhe| between successive success rows (turns), as it is and less the
    turns the clamp added (the part a passage changes: by ≈ ±2)."""
    ok = df[df["success"]]
    res = [solved[round(float(t), 10)] for t in ok["turns"]]
    assert np.array_equal([r.energy for r in res], ok["energy"])  # the rows' own results
    d = np.diff([linking(r) for r in res])
    return np.abs(d), np.abs(d - np.diff(ok["turns"].to_numpy()))


def test_unguarded_sweep_passes_through_itself(monkeypatch):
    """Without the check, the warm starts of the coarse grid carry the rod through itself
    (measured: from 0.75 to 1.0 turns, the rest of the line on the mirror topology)."""
    df, solved = _sweep(monkeypatch, link=False)
    assert df["success"].all()
    assert np.max(_row_jumps(df, solved)[1]) > 1.5  # measured 1.72


def test_sweep_marks_a_point_reached_through_the_rod_itself(monkeypatch):
    df, solved = _sweep(monkeypatch)
    raw, beyond = _row_jumps(df, solved)
    assert np.all(raw < 1.0) and np.all(beyond < 1.0)  # success rows: one topology
    marked = df[df["status"] == chunks_module.SELF_PASSAGE]
    assert len(marked) > 0 and not marked["success"].any()
    assert marked["energy"].isna().all() and marked["message"].str.contains("passed through itself").all()
    for t in df[df["success"]]["turns"]:
        _assert_no_penetration(solved[round(float(t), 10)])
