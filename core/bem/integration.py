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

__all__ = ["quadrature_entries", "quadrature_flat"]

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


def quadrature_flat(disc, points, skip=None, projection=None):
    """All quadrature points of all (point, element) pairs in one flat list.

    Same rules as :func:`quadrature_entries` (same tiers, same graded subdivisions, padding
    dropped), but concatenated so that kernels are evaluated in one vectorised pass.

    Returns
    -------
    ``(pair_p, pair_e, starts, entry_p, entry_e, xi, w)``: the pairs (P,), the index of
    each pair's first entry in the flat arrays (P,) — entries of one pair are contiguous,
    pairs in the order of ``pair_p``/``pair_e`` — and per entry (T,) the point, the
    element, ξ and the weight in ξ.
    """
    xi_star, dist = disc.project(points) if projection is None else projection
    rho = dist / (2.0 * disc.jac[None, :])
    if skip is not None:
        rho = np.where(skip, -1.0, rho)
    # tier index per pair: 0..len(TIERS)-1 regular, len(TIERS) graded, -1 skipped
    bounds = np.array([lower for lower, _ in TIERS])
    tier = np.searchsorted(-bounds, -rho, side="left")  # rho >= bounds[k] → tier ≤ k
    if skip is not None:
        tier = np.where(skip, -1, tier)
    pp_all, pe_all, xi_all, w_all, cnt_all = [], [], [], [], []
    for k, (_, n) in enumerate(TIERS):
        p, e = np.nonzero(tier == k)
        if len(p):
            xg, wg = gauss(n)
            pp_all.append(p)
            pe_all.append(e)
            xi_all.append(np.tile(xg, len(p)))
            w_all.append(np.tile(wg, len(p)))
            cnt_all.append(np.full(len(p), n))
    p, e = np.nonzero(tier == len(TIERS))
    if len(p):
        xg, wg = gauss(N_SUB)
        delta = (dist[p, e] / disc.jac[e]).tolist()
        cuts = [graded_breakpoints(xs, dl, as_list=True) for xs, dl in zip(xi_star[p, e].tolist(), delta)]
        lens = np.array([len(c) for c in cuts])
        b = np.concatenate(cuts)
        first = np.r_[0, np.cumsum(lens)[:-1]]
        lo = np.delete(b, first + lens - 1)   # interval starts: each pair's cuts but its last
        hi = np.delete(b, first)              # interval ends: each pair's cuts but its first
        n_int = lens - 1
        half = 0.5 * (hi - lo)
        mid = 0.5 * (hi + lo)
        pp_all.append(p)
        pe_all.append(e)
        xi_all.append((mid[:, None] + half[:, None] * xg).ravel())
        w_all.append((half[:, None] * wg).ravel())
        cnt_all.append(n_int * N_SUB)
    if not pp_all:
        z = np.zeros(0, int)
        return z, z, z, z, z, np.zeros(0), np.zeros(0)
    pair_p = np.concatenate(pp_all)
    pair_e = np.concatenate(pe_all)
    cnt = np.concatenate(cnt_all)
    starts = np.r_[0, np.cumsum(cnt)[:-1]]
    return (pair_p, pair_e, starts, np.repeat(pair_p, cnt), np.repeat(pair_e, cnt),
            np.concatenate(xi_all), np.concatenate(w_all))
