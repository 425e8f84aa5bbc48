"""Elasticity matrices of isotropic linear-elastic materials (E in MPa, ν; the material values
themselves are the project's, :mod:`hipstab.config.materials`: the engines know no bone)."""

from __future__ import annotations

import numpy as np



def elasticity(E: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """4×4 elasticity matrices (…, 4, 4) in Voigt order [xx, yy, γxy, zz].

    The 4th component is ε_zz (plane strain: zero strain, the stress follows) or the hoop
    strain ε_θθ (axisymmetric, x = r, y = z).
    """
    E = np.asarray(E, dtype=float)
    nu = np.asarray(nu, dtype=float)
    lam = E * nu / ((1 + nu) * (1 - 2 * nu))
    mu = E / (2 * (1 + nu))
    m = np.array([1.0, 1.0, 0.0, 1.0])
    D = lam[..., None, None] * np.outer(m, m) + mu[..., None, None] * np.diag([2.0, 2.0, 1.0, 2.0])
    return D
