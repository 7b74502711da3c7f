"""End loads through the end section's frame (issue 13, item 5): the semi-tangential end
moment (potential −M·ψ) and a force through a rigid arm (potential −F·(x_N + R a)).

References, none of them rodopt's output:

* ``end_moment_helix`` (closed form): B = C and a semi-tangential moment alone give the
  helix about M, whose end rotation vector ψ = (|M|L/B) M/|M| is parallel to M;
* where ψ is not parallel to M (B ≠ C) the moment acting on the end section is
  m = J_r(ψ)⁻¹ M (``docs/end-loads.md``); with no force the internal moment is m
  everywhere and the rod is the free symmetric top of Kirchhoff's analogy,
  R(s) = exp(s[m]×/B) R₀ exp(s c (m·t₀)[e₁]×), c = 1/C − 1/B, whose centreline is the
  helix of ``end_moment_helix(m)`` (t' = m × t / B does not involve C).  The test picks
  m, computes ψ = log R(L) and M = J_r(ψ) m in closed form, and solves with M;
* linear stability of a straight twisted cantilever under an axial semi-tangential
  torque and of a column loaded through an arm: characteristic equations derived in the
  test docstrings;
* Love's helical spring (``love_spring_deflection``, closed form) and ``helical_spring``
  (solve_bvp on the 3D Kirchhoff equations with the arm's boundary condition).

Shapes and energies of the node-clamp discretisation are second order: fitted orders
2 ± 0.15 over N, N·2, N·4 (the tolerance of tests/test_problems.py).
"""
import math

import numpy as np
import pytest
from scipy.optimize import brentq
from scipy.spatial.transform import Rotation

import rodopt as R
from rodopt.nlp.end_loads import end_section_frame, lifted_rotation_vector
from rodopt.nlp.parameters import FIXED_SIZE, scene_parameters
from rodopt.nlp.structure import structure_of
from rodopt.references import end_moment_helix, helical_spring, love_spring_deflection, natural_helix

ORDER_TOL = 0.15


def _psi(res) -> np.ndarray:
    sol = res.solution
    return np.asarray(sol.x[sol.nlp.slices["end_rotation"]])


def _end_frame(res) -> np.ndarray:
    sol = res.solution
    return end_section_frame(sol.nlp, sol.x, sol.p)


def _skew(v) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _right_jacobian(psi) -> np.ndarray:
    """J_r(ψ) = I − (1 − cos a)/a² K + (a − sin a)/a³ K², K = [ψ]×, a = |ψ|."""
    a, K = float(np.linalg.norm(psi)), _skew(psi)
    return np.eye(3) - (1 - math.cos(a)) / a**2 * K + (a - math.sin(a)) / a**3 * K @ K


def _semi_tangential(rod, M, start=None):
    return R.Scene(rod, start or R.Clamp(), R.Free(moment=tuple(M), moment_kind="semi-tangential"))


def _ramped(scenes: list, N: int):
    """Solve the scenes in turn, each from the last (the continuous branch): from a straight
    start IPOPT's first steps may wind the end section about itself (a spurious point of
    the rotation chart, which rodopt refuses; docs/end-loads.md), so large moments are
    reached by continuation, as a user would."""
    res = None
    for scene in scenes:
        res = R.solve(scene, N, initial=res)
        assert res.success, res.message
    return res


def test_semi_tangential_moment_rolls_a_helix_beyond_pi(order):
    """B = C, semi-tangential M with |M|L/B = 1.3π: the helix about M (closed form), its
    end rotation ψ = 1.3π M/|M| tracked past π (the principal logarithm of the end frame
    is the other branch, |ψ| − 2π along M), shape, energy, clamp moment −M and ψ second
    order."""
    k = np.array([0.3, 0.5, 0.8]) / np.linalg.norm([0.3, 0.5, 0.8])
    M = 1.3 * math.pi * k
    ref = end_moment_helix(M, L=1.0, B=1.0)
    rod = R.Rod(length=1.0, bending=1.0, twisting=1.0)
    ramp = [_semi_tangential(rod, f * M, R.Clamp(normal=(0, 1, 0))) for f in np.linspace(0.1, 1.0, 10)]
    Ns = [20, 40, 80]
    errs = {"shape": [], "energy": [], "moment": [], "psi": [], "frame": []}
    for N in Ns:
        res = _ramped(ramp, N)
        assert res.stats.model == "framed"
        errs["shape"].append(np.max(np.linalg.norm(res.positions - ref.shape(res.arclengths), axis=1)))
        errs["energy"].append(abs(res.energy - ref.energy))
        errs["moment"].append(np.linalg.norm(res.reactions["start"].moment - ref.reactions["start"]["moment"]))
        errs["psi"].append(np.linalg.norm(_psi(res) - ref.rotation_vector))
        errs["frame"].append(np.linalg.norm(_end_frame(res) - ref.frames([1.0])[0]))
    for q, e in errs.items():
        assert order(Ns, e) == pytest.approx(2.0, abs=ORDER_TOL), (q, e)
    psi = _psi(res)
    assert np.linalg.norm(psi) > math.pi + 0.5
    principal = Rotation.from_matrix(_end_frame(res)).as_rotvec()
    assert principal @ k < 0 and np.linalg.norm(principal - (np.linalg.norm(psi) - 2 * math.pi) * k) < 1e-2


def test_semi_tangential_and_dead_moment_differ_when_psi_is_not_along_m(order):
    """B = 1, C = 0.5: the internal moment m = J_r(ψ)⁻¹ M differs from M by 0.35 (so a
    dead M would give the clamp moment −M), and the rod is the symmetric top of m (module
    docstring): clamp moment −m, centreline the helix of m, end frame and ψ = log R(L) in
    closed form, all second order."""
    B, C, L = 1.0, 0.5, 1.0
    m = np.array([0.7, 0.9, -0.4])
    spin = Rotation.from_rotvec([(1 / C - 1 / B) * m[0] * L, 0, 0]).as_matrix()  # about t₀ = e₁
    RL = Rotation.from_rotvec(m * L / B).as_matrix() @ spin
    psi = Rotation.from_matrix(RL).as_rotvec()
    assert np.linalg.norm(psi) < math.pi  # the principal branch is the continuous one here
    M = _right_jacobian(psi) @ m
    assert np.linalg.norm(M - m) > 0.3
    centreline = end_moment_helix(m, L=L, B=B)
    rod = R.Rod(length=L, bending=B, twisting=C)
    ramp = [_semi_tangential(rod, f * M, R.Clamp(normal=(0, 1, 0))) for f in (0.25, 0.5, 0.75, 1.0)]
    Ns = [20, 40, 80]
    errs = {"shape": [], "moment": [], "psi": [], "frame": []}
    for N in Ns:
        res = _ramped(ramp, N)
        errs["shape"].append(np.max(np.linalg.norm(res.positions - centreline.shape(res.arclengths), axis=1)))
        errs["moment"].append(np.linalg.norm(res.reactions["start"].moment + m))
        errs["psi"].append(np.linalg.norm(_psi(res) - psi))
        errs["frame"].append(np.linalg.norm(_end_frame(res) - RL))
    for q, e in errs.items():
        assert order(Ns, e) == pytest.approx(2.0, abs=ORDER_TOL), (q, e)
    assert errs["moment"][-1] < 1e-4 < 0.3 < np.linalg.norm(res.reactions["start"].moment + M)


def _torque_characteristic(M: float, B: float, C: float, L: float) -> float:
    """Straight cantilever along e₁ under the semi-tangential torque M e₁, twisted by
    a = ML/C (ψ₀ = a e₁), no force.  Linearised with θ = t − e₁ as a complex number in
    (e₂, e₃) (e₁× is i): the moment is constant, B iθ' + Mθ = μ, θ(0) = 0, so
    θ(L) = (μ/M)(1 − e^{iβ}), β = ML/B.  At the end μ is the lateral part of
    J_r(ψ)⁻¹M = (M/a)(ψ₀ + δψ − J_r(ψ₀)⁻¹δψ), i.e. μ = (M/a)[1 − (a/2)cot(a/2) − ia/2] δψ,
    and θ(L) = −(J_l(ψ₀)δψ)·i = −(e^{ia} − 1)δψ/a.  A lateral mode needs
    f = 1 + (1 − e^{iβ})[e^{−ia/2}/(2i sin(a/2)) − a/(4i sin²(a/2))] = 0; f e^{−iβ/2} is
    real (the load is conservative), returned.  B = C gives f = a e^{ia/2}/(2 sin(a/2)) ≠ 0:
    no buckling, as the unique helix of the test above says."""
    a, b = M * L / C, M * L / B
    s = math.sin(0.5 * a)
    f = 1 + (1 - np.exp(1j * b)) * (np.exp(-0.5j * a) / (2j * s) - a / (4j * s * s))
    return float((f * np.exp(-0.5j * b)).real)


def test_stability_sees_the_semi_tangential_load_stiffness():
    """The reduced Hessian includes the potential's second derivatives: the straight
    twisted cantilever (B = 1, C = 2) is stable 3 % below the critical torque of the
    characteristic equation above (M_cr ≈ 4.6622 B/L) and unstable 3 % above (the
    discrete critical torque at N = 40 is within 0.1 % of it)."""
    Mc = brentq(_torque_characteristic, 4.0, 5.0, args=(1.0, 2.0, 1.0))
    rod = R.Rod(length=1.0, bending=1.0, twisting=2.0)
    for factor, verdict in ((0.97, R.Verdict.STABLE), (1.03, R.Verdict.UNSTABLE)):
        res = _ramped([_semi_tangential(rod, (f * Mc, 0.0, 0.0)) for f in (0.3, 0.6, 0.85, factor)], 40)
        assert np.abs(res.positions[:, 1:]).max() < 1e-8  # it stays straight
        assert np.linalg.norm(_psi(res) - [factor * Mc / 2.0, 0, 0]) < 1e-6  # twist ML/C
        assert res.stability.verdict is verdict, (factor, res.stability)


def test_stability_sees_the_arm_load_stiffness():
    """A cantilever column compressed by a dead P applied through an arm a t_end fixed to
    its end: w'' = k²(w_P − w), w_P = w(L) + a w'(L) gives w = w_P(1 − cos kx) and the
    critical load cot(kL) = a k (a = 0: Euler's π²B/4L²).  At a = L/2, P_cr = 1.15966 B/L²:
    stable 3 % below, unstable 3 % above at N = 40."""
    a = 0.5
    x = brentq(lambda x: math.cos(x) - a * x * math.sin(x), 0.1, math.pi / 2)
    Pc = x * x
    rod = R.Rod(length=1.0, bending=1.0, twisting=1.0)
    straight = lambda s: np.column_stack([s, 0 * s, 0 * s])  # noqa: E731
    for factor, verdict in ((0.97, R.Verdict.STABLE), (1.03, R.Verdict.UNSTABLE)):
        scene = R.Scene(rod, R.Clamp(), R.Free(force=(-factor * Pc, 0, 0), arm=(a, 0, 0)))
        res = R.solve(scene, 40, initial=straight)
        assert res.success, res.message
        assert res.stability.verdict is verdict, (factor, res.stability)


def _spring_scene(F: float, L: float = 4 * math.pi) -> R.Scene:
    """Love's spring as helical_spring poses it: the natural helix r = p = 1 about z,
    clamped with its Frenet frame at (r, 0, 0), pulled by F e_z at the axis through the
    arm r N(L) = (0, r, 0) in the end frame (d2 = N)."""
    nh = natural_helix(1.0, 1.0, L)
    k2, k3, tw = nh.natural
    F0 = nh.frames([0.0])[0]
    rod = R.Rod(length=L, bending=1.0, twisting=1.0, natural_curvature=(k2, k3), natural_twist=tw)
    start = R.Clamp(position=tuple(nh.shape([0.0])[0]), tangent=tuple(F0[:, 0]), normal=tuple(F0[:, 1]))
    return R.Scene(rod, start, R.Free(force=(0.0, 0.0, F), arm=(0.0, 1.0, 0.0)))


def _load_point(res) -> np.ndarray:
    return res.positions[-1] + _end_frame(res) @ np.array([0.0, 1.0, 0.0])


def test_helical_spring_small_load_stiffness_is_loves(order):
    """The axial compliance (z(F) − z(−F))/2F of the load point (central, so the F² term
    cancels; F = 1e-3 B/L² leaves a relative F² ≈ 1e-6) tends to Love's
    r²L(cos²α/C + sin²α/B) at second order."""
    L, F = 4 * math.pi, 1e-3
    nh = natural_helix(1.0, 1.0, L)
    love, _ = love_spring_deflection(1.0, 1.0, nh.helix_angle, L, 1.0, 1.0)
    Ns = [32, 64, 128]
    errs = []
    for N in Ns:
        up, down = R.solve(_spring_scene(F), N), R.solve(_spring_scene(-F), N)
        assert up.success and down.success, (up.message, down.message)
        errs.append(abs((_load_point(up)[2] - _load_point(down)[2]) / (2 * F) - love) / love)
    assert order(Ns, errs) == pytest.approx(2.0, abs=ORDER_TOL), errs
    # a guard on the constant (e ≈ 60/N² over 1.98 turns, h = 0.1 at N = 128)
    assert errs[-1] < 5e-3


def test_helical_spring_large_load_follows_solve_bvp(order):
    """F = 0.2 B/L² stretches the spring (r = p = 1, L = 4π, 1.98 turns) by 2.34, more
    than its natural length along the axis (1.98): shape, energy, clamp reactions and the load point's
    axial deflection against helical_spring (solve_bvp, tol 1e-8), second order."""
    F = 0.2
    ref = helical_spring(F, 1.0, 1.0, 4 * math.pi, tol=1e-8)
    Ns = [32, 64, 128]
    errs = {"shape": [], "energy": [], "moment": [], "deflection": []}
    for N in Ns:
        res = R.solve(_spring_scene(F), N)
        assert res.success, res.message
        errs["shape"].append(np.max(np.linalg.norm(res.positions - ref.shape(res.arclengths), axis=1)))
        errs["energy"].append(abs(res.energy - ref.energy))
        errs["moment"].append(np.linalg.norm(res.reactions["start"].moment - ref.reactions["start"]["moment"]))
        errs["deflection"].append(abs(_load_point(res)[2] - ref.load_point[2]))
        assert np.linalg.norm(res.reactions["start"].force - ref.reactions["start"]["force"]) < 1e-9
    for q, e in errs.items():
        assert order(Ns, e) == pytest.approx(2.0, abs=ORDER_TOL), (q, e)
    assert ref.axial_deflection > 2.3


def test_lifted_rotation_vector_continues_past_pi():
    """Frames turning steadily about an axis by up to 1.5π: the lift gives 1.5π along the
    axis (continuous), where the principal logarithm jumps to −0.5π."""
    k = np.array([1.0, 2.0, 2.0]) / 3.0
    angles = np.linspace(0.0, 1.5 * math.pi, 50)
    F = Rotation.from_rotvec(np.outer(angles, k)).as_matrix()
    psi = lifted_rotation_vector(F[:, :, 0], F[:, :, 1])
    assert np.allclose(psi, 1.5 * math.pi * k, atol=1e-12)
    assert np.allclose(Rotation.from_matrix(F[-1]).as_rotvec(), -0.5 * math.pi * k, atol=1e-12)


def test_moment_at_or_past_two_pi_is_never_a_success():
    """|M|L/B = 2.2π: the helix would need |ψ| = 2.2π, beyond the potential's domain
    |ψ| < 2π; whatever IPOPT returns is not reported as an equilibrium."""
    k = np.array([0.3, 0.5, 0.8]) / np.linalg.norm([0.3, 0.5, 0.8])
    res = R.solve(_semi_tangential(R.Rod(length=1.0, bending=1.0, twisting=1.0), 2.2 * math.pi * k), 40)
    assert not res.success


@pytest.mark.parametrize("make, match", [
    (lambda: R.Free(moment=(0.0, 0.0, 1.0)), "moment_kind='semi-tangential'"),
    (lambda: R.Free(moment=1.0, moment_kind="semi-tangential"), "must be a vector"),
    (lambda: R.Free(moment=(0.0, 0.0, 1.0), moment_kind="dead"), "Free.moment_kind"),
    (lambda: R.Free(moment=(0.0, 1.0, 0.0, 1.0), moment_kind="semi-tangential"), "Free.moment"),
    (lambda: R.Free(arm=(1.0, math.nan, 0.0)), "Free.arm"),
])
def test_bad_end_loads_are_refused(make, match):
    with pytest.raises(ValueError, match=match):
        make()


@pytest.mark.parametrize("start, end, match", [
    (R.Pin(), R.Free(moment=(0, 0, 1.0), moment_kind="semi-tangential"), "needs Scene.start = Clamp"),
    (R.Clamp(torque=1.0), R.Free(moment=(0, 0, 1.0), moment_kind="semi-tangential"), "without torque"),
    (R.Free(arm=(1.0, 0, 0)), R.Clamp(), "at the end only"),
])
def test_end_loads_need_their_supports(start, end, match):
    scene = R.Scene(R.Rod(length=1.0, bending=1.0), start, end)
    with pytest.raises(ValueError, match=match):
        R.solve(scene, 20)


def test_scenes_without_end_loads_build_the_same_nlp():
    """No ghost frame, no end-load parameters: a 3D cantilever under a dead force has
    only the fixed parameter block and no end_rotation variable."""
    scene = R.Scene(R.Rod(length=1.0, bending=1.0, twisting=0.7), R.Clamp(), R.Free(force=(0.0, 0.3, 0.4)))
    st = structure_of(scene, 20)
    assert st.end_load == "" and st.model == "spatial"
    assert scene_parameters(scene, st).size == FIXED_SIZE
    res = R.solve(scene, 20)
    assert "end_rotation" not in res.solution.nlp.slices
    assert res.stats.variables == 3 * 20
