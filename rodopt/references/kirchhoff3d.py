"""General three-dimensional Kirchhoff rod by collocation (``scipy.integrate.solve_bvp``).

Inextensible, unshearable rod with an anisotropic section and a natural (intrinsic)
shape. Material frame ``(t, d2, d3)``, right-handed, ``d3 = t x d2``; Darboux vector
``u = kappa2 d2 + kappa3 d3 + tau t`` with ``d_i' = u x d_i`` (so ``t' = kappa3 d2 -
kappa2 d3``); natural strains ``(kappa2^, kappa3^, tau^)`` (constants or functions of the
arc length). Principal bending stiffnesses ``B2`` (about ``d2``), ``B3`` (about ``d3``),
twist stiffness ``C``. Energy

    1/2 int B2 (kappa2 - kappa2^)^2 + B3 (kappa3 - kappa3^)^2 + C (tau - tau^)^2 ds
    - (work of the dead loads),

internal moment ``m = B2 (kappa2 - kappa2^) d2 + B3 (kappa3 - kappa3^) d3 + C (tau - tau^) t``,
balance ``n' + q = 0``, ``m' + t x n = 0`` (Antman, *Nonlinear Problems of Elasticity*,
ch. 8; Audoly & Pomeau 2010, ch. 3). ``n`` and ``m`` are the action of the material at
``s+`` on the material at ``s-``.

States (13, nondimensional: lengths / L, forces L^2 / B2, moments L / B2): the position
``x``, the frame as a quaternion ``q = (w, x, y, z)`` (columns of its rotation matrix
``t, d2, d3``), and the internal force and moment in *material* components
``N = R^T n``, ``K = R^T m``:

    x' = t,   q' = 1/2 q (x) (0, u),   u = (tau^ + K_1 / C, kappa2^ + K_2 / B2, kappa3^ + K_3 / B3),
    N' = -u x N - R^T q_load,          K' = -u x K - e_1 x N

(material components ordered ``(t, d2, d3)``). ``q' = 1/2 q (x) (0, u)`` keeps ``|q| = 1``
exactly; collocation keeps it to the tolerance, the frames are built from ``q / |q|``
and ``max ||q| - 1|`` is reported in ``diagnostics["quaternion_drift"]``.

Ends: the start ``s = 0`` is a :class:`SpatialClamp` (position and frame); the end
``s = L`` is a :class:`SpatialClamp`, a :class:`SpatialFreeEnd` (dead force, applied at a
point rigidly attached to the end section, no dead moment), or a :class:`SpatialGuidedEnd`
(the end slides along and turns about a fixed axis, its tangent held along it, under a
dead tension and a dead axial torque). A uniform dead load ``q`` per length acts along
the rod. :func:`solve_kirchhoff3d` returns a :class:`Rod3DSolution`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy.integrate import solve_bvp, solve_ivp

from ._results import (
    Array,
    SpatialSolution,
    arclengths,
    check_finite,
    check_positive,
    frozen,
    make_reactions,
)
from ._rotations import _perp_basis, _vec, quat_matrix, quat_of
from ._spatial_ends import _KIND, End3D, SpatialClamp, SpatialFreeEnd, SpatialGuidedEnd

__all__ = [
    "Rod3DSolution",
    "SpatialClamp",
    "SpatialFreeEnd",
    "SpatialGuidedEnd",
    "solve_kirchhoff3d",
]

SOURCE = ("Kirchhoff rod with anisotropic section and natural shape (Antman, Nonlinear Problems "
          "of Elasticity, ch. 8; Audoly & Pomeau 2010, ch. 3); scipy solve_bvp")

Strain = float | Callable[[Array], ArrayLike]


# --- the solution record ---------------------------------------------------------------

@dataclass(frozen=True, kw_only=True)
class Rod3DSolution(SpatialSolution):
    """An equilibrium of the anisotropic, naturally curved Kirchhoff rod.

    The fields of :class:`SpatialSolution` (``B`` is the bending stiffness when
    ``B2 == B3`` and nan otherwise: use ``B2``, ``B3``), with ``energy = bending_energy +
    twist_energy - load_work`` (elastic terms measured from the natural shape), and:

    Attributes
    ----------
    B2, B3 : float
        Principal bending stiffnesses about ``d2`` and ``d3`` [N m^2].
    load_work : float
        Work of the dead loads (see the end classes; ``int q . (x - x(0)) ds`` for ``q``) [J].
    supports : tuple of str
        ``("clamp", "clamp" | "free" | "guided")``.
    loads : mapping
        The dead loads: ``"distributed"`` (3,) [N/m] and, by end kind, ``"end_force"``,
        ``"end_arm"`` (free) or ``"tension"``, ``"torque"``, ``"axis"``, ``"end_rotation"``
        (guided: ``phi`` [rad]).
    diagnostics : mapping
        Solver statistics (mesh size, residual, quaternion drift, ...).

    ``twist_angle`` is ``int tau ds`` (rotation of the frame against the Bishop frame).
    """

    B2: float
    B3: float
    load_work: float
    supports: tuple[str, str]
    loads: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({}))
    diagnostics: Mapping[str, float] = field(default_factory=lambda: MappingProxyType({}))
    _strains: Callable[[Array], Array] = field(repr=False, compare=False)
    _natural: Callable[[Array], Array] = field(repr=False, compare=False)
    _force: Callable[[Array], Array] = field(repr=False, compare=False)
    _moment: Callable[[Array], Array] = field(repr=False, compare=False)

    def tangent(self, s: ArrayLike) -> Array:
        """Unit tangent ``t(s)``, shape (len(s), 3)."""
        return self.frames(s)[:, :, 0]

    def strains(self, s: ArrayLike) -> Array:
        """``(kappa2, kappa3, tau)`` [1/m], shape (len(s), 3)."""
        return self._strains(arclengths(s, self.L))

    def natural_strains(self, s: ArrayLike) -> Array:
        """Natural ``(kappa2^, kappa3^, tau^)`` [1/m], shape (len(s), 3)."""
        return self._natural(arclengths(s, self.L))

    def internal_force(self, s: ArrayLike) -> Array:
        """Internal force ``n(s)`` [N] (world components), shape (len(s), 3)."""
        return self._force(arclengths(s, self.L))

    def internal_moment(self, s: ArrayLike) -> Array:
        """Internal moment ``m(s)`` [N m] (world components), shape (len(s), 3)."""
        return self._moment(arclengths(s, self.L))


def rod_fields(sol: Rod3DSolution) -> dict:
    """The :class:`Rod3DSolution` fields of ``sol``, to build a family's subclass from it."""
    from dataclasses import fields

    return {f.name: getattr(sol, f.name) for f in fields(Rod3DSolution)}


def clamp_record(position: ArrayLike, frame: ArrayLike) -> Mapping[str, Array]:
    """``{"position", "tangent", "d2"}`` of a clamp (the ``clamps`` entries of SpatialSolution)."""
    F = np.asarray(frame)
    return MappingProxyType({"position": frozen(position), "tangent": frozen(F[:, 0]),
                             "d2": frozen(F[:, 1])})


def _strain_function(name: str, v: Strain, L: float) -> Callable[[Array], Array]:
    """A vectorised natural strain ``s -> (n,)`` from a constant or a callable of ``s``."""
    if callable(v):
        def f(s: Array) -> Array:
            try:
                out = np.broadcast_to(np.asarray(v(s), dtype=float), np.shape(s))
            except (TypeError, ValueError) as exc:
                raise ValueError(f"{name}(s) must return a float array of the shape of s: {exc}") from None
            if not np.all(np.isfinite(out)):
                raise ValueError(f"{name}(s) must return finite values")
            return np.array(out)
        f(np.linspace(0.0, L, 5))  # fail early on a non-vectorised or non-finite callable
        return f
    c = check_finite(name, v)
    return lambda s: np.full(np.shape(s), c)


# --- the boundary-value problem --------------------------------------------------------

class _Problem:
    """Nondimensional problem: ``s / L``, ``x / L``, ``n L^2 / B2``, ``m L / B2``."""

    def __init__(self, L, B2, B3, C, natural, start, end, q):
        self.L, self.B2, self.B3, self.C = L, B2, B3, C
        self.natural = natural
        self.start, self.end = start, end
        self.fs, self.ms = B2 / L**2, B2 / L  # force and moment scales
        self.comp = np.array([B2 / C, 1.0, B2 / B3])[:, None]
        self.q = np.asarray(q, dtype=float)
        self.scale = 1.0  # load factor of the continuation
        self.x0 = start.position / L
        self.q0 = quat_of(start.frame[None])[:, 0]
        if isinstance(end, SpatialClamp):
            self.x1 = end.position / L
            self.q1 = quat_of(end.frame[None])[:, 0]
        elif isinstance(end, SpatialGuidedEnd):
            self.p1, self.p2 = _perp_basis(end.axis)

    def nat(self, sh: Array) -> Array:
        """Natural strains (tau^, kappa2^, kappa3^) L at s / L = sh, shape (3, m)."""
        s = sh * self.L
        k2, k3, tw = (f(s) for f in self.natural)
        return np.vstack([tw, k2, k3]) * self.L

    def rhs(self, sh: Array, y: Array) -> Array:
        R = quat_matrix(y[3:7])
        N, K = y[7:10], y[10:13]
        u = self.nat(sh) + self.comp * K
        w, v = y[3], y[4:7]
        dq = 0.5 * np.vstack([-np.sum(v * u, axis=0), w * u + np.cross(v, u, axis=0)])
        dN = -np.cross(u, N, axis=0)
        if np.any(self.q):
            qh = self.q * self.scale * self.L**3 / self.B2
            dN = dN - np.einsum("mji,j->im", R, qh)
        dK = -np.cross(u, K, axis=0) + np.vstack([np.zeros_like(N[0]), N[2], -N[1]])
        return np.vstack([R[:, :, 0].T, dq, dN, dK])

    def bc(self, ya: Array, yb: Array) -> Array:
        start = np.concatenate([ya[:3] - self.x0, ya[3:7] - self.q0])
        end = self.end
        if isinstance(end, SpatialClamp):
            w1, v1 = self.q1[0], -self.q1[1:]  # conj(q1) (x) q(L): vector part 0 at the clamp
            w2, v2 = yb[3], yb[4:7]
            rel = w1 * v2 + w2 * v1 + np.cross(v1, v2)
            return np.concatenate([start, yb[:3] - self.x1, rel])
        R = quat_matrix(yb[3:7, None])[0]
        if isinstance(end, SpatialFreeEnd):
            Fm = R.T @ (end.force * self.scale / self.fs)
            arm = end.arm / self.L
            return np.concatenate([start, yb[7:10] - Fm, yb[10:13] - np.cross(arm, Fm)])
        a = end.axis
        d = yb[:3] - end.point / self.L
        n, m = R @ yb[7:10], R @ yb[10:13]
        return np.concatenate([start, [d @ self.p1, d @ self.p2, R[:, 0] @ self.p1, R[:, 0] @ self.p2,
                                       n @ a - end.tension * self.scale / self.fs,
                                       m @ a - end.torque * self.scale / self.ms]])


def _natural_guess(prob: _Problem, sh: Array, straight: bool) -> Array:
    """States at ``sh``: the natural (unloaded) shape integrated from the start clamp, or
    a straight rod along the start tangent with the start frame; n = m = 0."""
    y = np.zeros((13, len(sh)))
    if straight:
        y[:3] = prob.x0[:, None] + np.outer(prob.start.frame[:, 0], sh)
        y[3:7] = prob.q0[:, None]
        return y

    def f(s, z):
        u = prob.nat(np.array([s]))[:, 0]
        R = quat_matrix(z[3:7, None])[0]
        w, v = z[3], z[4:7]
        return np.concatenate([R[:, 0], [-0.5 * v @ u], 0.5 * (w * u + np.cross(v, u))])

    out = solve_ivp(f, (0.0, 1.0), np.concatenate([prob.x0, prob.q0]), t_eval=sh,
                    rtol=1e-12, atol=1e-12, method="DOP853")
    y[:7] = out.y
    return y


def _object_guess(prob: _Problem, guess: Any, sh: Array) -> Array:
    s = sh * prob.L
    try:
        X = np.asarray(guess.shape(s), dtype=float)
        F = np.asarray(guess.frames(s), dtype=float)
    except AttributeError:
        raise ValueError("guess must be 'natural', 'straight' or an object with shape(s) and "
                         "frames(s) (e.g. a Rod3DSolution or SpatialSolution)") from None
    if X.shape != (len(s), 3) or F.shape != (len(s), 3, 3) or not (np.all(np.isfinite(X))
                                                                  and np.all(np.isfinite(F))):
        raise ValueError("guess.shape(s) / guess.frames(s) must be finite, shapes (n, 3) / (n, 3, 3)")
    y = np.zeros((13, len(s)))
    y[:3] = X.T / prob.L
    y[3:7] = quat_of(F)
    if np.dot(y[3:7, 0], prob.q0) < 0:
        y[3:7] *= -1
    if hasattr(guess, "internal_force") and hasattr(guess, "internal_moment"):
        for name, rows, sc in (("internal_force", slice(7, 10), prob.fs),
                               ("internal_moment", slice(10, 13), prob.ms)):
            w = np.asarray(getattr(guess, name)(s), dtype=float)
            y[rows] = np.einsum("mji,mj->im", F, w) / sc
        return y
    # Moments from the guess's strains (Darboux vector of its frames, R^T R'), lateral
    # forces from the moment balance K' + u x K = -e1 x N = (0, N_3, -N_2); a zero
    # n = m = 0 start with curved frames can leave the collocation Jacobian singular.
    R = quat_matrix(y[3:7])
    dR = np.gradient(R, sh, axis=0)
    W = np.einsum("mji,mjk->mik", R, dR)
    u = np.vstack([0.5 * (W[:, 2, 1] - W[:, 1, 2]), 0.5 * (W[:, 0, 2] - W[:, 2, 0]),
                   0.5 * (W[:, 1, 0] - W[:, 0, 1])])
    K = (u - prob.nat(sh)) / prob.comp
    r = np.gradient(K, sh, axis=1) + np.cross(u, K, axis=0)
    y[10:13], y[8], y[9] = K, -r[2], r[1]
    return y


def _cell_quadrature(mesh: Array, npts: int = 5) -> tuple[Array, Array]:
    g, wg = np.polynomial.legendre.leggauss(npts)
    h = np.diff(mesh)
    s = (mesh[:-1, None] + 0.5 * h[:, None] * (g + 1.0)).ravel()
    return s, (0.5 * h[:, None] * wg).ravel()


def _lift(angle: float, near: float) -> float:
    return angle + 2.0 * math.pi * round((near - angle) / (2.0 * math.pi))


def _build(prob: _Problem, res: Any, diagnostics: dict) -> Rod3DSolution:
    L, B2, B3, C = prob.L, prob.B2, prob.B3, prob.C
    comp = prob.comp

    def state(s: Array) -> Array:
        return res.sol(np.asarray(s, dtype=float) / L)

    def strains(s: Array) -> Array:
        y = state(s)
        u = prob.nat(np.asarray(s) / L) + comp * y[10:13]
        return (u[[1, 2, 0]] / L).T

    def natural(s: Array) -> Array:
        return (prob.nat(np.asarray(s) / L)[[1, 2, 0]] / L).T

    def frames(s: Array) -> Array:
        return quat_matrix(state(s)[3:7])

    def force(s: Array) -> Array:
        y = state(s)
        return np.einsum("mij,jm->mi", quat_matrix(y[3:7]), y[7:10]) * prob.fs

    def moment(s: Array) -> Array:
        y = state(s)
        return np.einsum("mij,jm->mi", quat_matrix(y[3:7]), y[10:13]) * prob.ms

    sq, wq = _cell_quadrature(res.x)
    yq = res.sol(sq)
    K = yq[10:13] * prob.ms
    bend = 0.5 * float(wq @ (K[1] ** 2 / B2 + K[2] ** 2 / B3)) * L
    twist = 0.5 * float(wq @ (K[0] ** 2 / C)) * L
    u = prob.nat(sq) + comp * yq[10:13]
    twist_angle = float(wq @ u[0])
    x0 = prob.start.position
    xq = yq[:3].T * L - x0
    qload = prob.q
    work = float(wq @ (xq @ qload)) * L
    ya, yb = res.sol(np.array([0.0, 1.0])).T
    tip = yb[:3] * L
    Rb = quat_matrix(yb[3:7, None])[0]
    na, nb = force(np.array([0.0, L]))
    ma, mb = moment(np.array([0.0, L]))
    supports = {"start": (-na, -ma)}
    clamps = {"start": clamp_record(x0, prob.start.frame)}
    loads: dict[str, Any] = {"distributed": frozen(qload)}
    end = prob.end
    if isinstance(end, SpatialClamp):
        supports["end"] = (nb, mb)
        clamps["end"] = clamp_record(tip, Rb)
    elif isinstance(end, SpatialFreeEnd):
        work += float(end.force @ (tip + Rb @ end.arm - x0))
        loads.update(end_force=end.force, end_arm=end.arm)
    else:
        a = end.axis
        d2r = end.d2_ref
        if d2r is None:
            d2r = prob.start.frame[:, 1] - (prob.start.frame[:, 1] @ a) * a
            if np.linalg.norm(d2r) < 1e-12:
                d2r = _perp_basis(a)[0]
            d2r = d2r / np.linalg.norm(d2r)
        phi = math.atan2(float(np.cross(d2r, Rb[:, 1]) @ a), float(d2r @ Rb[:, 1]))
        phi = _lift(phi, twist_angle)
        work += end.tension * float((tip - x0) @ a) + end.torque * phi
        supports["end"] = (nb - end.tension * a, mb - end.torque * a)
        loads.update(tension=end.tension, torque=end.torque, axis=end.axis, end_rotation=phi)
    drift = float(np.max(np.abs(np.linalg.norm(res.y[3:7], axis=0) - 1.0)))
    diagnostics = dict(diagnostics, quaternion_drift=drift)
    return Rod3DSolution(
        L=L, B=B2 if B2 == B3 else math.nan, C=C, B2=B2, B3=B3,
        energy=bend + twist - work, bending_energy=bend, twist_energy=twist, load_work=work,
        tip=frozen(tip), twist_angle=twist_angle, clamps=MappingProxyType(clamps),
        reactions=make_reactions(**supports), supports=("clamp", _KIND[type(end)]),
        loads=MappingProxyType(loads), source=SOURCE, method="solve_bvp",
        diagnostics=MappingProxyType(diagnostics),
        _position=lambda s: state(s)[:3].T * L, _frames=frames, _strains=strains,
        _natural=natural, _force=force, _moment=moment,
    )


def solve_kirchhoff3d(
    end: End3D,
    L: float = 1.0,
    B2: float = 1.0,
    B3: float = 1.0,
    C: float = 1.0,
    *,
    start: SpatialClamp | None = None,
    kappa2: Strain = 0.0,
    kappa3: Strain = 0.0,
    tau: Strain = 0.0,
    q: ArrayLike = (0.0, 0.0, 0.0),
    guess: Any = "natural",
    load_steps: int = 1,
    nodes: int = 101,
    tol: float = 1e-10,
    max_nodes: int = 200_000,
) -> Rod3DSolution:
    """Equilibrium of a Kirchhoff rod clamped at ``s = 0`` by collocation (solve_bvp).

    Parameters
    ----------
    end : SpatialClamp, SpatialFreeEnd or SpatialGuidedEnd
        Support or load at ``s = L``.
    L, B2, B3, C : float
        Length [m]; bending stiffnesses about ``d2`` and ``d3`` and twist stiffness [N m^2].
    start : SpatialClamp, optional
        The start clamp (default: origin, identity frame).
    kappa2, kappa3, tau : float or callable
        Natural strains [1/m], constants or vectorised functions of ``s`` in [0, L].
    q : array_like, shape (3,)
        Uniform dead load per length [N/m].
    guess : "natural", "straight" or solution-like
        Start of the iteration, which selects the branch: the natural (unloaded) shape
        integrated from the start clamp, the straight rod along the start tangent, or an
        object with ``shape(s)``, ``frames(s)`` and, if present, ``internal_force(s)``,
        ``internal_moment(s)`` (else the moments follow from the frames' strains and the
        lateral forces from the moment balance, the axial force being 0), sampled at the
        ``nodes`` initial nodes. Between two clamps a straight guess is singular (the rod
        is inextensible): pass a curved one.
    load_steps : int
        Continuation: the dead loads (end force, ``q``, tension, torque) are applied in
        ``load_steps`` equal increments, each solve starting from the previous one.
    nodes : int
        Initial mesh size.
    tol : float
        solve_bvp relative residual tolerance (and bc_tol); 1e-10 for references. Each
        step is solved at 1e-5 first, then refined at ``tol``.
    max_nodes : int
        Mesh size limit.

    Returns
    -------
    Rod3DSolution
        ``method = "solve_bvp"``; shapes, frames, strains, forces and moments use
        solve_bvp's C1 cubic interpolant; energies by 5-point Gauss per mesh cell.
        Reactions (force and moment exerted by each support on the rod, moment about
        the support point): the start clamp ``(-n(0), -m(0))``; an end clamp
        ``(n(L), m(L))``; a guided end ``(n(L) - T a, m(L) - M a)``; none for a free end.

    Raises
    ------
    ValueError
        On invalid input (the message names the field).
    RuntimeError
        If solve_bvp does not converge.
    """
    if not isinstance(end, (SpatialClamp, SpatialFreeEnd, SpatialGuidedEnd)):
        raise ValueError(f"end must be a SpatialClamp, SpatialFreeEnd or SpatialGuidedEnd, got {end!r}")
    start = SpatialClamp() if start is None else start
    if not isinstance(start, SpatialClamp):
        raise ValueError(f"start must be a SpatialClamp, got {start!r}")
    L, B2 = check_positive("L", L), check_positive("B2", B2)
    B3, C = check_positive("B3", B3), check_positive("C", C)
    natural = (_strain_function("kappa2", kappa2, L), _strain_function("kappa3", kappa3, L),
               _strain_function("tau", tau, L))
    q = _vec("q", q)
    tol = check_positive("tol", tol)
    for name, v, lo in (("load_steps", load_steps, 1), ("nodes", nodes, 5), ("max_nodes", max_nodes, 10)):
        if not isinstance(v, (int, np.integer)) or isinstance(v, bool) or v < lo:
            raise ValueError(f"{name} must be an integer >= {lo}, got {v!r}")
    if isinstance(end, SpatialClamp) and load_steps != 1:
        raise ValueError("load_steps must be 1 for a clamped end (no dead end load to ramp)")
    prob = _Problem(L, B2, B3, C, natural, start, end, q)
    sh = np.linspace(0.0, 1.0, int(nodes))
    if isinstance(guess, str):
        if guess not in ("natural", "straight"):
            raise ValueError(f"guess must be 'natural', 'straight' or a solution-like object, got {guess!r}")
        y0 = _natural_guess(prob, sh, guess == "straight")
    else:
        y0 = _object_guess(prob, guess, sh)
    x, y = sh, y0
    niter = 0
    for k in range(1, int(load_steps) + 1):
        prob.scale = k / load_steps
        res = solve_bvp(prob.rhs, prob.bc, x, y, tol=max(tol, 1e-5), max_nodes=max_nodes)
        if res.status == 0 and tol < 1e-5:
            res = solve_bvp(prob.rhs, prob.bc, res.x, res.y, tol=tol, bc_tol=tol, max_nodes=max_nodes)
        if res.status != 0:
            hint = (" (a straight guess between two clamps is singular, the rod being inextensible: "
                    "pass a curved guess)") if isinstance(end, SpatialClamp) and res.status == 2 else ""
            raise RuntimeError(f"solve_bvp did not converge at load step {k}/{load_steps} "
                               f"(status {res.status}): {res.message}{hint}")
        niter += res.niter
        x, y = res.x, res.y
    diag = {"nodes": float(len(res.x)), "max_rms_residual": float(np.max(res.rms_residuals)),
            "niter": float(niter), "load_steps": float(load_steps)}
    return _build(prob, res, diag)
