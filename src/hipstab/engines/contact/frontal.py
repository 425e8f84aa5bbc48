"""The Schur complement of a sparse SPD body stiffness onto its interface DOFs, multifrontal
(compiled).

The same nested-dissection tree as :func:`.condensed._dissection_order` (bisect at the median
of the longest extent, the first half's DOFs coupled to the second form the separator, down to
leaves of ``leaf`` DOFs), eliminated front by front in dense blocks: a tree node's front holds
its pivots P (its separator, or a leaf's DOFs) and the DOFs U outside its subtree that they or
its children's updates couple to; the interface DOFs are never eliminated, so they stay in U up
to the root, whose front is

    S = K_qq − K_qI K_II⁻¹ K_Iq        (exact: the trailing block of the natural-order LU)

Per front: F_PP = L Lᵀ (Cholesky), X = L⁻¹ F_PU, the update F_UU − Xᵀ X goes to the parent
(a stack: fronts are taken children first). L and X are kept for the pinned solves. Same
result as the SuperLU factorisation of :class:`.condensed._Body` to round-off; the dense
blocks replace SuperLU's level-2 kernels and the sparse slicing around them (measured in the
module :mod:`.condensed` where ``method="auto"`` picks it).
"""

from __future__ import annotations

import llvmlite.binding as ll
import numpy as np
import scipy.sparse as sp
from numba import njit, types
from numba.core import cgutils
from numba.extending import get_cython_function_address, intrinsic

# LAPACK/BLAS from scipy's own libraries, called from compiled code by symbol name (so the
# compiled functions can be cached on disk: a ctypes pointer could not be)
for _lib, _name in (("lapack", "dpotrf"), ("blas", "dtrsm"), ("blas", "dsyrk")):
    ll.add_symbol(f"hipstab_{_name}", get_cython_function_address(f"scipy.linalg.cython_{_lib}", _name))
_dpotrf = types.ExternalFunction("hipstab_dpotrf", types.void(*([types.voidptr] * 5)))
_dtrsm = types.ExternalFunction("hipstab_dtrsm", types.void(*([types.voidptr] * 11)))
_dsyrk = types.ExternalFunction("hipstab_dsyrk", types.void(*([types.voidptr] * 10)))


@intrinsic
def _ptr(typingctx, arr):
    """The data pointer of a contiguous array (or view) as void*, for the BLAS calls."""
    def codegen(context, builder, sig, args):
        ary = context.make_array(sig.args[0])(context, builder, args[0])
        return builder.bitcast(ary.data, cgutils.voidptr_t)
    return types.voidptr(arr), codegen


@njit(cache=True)
def _eliminate_front(F, p):
    """Partial Cholesky of the front F (f × f, C order, symmetric) on its first p pivots, in
    place, by LAPACK/BLAS on the column-major view (which is F itself): F_PP = L Lᵀ (potrf),
    X = L⁻¹ F_PU (trsm, into F[:p, p:]), F_UU −= Xᵀ X (syrk, one triangle, then mirrored).
    L ends up transposed in F[:p, :p]'s upper triangle. Returns potrf's info (> 0: not SPD)."""
    f = F.shape[0]
    u = f - p
    flat = F.reshape(-1)
    pi = np.array([p], np.int32)
    ui = np.array([u], np.int32)
    ld = np.array([f], np.int32)
    info = np.zeros(1, np.int32)
    lo, ri = np.array([76], np.uint8), np.array([82], np.uint8)         # 'L', 'R'
    no, tr = np.array([78], np.uint8), np.array([84], np.uint8)         # 'N', 'T'
    one, minus = np.array([1.0]), np.array([-1.0])
    _dpotrf(_ptr(lo), _ptr(pi), _ptr(flat), _ptr(ld), _ptr(info))
    if info[0] != 0 or u == 0:
        return info[0]
    B = flat[p:]
    _dtrsm(_ptr(ri), _ptr(lo), _ptr(tr), _ptr(no), _ptr(ui), _ptr(pi), _ptr(one),
           _ptr(flat), _ptr(ld), _ptr(B), _ptr(ld))
    C = flat[p + p * f:]
    _dsyrk(_ptr(lo), _ptr(no), _ptr(ui), _ptr(pi), _ptr(minus), _ptr(B), _ptr(ld),
           _ptr(one), _ptr(C), _ptr(ld))
    for a in range(p, f):                # syrk wrote F_UU's upper triangle (C view)
        for b in range(a + 1, f):
            F[b, a] = F[a, b]
    return 0


@njit(cache=True)
def dissection_tree(indptr, indices, xyz, interior, leaf):
    """Nested-dissection order of ``interior`` (positions in the CSR matrix (indptr, indices);
    ``xyz`` (n, d) their coordinates) and its tree.

    Returns (order, start, stop, parent, n_nodes): ``order`` is the elimination order of the
    interior (the same as :func:`.condensed._dissection_order`); node v ≥ 1 pivots
    ``order[start[v]:stop[v]]``, its parent is ``parent[v]`` (node 0, the root, is the
    interface). Nodes are numbered in depth-first preorder, so the subtree of v is the id range
    [v, v + size)."""
    n_all = len(indptr) - 1
    n = len(interior)
    order = interior.copy()
    mark = np.zeros(n_all, np.bool_)
    cap = 2 * n + 2
    start = np.zeros(cap, np.int64)
    stop = np.zeros(cap, np.int64)
    parent = np.full(cap, -1, np.int64)
    st_s = np.empty(cap, np.int64)
    st_l = np.empty(cap, np.int64)
    st_p = np.empty(cap, np.int64)
    top = 0
    st_s[0], st_l[0], st_p[0] = 0, n, 0
    top = 1
    nn = 1
    d = xyz.shape[1]
    while top > 0:
        top -= 1
        s, ln, par = st_s[top], st_l[top], st_p[top]
        if ln == 0:
            continue
        seg = order[s:s + ln].copy()
        axis, best = 0, -1.0
        for c in range(d):
            lo, hi = np.inf, -np.inf
            for t in range(ln):
                x = xyz[seg[t], c]
                lo = min(lo, x)
                hi = max(hi, x)
            if hi - lo > best:
                best, axis = hi - lo, c
        key = np.empty(ln)
        for t in range(ln):
            key[t] = xyz[seg[t], axis]
        seg = seg[np.argsort(key, kind="mergesort")]
        v = nn
        nn += 1
        parent[v] = par
        if ln <= leaf:
            order[s:s + ln] = seg
            start[v], stop[v] = s, s + ln
            continue
        h = ln // 2
        for t in range(h, ln):
            mark[seg[t]] = True
        cut = np.zeros(h, np.bool_)
        a = 0
        for t in range(h):
            row = seg[t]
            for q in range(indptr[row], indptr[row + 1]):
                if mark[indices[q]]:
                    cut[t] = True
                    break
            if not cut[t]:
                a += 1
        for t in range(h, ln):
            mark[seg[t]] = False
        b = ln - h
        i_a, i_c = s, s + a + b
        for t in range(h):
            if cut[t]:
                order[i_c] = seg[t]
                i_c += 1
            else:
                order[i_a] = seg[t]
                i_a += 1
        order[s + a:s + a + b] = seg[h:]
        start[v], stop[v] = s + a + b, s + ln
        st_s[top], st_l[top], st_p[top] = s + a, b, v       # popped after the first half's subtree
        top += 1
        st_s[top], st_l[top], st_p[top] = s, a, v
        top += 1
    return order, start[:nn], stop[:nn], parent[:nn], nn


@njit(cache=True)
def _outside(cand, node_of, lo, hi, stamp, v, buf, k):
    """Append to buf[k:] the DOFs of ``cand`` outside the subtree [lo, hi) not yet taken
    for node v (``stamp``); returns the new count."""
    for j in cand:
        w = node_of[j]
        if (w < lo or w >= hi) and stamp[j] != v:
            stamp[j] = v
            buf[k] = j
            k += 1
    return k


@njit(cache=True)
def _fronts(indptr, indices, piv_ptr, piv, parent, n_all):
    """U of every front (DOFs outside its subtree coupled to it), as (u_ptr, u): node v's are
    u[u_ptr[v]:u_ptr[v + 1]], in ascending elimination rank."""
    nn = len(parent)
    node_of = np.full(n_all, -1, np.int64)
    rank = np.full(n_all, -1, np.int64)
    r = 0
    for v in range(nn - 1, -1, -1):      # elimination: children (higher ids) first, root last
        for t in range(piv_ptr[v], piv_ptr[v + 1]):
            node_of[piv[t]] = v
    for v in range(nn - 1, -1, -1):
        for t in range(piv_ptr[v], piv_ptr[v + 1]):
            rank[piv[t]] = r
            r += 1
    size = np.ones(nn, np.int64)
    for v in range(nn - 1, 0, -1):
        size[parent[v]] += size[v]
    # children lists (CSR), ascending ids
    nch = np.zeros(nn + 1, np.int64)
    for v in range(1, nn):
        nch[parent[v] + 1] += 1
    ch_ptr = np.cumsum(nch)
    ch = np.empty(max(nn - 1, 0), np.int64)
    fill = ch_ptr[:-1].copy()
    for v in range(1, nn):
        ch[fill[parent[v]]] = v
        fill[parent[v]] += 1
    stamp = np.full(n_all, -1, np.int64)
    u_len = np.zeros(nn, np.int64)
    cap = 4 * n_all + 16
    u = np.empty(cap, np.int64)
    u_start = np.zeros(nn, np.int64)
    used = 0
    buf = np.empty(n_all, np.int64)
    for v in range(nn - 1, -1, -1):
        lo, hi = v, v + size[v]
        k = 0
        for t in range(piv_ptr[v], piv_ptr[v + 1]):      # the pivots' couplings
            i = piv[t]
            k = _outside(indices[indptr[i]:indptr[i + 1]], node_of, lo, hi, stamp, v, buf, k)
        for c in range(ch_ptr[v], ch_ptr[v + 1]):          # the children's fronts
            cv = ch[c]
            k = _outside(u[u_start[cv]:u_start[cv] + u_len[cv]], node_of, lo, hi, stamp, v, buf, k)
        if used + k > cap:
            cap = 2 * (used + k)
            grown = np.empty(cap, np.int64)
            grown[:used] = u[:used]
            u = grown
        keys = np.empty(k, np.int64)
        for t in range(k):
            keys[t] = rank[buf[t]]
        srt = np.argsort(keys)
        for t in range(k):
            u[used + t] = buf[srt[t]]
        u_start[v] = used
        u_len[v] = k
        used += k
    u_ptr = np.zeros(nn + 1, np.int64)
    u_out = np.empty(used, np.int64)
    at = 0
    for v in range(nn):
        u_out[at:at + u_len[v]] = u[u_start[v]:u_start[v] + u_len[v]]
        at += u_len[v]
        u_ptr[v + 1] = at
    return u_ptr, u_out, ch_ptr, ch


@njit(cache=True)
def _factorise(indptr, indices, data, piv_ptr, piv, u_ptr, u, ch_ptr, ch, n_all):
    """Numeric multifrontal elimination. Returns (S, fac, fac_ptr, dmin, dmax): S the root's
    front (the Schur complement on the root's pivots, the interface, in their order); for each
    node v ≥ 1 fac[fac_ptr[v]:fac_ptr[v+1]] holds L (p × p) then X = L⁻¹ F_PU (p × u), row
    major; dmin/dmax the extreme squared pivots of L's diagonals (a singularity check)."""
    nn = len(piv_ptr) - 1
    fac_ptr = np.zeros(nn + 1, np.int64)
    for v in range(nn):
        p = piv_ptr[v + 1] - piv_ptr[v]
        nu = u_ptr[v + 1] - u_ptr[v]
        fac_ptr[v + 1] = fac_ptr[v] + (p * p + p * nu if v > 0 else 0)
    fac = np.empty(fac_ptr[nn])
    # the update stack: fronts are taken children first, a subtree at a time
    peak = 0
    depth = 0
    for v in range(nn - 1, -1, -1):
        nu = u_ptr[v + 1] - u_ptr[v]
        for c in range(ch_ptr[v], ch_ptr[v + 1]):
            cv = ch[c]
            cu = u_ptr[cv + 1] - u_ptr[cv]
            depth -= cu * cu
        depth += nu * nu
        peak = max(peak, depth)
    stack = np.empty(peak + 1)
    st_off = np.zeros(nn, np.int64)
    sp = 0
    loc = np.full(n_all, -1, np.int64)
    dmin, dmax = np.inf, 0.0
    S = np.zeros((0, 0))
    fmax = 0
    for v in range(nn):
        fmax = max(fmax, piv_ptr[v + 1] - piv_ptr[v] + u_ptr[v + 1] - u_ptr[v])
    work = np.empty(fmax * fmax)                     # one front buffer, reused (no page faults)
    for v in range(nn - 1, -1, -1):
        p = piv_ptr[v + 1] - piv_ptr[v]
        nu = u_ptr[v + 1] - u_ptr[v]
        f = p + nu
        for t in range(p):
            loc[piv[piv_ptr[v] + t]] = t
        for t in range(nu):
            loc[u[u_ptr[v] + t]] = p + t
        F = work[:f * f].reshape((f, f))
        F[:] = 0.0
        for t in range(p):
            i = piv[piv_ptr[v] + t]
            for q in range(indptr[i], indptr[i + 1]):
                lj = loc[indices[q]]
                if lj >= 0:
                    F[t, lj] = data[q]
                    F[lj, t] = data[q]
        # children's updates: the top blocks of the stack (the highest id's the lowest)
        for c in range(ch_ptr[v + 1] - 1, ch_ptr[v] - 1, -1):
            cv = ch[c]
            cu = u_ptr[cv + 1] - u_ptr[cv]
            off = st_off[cv]
            at = loc[u[u_ptr[cv]:u_ptr[cv + 1]]]       # the child's update rows in this front
            for a in range(cu):
                la = at[a]
                base = off + a * cu
                for b in range(cu):
                    F[la, at[b]] += stack[base + b]
        if ch_ptr[v + 1] > ch_ptr[v]:                   # pop them in one go
            sp = st_off[ch[ch_ptr[v + 1] - 1]]
        for t in range(p):
            loc[piv[piv_ptr[v] + t]] = -1
        for t in range(nu):
            loc[u[u_ptr[v] + t]] = -1
        if v == 0:
            S = F.copy()
            break
        if p:
            if _eliminate_front(F, p) != 0:
                return S, fac, fac_ptr, -1.0, dmax            # not positive definite
            o = fac_ptr[v]
            for i in range(p):                                 # L (lower) from F's upper triangle
                dd = F[i, i] * F[i, i]
                dmin = min(dmin, dd)
                dmax = max(dmax, dd)
                for j in range(p):
                    fac[o + i * p + j] = F[j, i] if j <= i else 0.0
            fac[o + p * p:o + p * p + p * nu] = F[:p, p:].ravel()
        upd = F[p:, p:].copy()
        st_off[v] = sp
        stack[sp:sp + nu * nu] = upd.ravel()
        sp += nu * nu
    return S, fac, fac_ptr, dmin, dmax


@njit(cache=True)
def _lower_solve(L, b):
    """L⁻¹ b, L lower triangular (p × p)."""
    p = len(b)
    y = b.copy()
    for i in range(p):
        s = y[i]
        for j in range(i):
            s -= L[i, j] * y[j]
        y[i] = s / L[i, i]
    return y


@njit(cache=True)
def _upper_solve(L, b):
    """L⁻ᵀ b, L lower triangular (p × p)."""
    p = len(b)
    x = b.copy()
    for i in range(p - 1, -1, -1):
        s = x[i]
        for j in range(i + 1, p):
            s -= L[j, i] * x[j]
        x[i] = s / L[i, i]
    return x


@njit(cache=True)
def _front_factors(v, piv_ptr, u_ptr, fac, fac_ptr):
    """Node v's pivots p, update size nu, L (p × p) and X (p × nu) from the packed factors."""
    p = piv_ptr[v + 1] - piv_ptr[v]
    nu = u_ptr[v + 1] - u_ptr[v]
    o = fac_ptr[v]
    return p, nu, fac[o:o + p * p].reshape((p, p)), fac[o + p * p:o + p * p + p * nu].reshape((p, nu))


@njit(cache=True)
def frontal_solve(rhs, piv_ptr, piv, u_ptr, u, fac, fac_ptr, L_root):
    """K⁻¹ rhs (positions of the factorised matrix) from the fronts and the root's Cholesky."""
    nn = len(piv_ptr) - 1
    b = rhs.copy()
    for v in range(nn - 1, 0, -1):                       # forward, children first
        p, nu, L, X = _front_factors(v, piv_ptr, u_ptr, fac, fac_ptr)
        if p == 0:
            continue
        y = _lower_solve(L, b[piv[piv_ptr[v]:piv_ptr[v + 1]]])
        b[piv[piv_ptr[v]:piv_ptr[v + 1]]] = y
        if nu:
            b[u[u_ptr[v]:u_ptr[v + 1]]] -= np.dot(X.T, y)
    q = piv_ptr[1] - piv_ptr[0]                           # the root: S x = b
    b[piv[:q]] = _upper_solve(L_root, _lower_solve(L_root, b[piv[:q]]))
    for v in range(1, nn):                                 # backward, parents first
        p, nu, L, X = _front_factors(v, piv_ptr, u_ptr, fac, fac_ptr)
        if p == 0:
            continue
        y = b[piv[piv_ptr[v]:piv_ptr[v + 1]]]
        if nu:
            y -= np.dot(X, b[u[u_ptr[v]:u_ptr[v + 1]]])
        b[piv[piv_ptr[v]:piv_ptr[v + 1]]] = _upper_solve(L, y)
    return b


@njit(cache=True)
def _gather(indptr, indices, data, idx, n):
    pos = np.full(n, -1, np.int64)
    for t in range(len(idx)):
        pos[idx[t]] = t
    cnt = 0
    for t in range(len(idx)):
        for q in range(indptr[idx[t]], indptr[idx[t] + 1]):
            if pos[indices[q]] >= 0:
                cnt += 1
    ptr = np.zeros(len(idx) + 1, np.int32)        # scipy's own index type: no conversion
    col = np.empty(cnt, np.int32)
    val = np.empty(cnt)
    at = 0
    for t in range(len(idx)):
        start = at
        for q in range(indptr[idx[t]], indptr[idx[t] + 1]):
            j = pos[indices[q]]
            if j >= 0:
                col[at] = j
                val[at] = data[q]
                at += 1
        for a in range(start + 1, at):                 # insertion sort: rows are short and
            c, x = col[a], val[a]                      # mostly sorted already
            b = a - 1
            while b >= start and col[b] > c:
                col[b + 1], val[b + 1] = col[b], val[b]
                b -= 1
            col[b + 1], val[b + 1] = c, x
        ptr[t + 1] = at
    return ptr, col, val


def submatrix(A: sp.csr_matrix, idx: np.ndarray) -> sp.csr_matrix:
    """A[idx][:, idx] (CSR, sorted indices) for distinct ``idx``, without scipy's fancy
    indexing (several copies and checks per call: ≈ 0.3 ms each at 1300 rows)."""
    A = sp.csr_matrix(A)
    if A.nnz >= 2**31:
        raise ValueError("submatrix: more than 2³¹ nonzeros")
    ptr, col, val = _gather(A.indptr, A.indices, np.asarray(A.data, float), np.asarray(idx, np.int64), A.shape[0])
    return sp.csr_matrix((val, col, ptr), shape=(len(idx), len(idx)))


@njit(cache=True)
def _condense(indptr, indices, data, xyz, interior, iface, leaf):
    """Tree, fronts and elimination in one compiled call (one cache load at start-up)."""
    order, start, stop, parent, nn = dissection_tree(indptr, indices, xyz, interior, leaf)
    q = len(iface)
    piv_ptr = np.zeros(nn + 1, np.int64)
    piv_ptr[1] = q
    for v in range(1, nn):
        piv_ptr[v + 1] = piv_ptr[v] + stop[v] - start[v]
    piv = np.empty(piv_ptr[nn], np.int64)
    piv[:q] = iface
    for v in range(1, nn):
        piv[piv_ptr[v]:piv_ptr[v + 1]] = order[start[v]:stop[v]]
    n = len(indptr) - 1
    u_ptr, u, ch_ptr, ch = _fronts(indptr, indices, piv_ptr, piv, parent, n)
    S, fac, fac_ptr, dmin, dmax = _factorise(indptr, indices, data, piv_ptr, piv, u_ptr, u, ch_ptr, ch, n)
    return order, piv_ptr, piv, u_ptr, u, fac, fac_ptr, S, dmin, dmax


SINGULAR = "singular body stiffness: a body is under-supported beyond its rigid modes"


class Fronts:
    """A body's multifrontal factorisation with its interface DOFs kept to the root.

    ``A`` (n × n CSR, SPD, symmetric pattern): the pinned body stiffness; ``interior``,
    ``iface``: positions in A (together all of them); ``xyz`` (n, d) their coordinates.
    Members: ``order`` (interior in elimination order, then ``iface``), ``S`` (q × q, the
    Schur complement on ``iface`` in that order), ``solve(b)`` = A⁻¹ b.
    """

    def __init__(self, A, interior, iface, xyz, leaf: int):
        A = A.tocsr()
        A.sort_indices()
        iface = np.asarray(iface, np.int64)
        order, piv_ptr, piv, u_ptr, u, fac, fac_ptr, S, dmin, dmax = _condense(
            A.indptr, A.indices, np.asarray(A.data, float), np.ascontiguousarray(xyz, float),
            np.asarray(interior, np.int64), iface, leaf)
        if dmin < 0:
            raise ValueError(SINGULAR)
        self.order = np.concatenate([order, iface])
        self.S = 0.5 * (S + S.T)
        self._tree = (piv_ptr, piv, u_ptr, u, fac, fac_ptr)
        try:
            self.L_root = np.linalg.cholesky(self.S) if len(iface) else np.zeros((0, 0))
        except np.linalg.LinAlgError:
            raise ValueError(SINGULAR) from None
        d = np.diag(self.L_root) ** 2
        dmin, dmax = min(dmin, d.min(initial=np.inf)), max(dmax, d.max(initial=0.0))
        if np.isfinite(dmin) and dmin <= 1e-12 * dmax:   # the LU's test on its pivots U_ii = L_ii²
            raise ValueError(SINGULAR)

    def solve(self, b: np.ndarray) -> np.ndarray:
        """A⁻¹ b (positions of A)."""
        return frontal_solve(np.asarray(b, float), *self._tree, self.L_root)
