"""Naive reference assembly of H and G, entry by entry with adaptive quadrature (scipy.quad).

For verification and benchmarking only; the engine never uses it.  It shares the
discretisation (nodes, elements, collocation points) and the kernels with the fast
assembly, but none of its quadrature: every (collocation point, element, node, i, j)
entry is one :func:`scipy.integrate.quad` call, split at the collocation point; the Cauchy
principal value of the off-node collocation rows uses quad's ``weight="cauchy"`` rule
(QAWC) instead of the analytic singularity subtraction of :mod:`hipstab.engines.bem.assembly`.
Slow: seconds for a handful of elements.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import quad

from .discretisation import Discretisation, discretise, shape
from .kernels import kelvin_T, kelvin_U

__all__ = ["assemble_reference"]


def assemble_reference(mesh, E: float, nu: float, epsabs: float = 1e-13, epsrel: float = 1e-12):
    """H and G like :func:`hipstab.engines.bem.assembly.assemble`, by brute-force adaptive quadrature."""
    disc: Discretisation = discretise(mesh)
    mu = E / (2.0 * (1.0 + nu))
    n = disc.n_nodes
    H = np.zeros((2 * n, 2 * n))
    G = np.zeros((2 * n, 2 * n))
    opts = dict(epsabs=epsabs, epsrel=epsrel, limit=200)

    def field(e, xi, xc):
        x, _, nn = disc.geometry(np.array([e]), np.array([float(xi)]))
        return x[0] - xc, nn[0]

    partner = dict(disc.corner_pairs)  # shared corner: row a owns the copy b as well
    for p in range(n):
        xc = disc.colloc_points[p]
        own = {p, partner.get(p, p)}
        for e, nodes3 in enumerate(disc.elem_nodes):
            jac = disc.jac[e]
            held = [k for k in range(3) if nodes3[k] in own]
            if disc.colloc_elem[p] == e:
                xic = disc.colloc_xi[p]
            elif held and disc.colloc_on_node[p]:
                xic = float(held[0] - 1)
            else:
                xic = None
            pts = None if xic is None or abs(xic) == 1.0 else [xic]
            for a in range(3):
                for i in range(2):
                    for j in range(2):
                        def fu(xi):
                            r, _ = field(e, xi, xc)
                            return kelvin_U(r, nu, mu)[i, j] * shape(xi)[a] * jac

                        def ft(xi):
                            r, nn = field(e, xi, xc)
                            return kelvin_T(r, nn, nu)[i, j] * shape(xi)[a] * jac

                        row, col = 2 * p + i, 2 * nodes3[a] + j
                        G[row, col] += quad(fu, -1, 1, points=pts, **opts)[0]
                        if xic is None:
                            H[row, col] += quad(ft, -1, 1, **opts)[0]
                        elif disc.colloc_on_node[p]:
                            if nodes3[a] not in own:  # own block from the rigid-body identity below
                                H[row, col] += quad(ft, -1, 1, points=pts, **opts)[0]
                        else:
                            cpv = quad(lambda xi: ft(xi) * (xi - xic), -1, 1, weight="cauchy", wvar=xic, **opts)[0]
                            H[row, col] += cpv + 0.5 * (i == j) * shape(xic)[a]  # + free term
    for p in np.nonzero(disc.colloc_on_node)[0]:
        rows = slice(2 * p, 2 * p + 2)
        H[rows, 2 * p: 2 * p + 2] = -H[rows].reshape(2, n, 2).sum(axis=1)
    return H, G
