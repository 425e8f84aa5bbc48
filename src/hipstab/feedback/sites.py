"""Interface sites: which segment, local model, bounds and parameters each node pair has.

A *site* is one bone–stem node pair of the global interface. Its segment is found from
its side and its arc-length fraction s from the proximal end (docs/spec.md §6: segments by
fraction of the interface length per side). Smooth sites have no local model: no
ingrowth, constant f_eff = f.
"""

from __future__ import annotations

import attrs
import numpy as np

from hipstab.config.case import COVERAGE_TOL
from hipstab.support.errors import InputError
from hipstab.science.friction import capped_s_max, effective_friction
from hipstab.config.resolve import ResolvedCase


def _interference_at(value, s: np.ndarray) -> np.ndarray:
    if isinstance(value, tuple):  # [(s_fraction, δ), ...] piecewise linear, held at the ends
        xs, ys = np.array([p[0] for p in value]), np.array([p[1] for p in value])
        return np.interp(s, xs, ys)
    return np.full(len(s), float(value))


@attrs.frozen(eq=False)
class Sites:
    """Static per-site data (m sites). ``group`` indexes :attr:`groups` (-1 = smooth)."""

    side: np.ndarray
    s: np.ndarray
    segment: np.ndarray
    group: np.ndarray
    groups: tuple[tuple[object, str], ...]  # (local model instance, wall) per group
    coulomb_f: np.ndarray
    interference: np.ndarray
    h_min: np.ndarray
    h_max: np.ndarray
    h_init: np.ndarray
    interlock_band: float = 0.0  # [interface] interlock_band_mm (friction.interlock_weight)

    def __len__(self) -> int:
        return len(self.side)

    @property
    def coated(self) -> np.ndarray:
        return self.group >= 0

    def initial_f_eff(self, f_eff0: float) -> np.ndarray:
        """The case's initial f_eff on coated sites; smooth sites keep their plain f."""
        return np.where(self.coated, f_eff0, self.coulomb_f)


def segment_of(resolved: ResolvedCase, side: str, s: float) -> int:
    """Index of the segment that holds (side, s); a boundary point goes to the distal one
    except at s = 1."""
    best = None
    for seg in resolved.segments:
        sp = seg.spec
        if sp.side not in (side, "both"):
            continue
        if sp.from_ - COVERAGE_TOL <= s < sp.to or (s >= 1.0 and sp.to >= 1.0 - COVERAGE_TOL):
            return seg.index
        if best is None and sp.from_ - COVERAGE_TOL <= s <= sp.to + COVERAGE_TOL:
            best = seg.index
    if best is None:
        raise InputError(f"no segment covers side {side!r} at s = {s:g} (a 3-D model's interface "
                         "has anterior and posterior sides too: name them or use side 'both')",
                         field="interface.segments")
    return best


def build_sites(resolved: ResolvedCase, side: np.ndarray, s: np.ndarray) -> Sites:
    """Assign every interface pair (side, s) its segment, local model and parameters.

    The axisymmetric model labels its single interface ``medial``; a segment with side
    ``both`` covers it.
    """
    m = len(side)
    seg_idx = np.array([segment_of(resolved, str(side[i]), float(s[i])) for i in range(m)], dtype=int)
    groups: list[tuple[object, str]] = []
    group = np.full(m, -1, dtype=int)
    f = np.empty(m)
    delta = np.empty(m)
    h_min = np.zeros(m)
    h_max = np.zeros(m)
    h0 = np.zeros(m)
    for seg in resolved.segments:
        mask = seg_idx == seg.index
        if not mask.any():
            continue
        f[mask] = seg.coulomb_f
        delta[mask] = _interference_at(seg.interference, s[mask])
        if seg.model is None:
            continue
        key = (seg.model, seg.spec.wall)
        if key not in groups:
            groups.append(key)
        group[mask] = groups.index(key)
        h_min[mask], h_max[mask] = seg.model.h_min, seg.model.h_max
        h0[mask] = seg.spec.initial_ingrowth_mm
    return Sites(side=np.asarray(side), s=np.asarray(s, float), segment=seg_idx, group=group,
                 groups=tuple(groups), coulomb_f=f, interference=delta, h_min=h_min,
                 h_max=h_max, h_init=h0, interlock_band=resolved.case.interface.interlock_band_mm)


def site_s_max(sites: Sites, h: np.ndarray, pressure: np.ndarray, tau_cap: float) -> np.ndarray:
    """S_max per site (MPa): the plugin's interlock, blended to f·P over the interlock band
    above h_min (:func:`~hipstab.science.friction.capped_s_max`), capped at τ_cap; f·P where
    smooth or resorbed (h ≤ h_min); 0 where open."""
    p = np.asarray(pressure, float)
    out = np.clip(sites.coulomb_f * p, 0.0, tau_cap)
    for g, (model, _wall) in enumerate(sites.groups):
        idx = np.flatnonzero(sites.group == g)
        if idx.size:
            raw = np.asarray(model.s_max(h[idx], p[idx], sites.coulomb_f[idx]), float)
            out[idx] = capped_s_max(raw, h[idx], sites.h_min[idx], p[idx], sites.coulomb_f[idx], tau_cap,
                                    sites.interlock_band)
    return np.where(p > 0.0, out, 0.0)


def site_f_eff(sites: Sites, s_max: np.ndarray, pressure: np.ndarray) -> np.ndarray:
    """f_eff per site (eq. 8); smooth sites keep their plain Coulomb f."""
    f = effective_friction(s_max, pressure)
    return np.where(sites.coated, f, sites.coulomb_f)


def interference_now(rule: str, sites: Sites, h: np.ndarray) -> np.ndarray:
    """Radial interference δ per site (mm) under ``[interface] interference_rule``.

    ``constant``: δ0 (with ``[interface] detachment = "gap"`` the loop replaces it by the
    gap once a site detaches). ``resorption``:
    bone lost below the initial ingrowth takes the overclosure with it,
    δ = max(0, δ0 − max(0, h_init − h)); ingrowth beyond h_init leaves δ0 (smooth sites,
    h ≡ 0 = h_init, keep δ0). ``until_resorbed``: δ0 while the site keeps bone (h ≥ h_min),
    0 once it has resorbed (coated sites only).

    >>> s = Sites(*(np.zeros(2),) * 4, (), np.zeros(2), np.full(2, 0.01), *(np.zeros(2),) * 2,
    ...           np.full(2, 0.25))
    >>> interference_now("resorption", s, np.array([0.245, 0.30])).round(4).tolist()
    [0.005, 0.01]
    """
    if rule == "constant":
        return sites.interference
    if rule == "resorption":
        lost = np.maximum(0.0, sites.h_init - np.asarray(h, float))
        return np.maximum(0.0, sites.interference - lost)
    if rule == "until_resorbed":
        gone = sites.coated & (np.asarray(h, float) < sites.h_min)
        return np.where(gone, 0.0, sites.interference)
    raise ValueError(f"interference_rule must be constant, resorption or until_resorbed, got {rule!r}")
