"""The per-cent bone change per Gruen zone after every committed row of a run, from its
history alone (summary.json's series and gruen.png)."""

from __future__ import annotations

import numpy as np

from hipstab.feedback import gruen as G
from hipstab.feedback import metrics as M
from hipstab.feedback import metrics3d
from hipstab.feedback.history import History
from hipstab.feedback.iteration import surface_points

from .final import final_bone_mesh


def gruen_series(history: History, geometry0, max_rows: int = 60) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(time (n,) in T, per-cent bone change (n, 7) of Gruen zones 1–7, iteration numbers (n,))
    after each committed row's move (:mod:`hipstab.feedback.gruen`; NaN: a zone with no
    initial bone). The zones and the initial amounts are those of summary.json's metrics, so
    the last row equals ``bone_change_pct_by_gruen_zone``. A remeshing run clips each row's
    mesh to the zones: at most ``max_rows`` rows, evenly spaced, the last included."""
    n = history.n_committed
    if n == 0:
        return np.zeros(0), np.zeros((0, 7)), np.zeros(0, int)
    rows = np.arange(n)
    if history.remeshing and n > max_rows:
        rows = np.unique(np.linspace(0, n - 1, max_rows).round().astype(int))
    statuses = history.statuses()
    time = history.scalar("time")[rows]
    mesh = geometry0.mesh
    n0 = history.mesh_nodes(0)
    if history.dim == 3:
        ref = metrics3d.gruen_reference_3d(geometry0, n0)
        disp = {k: history.surface(k, "displacement") for k in geometry0.surfaces}
        changes = [metrics3d.gruen_volume_change(ref, _row_nodes(history, geometry0, i, statuses, disp))
                   for i in rows]
        return time, G.pct_rows(ref[2], changes), rows + 1
    bone = mesh.region_mask("bone")
    el = mesh.elements[bone]
    y_tip = float(mesh.nodes[mesh.region_nodes("stem"), 1].min())
    y_top = float(n0[mesh.region_nodes("bone"), 1].max())
    axisym = geometry0.axisymmetric
    if history.remeshing:
        z0 = M.gruen_zone_areas(n0, el, y_tip, y_top, axisym)
        changes = []
        for i in rows:
            n1, el1 = final_bone_mesh(history, geometry0, int(i))
            z1 = M.gruen_zone_areas(n1, el1, y_tip, y_top, axisym)
            changes.append({z: z1[z] - z0[z] for z in G.ZONES})
        return time, G.pct_rows(z0, changes), rows + 1
    zones = M.gruen_zones(n0[el].mean(axis=1), y_tip, y_top, axisym)
    a0 = M.element_areas(n0, el)
    disp = {k: history.surface(k, "displacement") for k in geometry0.surfaces}
    every = np.asarray(history.group["mesh_nodes"][:n])  # one read (2-D rows are small)
    changes = [G.zone_sums(M.element_areas(_row_nodes(history, geometry0, i, statuses, disp, every), el) - a0,
                           zones) for i in rows]
    return time, G.pct_rows(G.zone_sums(a0, zones), changes), rows + 1


def _row_nodes(history: History, geometry0, i: int, statuses, disp, every=None) -> np.ndarray:
    """Mesh nodes after row ``i``'s accepted move, as :func:`_final_nodes` (``disp``: each
    surface's displacement rows, read once; ``every``: all rows' mesh nodes, if read)."""
    nodes = (history.mesh_nodes(int(i)) if every is None else every[int(i)]).copy()
    if statuses[i] == "running":
        base = nodes.copy()
        for name, surf in geometry0.surfaces.items():
            at = surface_points(surf)
            nodes[at] = base[at] + disp[name][i]
    return nodes
