"""One factorisation per geometry: the stiffness condensed onto the contact pairs.

No element joins the bodies that the contact couples (bone with its side plates, stem), so the
free-DOF stiffness is block diagonal over them. Each body is condensed once onto its interface
DOFs (its Schur complement S: the root front of :mod:`.frontal`, or the trailing block of a
SuperLU factorisation with the interface DOFs last), and the interface flexibility is

    W = B K⁺ Bᵀ = Σ_bodies B_I S⁻¹ B_Iᵀ          (2m × 2m, mm/N; rows: gaps, then slips)

with B = [G; T] the gap and slip operators of the pairs. A body without supports (the stem,
held only through contact) has rigid-body modes R (K R = 0). It is pinned at as many DOFs as it
has modes, chosen so that the pins are statically determinate: on a self-equilibrated load the
pinned solve is a generalised inverse K⁺ (a determinate support carries no reaction), and

    u = K⁺ (f + Bᵀ r) + R α,    Rᵀ (f + Bᵀ r) = 0

(the treatment of floating subdomains in FETI). r are the pair forces on the bone along n and
t, α the rigid-mode amplitudes. The rest and peak states and every contact iteration reuse the
factors; a state costs two back-substitutions per body (the load and the recovery).
"""

from __future__ import annotations

import time

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.sparse.csgraph import connected_components

from ..fem.solve import free_dofs
from .frontal import Fronts, submatrix
from .pairs import ContactPairs
from . import pardiso
from .pardiso import PardisoBody
from .schur import SubstructuredBody

LU_MAX_DOFS = 20000
"""Largest 2-D body (DOFs) that ``method="auto"`` condenses by the fronts of :mod:`.frontal`
(the interior in dissection order, :func:`_dissection_order`). Measured, whole condensation
(medians of 7, one BLAS thread, frontal / SuperLU LU): Table 6 case 1's bodies (579 + 359
DOFs) 5.4 / 10.4 ms; Table 7 case 1's (bone 8100 DOFs) 59 / 114 ms; Table 8 case 1's (bone
17 064) 143 / 292 ms (≈ 600 by the nested-dissection Schur complement of :mod:`.schur`).
Not measured above 17 064."""
LU_MAX_DOFS_3D = 4000
"""The same for a 3-D body (a bisection along one axis leaves separators of whole sections)."""
DISSECTION_LEAF = 50
"""DOFs below which :func:`_dissection_order` stops bisecting (factor nonzeros of the shipped
side-plate bones grow by 2–10 % from 25 to 200; 50 was the fastest measured for SuperLU; for
the fronts, 32–50 within the noise on the CalculiX mesh and side-plate A default, 16 and
above 80 slower)."""

METHODS = ("auto", "frontal", "lu", "substructure", "pardiso")

RIGID_TOL = 1e-9
"""A candidate rigid mode r of a body counts when |K r|∞ ≤ RIGID_TOL · |K|∞ · |r|∞."""


def _candidate_modes(nodes: np.ndarray, dofs: np.ndarray) -> np.ndarray:
    """Rigid-body candidates on the given DOFs: in 2-D (d = 2) the translations in x and y and
    the in-plane rotation (|dofs| × 3); in 3-D the three translations and the three rotations
    (|dofs| × 6). DOFs are interleaved, d per node, d = ``nodes.shape[1]``."""
    dim = nodes.shape[1]
    node, comp = dofs // dim, dofs % dim
    xy = nodes[node] - nodes[node].mean(axis=0)
    scale = max(float(np.abs(xy).max(initial=0.0)), 1e-12)
    if dim == 2:
        rot = np.where(comp == 0, -xy[:, 1], xy[:, 0]) / scale
        return np.column_stack([(comp == 0).astype(float), (comp == 1).astype(float), rot])
    if dim != 3:
        raise ValueError(f"nodes must be (N, 2) or (N, 3), got {nodes.shape}")
    cols = [(comp == c).astype(float) for c in range(3)]
    for axis in range(3):  # rotation about axis: u = e_axis × x
        a, b = (axis + 1) % 3, (axis + 2) % 3
        cols.append(np.where(comp == a, -xy[:, b], np.where(comp == b, xy[:, a], 0.0)) / scale)
    return np.column_stack(cols)


def _pins(modes: np.ndarray, inner: np.ndarray) -> np.ndarray:
    """Statically determinate pins of a body with rigid modes ``modes`` (|dofs| × k): the k
    best-conditioned rows of R, interior DOFs (``inner``) first."""
    k = modes.shape[1]
    if not k:
        return np.zeros(0, np.int64)
    for pool in (np.flatnonzero(inner), np.arange(len(modes))):
        if len(pool) < k:
            continue
        _, _, piv = sla.qr(modes[pool].T, mode="economic", pivoting=True)
        cand = pool[piv[:k]]
        if np.linalg.matrix_rank(modes[cand]) == k:
            return np.sort(cand)
    raise ValueError("cannot pin the rigid-body modes of a floating body")


def _dissection_order(A: sp.csr_matrix, xyz: np.ndarray, idx: np.ndarray,
                      leaf: int = DISSECTION_LEAF) -> np.ndarray:
    """``idx`` (positions in A) in an elimination order of little fill (nested dissection by
    coordinates): bisect the DOFs at the median of the coordinate of their longest extent
    (``xyz``: (n, d) node coordinates of A's DOFs); the DOFs of the first half that couple to
    the second (the separator) go after both halves, each half ordered the same way, down to
    ``leaf`` DOFs (sorted along their longest extent). Choosing the axis per part, not once for
    the body, keeps the separators short where a part is wider than long (the side-plate
    bones' resolved tops). With the interface DOFs ordered after all of them, the LU's
    trailing block is still the Schur complement; the order decides only the cost. Factor
    nonzeros (L + U), bodies as shipped: Table 7 case 1's bone (8100 DOFs) 2.18 M with one
    axis for the whole body → 1.51 M; Table 8 case 1's (17 064) 7.24 M → 3.99 M; nonzeros in L
    of the CalculiX mesh's bone (1269 DOFs) 84 900 → 76 200 (114 000 with reverse
    Cuthill–McKee)."""
    indptr, indices, rowlen = A.indptr, A.indices, np.diff(A.indptr)
    mark = np.zeros(A.shape[0], bool)                 # scratch: the second half, cleared after use

    def order(idx):
        if len(idx) <= 1:
            return idx
        pts = xyz[idx]
        axis = int(np.argmax(pts.max(axis=0) - pts.min(axis=0)))
        srt = idx[np.argsort(pts[:, axis], kind="stable")]
        if len(srt) <= leaf:
            return srt
        first, second = srt[: len(srt) // 2], srt[len(srt) // 2:]
        start, count = indptr[first], rowlen[first]   # the rows of ``first``, gathered
        ends = np.cumsum(count)
        cols = indices[np.repeat(start - ends + count, count) + np.arange(ends[-1])]
        mark[second] = True
        hits = np.concatenate([[0], np.cumsum(mark[cols])])
        mark[second] = False
        cut = hits[ends] > hits[ends - count]
        return np.concatenate([order(first[~cut]), order(second), first[cut]])

    return order(np.asarray(idx))


def _submatrix_scipy(A: sp.csr_matrix, idx: np.ndarray) -> sp.csr_matrix:
    """:func:`.frontal.submatrix` by scipy's fancy indexing (no compiled code)."""
    return sp.csr_matrix(A[idx][:, idx])


class _Body:
    """One connected body: its DOFs, pins, factors and interface Schur complement."""

    def __init__(self, K: sp.csr_matrix, dofs: np.ndarray, modes: np.ndarray, iface: np.ndarray,
                 xyz: np.ndarray):
        self.dofs = dofs                      # global DOF numbers of the body (free, sorted)
        self.modes = modes                    # (|dofs|, k) orthonormal rigid modes
        inner = ~np.isin(dofs, iface)
        pins = _pins(modes, inner)
        keep = np.ones(len(dofs), bool)
        keep[pins] = False
        self.pins = pins
        interior = np.flatnonzero(keep & inner)
        boundary = np.flatnonzero(keep & ~inner)
        Kb = sp.csr_matrix(K[dofs][:, dofs])
        order = _dissection_order(Kb, xyz, interior)
        self.order = np.concatenate([order, boundary])   # local positions, interface last
        self.n_iface = len(boundary)
        Kp = Kb[self.order][:, self.order].tocsc()
        # SPD: no pivoting, natural order (ours), so L U = Kp and the trailing block is S
        self.lu = spla.splu(Kp, permc_spec="NATURAL", diag_pivot_thresh=0.0,
                            options=dict(SymmetricMode=True))
        if not (np.array_equal(self.lu.perm_r, np.arange(Kp.shape[0]))
                and np.array_equal(self.lu.perm_c, np.arange(Kp.shape[0]))):
            raise RuntimeError("SuperLU reordered a natural-order factorisation")
        q = self.n_iface
        d = np.abs(self.lu.U.diagonal())
        if d.size and d.min() <= 1e-12 * d.max():
            raise ValueError("singular body stiffness: a body is under-supported beyond its rigid modes")
        self.L22 = self.lu.L[-q:, -q:].toarray() if q else np.zeros((0, 0))
        self.U22 = self.lu.U[-q:, -q:].toarray() if q else np.zeros((0, 0))
        self.iface_dofs = dofs[self.order[len(order):]]  # global DOFs of the trailing block

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        """K_p⁻¹ rhs on the body (rhs and result over the body's DOFs; pins give 0)."""
        out = np.zeros(len(self.dofs))
        out[self.order] = self.lu.solve(rhs[self.order])
        return out

    def flexibility(self, Bi: np.ndarray) -> np.ndarray:
        """Bi S⁻¹ Biᵀ for the interface columns Bi (rows × n_iface, sparse), S = L22 U22."""
        Bi = Bi.toarray()
        x = sla.solve_triangular(self.L22, Bi.T, lower=True, unit_diagonal=True, check_finite=False)
        y = sla.solve_triangular(self.U22, x, lower=False, check_finite=False)
        return Bi @ y


class _FrontalBody:
    """One connected body condensed by :class:`.frontal.Fronts` (the same dissection tree as
    :class:`_Body`, eliminated in dense fronts, compiled); the same members. ``Kb``: the body's
    own stiffness (over ``dofs``)."""

    def __init__(self, Kb: sp.csr_matrix, dofs: np.ndarray, modes: np.ndarray, iface: np.ndarray,
                 xyz: np.ndarray):
        self.dofs, self.modes = dofs, modes
        inner = ~np.isin(dofs, iface)
        self.pins = _pins(modes, inner)
        keep = np.ones(len(dofs), bool)
        keep[self.pins] = False
        self.keep = np.flatnonzero(keep)
        loc = np.cumsum(keep) - 1                         # body position → pinned position
        kd = dofs[self.keep]
        interior, boundary = loc[keep & inner], loc[keep & ~inner]
        Kp = Kb if len(self.keep) == len(dofs) else submatrix(Kb, self.keep)   # no pins: Kb itself
        self.fronts = Fronts(Kp, interior, boundary, xyz[self.keep], DISSECTION_LEAF)
        self.n_iface = len(boundary)
        self.iface_dofs = kd[boundary]

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        """K_p⁻¹ rhs on the body (rhs and result over the body's DOFs; pins give 0)."""
        out = np.zeros(len(self.dofs))
        out[self.keep] = self.fronts.solve(rhs[self.keep])
        return out

    def flexibility(self, Bi) -> np.ndarray:
        """Bi S⁻¹ Biᵀ = Yᵀ Y with Y = L⁻¹ Biᵀ, S = L Lᵀ (the root's Cholesky)."""
        Y = sla.solve_triangular(self.fronts.L_root, Bi.toarray().T, lower=True, check_finite=False)
        return Y.T @ Y


class Condensation:
    """The stiffness of one geometry, factorised once and condensed onto the contact pairs.

    Parameters
    ----------
    K
        Stiffness (dN × dN, N/mm), interleaved DOFs (d = 2 or 3, from ``nodes``).
    fixed
        DOFs with u = 0.
    pairs
        The contact pairs: anything whose ``operators(n)`` returns the gap operator and the
        tangential ones (one in 2-D, :class:`~.pairs.ContactPairs`; two in 3-D,
        :class:`~.cone.ConePairs`); B stacks them, so W has d·m rows.
    nodes
        (N, d) node coordinates (mm), for the rigid-body modes of unsupported bodies.
    method
        ``"frontal"``: the dissection tree eliminated in dense fronts with the interface
        kept to the root (:mod:`.frontal`, compiled; the fastest for 2-D bodies); ``"lu"``:
        one SuperLU LU per body, the same interior order and the interface last, whose
        trailing block is S (the reference; no compiled code: ``two_state_analysis(...,
        compiled=False)``); ``"substructure"``: S by nested dissection along
        the body's longest extent in dense blocks (:mod:`.schur`, cost ≈ q² s), for 3-D
        bodies; ``"pardiso"``: S and the pinned solves by MKL PARDISO (:mod:`.pardiso`; the
        fastest for 3-D bodies by 10–30×, needs ``pypardiso``); ``"auto"`` (default):
        ``"frontal"`` for a body of at most :data:`LU_MAX_DOFS` DOFs (2-D) or
        :data:`LU_MAX_DOFS_3D` (3-D), above ``"pardiso"`` in 3-D where it is available and
        ``"substructure"`` otherwise.
    """

    def __init__(self, K: sp.spmatrix, fixed: np.ndarray, pairs: ContactPairs, nodes: np.ndarray,
                 method: str = "auto"):
        if method not in METHODS:
            raise ValueError(f"method must be one of {', '.join(map(repr, METHODS))}, got {method!r}")
        if method == "pardiso" and not pardiso.available():
            raise ImportError("Condensation(method='pardiso') needs MKL PARDISO (pip install pypardiso)")
        use_pardiso = method == "pardiso" or (method == "auto" and nodes is not None
                                              and np.shape(nodes)[1] == 3 and pardiso.available())
        t0 = time.perf_counter()
        K = sp.csr_matrix(K)
        n = K.shape[0]
        self.K, self.fixed, self.pairs = K, np.asarray(fixed), pairs  # kept for the fallback solver
        self.n = n
        self.m = len(pairs)
        fr = free_dofs(n, fixed)
        take = _submatrix_scipy if method == "lu" else submatrix
        Kf = take(K, fr)
        self.B = sp.vstack(list(pairs.operators(n))).tocsr()   # (d·m, n): gaps, then slips
        iface = np.unique(self.B.indices)
        ncomp, label = connected_components(Kf, directed=False)
        kmax = float(np.abs(Kf.data).max()) if Kf.nnz else 1.0
        dim = np.shape(nodes)[1]
        nodes = np.asarray(nodes, float)

        def body_of(c):
            loc = np.flatnonzero(label == c)
            dofs = fr[loc]
            Kc = take(Kf, loc)
            cand = _candidate_modes(nodes, dofs)
            res = np.abs(Kc @ cand).max(axis=0)
            ok = res <= RIGID_TOL * kmax * np.abs(cand).max(axis=0)
            modes = np.linalg.qr(cand[:, ok])[0] if ok.any() else np.zeros((len(dofs), 0))
            xyz = nodes[dofs // dim]
            small = len(dofs) <= (LU_MAX_DOFS if dim == 2 else LU_MAX_DOFS_3D)
            if method == "frontal" or (method == "auto" and small):
                return _FrontalBody(Kc, dofs, modes, iface, xyz)
            if method == "lu":
                return _Body(K, dofs, modes, iface, xyz)
            # sorted along the body's longest extent (the dissection; PARDISO orders its own)
            body = PardisoBody if use_pardiso else SubstructuredBody
            return body(Kc, dofs, modes, _pins(modes, ~np.isin(dofs, iface)),
                        np.flatnonzero(np.isin(dofs, iface)), xyz[:, int(np.argmax(np.ptp(xyz, axis=0)))])

        # (two threads, one body each, were measured slower: 1.10× on the CalculiX mesh)
        self.bodies = [body_of(c) for c in range(ncomp)]
        modes_full = []
        for body in self.bodies:
            for j in range(body.modes.shape[1]):
                r = np.zeros(n)
                r[body.dofs] = body.modes[:, j]
                modes_full.append(r)
        self.R = np.column_stack(modes_full) if modes_full else np.zeros((n, 0))
        self.k = self.R.shape[1]
        self.BR = self.B @ self.R                        # (2m, k)
        self.W = np.zeros((self.B.shape[0], self.B.shape[0]))
        for body in self.bodies:
            if body.n_iface == 0:
                continue
            self.W += body.flexibility(self.B[:, body.iface_dofs])   # Bi: (d·m, q)
        self.W = 0.5 * (self.W + self.W.T)
        self.timings = {"factorisation_s": time.perf_counter() - t0}

    def particular(self, f: np.ndarray) -> np.ndarray:
        """K⁺ f (n,): the pinned solve of every body (0 at fixed DOFs and pins)."""
        u = np.zeros(self.n)
        for body in self.bodies:
            u[body.dofs] = body.solve(f[body.dofs])
        return u

    def displacement(self, f: np.ndarray, r: np.ndarray, alpha: np.ndarray) -> np.ndarray:
        """u = K⁺ (f + Bᵀ r) + R α (mm) for pair forces r = [λ; q] (N) and rigid amplitudes α."""
        return self.particular(f + self.B.T @ r) + self.R @ alpha
