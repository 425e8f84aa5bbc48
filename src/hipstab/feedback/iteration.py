"""One feedback iteration (docs/spec.md §6): analysis, checks, Δt, increments, motion, friction.

The iteration is a pure function of (context, state, geometry): the same inputs give the
same record, which is what makes a resumed run equal an uninterrupted one.
"""

from __future__ import annotations

import time as _time
from typing import Any, Callable

import attrs
import numpy as np

from hipstab.engines.fem.quality import check_quality, remesh_quality
from hipstab.globalmodel import interface_ends
from hipstab.globalmodel.bone_remesh import RemeshError
from hipstab.globalmodel.analysis import two_state_analysis
from hipstab.science.remodeling import RemodelingLaw, rate

from .dimension import LoopDimension
from .ends import apply_end_zone
from .sensing import sensed
from .sites import Sites, interference_now, site_f_eff, site_s_max
from .state import IterationRecord, LoopState

ACTIVE_MM = 1e-9
"""A site or node moving less than this in one step counts as at rest (mm)."""
GAP_MIN_MM = 1e-4
"""Gap (mm) a site opens when it detaches: contact is lost, not left touching at zero gap."""
FLIP_FRACTION = 0.1
"""A sign flip of a site's ingrowth increment counts for the step control only where both
increments exceed this fraction of ``[remodeling] max_step_interface_mm``: µm-level
oscillations of sites near rest must not pin the step scale."""
DT_START = 1.0
DT_MAX = 1e7
ADJUST_ROUNDS = 6


@attrs.frozen(eq=False)
class Context:
    """What stays fixed during a run."""

    model: Any
    sites: Sites
    loads: np.ndarray
    law: RemodelingLaw
    stimulus: Callable
    increment: Callable  # (group, h, sigma_x, sigma_y, micromotion, dt, dt_max) -> (h_new, clamped)
    tau_cap: float
    max_slip: float
    max_step_interface: float
    max_step_free: float
    periosteal: bool
    max_time: float
    quality_threshold: float = 0.2
    interference_rule: str = "constant"   # [interface] interference_rule (sites.interference_now)
    detachment: str = "none"  # [interface] detachment: "none" (the dissertation) | "gap"
    end_map: Any = None  # ends.end_zone_map of the interface sites (None: nodal stresses)
    remesh: "RemeshPlan | None" = None  # [run] remesh (None: off, a distorted mesh stops the run)
    offset_corners: bool = False  # [remodeling] offset_corners (corner_factors)
    slide_ends: bool = False  # [remodeling] interface_ends = "slide" (globalmodel.interface_ends)
    stimulus_length: float = 0.0  # [remodeling] stimulus_length_mm (sensing.sensed; 0: nodal)
    load_kwargs: Any = attrs.field(factory=dict)  # the model's load arguments (loads of a new mesh)
    quality_reference: Any = None  # the dimension's initial_quality (3-D: the initial scaled Jacobians)
    dimension: LoopDimension = attrs.field(default=None)  # the mesh's steps (dimension.of)


RETRY_MARGIN = 0.02
"""A quality-triggered remesh is tried again once the mesh is this much worse than the last
attempt gave (remesh quality: scaled Jacobian or edge ratio)."""


@attrs.frozen
class RemeshPlan:
    """When and how the bone is remeshed (``[run] remesh*``; docs/remeshing.md).

    After an iteration's move, the bone is meshed anew from its outline when its quality
    (:func:`~hipstab.engines.fem.quality.remesh_quality`: the worst scaled Jacobian or edge
    ratio) is below ``below`` or the iteration is a multiple of ``every`` (> 0);
    the new mesh is taken if :meth:`accept` says so, else the moved mesh is kept (the run
    stops, status unmeshable, only when that one is below the distortion threshold too).
    ``size_mm`` is the model's interior element size, ``surface_size_mm`` (None: none) the
    size on the model's remodeling surfaces at the bone top; a new mesh with more than
    ``max_nodes`` nodes (the history's row capacity) cannot be stored.
    """

    below: float
    every: int
    size_mm: float
    max_nodes: int
    surface_size_mm: float | None = None

    def sizes(self) -> dict:
        """The size keywords of the model's ``remeshed`` (``surface_size_mm`` only when set,
        so a model without surface size control is called as before)."""
        return {} if self.surface_size_mm is None else {"surface_size_mm": self.surface_size_mm}

    def due(self, iteration: int, worst: float, last_attempt: float = 1.0) -> bool:
        """Remesh now? When ``worst`` is below ``below`` and below what the last attempt gave
        (``last_attempt`` − :data:`RETRY_MARGIN`: trying again on an outline whose remesh is
        no better would only cost time), or every ``every`` iterations."""
        by_quality = worst < self.below and worst < last_attempt - RETRY_MARGIN
        return by_quality or (self.every > 0 and iteration % self.every == 0)

    def accept(self, worst_moved: float, worst_new: float) -> bool:
        """A new mesh replaces the moved one if it is better, or good enough (>= below)."""
        return worst_new > worst_moved or worst_new >= self.below


def loads_for(ctx: Context, geometry) -> np.ndarray:
    """Nodal loads (N) of ``geometry``: the run's own until the bone is first remeshed, then
    the model's loads on the new numbering (same load arguments)."""
    if not geometry.info.get("remesh_count", 0):
        return ctx.loads
    return ctx.model.loads(geometry, **ctx.load_kwargs)


def remeshed(ctx: Context, geometry):
    """(new geometry, "") after remeshing, or (None, reason) if it cannot be meshed."""
    try:
        new = ctx.model.remeshed(geometry, ctx.remesh.size_mm, **ctx.remesh.sizes())
    except RemeshError as exc:
        return None, f"the bone outline can no longer be meshed: {exc}"
    if new.mesh.n_nodes > ctx.remesh.max_nodes:
        return None, (f"the bone outline can no longer be meshed: the new mesh has {new.mesh.n_nodes} "
                      f"nodes, more than the history's capacity {ctx.remesh.max_nodes} "
                      f"(a larger [run] remesh_size_mm gives fewer)")
    return new, ""


def initial_state(ctx: Context, f_eff0: float) -> LoopState:
    s = ctx.sites
    m = len(s)
    return LoopState(iteration=0, time=0.0, h=s.h_init.copy(),
                     f_eff=s.initial_f_eff(f_eff0), detached=np.zeros(m, bool),
                     gap=np.zeros(m), dt_scale=1.0, last_dh=np.zeros(m), dt=DT_START)


def _surface_rates(ctx: Context, geometry, result) -> dict[str, np.ndarray]:
    out = {}
    for name, surface in geometry.surfaces.items():
        stimulus = result.stimulus[name]
        if ctx.stimulus_length > 0:
            stimulus = sensed(stimulus, geometry.mesh.nodes[surface.nodes], ctx.stimulus_length)
        u = rate(stimulus, ctx.law)
        if not ctx.periosteal and surface.role == "periosteal":
            u = np.zeros_like(u)
        out[name] = u
    return out


def _increments(ctx: Context, state: LoopState, result, dt: float, dt_max: float):
    """Ingrowth increments (mm) of attached coated sites over dt (≤ dt_max), and the clamp count."""
    s = ctx.sites
    dh = np.zeros(len(s))
    clamped = 0
    sx, sy = apply_end_zone(ctx.end_map, result.sigma_x), apply_end_zone(ctx.end_map, result.sigma_y)
    for g in range(len(s.groups)):
        idx = np.flatnonzero((s.group == g) & ~state.detached)
        if idx.size == 0:
            continue
        h_new, n_clamped = ctx.increment(g, state.h[idx], sx[idx], sy[idx],
                                         result.micromotion[idx], dt, dt_max)
        dh[idx] = np.asarray(h_new) - state.h[idx]
        clamped += int(n_clamped)
    return dh, clamped


def _choose_dt(ctx, state, result, u_free, detached_u):
    """Δt from the movement limits, scaled by ``state.dt_scale`` (docs/spec.md §2)."""
    lim_i = ctx.max_step_interface * state.dt_scale
    lim_f = ctx.max_step_free * state.dt_scale
    speeds = [np.abs(u).max(initial=0.0) for u in u_free.values()]
    vmax = max(speeds, default=0.0)
    vdet = np.abs(detached_u).max(initial=0.0)
    dt_cap = min(DT_MAX, ctx.max_time - state.time)
    if vmax > 0:
        dt_cap = min(dt_cap, lim_f / vmax)
    if vdet > 0:
        dt_cap = min(dt_cap, lim_i / vdet)
    dt = min(max(state.dt, 1e-12) * 2.0, dt_cap)
    dh, clamped = _increments(ctx, state, result, dt, dt_cap)
    for _ in range(ADJUST_ROUNDS):
        big = np.abs(dh).max(initial=0.0)
        if big > lim_i * 1.0000001:
            dt *= 0.9 * lim_i / big
        elif 0 < big < 0.5 * lim_i and dt < dt_cap:
            dt = min(dt_cap, dt * min(4.0, 0.9 * lim_i / big))
        else:
            break
        dh, clamped = _increments(ctx, state, result, dt, dt_cap)
    return dt, dh, clamped


def moved(ctx: Context, geometry, disp: dict[str, np.ndarray], detached: np.ndarray):
    """``geometry`` with the surfaces moved by ``disp`` (with ``ctx.slide_ends``, the
    interface's detached end zones re-spaced for their end nodes' moves and the pair areas
    updated; ``detached`` per site after the iteration); the loop's and a resume's replay's
    one way to move."""
    zone, pairs = interface_ends.zone_moves(geometry, disp, detached) if ctx.slide_ends else ({}, ())
    if not len(pairs):  # as with follow
        return ctx.model.moved(geometry, disp)
    return interface_ends.slid_areas(geometry, ctx.model.moved(geometry, disp, node_displacements=zone),
                                     pairs)


def iterate(ctx: Context, state: LoopState, geometry) -> tuple[IterationRecord, LoopState, Any]:
    """Run one iteration; returns its record, the next state and the next geometry.

    ``record.status`` is "running" or the stop status (failure, equilibrium, distortion,
    unmeshable). With ``ctx.remesh``, the moved bone is remeshed when due
    (:class:`RemeshPlan`); the record's ``remeshed`` scalar says so (a resume replays it).
    """
    t0 = _time.perf_counter()
    s = ctx.sites
    k = state.iteration + 1
    delta = np.where(state.detached, -state.gap, interference_now(ctx.interference_rule, s, state.h))
    f_now = np.where(state.detached, 0.0, state.f_eff)
    warm = {"warm": state.warm} if state.warm is not None else {}   # 3-D: from the last analysis
    result = two_state_analysis(geometry, f_now, delta, loads_for(ctx, geometry), max_slip=ctx.max_slip,
                                stimulus_factor=ctx.law.stimulus_factor, stimulus=ctx.stimulus,
                                **warm)
    t_global = _time.perf_counter() - t0
    pairs_xy = geometry.mesh.nodes[geometry.interface.pairs.bone]
    nodes_now = geometry.mesh.nodes
    if not result.equilibrium:
        rec = _record(k, state, "failure", result.reason, result, geometry, s, state.h, state.f_eff,
                      np.full(len(s), np.nan), {}, {}, 0.0, 0, t_global, 0.0, pairs_xy, nodes_now)
        return rec, state, geometry

    u_free = _surface_rates(ctx, geometry, result)
    s_itf = ctx.dimension.interface_stimulus(ctx.stimulus, ctx.law.stimulus_factor, geometry, result)
    u_det = np.where(state.detached, rate(s_itf, ctx.law), 0.0)
    t1 = _time.perf_counter()
    dt, dh, clamped = _choose_dt(ctx, state, result, u_free, u_det)
    t_local = _time.perf_counter() - t1

    moving_free = any(np.abs(u).max(initial=0.0) * dt > ACTIVE_MM for u in u_free.values())
    moving_itf = np.abs(dh).max(initial=0.0) > ACTIVE_MM or np.abs(u_det * dt).max(initial=0.0) > ACTIVE_MM
    p_rest = result.rest.pressure
    if not (moving_free or moving_itf):
        smax = site_s_max(s, state.h, p_rest, ctx.tau_cap)
        rec = _record(k, state, "equilibrium", "every site in the lazy zone or stopped", result,
                      geometry, s, state.h, state.f_eff, smax, u_free, {}, 0.0, clamped,
                      t_global, t_local, pairs_xy, nodes_now)
        return rec, state, geometry

    h_new, detached, gap = _interface_update(ctx, state, dh, u_det, dt)

    # free surfaces: move along the outward normal, smoothly
    disp = ctx.dimension.free_moves(geometry, u_free, dt, ctx.offset_corners)
    if ctx.slide_ends:
        disp = interface_ends.slide_ends(geometry, disp, detached)
    new_geometry = moved(ctx, geometry, disp, detached)
    ok, worst, why_distorted = ctx.dimension.quality(new_geometry.mesh, ctx.quality_reference,
                                                     ctx.quality_threshold)
    new_geometry, ok, worst, did_remesh, attempt, remesh_reason = _remesh_when_due(
        ctx, k, state, new_geometry, ok, worst)

    smax = site_s_max(s, h_new, p_rest, ctx.tau_cap)
    f_new = site_f_eff(s, smax, p_rest)
    new_state = LoopState(iteration=k, time=state.time + dt, h=h_new, f_eff=f_new,
                          detached=detached, gap=gap, dt_scale=_step_scale(ctx, state, dh), last_dh=dh,
                          dt=dt, remesh_quality=attempt,
                          warm=ctx.dimension.warm_start(result))
    status, reason = "running", ""
    if remesh_reason:
        status, reason = "unmeshable", remesh_reason
    elif not ok:
        status, reason = "distortion", why_distorted
    rec = _record(k, new_state, status, reason, result, geometry, s, h_new, f_new, smax, u_free,
                  disp, dt, clamped, t_global, t_local, pairs_xy, nodes_now, worst=worst)
    rec.scalars["remeshed"] = float(did_remesh and status == "running")
    if status != "running":
        return rec, new_state, geometry
    return rec, new_state, new_geometry


def _interface_update(ctx: Context, state: LoopState, dh: np.ndarray, u_det: np.ndarray,
                      dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(h, detached, gap) per site after the step: new ingrowth; with detachment "gap",
    detachment of sites that keep resorbing and re-contact (detachment "none": no site ever
    detaches, S_max falls to f·P instead)."""
    s = ctx.sites
    h_new = np.clip(state.h + dh, 0.0, np.where(s.coated, s.h_max, 0.0))
    detach = s.coated & ~state.detached & (h_new <= s.h_min) & (dh < 0) & (ctx.detachment == "gap")
    # a detaching site opens by what its bone resorbed past h_min (at least GAP_MIN_MM, so
    # contact there is really lost); a detached site's gap follows its free-surface rate
    gap = np.where(state.detached, state.gap - u_det * dt,
                   np.maximum(s.h_min - h_new, GAP_MIN_MM))
    reattach = state.detached & (gap <= 0.0)
    detached = (state.detached & ~reattach) | detach
    gap = np.where(detached, np.maximum(gap, 0.0), 0.0)
    return np.where(reattach, s.h_min, h_new), detached, gap


def _step_scale(ctx: Context, state: LoopState, dh: np.ndarray) -> float:
    """The next step scale: halved when more than a fifth of the sites moving significantly
    (both increments above :data:`FLIP_FRACTION` × the interface step limit) flip sign,
    else grown by 1.25 up to 1; at least 1/64."""
    significant = FLIP_FRACTION * ctx.max_step_interface
    active = (np.abs(dh) > significant) & (np.abs(state.last_dh) > significant)
    flips = np.count_nonzero(active & (np.sign(dh) != np.sign(state.last_dh)))
    n_active = max(np.count_nonzero(active), 1)
    scale = state.dt_scale * 0.5 if flips > 0.2 * n_active else min(1.0, state.dt_scale * 1.25)
    return max(scale, 1.0 / 64)


def _remesh_when_due(ctx: Context, k: int, state: LoopState, new_geometry, ok: bool, worst: float):
    """(geometry, ok, worst, remeshed, remesh quality tried, unmeshable reason) after the
    moved bone was remeshed where :class:`RemeshPlan` says it is due. Remeshing decides by
    the scaled Jacobian and the edge ratio (a surface edge's mid node creeping toward a
    corner, which the scaled Jacobian only sees once it folds)."""
    attempt = state.remesh_quality
    if ctx.remesh is None:
        return new_geometry, ok, worst, False, attempt, ""
    q = remesh_quality(new_geometry.mesh, worst_scaled=worst)
    if ok and not ctx.remesh.due(k, q, state.remesh_quality):
        return new_geometry, ok, worst, False, attempt, ""
    did_remesh = False
    candidate, why = remeshed(ctx, new_geometry)
    attempt = q  # no mesh: try again once the mesh is RETRY_MARGIN worse than now
    if candidate is not None:
        ok_new, worst_new = check_quality(candidate.mesh, "bone", ctx.quality_threshold)
        attempt = q_new = remesh_quality(candidate.mesh, worst_scaled=worst_new)
        # an analysable mesh (scaled Jacobian above the distortion threshold) before an
        # unusable one; of two usable ones, the better remesh quality (RemeshPlan.accept)
        if ok_new and (not ok or ctx.remesh.accept(q, q_new)):
            new_geometry, ok, worst, did_remesh = candidate, ok_new, worst_new, True
        else:
            why = f"remeshed, its worst scaled Jacobian is {worst_new:.3f} (with the edge ratio {q_new:.3f})"
    reason = ""
    if not ok:  # neither the moved nor a new mesh can be used
        reason = (f"the bone outline can no longer be meshed: worst scaled Jacobian "
                  f"{worst:.3f} < {ctx.quality_threshold}" + (f"; {why}" if why else ""))
    return new_geometry, ok, worst, did_remesh, attempt, reason


def _record(k, state, status, reason, result, geometry, sites, h, f_eff, smax, u_free, disp, dt,
            clamped, t_global, t_local, pairs_xy, nodes, worst=np.nan) -> IterationRecord:
    m = len(sites)
    nan = np.full(m, np.nan)
    rest, peak = result.rest, result.peak

    def get(obj, name):
        return np.asarray(getattr(obj, name), float) if obj is not None else nan

    site = {
        "h": np.asarray(h, float), "f_eff": np.asarray(f_eff, float), "s_max": np.asarray(smax, float),
        "pressure_rest": get(rest, "pressure"), "pressure_peak": get(peak, "pressure"),
        "shear_peak": get(peak, "shear"), "micromotion": np.asarray(result.micromotion, float),
        "sigma_x": np.asarray(result.sigma_x, float), "sigma_y": np.asarray(result.sigma_y, float),
        "status": (np.asarray(peak.contact.status_code) if peak is not None else np.full(m, -1)).astype(np.int8),
        "detached": np.asarray(state.detached, np.int8), "gap": np.asarray(state.gap, float),
    }
    dim = pairs_xy.shape[1]
    site.update({axis: pairs_xy[:, i].copy() for i, axis in enumerate("xyz"[:dim])})   # x, y (, z)
    surf = {}
    for name, sf in geometry.surfaces.items():
        idx = surface_points(sf)
        surf[name] = {
            "position": nodes[idx].copy(),
            "stimulus": np.asarray(result.stimulus[name], float),
            "U": np.asarray(u_free.get(name, np.zeros(len(idx))), float),
            "displacement": np.asarray(disp.get(name, np.zeros((len(idx), dim))), float),
        }
    scalars = {"time": float(state.time), "dt": float(dt), "dt_scale": float(state.dt_scale),
               "clamped": float(clamped), "t_global_s": t_global, "t_local_s": t_local,
               "worst_jacobian": float(worst), "remeshed": 0.0,
               "remesh_quality": float(state.remesh_quality),
               "n_nodes": float(geometry.mesh.n_nodes), "n_elements": float(geometry.mesh.n_elements),
               "contact_iterations": float(result.timings.get("contact_iterations", 0)),
               "newton_rest": float(result.timings.get("newton_rest", np.nan)),
               "newton_peak": float(result.timings.get("newton_peak", np.nan))}
    return IterationRecord(iteration=k, time=float(state.time), dt=float(dt), status=status,
                           reason=reason, state=state, sites=site, surfaces=surf,
                           mesh_nodes=nodes.copy(), scalars=scalars, result=result, geometry=geometry)


def surface_points(surface) -> np.ndarray:
    """The mesh point numbers of a remodeling surface (2-D chain or ``Surface3D``)."""
    return np.asarray(surface.points)
