"""Kelvin fundamental solution for 2D plane strain: kernels U, T (BIE) and D, S (stress).

All functions are vectorised over a leading axis (the compiled loops of
:mod:`.integration` evaluate the same U, T and D·t − S·u pointwise, checked against these).  ``r`` is ``x − p`` (field point minus
source point, mm) and ``n`` the outward unit normal at the field point; ``mu`` is the shear
modulus (MPa).  Index conventions follow Brebbia & Dominguez: the first index is the
direction of the unit load at the source point.
"""

from __future__ import annotations

import numpy as np

__all__ = ["kelvin_U", "kelvin_T", "kelvin_D", "kelvin_S", "STRESS_INDEX"]

STRESS_INDEX = ((0, 0), (1, 1), (0, 1))  # (xx, yy, xy)
_EYE = np.eye(2)


def _geometry(r):
    rr = np.sqrt(np.einsum("...i,...i->...", r, r))
    return rr, r / rr[..., None]


def kelvin_U(r, nu, mu):
    """Displacement kernel U_ij (mm/N per mm thickness), shape (..., 2, 2)."""
    r2 = r[..., 0] ** 2 + r[..., 1] ** 2
    inv = 1.0 / r2
    c = 1.0 / (8.0 * np.pi * mu * (1.0 - nu))
    diag = -0.5 * (3.0 - 4.0 * nu) * np.log(r2)
    out = np.empty(r.shape[:-1] + (2, 2))
    out[..., 0, 0] = c * (diag + r[..., 0] ** 2 * inv)
    out[..., 1, 1] = c * (diag + r[..., 1] ** 2 * inv)
    out[..., 0, 1] = out[..., 1, 0] = c * r[..., 0] * r[..., 1] * inv
    return out


def kelvin_T(r, n, nu):
    """Traction kernel T_ij (1/mm), shape (..., 2, 2)."""
    rx, ry = r[..., 0], r[..., 1]
    nx, ny = n[..., 0], n[..., 1]
    r2 = rx * rx + ry * ry
    a = 1.0 - 2.0 * nu
    c = -1.0 / (4.0 * np.pi * (1.0 - nu) * r2)  # includes 1/r of the kernel and of r·n
    rn = rx * nx + ry * ny  # r ∂r/∂n
    two_over = 2.0 / r2
    anti = a * (rx * ny - ry * nx)  # a (r_x n_y − r_y n_x), r times the unit-vector form
    out = np.empty(r.shape[:-1] + (2, 2))
    out[..., 0, 0] = c * rn * (a + two_over * rx * rx)
    out[..., 1, 1] = c * rn * (a + two_over * ry * ry)
    off = c * rn * two_over * rx * ry
    out[..., 0, 1] = off - c * anti
    out[..., 1, 0] = off + c * anti
    return out


def kelvin_D(r, nu):
    """Kernel D_kij giving stress from traction, shape (..., 2 [k], 3 [xx, yy, xy])."""
    rr, dr = _geometry(r)
    a = 1.0 - 2.0 * nu
    c = 1.0 / (4.0 * np.pi * (1.0 - nu) * rr)
    out = np.empty(r.shape[:-1] + (2, 3))
    for m, (i, j) in enumerate(STRESS_INDEX):
        for k in range(2):
            val = a * (_EYE[k, i] * dr[..., j] + _EYE[k, j] * dr[..., i] - _EYE[i, j] * dr[..., k])
            out[..., k, m] = c * (val + 2.0 * dr[..., i] * dr[..., j] * dr[..., k])
    return out


def kelvin_S(r, n, nu, mu):
    """Kernel S_kij giving stress from displacement, shape (..., 2 [k], 3 [xx, yy, xy])."""
    rr, dr = _geometry(r)
    drdn = np.einsum("...i,...i->...", dr, n)
    a = 1.0 - 2.0 * nu
    c = mu / (2.0 * np.pi * (1.0 - nu) * rr * rr)
    out = np.empty(r.shape[:-1] + (2, 3))
    for m, (i, j) in enumerate(STRESS_INDEX):
        for k in range(2):
            d_ik, d_jk, d_ij = _EYE[i, k], _EYE[j, k], _EYE[i, j]
            ri, rj, rk = dr[..., i], dr[..., j], dr[..., k]
            ni, nj, nk = n[..., i], n[..., j], n[..., k]
            val = (
                2.0 * drdn * (a * d_ij * rk + nu * (d_ik * rj + d_jk * ri) - 4.0 * ri * rj * rk)
                + 2.0 * nu * (ni * rj * rk + nj * ri * rk)
                + a * (2.0 * nk * ri * rj + nj * d_ik + ni * d_jk)
                - (1.0 - 4.0 * nu) * nk * d_ij
            )
            out[..., k, m] = c * val
    return out
