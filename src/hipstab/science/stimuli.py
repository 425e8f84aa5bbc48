"""Remodeling stimuli S(Δε, Δσ) (docs/spec.md §2), registered as the core's own plugin.

The default ``"volumetric"`` is S = λ·|tr Δε|; ``"strain_energy_density"`` is offered for
comparison studies (S = λ·½ Δσ:Δε, in MPa, so its thresholds differ). Strain components are
``(exx, eyy, exy)`` (plane strain, tensor shear, ε_zz = 0) or ``(err, ezz, erz, ett)``
(axisymmetric).

>>> float(volumetric([1e-3, -3e-3, 5e-4], None, 1.0))
0.002
"""

from __future__ import annotations

import numpy as np

from hipstab.hookspecs import API_VERSION, hookimpl

HIPSTAB_API_VERSION = API_VERSION

DEFAULT_STIMULUS = "volumetric"


def strain_trace(strain) -> np.ndarray:
    """tr ε for plane (…, 3) or axisymmetric (…, 4) strain component arrays."""
    e = np.asarray(strain, dtype=float)
    if e.shape[-1] == 3:
        return e[..., 0] + e[..., 1]
    if e.shape[-1] == 4:
        return e[..., 0] + e[..., 1] + e[..., 3]
    raise ValueError(f"strain must have 3 (plane) or 4 (axisymmetric) components, got {e.shape[-1]}")


def volumetric(strain, stress, factor: float = 1.0) -> np.ndarray:
    """S = λ·|tr Δε| (the default; ``stress`` is unused)."""
    return factor * np.abs(strain_trace(strain))


def strain_energy_density(strain, stress, factor: float = 1.0) -> np.ndarray:
    """S = λ·½ Δσ:Δε in MPa (plane-strain σ_zz contribution vanishes since ε_zz = 0)."""
    e = np.asarray(strain, dtype=float)
    s = np.asarray(stress, dtype=float)
    if e.shape[-1] == 3:
        w = s[..., 0] * e[..., 0] + s[..., 1] * e[..., 1] + 2 * s[..., 2] * e[..., 2]
    else:
        w = (s[..., 0] * e[..., 0] + s[..., 1] * e[..., 1] + 2 * s[..., 2] * e[..., 2]
             + s[..., 3] * e[..., 3])
    return factor * 0.5 * w


def plane_strain_from_stress(stress, E: float, nu: float) -> np.ndarray:
    """Plane-strain strain (exx, eyy, exy) from in-plane stress (sxx, syy, sxy), MPa → 1."""
    s = np.asarray(stress, dtype=float)
    c = (1.0 + nu) / E
    exx = c * ((1.0 - nu) * s[..., 0] - nu * s[..., 1])
    eyy = c * ((1.0 - nu) * s[..., 1] - nu * s[..., 0])
    exy = c * s[..., 2]
    return np.stack([exx, eyy, exy], axis=-1)


@hookimpl
def hipstab_stimulus_functions():
    return {"volumetric": volumetric, "strain_energy_density": strain_energy_density}
