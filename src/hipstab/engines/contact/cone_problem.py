"""The 3-D cone problem on a condensation: its checked inputs and the displacement Jacobian
of the unknowns x = [λ, z₁, z₂, α] (shared by the Newton driver :mod:`.cone` and the
augmented-Lagrangian fallback :mod:`.cone_al`)."""

from __future__ import annotations

import numpy as np

from .condensed import Condensation

def checked_problem(system: Condensation, f, g0, mu, solver: str):
    """(f (3P,), g0 (m,), mu (m,)) of a 3-D contact problem on ``system``, broadcast and
    copied; ``ValueError`` (naming ``solver``) for a 2-D condensation or a negative μ."""
    m = system.m
    if system.W.shape[0] != 3 * m:
        raise ValueError(f"{solver} needs a condensation of 3-D pairs (ConePairs)")
    g0 = np.broadcast_to(np.asarray(g0, float), (m,)).copy()
    mu = np.broadcast_to(np.asarray(mu, float), (m,)).copy()
    if np.any(mu < 0):
        raise ValueError("friction coefficients must be >= 0")
    return np.asarray(f, float).ravel(), g0, mu


def displacement_jacobian(system: Condensation):
    """(sgn, Dd, E_rows, locked) of the unknowns x = [λ, z₁, z₂, α]: r = sgn · [λ, z₁, z₂],
    Dd = ∂d/∂x (3m, 3m + k), E_rows = ∂(Rᵀ Bᵀ r)/∂x (k, 3m + k) and ``locked`` (m, 2), the
    tangential directions without flexibility (both points held by supports along them: they
    never slip and their friction force goes into the supports, so that z component is 0).
    ``ValueError`` for a pair without normal flexibility."""
    m, k, diag, BR = system.m, system.k, np.diag(system.W), system.BR
    sgn = np.concatenate([np.ones(m), -np.ones(2 * m)])
    dmax = max(float(diag.max(initial=0.0)), 1e-300)
    if (diag[:m] <= 1e-12 * dmax).any():
        raise ValueError("a contact pair has no normal flexibility (both points held along n)")
    locked = np.column_stack([diag[m:2 * m], diag[2 * m:]]) <= 1e-12 * dmax
    return (sgn, np.hstack([system.W * sgn[None, :], BR]),
            np.hstack([BR.T * sgn[None, :], np.zeros((k, k))]), locked)
