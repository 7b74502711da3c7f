"""The heavy rod in a horizontal tube compressed past the sinusoidal onset, until it
climbs the wall and wraps around it (issue 14: "the onset of sinusoidal and helical
buckling").

This is a regression guard of rodopt's own measurement (benchmarks/helical_onset.py,
results/helical-onset.md) plus physical checks — not a comparison with a reference.  The
published helical onsets (Chen, Lin & Cheatham 1990: 2√2 √(Bq/r); Wu & Juvkam-Wold 1993:
2(2√2 − 1) √(Bq/r)) come from energy methods with an assumed buckled shape for long
rods: estimates, not exact statements for this pinned rod of four sinusoidal half-waves,
so no test compares with them.  The only exact statement used is the linear sinusoidal
onset of the straight rod, F_s = min_n [B(nπ/L)² + (q/r)(L/nπ)²] = 2.012 √(Bq/r), tested
in detail in tests/test_contact.py."""
from __future__ import annotations

import math

import numpy as np
import pytest

import rodopt as R

CLEARANCE, RADIUS, WEIGHT = 0.01, 0.002, 200.0
UNIT = math.sqrt(WEIGHT / CLEARANCE)  # √(Bq/r), B = L = 1


def _scene(F: float) -> R.Scene:
    tube = R.Cylinder(point=(0, 0, 0), axis=(1, 0, 0), radius=CLEARANCE + RADIUS, inside=True)
    return R.Scene(R.Rod(radius=RADIUS), R.Pin(position=(0, -CLEARANCE, 0)),
                   R.Pin(position=(1, -CLEARANCE, 0), slide=(1, 0, 0), force=(-F, 0, 0)),
                   loads=(R.UniformLoad((0, -WEIGHT, 0)),), obstacles=(tube,))


def _state(res) -> str:
    """straight / sinusoidal (|φ| < π/2 on the wall) / climbing (a node on the wall above
    the tube's mid-height, less than a turn) / helical (φ spans 2π along one stretch of
    wall contact).  φ = atan2(z, −y) is taken on the nodes lying on the wall only: off it
    (near the pins, between contact stretches) the rod may pass close to the axis, where
    φ turns by π with no change of shape."""
    X = res.positions
    phi = np.arctan2(X[:, 2], -X[:, 1])
    on = np.hypot(X[:, 1], X[:, 2]) >= CLEARANCE - 1e-7
    edges = np.flatnonzero(np.diff(np.concatenate([[0], on.astype(int), [0]])))
    span = max(np.ptp(np.unwrap(phi[i:j])) for i, j in zip(edges[::2], edges[1::2]))
    climb = np.max(np.abs(phi[on]))
    if climb < 1e-6:
        return "straight"
    if span >= 2 * math.pi:
        return "helical"
    return "climbing" if climb > math.pi / 2 else "sinusoidal"


def test_straight_sinusoidal_climbing_helical_in_turn_with_physical_checks():
    """``rodopt.continuation`` (seek="stable", N = 100, h = L/100 against a sinusoidal
    wavelength of L/2 and a helical pitch ≥ L/5) in F/√(Bq/r) through 1.9 (below the exact
    linear onset 2.012: straight, on the bottom), 2.3 and 2.7 (sinusoidal: |φ| < π/2 on
    the wall), 3.0 (climbing: a node on the wall above mid-height, less than a turn) and
    3.3, 3.5 (helical: φ spans 2π along a stretch of wall contact).  rodopt's measured
    onsets at N = 100 (results/helical-onset.md): climbing at 2.883, the first full turn
    at 3.148 (a jump); N = 200 moves them by +0.004 and −0.008.  The forces tested sit
    ≥ 4.0 % from the climbing onset and ≥ 4.7 % from the full turn: the margin of this
    guard.  Following the same grid downward would not give the same states (the helix
    persists below 3.148: hysteresis, results/helical-onset.md), so the grid is upward.

    Physical checks at every point: the centreline within r of the axis (IPOPT relaxes
    the clearance bound by 1e-8 L: tolerance 2e-8 L), the pins on the bottom, global force
    balance pins + contact + weight + F = 0 to 1e-9 qL (KKT at IPOPT's tolerance), and
    frictionless contact: every node's contact force points inward along the wall's
    normal (inward radial part ≥ −1e-9 and tangential part ≤ 1e-9 of the largest)."""
    forces = [1.9, 2.3, 2.7, 3.0, 3.3, 3.5]
    expected = ["straight", "sinusoidal", "sinusoidal", "climbing", "helical", "helical"]
    br = R.continuation(_scene, np.array(forces) * UNIT, N=100, seek="stable", model="spatial")
    assert br.complete, br.message
    assert np.allclose(br.parameter, np.array(forces) * UNIT)  # no halved steps kept out of the table
    states = []
    for F, res in zip(br.parameter, br.results):
        assert res.success and res.stats.model == "spatial"
        X = res.positions
        rho = np.hypot(X[:, 1], X[:, 2])
        states.append(_state(res))
        assert np.max(rho) - CLEARANCE < 2e-8
        assert np.max(np.abs(X[[0, -1], 1:] - [-CLEARANCE, 0])) < 1e-12  # the pins on the bottom
        total = (res.contact.total + res.reactions["start"].force + res.reactions["end"].force
                 + [-F, -WEIGHT, 0.0])
        assert np.linalg.norm(total) < 1e-9 * WEIGHT
        inward = -np.stack([np.zeros_like(rho), X[:, 1], X[:, 2]], axis=1) / rho[:, None]
        f = res.contact.forces
        fn = np.sum(f * inward, axis=1)
        assert np.min(fn) >= -1e-9 * np.max(fn)
        assert np.max(np.linalg.norm(f - fn[:, None] * inward, axis=1)) <= 1e-9 * np.max(fn)
        assert res.stability.verdict == "stable"
    assert states == expected
    # straight below the linear onset: on the bottom, the wall carrying the weight
    straight = br.results[0]
    assert np.max(np.abs(straight.positions[:, 1:] - [-CLEARANCE, 0])) < 2e-8
    assert straight.contact.total[1] == pytest.approx(WEIGHT, rel=0.02)  # the pins take the ends' half cells
