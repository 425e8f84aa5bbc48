"""Regular and nearly singular (point, element) integrals, compiled with numba.

A pair is integrated by the tier of its distance ρ (in element lengths) from the closest
point of the element (:data:`TIERS`): 4 Gauss points at ρ ≥ 6, 6 at ρ ≥ 2.5, 8 at ρ ≥ 1,
16 at ρ ≥ 0.3, and closer a graded subdivision (see
:func:`~hipstab.engines.bem.quadrature.graded_breakpoints`) with 8 points per subinterval — so that
interior points down to ~1e-3 element lengths from the boundary are integrated to near
round-off.

Two consumers, each one compiled loop over all pairs (the BEM meshes here are small, so
the cost is per-call overhead, not flops; numpy's per-array calls dominated before):

* :func:`regular_into` — the U and T integrals against each shape function, added into
  G and H (pairs flagged singular are skipped, integrated elsewhere);
* :func:`interior_stress` — the interior stress of the Somigliana identity, with the
  uniform state of each point's nearest boundary point subtracted (see
  :meth:`hipstab.engines.bem.Solution.stress_at`).

Element geometry is the exact map of :mod:`.discretisation` (table rows: base x/y, lin
x/y, radius, θ0, Δθ, ½·radius·Δθ/J, ½·lin/J), kernels are those of :mod:`.kernels`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .quadrature import MAX_BREAKPOINTS, gauss, graded_into

__all__ = ["TIERS", "N_SUB", "regular_into", "scatter_block", "interior_stress", "nearest_boundary",
           "element_point", "kelvin_ut_point", "somigliana_point"]

TIERS = ((6.0, 4), (2.5, 6), (1.0, 8), (0.3, 16))  # (min distance / element length, Gauss points)
N_SUB = 8  # Gauss points per subinterval of a graded subdivision


def _rule_tables():
    """Concatenated Gauss rules of the tiers, their offsets and sizes, the graded rule."""
    xs = [gauss(n)[0] for _, n in TIERS]
    ws = [gauss(n)[1] for _, n in TIERS]
    sizes = np.array([n for _, n in TIERS], np.int64)
    offsets = np.r_[0, np.cumsum(sizes)[:-1]].astype(np.int64)
    lower = np.array([lo for lo, _ in TIERS])
    xg, wg = gauss(N_SUB)
    return (lower, np.concatenate(xs), np.concatenate(ws), offsets, sizes,
            np.ascontiguousarray(xg), np.ascontiguousarray(wg))


_RULES = _rule_tables()


@njit(cache=True, inline="always")
def element_point(table, e, xi):
    """Point (x, y) and unit normal (nx, ny) of element ``e`` at ξ."""
    s = 0.5 * (xi + 1.0)
    th = table[5, e] + s * table[6, e]
    c, sn = math.cos(th), math.sin(th)
    x = table[0, e] + table[4, e] * c + s * table[2, e]
    y = table[1, e] + table[4, e] * sn + s * table[3, e]
    tx = table[8, e] - table[7, e] * sn
    ty = table[9, e] + table[7, e] * c
    return x, y, ty, -tx


@njit(cache=True, inline="always")
def _project(table, e, px, py):
    """Closest point of element ``e`` to (px, py): its ξ and the distance (mm)."""
    qx, qy = px - table[0, e], py - table[1, e]
    if table[4, e] == 0.0:  # line
        lx, ly = table[2, e], table[3, e]
        s = (qx * lx + qy * ly) / (lx * lx + ly * ly)
    else:  # arc: angle relative to the element's mid angle, wrapped to (−π, π]
        mid = table[5, e] + 0.5 * table[6, e]
        s = 0.5 + ((math.atan2(qy, qx) - mid + math.pi) % (2.0 * math.pi) - math.pi) / table[6, e]
    xi = 2.0 * min(max(s, 0.0), 1.0) - 1.0
    x, y, _, _ = element_point(table, e, xi)
    return xi, math.hypot(x - px, y - py)


@njit(cache=True)
def nearest_boundary(points, table):
    """Per point the closest element and its ξ there: (element (M,), ξ (M,))."""
    M, E = points.shape[0], table.shape[1]
    elem = np.zeros(M, np.int64)
    xis = np.zeros(M)
    for p in range(M):
        best = np.inf
        for e in range(E):
            xi, d = _project(table, e, points[p, 0], points[p, 1])
            if d < best:
                best, elem[p], xis[p] = d, e, xi
    return elem, xis


@njit(cache=True)
def tier_geometry(table, jac, gx, gw):
    """Points, normals (E, Q, 2) and weighted shape functions ``w·J·N`` (E, Q, 3) of every
    element at the concatenated Gauss points ``gx`` (weights ``gw``) of the tiers."""
    E, Q = table.shape[1], gx.size
    x = np.empty((E, Q, 2))
    nrm = np.empty((E, Q, 2))
    wn = np.empty((E, Q, 3))
    for e in range(E):
        for q in range(Q):
            xi = gx[q]
            x[e, q, 0], x[e, q, 1], nrm[e, q, 0], nrm[e, q, 1] = element_point(table, e, xi)
            w = gw[q] * jac[e]
            wn[e, q, 0] = 0.5 * xi * (xi - 1.0) * w
            wn[e, q, 1] = (1.0 - xi * xi) * w
            wn[e, q, 2] = 0.5 * xi * (xi + 1.0) * w
    return x, nrm, wn


@njit(cache=True)
def kelvin_ut_point(rx, ry, nx, ny, nu, mu):
    """U00, U01, U10, U11, T00, T01, T10, T11 at one (r = x − p, n): see :mod:`.kernels`."""
    r2 = rx * rx + ry * ry
    inv = 1.0 / r2
    rxx, ryy, rxy = rx * rx * inv, ry * ry * inv, rx * ry * inv
    cu = 1.0 / (8.0 * math.pi * mu * (1.0 - nu))
    diag = (-0.5 * (3.0 - 4.0 * nu)) * math.log(r2)
    a = 1.0 - 2.0 * nu
    ct = (-1.0 / (4.0 * math.pi * (1.0 - nu))) * inv
    crn = ct * (rx * nx + ry * ny)
    anti = (ct * a) * (rx * ny - ry * nx)
    off = 2.0 * crn * rxy
    return (cu * (diag + rxx), cu * rxy, cu * rxy, cu * (diag + ryy),
            crn * (a + 2.0 * rxx), off - anti, off + anti, crn * (a + 2.0 * ryy))


@njit(cache=True, inline="always")
def _add_ut(blk, table, e, xi, wj, px, py, nu, mu):
    x, y, nx, ny = element_point(table, e, xi)
    k = kelvin_ut_point(x - px, y - py, nx, ny, nu, mu)
    n0 = 0.5 * xi * (xi - 1.0) * wj
    n1 = (1.0 - xi * xi) * wj
    n2 = 0.5 * xi * (xi + 1.0) * wj
    for c in range(8):
        blk[c, 0] += k[c] * n0
        blk[c, 1] += k[c] * n1
        blk[c, 2] += k[c] * n2


@njit(cache=True, inline="always")
def scatter_block(G, H, p, nodes3, blk, skip_h_node):
    """Add a pair's block ``blk`` (8 [U00…U11, T00…T11], 3 [local node]) into the rows of
    collocation point ``p`` and the columns of the element's nodes ``nodes3`` (H of local
    node ``skip_h_node`` left out; −1: none)."""
    for a in range(3):
        col = 2 * nodes3[a]
        for i in range(2):
            for j in range(2):
                G[2 * p + i, col + j] += blk[2 * i + j, a]
                if a != skip_h_node:
                    H[2 * p + i, col + j] += blk[4 + 2 * i + j, a]


@njit(cache=True, inline="always")
def _tier(table, jac, e, px, py, lower):
    """The tier of the pair (point (px, py), element ``e``) by its distance: the index of its
    regular Gauss rule, or −1 for a graded subdivision; and the closest ξ and distance (mm)."""
    xi_star, dist = _project(table, e, px, py)
    rho = dist / (2.0 * jac[e])
    for k in range(lower.size):
        if rho >= lower[k]:
            return k, xi_star, dist
    return -1, xi_star, dist


@njit(cache=True, inline="always")
def _graded_rule(xs, ws, buf, J, xi_star, dist, sx, sw):
    """Points ξ (into ``xs``) and arc-length weights (× J, into ``ws``) of the graded
    subdivision about ``xi_star`` for a point at ``dist`` (mm); returns their count."""
    nb = graded_into(buf, xi_star, dist / J, 1.0)
    n = 0
    for i in range(nb - 1):
        half = 0.5 * (buf[i + 1] - buf[i])
        mid = 0.5 * (buf[i + 1] + buf[i])
        for q in range(sx.size):
            xs[n] = mid + half * sx[q]
            ws[n] = half * sw[q] * J
            n += 1
    return n


@njit(cache=True)
def _regular_into(G, H, points, skip, table, jac, elem_nodes, nu, mu,
                  lower, gx, gw, goff, gsize, sx, sw):
    M, E = points.shape[0], table.shape[1]
    # geometry and weighted shape functions of every element at the regular tiers' points
    rule_x, rule_n, rule_wn = tier_geometry(table, jac, gx, gw)
    blk = np.empty((8, 3))
    buf = np.empty(MAX_BREAKPOINTS)
    xs = np.empty(MAX_BREAKPOINTS * sx.size)
    ws = np.empty(MAX_BREAKPOINTS * sx.size)
    for p in range(M):
        px, py = points[p, 0], points[p, 1]
        for e in range(E):
            if skip[p, e]:
                continue
            k, xi_star, dist = _tier(table, jac, e, px, py, lower)
            blk[:] = 0.0
            if k >= 0:
                for q in range(goff[k], goff[k] + gsize[k]):
                    k8 = kelvin_ut_point(rule_x[e, q, 0] - px, rule_x[e, q, 1] - py,
                                         rule_n[e, q, 0], rule_n[e, q, 1], nu, mu)
                    for c in range(8):
                        for a in range(3):
                            blk[c, a] += k8[c] * rule_wn[e, q, a]
            else:
                for q in range(_graded_rule(xs, ws, buf, jac[e], xi_star, dist, sx, sw)):
                    _add_ut(blk, table, e, xs[q], ws[q], px, py, nu, mu)
            scatter_block(G, H, p, elem_nodes[e], blk, -1)


def regular_into(G, H, disc, points, skip, nu, mu):
    """Add the U (to G) and T (to H) integrals of every non-skipped (point, element) pair.

    Parameters
    ----------
    G, H : (2M, 2N) arrays, modified in place: row 2p + i is the equation of point p for
        unit-load direction i, column 2k + j the x/y component j of node k
    disc : Discretisation
    points : (M, 2) array, mm
    skip : (M, E) bool array
        Pairs to leave out (the singular ones, integrated elsewhere).
    nu, mu : Poisson ratio, shear modulus (MPa)
    """
    _regular_into(G, H, np.ascontiguousarray(points, float), np.ascontiguousarray(skip),
                  disc.table, disc.jac, disc.elem_nodes, float(nu), float(mu), *_RULES)


@njit(cache=True, inline="always")
def _somigliana_component(ti, tj, ei, ej, ui, uj, ni, nj, dg, te, ue, un, drdn, a, cd, cs, nu):
    """One stress component ij of ``D t − S u`` (``dg`` = δ_ij; e = r/|r|)."""
    eiej = ei * ej
    d = cd * (a * (ti * ej + tj * ei - dg * te) + 2.0 * eiej * te)
    s = cs * (
        2.0 * drdn * (a * dg * ue + nu * (ui * ej + uj * ei) - 4.0 * eiej * ue)
        + 2.0 * nu * (ni * ej + nj * ei) * ue
        + a * (2.0 * un * eiej + nj * ui + ni * uj)
        - (1.0 - 4.0 * nu) * un * dg
    )
    return d - s


@njit(cache=True)
def somigliana_point(rx, ry, nx, ny, tx, ty, ux, uy, nu, mu):
    """``Σ_k D_kij t_k − S_kij u_k`` (xx, yy, xy) at one field point: see :mod:`.kernels`."""
    r2 = rx * rx + ry * ry
    rr = math.sqrt(r2)
    ex, ey = rx / rr, ry / rr
    a = 1.0 - 2.0 * nu
    cd = 1.0 / (4.0 * math.pi * (1.0 - nu) * rr)
    cs = mu / (2.0 * math.pi * (1.0 - nu) * r2)
    te = tx * ex + ty * ey
    ue = ux * ex + uy * ey
    un = ux * nx + uy * ny
    drdn = ex * nx + ey * ny
    return (_somigliana_component(tx, tx, ex, ex, ux, ux, nx, nx, 1.0, te, ue, un, drdn, a, cd, cs, nu),
            _somigliana_component(ty, ty, ey, ey, uy, uy, ny, ny, 1.0, te, ue, un, drdn, a, cd, cs, nu),
            _somigliana_component(tx, ty, ex, ey, ux, uy, nx, ny, 0.0, te, ue, un, drdn, a, cd, cs, nu))


@njit(cache=True, inline="always")
def _add_somigliana(out, p, e, x, y, nx, ny, xi, wj, px, py, nodes3, disp, trac, u0, grad, s0,
                    x0, nu, mu):
    """Add the weighted integrand at the element point (x, y) (normal n, local ξ) to ``out[p]``."""
    n0 = 0.5 * xi * (xi - 1.0)
    n1 = 1.0 - xi * xi
    n2 = 0.5 * xi * (xi + 1.0)
    i0, i1, i2 = nodes3[e, 0], nodes3[e, 1], nodes3[e, 2]
    dx, dy = x - x0[p, 0], y - x0[p, 1]
    ux = (n0 * disp[i0, 0] + n1 * disp[i1, 0] + n2 * disp[i2, 0]
          - (u0[p, 0] + grad[p, 0, 0] * dx + grad[p, 0, 1] * dy))
    uy = (n0 * disp[i0, 1] + n1 * disp[i1, 1] + n2 * disp[i2, 1]
          - (u0[p, 1] + grad[p, 1, 0] * dx + grad[p, 1, 1] * dy))
    tx = (n0 * trac[i0, 0] + n1 * trac[i1, 0] + n2 * trac[i2, 0]
          - (s0[p, 0] * nx + s0[p, 2] * ny))
    ty = (n0 * trac[i0, 1] + n1 * trac[i1, 1] + n2 * trac[i2, 1]
          - (s0[p, 2] * nx + s0[p, 1] * ny))
    a, b, c = somigliana_point(x - px, y - py, nx, ny, tx, ty, ux, uy, nu, mu)
    out[p, 0] += a * wj
    out[p, 1] += b * wj
    out[p, 2] += c * wj


@njit(cache=True)
def _somigliana_sum(points, table, jac, nodes3, disp, trac, u0, grad, s0, x0,
                    nu, mu, lower, gx, gw, goff, gsize, sx, sw):
    M, E = points.shape[0], table.shape[1]
    rule_x, rule_n, _ = tier_geometry(table, jac, gx, gw)
    out = np.zeros((M, 3))
    buf = np.empty(MAX_BREAKPOINTS)
    xs = np.empty(MAX_BREAKPOINTS * sx.size)
    ws = np.empty(MAX_BREAKPOINTS * sx.size)
    for p in range(M):
        px, py = points[p, 0], points[p, 1]
        for e in range(E):
            k, xi_star, dist = _tier(table, jac, e, px, py, lower)
            if k >= 0:
                for q in range(goff[k], goff[k] + gsize[k]):
                    _add_somigliana(out, p, e, rule_x[e, q, 0], rule_x[e, q, 1], rule_n[e, q, 0],
                                    rule_n[e, q, 1], gx[q], gw[q] * jac[e], px, py, nodes3, disp,
                                    trac, u0, grad, s0, x0, nu, mu)
            else:
                for q in range(_graded_rule(xs, ws, buf, jac[e], xi_star, dist, sx, sw)):
                    x, y, nx, ny = element_point(table, e, xs[q])
                    _add_somigliana(out, p, e, x, y, nx, ny, xs[q], ws[q], px, py, nodes3, disp,
                                    trac, u0, grad, s0, x0, nu, mu)
    return out


@njit(cache=True)
def _uniform_states(points, table, jac, nodes3, disp, trac, E, nu):
    """Per point, the uniform state fitted at its nearest boundary point: that point x0,
    displacement u0, displacement gradient (strain plus rotation) and stress (Voigt)."""
    M = points.shape[0]
    elem, xis = nearest_boundary(points, table)
    x0 = np.empty((M, 2))
    u0 = np.empty((M, 2))
    s0 = np.empty((M, 3))
    grad = np.empty((M, 2, 2))
    for p in range(M):
        e, xi = elem[p], xis[p]
        x, y, nx, ny = element_point(table, e, xi)
        tx, ty = -ny, nx
        N = (0.5 * xi * (xi - 1.0), 1.0 - xi * xi, 0.5 * xi * (xi + 1.0))
        dN = (xi - 0.5, -2.0 * xi, xi + 0.5)
        u0x = u0y = t0x = t0y = du0x = du0y = 0.0
        for a in range(3):
            k = nodes3[e, a]
            u0x += N[a] * disp[k, 0]
            u0y += N[a] * disp[k, 1]
            t0x += N[a] * trac[k, 0]
            t0y += N[a] * trac[k, 1]
            du0x += dN[a] * disp[k, 0] / jac[e]
            du0y += dN[a] * disp[k, 1] / jac[e]
        u, t, du = (u0x, u0y), (t0x, t0y), (du0x, du0y)
        # boundary stress from traction and tangential strain (plane strain Hooke)
        s_nn = t[0] * nx + t[1] * ny
        s_nt = t[0] * tx + t[1] * ty
        s_tt = E / (1.0 - nu * nu) * (du[0] * tx + du[1] * ty) + nu / (1.0 - nu) * s_nn
        sxx = s_nn * nx * nx + s_tt * tx * tx + 2.0 * s_nt * nx * tx
        syy = s_nn * ny * ny + s_tt * ty * ty + 2.0 * s_nt * ny * ty
        sxy = s_nn * nx * ny + s_tt * tx * ty + s_nt * (nx * ty + ny * tx)
        exx = ((1.0 - nu * nu) * sxx - nu * (1.0 + nu) * syy) / E
        eyy = ((1.0 - nu * nu) * syy - nu * (1.0 + nu) * sxx) / E
        exy = (1.0 + nu) / E * sxy
        # rotation: what of du/ds the strain does not explain
        rx = du[0] - (exx * tx + exy * ty)
        ry = du[1] - (exy * tx + eyy * ty)
        omega = ry * tx - rx * ty
        x0[p, 0], x0[p, 1] = x, y
        u0[p, 0], u0[p, 1] = u[0], u[1]
        s0[p, 0], s0[p, 1], s0[p, 2] = sxx, syy, sxy
        grad[p, 0, 0], grad[p, 0, 1] = exx, exy - omega
        grad[p, 1, 0], grad[p, 1, 1] = exy + omega, eyy
    return x0, u0, s0, grad


def interior_stress(disc, points, displacement, traction, E, nu):
    """Stress (M, 3: xx, yy, xy; MPa) at interior points by the Somigliana identity.

    The uniform state fitted at each point's nearest boundary point is subtracted from the
    boundary data and added back analytically (see :meth:`hipstab.engines.bem.Solution.stress_at`).

    Parameters
    ----------
    disc : Discretisation
    points : (M, 2) interior points, mm
    displacement, traction : (N, 2) nodal solution (mm, MPa)
    E, nu : Young's modulus (MPa), Poisson ratio
    """
    c = np.ascontiguousarray
    pts = c(points, float)
    disp, trac = c(displacement), c(traction)
    x0, u0, s0, grad = _uniform_states(pts, disc.table, disc.jac, disc.elem_nodes, disp, trac,
                                       float(E), float(nu))
    mu = E / (2.0 * (1.0 + nu))
    return s0 + _somigliana_sum(pts, disc.table, disc.jac, disc.elem_nodes, disp, trac, u0,
                                grad, s0, x0, float(nu), float(mu), *_RULES)
