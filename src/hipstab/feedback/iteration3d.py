"""The 3-D (tet10) implementation of the feedback loop's dimension-specific steps
(:class:`~.dimension.LoopDimension`; its 2-D sibling is :mod:`.iteration2d`).

- Interface stimulus of detached sites: the registered stimulus' 3-D form
  (:func:`~hipstab.globalmodel.stimulus3d.stimulus_3d`) of the nodal amplitudes
  peak − rest at the pairs' bone points, (m, 6) components as ``analysis3d`` gives the
  surfaces.
- Free-surface moves: each surface's rate × Δt (mm, outward > 0) at its points, 0 at points on
  the interface (bone side) and at supported points (a fixed DOF), smoothed once on the surface
  (:func:`~hipstab.globalmodel.surface3d.smooth_on_surface` over
  :func:`~hipstab.globalmodel.surface3d.surface_neighbours`) and the held points reset to
  0; the (k, 3) displacements by :func:`~hipstab.globalmodel.surface3d.joint_moves` over
  all surfaces, so a point two surfaces share gets one displacement (the offset faces' edge),
  written into every surface's row there (``moved`` takes rows as given).
- Mesh quality, relative (:func:`relative_quality`): the absolute 2-D threshold fails every
  3-D mesh before any move (coarse femur: worst 0.014), so a 3-D run stops with
  ``distortion`` when an element's scaled Jacobian falls below
  :data:`RELATIVE_FACTOR` × min(its initial value, threshold).

The 2-D options that have no 3-D form are refused before a run starts
(:func:`check_options`).
"""

from __future__ import annotations

import numpy as np

from hipstab.support.errors import InputError
from hipstab.globalmodel.analysis3d import WarmStart
from hipstab.globalmodel.stimulus3d import components_3d, stimulus_3d
from hipstab.globalmodel.surface3d import joint_moves, smooth_on_surface, surface_neighbours

from .ends import end_zone_map_3d
from .metrics3d import iteration_metrics_3d

RELATIVE_FACTOR = 0.9
"""A 3-D bone element is distorted below this fraction of min(its initial scaled Jacobian,
``[run] min_scaled_jacobian``)."""


def check_options(case, stimulus, file: str = "<case>") -> None:
    """Raise :class:`InputError` before anything runs for a case option or a stimulus the 3-D
    loop does not have (:func:`refuse_2d_options`; a stimulus without a 3-D form)."""
    refuse_2d_options(case, file)
    try:
        stimulus_3d(stimulus)
    except ValueError as exc:
        raise InputError(str(exc), file=file, field="remodeling.stimulus") from None


def warm_start(result) -> WarmStart:
    """The contact Newtons' start of the next iteration: this analysis' states."""
    return WarmStart.of(result)


def end_zones(side, s, xy, end_zone_mm: float):
    """The interface end-zone map of the sites (:func:`~.ends.end_zone_map_3d`)."""
    return end_zone_map_3d(side, s, xy, end_zone_mm)


def iteration_metrics(ctx, geometry0, geometry_after, rec) -> dict:
    """The per-iteration metrics (:func:`~.metrics3d.iteration_metrics_3d`) of ``rec``."""
    return iteration_metrics_3d(geometry0, geometry_after.mesh.points, rec.sites, ctx.sites.group,
                                ctx.sites.h_min, geometry0.interface.side, ctx.sites.h_init)


def refuse_2d_options(case, file: str = "<case>") -> None:
    """Raise :class:`InputError` for a case option the 3-D loop does not have: sliding interface
    ends (their end-zone re-spacing is 2-D), remeshing (no 3-D remesher), corner offsets (the
    3-D joints always move by ``joint_moves``; kink factors are 2-D), a sensed stimulus (its
    window runs along a surface chain)."""
    r = case.remodeling
    if r.interface_ends == "slide":
        raise InputError("interface_ends = 'slide' is 2-D only (its end-zone re-spacing is 2-D); "
                         "a 3-D model takes 'follow'", file=file, field="remodeling.interface_ends")
    if case.run.remesh:
        raise InputError("remesh is 2-D only (there is no 3-D remesher); a 3-D run stops by "
                         "distortion", file=file, field="run.remesh")
    if r.offset_corners:
        raise InputError("offset_corners is 2-D only (in 3-D the joints of two surfaces always "
                         "move to the offset faces' edge)", file=file, field="remodeling.offset_corners")
    if r.stimulus_length_mm > 0:
        raise InputError("stimulus_length_mm is 2-D only (its window runs along a surface chain); "
                         "a 3-D model takes 0", file=file, field="remodeling.stimulus_length_mm")


def interface_stimulus(stimulus, factor: float, geometry, result) -> np.ndarray:
    """S (m,) at the interface pairs' bone points from the nodal amplitudes peak − rest."""
    bone = geometry.interface.pairs.bone
    de = components_3d(result.peak.strain[bone] - result.rest.strain[bone])
    ds = components_3d(result.peak.stress[bone] - result.rest.stress[bone])
    return np.asarray(stimulus_3d(stimulus)(de, ds, factor), float).reshape(len(bone))


def held_points(geometry) -> np.ndarray:
    """Points no free-surface move reaches: the interface's bone points and every point with a
    fixed DOF (the supports, e.g. a supported bottom face)."""
    return np.union1d(geometry.interface.pairs.bone, np.asarray(geometry.fixed_dofs, np.int64) // 3)


def normal_moves(geometry, u_free: dict[str, np.ndarray], dt: float) -> dict[str, np.ndarray]:
    """Each surface's smoothed normal moves (k,; mm, outward > 0): rate × Δt, 0 at
    :func:`held_points` (before and after one smoothing pass)."""
    held = held_points(geometry)
    out = {}
    for name, surf in geometry.surfaces.items():
        kept = np.isin(surf.points, held)
        m = np.where(kept, 0.0, np.asarray(u_free[name], float) * dt)
        m = smooth_on_surface(surf, surface_neighbours(geometry.mesh, surf), m)
        m[kept] = 0.0
        out[name] = m
    return out


def free_moves(geometry, u_free: dict[str, np.ndarray], dt: float,
               offset_corners: bool = False) -> dict[str, np.ndarray]:
    """Each surface's (k, 3) point displacements (mm): :func:`normal_moves` joined by
    ``joint_moves`` (a shared point has the same row in every surface; the joints always
    move so, hence ``offset_corners`` is refused before a run, :func:`refuse_2d_options`)."""
    moves = normal_moves(geometry, u_free, dt)
    d = joint_moves(geometry.surfaces, moves)
    return {name: np.array([d[p] for p in surf.points.tolist()]).reshape(len(surf.points), 3)
            for name, surf in geometry.surfaces.items()}


def initial_quality(geometry, region: str = "bone") -> np.ndarray:
    """The scaled Jacobians (E_region,) of the initial mesh: the reference of :func:`relative_quality`."""
    return geometry.mesh.scaled_jacobian(geometry.mesh.region_mask(region))


def quality(mesh, reference: np.ndarray, threshold: float,
            region: str = "bone") -> tuple[bool, float, str]:
    """The dimension's quality gate: :func:`relative_quality`."""
    return relative_quality(mesh, reference, threshold, region)


def relative_quality(mesh, reference: np.ndarray, threshold: float,
                     region: str = "bone") -> tuple[bool, float, str]:
    """(ok, worst scaled Jacobian, reason): ok when every element of ``region`` keeps
    q ≥ :data:`RELATIVE_FACTOR` · min(q₀, ``threshold``), q₀ its value in ``reference``
    (:func:`initial_quality`; the connectivity never changes in 3-D); the reason names the
    element that fails most (relative to its bound)."""
    q = mesh.scaled_jacobian(mesh.region_mask(region))
    bound = RELATIVE_FACTOR * np.minimum(reference, threshold)
    ratio = q - bound
    worst = float(q.min())
    if ratio.min() >= 0:
        return True, worst, ""
    e = int(np.argmin(ratio))
    return False, worst, (f"scaled Jacobian of bone element {e} {q[e]:.3f} < {RELATIVE_FACTOR:g} × "
                          f"min(its initial {reference[e]:.3f}, {threshold:g})")
