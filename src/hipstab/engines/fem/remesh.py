"""Quad8 meshes of planar regions by gmsh, with every boundary node prescribed.

A region is given as a closed ring of boundary nodes ``corner, mid, corner, mid, …`` (the
last mid closes the ring back to the first corner), the region on the left of travel. The
mesh's boundary edges are exactly the ring's (corner, mid, corner) triples: gmsh places one
element edge on each straight line between consecutive ring corners and the mid nodes are
then set to the ring's. Interior nodes are gmsh's (all-quadrilateral, recombined, incomplete
second order). The inside size follows the boundary spacing, capped at a maximum, or a
:class:`Grading` (a size growing with the distance from flagged boundary edges).

Curved boundary edges (a ring's mid node off its chord) bend the interior edges of their
elements by a pseudo-elastic extension (:func:`curve_interior`), as gmsh's elastic high-order
optimisation does, but computed here: gmsh's own moves interior nodes by up to 1e-9 mm
differently from one process to the next.

Deterministic: gmsh runs single-threaded with fixed options and is initialised afresh on
every call, and the curving is a sparse direct solve, so the same rings give bit-identical
meshes in every process.
"""

from __future__ import annotations

from collections.abc import Sequence

import attrs
import numpy as np

from .quality import scaled_jacobian_of

FLIP = [0, 3, 2, 1, 7, 6, 5, 4]
"""Quad8 node order of the same element with the other orientation."""

ATTEMPTS = ((6, 1), (5, 1), (8, 1))
"""(Mesh.Algorithm, Mesh.RecombinationAlgorithm) a remesh tries in turn (frontal-Delaunay,
Delaunay, frontal-quad; blossom recombination) until one reaches :data:`GOOD_ENOUGH`, at the
sizes of :data:`SIZE_FACTORS`; of the all-quadrilateral results the one with the best worst
scaled Jacobian is kept (the first of equals), so the choice depends on the rings alone."""
FALLBACK = ((9, 1),)
"""Tried only when no attempt of :data:`ATTEMPTS` gives quadrilaterals only."""
SIZE_FACTORS = (1.0, 0.5, 0.8, 1.25)
"""Factors on the inside element size tried in turn while no attempt at the previous ones
gave quadrilaterals only with a worst scaled Jacobian of at least :data:`ACCEPTABLE`."""
ACCEPTABLE = 0.3
GOOD_ENOUGH = 0.5
"""An attempt whose worst scaled Jacobian reaches this is taken without trying the rest."""


GROWTH = 0.2
"""Growth of the wanted element edge length per mm of distance from the focus surfaces of a
:class:`Grading` (mm/mm: neighbouring edges differ by about 20 %)."""


@attrs.frozen(eq=False)
class Grading:
    """Wanted element edge length (mm): ``fine_mm`` on the focus curves (sampled by the
    points ``near`` (P, 2)), growing by ``growth`` per mm of distance from them, at most
    ``size_mm``."""

    near: np.ndarray = attrs.field(converter=lambda a: np.asarray(a, float))
    fine_mm: float
    size_mm: float
    growth: float = GROWTH

    @property
    def reach_mm(self) -> float:
        """Distance (mm) from the focus curves at which the size reaches ``size_mm``."""
        return max(self.size_mm - self.fine_mm, 0.0) / self.growth

    def __call__(self, points: np.ndarray) -> np.ndarray:
        from scipy.spatial import cKDTree

        d, _ = cKDTree(self.near).query(np.asarray(points, float).reshape(-1, 2))
        return np.minimum(self.size_mm, self.fine_mm + self.growth * d)


class MeshingError(ValueError):
    """The region cannot be meshed with quadrilaterals (the message says why)."""


def _options(size_max: float, algorithm: int, recombination: int) -> None:
    import gmsh

    set_ = gmsh.option.setNumber
    set_("General.Terminal", 0)
    set_("General.NumThreads", 1)
    set_("Mesh.MaxNumThreads2D", 1)
    set_("Mesh.RecombineAll", 1)
    set_("Mesh.Algorithm", algorithm)
    set_("Mesh.RecombinationAlgorithm", recombination)
    set_("Mesh.SecondOrderIncomplete", 1)
    set_("Mesh.MeshSizeFromPoints", 1)
    set_("Mesh.MeshSizeExtendFromBoundary", 1)
    set_("Mesh.MeshSizeFromCurvature", 0)
    set_("Mesh.MeshSizeMax", float(size_max))
    set_("Mesh.RandomFactor", 1e-9)
    set_("Mesh.Smoothing", 2)


def _ring_sizes(corners: np.ndarray, size_max: float) -> np.ndarray:
    """Mesh size at each ring corner: the mean length of its two boundary edges (≤ size_max)."""
    d = np.linalg.norm(np.roll(corners, -1, axis=0) - corners, axis=1)
    return np.minimum(0.5 * (d + np.roll(d, 1)), size_max)


def _background(grading: Grading, size_max: float, lines) -> None:
    """gmsh's background size: ``grading``'s law from the distance to the curves ``lines``,
    capped at ``size_max``."""
    import gmsh

    f = gmsh.model.mesh.field
    dist = f.add("Distance")
    f.setNumbers(dist, "CurvesList", [float(t) for t in lines])
    f.setNumber(dist, "Sampling", 16)
    th = f.add("Threshold")
    f.setNumber(th, "InField", dist)
    f.setNumber(th, "SizeMin", min(grading.fine_mm, size_max))
    f.setNumber(th, "SizeMax", size_max)
    f.setNumber(th, "DistMin", 0.0)
    f.setNumber(th, "DistMax", max(size_max - grading.fine_mm, 0.0) / grading.growth + 1e-9)
    f.setAsBackgroundMesh(th)


def _mesh_once(rings, size_max, algorithm, recombination, grading=None, focus=None):
    import gmsh

    # not interruptible: gmsh would set SIGINT to SIG_DFL for good (its initialize keeps the
    # previous handler in a local, so finalize never restores it), which in a thread other
    # than the main one (a dask worker's task) raises, leaving gmsh initialised and every
    # later mesh of the process failed
    gmsh.initialize(readConfigFiles=False, interruptible=False)
    try:
        _options(size_max, algorithm, recombination)
        gmsh.model.add("region")
        geo = gmsh.model.geo
        point_tags, line_tags, surfaces = [], [], []
        for ring in rings:
            corners = ring[0::2]
            sizes = _ring_sizes(corners, size_max)
            pts = [geo.addPoint(float(x), float(y), 0.0, float(h)) for (x, y), h in zip(corners, sizes)]
            # each element edge as a curve through its corner, mid and corner node, so that
            # second order puts a boundary line's one mid node on it
            lines = []
            for i in range(len(pts)):
                x, y = ring[2 * i + 1]
                mid = geo.addPoint(float(x), float(y), 0.0, float(sizes[i]))
                lines.append(geo.addSpline([pts[i], mid, pts[(i + 1) % len(pts)]]))
            surfaces.append(geo.addPlaneSurface([geo.addCurveLoop(lines)]))
            point_tags.append(pts)
            line_tags.append(lines)
        geo.synchronize()
        focus_lines = [] if grading is None else [t for lines, f in zip(line_tags, focus)
                                                  for t, on in zip(lines, f) if on]
        if focus_lines:
            _background(grading, size_max, focus_lines)
        for lines in line_tags:
            for tag in lines:
                gmsh.model.mesh.setTransfiniteCurve(tag, 2)
        for s in surfaces:
            gmsh.model.mesh.setRecombine(2, s)
        gmsh.model.mesh.generate(2)
        gmsh.model.mesh.optimize("Laplace2D", niter=5)
        gmsh.model.mesh.setOrder(2)
        tags, xyz, _ = gmsh.model.mesh.getNodes()
        index = {int(t): i for i, t in enumerate(tags)}
        xy = np.asarray(xyz, float).reshape(-1, 3)[:, :2].copy()
        elements, left = [], []
        for s in surfaces:
            types, _, nodes = gmsh.model.mesh.getElements(2, s)
            for tp, nd in zip(types, nodes):
                name, _, _, n_per, *_ = gmsh.model.mesh.getElementProperties(tp)
                if n_per == 8:
                    elements.append(np.asarray(nd, np.int64).reshape(-1, 8))
                else:
                    tri = np.vectorize(index.get, otypes=[np.int64])(np.asarray(nd, np.int64).reshape(-1, n_per))
                    left.append(xy[tri].mean(axis=1))
        if left:
            at = np.vstack(left)
            return None, f"{len(at)} triangles left (the first at x {at[0, 0]:.1f}, y {at[0, 1]:.1f} mm)"
        ring_nodes = []
        for pts, lines in zip(point_tags, line_tags):
            corner = [index[int(gmsh.model.mesh.getNodes(0, p)[0][0])] for p in pts]
            mids = []
            for tag in lines:
                nt = gmsh.model.mesh.getNodes(1, tag)[0]
                if len(nt) != 1:
                    return None, f"a boundary line carries {len(nt)} inner nodes, not 1"
                mids.append(index[int(nt[0])])
            ring = np.empty(2 * len(corner), np.int64)
            ring[0::2], ring[1::2] = corner, mids
            ring_nodes.append(ring)
        el = np.vectorize(index.get, otypes=[np.int64])(np.concatenate(elements)) if elements else np.zeros((0, 8), np.int64)
        return (xy, el, ring_nodes), ""
    finally:
        gmsh.finalize()


def mesh_rings(rings: Sequence[np.ndarray], size_max: float, grading: Grading | None = None,
               focus: Sequence[np.ndarray] | None = None):
    """All-quad8 mesh of the regions bounded by ``rings`` (each (2k, 2), see the module doc).

    ``grading`` (with ``focus``: per ring, a flag per element edge, i.e. per ring corner and
    the edge that follows it) sets the inside element size from the distance to the flagged
    edges (:class:`Grading`); without it the size follows the boundary spacing alone.

    Returns ``(nodes (N, 2), elements (E, 8) counter-clockwise, ring_nodes)`` where
    ``ring_nodes[i][j]`` is the mesh node of point j of ring i (its coordinates are the
    ring's, exactly). Raises :class:`MeshingError` if no attempt (:data:`ATTEMPTS`, then
    :data:`FALLBACK`, at the sizes of :data:`SIZE_FACTORS`) gives quadrilaterals only, or if
    a ring is not a simple closed polygon.
    """
    rings = [np.asarray(r, float) for r in rings]
    for r in rings:
        if len(r) < 8 or len(r) % 2:
            raise MeshingError(f"a ring needs an even number of nodes >= 8, got {len(r)}")
        if _self_intersects(r[0::2]):
            raise MeshingError("the bone outline intersects itself")
    why, best, best_q = [], None, -np.inf
    tries = [(f, a, r) for f in SIZE_FACTORS for a, r in ATTEMPTS + FALLBACK]
    for factor, algorithm, recombination in tries:
        if best_q >= GOOD_ENOUGH:
            break
        if (algorithm, recombination) in FALLBACK and best is not None:
            continue  # the fallbacks only when nothing worked at this size
        if (algorithm, recombination) == ATTEMPTS[0] and best_q >= ACCEPTABLE:
            break  # another size only while nothing acceptable was found
        try:
            out, problem = _mesh_once(rings, factor * size_max, algorithm, recombination, grading, focus)
        except Exception as exc:  # gmsh reports failures as plain exceptions
            out, problem = None, f"gmsh: {exc}"
        if out is None:
            why.append(f"size x{factor:g}, algorithm {algorithm}: {problem}")
            continue
        xy, el, ring_nodes = out
        for r, nodes in zip(rings, ring_nodes):
            xy[nodes] = r  # the prescribed boundary, exactly (gmsh put the mids on straight lines)
        corners = xy[el[:, :4]]
        x, y = corners[..., 0], corners[..., 1]
        area2 = np.sum(x * np.roll(y, -1, axis=1) - np.roll(x, -1, axis=1) * y, axis=1)
        el = np.where((area2 < 0)[:, None], el[:, FLIP], el)
        try:
            xy = curve_interior(xy, el, np.concatenate([nodes[1::2] for nodes in ring_nodes]))
        except ValueError as exc:  # a straight-sided element folded: gmsh's quads are convex
            why.append(f"size x{factor:g}, algorithm {algorithm}: {exc}")
            continue
        q = float(scaled_jacobian_of(xy[el]).min(initial=1.0))
        if q > best_q:
            best, best_q = (xy, el, ring_nodes), q
    if best is None:
        raise MeshingError("no all-quadrilateral mesh (" + "; ".join(why) + ")")
    xy, el, ring_nodes = best
    used = np.unique(el)  # gmsh also meshes the curves' mid points: nodes of no element
    renum = -np.ones(len(xy), np.int64)
    renum[used] = np.arange(len(used))
    xy, el, ring_nodes = xy[used], renum[el], [renum[r] for r in ring_nodes]
    if any((r < 0).any() for r in ring_nodes):
        raise MeshingError("a boundary node is in no element")
    return xy, el, ring_nodes


def curve_interior(xy: np.ndarray, elements: np.ndarray, boundary_mids: np.ndarray) -> np.ndarray:
    """Node coordinates with every element edge straight except where a boundary mid node
    (``boundary_mids``, kept where ``xy`` has them) lies off its chord; those offsets spread
    into the interior mid nodes by the pseudo-elastic extension of
    :func:`hipstab.engines.fem.motion.move_nodes` on the straight-sided mesh, all corner nodes
    held (the elastic analogy of high-order meshing; quad8 ``elements`` counter-clockwise).

    Nodes of no element keep their coordinates. Raises ``ValueError`` if a straight-sided
    element is inverted.
    """
    from .mesh import Mesh
    from .motion import move_nodes

    xy = np.asarray(xy, float)
    el = np.asarray(elements, np.int64)
    boundary_mids = np.asarray(boundary_mids, np.int64)
    straight = xy.copy()
    for j in range(4):
        straight[el[:, 4 + j]] = 0.5 * (xy[el[:, j]] + xy[el[:, (j + 1) % 4]])
    offset = xy[boundary_mids] - straight[boundary_mids]
    bent = np.flatnonzero(np.any(offset != 0.0, axis=1))
    out = straight
    if len(bent):
        mesh = Mesh(nodes=straight, elements=el, region=np.zeros(len(el), np.int64),
                    region_names=("region",), thickness=np.ones(len(el)), geom=straight[el],
                    own_geometry=np.zeros(len(el), bool))
        held = np.unique(np.concatenate([el[:, :4].ravel(), boundary_mids]))
        out = move_nodes(mesh, {int(boundary_mids[i]): offset[i] for i in bent},
                         np.ones(len(el), bool), held=held).nodes
    out[boundary_mids] = xy[boundary_mids]  # exactly the ring's, not straight + offset
    return out


def _self_intersects(poly: np.ndarray) -> bool:
    """Whether a closed polygon has two non-adjacent edges that cross or touch."""
    a = poly
    b = np.roll(poly, -1, axis=0)
    n = len(a)
    d = b - a
    for i in range(n):
        j = np.arange(i + 2, n if i else n - 1)
        if j.size == 0:
            continue
        p, r = a[i], d[i]
        q, s = a[j], d[j]
        rxs = r[0] * s[:, 1] - r[1] * s[:, 0]
        qp = q - p
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (qp[:, 0] * s[:, 1] - qp[:, 1] * s[:, 0]) / rxs
            u = (qp[:, 0] * r[1] - qp[:, 1] * r[0]) / rxs
        hit = (np.abs(rxs) > 1e-14) & (t >= 0) & (t <= 1) & (u >= 0) & (u <= 1)
        if hit.any():
            return True
    return False


def serendipity(ref: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Quad8 shape functions (P, 8) and their gradients (P, 8, 2) at points ``ref`` (P, 2) of
    the reference square [0, 1]² (closed form of :func:`hipstab.engines.fem.element.shape`)."""
    r = np.asarray(ref, float)
    s, t = 2.0 * r[:, 0] - 1.0, 2.0 * r[:, 1] - 1.0
    sc = np.array([-1.0, 1.0, 1.0, -1.0])
    tc = np.array([-1.0, -1.0, 1.0, 1.0])
    S, T = s[:, None], t[:, None]
    N = np.empty((len(r), 8))
    dN = np.empty((len(r), 8, 2))
    a, b = 1 + S * sc, 1 + T * tc
    N[:, :4] = 0.25 * a * b * (S * sc + T * tc - 1)
    dN[:, :4, 0] = 0.25 * sc * b * (2 * S * sc + T * tc)
    dN[:, :4, 1] = 0.25 * tc * a * (S * sc + 2 * T * tc)
    # mids 4 (t = -1), 6 (t = +1): 0.5 (1 - s²)(1 ± t); 5 (s = +1), 7 (s = -1): 0.5 (1 ± s)(1 - t²)
    for k, tt in ((4, -1.0), (6, 1.0)):
        N[:, k] = 0.5 * (1 - s * s) * (1 + t * tt)
        dN[:, k, 0] = -s * (1 + t * tt)
        dN[:, k, 1] = 0.5 * (1 - s * s) * tt
    for k, ss in ((5, 1.0), (7, -1.0)):
        N[:, k] = 0.5 * (1 + s * ss) * (1 - t * t)
        dN[:, k, 0] = 0.5 * ss * (1 - t * t)
        dN[:, k, 1] = -t * (1 + s * ss)
    return N, dN * 2.0  # d/d(ref) = 2 d/d(s, t)


def _invert(geom, pts, ip, ie):
    """Newton inverse maps of candidate (point ip, element ie) pairs: (ξ, how far outside)."""
    g = geom[ie]
    p = pts[ip]
    xi = np.full((len(ip), 2), 0.5)
    for _ in range(15):
        N, dN = serendipity(xi)
        x = np.einsum("ca,cai->ci", N, g)
        J = np.einsum("cai,cak->cik", g, dN)
        det = J[:, 0, 0] * J[:, 1, 1] - J[:, 0, 1] * J[:, 1, 0]
        det = np.where(np.abs(det) < 1e-30, 1e-30, det)
        r = p - x
        step = np.column_stack([(J[:, 1, 1] * r[:, 0] - J[:, 0, 1] * r[:, 1]) / det,
                                (-J[:, 1, 0] * r[:, 0] + J[:, 0, 0] * r[:, 1]) / det])
        xi = np.clip(xi + step, -0.5, 1.5)
    N, _ = serendipity(xi)
    miss = np.linalg.norm(np.einsum("ca,cai->ci", N, g) - p, axis=1)
    outside = np.maximum(np.abs(xi - 0.5).max(axis=1) - 0.5, 0.0) + (miss > 1e-8)
    return xi, outside


def _best(ip, ie, xi, outside, n):
    order = np.lexsort((outside, ip))  # per point, the least-outside candidate first
    first = order[np.r_[True, ip[order][1:] != ip[order][:-1]]]
    elem, ref, out = np.empty(n, np.int64), np.empty((n, 2)), np.empty(n)
    elem[ip[first]], ref[ip[first]], out[ip[first]] = ie[first], xi[first], outside[first]
    return elem, ref, out


def locate(geom: np.ndarray, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The element of quad8 geometries ``geom`` (E, 8, 2) holding each point (P, 2), and its
    reference coordinates in [0, 1]².

    The inverse maps of the elements with the nearest centres are solved by Newton (then,
    for points not inside any of them, of every element within reach); a point outside all
    elements (round-off at the boundary) goes to the element it is least outside of, its
    reference coordinates clipped to the square.
    """
    from scipy.spatial import cKDTree

    pts = np.asarray(points, float)
    cen = geom.mean(axis=1)
    rad = np.linalg.norm(geom - cen[:, None], axis=2).max(axis=1)
    tree = cKDTree(cen)
    k = min(NEAREST, len(cen))
    _, near = tree.query(pts, k=k)
    near = np.asarray(near).reshape(len(pts), k)
    ip = np.repeat(np.arange(len(pts)), k)
    ie = near.ravel()
    xi, outside = _invert(geom, pts, ip, ie)
    elem, ref, out = _best(ip, ie, xi, outside, len(pts))
    again = np.flatnonzero(out > 1e-9)
    if again.size:  # not inside its nearest elements: try every element within reach
        lists = tree.query_ball_point(pts[again], 1.25 * rad.max() + 1e-9)
        ip2 = np.concatenate([np.full(len(c), i) for i, c in zip(again, lists)] + [again])
        ie2 = np.concatenate([np.asarray(c, np.int64) for c in lists] + [elem[again]])
        xi2, out2 = _invert(geom, pts, ip2, ie2)
        e2, r2, o2 = _best(ip2, ie2, xi2, out2, len(pts))
        elem[again], ref[again] = e2[again], r2[again]
    return elem, np.clip(ref, 0.0, 1.0)


NEAREST = 8
"""Elements (nearest centres) first tried for each point by :func:`locate`."""


def interpolate(values: np.ndarray, elem: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """Values (P, d) at reference points ``ref`` (P, 2) of elements ``elem`` of per-element
    nodal values ``values`` (E, 8, d)."""
    N, _ = serendipity(ref)
    return np.einsum("pa,pad->pd", N, values[elem])
