"""Quadrature entries for regular and nearly singular (point, element) pairs.

A pair is integrated with a plain Gauss rule when the point is far from the element
(distance ≥ ``RHO_REG`` element lengths), a longer rule when it is moderately close, and a
graded subdivision (see :func:`~core.bem.quadrature.graded_breakpoints`) when closer than
``RHO_NEAR`` element lengths — so that interior points down to ~1e-3 element lengths from the
boundary are integrated to near round-off.
"""

from __future__ import annotations

import numpy as np

from .quadrature import gauss, graded_breakpoints

__all__ = ["quadrature_entries"]

N_REG, RHO_REG = 8, 1.0
N_NEAR, RHO_NEAR = 16, 0.3
N_SUB = 8


def quadrature_entries(disc, points, skip=None):
    """Flattened quadrature entries ``(point, element, ξ, weight)`` for all pairs.

    Parameters
    ----------
    disc : Discretisation
    points : (M, 2) array, mm
    skip : (M, E) bool array, optional
        Pairs to leave out (the singular ones, integrated elsewhere).

    Returns
    -------
    pid, eid, xi, w : arrays of equal length.  ``w`` is the weight in ξ (multiply by the
    element Jacobian for arc length).
    """
    xi_star, dist = disc.project(points)
    rho = dist / (2.0 * disc.jac[None, :])
    keep = np.ones(rho.shape, bool) if skip is None else ~skip
    out = []
    for mask, n in ((keep & (rho >= RHO_REG), N_REG), (keep & (rho < RHO_REG) & (rho >= RHO_NEAR), N_NEAR)):
        p, e = np.nonzero(mask)
        xg, wg = gauss(n)
        out.append((np.repeat(p, n), np.repeat(e, n), np.tile(xg, len(p)), np.tile(wg, len(p))))
    p, e = np.nonzero(keep & (rho < RHO_NEAR))
    if len(p):
        xg, wg = gauss(N_SUB)
        xs, ws, counts = [], [], []
        for pk, ek in zip(p.tolist(), e.tolist()):
            b = graded_breakpoints(xi_star[pk, ek], dist[pk, ek] / disc.jac[ek])
            half = 0.5 * np.diff(b)
            mid = 0.5 * (b[1:] + b[:-1])
            xs.append((mid[:, None] + half[:, None] * xg).ravel())
            ws.append((half[:, None] * wg).ravel())
            counts.append(xs[-1].size)
        counts = np.array(counts)
        out.append((np.repeat(p, counts), np.repeat(e, counts), np.concatenate(xs), np.concatenate(ws)))
    return tuple(np.concatenate(parts) for parts in zip(*out))
