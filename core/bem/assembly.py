"""Assembly of the collocation matrices H and G of the direct BIE ``H u = G t``.

Row block ``p`` (rows 2p, 2p+1) is the equation collocated for node ``p`` (see
:mod:`core.bem.discretisation`); column block ``k`` multiplies the x/y displacement (H) or
traction (G) of node ``k``.

Singular integrals (the collocation point on the element):

* G, weakly singular ``ln r``: the element is split at the collocation point and each part
  integrated with the log-weighted Gauss rule for ``ln(1/η)`` plus Gauss–Legendre for the
  smooth remainder.
* H at a collocation point on a node: the shape functions of the other nodes vanish there,
  so their integrands are regular; the node's own 2×2 block (including the free term) comes
  from the rigid-body identity (each row of H sums to zero over the x or y columns).
* H at an end-node collocation point inside the element (ξ = ±2/3): the Cauchy principal
  value is computed directly by subtracting the ``1/(ξ−ξc)`` part analytically, plus the free
  term ½δ_ij of a smooth boundary point.  Its rigid-body row sum is then a check, not a
  definition (see the tests).
"""

from __future__ import annotations

import numpy as np

from .discretisation import Discretisation, discretise, shape
from .integration import quadrature_entries
from .kernels import kelvin_T, kelvin_U
from .quadrature import gauss01, log_gauss

__all__ = ["assemble", "assemble_discretisation"]

N_LOG = 8
N_SING = 10


def _scatter(n_rows, n_cols, pid, nodes3, block):
    """Sum ``block[K, i, j, a]`` into a (2·n_rows, 2·n_cols) matrix."""
    rows = 2 * pid[:, None, None, None] + np.arange(2)[None, :, None, None]
    cols = 2 * nodes3[:, None, None, :] + np.arange(2)[None, None, :, None]
    flat = (rows * (2 * n_cols) + cols).ravel()
    blk = np.broadcast_to(block, (len(pid), 2, 2, 3)).ravel()
    return np.bincount(flat, blk, minlength=4 * n_rows * n_cols).reshape(2 * n_rows, 2 * n_cols)


def _singular_pairs(disc: Discretisation):
    """Pairs (collocation row, element, ξc, own local node or −1) with the point on the element."""
    p_list, e_list, xi_list, a_list = [], [], [], []
    n_el = len(disc.elem_nodes)
    for p in range(disc.n_nodes):
        if not disc.colloc_on_node[p]:
            p_list.append(p)
            e_list.append(disc.colloc_elem[p])
            xi_list.append(disc.colloc_xi[p])
            a_list.append(-1)
    # node collocation: every element holding the node
    e_idx, a_idx = np.divmod(np.arange(3 * n_el), 3)
    rows = disc.elem_nodes[e_idx, a_idx]
    on = disc.colloc_on_node[rows]
    p_arr = np.concatenate([np.array(p_list, int), rows[on]])
    e_arr = np.concatenate([np.array(e_list, int), e_idx[on]])
    xi_arr = np.concatenate([np.array(xi_list, float), a_idx[on] - 1.0])
    a_arr = np.concatenate([np.array(a_list, int), a_idx[on]])
    return p_arr, e_arr, xi_arr, a_arr


def _singular_blocks(disc, p, e, xic, a, nu, mu):
    """G and H contributions of the singular pairs, as per-entry blocks (K, 2, 2, 3)."""
    cu = (3.0 - 4.0 * nu) / (8.0 * np.pi * mu * (1.0 - nu))
    eta_l, w_l = log_gauss(N_LOG)
    eta_g, w_g = gauss01(N_SING)
    jac = disc.jac[e]
    xc = disc.colloc_points[p]
    g_parts, h_parts, idx_parts = [], [], []
    for sigma in (1.0, -1.0):
        ell = 1.0 - sigma * xic  # length in ξ of the part on this side
        wlen = ell * jac
        ell = np.where(ell > 0.0, ell, 2.0)  # empty side: harmless points, zero weight
        # log-weighted part of G: kernel cu·δ_ij·ln(1/η)
        xi = xic[:, None] + sigma * ell[:, None] * eta_l
        wt = wlen[:, None] * w_l
        g = wt[..., None, None, None] * cu * np.eye(2)[None, None, :, :, None] * shape(xi)[:, :, None, None, :]
        g_parts.append(g.reshape(-1, 2, 2, 3))
        h_parts.append(np.zeros_like(g_parts[-1]))
        idx_parts.append(np.repeat(np.arange(len(p)), N_LOG))
        # regular part on this side
        xi = xic[:, None] + sigma * ell[:, None] * eta_g
        wt = wlen[:, None] * w_g
        x, t, n = disc.geometry(e[:, None], xi)
        r = x - xc[:, None, :]
        u = kelvin_U(r, nu, mu) - (cu * np.log(1.0 / eta_g))[None, :, None, None] * np.eye(2)
        N = shape(xi)
        g = wt[..., None, None, None] * u[..., None] * N[:, :, None, None, :]
        tk = kelvin_T(r, n, nu)
        h = tk[..., None] * N[:, :, None, None, :]
        # off-node collocation: subtract the 1/(ξ−ξc) part of the CPV
        _, tc, nc = disc.geometry(e, xic)
        coef = (1.0 - 2.0 * nu) / (4.0 * np.pi * (1.0 - nu)) * (
            tc[:, :, None] * nc[:, None, :] - tc[:, None, :] * nc[:, :, None]
        )
        Nc = shape(xic)
        sub = coef[:, None, :, :, None] * Nc[:, None, None, None, :] / ((xi - xic[:, None]) * jac[:, None])[..., None, None, None]
        off = (a < 0)[:, None, None, None, None]
        h = np.where(off, h - sub, h)
        # node collocation: drop the node's own shape function (rigid-body identity later)
        own = (np.arange(3)[None, :] == a[:, None])[:, None, None, None, :]
        h = np.where(own, 0.0, h) * wt[..., None, None, None]
        g_parts.append(g.reshape(-1, 2, 2, 3))
        h_parts.append(h.reshape(-1, 2, 2, 3))
        idx_parts.append(np.repeat(np.arange(len(p)), N_SING))
    # analytic CPV and free term for the off-node pairs (one entry per pair)
    _, tc, nc = disc.geometry(e, xic)
    coef = (1.0 - 2.0 * nu) / (4.0 * np.pi * (1.0 - nu)) * (
        tc[:, :, None] * nc[:, None, :] - tc[:, None, :] * nc[:, :, None]
    )
    with np.errstate(divide="ignore"):
        logterm = np.where(a < 0, np.log((1.0 - xic) / (1.0 + xic)), 0.0)
    Nc = shape(xic)
    h = (coef * logterm[:, None, None] + 0.5 * np.eye(2))[..., None] * Nc[:, None, None, :]
    h = np.where((a < 0)[:, None, None, None], h, 0.0)
    g_parts.append(np.zeros_like(h))
    h_parts.append(h)
    idx_parts.append(np.arange(len(p)))
    idx = np.concatenate(idx_parts)
    return idx, np.concatenate(g_parts), np.concatenate(h_parts)


def assemble_discretisation(disc: Discretisation, E: float, nu: float):
    """H and G (each (2N, 2N)) of a discretised boundary; see :func:`assemble`."""
    mu = E / (2.0 * (1.0 + nu))
    n = disc.n_nodes
    sp, se, sxi, sa = _singular_pairs(disc)
    skip = np.zeros((n, len(disc.elem_nodes)), bool)
    skip[sp, se] = True

    pid, eid, xi, w = quadrature_entries(disc, disc.colloc_points, skip)
    x, _, nrm = disc.geometry(eid, xi)
    r = x - disc.colloc_points[pid]
    wj = (w * disc.jac[eid])[:, None, None, None]
    N = shape(xi)[:, None, None, :]
    nodes3 = disc.elem_nodes[eid]
    G = _scatter(n, n, pid, nodes3, wj * kelvin_U(r, nu, mu)[..., None] * N)
    H = _scatter(n, n, pid, nodes3, wj * kelvin_T(r, nrm, nu)[..., None] * N)

    k, gs, hs = _singular_blocks(disc, sp, se, sxi, sa, nu, mu)
    G += _scatter(n, n, sp[k], disc.elem_nodes[se[k]], gs)
    H += _scatter(n, n, sp[k], disc.elem_nodes[se[k]], hs)

    # rigid-body identity for the diagonal blocks of node-collocated rows
    on = np.nonzero(disc.colloc_on_node)[0]
    rows = (2 * on[:, None] + np.arange(2)).ravel()
    Hr = H[rows].reshape(len(on), 2, n, 2)
    diag = -Hr.sum(axis=2)  # (P, 2 [i], 2 [j]); own block is still zero
    H[rows[:, None], (2 * np.repeat(on, 2)[:, None] + np.arange(2))] = diag.reshape(-1, 2)
    return H, G


def assemble(mesh, E: float, nu: float):
    """Collocation matrices ``(H, G)`` of ``mesh`` for Young's modulus E (MPa) and Poisson ratio nu.

    Internal, exposed for tests: ``H @ u == G @ t`` holds for the nodal x/y displacements u (mm)
    and tractions t (MPa) flattened node by node.
    """
    return assemble_discretisation(discretise(mesh), E, nu)
