"""Quad8 meshes built from structured blocks in code (no mesh generator).

A :class:`Mesh` holds the DOF nodes and, per element, its own geometry. Normally an element's
geometry is the position of its nodes; elements flagged ``own_geometry`` (the side plates) keep
their geometry when the bone's nodes move, while still sharing the bone's displacement DOFs.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import ClassVar

import attrs
import numpy as np

from . import motion, quality


def _arr(dtype):
    return lambda a: np.asarray(a, dtype=dtype)


@attrs.frozen(eq=False)
class Mesh:
    """Quad8 mesh (VTK quad8 node order, counter-clockwise)."""

    dim: ClassVar[int] = 2
    """Space dimension (:class:`~.protocol.FEMesh`; a tet10 :class:`~.solid3d.Solid` has 3)."""
    element: ClassVar[str] = "quad8"
    """Element type: 8-node serendipity quadrilaterals (:class:`~.protocol.FEMesh`)."""
    vtk_cell: ClassVar[str] = "quad8"

    nodes: np.ndarray = attrs.field(converter=_arr(float), metadata={"unit": "mm", "doc": "(N, 2) DOF node coordinates"})
    elements: np.ndarray = attrs.field(converter=_arr(np.int64), metadata={"doc": "(E, 8) node indices"})
    region: np.ndarray = attrs.field(converter=_arr(np.int64), metadata={"doc": "(E,) index into region_names"})
    region_names: tuple[str, ...] = attrs.field(converter=tuple)
    thickness: np.ndarray = attrs.field(converter=_arr(float), metadata={"unit": "mm", "doc": "(E,) out-of-plane thickness (plane strain)"})
    geom: np.ndarray = attrs.field(converter=_arr(float), metadata={"unit": "mm", "doc": "(E, 8, 2) element geometry"})
    own_geometry: np.ndarray = attrs.field(converter=_arr(bool), metadata={"doc": "(E,) geometry independent of node motion"})

    @property
    def connectivity(self) -> np.ndarray:
        return self.elements

    @property
    def n_nodes(self) -> int:
        return len(self.nodes)

    @property
    def n_elements(self) -> int:
        return len(self.elements)

    def region_mask(self, name: str) -> np.ndarray:
        """Boolean element mask of region ``name`` (all False if absent)."""
        if name not in self.region_names:
            return np.zeros(self.n_elements, dtype=bool)
        return self.region == self.region_names.index(name)

    def region_nodes(self, name: str) -> np.ndarray:
        """Sorted node indices used by elements of region ``name``."""
        return np.unique(self.elements[self.region_mask(name)])

    def count(self, name: str) -> int:
        return int(self.region_mask(name).sum())

    def scaled_jacobian(self, mask: np.ndarray | None = None) -> np.ndarray:
        """Minimum scaled Jacobian per element in ``mask`` (all by default; :mod:`.quality`)."""
        return quality.scaled_jacobian(self, mask)

    def moved(self, prescribed: Mapping[int, np.ndarray], region_mask: np.ndarray,
              held: np.ndarray | None = None) -> "Mesh":
        """Copy where the ``prescribed`` nodes move by their (2,) displacements (mm) and the
        other nodes of the region follow (:func:`.motion.move_nodes`)."""
        return motion.move_nodes(self, prescribed, region_mask, held)

    def with_nodes(self, nodes: np.ndarray) -> "Mesh":
        """Copy with moved nodes; elements without own geometry follow their nodes."""
        nodes = np.asarray(nodes, dtype=float)
        geom = self.geom.copy()
        follow = ~self.own_geometry
        geom[follow] = nodes[self.elements[follow]]
        return attrs.evolve(self, nodes=nodes, geom=geom)


def block(x_edges: Sequence[float], y_edges: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    """Structured quad8 block on a tensor grid of element edges.

    Returns node coordinates (n, 2) and elements (nx·ny, 8), counter-clockwise.

    >>> p, t = block([0, 1, 2], [0, 1])
    >>> p.shape, t.shape
    ((13, 2), (2, 8))
    """
    xe = np.asarray(x_edges, dtype=float)
    ye = np.asarray(y_edges, dtype=float)
    nx, ny = len(xe) - 1, len(ye) - 1
    xs = np.empty(2 * nx + 1)
    xs[0::2] = xe
    xs[1::2] = (xe[:-1] + xe[1:]) / 2
    ys = np.empty(2 * ny + 1)
    ys[0::2] = ye
    ys[1::2] = (ye[:-1] + ye[1:]) / 2
    index = -np.ones((2 * nx + 1, 2 * ny + 1), dtype=np.int64)
    pts = []
    for i in range(2 * nx + 1):
        for j in range(2 * ny + 1):
            if i % 2 == 1 and j % 2 == 1:
                continue  # serendipity: no centre node
            index[i, j] = len(pts)
            pts.append((xs[i], ys[j]))
    elems = []
    for ey in range(ny):
        for ex in range(nx):
            i, j = 2 * ex, 2 * ey
            elems.append([index[i, j], index[i + 2, j], index[i + 2, j + 2], index[i, j + 2],
                          index[i + 1, j], index[i + 2, j + 1], index[i + 1, j + 2], index[i, j + 1]])
    return np.array(pts), np.array(elems, dtype=np.int64)


def graded(breaks: Sequence[float], counts: Sequence[int]) -> np.ndarray:
    """Element edges: uniform ``counts[k]`` elements between ``breaks[k]`` and ``breaks[k+1]``."""
    out = [float(breaks[0])]
    for a, b, n in zip(breaks[:-1], breaks[1:], counts):
        out.extend(np.linspace(a, b, int(n) + 1)[1:])
    return np.array(out)


class MeshBuilder:
    """Collects blocks; nodes coincide (are merged) only within the same ``group``.

    Bone and side plates share a group (coincident nodes are the bone's nodes); the stem has
    its own group, so the interface gets two conforming node sets.
    """

    def __init__(self, tol: float = 1e-7):
        self.tol = tol
        self.nodes: list[tuple[float, float]] = []
        self._keys: dict[tuple[str, int, int], int] = {}
        self.elements: list[np.ndarray] = []
        self.regions: list[str] = []
        self.thickness: list[float] = []
        self.own: list[bool] = []
        self.groups: dict[str, set[int]] = {}

    def _node(self, group: str, x: float, y: float) -> int:
        key = (group, int(round(x / self.tol)), int(round(y / self.tol)))
        i = self._keys.get(key)
        if i is None:
            i = len(self.nodes)
            self.nodes.append((x, y))
            self._keys[key] = i
            self.groups.setdefault(group, set()).add(i)
        return i

    def add_block(self, region: str, x_edges, y_edges, thickness: float = 1.0,
                  group: str | None = None, own_geometry: bool = False) -> None:
        p, t = block(x_edges, y_edges)
        ids = np.array([self._node(group or region, x, y) for x, y in p])
        for e in t:
            self.elements.append(ids[e])
            self.regions.append(region)
            self.thickness.append(float(thickness))
            self.own.append(own_geometry)

    def find(self, group: str, x: float, y: float) -> int:
        """Node index of the node of ``group`` at (x, y); KeyError if none."""
        return self._keys[(group, int(round(x / self.tol)), int(round(y / self.tol)))]

    def build(self) -> Mesh:
        names = tuple(dict.fromkeys(self.regions))
        nodes = np.array(self.nodes)
        elements = np.array(self.elements)
        return Mesh(nodes=nodes, elements=elements,
                    region=np.array([names.index(r) for r in self.regions]),
                    region_names=names, thickness=np.array(self.thickness),
                    geom=nodes[elements], own_geometry=np.array(self.own))
