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

TIERS = ((6.0, 4), (2.5, 6), (1.0, 8), (0.3, 16))  # (min distance / element length, Gauss points)
N_SUB = 8  # Gauss points per subinterval of a graded subdivision


def quadrature_entries(disc, points, skip=None):
    """Quadrature rules for all (point, element) pairs, grouped by rule length.

    Parameters
    ----------
    disc : Discretisation
    points : (M, 2) array, mm
    skip : (M, E) bool array, optional
        Pairs to leave out (the singular ones, integrated elsewhere).

    Returns
    -------
    list of ``(pair_p, pair_e, xi, w)``: per group, the point and element indices (P,) of
    its pairs and their rule: ``xi``, ``w`` of shape (Q,) when the group shares one rule
    (so element geometry can be evaluated once per element), else (P, Q).  ``w`` is the
    weight in ξ (multiply by the element Jacobian for arc length); padding entries of
    graded rules have zero weight.
    """
    xi_star, dist = disc.project(points)
    rho = dist / (2.0 * disc.jac[None, :])
    keep = np.ones(rho.shape, bool) if skip is None else ~skip
    groups = []
    upper = np.inf
    for lower, n in TIERS:
        p, e = np.nonzero(keep & (rho >= lower) & (rho < upper))
        upper = lower
        if len(p):
            xg, wg = gauss(n)
            groups.append((p, e, xg, wg))
    p, e = np.nonzero(keep & (rho < upper))
    if len(p):
        xg, wg = gauss(N_SUB)
        delta = (dist[p, e] / disc.jac[e]).tolist()
        cuts = [graded_breakpoints(xs, dl, as_list=True) for xs, dl in zip(xi_star[p, e].tolist(), delta)]
        width = max(len(c) for c in cuts)
        b = np.array([c + [c[-1]] * (width - len(c)) for c in cuts])  # pad: empty intervals
        half = 0.5 * np.diff(b, axis=1)
        mid = 0.5 * (b[:, 1:] + b[:, :-1])
        xi = (mid[..., None] + half[..., None] * xg).reshape(len(p), -1)
        w = (half[..., None] * wg).reshape(len(p), -1)
        groups.append((p, e, xi, w))
    return groups
