"""Bone change per Gruen zone in per cent, the clinical read-out (docs/clinical.md).

``bone_change_pct_by_gruen_zone`` of zone z is 100 · ΔA_z / A⁰_z: the change of bone area
(2-D; 3-D: volume) in the zone over its initial bone area (volume). At constant tissue
density this is the 2-D analogue of the per-cent change of areal bone mineral density that
DEXA studies report per Gruen zone (what a 2-D model cannot show is a change of density
*inside* the bone: only its outline moves). Zones are those of
:func:`hipstab.feedback.metrics.gruen_zones` (3-D: ``metrics3d.gruen_zones_3d``): lateral 1–3
and medial 7–5 from proximal to distal in thirds of the embedded stem, 4 below the tip; an
axisymmetric model has zones 1–4 only. A zone with no initial bone has no per-cent change
and is left out.

Everything here takes plain arrays; :mod:`hipstab.feedback.outputs.summary` feeds it a
history's rows.
"""

from __future__ import annotations

import numpy as np

ZONES = tuple(range(1, 8))


def percent_change(initial: dict, change: dict) -> dict[str, float]:
    """Zone (as text) → 100 · change / initial (per cent), for the zones whose initial
    amount (mm² or mm³) is > 0; ``initial`` and ``change`` are keyed by zone (int or text)."""
    out = {}
    for z in ZONES:
        a0 = float(initial.get(z, initial.get(str(z), 0.0)))
        if a0 > 0.0:
            out[str(z)] = 100.0 * float(change.get(z, change.get(str(z), 0.0))) / a0
    return out


def zone_sums(values: np.ndarray, zones: np.ndarray) -> dict[int, float]:
    """Zone → Σ ``values`` of the elements in it (``zones`` (E,) the element's zone)."""
    values, zones = np.asarray(values, float), np.asarray(zones)
    return {z: float(values[zones == z].sum()) for z in ZONES}


def pct_rows(initial: dict, changes: list[dict]) -> np.ndarray:
    """(n, 7) per-cent change of zones 1–7 for each of ``changes`` (NaN: no initial bone)."""
    out = np.full((len(changes), len(ZONES)), np.nan)
    for i, ch in enumerate(changes):
        for z, v in percent_change(initial, ch).items():
            out[i, int(z) - 1] = v
    return out


def pct_at(times: np.ndarray, pct: np.ndarray, at) -> np.ndarray:
    """(len(at), 7) per-cent change at remodeling times ``at``: linear in time between the
    rows (``times`` (n,) increasing, ``pct`` (n, 7)), from 0 at t = 0; NaN beyond the last row."""
    times, pct = np.asarray(times, float), np.asarray(pct, float)
    t = np.concatenate([[0.0], times])
    p = np.vstack([np.zeros((1, pct.shape[1])), pct])
    at = np.atleast_1d(np.asarray(at, float))
    out = np.full((len(at), pct.shape[1]), np.nan)
    for k in range(pct.shape[1]):
        if np.isfinite(p[1:, k]).all() and len(times):
            out[:, k] = np.interp(at, t, p[:, k])
    if len(times):
        out[at > times[-1]] = np.nan
    return out


def as_dict(row: np.ndarray) -> dict[str, float]:
    """One row of :func:`pct_rows` as zone (text) → per cent, the NaN zones left out."""
    return {str(z): float(v) for z, v in zip(ZONES, row) if np.isfinite(v)}
