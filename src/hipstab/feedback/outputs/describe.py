"""The short human summary a run prints at its end (``hipstab run``, ``resume``, ``report``).

Status and reason, iterations and remodeling time, the key metrics of summary.json with
their units, what ``clamped_lookups`` means for this run, and where the outputs and the
databases used are. ``summary.json`` holds the same numbers for scripts.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

from hipstab.config.units import TIME

WIDTH = 100
KEEP = "\u00a0"
"""Joins words that a wrapped line must not split (a Gruen zone and its value); printed as a space."""

PLOTS = ("outline.png", "smax.png", "ingrowth.png", "history.png", "gruen.png")


def _pair(d: dict, unit: str, fmt: str = ".3g") -> str:
    return ", ".join(f"{k} {v:{fmt}} {unit}" for k, v in d.items()) or "-"


def describe_summary(summary: dict, out: str | Path | None = None) -> str:
    """Lines of text describing a run's summary dict (as written to summary.json)."""
    m = summary.get("metrics", {})
    lines = [f"status      {summary['status']}: {summary.get('reason', '')}",
             f"iterations  {summary['iterations']}, remodeling time {summary.get('time', 0.0):.4g} "
             f"{TIME}" + (f" = {summary['time_months']:.4g} months" if "time_months" in summary else "")
             + f"  ({summary.get('time_unit', '')})"]
    if m:
        three_d = "resorbed_volume_mm3" in m
        u = "mm³" if three_d else "mm²"
        k = "mm3" if three_d else "mm2"
        resorption = (f"resorption  calcar {m.get(f'calcar_resorption_{k}', 0.0):.3g} {u}, lateral upper "
                      f"corner {m.get(f'lateral_corner_resorption_{k}', 0.0):.3g} {u}")
        if three_d:
            resorption += (f"; resorbed by surface: {_pair(m['resorbed_volume_mm3'], 'mm³')}; "
                           f"deposited: {_pair(m['deposited_volume_mm3'], 'mm³')}")
            interface = (f"interface   ingrowth lost: {_pair(m.get('interface_resorption_volume_mm3', {}), 'mm³')}; "
                         f"resorbed area: {_pair(m.get('interface_resorbed_area_mm2', {}), 'mm²')}; "
                         f"detached: {_pair(m.get('interface_detached_area_mm2', {}), 'mm²')}")
        else:
            interface = (f"interface   resorption (ingrowth lost): "
                         f"{_pair(m.get('interface_resorption_area_mm2', {}), 'mm²')}; resorbed length: "
                         f"{_pair(m.get('interface_resorbed_length_mm', {}), 'mm')}; without interlock: "
                         f"{_pair(m.get('interface_detached_length_mm', {}), 'mm')}")
        lines += [resorption, interface,
                  f"periosteal  hump near the stem tip: {_pair(m.get('periosteal_hump_mm', {}), 'mm')}"]
        cap = m.get("load_capacity_N", {})
        if cap:
            lines.append(f"capacity    interface load capacity ∫S_max dA: {cap['initial']:.4g} N "
                         f"initial → {cap['last']:.4g} N last")
        if "remeshes" in m:
            lines.append(f"remeshing   the bone was remeshed {m['remeshes']} times")
        zones = m.get(f"bone_{'volume' if three_d else 'area'}_change_{k}_by_gruen_zone", {})
        if zones:
            lines.append(f"Gruen zones bone {'volume' if three_d else 'area'} change [{u}]: "
                         + "  ".join(f"{z}:{KEEP}{v:+.3g}" if three_d else f"{z}:{KEEP}{v:+.2g}"
                                     for z, v in zones.items()))
        pct = m.get("bone_change_pct_by_gruen_zone", {})
        if pct:
            what = "volume" if three_d else "area"
            lines.append(f"Gruen zones bone change [% of the zone's initial bone {what}, at constant "
                         "tissue density the analogue of DEXA's BMD change]: "
                         + "  ".join(f"{z}: {v:+.1f}" for z, v in pct.items()))
    c = summary.get("clamped_lookups_detail")
    if c and c.get("lookups"):
        lo, hi = c["grid_MPa"]
        if c["count"]:
            text = (f"clamped     {c['count']} of {c['lookups']} ingrowth lookups "
                    f"({100 * c['share']:.1f}%) at {c['sites']} site{'s' * (c['sites'] != 1)} had "
                    f"stresses outside the database grid {lo:g}…{hi:g} MPa (up to "
                    f"{c['max_outside_MPa']:.3g} MPa beyond); they were looked up at the grid edge")
        else:
            text = (f"clamped     none of the {c['lookups']} ingrowth lookups had stresses outside "
                    f"the database grid {lo:g}…{hi:g} MPa")
        lines.append(text)
        if c.get("warning"):
            lines.append(f"warning     {c['warning']}")
    t = summary.get("timings", {})
    if t:
        # the parts (hipstab.feedback.timings) add up to the total; parts under 1 ms left out
        lines.append("wall time   " + ", ".join(f"{k} {v:.3g} s" for k, v in t.items()
                                            if k == "total" or abs(v) >= 5e-4))
    if out is not None:
        out = Path(out)
        present = [p for p in ("summary.json", *PLOTS, "history.zarr", "vtu/run.pvd")
                   if (out / p).exists()]
        lines.append(f"outputs     {out}/: " + ", ".join(present))
    for db in summary.get("databases", []):
        lines.append(f"database    {db['plugin']} ({db['wall']} wall, {db['step_MPa']:g} MPa grid, "
                     f"segments {', '.join(map(str, db['segments']))}): {db['path']}")
    return "\n".join(textwrap.fill(line, WIDTH, subsequent_indent=" " * 12,
                                   break_on_hyphens=False, break_long_words=False)
                     for line in lines).replace(KEEP, " ")
