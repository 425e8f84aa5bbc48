"""Units of hipstab's quantities, stated once (docs/spec.md §1) and used by every output.

Lengths mm, forces N, stresses MPa, moments N·mm; strains and the stimulus S are
dimensionless. Remodeling time has no physical unit: it is counted in **T**, defined by the
rate constant K of the remodeling law U = K·(S − S0±) (eq. 5). With the default
K = 1 mm/T, a bone surface whose stimulus lies 0.001 above the deposition threshold moves
0.001 mm per T. Only the rate of approach depends on K, not the final shape; a database,
a run's Δt and every time axis use the same T.

>>> time_label()
'remodeling time [T]'

Calendar time is a calibration, not a unit conversion: ``[remodeling] months_per_T`` (fitted
to a DEXA cohort by ``hipstab calibrate``, docs/clinical.md) states how many months one T
is for that case; with it every output gives ``time_months`` = time × months_per_T beside
``time``, without it every output says that time is in T only.

>>> time_unit_note(1.0)
'T = remodeling time unit defined by the rate constant K = 1 mm/T (U = K·(S − S0±)); no calendar time ([remodeling] months_per_T absent)'
>>> time_unit_note(1.0, 0.05)
'T = remodeling time unit defined by the rate constant K = 1 mm/T (U = K·(S − S0±)); 1 T = 0.05 months ([remodeling] months_per_T, a calibration)'
"""

from __future__ import annotations

TIME = "T"
"""Symbol of the remodeling time unit."""

SITE_UNITS = {
    "h": "mm", "f_eff": "1", "s_max": "MPa", "pressure_rest": "MPa", "pressure_peak": "MPa",
    "shear_peak": "MPa", "micromotion": "mm", "sigma_x": "MPa", "sigma_y": "MPa",
    "status": "code: 0 open, 1 stick, 2 slip, -1 none (no peak state)", "detached": "bool (0/1)", "gap": "mm",
    "x": "mm", "y": "mm", "z": "mm", "dh": "mm",
}
"""Unit of every per-site history array (``history.zarr/sites/<name>``)."""

SURFACE_UNITS = {"position": "mm", "stimulus": "1", "U": f"mm/{TIME}", "displacement": "mm"}
"""Unit of every per-surface-node history array."""

SCALAR_UNITS = {
    "time": TIME, "time_months": "months (time × [remodeling] months_per_T)", "dt": TIME, "dt_scale": "1", "clamped": "count", "t_global_s": "s",
    "t_local_s": "s", "worst_jacobian": "1", "contact_iterations": "count",
    "newton_rest": "count", "newton_peak": "count",
    "calcar_resorption_mm2": "mm^2", "lateral_corner_resorption_mm2": "mm^2",
    "interface_resorbed_medial_mm": "mm", "interface_resorbed_lateral_mm": "mm",
    "calcar_resorption_mm3": "mm^3", "lateral_corner_resorption_mm3": "mm^3",
    "interface_resorbed_medial_mm2": "mm^2", "interface_resorbed_lateral_mm2": "mm^2",
    "interface_resorbed_anterior_mm2": "mm^2", "interface_resorbed_posterior_mm2": "mm^2",
    "interface_shear_capacity_N": "N", "load_factor": "1 (multiple of the case's peak load)",
    "remeshed": "bool (1: the bone was remeshed after this iteration's move)",
    "n_nodes": "count (nodes of the mesh analysed in this iteration)",
    "n_elements": "count (elements of the mesh analysed in this iteration)",
    "remesh_quality": "1 (worst scaled Jacobian of the last remesh attempt; 1: none yet)",
    "interface_resorption_area_medial_mm2": "mm^2 (ingrowth lost x interface length)",
    "interface_resorption_area_lateral_mm2": "mm^2 (ingrowth lost x interface length)",
    "interface_detached_medial_mm": "mm", "interface_detached_lateral_mm": "mm",
    **{f"interface_resorption_volume_{q}_mm3": "mm^3 (ingrowth lost x contact area)"
       for q in ("medial", "lateral", "anterior", "posterior")},
    **{f"interface_detached_{q}_mm2": "mm^2" for q in ("medial", "lateral", "anterior", "posterior")},
}
"""Unit of every per-iteration scalar (``history.zarr/scalars/<name>``)."""

DATABASE_UNITS = {
    "sigma_x": "MPa", "sigma_y": "MPa", "h_init": "mm", "t": TIME, "h_b": "mm", "h_m": "mm",
    "t_end": TIME, "status": "code: see the group attribute status_codes", "steps": "count",
    "done": "bool (0/1)",
}
"""Unit of every array of an ingrowth database (``unit`` attribute, docs/spec.md §4 layout)."""

LOCAL_TRAJECTORY_UNITS = {"t": TIME, "h_b": "mm", "h_m": "mm"}
"""Units of the columns of ``hipstab local run``'s trajectory.csv."""

INTERFACE_COLUMNS = {
    "side": ("", "medial (x < 0) or lateral (x > 0); axisymmetric: both; 3-D: the quadrant "
             "(medial, lateral, anterior, posterior)"),
    "s": ("1", "arc-length fraction of the interface from its proximal end"),
    "x": ("mm", "bone node x (axisymmetric: r)"),
    "y": ("mm", "bone node y (axisymmetric: z), proximal up; 3-D: y, anterior +"),
    "z": ("mm", "3-D only: bone node z along the bone axis, proximal up"),
    "status": ("", "peak-state contact status: stick | slip | open"),
    "pressure_rest": ("MPa", "contact pressure, rest state (interference only), > 0 = compression"),
    "pressure_peak": ("MPa", "contact pressure, peak state (interference + load)"),
    "shear_peak": ("MPa", "tangential contact traction, peak state"),
    "slip": ("mm", "tangential slip, rest → peak"),
    "micromotion": ("mm", "|tangential relative displacement| rest → peak (eq. 6)"),
    "sigma_t": ("MPa", "bone stress along the interface σ_tt, peak state (compression < 0)"),
    "sigma_n": ("MPa", "bone stress normal to the interface σ_nn, peak state"),
    "f_eff": ("1", "effective friction coefficient used in the analysis (eq. 8)"),
    "s_max": ("MPa", "interface shear strength S_max (eq. 7, capped by tau_cap)"),
}
"""(unit, meaning) of every column of ``interface.csv`` (docs/spec.md §9 names)."""


def time_label(what: str = "remodeling time") -> str:
    """An axis label for a remodeling-time quantity."""
    return f"{what} [{TIME}]"


MONTHS = "months"
"""Unit of calendar time (``time_months``)."""


def months_label(what: str = "time") -> str:
    """An axis label for a calendar-time quantity."""
    return f"{what} [{MONTHS}]"


def time_unit_note(rate_K: float = 1.0, months_per_T: float | None = None) -> str:
    """The one sentence that defines T for a run with rate constant ``rate_K`` and says
    whether (``months_per_T``) or not (None) it has a calendar time."""
    base = (f"{TIME} = remodeling time unit defined by the rate constant K = {rate_K:g} mm/{TIME} "
            "(U = K·(S − S0±))")
    if months_per_T is None:
        return base + "; no calendar time ([remodeling] months_per_T absent)"
    return base + f"; 1 {TIME} = {months_per_T:g} {MONTHS} ([remodeling] months_per_T, a calibration)"
