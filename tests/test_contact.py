"""Contact with rigid, frictionless obstacles (issue 14): inequality rows on the nodes,
contact forces from IPOPT's multipliers.  References that rodopt's discrete solver does
not produce (rodopt.references.contact): the elliptic cantilever whose tip is held on the
floor (Bisshopp–Drucker, the tip load reduced by the floor's reaction), the free-boundary
heavy elastica lifted from a table (solve_bvp with the lifted length as an unknown), global
balance, and non-penetration."""
from __future__ import annotations

import math

import numpy as np
import pytest

import rodopt as R
import rodopt.references as ref

A = 0.01  # rod radius


def _order(errors, Ns) -> float:
    return float(-np.polyfit(np.log(Ns), np.log(errors), 1)[0])


def _floor_scene(P=5.0, d=0.3):
    return R.Scene(R.Rod(radius=A), R.Clamp(), R.Free(force=(0, -P, 0)),
                   obstacles=(R.Plane(point=(0, -d, 0), normal=(0, 1, 0)),))


def test_cantilever_pushed_onto_a_floor():
    """The tip load would take the tip below the floor: the tip rests on it (centreline
    at −d + a), the floor carries R, and the rest is the elliptic cantilever under P − R
    whose tip is at that height (``ref.cantilever_on_floor``).  The contact set is the
    tip at every N (resolved): contact force and tip are second order."""
    P, d = 5.0, 0.3
    floor = ref.cantilever_on_floor(P, d - A)
    Ns, ef, ex = (20, 40, 80), [], []
    for N in Ns:
        res = R.solve(_floor_scene(P, d), N)
        assert res.success and res.contact is not None
        assert res.tip[1] == pytest.approx(-(d - A), abs=2e-8)  # IPOPT relaxes bounds by 1e-8
        assert res.contact.active[0, -1] and not res.contact.active[0, :-1].any()
        ef.append(abs(res.contact.total[1] - floor.floor_force[1]))
        ex.append(abs(res.tip[0] - floor.tip[0]))
        # global balance: reactions + contact + loads = 0 (KKT, to solver accuracy)
        np.testing.assert_allclose(res.reactions["start"].force + res.contact.total + [0, -P, 0], 0, atol=1e-8)
        assert np.nanmin(res.contact.gaps) > -2e-8  # no penetration beyond IPOPT's bound relaxation
    assert _order(ef, Ns) == pytest.approx(2.0, abs=0.15)
    assert _order(ex, Ns) == pytest.approx(2.0, abs=0.15)


def test_rod_resting_on_a_floor_is_stable():
    res = R.solve(_floor_scene(), 40)
    assert res.stability.verdict == "stable"


def _tip_on(obstacle, P: float):
    return R.Scene(R.Rod(radius=A), R.Clamp(), R.Free(force=(0, -P, 0)), obstacles=(obstacle,))


def test_rod_balanced_on_a_post_top_is_unstable_and_on_a_floor_stable():
    """rodopt's scenes hold one end, so the free rod balanced on a post is replaced by
    the closest scene that is honestly a maximum of the potential: a straight cantilever
    (L = B = 1) whose tip load P rests on the top of a post's round cap (a sphere whose
    surface meets the tip's centreline at distance ρ = R + a = 0.1 from its centre).
    Moving the tip sideways by δ (out of the plane) costs the bending energy
    ½(3B/L³)δ² and lets the tip drop δ²/2ρ along the cap, releasing Pδ²/2ρ: unstable for
    P > P* = 3Bρ/L³ = 0.3 (the reduced Hessian on the active contact's tangent space,
    whose multiplier P carries the cap's curvature).  On a flat floor the tip cannot
    drop: stable at any P.  The zero crossing of the smallest eigenvalue between two
    loads is P* within 2e-3 (measured 3e-4 at N = 40: the discrete tip stiffness is
    O(h²) off, and the eigenvalue is linear in P near the crossing).  The scene is
    symmetric about the xy-plane, so the spatial model is asked for (the out-of-plane
    direction is the unstable one)."""
    rho = 0.1
    cap = R.Sphere(center=(1.0, -rho, 0.0), radius=rho - A)
    floor = R.Plane(point=(0, -A, 0), normal=(0, 1, 0))
    lo, hi = 0.29, 0.31
    below = R.solve(_tip_on(cap, lo), 40, model="spatial")
    above = R.solve(_tip_on(cap, hi), 40, model="spatial")
    assert below.success and above.success
    assert below.contact.forces[-1, 1] == pytest.approx(lo, rel=1e-6)  # the cap carries P
    assert below.stability.verdict == "stable" and above.stability.verdict == "unstable"
    e0, e1 = below.stability.smallest, above.stability.smallest
    assert lo + (hi - lo) * e0 / (e0 - e1) == pytest.approx(3 * rho, rel=2e-3)
    assert R.solve(_tip_on(cap, 1.0), 40, model="spatial").stability.verdict == "unstable"
    on_floor = R.solve(_tip_on(floor, 1.0), 40, model="spatial")
    assert on_floor.success and on_floor.stability.verdict == "stable"


def _lift_off(res, q: float) -> tuple[float, float]:
    """The discrete lift-off point and the table's concentrated force there: the nodes
    that carry clearly more than their own weight (> 1.5 q w_i, w_i the node's share of
    the rod) share the continuum's point force; their excess over the weight is that
    force, and its centroid the lift-off point."""
    f, s = res.contact.forces[:, 1], res.arclengths
    w = np.full(len(s), s[1] - s[0])
    w[-1] /= 2
    e = np.where(f > 1.5 * q * w, f - q * w, 0.0)
    return float(s @ e / e.sum()), float(e.sum())


def test_heavy_rod_lifted_from_a_table():
    """A rod of weight q on a table, its end pinned at height d: the lift-off point ℓ and
    the lifting force against the free-boundary elastica (solve_bvp, nonlinear: d/ℓ = 0.17).
    The lift-off point is not a node, so the contact set's boundary moves by up to a cell
    with N and the errors are not monotone; measured (N = 25…200): lifting force order
    1.9, lift-off point (the centroid of the nodes' excess force) order 2.2, always
    within a quarter cell — asserted as orders ≥ 1.5 and the quarter cell."""
    q, d = 20.0, 0.1
    sc = R.Scene(R.Rod(radius=A), R.Pin(position=(0, d, 0)), R.Free(), loads=(R.UniformLoad((0, -q, 0)),),
                 obstacles=(R.Plane(point=(0, -A, 0), normal=(0, 1, 0)),))
    lifted = ref.lifted_heavy_rod(q, d)
    Ns, ef, el = (25, 50, 100, 200), [], []
    for N in Ns:
        res = R.solve(sc, N)
        assert res.success
        ell, _ = _lift_off(res, q)
        assert abs(ell - lifted.lift_off) < 0.25 / N
        el.append(abs(ell - lifted.lift_off))
        ef.append(abs(res.reactions["start"].force[1] - lifted.lifting_force[1]))
        np.testing.assert_allclose(res.reactions["start"].force + res.contact.total + [0, -q, 0], 0, atol=1e-8)
    assert _order(ef, Ns) > 1.5 and _order(el, Ns) > 1.5
    assert res.stability.verdict == "stable"


def test_rod_in_a_tube_stays_inside():
    """A clamped rod on the axis of a tube of radius 0.1 under a sideways tip load: the
    tip meets the wall (clearance 0 there, never negative) and the wall's force balances
    the rest."""
    tube = R.Cylinder(point=(0, 0, 0), axis=(1, 0, 0), radius=0.1, inside=True)
    sc = R.Scene(R.Rod(radius=A), R.Clamp(), R.Free(force=(0, -3, 0.5)), obstacles=(tube,))
    res = R.solve(sc, 40)
    assert res.success and res.stats.model == "spatial"
    r_tip = math.hypot(res.tip[1], res.tip[2])
    assert r_tip == pytest.approx(0.1 - A, abs=1e-7)
    assert np.nanmin(res.contact.gaps) > -1e-8
    np.testing.assert_allclose(res.reactions["start"].force + res.contact.total + [0, -3, 0.5], 0, atol=1e-8)


def test_contact_needs_a_radius_and_refuses_supports_inside():
    with pytest.raises(ValueError, match=r"Scene\.obstacles need the rod's thickness"):
        R.Scene(R.Rod(), R.Clamp(), R.Free(), obstacles=(R.Plane(),))
    with pytest.raises(ValueError, match=r"Scene\.start at .* lies inside the obstacle Plane"):
        R.Scene(R.Rod(radius=A), R.Clamp(), R.Free(), obstacles=(R.Plane(point=(0, 0.5, 0)),))


def test_a_scene_without_obstacles_builds_todays_nlp():
    from rodopt.nlp.structure import structure_of
    st = structure_of(R.Scene(R.Rod(radius=A), R.Clamp(), R.Free(force=(0, -1, 0))), 20)
    assert st.contact == () and not st.spans


def _helix_guess(phi: float, r: float):
    """A helix of angle φ on radius 0.98 r, its radius ramped from 0 at the pinned ends
    over 0.05 L (inside the tube: a feasible start)."""
    def guess(s):
        env = np.minimum(1.0, np.minimum(s, s[-1] - s) / 0.05) * 0.98 * r
        psi = s * math.sin(phi) / r
        return np.column_stack([s * math.cos(phi), env * np.cos(psi), env * np.sin(psi)])
    return guess


def test_helical_buckling_in_a_tube():
    """Lubinski's helix: a weightless rod (pinned on the axis at both ends: the spatial
    model carries no twist, so the ends are torque-free) in a frictionless tube of
    clearance r = 0.005 L under an axial dead force F = 3000 B/L² (φ = 0.197 rad, pitch
    0.158 L: six turns).  In the central half the centreline lies on the wall and is the
    reference's torque-free helix (``ref.tube_helix``, finite-angle forms):

    * pitch (a line fitted to the polar angle against x) second order: the discrete helix
      turns by ψ'h = 0.19 rad per edge at N = 200, a relative O((ψ'h)²/24) = 1.6e-3
      error, measured −1.6e-3 (N = 200) and −4.0e-4 (N = 400); the end transitions decay
      within ~√(B/F) = 0.018 L, far from the central half;
    * the wall force per arc length (the contact forces of the central nodes summed over
      their arc length) within 2e-3, the same O((ψ'h)²) bound (measured 2e-6: the
      residue of IPOPT's 1e-8 bound relaxation, w ∝ r at fixed F);
    * Lubinski's small-angle forms are off by O(φ²) (−2.9 % in the pitch, +3.8 % in the
      wall force): the solution resolves the finite-angle correction, it is closer to
      the finite-angle forms by an order of magnitude.

    The scene is symmetric about the xy-plane, so rodopt would pick the planar model (a
    planar snake on the wall, also an equilibrium): the spatial model is asked for.  The
    same scene in the framed model, its start a clamp free to turn about the axis
    (``Clamp(torque=0)``), takes no twist and gives the same helix."""
    F, r, a = 3000.0, 0.005, 0.002
    helix = ref.tube_helix(F, r)
    tube = R.Cylinder(point=(0, 0, 0), axis=(1, 0, 0), radius=r + a, inside=True)
    sc = R.Scene(R.Rod(radius=a), R.Pin(), R.Pin(position=(1.0, 0, 0), slide=(1, 0, 0), force=(-F, 0, 0)),
                 obstacles=(tube,))
    errs = []
    for N in (200, 400):
        res = R.solve(sc, N, initial=_helix_guess(helix.helix_angle, r), model="spatial")
        assert res.success and res.stats.model == "spatial"
        X, s = res.positions, res.arclengths
        mid = (s > 0.25) & (s < 0.75)
        assert res.contact.active[0, mid].all()
        np.testing.assert_allclose(np.hypot(X[mid, 1], X[mid, 2]), r, atol=2e-8)
        psi = np.unwrap(np.arctan2(X[:, 2], X[:, 1]))
        pitch = 2 * math.pi / abs(np.polyfit(X[mid, 0], psi[mid], 1)[0])
        errs.append(pitch / helix.pitch - 1)
        w = np.linalg.norm(res.contact.forces[mid], axis=1).sum() / (mid.sum() / N)
        assert w == pytest.approx(helix.wall_force, rel=2e-3)
        assert abs(w / helix.lubinski_wall_force - 1) > 10 * abs(w / helix.wall_force - 1)
        assert abs(pitch / helix.lubinski_pitch - 1) > 10 * abs(errs[-1])
        # the axial force is F in every section: the pins carry it (the wall is radial)
        assert res.reactions["start"].force[0] == pytest.approx(F, rel=1e-9)
    assert abs(errs[0]) < 3e-3
    assert _order(np.abs(errs), (200, 400)) == pytest.approx(2.0, abs=0.2)
    # with twist: the framed model, the start a clamp whose frame turns freely about the
    # axis (torque=0) — the rod takes no twist (C = B) and the helix is the same
    framed = R.Scene(R.Rod(radius=a), R.Clamp(torque=0.0), sc.end, obstacles=(tube,))
    res = R.solve(framed, 200, initial=_helix_guess(helix.helix_angle, r), model="framed")
    assert res.success and res.stats.model == "framed" and res.twist_energy < 1e-12 * res.bending_energy
    X, s = res.positions, res.arclengths
    mid = (s > 0.25) & (s < 0.75)
    psi = np.unwrap(np.arctan2(X[:, 2], X[:, 1]))
    pitch = 2 * math.pi / abs(np.polyfit(X[mid, 0], psi[mid], 1)[0])
    assert pitch / helix.pitch - 1 == pytest.approx(errs[0], abs=1e-5)


def test_onset_of_sinusoidal_buckling_on_the_bottom_of_a_tube():
    """A heavy rod (q = 200 B/L³) lying straight on the bottom of a horizontal tube
    (clearance r = 0.01 L), pinned at both ends on the bottom, under an axial dead force F.
    Moving sideways along the wall by u lifts it by u²/2r: the wall and gravity act as
    an elastic foundation of stiffness q/r, so the straight rod buckles sideways
    (sinusoidally) at F_c = min_n [B(nπ/L)² + (q/r)(L/nπ)²] = 284.57 B/L² (n = 4; the
    long-rod limit is Dawson & Paslay's 2√(Bq/r) = 282.84).  The smallest eigenvalue of
    the reduced Hessian (the wall a strongly active contact at every node, its multiplier
    the weight) changes sign there: stable at 0.97 F_c, unstable at 1.03 F_c with a
    four-half-wave sideways mode, and the zero crossing interpolated between them is F_c
    within 2e-3 (the mode's O((nπh/L)²/12) = 1.3e-3 discretisation error at N = 100;
    measured 1.4e-4)."""
    r, a, q = 0.01, 0.002, 200.0
    Fc = min(B_n for B_n in ((n * math.pi) ** 2 + (q / r) / (n * math.pi) ** 2 for n in range(1, 30)))
    tube = R.Cylinder(point=(0, 0, 0), axis=(1, 0, 0), radius=r + a, inside=True)

    def solve(F):
        sc = R.Scene(R.Rod(radius=a), R.Pin(position=(0, -r, 0)),
                     R.Pin(position=(1, -r, 0), slide=(1, 0, 0), force=(-F, 0, 0)),
                     loads=(R.UniformLoad((0, -q, 0)),), obstacles=(tube,))
        res = R.solve(sc, 100, model="spatial")
        assert res.success and np.max(np.abs(res.positions[:, 1:] - [-r, 0])) < 1e-7  # straight, on the bottom
        return res

    lo, hi = 0.97, 1.03
    below, above = solve(lo * Fc), solve(hi * Fc)
    # the wall carries the weight (away from the pins: IPOPT relaxes the clearance bounds
    # by 1e-8 L, so the rod sinks 1e-8 into the wall except at the pinned nodes, and that
    # kink of stiffness ~B/h³ moves ~1 % of a node's weight between the end nodes)
    np.testing.assert_allclose(below.contact.forces[5:-5, 1], q / 100, rtol=1e-6)
    total = below.contact.total + below.reactions["start"].force + below.reactions["end"].force
    np.testing.assert_allclose(total + [-lo * Fc, -q, 0], 0, atol=1e-7)
    assert below.stability.verdict == "stable" and above.stability.verdict == "unstable"
    e0, e1 = below.stability.smallest, above.stability.smallest
    assert (lo + (hi - lo) * e0 / (e0 - e1)) == pytest.approx(1.0, abs=2e-3)
    mode = above.stability.modes[0]
    side = mode[:, 2] / np.max(np.abs(mode[:, 2]))
    assert np.max(np.abs(mode[:, 1])) < 1e-6 * np.max(np.abs(mode[:, 2]))  # sideways, along the wall
    assert np.count_nonzero(np.diff(np.sign(side[5:-5])) != 0) == 3  # four half-waves


def test_contact_continuation_stays_a_few_iterations_a_step():
    """A load sweep of the cantilever onto the floor (α = PL²/B from 0.2 to 4, through the
    first contact near α = 0.97) with rodopt.continuation: the warm-started points use
    the interior-point warm start (``CONTACT_WARM_START``: the barrier start and the last
    point's multipliers) and a secant predictor kept out of the floor, so no step takes
    more than 8 IPOPT iterations (measured 7, on the step where the tip reaches the floor)
    and a step with the tip on the floor 2 (without them 7–12 every step,
    results/contact-warmstart.md).  Every point is the reference's to O(h²): the floor
    force within 1/N² of ``ref.cantilever_on_floor`` (measured 0.61/N² at α = 5, N = 25…400)."""
    P_over = np.linspace(0.2, 4.0, 20)
    d, N = 0.3, 50
    br = R.continuation(lambda al: _floor_scene(al, d), P_over, N=N, stability=False)
    assert br.complete
    its = [r.stats.iterations for r in br.results]
    assert max(its[1:]) <= 8, its
    touching = [i for i, r in enumerate(br.results) if r.contact.active[0, -1]]
    assert touching and all(its[i] <= 2 for i in touching[1:]), its
    for al, res in zip(br.parameter, br.results):
        floor = ref.cantilever_on_floor(al, d - A)
        assert res.contact.total[1] == pytest.approx(floor.floor_force[1], abs=1.0 / N**2)
