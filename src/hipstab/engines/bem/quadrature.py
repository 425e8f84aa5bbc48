"""Quadrature rules for the BEM: Gauss–Legendre, log-weighted Gauss, graded subdivision.

All rules are cached; they are computed once per process. The compiled loops are cached on
disk by numba, keyed by this file (its module is ``hipstab.engines.bem.quadrature``).
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from numba import njit
from scipy.linalg import eigh_tridiagonal

__all__ = ["gauss", "gauss01", "log_gauss", "graded_breakpoints", "graded_into", "MAX_BREAKPOINTS"]


@lru_cache(maxsize=None)
def gauss(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss–Legendre rule with ``n`` points on [-1, 1] (points, weights)."""
    x, w = np.polynomial.legendre.leggauss(n)
    x.setflags(write=False)
    w.setflags(write=False)
    return x, w


@lru_cache(maxsize=None)
def gauss01(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss–Legendre rule with ``n`` points on [0, 1] (points, weights)."""
    x, w = gauss(n)
    x01, w01 = 0.5 * (x + 1.0), 0.5 * w
    x01.setflags(write=False)
    w01.setflags(write=False)
    return x01, w01


@lru_cache(maxsize=None)
def log_gauss(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss rule for ``∫_0^1 f(x) ln(1/x) dx``, exact for polynomials of degree < 2n.

    The recurrence coefficients come from the Stieltjes procedure on a discretised weight
    (composite Gauss on geometrically shrinking intervals towards 0, where ``ln(1/x)`` is
    smooth on each piece); the rule then follows by Golub–Welsch.  Accurate to round-off
    for ``n <= 16``.
    """
    xg, wg = gauss(24)
    pieces_x, pieces_w = [], []
    a, b = 0.5, 1.0
    for _ in range(70):
        xs = a + (b - a) * 0.5 * (xg + 1.0)
        pieces_x.append(xs)
        pieces_w.append(0.5 * (b - a) * wg * -np.log(xs))
        a, b = 0.5 * a, a
    # remaining [0, b]: its mass (~ b ln(1/b)) is far below round-off
    x = np.concatenate(pieces_x)
    w = np.concatenate(pieces_w)

    alpha = np.zeros(n)
    beta = np.zeros(n)
    p_prev = np.zeros_like(x)
    p = np.ones_like(x)
    norm_prev = 1.0
    for k in range(n):
        norm = np.sum(w * p * p)
        alpha[k] = np.sum(w * x * p * p) / norm
        beta[k] = norm if k == 0 else norm / norm_prev
        p_next = (x - alpha[k]) * p - (beta[k] if k > 0 else 0.0) * p_prev
        # rescale to keep the discrete polynomials O(1); ratios are unaffected
        scale = np.sqrt(np.sum(w * p_next * p_next))
        p_prev, p = p / scale, p_next / scale
        norm_prev = norm / scale**2
    nodes, vecs = eigh_tridiagonal(alpha, np.sqrt(beta[1:]))
    weights = beta[0] * vecs[0, :] ** 2
    nodes.setflags(write=False)
    weights.setflags(write=False)
    return nodes, weights


MAX_BREAKPOINTS = 256
"""Buffer size for :func:`graded_into` at ratio 1 (≤ 70 breakpoints are ever needed there)."""


@njit(cache=True)
def graded_into(buf, xi_star, delta, ratio):
    """Write the breakpoints of :func:`graded_breakpoints` into ``buf``; return their count."""
    delta = max(delta, 1e-9)
    xs = min(max(xi_star, -1.0), 1.0)
    n = 0
    b = xs
    while b > -1.0 + 1e-14:  # left of xs, descending
        b = max(-1.0, b - ratio * math.hypot(delta, xs - b))
        if n >= buf.size:
            raise ValueError("graded_into: breakpoint buffer too small")
        buf[n] = b
        n += 1
    for i in range(n // 2):  # ascending
        buf[i], buf[n - 1 - i] = buf[n - 1 - i], buf[i]
    b = xs
    buf[n] = xs
    n += 1
    while b < 1.0 - 1e-14:
        b = min(1.0, b + ratio * math.hypot(delta, b - xs))
        if n >= buf.size:
            raise ValueError("graded_into: breakpoint buffer too small")
        buf[n] = b
        n += 1
    return n


def graded_breakpoints(xi_star: float, delta: float, ratio: float = 1.0) -> np.ndarray:
    """Breakpoints in [-1, 1] for an element seen from a point close to it.

    The point lies at distance ``delta`` (in units of the element coordinate ξ) from the
    element point ``xi_star``.  Subintervals grow geometrically away from ``xi_star`` so that
    each is no longer than ``ratio`` times its distance to the point: an ``n``-point Gauss
    rule on each then converges like a regular one.  (Compiled: :func:`graded_into` is
    what the integration loops call.)
    """
    if not ratio > 0.0:
        raise ValueError(f"ratio must be positive, got {ratio!r}")
    buf = np.empty(int(MAX_BREAKPOINTS / min(ratio, 1.0)) + 16)
    n = graded_into(buf, float(xi_star), float(delta), float(ratio))
    return buf[:n].copy()
