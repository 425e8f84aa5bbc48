"""Assembly of the collocation matrices H and G of the direct BIE ``H u = G t``.

Row block ``p`` (rows 2p, 2p+1) is the equation collocated for node ``p`` (see
:mod:`hipstab.engines.bem.discretisation`); column block ``k`` multiplies the x/y displacement (H) or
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
from numba import njit

from .integration import element_point, kelvin_ut_point, regular_into, scatter_block
from .quadrature import gauss01, log_gauss

__all__ = ["assemble", "assemble_discretisation"]

N_LOG = 8
N_SING = 10


def _singular_pairs(disc: Discretisation):
    """Pairs (collocation row, element, ξc, own local node or −1) with the point on the element."""
    off = np.nonzero(~disc.colloc_on_node)[0]
    # node collocation: every element holding the node (two at a junction inside a segment)
    e_idx, a_idx = np.divmod(np.arange(disc.elem_nodes.size), 3)
    rows = disc.elem_nodes.ravel()
    on = disc.colloc_on_node[rows]
    # shared corners: row a is collocated at the corner, which also starts the first
    # element of the next segment (its node b there counts as a's own node)
    ca = np.array([a for a, _ in disc.corner_pairs], int)
    cb = np.array([b for _, b in disc.corner_pairs], int)
    ce = np.nonzero(disc.elem_nodes[:, 0][None, :] == cb[:, None])[1] if len(cb) else np.zeros(0, int)
    p_arr = np.concatenate([off, rows[on], ca])
    e_arr = np.concatenate([disc.colloc_elem[off], e_idx[on], ce])
    xi_arr = np.concatenate([disc.colloc_xi[off], a_idx[on] - 1.0, np.full(len(ca), -1.0)])
    a_arr = np.concatenate([np.full(len(off), -1), a_idx[on], np.zeros(len(ca), int)])
    return p_arr, e_arr, xi_arr, a_arr


_SETUP_CACHE: dict = {}


def _singular_setup(disc):
    """Everything of the singular pairs that depends only on the topology (element counts
    and shared corners), cached across meshes of the same layout (a moving front)."""
    plan = tuple((sl.stop - sl.start - 1) // 2 for sl in disc.segment_slices)
    key = (plan, disc.corner_pairs)
    hit = _SETUP_CACHE.get(key)
    if hit is not None:
        return hit
    p, e, xic, a = _singular_pairs(disc)
    eta_l, w_l = log_gauss(N_LOG)
    eta_g, w_g = gauss01(N_SING)
    P = len(p)
    sides = np.array([1.0, -1.0])
    ell0 = 1.0 - sides[None, :] * xic[:, None]  # (P, 2): length in ξ of the part on each side
    ell = np.where(ell0 > 0.0, ell0, 2.0)  # empty side: harmless points, zero weight
    xi_l = xic[:, None, None] + (sides[None, :] * ell)[..., None] * eta_l  # (P, 2, Ql)
    shape_l = np.einsum("q,psqa->psa", w_l, shape(xi_l))
    xi = (xic[:, None, None] + (sides[None, :] * ell)[..., None] * eta_g).reshape(P, -1)
    wt0 = (ell0[..., None] * w_g).reshape(P, -1)  # weight in ξ; × jac for arc length
    off = a < 0
    with np.errstate(divide="ignore"):
        logterm = np.where(off, np.log((1.0 - xic) / (1.0 + xic)), 0.0)
    subtracted = np.sum(wt0 / (xi - xic[:, None]), axis=1)  # the jacobian cancels
    scal = np.where(off, logterm - subtracted, 0.0)
    skip = np.zeros((disc.n_nodes, len(disc.elem_nodes)), bool)  # pairs left to these rules
    skip[p, e] = True
    out = dict(p=p, e=e, xic=xic, a=a, ell0=ell0, shape_l=shape_l, xi=xi, wt0=wt0,
               shape_q=shape(xi), lg=np.log(1.0 / np.tile(eta_g, 2)), off=off, scal=scal,
               Nc=shape(xic), skip=skip)
    if len(_SETUP_CACHE) > 64:
        _SETUP_CACHE.clear()
    _SETUP_CACHE[key] = out
    return out


@njit(cache=True)
def _singular_into(G, H, colloc, table, jac, elem_nodes, p_idx, e_idx, xic, a_idx, ell0, shape_l,
                   xi, wt0, shape_q, lg, scal, Nc, off, nu, mu):
    """Add the G and H blocks of the singular pairs (collocation point on the element)."""
    cu = (3.0 - 4.0 * nu) / (8.0 * np.pi * mu * (1.0 - nu))
    cpv = (1.0 - 2.0 * nu) / (4.0 * np.pi * (1.0 - nu))
    blk = np.empty((8, 3))
    for k in range(p_idx.size):
        p, e = p_idx[k], e_idx[k]
        J = jac[e]
        px, py = colloc[p, 0], colloc[p, 1]
        blk[:] = 0.0
        # log-weighted part of G: kernel cu·δ_ij·ln(1/η), only the shape functions vary
        for a in range(3):
            g = cu * J * (ell0[k, 0] * shape_l[k, 0, a] + ell0[k, 1] * shape_l[k, 1, a])
            blk[0, a] += g
            blk[3, a] += g
        # regular remainder on both sides
        for q in range(xi.shape[1]):
            x, y, nx, ny = element_point(table, e, xi[k, q])
            k8 = kelvin_ut_point(x - px, y - py, nx, ny, nu, mu)
            w = wt0[k, q] * J
            for c in range(8):
                kc = k8[c] - (cu * lg[q] if c == 0 or c == 3 else 0.0)
                for a in range(3):
                    blk[c, a] += kc * w * shape_q[k, q, a]
        if off[k]:
            # off-node collocation: CPV = ∫ [f − g(ξc)/(ξ−ξc)] dξ + g(ξc) ln((1−ξc)/(1+ξc)), + ½δ_ij
            _, _, nx, ny = element_point(table, e, xic[k])
            tx, ty = -ny, nx
            anti = cpv * (tx * ny - ty * nx) * scal[k]  # coef[0, 1] = −coef[1, 0]
            for a in range(3):
                blk[4, a] += 0.5 * Nc[k, a]
                blk[7, a] += 0.5 * Nc[k, a]
                blk[5, a] += anti * Nc[k, a]
                blk[6, a] -= anti * Nc[k, a]
        # node collocation: the node's own shape function is left out of H (rigid-body
        # identity below)
        scatter_block(G, H, p, elem_nodes[e], blk, -1 if off[k] else a_idx[k])


@njit(cache=True)
def _rigid_body_diagonal(H, on_node):
    """Diagonal blocks of node-collocated rows from the rigid-body identity (row sums 0)."""
    M, n = H.shape[0] // 2, H.shape[1] // 2
    for p in range(M):
        if on_node[p]:  # own block is still zero when summed
            for i in range(2):
                for j in range(2):
                    acc = 0.0
                    for k in range(n):
                        acc += H[2 * p + i, 2 * k + j]
                    H[2 * p + i, 2 * p + j] = -acc


def assemble_discretisation(disc: Discretisation, E: float, nu: float):
    """H and G (each (2N, 2N)) of a discretised boundary; see :func:`assemble`."""
    mu = E / (2.0 * (1.0 + nu))
    n = disc.n_nodes
    setup = _singular_setup(disc)
    sp, se = setup["p"], setup["e"]

    G = np.zeros((2 * n, 2 * n))
    H = np.zeros((2 * n, 2 * n))
    regular_into(G, H, disc, disc.colloc_points, setup["skip"], nu, mu)
    c = setup
    _singular_into(G, H, disc.colloc_points, disc.table, disc.jac, disc.elem_nodes, sp, se,
                   c["xic"], c["a"], c["ell0"], c["shape_l"], c["xi"], c["wt0"], c["shape_q"],
                   c["lg"], c["scal"], c["Nc"], c["off"], float(nu), float(mu))
    _rigid_body_diagonal(H, disc.colloc_on_node)
    return H, G


def assemble(mesh, E: float, nu: float):
    """Collocation matrices ``(H, G)`` of ``mesh`` for Young's modulus E (MPa) and Poisson ratio nu.

    Internal, exposed for tests: ``H @ u == G @ t`` holds for the nodal x/y displacements u (mm)
    and tractions t (MPa) flattened node by node.
    """
    return assemble_discretisation(discretise(mesh), E, nu)
