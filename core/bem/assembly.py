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
from .kernels import kelvin_T, kelvin_U, kelvin_UT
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
    out = dict(p=p, e=e, xic=xic, a=a, ell0=ell0, shape_l=shape_l, xi=xi, wt0=wt0,
               shape_q=shape(xi), lg=np.log(1.0 / np.tile(eta_g, 2)), off=off, scal=scal,
               Nc=shape(xic), eye_off=0.5 * np.eye(2) * off[:, None, None],
               on_rows=np.arange(P)[~off], on_a=a[~off])
    if len(_SETUP_CACHE) > 64:
        _SETUP_CACHE.clear()
    _SETUP_CACHE[key] = out
    return out


def _singular_blocks(disc, nu, mu, c=None):
    """G and H blocks (P, 2, 2, 3) of the singular pairs (collocation point on the element)."""
    c = _singular_setup(disc) if c is None else c
    p, e, xic = c["p"], c["e"], c["xic"]
    cu = (3.0 - 4.0 * nu) / (8.0 * np.pi * mu * (1.0 - nu))
    P = len(p)
    jac = disc.jac[e]
    # log-weighted part of G: kernel cu·δ_ij·ln(1/η), only the shape functions vary
    glog = cu * np.einsum("ps,psa->pa", c["ell0"] * jac[:, None], c["shape_l"])
    # regular remainder on both sides
    xi = c["xi"]
    wt = c["wt0"] * jac[:, None]
    x, _, n = disc.geometry(e[:, None], xi)
    r = x - disc.colloc_points[p][:, None, :]
    U = kelvin_U(r, nu, mu)
    lg = cu * c["lg"]
    U[..., 0, 0] -= lg
    U[..., 1, 1] -= lg
    wn = wt[..., None] * c["shape_q"]  # (P, Q, 3)
    Q = xi.shape[1]
    G = np.matmul(U.reshape(P, Q, 4).transpose(0, 2, 1), wn).reshape(P, 2, 2, 3)
    G += np.eye(2)[None, :, :, None] * glog[:, None, None, :]
    H = np.matmul(kelvin_T(r, n, nu).reshape(P, Q, 4).transpose(0, 2, 1), wn).reshape(P, 2, 2, 3)
    # off-node collocation: CPV = ∫ [f − g(ξc)/(ξ−ξc)] dξ + g(ξc) ln((1−ξc)/(1+ξc)), plus ½δ_ij
    _, tc, nc = disc.geometry(e, xic)
    coef = (1.0 - 2.0 * nu) / (4.0 * np.pi * (1.0 - nu)) * (
        tc[:, :, None] * nc[:, None, :] - tc[:, None, :] * nc[:, :, None]
    )
    H += (coef * c["scal"][:, None, None] + c["eye_off"])[..., None] * c["Nc"][:, None, None, :]
    # node collocation: drop the node's own shape function (rigid-body identity later)
    H[c["on_rows"], :, :, c["on_a"]] = 0.0
    return G, H


def _to_nodes(loc, elem_nodes, n):
    """Element-local blocks (Nc, E, 8, 3) → matrices G, H (2·Nc, 2·n) over node columns."""
    nc = loc.shape[0]
    out = np.zeros((nc, 8, n))
    for a in range(3):  # for fixed a every node occurs at most once, so += is safe
        out[:, :, elem_nodes[:, a]] += loc[:, :, :, a].transpose(0, 2, 1)
    out = out.reshape(nc, 2, 2, 2, n).transpose(1, 0, 2, 4, 3).reshape(2, 2 * nc, 2 * n)
    return out[0], out[1]


def assemble_discretisation(disc: Discretisation, E: float, nu: float):
    """H and G (each (2N, 2N)) of a discretised boundary; see :func:`assemble`."""
    mu = E / (2.0 * (1.0 + nu))
    n = disc.n_nodes
    n_el = len(disc.elem_nodes)
    setup = _singular_setup(disc)
    sp, se = setup["p"], setup["e"]
    skip = np.zeros((n, n_el), bool)
    skip[sp, se] = True

    # element-local blocks: [G00, G01, G10, G11, H00, H01, H10, H11] × local node
    loc = np.zeros((n, n_el, 8, 3))
    # the kernel of every group in one pass (elementwise), then one reduction per group
    groups = quadrature_entries(disc, disc.colloc_points, skip)
    if groups:
        parts = [disc.rule_geometry(pe, xi, w) for pp, pe, xi, w in groups]
        rs = [(x - disc.colloc_points[pp][:, None, :]).reshape(-1, 2)
              for (pp, _, _, _), (x, _, _) in zip(groups, parts)]
        ns = [nrm.reshape(-1, 2) for _, nrm, _ in parts]
        K = kelvin_UT(np.concatenate(rs), np.concatenate(ns), nu, mu)
        q0 = 0
        for (pp, pe, _, _), (x, _, wn) in zip(groups, parts):
            P, Q = x.shape[:2]
            k = K[q0:q0 + P * Q].reshape(P, Q, 8)
            q0 += P * Q
            loc[pp, pe] = np.matmul(k.transpose(0, 2, 1), wn)
    gs, hs = _singular_blocks(disc, nu, mu, setup)
    loc[sp, se] = np.concatenate([gs.reshape(-1, 4, 3), hs.reshape(-1, 4, 3)], axis=1)
    G, H = _to_nodes(loc, disc.elem_nodes, n)

    # rigid-body identity for the diagonal blocks of node-collocated rows
    on = np.nonzero(disc.colloc_on_node)[0]
    H4 = H.reshape(n, 2, n, 2)
    H4[on, :, on, :] = -H4[on].sum(axis=2)  # own block is still zero when summed
    return H, G


def assemble(mesh, E: float, nu: float):
    """Collocation matrices ``(H, G)`` of ``mesh`` for Young's modulus E (MPa) and Poisson ratio nu.

    Internal, exposed for tests: ``H @ u == G @ t`` holds for the nodal x/y displacements u (mm)
    and tractions t (MPa) flattened node by node.
    """
    return assemble_discretisation(discretise(mesh), E, nu)
