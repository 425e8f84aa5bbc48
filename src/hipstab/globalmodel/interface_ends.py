"""Interface ends that slide along the stem (``[remodeling] interface_ends = "slide"``).

Where a free bone surface ends on the interface (the bone top at the interface's proximal
end, the endosteal surface at the stem tip), its end node is also the interface's end node.
Moved as a surface node (``"follow"``), it leaves the stem surface (into the stem, or away
from it) while the interface's other nodes are kept, so the interface's first edge turns
lopsided and no remesh, which keeps interface nodes, can repair it (docs/remeshing.md).
With the slide rule:

- while any site of the **end zone** (the proximal or distal :data:`ZONE_FRACTION` of the
  side, to a corner node) is attached, the end node moves as with ``"follow"`` (a run is
  the same as with ``"follow"`` until a zone detaches);
- once every site of the zone is detached (its bone resorbed, a gap open), the end node
  moves only **along the interface** (its surface move projected on the interface's end
  direction): the bone front slides down the stem as the bone top resorbs, and back as it
  grows, never past the interface's built end;
- the zone's bone nodes are then re-spaced along the interface in proportion to their
  initial spacing (``Interface.s``), between the end node and the zone's fixed inner node,
  and the zone stays at least :data:`MIN_STRETCH` of its built length (the end node holds
  there);
- the pairs' tributary areas follow their bone nodes' new spacing (:func:`slid_areas`).

Pairs keep their stem nodes and normals, so a slid bone node is paired with a stem node up
to the slide away; that is why only detached zones slide: their pairs carry no force (they
would again on re-contact, with the offset). :func:`zone_moves` derives the zone's moves
from the stored surface moves alone, so a resume replays them bit for bit.
"""

from __future__ import annotations

from collections.abc import Mapping

import attrs
import numpy as np

from .geometry import chain_areas

ZONE_FRACTION = 0.2
"""Share of an interface side (by initial arc length) re-spaced at each end."""
MIN_STRETCH = 0.25
"""Shortest end zone, as a share of its initial length."""
MAX_STRETCH = 1.0
"""Longest end zone, as a share of its initial length: the interface never grows past its
built ends (bone apposing there makes no new contact)."""


@attrs.frozen
class _End:
    surface: str       # the free surface that ends here
    index: int         # the end node's index in that surface's nodes
    chain: np.ndarray  # the side's bone nodes from the end node inward to the zone's inner node
    sites: np.ndarray  # the zone's sites (pair indices), end first
    rel: np.ndarray    # each chain node's initial distance from the inner node / the zone's
    initial: float     # the zone's length (mm) when the interface was built


def _ends(geometry) -> list[_End]:
    """The interface end nodes that are also a free surface's end node (sides of at least
    four edges, so that the two ends' zones and the edges just inside them stay apart)."""
    itf = geometry.interface
    xy = geometry.mesh.nodes
    owner: dict[int, tuple[str, int]] = {}
    for name, surf in geometry.surfaces.items():
        owner[int(surf.nodes[0])] = (name, 0)
        owner[int(surf.nodes[-1])] = (name, len(surf.nodes) - 1)
    out = []
    for side in dict.fromkeys(itf.side.tolist()):
        idx = np.flatnonzero(itf.side == side)
        idx = idx[np.argsort(itf.s[idx], kind="stable")]
        n = len(idx)
        if n < 9:
            continue
        for order in (idx, idx[::-1]):
            end_node = int(itf.pairs.bone[order[0]])
            if end_node not in owner:
                continue
            dist = np.abs(itf.s[order] - itf.s[order[0]])  # initial, as a share of the side
            corners = np.arange(2, n, 2)
            inner = int(corners[np.argmax(dist[corners] >= ZONE_FRACTION * dist[-1])])
            inner = min(inner, 2 * ((n - 1) // 8))
            b = itf.pairs.bone[order[: inner + 3]]
            # the edge just inside the zone is never moved: it scales s to millimetres
            edge = float(np.linalg.norm(np.diff(xy[b[inner:]], axis=0), axis=1).sum())
            initial = edge * dist[inner] / (dist[inner + 2] - dist[inner])
            rel = (dist[inner] - dist[: inner + 1]) / dist[inner]
            out.append(_End(*owner[end_node], b[: inner + 1], order[: inner + 1], rel, initial))
    return out


def _along(points: np.ndarray, distance: float) -> np.ndarray:
    """The point ``distance`` (mm) along the polyline ``points`` (from its first point),
    extended straight beyond its last point."""
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    if distance >= cum[-1]:
        u = (points[-1] - points[-2]) / seg[-1]
        return points[-1] + (distance - cum[-1]) * u
    j = int(np.clip(np.searchsorted(cum, distance, side="right") - 1, 0, len(seg) - 1))
    return points[j] + (distance - cum[j]) / seg[j] * (points[j + 1] - points[j])


def _zone(xy, end: _End):
    """The zone's nodes inner → end (mm), their polyline's length and outward direction."""
    line = xy[end.chain[::-1]]
    seg = np.linalg.norm(np.diff(line, axis=0), axis=1)
    return line, float(seg.sum()), (line[-1] - line[-2]) / seg[-1]


def _sliding(geometry, disp: Mapping[str, np.ndarray], detached: np.ndarray):
    """The ends that slide under ``disp``: moved, with their zone all ``detached``."""
    detached = np.asarray(detached, bool)
    for end in _ends(geometry):
        m = np.asarray(disp[end.surface])[end.index] if end.surface in disp else None
        if m is not None and np.any(m != 0.0) and detached[end.sites].all():
            yield end, m


def slide_ends(geometry, disp: Mapping[str, np.ndarray], detached: np.ndarray) -> dict[str, np.ndarray]:
    """The surface moves ``disp`` (name → (k, 2) mm) with the move of each interface end
    node whose zone is all ``detached`` (per site, bool) replaced by its slide along the
    interface (the zone kept within its stretch bounds); other ends move as given."""
    xy = geometry.mesh.nodes
    out = {k: np.array(v, float, copy=True) for k, v in disp.items()}
    for end, m in list(_sliding(geometry, out, detached)):
        line, now, u = _zone(xy, end)
        target = np.clip(now + float(m @ u), MIN_STRETCH * end.initial, MAX_STRETCH * end.initial)
        out[end.surface][end.index] = _along(line, float(target)) - line[-1]
    return out


def zone_moves(geometry, disp: Mapping[str, np.ndarray], detached: np.ndarray
               ) -> tuple[dict[int, np.ndarray], np.ndarray]:
    """The moves (node → (2,) mm) of the inner bone nodes of the all-``detached`` end zones
    that re-space each along the interface for its end node's move in ``disp`` (from
    :func:`slide_ends`), and those zones' pairs (indices, end nodes included: the ones
    :func:`slid_areas` updates). The loop and a resume's replay both derive them from the
    stored moves and detachment this way."""
    xy = geometry.mesh.nodes
    out: dict[int, np.ndarray] = {}
    pairs = []
    for end, m in _sliding(geometry, disp, detached):
        line, now, u = _zone(xy, end)
        target = now + float(m @ u)
        for node, r, p in zip(end.chain[1:-1], end.rel[1:-1], line[::-1][1:-1]):
            out[int(node)] = _along(line, r * target) - p
        pairs.append(end.sites)
    return out, (np.unique(np.concatenate(pairs)) if pairs else np.zeros(0, np.int64))


def slid_areas(before, after, pairs: np.ndarray):
    """``after`` with the areas of ``pairs`` (indices, from :func:`zone_moves`) scaled by their
    tributary length's change since ``before`` (r-weighted when axisymmetric)."""
    pairs = np.asarray(pairs, np.int64)
    if not pairs.size:
        return after
    itf = after.interface
    area = itf.pairs.area.copy()
    for side in dict.fromkeys(itf.side[pairs].tolist()):
        idx = np.flatnonzero(itf.side == side)
        idx = idx[np.argsort(itf.s[idx], kind="stable")]
        b = itf.pairs.bone[idx]
        w0 = chain_areas(before.mesh.nodes[b], before.axisymmetric, 1.0)
        w1 = chain_areas(after.mesh.nodes[b], after.axisymmetric, 1.0)
        take = np.isin(idx, pairs)
        area[idx[take]] = area[idx[take]] * (w1[take] / np.maximum(w0[take], 1e-300))
    pairs_new = attrs.evolve(itf.pairs, area=area)
    return attrs.evolve(after, interface=attrs.evolve(itf, pairs=pairs_new))
