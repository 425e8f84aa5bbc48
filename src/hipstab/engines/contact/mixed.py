"""Newton steps of the 3-D cone Newton by a single-precision LU and refinement in double.

The step J dx = −C of the condensed Newton (3m + k unknowns, dense, open pairs eliminated as
in :func:`.newton.reduced_step`) costs one LU, ≈ (2/3) N³ flops: 6–9 s at 2 069 pairs on
this machine, most of a 3-D analysis. :func:`mixed_step` factorises J in single precision
(sgetrf: 1.75× faster than dgetrf at N = 6 213 here, half the memory) and refines the solution
with residuals in double precision (classical mixed-precision iterative refinement) until
its backward error |J dx + C|∞ / (|J|∞ |dx|∞ + |C|∞) is ≤ :data:`BACKWARD_ERROR`, that of
a double LU solve of this size (N·ε ≈ 1e-12): the step is the double one to round-off, not
an inexact Newton step.

It hands the step to the double path (the same LAPACK calls as ``reduced_step``, with its
singularity test and least squares) when single precision cannot vouch for it: a pivot ratio
below :data:`PIVOT_RATIO_32`, a refinement that does not reach the bound in
:data:`MAX_REFINE` iterations, or a step in which every closed pair slips (where the driver
reads a singular J as an exceeded friction capacity, so that verdict stays the double LU's).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from .state import newton_step

BACKWARD_ERROR = 1e-12
"""Normwise backward error a refined step must reach."""
MAX_REFINE = 10
"""Refinement iterations before the step is solved in double precision."""
PIVOT_RATIO_32 = 1e-6
"""Smallest |U_ii| / max |U_ii| of the single-precision LU trusted (ε₃₂ ≈ 6e-8); below, the
double LU decides (its own test: 1e-12)."""

STATS_KEYS = ("single", "double", "refinements")


GATHER_ROWS = 512
"""Rows per block when the reduced J is gathered into single precision (no double copy)."""


def _gather32(J: np.ndarray, act: np.ndarray) -> np.ndarray:
    """J[act][:, act] in single precision, gathered by blocks of rows."""
    if len(act) == len(J):
        return J.astype(np.float32)
    out = np.empty((len(act), len(act)), np.float32)
    for a in range(0, len(act), GATHER_ROWS):
        out[a:a + GATHER_ROWS] = J[act[a:a + GATHER_ROWS]][:, act]
    return out


def _solve32(J: np.ndarray, act: np.ndarray, rhs: np.ndarray, stats: dict) -> np.ndarray | None:
    """x solving J[act][:, act] x = rhs by sgetrf and refinement in double (residuals from
    the whole J, whose other columns meet zeros); None when single precision cannot vouch."""
    J32 = _gather32(J, act)
    scale = float(np.abs(J32).sum(axis=1, dtype=float).max(initial=0.0))
    getrf, getrs = sla.get_lapack_funcs(("getrf", "getrs"), (J32,))
    lu, piv, info = getrf(J32, overwrite_a=True)
    del J32
    if info != 0:
        return None
    d = np.abs(np.diag(lu))
    if not d.min(initial=1.0) > PIVOT_RATIO_32 * d.max(initial=1.0):
        return None
    bnorm = float(np.abs(rhs).max(initial=0.0))
    full = np.zeros(len(J))
    x = np.zeros_like(rhs)
    r = rhs
    for _ in range(MAX_REFINE + 1):
        dx32, info = getrs(lu, piv, r.astype(np.float32))
        if info != 0 or not np.all(np.isfinite(dx32)):
            return None
        x = x + dx32.astype(float)
        full[act] = x
        r = rhs - (J @ full)[act]
        stats["refinements"] += 1
        if np.abs(r).max(initial=0.0) <= BACKWARD_ERROR * (scale * np.abs(x).max(initial=0.0) + bnorm):
            return x
    return None


def mixed_step(J: np.ndarray, C: np.ndarray, aux: tuple, m: int, blocks: int,
               stats: dict | None = None) -> tuple[np.ndarray, bool]:
    """dx solving J dx = −C (open pairs eliminated) and whether J was singular, like
    :func:`.newton.reduced_step`. ``aux``: the driver's (slip, closed, stick, slipping, …);
    ``stats`` (optional) counts ``single`` and ``double`` steps and ``refinements``."""
    stats = {k: 0 for k in STATS_KEYS} if stats is None else stats
    closed, slipping = aux[1], aux[3]
    o = np.flatnonzero(~closed)
    opened = np.concatenate([o + b * m for b in range(blocks)]) if o.size else np.zeros(0, np.int64)
    act = np.setdiff1d(np.arange(len(C)), opened) if o.size else np.arange(len(C))
    dx = np.empty_like(C)
    dx[opened] = -C[opened]
    if not act.size:
        return dx, False
    rhs = C[act] + J[np.ix_(act, opened)] @ dx[opened] if o.size else C
    if not (closed.any() and slipping[closed].all()):
        x = _solve32(J, act, -rhs, stats)
        if x is not None:
            stats["single"] += 1
            dx[act] = x
            return dx, False
    stats["double"] += 1
    dx[act], singular = newton_step(J[np.ix_(act, act)] if o.size else J, rhs)
    return dx, singular
