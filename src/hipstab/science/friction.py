"""Interlock shear capacity S_max and the effective friction f_eff (docs/spec.md §3.6, eqs. 7–8).

Stresses in MPa, ingrowth h in mm, k in MPa/mm, angles in radians.

>>> round(float(wedge_s_max(0.48, 10.0, 0.3, np.pi / 6, 600.0)), 2)
1260.55
"""

from __future__ import annotations

import numpy as np

P_REF_MPA = 1.0
"""Below this rest pressure f_eff is S_max / (1 MPa) (eq. 8)."""


def wedge_s_max(h, pressure, f, theta, k):
    """Eq. 7: S_max = (P + k·h)(cosθ + f·sinθ)/(sinθ − f·cosθ) for a wedge of half-angle θ.

    ``theta`` may be an array (bead: the flank angle at the front). Raises ValueError where
    f ≥ tan θ (the wedge would self-lock: no finite interlock).
    """
    theta = np.asarray(theta, dtype=float)
    f = np.asarray(f, dtype=float)
    denom = np.sin(theta) - f * np.cos(theta)
    if np.any(denom <= 0.0):
        raise ValueError(f"Coulomb f must be < tan(theta) = {np.min(np.tan(theta)):.4g}")
    num = (np.asarray(pressure, dtype=float) + k * np.asarray(h, dtype=float))
    return num * (np.cos(theta) + f * np.sin(theta)) / denom


def interlock_weight(h, h_min, band):
    """Share w ∈ [0, 1] of the interlock in S_max at ingrowth ``h`` (mm): 0 for h ≤ h_min,
    1 for h ≥ h_min + ``band``, the C¹ smoothstep 3x² − 2x³ of x = (h − h_min)/band between.
    ``band`` = 0 is the step at h_min (1 for h ≥ h_min).

    >>> interlock_weight(np.array([0.02, 0.025, 0.03, 0.4]), 0.02, 0.01).round(12).tolist()
    [0.0, 0.5, 1.0, 1.0]
    """
    h = np.asarray(h, dtype=float)
    if band <= 0.0:
        return (h >= h_min).astype(float)
    x = np.clip((h - h_min) / band, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def capped_s_max(s_max_plugin, h, h_min, pressure, f, tau_cap, band=0.0):
    """S_max seen by the interface: w·S_plugin + (1 − w)·f·P limited to τ_cap, with the
    interlock share w = :func:`interlock_weight` (h, h_min, band).

    The plugin's eq. 7 holds down to h_min + band and fades continuously to plain friction
    f·P at h_min (no interlock left); ``band`` = 0 is the hard switch at h_min. Never
    negative: an open site (P ≤ 0) carries nothing.
    """
    p = np.asarray(pressure, dtype=float)
    fp = np.asarray(f) * p
    w = interlock_weight(h, h_min, band)
    s = np.where(w > 0.0, w * np.asarray(s_max_plugin, dtype=float) + (1.0 - w) * fp, fp)
    return np.clip(s, 0.0, tau_cap)


def effective_friction(s_max, pressure):
    """Eq. 8: f_eff = S_max/P for P ≥ 1 MPa, S_max/(1 MPa) for 0 < P < 1 MPa, 0 for P ≤ 0."""
    p = np.asarray(pressure, dtype=float)
    s = np.maximum(np.asarray(s_max, dtype=float), 0.0)
    out = s / np.maximum(p, P_REF_MPA)
    return np.where(p > 0.0, out, 0.0)
