"""The 2-D (quad8) implementation of the feedback loop's dimension-specific steps
(:class:`~.dimension.LoopDimension`; its 3-D sibling is :mod:`.iteration3d`).

- Interface stimulus: the registered stimulus of the in-plane strain and stress amplitudes
  peak − rest at the pairs' bone nodes (axisymmetric: with the hoop components).
- Free-surface moves: each surface's rate × Δt along its outward normals, smoothed 1-2-1
  along the chain; with ``[remodeling] offset_corners`` the kinks of a chain move by
  :func:`corner_factors` and the joints of two moving surfaces by :func:`joint_move`; a node
  two surfaces share moves once, as the last of them moves it, and every surface records that
  move (:func:`shared_once`).
- Mesh quality: the absolute scaled-Jacobian threshold (:func:`~hipstab.engines.fem.quality.check_quality`).
"""

from __future__ import annotations

import numpy as np

from hipstab.engines.fem.quality import check_quality
from hipstab.globalmodel.analysis import stimulus_components

from .ends import end_zone_map
from .metrics import iteration_metrics as _metrics


def check_options(case, stimulus, file: str = "<case>") -> None:
    """Every case option has a 2-D form: nothing to refuse."""


def initial_quality(geometry, region: str = "bone"):
    """No reference: the 2-D quality gate is absolute."""
    return None


def quality(mesh, reference, threshold: float, region: str = "bone") -> tuple[bool, float, str]:
    """(ok, worst scaled Jacobian, reason) of ``region``: ok when worst ≥ ``threshold``."""
    ok, worst = check_quality(mesh, region, threshold)
    return ok, worst, "" if ok else (f"worst scaled Jacobian of the bone mesh {worst:.3f} < {threshold}")


def warm_start(result):
    """No warm start: the 2-D contact Newton starts from the rest state."""
    return None


def interface_stimulus(stimulus, factor: float, geometry, result) -> np.ndarray:
    """S (m,) at the interface pairs' bone nodes from the nodal amplitudes peak − rest."""
    bone = geometry.interface.pairs.bone
    de = result.peak.strain[bone] - result.rest.strain[bone]
    ds = result.peak.stress[bone] - result.rest.stress[bone]
    e, sg = stimulus_components(de, ds, geometry.axisymmetric)
    return np.asarray(stimulus(e, sg, factor), float)


def free_moves(geometry, u_free: dict[str, np.ndarray], dt: float,
               offset_corners: bool = False) -> dict[str, np.ndarray]:
    """Each surface's nodal moves (k, 2) mm: smoothed rate × Δt along the outward normal
    (with ``offset_corners`` kinks by :func:`corner_factors` and the joints of two surfaces
    by :func:`offset_joints`)."""
    disp, moves = {}, {}
    for name, surf in geometry.surfaces.items():
        m = smooth(u_free[name] * dt)
        if offset_corners:
            m = m * corner_factors(geometry.mesh.nodes[surf.nodes], m)
        moves[name] = m
        disp[name] = m[:, None] * surf.normals
    if offset_corners:
        offset_joints(geometry, moves, disp)
    shared_once(geometry, disp)
    return disp


def shared_once(geometry, disp: dict[str, np.ndarray]) -> None:
    """A node two surfaces share (a joint, e.g. the calcar's end on the periosteal surface)
    moves once: by the move of the surface that comes last in ``geometry.surfaces`` (the one
    :func:`~hipstab.globalmodel.geometry.move_surfaces` applies last), which is written into
    every sharing surface's row, in place, so that the history records the move the node made.
    The rule itself is the loop's since the first remeshing runs; the remesher rebuilds a joint
    that lags behind both faces (:mod:`~hipstab.globalmodel.bone_remesh`), and with
    ``[remodeling] offset_corners`` :func:`offset_joints` moves sharp joints with both faces.
    (The nodal-normal alternative — the mean normal move along the unit mean normal — was
    tried: on the quick-start case it moved the lateral corner's resorption at t ≈ 1760 from
    1.76 to 1.32 mm², and the remeshed Table 7 case 1 became unmeshable at t 3098 instead of
    t ≈ 4350; not adopted.)"""
    last: dict[int, tuple[str, int]] = {}
    for name, surf in geometry.surfaces.items():
        if name in disp:
            for j, node in enumerate(surf.nodes.tolist()):
                last[node] = (name, j)
    for name, surf in geometry.surfaces.items():
        if name in disp:
            for j, node in enumerate(surf.nodes.tolist()):
                winner = last[node]
                if winner != (name, j):
                    disp[name][j] = disp[winner[0]][winner[1]]


def end_zones(side, s, xy, end_zone_mm: float):
    """The interface end-zone map of the sites (:func:`~.ends.end_zone_map`)."""
    return end_zone_map(side, s, xy, end_zone_mm)


def iteration_metrics(ctx, geometry0, geometry_after, rec) -> dict:
    """The per-iteration metrics (:func:`~.metrics.iteration_metrics`) of ``rec``."""
    a = geometry0.interface
    now = {name: geometry_after.mesh.nodes[sf.nodes] for name, sf in geometry_after.surfaces.items()}
    return _metrics(geometry0, geometry0.mesh.nodes, now, rec.sites, ctx.sites.group,
                    ctx.sites.h_min, a.side, a.s, ctx.sites.h_init, slide_ends=ctx.slide_ends)


def smooth(values: np.ndarray) -> np.ndarray:
    """Light 1-2-1 smoothing of a nodal quantity along a surface (end nodes kept)."""
    if len(values) < 3:
        return values
    out = values.copy()
    out[1:-1] = 0.25 * values[:-2] + 0.5 * values[1:-1] + 0.25 * values[2:]
    return out


KINK_COS = np.cos(np.radians(30.0))
"""A surface corner node where the outline turns by more than 30° is a kink."""
MAX_CORNER_FACTOR = 2.0
"""Largest offset factor of a kink's move (a turn of 120°)."""


def corner_factors(xy: np.ndarray, move: np.ndarray) -> np.ndarray:
    """Factors (k,) on the normal moves ``move`` (k,; mm, > 0 outward) of a surface chain's
    nodes ``xy`` (k, 2; corner, mid, …, corner, bone on the left): 1/cos(θ/2) (at most
    :data:`MAX_CORNER_FACTOR`) at an inner kink of turn θ whose front stays sharp — a
    convex corner moving in, a reflex one moving out — where the offset outline's corner
    moves that much farther than its faces; 1 elsewhere.

    >>> sq = np.array([[0., 0.], [1., 0.], [2., 0.], [2., 1.], [2., 2.]])  # a left (convex) turn
    >>> corner_factors(sq, -np.ones(5)).round(4).tolist()
    [1.0, 1.0, 1.4142, 1.0, 1.0]
    """
    out = np.ones(len(xy))
    i = np.arange(2, len(xy) - 2, 2)
    if not i.size:
        return out
    d_in, d_out = xy[i] - xy[i - 1], xy[i + 1] - xy[i]
    cos = np.einsum("ij,ij->i", d_in, d_out) / np.maximum(
        np.linalg.norm(d_in, axis=1) * np.linalg.norm(d_out, axis=1), 1e-300)
    convex = d_in[:, 0] * d_out[:, 1] - d_in[:, 1] * d_out[:, 0] > 0
    sharp = (cos < KINK_COS) & np.where(convex, move[i] < 0, move[i] > 0)
    half = np.sqrt(np.clip(0.5 * (1.0 + cos), 0.0, 1.0))
    out[i[sharp]] = np.minimum(1.0 / np.maximum(half[sharp], 1e-300), MAX_CORNER_FACTOR)
    return out


def joint_move(t_in, t_out, n_in, n_out, m_in: float, m_out: float) -> np.ndarray | None:
    """The move (2,) mm of the corner node where one surface ends (direction ``t_in``,
    normal ``n_in``, normal move ``m_in``) and the next begins (``t_out``, ``n_out``,
    ``m_out``) that keeps both faces' offsets meeting there: d · n_in = m_in,
    d · n_out = m_out (its length at most :data:`MAX_CORNER_FACTOR` × the larger move);
    None where the outline turns by less than 30° there, or the front rounds off (a convex
    corner growing out on both faces, a reflex one resorbing on both)."""
    cos = float(t_in @ t_out) / max(float(np.linalg.norm(t_in) * np.linalg.norm(t_out)), 1e-300)
    convex = t_in[0] * t_out[1] - t_in[1] * t_out[0] > 0
    rounds = (m_in > 0 and m_out > 0) if convex else (m_in < 0 and m_out < 0)
    if cos >= KINK_COS or rounds:
        return None
    d = np.linalg.solve(np.array([n_in, n_out], float), np.array([m_in, m_out], float))
    cap = MAX_CORNER_FACTOR * max(abs(m_in), abs(m_out))
    length = float(np.linalg.norm(d))
    return d if length <= cap else d * (cap / length)


def offset_joints(geometry, moves: dict[str, np.ndarray], disp: dict[str, np.ndarray]) -> None:
    """Set the moves of the nodes where one moving surface ends and another begins (e.g. the
    calcar and the periosteal surface at the bone's outer top corner) by :func:`joint_move`,
    in place."""
    xy = geometry.mesh.nodes
    sf = geometry.surfaces
    starts = {int(s.nodes[0]): name for name, s in sf.items() if name in moves}
    for a, s in sf.items():
        b = starts.get(int(s.nodes[-1]))
        if a not in moves or b is None or b == a or len(s.nodes) < 3 or len(sf[b].nodes) < 3:
            continue
        nb = sf[b].nodes
        d = joint_move(xy[s.nodes[-1]] - xy[s.nodes[-2]], xy[nb[1]] - xy[nb[0]], s.normals[-1],
                        sf[b].normals[0], float(moves[a][-1]), float(moves[b][0]))
        if d is not None:
            disp[a][-1] = d
            disp[b][0] = d
