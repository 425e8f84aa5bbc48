"""Helpers shared by global plugins: interface pairs, surface normals, surface motion."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import attrs
import numpy as np

from hipstab.engines.contact.pairs import ContactPairs
from hipstab.engines.fem.assembly import edge_weights
from .protocol import GlobalGeometry, Interface, Surface


def chain_normals(xy: np.ndarray) -> np.ndarray:
    """Unit normals of an ordered node chain, pointing to the right of the travel direction."""
    d = np.gradient(xy, axis=0)
    n = np.column_stack([d[:, 1], -d[:, 0]])
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def make_surface(name: str, nodes: Sequence[int], xy_all: np.ndarray, role: str = "free",
                 side: str = "both") -> Surface:
    """Surface from ordered nodes with the bone on the left (outward normal on the right);
    ``role`` one of :data:`~hipstab.globalmodel.protocol.SURFACE_ROLES`."""
    nodes = np.asarray(nodes, dtype=np.int64)
    return Surface(name=name, nodes=nodes, normals=chain_normals(xy_all[nodes]), role=role, side=side)


def chain_areas(xy: np.ndarray, axisym: bool, thickness: float) -> np.ndarray:
    """Tributary areas (mm²) of the nodes of a chain corner, mid, corner, mid, …, corner."""
    k = (len(xy) - 1) // 2
    tri = np.stack([xy[0:-1:2], xy[1::2], xy[2::2]], axis=1)[:k]
    W = edge_weights(tri, axisym, thickness)
    a = np.zeros(len(xy))
    for j in range(3):
        a[np.arange(k) * 2 + j] += W[:, j]
    return a


def side_pairs(bone_chain, stem_chain, xy, normal, axisym: bool, thickness: float):
    """Pairs of one interface side, chains ordered proximal → distal.

    Returns bone, stem, normal (m, 2), tangent (m, 2, distal), area, s.
    """
    bone_chain = np.asarray(bone_chain)
    stem_chain = np.asarray(stem_chain)
    p = xy[bone_chain]
    if np.abs(p - xy[stem_chain]).max() > 1e-9:
        raise ValueError("interface node sets are not conforming")
    seg = np.linalg.norm(np.diff(p, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)]) / seg.sum()
    t = np.gradient(p, axis=0)
    t /= np.linalg.norm(t, axis=1, keepdims=True)
    nrm = np.broadcast_to(np.asarray(normal, float), p.shape).copy()
    return bone_chain, stem_chain, nrm, t, chain_areas(p, axisym, thickness), s


def interface_from_sides(sides: Mapping[str, tuple]) -> Interface:
    """Concatenate per-side outputs of :func:`side_pairs` into an :class:`Interface`."""
    parts = list(sides.items())
    cat = lambda k: np.concatenate([v[k] for _, v in parts])  # noqa: E731
    pairs = ContactPairs(bone=cat(0), stem=cat(1), normal=cat(2), tangent=cat(3), area=cat(4))
    side = np.concatenate([[name] * len(v[0]) for name, v in parts])
    return Interface(pairs=pairs, side=side, s=cat(5))


def move_surfaces(geometry: GlobalGeometry, displacements: Mapping[str, np.ndarray],
                  held: np.ndarray | None = None,
                  node_displacements: Mapping[int, np.ndarray] | None = None) -> GlobalGeometry:
    """Move surface nodes by (k, 2) mm per named surface, and the nodes of
    ``node_displacements`` (node → (2,) mm: interface bone nodes that slide with an end,
    :mod:`~hipstab.globalmodel.interface_ends`); interior bone nodes follow smoothly.

    Bone nodes on the interface and ``held`` nodes stay unless moved so. Surface normals
    are recomputed; side plates keep their geometry (own_geometry elements).
    """
    prescribed: dict[int, np.ndarray] = {int(i): np.asarray(d, float)
                                         for i, d in (node_displacements or {}).items()}
    for name, d in displacements.items():
        surf = geometry.surfaces[name]
        d = np.asarray(d, float).reshape(len(surf.nodes), 2)
        for i, di in zip(surf.nodes, d):
            prescribed[int(i)] = di
    keep = [geometry.interface.pairs.bone]
    if held is not None:
        keep.append(np.asarray(held, dtype=np.int64))
    for name, surf in geometry.surfaces.items():  # unmoved surfaces stay put
        if name not in displacements:
            keep.append(surf.nodes)
    keep = np.setdiff1d(np.concatenate(keep), np.array(list(prescribed), dtype=np.int64))
    mesh = geometry.mesh.moved(prescribed, geometry.mesh.region_mask("bone"), held=keep)
    surfaces = {k: attrs.evolve(s, normals=chain_normals(mesh.nodes[s.nodes]))
                for k, s in geometry.surfaces.items()}
    return attrs.evolve(geometry, mesh=mesh, surfaces=surfaces)
