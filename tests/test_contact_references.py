"""The contact references (rodopt.references.contact) checked by independent means:
a second method (solve_bvp against the elliptic closed form), limits (small deflection,
small helix angle), the optimality of a free boundary, and the Kirchhoff equations
evaluated on the helix they claim to solve."""
from __future__ import annotations

import math

import numpy as np
import pytest

import rodopt.references as ref


def test_cantilever_on_floor_two_methods_agree():
    """Elliptic closed form + brentq against collocation of the sliding-pin cantilever
    (solve_bvp at tol 1e-10): the same rod to 1e-8."""
    a = ref.cantilever_on_floor(5.0, 0.29)
    b = ref.cantilever_on_floor(5.0, 0.29, method="solve_bvp")
    assert a.in_contact and b.in_contact
    assert a.tip[1] == pytest.approx(-0.29, abs=1e-12)
    assert b.floor_force[1] == pytest.approx(a.floor_force[1], rel=1e-8)
    s = np.linspace(0, 1, 41)
    np.testing.assert_allclose(b.shape(s), a.shape(s), atol=1e-8)
    assert b.energy == pytest.approx(a.energy, abs=1e-8)
    # balance: clamp + floor + load = 0
    np.testing.assert_allclose(a.reactions["start"]["force"] + a.floor_force + [0, -5.0, 0], 0, atol=1e-12)


def test_cantilever_above_the_floor_is_the_free_cantilever():
    """A floor the tip does not reach carries nothing; the floor force grows from 0 when
    the free tip reaches the floor (continuity in the load)."""
    free = ref.cantilever_tip_load(1.0)
    depth = -free.tip[1]
    above = ref.cantilever_on_floor(1.0, depth * 1.01)
    assert not above.in_contact and above.floor_force[1] == 0.0
    assert above.energy == pytest.approx(free.energy, abs=1e-14)
    touching = ref.cantilever_on_floor(1.0 + 1e-6, depth)
    assert touching.in_contact and 0 < touching.floor_force[1] < 1e-5


def test_lifted_rod_small_deflection_limit():
    """ℓ → (24Bd/q)^¼ and F → qℓ/2 as d/ℓ → 0; the nonlinear corrections are relative
    O((d/ℓ)²) (slope² terms), and d/ℓ ∝ d^¾ (ℓ ∝ d^¼): halving d divides them by 2^1.5."""
    errs = []
    for d in (2e-3, 1e-3):
        r = ref.lifted_heavy_rod(1.0, d)
        e_ell = abs(r.lift_off / r.linear_lift_off - 1.0)
        e_f = abs(r.lifting_force[1] / r.linear_lifting_force - 1.0)
        assert e_ell < (d / r.lift_off) ** 2 * 10 and e_f < (d / r.lift_off) ** 2 * 10
        errs.append(e_f)
    assert errs[0] / errs[1] == pytest.approx(2.0**1.5, rel=0.03)


def test_lifted_rod_balances_and_the_table_pushes():
    r = ref.lifted_heavy_rod(20.0, 0.1)
    q = 20.0
    # pin + concentrated lift-off force + evenly carried flat part = the weight
    total = r.lifting_force[1] + r.lift_off_force[1] + q * (1.0 - r.lift_off)
    assert total == pytest.approx(q, rel=1e-9)
    assert r.lift_off_force[1] > 0
    s = np.linspace(0, 1, 201)
    assert np.all(r.shape(s)[:, 1] >= -1e-12)  # nowhere below the table
    assert np.all(r.shape(s)[s > r.lift_off, 1] == 0.0)


def test_lifted_rod_lift_off_is_the_optimal_free_boundary():
    """Independent of the free-boundary formulation: the rod lifted over a prescribed
    length ℓ (pin at height d, sliding clamp on the table at ℓ: generic solve_bvp) has
    the energy E(ℓ) of the whole rod (the flat part adds nothing).  At the reference's
    ℓ* the clamp's moment vanishes and the energy is the reference's; a shorter lifted
    span costs more energy, a longer one dips below the table (infeasible)."""
    w, d = 20.0, 0.1
    r = ref.lifted_heavy_rod(w, d)

    def lifted(ell):
        return ref.solve_planar_bvp(ref.PinnedEnd((0.0, d)), ref.SlidingEnd(point=(0.0, 0.0), angle=0.0),
                                    ell, 1.0, q=(0.0, -w), force_guess=(0.0, -w * ell / 2))

    at = lifted(r.lift_off)
    assert at.energy == pytest.approx(r.energy, abs=1e-8)
    assert abs(at.reactions["end"]["moment"][2]) < 1e-7
    eps = 0.02 * r.lift_off
    assert lifted(r.lift_off - eps).energy > at.energy + 1e-6
    longer = lifted(r.lift_off + eps)
    assert np.min(longer.shape(np.linspace(0, r.lift_off + eps, 401))[:, 1]) < -1e-6


def test_tube_helix_forms_and_small_angle_limit():
    h = ref.tube_helix(1000.0, 0.005)
    phi, r = h.helix_angle, h.clearance
    assert 2 * math.sin(phi) ** 2 * math.cos(phi) / r**2 == pytest.approx(1000.0, rel=1e-13)
    assert h.wall_force == pytest.approx(r * 1000.0**2 / (4 * math.cos(phi) ** 2), rel=1e-12)
    # Lubinski's small-angle forms differ by O(φ²)
    assert abs(h.pitch / h.lubinski_pitch - 1) < phi**2
    assert abs(h.wall_force / h.lubinski_wall_force - 1) < 2 * phi**2
    small = ref.tube_helix(1.0, 0.005)
    assert small.pitch == pytest.approx(small.lubinski_pitch, rel=1e-5)
    with pytest.raises(ValueError, match="exceeds the largest compression"):
        ref.tube_helix(1.01 * h.max_force, 0.005)


def test_tube_helix_satisfies_the_kirchhoff_equations():
    """Build the helix, its moment m = Bκb and the internal force whose components the
    derivation claims, and check by finite differences in s: m' + t × n = 0,
    n' + w N = 0 (the wall pushes towards the axis), n·e_z = −F, and the axial torque
    (m + x × n)·e_z = 0."""
    F, r, B = 3000.0, 0.01, 1.0
    h = ref.tube_helix(F, r, B)
    phi = h.helix_angle
    sp, cp = math.sin(phi), math.cos(phi)
    s = np.linspace(0.0, 0.1, 2001)
    ds = s[1] - s[0]
    psi = s * sp / r
    er = np.column_stack([np.cos(psi), np.sin(psi), 0 * psi])
    ez = np.tile([0.0, 0.0, 1.0], (len(s), 1))
    x = r * er + (s * cp)[:, None] * ez
    t = np.gradient(x, ds, axis=0, edge_order=2)
    N = -er
    b = np.cross(t, N)
    m = B * h.curvature * b
    n_t = -B * sp**2 * (1 + cp**2) / r**2
    n_b = -B * sp**3 * cp / r**2
    n = n_t * t + n_b * b
    dm = np.gradient(m, ds, axis=0, edge_order=2)
    dn = np.gradient(n, ds, axis=0, edge_order=2)
    inner = slice(5, -5)
    scale = B * h.curvature / r
    np.testing.assert_allclose((dm + np.cross(t, n))[inner], 0, atol=1e-5 * scale)
    np.testing.assert_allclose((dn + h.wall_force * N)[inner], 0, atol=1e-5 * h.wall_force)
    np.testing.assert_allclose(n[:, 2], -F, rtol=1e-5)
    torque = (m + np.cross(x, n))[:, 2]
    np.testing.assert_allclose(torque, 0, atol=1e-5 * B * h.curvature)


@pytest.mark.parametrize("call,match", [
    (lambda: ref.cantilever_on_floor(5.0, 1.2), "depth must be below the rod length"),
    (lambda: ref.cantilever_on_floor(5.0, -0.1), "depth must be a positive"),
    (lambda: ref.cantilever_on_floor(5.0, 0.3, method="ode"), "method must be"),
    (lambda: ref.lifted_heavy_rod(1.0, 0.5), "lifts the whole rod"),
    (lambda: ref.lifted_heavy_rod(0.0, 0.01), "w must be a positive"),
    (lambda: ref.tube_helix(1.0, 0.0), "clearance must be a positive"),
])
def test_contact_references_refuse_bad_input(call, match):
    with pytest.raises(ValueError, match=match):
        call()
