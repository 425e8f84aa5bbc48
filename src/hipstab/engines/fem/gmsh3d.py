"""Read a gmsh model's quadratic tetrahedra into a :class:`~.solid3d.Solid`, bodies split.

The model is meshed by the caller (any geometry); volumes are grouped into named regions.
Regions listed in ``detach`` get their own copies of the nodes they share with other regions:
a conforming mesh of two touching bodies becomes two bodies with matched nodes on their
common surface, the node-to-node contact interface.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager

import attrs
import numpy as np

from .solid3d import Solid, solid_from_tet10

TET10 = 11
"""gmsh's element type number of the 10-node tetrahedron."""


def read_tet10(regions: Mapping[str, Sequence[int]], detach: Sequence[str] = ()
               ) -> tuple[Solid, list[str], np.ndarray]:
    """The meshed gmsh model's tet10 elements of each region's volume entities.

    Returns the solid (``region`` numbers index the returned names), the region names and
    the (k, 2) point pairs (detached copy, original) at the same place.
    """
    import gmsh

    tags, coords, _ = gmsh.model.mesh.getNodes()
    index = np.full(int(tags.max()) + 1, -1, np.int64)
    index[tags.astype(np.int64)] = np.arange(len(tags))
    nodes = coords.reshape(-1, 3)
    names = list(regions)
    conn, reg = [], []
    for r, name in enumerate(names):
        for vol in regions[name]:
            types, _, enodes = gmsh.model.mesh.getElements(3, int(vol))
            for t, en in zip(types, enodes):
                if t != TET10:
                    raise ValueError(f"volume {vol}: element type {t} is not a 10-node tetrahedron "
                                     "(mesh with order 2 and no recombination)")
                c = index[np.asarray(en, np.int64).reshape(-1, 10)]
                conn.append(c)
                reg.append(np.full(len(c), r))
    tets = np.vstack(conn)
    region = np.concatenate(reg)
    pairs = []
    for name in detach:
        r = names.index(name)
        mine = np.unique(tets[region == r])
        others = np.unique(tets[region != r])
        shared = np.intersect1d(mine, others)
        if shared.size == 0:
            continue
        new = len(nodes) + np.arange(len(shared))
        nodes = np.vstack([nodes, nodes[shared]])
        remap = np.arange(len(nodes))
        remap[shared] = new
        tets[region == r] = remap[tets[region == r]]
        pairs.append(np.column_stack([new, shared]))
    solid = attrs.evolve(solid_from_tet10(nodes, tets, region, order="gmsh"), names=names)
    where = np.full(len(nodes), -1, np.int64)
    where[solid.source] = np.arange(solid.n_points)
    pp = where[np.vstack(pairs)] if pairs else np.zeros((0, 2), np.int64)
    return solid, names, pp


@contextmanager
def gmsh_model(name: str) -> Iterator[None]:
    """A fresh gmsh model ``name``, single-threaded and silent (deterministic meshes); removed
    when the block ends normally, gmsh finalised if this call initialised it."""
    import gmsh

    own = not gmsh.isInitialized()
    if own:
        gmsh.initialize(interruptible=False)  # keeps SIGINT; works off the main thread (remesh.py)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.option.setNumber("General.NumThreads", 1)
        gmsh.model.add(name)
        yield
        gmsh.model.remove()
    finally:
        if own:
            gmsh.finalize()


def rod_in_tube(r_inner: float, r_outer: float, tube_z: tuple[float, float],
                rod_z: tuple[float, float], size: float, quarter: bool = False
                ) -> tuple[Solid, list[str], np.ndarray]:
    """A solid rod (radius ``r_inner``, z over ``rod_z``) inside a tube (``r_inner``–``r_outer``,
    z over ``tube_z``) along the z axis, meshed conformingly with quadratic tetrahedra of size
    ``size`` (mm) and split on their common surface: regions ``tube`` and ``rod``, and the
    (k, 2) point pairs (tube point, rod point). ``quarter`` keeps x ≥ 0, y ≥ 0 only.
    """
    import gmsh

    with gmsh_model("rod_in_tube"):
        occ = gmsh.model.occ
        z0, z1 = tube_z
        s0, s1 = rod_z
        outer = occ.addCylinder(0, 0, z0, 0, 0, z1 - z0, r_outer)
        hole = occ.addCylinder(0, 0, z0, 0, 0, z1 - z0, r_inner)
        tube, _ = occ.cut([(3, outer)], [(3, hole)])
        rod = occ.addCylinder(0, 0, s0, 0, 0, s1 - s0, r_inner)
        ents, _ = occ.fragment(tube, [(3, rod)])
        if quarter:
            lo, hi = min(z0, s0), max(z1, s1)
            box = occ.addBox(0, 0, lo - 1, 2 * r_outer, 2 * r_outer, hi - lo + 2)
            ents, _ = occ.intersect(ents, [(3, box)])
        occ.synchronize()
        vols = [t for d, t in gmsh.model.getEntities(3)]
        inner = [v for v in vols if _inside_rod(v, r_inner)]
        gmsh.option.setNumber("Mesh.MeshSizeMax", size)
        gmsh.model.mesh.generate(3)
        gmsh.model.mesh.setOrder(2)
        solid, names, pairs = read_tet10({"tube": [v for v in vols if v not in inner], "rod": inner},
                                         detach=["tube"])
    return solid, names, pairs


def _inside_rod(volume: int, r_inner: float) -> bool:
    import gmsh

    xmin, ymin, _, xmax, ymax, _ = gmsh.model.getBoundingBox(3, volume)
    return max(abs(xmin), abs(xmax), abs(ymin), abs(ymax)) <= r_inner * (1 + 1e-6)
