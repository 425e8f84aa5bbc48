"""The bone after a run's last accepted move, from its history alone (summary, plots)."""

from __future__ import annotations

import numpy as np

from hipstab.feedback.history import History
from hipstab.feedback.iteration import surface_points


def final_nodes(history: History, geometry0, last: int) -> np.ndarray:
    """Mesh nodes after the last accepted move (the last row's nodes + its surface moves).

    A remeshing run's last mesh has other nodes: there, the initial mesh's nodes with every
    surface node at its final place (the outline is right; interior nodes are not moved).
    """
    moved = history.status(last) == "running"
    if history.remeshing:
        nodes = history.mesh_nodes(0).copy()
        for name, surf in geometry0.surfaces.items():
            nodes[surf.nodes] = history.surface_row(name, "position", last)
            if moved:
                nodes[surf.nodes] += history.surface_row(name, "displacement", last)
        return nodes
    nodes = history.mesh_nodes(last).copy()
    if moved:
        # a node two surfaces share (a joint) is set, not moved twice: by the last surface
        # that has it, as the models' move_surfaces does
        base = nodes.copy()
        for name, surf in geometry0.surfaces.items():
            at = surface_points(surf)
            nodes[at] = base[at] + history.surface_row(name, "displacement", last)
    return nodes


def final_bone_mesh(history: History, geometry0, last: int) -> tuple[np.ndarray, np.ndarray]:
    """(nodes, bone elements) of a remeshing run after its last accepted move: the mesh of
    the last row with its surface nodes moved by that row's surface moves (its interior
    nodes are not moved: less than one step's smoothing of max_step_free_mm)."""
    nodes, elements, region = history.mesh(last)
    nodes = nodes.copy()
    names = list(history.attrs.get("region_names", ["bone"]))
    el = elements[region == names.index("bone")]
    if history.status(last) == "running":
        at = {tuple(p): i for i, p in enumerate(nodes.tolist())}
        for name in geometry0.surfaces:
            pos = history.surface_row(name, "position", last)
            d = history.surface_row(name, "displacement", last)
            idx = [at.get(tuple(p)) for p in pos.tolist()]
            if any(i is None for i in idx):
                raise ValueError(f"surface {name}: positions of the last row not in its mesh")
            nodes[np.asarray(idx)] = pos + d  # a node two surfaces share: the last one's move
    return nodes, el
