"""``hipstab analyze CASE.toml --out DIR``: one global analysis (rest + peak), no remodeling."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np


def analyze_case(case_path: Path, out: Path) -> dict:
    """Resolve the case, run the two-state analysis and write interface.csv, analysis.json,
    analysis.png and analysis.vtu into ``out``; returns the analysis.json content."""
    import json

    from hipstab.core.case import load_case
    from hipstab.core.feedback.sites import build_sites, site_s_max
    from hipstab.core.globalmodel.analysis import two_state_analysis
    from hipstab.core.globalmodel.report import write_analysis
    from hipstab.core.resolve import resolve

    case = load_case(case_path)
    resolved = resolve(case, str(case_path))
    t0 = time.perf_counter()
    model = resolved.global_model
    geometry = model.build(case.global_.mesh, resolved.implant, case.global_.mesh_counts)
    t_build = time.perf_counter() - t0
    itf = geometry.interface
    sites = build_sites(resolved, itf.side, itf.s)
    f_eff = sites.initial_f_eff(case.interface.initial_f_eff)
    result = two_state_analysis(geometry, f_eff, sites.interference,
                                model.loads(geometry, **resolved.loads),
                                max_slip=case.interface.max_slip_mm,
                                stimulus_factor=case.remodeling.stimulus_factor,
                                stimulus=resolved.stimulus)
    p_rest = result.rest.pressure if result.rest is not None else np.zeros(len(sites))
    s_max = site_s_max(sites, sites.h_init, p_rest, case.interface.tau_cap_MPa)
    extra = {"case": str(case_path), "title": case.title, "model": model.name,
             "timings_build_s": t_build, "total_s": time.perf_counter() - t0,
             "load_capacity_N": float(np.nansum(s_max * itf.pairs.area))}
    paths = write_analysis(result, geometry, out, extra=extra, s_max=s_max)
    return json.loads(paths["json"].read_text())


def _cmd_analyze(args) -> int:
    info = analyze_case(args.case, args.out)
    state = "equilibrium" if info["equilibrium"] else f"no equilibrium: {info['reason']}"
    print(f"{args.case}: {state}; wrote interface.csv, analysis.json, analysis.png, analysis.vtu "
          f"to {args.out}")
    return 0


def register(sub) -> None:
    p = sub.add_parser("analyze", help="one global analysis (rest + peak), no remodeling",
                       description="Build the case's global model, solve the rest state "
                       "(interference only) and the peak state (interference + load) with "
                       "frictional contact, and write interface.csv (one row per interface "
                       "node), analysis.json, analysis.png and analysis.vtu (ParaView).")
    p.add_argument("case", type=Path, metavar="CASE.toml")
    p.add_argument("--out", type=Path, required=True, metavar="DIR")
    p.set_defaults(func=_cmd_analyze)
