"""Stability of an equilibrium: the Hessian of the Lagrangian on the null space of the
active constraint Jacobian (second-order optimality conditions).

The reduced Hessian is taken against the discrete L² metric of the edge variables
(mass ``h = L/N`` per variable), so its eigenvalues approximate those of the continuum
second variation and do not drift with N.  For small NLPs it is formed densely on an
orthonormal null-space basis; for large ones the smallest eigenvalues come from sparse
shift-invert, each solve being one sparse LU of the (banded plus a few dense rows) KKT
matrix, so a verdict costs O(N).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

#: |λ_min| below this (nondimensional, B = L = 1) is reported as ``degenerate``
DEGENERATE_TOL = 1e-6
DENSE_LIMIT = 40


@dataclass(frozen=True)
class Stability:
    """Stability verdict of an equilibrium.

    Attributes
    ----------
    verdict : str
        ``"unknown (<status>)"`` if the solve did not converge; else ``"stable"`` (all reduced eigenvalues > tol), ``"unstable"`` (one < −tol) or
        ``"degenerate"`` (smallest within ±tol: a bifurcation, or a rigid-body mode).
    eigenvalues : (k,) array
        Smallest eigenvalues of the reduced Hessian, ascending, nondimensional
        (B = L = 1, per unit length of the L² metric).
    modes : (k, N+1, 3) array
        Node displacements of the corresponding modes (max norm 1), in units of L.
    vectors : (k, n) array
        The modes in NLP variables.
    method : str
        ``"dense"`` or ``"shift-invert"``.
    """

    verdict: str
    eigenvalues: np.ndarray
    modes: np.ndarray
    vectors: np.ndarray
    method: str

    @property
    def stable(self) -> bool:
        return self.verdict == "stable"

    @property
    def smallest(self) -> float:
        return float(self.eigenvalues[0])


def unavailable(status: str) -> Stability:
    """The verdict of a result that is not an equilibrium (the solve did not converge)."""
    return Stability(f"unknown ({status})", np.array([np.nan]), np.zeros((0, 0, 3)),
                     np.zeros((0, 0)), "none")


def _active_rows(nlp, x: np.ndarray, p: np.ndarray, J: sp.csr_matrix) -> sp.csr_matrix:
    """Rows of the active constraints: equalities, active inequalities, active bounds."""
    from .solve import _g_eval
    eq = np.isclose(nlp.lbg, nlp.ubg)
    active = eq.copy()
    if (~eq).any():
        g = _g_eval(nlp, x, p)
        active |= (np.abs(g - nlp.lbg) < 1e-8) | (np.abs(g - nlp.ubg) < 1e-8)
    rows = [J[np.flatnonzero(active)]]
    bnd = np.flatnonzero((np.abs(x - nlp.lbx) < 1e-8) | (np.abs(x - nlp.ubx) < 1e-8))
    if bnd.size:
        rows.append(sp.csr_matrix((np.ones(bnd.size), (np.arange(bnd.size), bnd)),
                                  shape=(bnd.size, len(x))))
    return sp.vstack(rows).tocsr()


def _modes(nlp, p, x, vecs: np.ndarray) -> np.ndarray:
    """Node displacements of variable-space directions (finite difference of positions)."""
    base = nlp.unpack(x, p).positions
    out = []
    scale = 1e-6
    for v in vecs:
        d = (nlp.unpack(x + scale * v, p).positions - base) / scale
        m = np.max(np.linalg.norm(d, axis=1))
        out.append(d / m if m > 0 else d)
    return np.array(out)


def analyse(nlp, x: np.ndarray, p: np.ndarray, lam_g: np.ndarray, k: int = 4,
            tol: float = DEGENERATE_TOL) -> Stability:
    """Stability of the KKT point ``x`` with multipliers ``lam_g`` (nondimensional).

    Parameters
    ----------
    nlp : RodNLP
    x, p, lam_g : arrays
        Primal point, parameters and constraint multipliers (CasADi convention
        ``L = f + lam_g·g``).
    k : int
        Number of eigenvalues to report.
    tol : float
        Degeneracy threshold on the smallest eigenvalue.
    """
    H, J = nlp.lagrangian_hessian()(x, p, lam_g)
    H = _to_scipy(H)
    H = 0.5 * (H + H.T)
    J = _to_scipy(J).tocsr()
    A = _active_rows(nlp, x, p, J)
    n = H.shape[0]
    h = 1.0 / nlp.st.N
    if n - A.shape[0] <= DENSE_LIMIT:
        Ad = A.toarray()
        Z = sla.null_space(Ad) if Ad.shape[0] else np.eye(n)
        if Z.shape[1] == 0:
            return Stability("stable", np.array([np.inf]), np.zeros((0, nlp.st.N + 1, 3)),
                             np.zeros((0, n)), "dense")
        w, V = np.linalg.eigh(Z.T @ (H @ Z) / h)
        kk = min(k, len(w))
        w, vecs, method = w[:kk], (Z @ V[:, :kk]).T, "dense"
    else:
        w, vecs = _shift_invert(H / h, A, k)
        method = "shift-invert"
    order = np.argsort(w)
    w, vecs = w[order], vecs[order]
    verdict = "unstable" if w[0] < -tol else "degenerate" if w[0] <= tol else "stable"
    return Stability(verdict, w, _modes(nlp, p, x, vecs), vecs, method)


def _shift_invert(H: sp.spmatrix, A: sp.spmatrix, k: int, sigma: float = -1.0):
    """Eigenvalues of H on null(A) nearest ``sigma`` by shift-invert on the KKT matrix.

    ``OPinv b`` is the primal part of ``[[H − σI, Aᵀ], [A, 0]]⁻¹ [b; 0]``, i.e.
    ``Z (Zᵀ(H − σI)Z)⁻¹ Zᵀ b`` for an orthonormal null-space basis ``Z``: symmetric, zero
    on range(Aᵀ), with eigenvalues ``1/(λ − σ)`` on null(A).  One sparse LU (banded plus a
    few dense rows, fill-reducing ordering) serves every iteration.
    """
    n, m = H.shape[0], A.shape[0]
    K = sp.bmat([[H - sigma * sp.eye(n), A.T], [A, None]], format="csc")
    lu = spla.splu(K)
    zeros = np.zeros(m)

    def opinv(b):
        return lu.solve(np.concatenate([b, zeros]))[:n]

    Oi = spla.LinearOperator((n, n), matvec=opinv, dtype=float)
    # ARPACK in shift-invert mode iterates with OPinv only; A is a placeholder
    v0 = opinv(np.random.default_rng(0).standard_normal(n))
    w, V = spla.eigsh(Oi, k=min(k, n - m - 1), sigma=sigma, OPinv=Oi, which="LM", v0=v0,
                      tol=1e-10)
    return w, V.T


def _to_scipy(M) -> sp.csc_matrix:
    """A CasADi DM (sparse) as a scipy CSC matrix."""
    sp_ = M.sparsity()
    colind, row = np.array(sp_.colind()), np.array(sp_.row())
    return sp.csc_matrix((np.array(M.nonzeros()), row, colind), shape=M.shape)
