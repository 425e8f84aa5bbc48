"""Remeshing the bone of a global geometry from its current outline (issue 17).

A global model describes its bone outline as rings of node chains (:class:`Chain`): its
remodeling surfaces, the bone side of the interface and the other boundary pieces (e.g. a
supported bottom edge), each ring with the bone on the left. :func:`remesh_bone` then

- resamples every chain marked ``resample`` evenly in arc length along its quadratic element
  edges, keeping its end nodes, its kinks, the nodes of the model's node sets
  (``load_sets``: supports, load points) and its node count (so every surface keeps its node
  count and the history its layout);
- meshes the rings with gmsh (:func:`hipstab.engines.fem.remesh.mesh_rings`), size ``size_mm``
  inside, the boundary spacing at the boundary (with ``surface_size_mm``, both graded from
  that size on the ``focus`` surfaces, :class:`~hipstab.engines.fem.remesh.Grading`);
- keeps every node and element of the other regions (the stem, side-plate nodes off the
  bone) and the interface nodes exactly (same coordinates; the interface pairs, their
  normals, tangents and areas carry over unchanged, only the node numbers change);
- rebuilds the side plates (region ``plate``: own geometry, the bone's DOFs). A plate element
  that is a twin of a bone element (the same nodes) is rebuilt on the new bone mesh: every
  new bone element whose centre lies in a bone element with a plate twin gets a twin whose
  geometry is the *reference* position of its nodes — interpolated from the old twins'
  geometry — so the plates keep their original extent and shape while they share the new
  bone nodes' DOFs (a twin whose interpolated reference geometry folds — next to bone
  without plates, whose nodes carry no reference position — takes its bone element's
  geometry). Other plate elements (over the canal and the stem) are kept, their bone
  nodes mapped to the resampled chains;
- maps fixed DOFs and node sets to the new numbering (a chain node to the node at the same
  place of its resampled chain).

The result depends on the outline alone (gmsh is deterministic with fixed options), which
is what lets a resumed run replay its remesh events bit-identically.
"""

from __future__ import annotations

from collections.abc import Sequence

import attrs
import numpy as np

from hipstab.engines.fem.mesh import Mesh
from hipstab.engines.fem.quality import scaled_jacobian_of
from hipstab.engines.fem.remesh import Grading, MeshingError, interpolate, locate, mesh_rings
from .geometry import chain_normals
from .protocol import GlobalGeometry

MIN_TWIN_JACOBIAN = 0.05
"""A rebuilt plate twin whose reference geometry is worse than this (folded) takes the
geometry of its bone element instead."""
SAMPLES_PER_EDGE = 32
"""Points per quadratic edge on which chain arc length is measured when resampling."""


class RemeshError(ValueError):
    """The bone outline can no longer be meshed (the message says why)."""


@attrs.frozen(eq=False)
class Chain:
    """A piece of a bone outline ring: ordered bone nodes corner, mid, …, corner.

    ``surface`` names the remodeling surface it is (its new nodes replace the surface's),
    ``resample`` whether its nodes are redistributed evenly (interface chains are not).
    """

    nodes: np.ndarray = attrs.field(converter=lambda a: np.asarray(a, np.int64))
    resample: bool = True
    surface: str | None = None


def edge_chain(geometry: GlobalGeometry, set_name: str, lo: int, hi: int) -> Chain:
    """The bone nodes of node set ``set_name`` (e.g. a supported bottom edge along x, or r)
    from node ``lo`` to node ``hi``, ordered by x: the ring's chain between the ends of two
    side surfaces, resampled. Raises ``RemeshError`` when the set's nodes between them do
    not run from one to the other."""
    xy = geometry.mesh.nodes
    ids = np.intersect1d(geometry.load_sets[set_name], geometry.mesh.region_nodes("bone"))
    ids = ids[(xy[ids, 0] >= xy[lo, 0] - 1e-9) & (xy[ids, 0] <= xy[hi, 0] + 1e-9)]
    ids = ids[np.argsort(xy[ids, 0], kind="stable")]
    if len(ids) < 3 or ids[0] != lo or ids[-1] != hi:
        raise RemeshError(f"the bone's {set_name} edge does not join its side surfaces")
    return Chain(ids, resample=True)


def _dense(xy: np.ndarray) -> np.ndarray:
    """Points along the quadratic edges (corner, mid, corner) of a chain."""
    k = (len(xy) - 1) // 2
    t = np.linspace(0.0, 1.0, SAMPLES_PER_EDGE + 1)[:-1]
    Nc = np.column_stack([2 * (t - 0.5) * (t - 1), 4 * t * (1 - t), 2 * t * (t - 0.5)])
    parts = [Nc @ xy[2 * e:2 * e + 3] for e in range(k)]
    return np.vstack(parts + [xy[-1:]])


KINK_DEG = 30.0
"""A chain corner node where the outline turns by more than this (degrees) stays in place
when the chain is resampled (a corner of the outline, e.g. the trochanter's)."""


def _cuts(xy: np.ndarray, pinned: np.ndarray) -> list[int]:
    """Chain positions that stay: the ends, the kinks and the pinned corner nodes."""
    d_in = xy[2:-1:2] - xy[1:-2:2]
    d_out = xy[3::2] - xy[2:-1:2]
    cos = np.einsum("ij,ij->i", d_in, d_out) / np.maximum(
        np.linalg.norm(d_in, axis=1) * np.linalg.norm(d_out, axis=1), 1e-300)
    kinks = 2 + 2 * np.flatnonzero(cos < np.cos(np.radians(KINK_DEG)))
    held = np.flatnonzero(pinned[2:-1:2]) * 2 + 2
    return [0, *np.union1d(kinks, held).tolist(), len(xy) - 1]


def _check(xy: np.ndarray, pinned) -> tuple[np.ndarray, np.ndarray]:
    xy = np.asarray(xy, float)
    if len(xy) < 3 or len(xy) % 2 == 0:
        raise ValueError(f"a chain has an odd number >= 3 of nodes, got {len(xy)}")
    return xy, np.zeros(len(xy), bool) if pinned is None else np.asarray(pinned, bool)


def resample_chain(xy: np.ndarray, pinned: np.ndarray | None = None, spacing=None) -> np.ndarray:
    """The chain's nodes (corner, mid, …, corner) moved to even arc-length spacing along its
    quadratic edges; the end nodes, the outline's kinks (:data:`KINK_DEG`) and the corner
    nodes flagged in ``pinned`` stay (bit-identical), each piece between them keeps its node
    count; a piece with a pinned mid node is left as it is. ``spacing`` (a callable, points
    (P, 2) → wanted edge length (P,) mm; None: even) grades the nodes: equal steps of
    ∫ ds / spacing instead of arc length.

    >>> resample_chain(np.array([[0., 0.], [1., 0.], [3., 0.]]))[1].tolist()
    [1.5, 0.0]
    """
    xy, pinned = _check(xy, pinned)
    cuts = _cuts(xy, pinned)
    out = xy.copy()
    for a, b in zip(cuts[:-1], cuts[1:]):
        if not pinned[a + 1:b].any():
            out[a:b + 1] = _even(xy[a:b + 1], b - a + 1, spacing)
    return out


def refine_chain(xy: np.ndarray, pinned: np.ndarray | None, spacing, extra: bool = False):
    """Like :func:`resample_chain`, but every piece between kept nodes whose element edges are
    longer than ``spacing`` (mm; or a callable, points (P, 2) → edge length (P,) mm: the
    piece gets ⌈∫ ds / spacing⌉ edges, graded like it) gets as many more as bring them to it
    (never fewer); ``extra`` adds one more edge to the longest such piece (a ring needs an
    even edge count to be meshed with quadrilaterals only).

    Returns the new nodes and, per old node, its position in the new chain (-1: not kept).
    """
    xy, pinned = _check(xy, pinned)
    cuts = _cuts(xy, pinned)
    free = [(a, b) for a, b in zip(cuts[:-1], cuts[1:]) if not pinned[a + 1:b].any()]
    graded = callable(spacing)
    length = {p: (_measure(xy[p[0]:p[1] + 1], spacing)[-1] if graded else
                  np.linalg.norm(np.diff(_dense(xy[p[0]:p[1] + 1]), axis=0), axis=1).sum()) for p in free}
    longest = max(free, key=lambda p: length[p]) if (extra and free) else None
    parts, where, start = [], np.full(len(xy), -1, np.int64), 0
    for a, b in zip(cuts[:-1], cuts[1:]):
        piece = xy[a:b + 1]
        if (a, b) not in length:
            new = piece.copy()
            where[a:b + 1] = start + np.arange(b - a + 1)
        else:
            wanted = length[(a, b)] if graded else length[(a, b)] / spacing
            edges = max((b - a) // 2, int(np.ceil(wanted - 1e-9)))
            edges += (a, b) == longest
            new = _even(piece, 2 * edges + 1, spacing if graded else None)
            where[a], where[b] = start, start + len(new) - 1
        parts.append(new if not parts else new[1:])
        start += len(new) - 1
    return np.vstack(parts), where


def _measure(xy: np.ndarray, spacing=None) -> np.ndarray:
    """Cumulative arc length (mm; with ``spacing``: ∫ ds / spacing, edges) at the points of
    :func:`_dense` along a chain."""
    p = _dense(xy)
    ds = np.linalg.norm(np.diff(p, axis=0), axis=1)
    if spacing is not None:
        ds = ds / spacing(0.5 * (p[1:] + p[:-1]))
    return np.concatenate([[0.0], np.cumsum(ds)])


def _even(xy: np.ndarray, count: int, spacing=None) -> np.ndarray:
    """``count`` nodes along the chain at equal steps of arc length (with ``spacing``: of
    ∫ ds / spacing, :func:`_measure`), the ends kept."""
    p = _dense(xy)
    if spacing is None:
        arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))])
    else:
        arc = _measure(xy, spacing)
    target = np.linspace(0.0, arc[-1], count)
    out = np.column_stack([np.interp(target, arc, p[:, 0]), np.interp(target, arc, p[:, 1])])
    out[0], out[-1] = xy[0], xy[-1]
    return out


def _ring(chains: Sequence[Chain], nodes: np.ndarray, pinned: np.ndarray, refine_mm, grading=None):
    """(ring point coordinates, [(chain, new positions, old → new chain position)]) of one
    closed ring of chains; ``grading`` (None or a :class:`~hipstab.engines.fem.remesh.Grading`)
    grades the resampled and refined chains."""
    for i, c in enumerate(chains):
        nxt = chains[(i + 1) % len(chains)]
        if c.nodes[-1] != nxt.nodes[0]:
            raise RemeshError(f"outline chains do not join (node {c.nodes[-1]} then {nxt.nodes[0]})")

    def build(extra_for):
        placed = []
        for i, c in enumerate(chains):
            where = np.arange(len(c.nodes))
            if not c.resample:
                xy = nodes[c.nodes]
            elif refine_mm is None:
                xy = resample_chain(nodes[c.nodes], pinned[c.nodes], grading)
            else:
                xy, where = refine_chain(nodes[c.nodes], pinned[c.nodes],
                                         refine_mm if grading is None else grading, extra=i == extra_for)
            placed.append((c, xy, where))
        return placed

    placed = build(None)
    if refine_mm is not None and sum(len(xy) - 1 for _, xy, _ in placed) % 4:  # odd edge count
        grown = [i for i, (_, _, where) in enumerate(placed) if (where < 0).any()]  # refinable
        if not grown:
            raise RemeshError("the outline has an odd number of element edges and no chain to refine")
        spacing = [np.linalg.norm(np.diff(placed[i][1], axis=0), axis=1).max() for i in grown]
        placed = build(grown[int(np.argmax(spacing))])
    placed = _rebuild_tips(placed, pinned, grading)
    return np.vstack([xy[:-1] for _, xy, _ in placed]), placed


def _rebuild_tips(placed, pinned: np.ndarray, grading):
    """The placed chains of a ring with every sharp tip at the joint of two resampled
    chains rebuilt (:func:`rebuild_tip`) and every sharp tip at a joint that stays (an
    interface end, a load node) straightened (:func:`straighten_tip`), the chains changed
    resampled again."""
    placed = list(placed)
    for i in range(len(placed)):
        j = (i + 1) % len(placed)
        (c0, a, w0), (c1, b, w1) = placed[i], placed[j]
        if i == j or not (c0.resample or c1.resample):
            continue
        if c0.resample and c1.resample and not pinned[c0.nodes[-1]]:
            rebuilt = rebuild_tip(a, b)
        else:  # a held joint (an interface end, a load node): its free edges straightened
            rebuilt = straighten_tip(a, b, c0.resample, c1.resample)
        if rebuilt is None:
            continue
        a, b = rebuilt
        if c0.resample:
            placed[i] = (c0, resample_chain(a, _pins(c0, w0, len(a), pinned), grading), w0)
        if c1.resample:
            placed[j] = (c1, resample_chain(b, _pins(c1, w1, len(b), pinned), grading), w1)
    return placed


def _pins(chain: Chain, where: np.ndarray, count: int, pinned: np.ndarray) -> np.ndarray:
    """The pinned flags of a placed chain of ``count`` nodes (``where``: old → new position)."""
    out = np.zeros(count, bool)
    kept = where >= 0
    out[where[kept]] = pinned[chain.nodes[kept]]
    return out


TIP_DEG = 45.0
"""A joint of two resampled chains whose tip angle (:func:`tip_angle`) is below this is
rebuilt (:func:`rebuild_tip`): a quadrilateral at a tip of angle θ has a scaled Jacobian of
at most sin θ there (0.71 at 45°), whatever the mesher does inside."""
MIN_FACE_DEG = 10.0
"""Faces meeting at less than this (degrees) are taken as one straight line: no tip to rebuild."""


SPIKE_FRACTION = 0.75
"""A joint is a spike when it stands out beyond a face's line (through the corner nodes one
and two edges from it) by more than nothing and at most this fraction of its edge there:
farther out it is the outline's own shape (a pit beside a corner), not a lagging joint."""


def _protrusion(joint: np.ndarray, p: np.ndarray, q: np.ndarray) -> float:
    """Distance (mm) by which ``joint`` lies outside (right of, the region being on the left)
    the line through p and q, in the direction of travel from p to q; < 0 inside."""
    d = q - p
    return float(-(d[0] * (joint[1] - p[1]) - d[1] * (joint[0] - p[0])) / np.linalg.norm(d))


def _spike(joint: np.ndarray, p: np.ndarray, q: np.ndarray, near: np.ndarray) -> bool:
    """Whether ``joint`` stands out beyond the face line p→q as a spike (:data:`SPIKE_FRACTION`;
    ``near`` the corner node next to the joint on that face)."""
    out = _protrusion(joint, p, q)
    return 0.0 < out <= SPIKE_FRACTION * float(np.linalg.norm(joint - near))


def _tangents(before: np.ndarray, after: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Tangents at the joint of the last quadratic edge of ``before`` (into the joint) and
    the first of ``after`` (out of it)."""
    p0, pm, p1 = before[-3], before[-2], before[-1]
    q0, qm, q1 = after[0], after[1], after[2]
    return p0 - 4.0 * pm + 3.0 * p1, -3.0 * q0 + 4.0 * qm - q1


def _turn(u: np.ndarray, v: np.ndarray) -> float:
    """Signed angle (degrees, (-180, 180]) from direction u to direction v (+: left)."""
    return float(np.degrees(np.arctan2(u[0] * v[1] - u[1] * v[0], u @ v)))


def tip_angle(before: np.ndarray, after: np.ndarray) -> float:
    """Angle (degrees; below 0 where the edges fold over) of the region at the joint of two outline chains
    (``before`` ends where ``after`` starts; nodes corner, mid, …, corner; the region on the
    left) between the tangents of their quadratic edges there: what the element at that
    node sees (a straight-sided corner's angle, or less where curved edges bend into it).

    >>> tip_angle(np.array([[0., 1.], [0., .5], [0., 0.]]), np.array([[0., 0.], [.5, 0.], [1., 0.]]))
    90.0
    """
    a, b = np.asarray(before, float), np.asarray(after, float)
    t_in, t_out = _tangents(a, b)
    c_in, c_out = a[-1] - a[-3], b[2] - b[0]  # the edges' chords
    # the turn of the chords plus each tangent's deviation from its chord: continuous where
    # curved edges bend the tangents past each other (a folded tip: angle below 0)
    turn = _turn(c_in, c_out) + _turn(c_out, t_out) - _turn(c_in, t_in)
    return 180.0 - turn


def straighten_tip(before: np.ndarray, after: np.ndarray, free_before: bool = True,
                   free_after: bool = True) -> tuple[np.ndarray, np.ndarray] | None:
    """Two chains (see :func:`tip_angle`) whose joint stays where it is (an interface end,
    a load node) with a tip sharper than :data:`TIP_DEG`: the edges at the joint of the free
    chains made straight (their mid nodes at their chords' middles), so the element there
    sees the chords' angle instead of curved edges bending into it; None when the tip is
    not that sharp, the joint does not stand out beyond each free face as a spike
    (:data:`SPIKE_FRACTION`), or straightening leaves it no less sharp."""
    a, b = np.asarray(before, float).copy(), np.asarray(after, float).copy()
    if len(a) < 5 or len(b) < 5 or not tip_angle(a, b) < TIP_DEG:
        return None
    joint = a[-1]
    if (free_before and not _spike(joint, a[-5], a[-3], a[-3])) or \
            (free_after and not _spike(joint, b[2], b[4], b[2])):
        return None  # the free faces run into the joint: the outline's own shape
    old = tip_angle(a, b)
    if free_before:
        a[-2] = 0.5 * (a[-3] + a[-1])
    if free_after:
        b[1] = 0.5 * (b[0] + b[2])
    return (a, b) if tip_angle(a, b) > old else None


def rebuild_tip(before: np.ndarray, after: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """Two chains (see :func:`tip_angle`, each of at least two quadratic edges) with a
    sharp tip at their joint rebuilt: the joint moved to where the two chains' faces meet —
    the lines through the corner nodes one and two edges from the joint — and the two edges
    at the joint made straight; None when the tip is not sharper than :data:`TIP_DEG`, the
    joint does not stand out beyond both faces as a spike (:data:`SPIKE_FRACTION`), or the
    faces do not meet in a convex corner within one edge length of the joint.

    Remodeling moves a joint of two surfaces with one of them, so on a convex corner that
    resorbs from both sides it lags behind both faces and turns into a spike thinner than an
    element, which no mesh of the outline can hold (the element at the tip is no better
    than sin of its angle). The faces' corner is where the joint of the two receding faces
    lies; the change of outline is that spike, below the element size.
    """
    a, b = np.asarray(before, float), np.asarray(after, float)
    if len(a) < 5 or len(b) < 5 or not tip_angle(a, b) < TIP_DEG:
        return None
    joint, pa, qa, pb, qb = a[-1], a[-3], a[-5], b[2], b[4]
    if not (_spike(joint, qa, pa, pa) and _spike(joint, pb, qb, pb)):
        return None  # not a spike beyond both faces: the outline's own shape
    da, db = pa - qa, qb - pb  # face directions, into the joint along before, out of it along after
    cross = da[0] * db[1] - da[1] * db[0]
    if abs(cross) < np.sin(np.radians(MIN_FACE_DEG)) * np.linalg.norm(da) * np.linalg.norm(db):
        return None
    # pa + s da = pb + u db  →  s, u
    r = pb - pa
    s = (r[0] * db[1] - r[1] * db[0]) / cross
    u = (r[0] * da[1] - r[1] * da[0]) / cross
    corner = pa + s * da
    reach = max(np.linalg.norm(joint - pa), np.linalg.norm(joint - pb))
    if not (s > 0 and u < 0) or np.linalg.norm(corner - joint) > reach or not _turn(da, db) > 0:
        return None  # the faces meet behind the chains, far off, or in a reflex corner
    a, b = a.copy(), b.copy()
    a[-1] = b[0] = corner
    a[-2], b[1] = 0.5 * (pa + corner), 0.5 * (corner + pb)
    return a, b


def _twins(mesh: Mesh) -> dict[int, int]:
    """bone element → its plate twin (the plate element on the same nodes)."""
    bone = np.flatnonzero(mesh.region_mask("bone"))
    key = {frozenset(mesh.elements[e].tolist()): e for e in bone}
    out = {}
    for p in np.flatnonzero(mesh.region_mask("plate")):
        e = key.get(frozenset(mesh.elements[p].tolist()))
        if e is not None:
            out[int(e)] = int(p)
    return out


def _grading(rings, nodes, size_mm, surface_size_mm, focus):
    """The :class:`~hipstab.engines.fem.remesh.Grading` toward the ``focus`` surfaces' current
    outline (None: no surface size, or not below ``size_mm``)."""
    if surface_size_mm is None or not surface_size_mm < size_mm:
        return None
    near = [_dense(nodes[c.nodes]) for chains in rings for c in chains if c.surface in focus]
    if not near:
        raise ValueError(f"no outline chain is one of the focus surfaces {tuple(focus)}")
    return Grading(np.vstack(near), float(surface_size_mm), float(size_mm))


def _focus_edges(placements, focus) -> list[np.ndarray]:
    """Per ring, whether each of its element edges lies on a focus surface."""
    out = []
    for placed in placements:
        out.append(np.concatenate([np.full((len(xy) - 1) // 2, c.surface in focus)
                                   for c, xy, _ in placed]))
    return out


def remesh_bone(geometry: GlobalGeometry, rings: Sequence[Sequence[Chain]],
                size_mm: float, refine: bool = False, surface_size_mm: float | None = None,
                focus: Sequence[str] = ()) -> GlobalGeometry:
    """The geometry with its bone meshed anew from the outline ``rings`` (see the module doc).

    ``refine``: also refine the outline chains to element edges of at most ``size_mm``
    (:func:`refine_chain`) — the first remesh of a run, which sets the surfaces' node counts
    for the whole run; chains whose inner nodes other elements share (e.g. side plates over
    the canal) or that hold node-set nodes keep those pieces as they are.

    ``surface_size_mm`` (< ``size_mm``; None: no size control) is the element size on the
    ``focus`` surfaces (names; e.g. the calcar and the lateral corner): chains are refined
    and resampled graded (:class:`~hipstab.engines.fem.remesh.Grading`: that size on the focus
    surfaces, growing by :data:`~hipstab.engines.fem.remesh.GROWTH` per mm of distance from
    them up to ``size_mm``), and gmsh grades the inside alike.

    Raises
    ------
    RemeshError
        When the outline does not close, intersects itself, or gmsh gives no
        all-quadrilateral mesh.
    """
    mesh = geometry.mesh
    old = mesh.nodes
    bone_el = mesh.region_mask("bone")
    bone_nodes = mesh.region_nodes("bone")
    pinned = np.zeros(mesh.n_nodes, bool)  # a node of a model node set (loads) stays put
    for ids in geometry.load_sets.values():
        pinned[np.asarray(ids, np.int64)] = True
    twins = _twins(mesh)
    kept_el = np.array([e for e in range(mesh.n_elements)
                        if not bone_el[e] and e not in set(twins.values())], np.int64)
    if refine:  # nodes other elements share keep their place in a refined chain
        pinned[mesh.elements[kept_el].ravel()] = True
    grading = _grading(rings, old, size_mm, surface_size_mm, set(focus))
    ring_xy, placements = [], []
    for chains in rings:
        xy, placed = _ring(list(chains), old, pinned, size_mm if refine else None, grading)
        ring_xy.append(xy)
        placements.append(placed)
    focus_edges = _focus_edges(placements, set(focus)) if grading is not None else None
    try:
        new_xy, new_el, ring_nodes = mesh_rings(ring_xy, size_mm, grading, focus_edges)
    except MeshingError as exc:
        raise RemeshError(str(exc)) from None

    # numbering: the old non-bone nodes first (in their order), then the new bone nodes
    is_bone = np.zeros(mesh.n_nodes, bool)
    is_bone[bone_nodes] = True
    keep = np.flatnonzero(~is_bone)
    n_keep = len(keep)
    mapping = -np.ones(mesh.n_nodes, np.int64)
    mapping[keep] = np.arange(n_keep)
    new_chain: dict[str, np.ndarray] = {}
    for placed, rnodes in zip(placements, ring_nodes):
        start = 0
        for c, xy, where in placed:
            idx = np.arange(start, start + len(xy)) % len(rnodes)
            new_ids = rnodes[idx] + n_keep
            kept = where >= 0  # a node at a chain joint maps the same from both sides
            mapping[c.nodes[kept]] = new_ids[where[kept]]
            if c.surface is not None:
                new_chain[c.surface] = new_ids
            start += len(xy) - 1
    nodes = np.vstack([old[keep], new_xy])

    # reference positions of the old bone nodes (the plate twins' geometry) → new bone nodes
    ref_old = old.copy()
    for e, p in twins.items():
        ref_old[mesh.elements[e]] = mesh.geom[p]
    old_bone = np.flatnonzero(bone_el)
    old_geom = mesh.geom[old_bone]
    el_of, xi = locate(old_geom, new_xy)
    ref_new = interpolate(ref_old[mesh.elements[old_bone]], el_of, xi)
    c_of, _ = locate(old_geom, new_xy[new_el].mean(axis=1))
    host = old_bone[c_of]  # the old bone element holding each new element's centre

    region = mesh.region
    r_bone, names = mesh.region_names.index("bone"), mesh.region_names
    kept_conn = mesh.elements[kept_el]
    bad = mapping[kept_conn] < 0
    if bad.any():
        raise RemeshError("an element kept from the old mesh uses a bone node off the outline")
    elements = [mapping[kept_conn], new_el + n_keep]
    regions = [region[kept_el], np.full(len(new_el), r_bone)]
    thickness = [mesh.thickness[kept_el], mesh.thickness[host]]
    own = [mesh.own_geometry[kept_el], np.zeros(len(new_el), bool)]
    geoms = [mesh.geom[kept_el], new_xy[new_el]]
    twin_of = np.array([twins.get(int(h), -1) for h in host])
    with_twin = np.flatnonzero(twin_of >= 0)
    if with_twin.size:
        r_plate = names.index("plate")
        elements.append(new_el[with_twin] + n_keep)
        regions.append(np.full(with_twin.size, r_plate))
        thickness.append(mesh.thickness[twin_of[with_twin]])
        own.append(mesh.own_geometry[twin_of[with_twin]])
        twin_geom = ref_new[new_el[with_twin]]
        # where the old twins' reference map folds (next to bone without plates, whose nodes
        # have no reference position of their own) a twin takes its bone element's geometry
        folded = scaled_jacobian_of(twin_geom) < MIN_TWIN_JACOBIAN
        twin_geom[folded] = new_xy[new_el[with_twin[folded]]]
        geoms.append(twin_geom)
    new_mesh = Mesh(nodes=nodes, elements=np.vstack(elements), region=np.concatenate(regions),
                    region_names=names, thickness=np.concatenate(thickness),
                    geom=np.concatenate(geoms), own_geometry=np.concatenate(own))

    def remap(ids: np.ndarray) -> np.ndarray:
        out = mapping[np.asarray(ids, np.int64)]
        if (out < 0).any():
            raise RemeshError("a node set of the model holds a bone node off the outline")
        return out

    itf = geometry.interface
    pairs = attrs.evolve(itf.pairs, bone=remap(itf.pairs.bone), stem=remap(itf.pairs.stem))
    if np.abs(nodes[pairs.bone] - old[itf.pairs.bone]).max(initial=0.0) != 0.0:
        raise RemeshError("interface nodes moved in remeshing")  # never: they are ring nodes
    surfaces = {}
    for name, s in geometry.surfaces.items():
        ids = new_chain[name] if name in new_chain else remap(s.nodes)
        surfaces[name] = attrs.evolve(s, nodes=ids, normals=chain_normals(nodes[ids]))
    fixed = np.asarray(geometry.fixed_dofs, np.int64)
    fixed = 2 * remap(fixed // 2) + fixed % 2
    sets = {k: remap(v) for k, v in geometry.load_sets.items()}
    info = dict(geometry.info)
    info["remesh_count"] = int(info.get("remesh_count", 0)) + 1
    info["elements"] = {**dict(info.get("elements", {})),
                        **{k: new_mesh.count(k) for k in names}}
    return attrs.evolve(geometry, mesh=new_mesh, interface=attrs.evolve(itf, pairs=pairs),
                        surfaces=surfaces, fixed_dofs=fixed, load_sets=sets, info=info)
