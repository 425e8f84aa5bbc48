"""One global analysis of a case (``hipstab analyze``): the same code path for the CLI and
the Python API.

:func:`analyze_case` resolves the case, builds its global model, sets every interface site's
friction the way the feedback loop's first iteration does (coated sites ``initial_f_eff``,
smooth sites their plain Coulomb ``f``), solves the rest and peak states and computes
S_max at the initial ingrowth. :meth:`CaseAnalysis.write` writes ``interface.csv``,
``analysis.json`` (with a ``units`` table of the csv's columns), ``analysis.png`` and
``analysis.vtu``.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import attrs
import numpy as np

from hipstab.config.case import Case
from hipstab.config.units import INTERFACE_COLUMNS
from hipstab.support.errors import InputError


@attrs.frozen(eq=False)
class CaseAnalysis:
    """Result of :func:`analyze_case`: the global result, its geometry and per-site data."""

    case: Case
    file: str
    geometry: Any = attrs.field(repr=False)
    result: Any = attrs.field(repr=False)
    sites: Any = attrs.field(repr=False)
    s_max: np.ndarray = attrs.field(repr=False, metadata={"unit": "MPa"})
    extra: dict = attrs.field(factory=dict, repr=False)

    @property
    def equilibrium(self) -> bool:
        return bool(self.result.equilibrium)

    @property
    def reason(self) -> str:
        return self.result.reason

    @property
    def interface(self) -> dict[str, np.ndarray]:
        """The columns of ``interface.csv`` as arrays (one entry per interface node pair);
        units in :attr:`units`."""
        from hipstab.globalmodel.outputs import interface_columns

        return interface_columns(self.result, self.geometry, self.s_max)

    @property
    def units(self) -> dict[str, str]:
        """Unit of every :attr:`interface` column ("" for labels, "1" dimensionless)."""
        return {k: u for k, (u, _) in INTERFACE_COLUMNS.items()}

    def write(self, out: str | Path, figure_process=None) -> dict:
        """Write interface.csv, analysis.json, analysis.png and analysis.vtu into ``out``;
        returns the analysis.json content. ``figure_process``: see
        :func:`~hipstab.globalmodel.outputs.write_analysis` (the figure is complete once
        it is joined)."""
        from hipstab.globalmodel.outputs import write_analysis

        paths = write_analysis(self.result, self.geometry, out, extra=self.extra,
                               s_max=self.s_max, figure_process=figure_process)
        return json.loads(paths["json"].read_text())


REMESH_HALVINGS = 2
"""How often build_geometry halves ``remesh_size_mm`` for an initial bone it cannot remesh."""


def build_geometry(resolved, file: str = "<case>"):
    """The case's initial global geometry (mesh level and ``[global.mesh_counts]``).

    With ``[run] remesh`` the built bone is meshed once more by the model's remesher, its
    outline refined to ``remesh_size_mm`` (and ``remesh_surface_size_mm`` on the surfaces at the
    bone top; docs/remeshing.md): the run, ``analyze`` and the
    reports all start from that mesh. Where gmsh cannot mesh the outline at that size (an
    outline much finer than the size, e.g. ``[global.mesh_counts]`` at the bone top), half
    and a quarter of it are tried (:data:`REMESH_HALVINGS`); the size taken is
    ``info["remesh_size_mm"]``, which the run's later remeshes use too.
    """
    from hipstab.globalmodel.bone_remesh import RemeshError

    case = resolved.case
    geometry = resolved.global_model.build(case.global_.mesh, resolved.implant, case.global_.mesh_counts)
    if not case.run.remesh:
        return geometry
    first = None
    for k in range(REMESH_HALVINGS + 1):
        size = case.run.remesh_size_mm / 2 ** k
        surface = case.run.remesh_surface_size
        sizes = {} if surface is None or surface >= size else {"surface_size_mm": surface}
        try:
            new = resolved.global_model.remeshed(geometry, size, refine=True, **sizes)
        except RemeshError as exc:
            first = first or exc
            continue
        return attrs.evolve(new, info={**new.info, "remesh_size_mm": size})
    tried = ", ".join(f"{case.run.remesh_size_mm / 2 ** k:g}" for k in range(REMESH_HALVINGS + 1))
    why = str(first).split(";")[0].split(" (")[0]
    raise InputError(f"the initial bone cannot be remeshed at {tried} mm ({why}); try another "
                     "remesh_size_mm or remesh_surface_size_mm", file=file, field="run.remesh_size_mm")


def analyze_case(case: Case, file: str = "<case>", compiled: bool = False) -> CaseAnalysis:
    """Resolve ``case`` and run its two-state global analysis (no remodeling).

    One analysis: by default it loads no compiled kernel (``compiled=False``, see
    :func:`~hipstab.globalmodel.analysis.two_state_analysis`), whose one-time load
    costs more than it saves here; the CLI and the API give the same bits.

    Raises :class:`~hipstab.support.errors.InputError` for a case that does not resolve
    (unknown plugin, material, impossible parameter), naming ``file`` and the field.
    """
    from hipstab.feedback.sites import build_sites, site_s_max
    from hipstab.globalmodel.analysis import check_stimulus, two_state_analysis
    from hipstab.config.resolve import resolve

    resolved = resolve(case, file)
    t0 = time.perf_counter()
    model = resolved.global_model
    geometry = build_geometry(resolved, file)
    t_build = time.perf_counter() - t0
    try:  # a stimulus without a form for this dimension (2-D components in 3-D): refused now
        check_stimulus(geometry, resolved.stimulus)
    except ValueError as exc:
        raise InputError(str(exc), file=file, field="remodeling.stimulus") from None
    itf = geometry.interface
    sites = build_sites(resolved, itf.side, itf.s)
    f_eff = sites.initial_f_eff(case.interface.initial_f_eff)
    result = two_state_analysis(geometry, f_eff, sites.interference,
                                model.loads(geometry, **resolved.loads),
                                max_slip=case.interface.max_slip_mm,
                                stimulus_factor=case.remodeling.stimulus_factor,
                                stimulus=resolved.stimulus, compiled=compiled)
    p_rest = result.rest.pressure if result.rest is not None else np.zeros(len(sites))
    s_max = site_s_max(sites, sites.h_init, p_rest, case.interface.tau_cap_MPa)
    extra = {"case": file, "title": case.title, "model": model.name,
             "timings_build_s": t_build, "total_s": time.perf_counter() - t0,
             "load_capacity_N": float(np.nansum(s_max * itf.pairs.area))}
    return CaseAnalysis(case=case, file=file, geometry=geometry, result=result, sites=sites,
                        s_max=s_max, extra=extra)
