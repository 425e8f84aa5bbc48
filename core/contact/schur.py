"""Schur complement of a sparse SPD body stiffness onto its interface DOFs, by substructuring.

For 3-D bodies the natural-order LU of :mod:`.condensed` (interface last) fills the interface
rows of L across the whole interior: its cost grows like q · n. Here the interior is cut into
``parts`` slabs along the coordinate of largest extent; a slab's nodes adjacent to a later slab
form the separators, so the slabs' remaining interiors decouple. Each slab interior is
factorised (sparse, minimum-degree ordering) and condensed onto the outer DOFs it touches
(interface and separators, a few hundred); the assembled outer matrix (dense) is then
condensed onto the interface by a dense Cholesky of the separator block:

    S = K_qq − K_qI K_II⁻¹ K_Iq      (exact; the same S as the trailing LU block)

The pinned solves K_p⁻¹ f use one sparse factorisation of the whole body (minimum degree).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla


def _splu_spd(A: sp.spmatrix):
    return spla.splu(sp.csc_matrix(A), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                     options=dict(SymmetricMode=True))


def schur_complement(K: sp.csr_matrix, iface: np.ndarray, coord: np.ndarray,
                     parts: int | None = None) -> np.ndarray:
    """Dense S (q × q) of the SPD matrix K (n × n) onto the positions ``iface``.

    ``coord`` (n,) orders the interior into slabs (e.g. the DOFs' node coordinate along the
    body's longest extent); ``parts`` slabs (default: the count of least estimated flops,
    slab solves against the dense separator algebra).
    """
    K = sp.csr_matrix(K)
    n = K.shape[0]
    iface = np.asarray(iface, np.int64)
    is_if = np.zeros(n, bool)
    is_if[iface] = True
    interior = np.flatnonzero(~is_if)
    coo = K.tocoo()
    r, c = coo.row, coo.col
    rank = np.zeros(n, np.int64)
    if len(interior):
        rank[interior] = np.argsort(np.argsort(coord[interior], kind="stable"), kind="stable")

    def split(P):
        part = np.full(n, -1, np.int64)
        part[interior] = rank[interior] * P // max(len(interior), 1)
        # separators: interior DOFs coupled to an interior DOF of a later slab
        later = (part[r] >= 0) & (part[c] > part[r])
        sep = np.zeros(n, bool)
        sep[r[later]] = True
        return part, sep

    def cost(P, sep):
        # flops, roughly: slab solves (nnz(L) ~ 7 n^(4/3) for 3-D meshes, one solve per outer
        # DOF the slab touches) + the dense condensation of the separators
        s_, q_ = int(sep.sum()), len(iface)
        nk = max(len(interior) - s_, 1) / P
        return 4 * P * 7 * nk ** (4 / 3) * (q_ / P + 2 * s_ / P) + s_ ** 3 / 3 + q_ * s_ ** 2 + (q_ + s_) ** 2

    if parts is None:  # the slab count of least estimated cost
        best = None
        for P in (1, 2, 3, 4, 6, 8, 12, 16, 24, 32, 48, 64):
            if P > max(1, len(interior) // 200):
                break
            part, sep = split(P)
            c_ = cost(P, sep)
            if best is None or c_ < best[0]:
                best = (c_, P, part, sep)
        _, parts, part, sep = best
    else:
        part, sep = split(parts)
    outer = np.concatenate([iface, np.flatnonzero(sep)])          # interface first
    pos = np.full(n, -1, np.int64)
    pos[outer] = np.arange(len(outer))
    inner_part = np.where(sep | is_if, -1, part)
    Souter = K[outer][:, outer].toarray()
    for p in range(parts):
        I = np.flatnonzero(inner_part == p)
        if I.size == 0:
            continue
        KIo = K[I][:, outer]
        touch = np.unique(KIo.indices)
        if touch.size == 0:
            continue
        X = _splu_spd(K[I][:, I]).solve(KIo[:, touch].toarray())
        Souter[np.ix_(touch, touch)] -= KIo[:, touch].T @ X
    q = len(iface)
    if len(outer) == q:
        return 0.5 * (Souter + Souter.T)
    Sqq, Sqs, Sss = Souter[:q, :q], Souter[:q, q:], Souter[q:, q:]
    c = sla.cho_factor(Sss, lower=True, check_finite=False)
    S = Sqq - Sqs @ sla.cho_solve(c, Sqs.T, check_finite=False)
    return 0.5 * (S + S.T)


class SubstructuredBody:
    """A body's pinned factorisation and interface flexibility, by :func:`schur_complement`.

    Same members as :class:`.condensed._Body` that :class:`.condensed.Condensation` uses:
    ``dofs``, ``modes``, ``pins``, ``n_iface``, ``iface_dofs``, ``solve`` and ``flexibility``.
    """

    def __init__(self, Kb: sp.csr_matrix, dofs: np.ndarray, modes: np.ndarray, pins: np.ndarray,
                 iface_local: np.ndarray, coord: np.ndarray):
        self.dofs, self.modes, self.pins = dofs, modes, pins
        keep = np.ones(len(dofs), bool)
        keep[pins] = False
        self.keep = np.flatnonzero(keep)
        Kp = Kb[self.keep][:, self.keep]
        local = np.full(len(dofs), -1, np.int64)
        local[self.keep] = np.arange(len(self.keep))
        il = local[np.asarray(iface_local, np.int64)]
        il = il[il >= 0]
        self.n_iface = len(il)
        self.iface_dofs = dofs[self.keep[il]]
        self.lu = _splu_spd(Kp)
        d = np.abs(self.lu.U.diagonal())
        if d.size and d.min() <= 1e-12 * d.max():
            raise ValueError("singular body stiffness: a body is under-supported beyond its rigid modes")
        if self.n_iface:
            S = schur_complement(Kp, il, coord[self.keep])
            self._chol = sla.cho_factor(S, lower=True, check_finite=False)
        else:
            self._chol = None

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        """K_p⁻¹ rhs on the body (rhs and result over the body's DOFs; pins give 0)."""
        out = np.zeros(len(self.dofs))
        out[self.keep] = self.lu.solve(rhs[self.keep])
        return out

    def flexibility(self, Bi: sp.spmatrix) -> np.ndarray:
        """Bi S⁻¹ Biᵀ for the sparse interface columns Bi (rows × n_iface) of this body."""
        L = self._chol[0]
        inv, info = sla.lapack.dpotri(L, lower=1)
        if info:
            raise np.linalg.LinAlgError("interface Schur complement is not positive definite")
        inv = np.tril(inv) + np.tril(inv, -1).T
        Bi = sp.csr_matrix(Bi)
        return np.asarray(Bi @ np.asarray(Bi @ inv).T)          # Bi S⁻¹ Biᵀ, S⁻¹ symmetric
