"""Schur complement of a sparse SPD body stiffness onto its interface DOFs, by nested dissection
along one coordinate.

The natural-order LU of :mod:`.condensed` (interface last) keeps every interface DOF alive
while it eliminates the interior, so its cost grows like n · (b + q)² (n DOFs, band b, q
interface DOFs) — seconds for a refined 2-D mesh, hours in 3-D. Here the DOFs are sorted by a
coordinate along the body's longest extent and cut into leaves of a few bands each; a leaf
keeps *alive* its interface DOFs and the DOFs coupled to another leaf, and eliminates the rest
(dense Cholesky). Neighbouring ranges are then merged pairwise, up a binary tree: the merged
matrix is the two children's Schur complements plus the stiffness coupling their alive DOFs,
and a DOF that no longer couples outside the merged range is eliminated. At the root only the
interface DOFs are alive:

    S = K_qq − K_qI K_II⁻¹ K_Iq      (exact; the same S as the trailing LU block)

Each merge only carries the interface DOFs of its own range, so the cost is ≈ 2 q² s (s the
DOFs of a cross-section) instead of n q², all in dense BLAS-3 blocks. The pinned solves
K_p⁻¹ f use one sparse factorisation of the whole body (minimum degree).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla


def _splu_spd(A: sp.spmatrix):
    return spla.splu(sp.csc_matrix(A), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                     options=dict(SymmetricMode=True))


DENSE_LEAF = 1500
"""Largest leaf interior (DOFs) eliminated densely; larger ones (3-D slabs) by sparse LU."""


MIRROR_BLOCK = 256
"""Rows per block of :func:`_mirror_lower` (a block's transpose stays in cache)."""


def _mirror_lower(S: np.ndarray) -> np.ndarray:
    """S with its strict upper triangle overwritten by the lower one's transpose, in place, by
    blocks of rows: the values of ``np.tril(S) + np.tril(S, -1).T`` without its three q × q
    temporaries (≈ 10 % of a 3-D condensation at 54 702 unknowns went to those)."""
    n = S.shape[0]
    for a in range(0, n, MIRROR_BLOCK):
        b = min(a + MIRROR_BLOCK, n)
        D = S[a:b, a:b]
        iu = np.triu_indices(b - a, 1)
        D[iu] = D.T[iu]
        S[a:b, b:] = S[b:, a:b].T
    return S


def _eliminate(M: np.ndarray, keep: np.ndarray, elim: np.ndarray) -> np.ndarray:
    """M_kk − M_ke M_ee⁻¹ M_ek (dense, M SPD)."""
    if not elim.size:
        return M if len(keep) == len(M) else M[np.ix_(keep, keep)]
    try:
        L = sla.cholesky(M[np.ix_(elim, elim)], lower=True, check_finite=False, overwrite_a=True)
    except np.linalg.LinAlgError:
        raise ValueError("singular body stiffness: a body is under-supported beyond its rigid modes") from None
    Y = sla.solve_triangular(L, M[np.ix_(elim, keep)], lower=True, check_finite=False, overwrite_b=True)
    S = M[np.ix_(keep, keep)]
    # S − Yᵀ Y (= M_ke M_ee⁻¹ M_ek): one rank-e update of the lower triangle, mirrored
    S = sla.blas.dsyrk(-1.0, Y, beta=1.0, c=S, trans=1, lower=1, overwrite_c=1)
    return _mirror_lower(S)


def schur_complement(K: sp.csr_matrix, iface: np.ndarray, coord: np.ndarray,
                     leaf_dofs: int | None = None) -> np.ndarray:
    """Dense S (q × q) of the SPD matrix K (n × n) onto the positions ``iface`` (in that order).

    ``coord`` (n,) orders the DOFs (e.g. their node coordinate along the body's longest
    extent); ``leaf_dofs`` DOFs per leaf (default: three times the median reach of a DOF's
    couplings in that order, at least 192). Any order and leaf size give the same S; they
    only decide the cost.
    """
    n = K.shape[0]
    order = np.argsort(coord, kind="stable")          # work in this order: ranks 0..n-1
    rank = np.empty(n, np.int64)
    rank[order] = np.arange(n)
    Kr = sp.csr_matrix(K)[order][:, order].tocsr()
    Kr.sum_duplicates()
    is_if = np.zeros(n, bool)
    is_if[rank[np.asarray(iface, np.int64)]] = True
    row = np.repeat(np.arange(n), np.diff(Kr.indptr))
    col = Kr.indices
    if leaf_dofs is None:
        reach = np.zeros(n, np.int64)
        np.maximum.at(reach, row, col - row)
        leaf_dofs = max(192, 3 * int(np.median(reach[reach > 0]))) if (reach > 0).any() else 192
    P = max(1, n // int(leaf_dofs))
    bounds = np.arange(P + 1) * n // P                # leaf p: ranks bounds[p]..bounds[p+1]-1
    leaf = np.repeat(np.arange(P), np.diff(bounds))
    lo, hi = leaf.copy(), leaf.copy()                 # the leaves each DOF couples to
    np.minimum.at(lo, row, leaf[col])
    np.maximum.at(hi, row, leaf[col])
    where = np.empty(n, np.int64)                     # scratch: position of a DOF in its alive set

    def alive(dofs, first, last):                     # what couples outside leaves first..last-1
        return is_if[dofs] | (lo[dofs] < first) | (hi[dofs] >= last)

    def reduce(dofs, M, first, last):
        keep = alive(dofs, first, last)
        return dofs[keep], _eliminate(M, np.flatnonzero(keep), np.flatnonzero(~keep))

    nodes = []
    for p in range(P):
        a, b = bounds[p], bounds[p + 1]
        D = np.arange(a, b)
        keep = alive(D, p, p + 1)
        A, I = np.flatnonzero(keep), np.flatnonzero(~keep)
        if len(I) <= DENSE_LEAF:
            S = _eliminate(Kr[a:b, a:b].toarray(), A, I)
        else:  # a large leaf interior (3-D: a slab of several cross-sections): sparse elimination
            Kl = Kr[a:b, a:b].tocsr()
            KIA = Kl[I][:, A]
            S = Kl[A][:, A].toarray() - KIA.T @ _splu_spd(Kl[I][:, I]).solve(KIA.toarray())
        nodes.append((p, p + 1, D[A], S))
    while len(nodes) > 1:
        merged = []
        for (first, mid, AL, SL), (_, last, AR, SR) in zip(nodes[0::2], nodes[1::2]):
            A, nl = np.concatenate([AL, AR]), len(AL)
            M = np.zeros((len(A), len(A)))
            M[:nl, :nl], M[nl:, nl:] = SL, SR
            a, m, b = bounds[first], bounds[mid], bounds[last]
            cross = Kr[a:m, m:b].tocoo()              # couples alive DOFs only (by definition)
            where[AL], where[AR] = np.arange(nl), nl + np.arange(len(AR))
            i, j = where[a + cross.row], where[m + cross.col]
            M[i, j] = cross.data
            M[j, i] = cross.data
            merged.append((first, last, *reduce(A, M, first, last)))
        nodes = merged + nodes[len(merged) * 2:]
    _, _, A, S = nodes[0]
    where[A] = np.arange(len(A))
    at = where[rank[np.asarray(iface, np.int64)]]
    S = S[np.ix_(at, at)]
    return 0.5 * (S + S.T)


class SubstructuredBody:
    """A body's pinned factorisation and interface flexibility, by :func:`schur_complement`.

    Same members as :class:`.condensed._Body` that :class:`.condensed.Condensation` uses:
    ``dofs``, ``modes``, ``pins``, ``n_iface``, ``iface_dofs``, ``solve`` and ``flexibility``.
    Subclasses change how the pinned stiffness is factorised (:meth:`_factorise`, an object
    with ``solve``) and condensed (:meth:`_schur`): :class:`.pardiso.PardisoBody`.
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
        self.lu = self._factorise(Kp)
        if self.n_iface:
            S = self._schur(Kp, il, coord[self.keep])
            self._chol = sla.cho_factor(S, lower=True, check_finite=False)
        else:
            self._chol = None

    @staticmethod
    def _factorise(Kp: sp.csr_matrix):
        lu = _splu_spd(Kp)
        d = np.abs(lu.U.diagonal())
        if d.size and d.min() <= 1e-12 * d.max():
            raise ValueError("singular body stiffness: a body is under-supported beyond its rigid modes")
        return lu

    @staticmethod
    def _schur(Kp: sp.csr_matrix, il: np.ndarray, coord: np.ndarray) -> np.ndarray:
        return schur_complement(Kp, il, coord)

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
        inv = _mirror_lower(inv)
        Bi = sp.csr_matrix(Bi)
        return np.asarray(Bi @ np.asarray(Bi @ inv).T)          # Bi S⁻¹ Biᵀ, S⁻¹ symmetric
