"""What ``clamped_lookups`` means for a run, from its history alone.

A database covers σx, σy ∈ [σ_min, σ_max] (default −30…30 MPa). A site whose stress
amplitudes lie outside that square is looked up at the nearest grid edge (the stresses are
*clamped*), so its ingrowth increment is the one of a less loaded site: beyond ±30 MPa the
screw and bead cells are fully grown or fully resorbed already, so the error is small
where the clamp is slight, but a site far outside the grid (interface ends, stress spikes)
is not modelled. ``clamped_lookups`` counts clamped site lookups over the whole run; the
run warns when their share of all lookups exceeds :data:`CLAMPED_WARN_SHARE`.

The stresses judged are those the lookups were given: interface-end sites take the stresses
at ``[interface] end_zone_mm`` from the end (:mod:`hipstab.feedback.ends`), not their own
singular nodal values, so the sites and distances reported agree with the count.
"""

from __future__ import annotations

import numpy as np

from hipstab.feedback.ends import apply_end_zone

CLAMPED_WARN_SHARE = 0.05
"""Share of clamped site lookups above which a run's summary carries a warning."""


def clamped_detail(history, sigma_min: float = -30.0, sigma_max: float = 30.0,
                   end_map=None) -> dict:
    """Count, share, sites and how far outside the grid (MPa) the clamped lookups were.

    Lookups are made for coated, attached sites in every iteration that reached the
    increment step (status running, equilibrium or distortion). ``end_map`` is the run's
    end-zone map (:func:`hipstab.feedback.ends.end_zone_map`; None: nodal stresses), applied
    to the stored stresses as the lookups applied it.
    """
    n = history.n_committed
    total = int(np.nansum(history.scalar("clamped"))) if n else 0
    out = {"count": total, "lookups": 0, "share": 0.0, "sites": 0, "max_outside_MPa": 0.0,
           "grid_MPa": [sigma_min, sigma_max], "warn_share": CLAMPED_WARN_SHARE, "warning": ""}
    if not n:
        return out
    group = np.asarray(history.attrs["site_group"])
    rows = np.array([s != "failure" for s in history.statuses()])
    sx, sy = (np.array([apply_end_zone(end_map, r) for r in history.site(name)[rows]]).reshape(
        -1, len(group)) for name in ("sigma_x", "sigma_y"))
    looked = (group >= 0)[None, :] & (history.site("detached")[rows] == 0)
    excess = np.maximum.reduce([sx - sigma_max, sigma_min - sx, sy - sigma_max, sigma_min - sy,
                                np.zeros_like(sx)])
    excess = np.where(looked & np.isfinite(excess), excess, 0.0)
    lookups = int(looked.sum())
    out.update(lookups=lookups, share=total / lookups if lookups else 0.0,
               sites=int(np.count_nonzero((excess > 0).any(axis=0))),
               max_outside_MPa=float(excess.max(initial=0.0)))
    if out["share"] > CLAMPED_WARN_SHARE:
        out["warning"] = (f"{100 * out['share']:.1f}% of the ingrowth lookups lay outside the "
                          f"database grid (> {100 * CLAMPED_WARN_SHARE:g}%): results at those "
                          "sites are those of the grid edge")
    return out
