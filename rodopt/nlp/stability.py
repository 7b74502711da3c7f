"""Stability of an equilibrium: the Hessian of the Lagrangian on the null space of the
active constraint Jacobian (second-order optimality conditions).

The per-edge unit-vector constraints are removed analytically: at a feasible point the
tangent space of ``|t| = 1`` (and of the frame ``|t| = |d| = 1, t·d = 0``) is spanned by
infinitesimal rotations, an orthonormal basis known in closed form per edge.  On that
basis the Hessian stays banded and only a few dense constraint rows remain (end
positions, total length, gauge), so

* the verdict is an exact inertia count (Sylvester/Haynsworth): the number of negative
  reduced eigenvalues is ``neg(H₁ − σI) + neg(−A₁(H₁ − σI)⁻¹A₁ᵀ) − m₁``, with one sparse
  symmetric-mode LU of the banded ``H₁`` — O(N);
* the eigenvalues nearest zero come from shift-invert on the KKT matrix of ``H₁``.

The reduced Hessian is taken against the discrete L² metric of the edge variables (mass
``h = L/N`` per variable), so its eigenvalues approximate those of the continuum second
variation and do not drift with N.  Small problems are solved densely.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from rodopt.discrete.geometry import perpendicular
from rodopt.result import Stability, Verdict

#: |λ| below this (nondimensional, B = L = 1) counts as zero: ``degenerate``
DEGENERATE_TOL = 1e-6
#: reduced problems up to this size are solved densely
DENSE_LIMIT = 60
#: more remaining constraint rows than this: no Schur complement, eigenvalues only
SCHUR_LIMIT = 64
#: the largest active-row matrix (rows × variables) reduced to independent rows densely
QR_LIMIT = 4_000_000


def _local_basis(nlp, x: np.ndarray) -> sp.csr_matrix:
    """Orthonormal basis (n × n₁) of the tangent space of the per-edge unit constraints.

    Framed edge (t, d): the rotations about t, d, d3 = t × d give (0, d3), (−d3, 0),
    (d, −t)/√2.  Tangent-only edge: two unit vectors perpendicular to t.  Every other
    variable: itself.
    """
    sl, n = nlp.slices, nlp.n_var
    rows, cols, vals = [], [], []
    col = 0
    covered = np.zeros(n, dtype=bool)

    def put(r, c, v):
        rows.extend(r)
        cols.extend(c)
        vals.extend(v)

    if "tangent" in sl:
        it = np.arange(sl["tangent"].start, sl["tangent"].stop).reshape(-1, 3)
        T = x[sl["tangent"]].reshape(-1, 3)
        T = T / np.linalg.norm(T, axis=1)[:, None]
        covered[it.reshape(-1)] = True
        if "director" in sl:
            idd = np.arange(sl["director"].start, sl["director"].stop).reshape(-1, 3)
            D = x[sl["director"]].reshape(-1, 3)
            D = D - np.sum(D * T, axis=1)[:, None] * T
            D /= np.linalg.norm(D, axis=1)[:, None]
            D3 = np.cross(T, D)
            covered[idd.reshape(-1)] = True
            for e in range(len(T)):
                put(idd[e], [col] * 3, D3[e])                       # twist
                put(it[e], [col + 1] * 3, -D3[e])                   # bend about d
                put(it[e], [col + 2] * 3, D[e] / np.sqrt(2.0))      # bend about d3
                put(idd[e], [col + 2] * 3, -T[e] / np.sqrt(2.0))
                col += 3
        else:
            U = perpendicular(T)
            W = np.cross(T, U)
            for e in range(len(T)):
                put(it[e], [col] * 3, U[e])
                put(it[e], [col + 1] * 3, W[e])
                col += 2
    for i in np.flatnonzero(~covered):
        put([i], [col], [1.0])
        col += 1
    return sp.csr_matrix((vals, (rows, cols)), shape=(n, col))


#: an inequality within this of its bound is active (nondimensional, units of L)
ACTIVE_TOL = 1e-8
#: an active inequality whose multiplier is below this fraction of the largest is weakly
#: active: zero force at zero gap, where the verdict may depend on the side
WEAK_FRACTION = 1e-6


def _active_rows(nlp, x: np.ndarray, p: np.ndarray, J: sp.csr_matrix, lam_g: np.ndarray,
                 weak: bool) -> tuple[sp.csr_matrix, int]:
    """Rows of the active constraints other than the unit-vector ones: equalities,
    strongly active inequalities (and the weakly active ones if ``weak``) and active
    bounds; and how many inequalities are weakly active."""
    eq = np.isclose(nlp.lbg, nlp.ubg)
    active = eq.copy()
    n_weak = 0
    if (~eq).any():
        g = nlp.constraint_values(x, p)
        near = ~eq & ((np.abs(g - nlp.lbg) < ACTIVE_TOL) | (np.abs(g - nlp.ubg) < ACTIVE_TOL))
        lam = np.abs(lam_g)
        scale = float(np.max(lam[near], initial=0.0))
        weakly = near & (lam <= WEAK_FRACTION * scale + 1e-14)
        n_weak = int(weakly.sum())
        active |= near & ~weakly
        if weak:
            active |= weakly
    active[nlp.unit_rows] = False
    rows = [J[np.flatnonzero(active)]]
    bnd = np.flatnonzero((np.abs(x - nlp.lbx) < 1e-8) | (np.abs(x - nlp.ubx) < 1e-8))
    if bnd.size:
        rows.append(sp.csr_matrix((np.ones(bnd.size), (np.arange(bnd.size), bnd)),
                                  shape=(bnd.size, len(x))))
    return sp.vstack(rows).tocsr(), n_weak


def _modes(nlp, p, x, vecs: np.ndarray) -> np.ndarray:
    """Node displacements of variable-space directions (finite difference of positions)."""
    base = nlp.unpack(x, p).positions
    out = []
    for v in vecs:
        d = (nlp.unpack(x + 1e-6 * v, p).positions - base) / 1e-6
        m = np.max(np.linalg.norm(d, axis=1))
        out.append(d / m if m > 0 else d)
    return np.array(out)


def _inertia_negative(H1: sp.spmatrix, A1: sp.spmatrix, shift: float):
    """Number of eigenvalues below ``shift`` of H1 on null(A1), or None if unavailable."""
    n, m = H1.shape[0], A1.shape[0]
    if m > SCHUR_LIMIT:
        return None
    M = (H1 - shift * sp.eye(n)).tocsc()
    try:
        lu = spla.splu(M, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                       options=dict(SymmetricMode=True))
    except RuntimeError:  # exactly singular at this shift
        return None
    if not np.array_equal(lu.perm_r, lu.perm_c):
        return None  # off-diagonal pivoting: U is not D·Lᵀ, no inertia from it
    neg = int(np.sum(lu.U.diagonal() < 0))
    if m:
        Ad = A1.toarray()
        S = Ad @ lu.solve(Ad.T)
        neg += int(np.sum(np.linalg.eigvalsh(-0.5 * (S + S.T)) < 0)) - np.linalg.matrix_rank(Ad)
    return neg


def analyse(nlp, x: np.ndarray, p: np.ndarray, lam_g: np.ndarray, k: int = 4,
            tol: float = DEGENERATE_TOL) -> Stability:
    """Stability of the KKT point ``x`` with multipliers ``lam_g`` (nondimensional).

    Parameters
    ----------
    nlp : RodNLP or rodopt.nlp.compiled.CompiledNLP
    x, p, lam_g : arrays
        Primal point, parameters and constraint multipliers (CasADi convention
        ``L = f + lam_g·g``).
    k : int
        Number of eigenvalues to report.
    tol : float
        Degeneracy threshold.
    """
    H, J = nlp.lagrangian_hessian()(x, p, lam_g)
    H = to_scipy(H)
    J = to_scipy(J).tocsr()
    Z = _local_basis(nlp, x)
    h = 1.0 / nlp.st.N
    H1 = (Z.T @ (0.5 * (H + H.T)) @ Z).tocsc() / h
    A, n_weak = _active_rows(nlp, x, p, J, lam_g, weak=False)
    free = _verdict(nlp, x, p, H1, (A @ Z).tocsr(), Z, k, tol)
    if not n_weak:
        return free
    # weakly active contacts (zero force at zero gap): the second-order conditions on
    # both sides — moving off (dropped) and staying on (held) — must agree
    A, _ = _active_rows(nlp, x, p, J, lam_g, weak=True)
    held = _verdict(nlp, x, p, H1, (A @ Z).tocsr(), Z, k, tol)
    if held.verdict is free.verdict:
        return free
    return replace(free, verdict=Verdict.UNKNOWN,
                   reason=f"not decided: {n_weak} weakly active contact(s) (zero force at zero gap) — "
                          f"{free.verdict} if they may open, {held.verdict} if they stay closed")


def _verdict(nlp, x, p, H1, A1, Z, k: int, tol: float) -> Stability:
    """The verdict and eigenvalues of the reduced Hessian ``H1`` on null(``A1``)."""
    n1, m1 = H1.shape[0], A1.shape[0]
    if n1 - m1 <= DENSE_LIMIT:
        Ad = A1.toarray()
        Zr = sla.null_space(Ad) if m1 else np.eye(n1)
        if Zr.shape[1] == 0:
            # the constraints leave no direction to move: an isolated feasible point is a
            # strict local minimum
            return Stability(Verdict.STABLE, np.zeros(0), 0, np.zeros((0, nlp.st.N + 1, 3)),
                             np.zeros((0, nlp.n_var)), "dense",
                             reason="no free direction: the constraints fix the configuration")
        w, V = np.linalg.eigh(Zr.T @ (H1 @ Zr))
        neg = int(np.sum(w < -tol))
        kk = min(k, len(w))
        w, V1, method = w[:kk], (Zr @ V[:, :kk]), "dense"
    else:
        # redundant active rows (a pin or clamp on an obstacle's surface holds the node the
        # contact row holds) make the KKT matrix singular: keep independent ones
        A1 = _independent_rows(A1)
        neg = _inertia_negative(H1, A1, -tol)
        try:
            w, V1 = _shift_invert(H1, A1, k)
            method = "shift-invert" if neg is None else "inertia+shift-invert"
            if neg is None:
                neg = -1
            elif neg > 0 and np.sum(w < -tol) < min(neg, k):
                # negative eigenvalues far from zero: shift below all of them (found by the
                # inertia count) and take the eigenvalues nearest that shift
                low = -1.0
                while (_inertia_negative(H1, A1, low) or 0) > 0 and low > -1e12:
                    low *= 10.0
                w, V1 = _shift_invert(H1, A1, k, sigma=low)
        except RuntimeError as exc:  # a singular KKT matrix (too large to reduce densely), or ARPACK
            return Stability(Verdict.UNKNOWN, np.zeros(0), -1, np.zeros((0, nlp.st.N + 1, 3)),
                             np.zeros((0, nlp.n_var)), "shift-invert",
                             reason=f"not decided: the shift-invert eigensolve failed ({exc}); the active "
                                    "constraints may be redundant")
    order = np.argsort(w)
    w, V1 = w[order], V1[:, order]
    vecs = (Z @ V1).T
    if neg > 0 or (neg < 0 and w[0] < -tol):
        verdict = Verdict.UNSTABLE
    elif w[0] <= tol:
        verdict = Verdict.DEGENERATE
    else:
        verdict = Verdict.STABLE
    return Stability(verdict, w, neg, _modes(nlp, p, x, vecs), vecs, method)


def _independent_rows(A: sp.spmatrix) -> sp.spmatrix:
    """The rows of ``A`` less those linearly dependent on the others (a rank-revealing
    QR of ``Aᵀ`` with the rows scaled to unit length, dense: only up to ``QR_LIMIT``
    entries, else ``A`` as it is)."""
    m, n = A.shape
    if m == 0 or m * n > QR_LIMIT:
        return A
    Ad = A.toarray()
    norms = np.linalg.norm(Ad, axis=1)
    Ad = Ad / np.where(norms > 0.0, norms, 1.0)[:, None]  # the rank of the rows, not of their scales
    R, piv = sla.qr(Ad.T, mode="r", pivoting=True)
    d = np.abs(np.diag(R))
    rank = int(np.sum(d > 1e-10 * max(float(d[0]), 1e-300)))
    if rank == m:
        return A
    return A[np.sort(piv[:rank])]


def _shift_invert(H: sp.spmatrix, A: sp.spmatrix, k: int, sigma: float = -1e-3):
    """The ``k`` eigenvalues of H on null(A) nearest ``sigma`` (both sides).

    ``OPinv b`` is the primal part of ``[[H − σI, Aᵀ], [A, 0]]⁻¹ [b; 0]``, i.e.
    ``Z (Zᵀ(H − σI)Z)⁻¹ Zᵀ b`` for an orthonormal null-space basis ``Z``: symmetric, zero
    on range(Aᵀ), with eigenvalues ``1/(λ − σ)`` on null(A); its largest in magnitude
    are the eigenvalues nearest σ.  One sparse LU serves every iteration.
    """
    n, m = H.shape[0], A.shape[0]
    K = sp.bmat([[H - sigma * sp.eye(n), A.T], [A, None]], format="csc")
    lu = spla.splu(K)
    zeros = np.zeros(m)

    def opinv(b):
        return lu.solve(np.concatenate([b, zeros]))[:n]

    Oi = spla.LinearOperator((n, n), matvec=opinv, dtype=float)
    v0 = opinv(np.random.default_rng(0).standard_normal(n))
    nu, V = spla.eigsh(Oi, k=min(k, n - m - 1), which="LM", v0=v0, tol=1e-12)
    return sigma + 1.0 / nu, V


def to_scipy(M) -> sp.csc_matrix:
    """A CasADi DM (sparse) as a scipy CSC matrix."""
    spy = M.sparsity()
    return sp.csc_matrix((np.array(M.nonzeros()), np.array(spy.row()), np.array(spy.colind())),
                         shape=M.shape)


def kkt_multipliers(nlp, x: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, float]:
    """The multipliers ``λ`` that make ``x`` stationary, ``∇f + Jᵀλ = 0``, by least
    squares (``J Jᵀ λ = −J ∇f``; J has full row rank by LICQ), and the relative residual
    ``‖∇f + Jᵀλ‖∞ / max(‖∇f‖∞, 1e-300)``: small exactly when ``x`` is a KKT point."""
    zero = np.zeros(nlp.n_con)
    grad = nlp.post_values(x, p, zero).dLdx  # ∇ₓL at λ = 0 is ∇f
    _, J = nlp.lagrangian_hessian()(x, p, zero)
    J = to_scipy(J).tocsr()
    lam = spla.spsolve((J @ J.T).tocsc(), -(J @ grad)) if nlp.n_con else zero
    lam = np.atleast_1d(lam)
    res = float(np.max(np.abs(grad + J.T @ lam), initial=0.0))
    return lam, res / max(float(np.max(np.abs(grad), initial=0.0)), 1e-300)
