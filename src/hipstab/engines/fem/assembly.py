"""Stiffness assembly (plane strain with thickness, or axisymmetric) and line loads.

DOFs are interleaved: node a has DOFs 2a (x or r) and 2a+1 (y or z). Axisymmetric quantities
are integrated over the full circumference (factor 2π r), so nodal forces are total ring forces
in N, the same unit as plane-strain forces (which include the element thickness).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from numba import njit

from .element import EDGES, gauss_1d, gauss_shape, line_shape, shape
from .material import elasticity
from .protocol import Quad8Mesh



def kinematics(geom: np.ndarray, dN: np.ndarray):
    """Jacobian determinants (E, P) and physical gradients (E, P, 8, 2)."""
    J = np.tensordot(geom, dN, axes=([1], [1])).transpose(0, 2, 1, 3)  # (E, P, i, k): dx_i/dxi_k
    det = J[..., 0, 0] * J[..., 1, 1] - J[..., 0, 1] * J[..., 1, 0]
    inv = np.empty_like(J)
    inv[..., 0, 0] = J[..., 1, 1] / det
    inv[..., 1, 1] = J[..., 0, 0] / det
    inv[..., 0, 1] = -J[..., 0, 1] / det
    inv[..., 1, 0] = -J[..., 1, 0] / det
    grad = np.matmul(dN[None], inv)  # (E, P, 8, 2): dN_a/dx_j
    return det, grad


def strain_operator(geom: np.ndarray, N: np.ndarray, grad: np.ndarray, axisym: bool) -> np.ndarray:
    """B matrices (E, P, 4, 16) mapping element DOFs to [ε_xx, ε_yy, γ_xy, ε_zz|ε_θθ]."""
    E, P = grad.shape[:2]
    B = np.zeros((E, P, 4, 16))
    B[:, :, 0, 0::2] = grad[..., 0]
    B[:, :, 1, 1::2] = grad[..., 1]
    B[:, :, 2, 0::2] = grad[..., 1]
    B[:, :, 2, 1::2] = grad[..., 0]
    if axisym:
        r = np.einsum("pa,ea->ep", N, geom[..., 0])
        B[:, :, 3, 0::2] = N[None, :, :] / r[..., None]
    return B


def element_dofs(elements: np.ndarray) -> np.ndarray:
    """(E, 16) interleaved global DOFs of each element."""
    d = np.empty((len(elements), 16), dtype=np.int64)
    d[:, 0::2] = 2 * elements
    d[:, 1::2] = 2 * elements + 1
    return d


@njit(cache=True)
def _element_matrices(geom, D, N, dN, w, axisym, thickness):
    """Ke = Σ_p wt Bᵀ D B of quad8 elements (E, 16, 16), B's sparsity written out; returns
    (Ke, ok) with ok False at a non-positive Jacobian."""
    ne, npt = geom.shape[0], len(w)
    Ke = np.zeros((ne, 16, 16))
    gx, gy, h = np.empty(8), np.empty(8), np.zeros(8)
    bx, by = np.empty(4), np.empty(4)
    for e in range(ne):
        De = D[e]
        for p in range(npt):
            j00 = j01 = j10 = j11 = r = 0.0
            for a in range(8):
                x, y = geom[e, a, 0], geom[e, a, 1]
                j00 += x * dN[p, a, 0]
                j01 += x * dN[p, a, 1]
                j10 += y * dN[p, a, 0]
                j11 += y * dN[p, a, 1]
                r += N[p, a] * x
            det = j00 * j11 - j01 * j10
            if det <= 0.0:
                return Ke, False
            i00, i11, i01, i10 = j11 / det, j00 / det, -j01 / det, -j10 / det
            for a in range(8):
                gx[a] = dN[p, a, 0] * i00 + dN[p, a, 1] * i10
                gy[a] = dN[p, a, 0] * i01 + dN[p, a, 1] * i11
                if axisym:
                    h[a] = N[p, a] / r
            wt = det * w[p] * (2.0 * np.pi * r if axisym else thickness[e])
            for b in range(8):   # D B for node b's two columns: B[:, 2b] = (gx, 0, gy, h), B[:, 2b+1] = (0, gy, gx, 0)
                for k in range(4):
                    bx[k] = wt * (De[k, 0] * gx[b] + De[k, 2] * gy[b] + De[k, 3] * h[b])
                    by[k] = wt * (De[k, 1] * gy[b] + De[k, 2] * gx[b])
                for a in range(8):
                    Ke[e, 2 * a, 2 * b] += gx[a] * bx[0] + gy[a] * bx[2] + h[a] * bx[3]
                    Ke[e, 2 * a, 2 * b + 1] += gx[a] * by[0] + gy[a] * by[2] + h[a] * by[3]
                    Ke[e, 2 * a + 1, 2 * b] += gy[a] * bx[1] + gx[a] * bx[2]
                    Ke[e, 2 * a + 1, 2 * b + 1] += gy[a] * by[1] + gx[a] * by[2]
    return Ke, True


@njit(cache=True)
def _assemble_csr(elements, Ke, n_nodes):
    """CSR (indptr, indices, data) of Σ_e Ke scattered on interleaved DOFs: the rows of node
    a hold, for every node b sharing an element with a (sorted), the columns 2b and 2b + 1."""
    ne, nen = elements.shape
    cnt = np.zeros(n_nodes + 1, np.int64)                 # node → elements (CSR)
    for e in range(ne):
        for a in range(nen):
            cnt[elements[e, a] + 1] += 1
    eptr = np.cumsum(cnt)
    elist = np.empty(eptr[-1], np.int64)
    fill = eptr[:-1].copy()
    for e in range(ne):
        for a in range(nen):
            elist[fill[elements[e, a]]] = e
            fill[elements[e, a]] += 1
    stamp = np.full(n_nodes, -1, np.int64)
    nptr = np.zeros(n_nodes + 1, np.int64)                # node → neighbour nodes (sorted)
    nbr = np.empty(eptr[-1] * nen, np.int64)
    at = 0
    for a in range(n_nodes):
        start = at
        for t in range(eptr[a], eptr[a + 1]):
            e = elist[t]
            for k in range(nen):
                b = elements[e, k]
                if stamp[b] != a:
                    stamp[b] = a
                    nbr[at] = b
                    at += 1
        nbr[start:at] = np.sort(nbr[start:at])
        nptr[a + 1] = at
    indptr = np.zeros(2 * n_nodes + 1, np.int64)
    for a in range(n_nodes):
        ln = 2 * (nptr[a + 1] - nptr[a])
        indptr[2 * a + 1] = indptr[2 * a] + ln
        indptr[2 * a + 2] = indptr[2 * a + 1] + ln
    indices = np.empty(indptr[-1], np.int64)
    for a in range(n_nodes):
        for i in range(2):
            o = indptr[2 * a + i]
            for t in range(nptr[a], nptr[a + 1]):
                indices[o + 2 * (t - nptr[a])] = 2 * nbr[t]
                indices[o + 2 * (t - nptr[a]) + 1] = 2 * nbr[t] + 1
    data = np.zeros(indptr[-1])
    pos = np.full(n_nodes, -1, np.int64)
    for e in range(ne):
        for a in range(nen):
            A = elements[e, a]
            for t in range(nptr[A], nptr[A + 1]):
                pos[nbr[t]] = t - nptr[A]
            for i in range(2):
                o = indptr[2 * A + i]
                for b in range(nen):
                    q = o + 2 * pos[elements[e, b]]
                    data[q] += Ke[e, 2 * a + i, 2 * b]
                    data[q + 1] += Ke[e, 2 * a + i, 2 * b + 1]
    return indptr, indices, data


@njit(cache=True)
def _stiffness_csr(geom, D, N, dN, w, axisym, thickness, elements, n_nodes):
    """Element matrices and their CSR sum in one compiled call (one cache load at start-up);
    ok False at a non-positive Jacobian."""
    Ke, ok = _element_matrices(geom, D, N, dN, w, axisym, thickness)
    if not ok:
        e = np.zeros(0, np.int64)
        return e, e, np.zeros(0), False
    indptr, indices, data = _assemble_csr(elements, Ke, n_nodes)
    return indptr, indices, data, True


def stiffness(mesh: Quad8Mesh, E: np.ndarray, nu: np.ndarray, axisym: bool,
              mask: np.ndarray | None = None, order: int = 3, compiled: bool = True) -> sp.csr_matrix:
    """Global stiffness (2N × 2N, N/mm) from per-element E (MPa) and ν.

    ``mask`` restricts assembly to a subset of elements (e.g. one region). Compiled
    (:func:`_element_matrices`, :func:`_assemble_csr`); :func:`stiffness_reference` is the
    batched numpy form it is tested against, and what ``compiled=False`` returns (no compiled
    code loaded: for a process that assembles once).
    """
    if not compiled:
        return stiffness_reference(mesh, E, nu, axisym, mask, order)
    sel = np.ones(mesh.n_elements, bool) if mask is None else np.asarray(mask, bool)
    _, w, N, dN = gauss_shape(order)
    D = elasticity(np.asarray(E, float)[sel], np.asarray(nu, float)[sel])
    thick = np.asarray(mesh.thickness, float)[sel] if not axisym else np.zeros(int(sel.sum()))
    indptr, indices, data, ok = _stiffness_csr(
        np.ascontiguousarray(mesh.geom[sel], float), np.ascontiguousarray(D), np.ascontiguousarray(N, float),
        np.ascontiguousarray(dN, float), np.ascontiguousarray(w, float), bool(axisym), thick,
        np.ascontiguousarray(mesh.elements[sel], np.int64), mesh.n_nodes)
    if not ok:
        raise ValueError("element with non-positive Jacobian (inverted or clockwise element)")
    n = 2 * mesh.n_nodes
    return sp.csr_matrix((data, indices, indptr), shape=(n, n))


def stiffness_reference(mesh: Quad8Mesh, E: np.ndarray, nu: np.ndarray, axisym: bool,
              mask: np.ndarray | None = None, order: int = 3) -> sp.csr_matrix:
    """:func:`stiffness` by batched numpy products (COO → CSR): its test reference."""
    sel = np.ones(mesh.n_elements, bool) if mask is None else np.asarray(mask, bool)
    geom = mesh.geom[sel]
    _, w, N, dN = gauss_shape(order)
    det, grad = kinematics(geom, dN)
    if np.any(det <= 0):
        raise ValueError("element with non-positive Jacobian (inverted or clockwise element)")
    B = strain_operator(geom, N, grad, axisym)
    D = elasticity(np.asarray(E, float)[sel], np.asarray(nu, float)[sel])
    if axisym:
        r = np.einsum("pa,ea->ep", N, geom[..., 0])
        wt = det * w[None, :] * 2 * np.pi * r
    else:
        wt = det * w[None, :] * mesh.thickness[sel][:, None]
    # Ke = Σ_p wt Bᵀ D B as batched matrix products (several times faster than one einsum)
    DB = np.matmul(D[:, None], B)                                   # (E, P, 4, 16)
    Bw = (B * wt[..., None, None]).transpose(0, 3, 1, 2).reshape(len(B), 16, -1)
    Ke = np.matmul(Bw, DB.reshape(len(B), -1, 16))                  # (E, 16, 16)
    dofs = element_dofs(mesh.elements[sel])
    rows = np.repeat(dofs, 16, axis=1).ravel()
    cols = np.tile(dofs, (1, 16)).ravel()
    n = 2 * mesh.n_nodes
    return sp.coo_matrix((Ke.ravel(), (rows, cols)), shape=(n, n)).tocsr()


def edge_weights(xy: np.ndarray, axisym: bool, thickness: np.ndarray | float = 1.0,
                 order: int = 4) -> np.ndarray:
    """∫ N_i dA of each node of 3-node edges (k, 3, 2) → (k, 3) in mm².

    dA = t ds (plane strain) or 2π r ds (axisymmetric). These are the consistent nodal
    weights of a uniform traction, and the tributary areas of node-to-node contact.
    """
    xi, w = gauss_1d(order)
    N, dN = line_shape(xi)
    x = np.einsum("pa,kai->kpi", N, xy)
    dx = np.einsum("pa,kai->kpi", dN, xy)
    ds = np.linalg.norm(dx, axis=-1)
    fac = 2 * np.pi * x[..., 0] if axisym else np.broadcast_to(np.asarray(thickness, float).reshape(-1, 1), ds.shape)
    return np.einsum("pa,kp,p->ka", N, ds * fac, w)


def traction_load(mesh: Quad8Mesh, edges: np.ndarray, traction, axisym: bool,
                  thickness=1.0) -> np.ndarray:
    """Nodal forces (N, 2) of a uniform traction vector (MPa) on edges given as node triples."""
    edges = np.asarray(edges, dtype=np.int64)
    W = edge_weights(mesh.nodes[edges], axisym, thickness)
    f = np.zeros((mesh.n_nodes, 2))
    t = np.asarray(traction, float)
    for k in range(3):
        np.add.at(f, edges[:, k], W[:, k, None] * t[None, :])
    return f


def pressure_load(mesh: Quad8Mesh, edges: np.ndarray, p: float, axisym: bool, thickness=1.0) -> np.ndarray:
    """Nodal forces (N, 2) of a normal pressure p (MPa, positive pushing into the body).

    Edges are node triples ordered counter-clockwise around the loaded body (body on the left).
    """
    edges = np.asarray(edges, dtype=np.int64)
    xy = mesh.nodes[edges]
    xi, w = gauss_1d(4)
    N, dN = line_shape(xi)
    x = np.einsum("pa,kai->kpi", N, xy)
    dx = np.einsum("pa,kai->kpi", dN, xy)
    inward = np.stack([-dx[..., 1], dx[..., 0]], axis=-1)  # left normal × |ds/dxi|
    fac = 2 * np.pi * x[..., 0] if axisym else np.asarray(thickness, float)
    fe = p * np.einsum("pa,kpi,kp,p->kai", N, inward, np.broadcast_to(fac, x.shape[:2]), w)
    f = np.zeros((mesh.n_nodes, 2))
    for k in range(3):
        np.add.at(f, edges[:, k], fe[:, k])
    return f


def boundary_edges(mesh: Quad8Mesh, mask: np.ndarray | None = None) -> np.ndarray:
    """Node triples of element edges used by one element only (within ``mask``)."""
    sel = np.ones(mesh.n_elements, bool) if mask is None else mask
    tri = mesh.elements[sel][:, EDGES].reshape(-1, 3)
    key = np.sort(tri[:, [0, 2]], axis=1)
    _, inv, cnt = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    return tri[cnt[inv.ravel()] == 1]


__all__ = ["stiffness", "edge_weights", "traction_load", "pressure_load", "boundary_edges",
           "kinematics", "strain_operator", "element_dofs", "shape"]
