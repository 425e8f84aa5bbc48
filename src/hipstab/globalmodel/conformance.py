"""The global half of the conformance kit: :func:`check_global_model` and, for a model that
remeshes, :func:`check_remeshed` (both re-exported by :mod:`hipstab.testing.kit`).
Failures name the check in brackets, like the local kit's.
"""

from __future__ import annotations

import inspect

import attrs
import numpy as np

from hipstab.config.materials import BUILTIN_MATERIALS
from hipstab.config.params import undeclared_ranges
from hipstab.contract import capabilities, capability_problems
from hipstab.engines.fem.quality import check_quality, scaled_jacobian
from hipstab.engines.fem.solid3d import Solid
from hipstab.globalmodel.protocol import SURFACE_ROLES, GlobalModel


def _fail(model, check, what):
    raise AssertionError(f"{model.name}: [{check}] {what}")




def check_global_model(model, mesh_level: str = "coarse", implant=None, loads: dict | None = None,
                       move_mm: float = 0.05) -> None:
    """Raise AssertionError naming the first part of the global-model contract ``model`` breaks.

    Checks: ``protocol``; ``params`` (every numeric parameter declares a range or
    ``unbounded=True``); ``capabilities`` (the declared ``capabilities`` agree with the members,
    and ``"3d"`` is declared exactly when ``build`` gives a 3-D ``Solid``). A 3-D geometry is
    then checked for ``loads`` of shape (N_nodes, 3) only (its mesh, interface and surfaces
    are its plugin's tests' business). On a 2-D ``model.build(mesh_level, implant)``: ``mesh`` (bone and stem
    regions with materials, bone elements counter-clockwise with positive Jacobian, no two
    bone nodes at one place, and a closed bone boundary: every boundary node ends an even
    number of boundary edges); ``interface`` (pairs of coincident bone and
    stem nodes, bone node in the bone region, stem node in the stem region, unit normals
    pointing from the stem into the bone, positive areas, s in [0, 1], sides medial |
    lateral); ``surfaces`` (each has a declared role and side, bone-boundary nodes, unit
    normals pointing out of the bone); ``loads`` (finite nodal forces, linear in the load
    values, zero for zero loads; ``loads`` are keyword values for ``model.loads``); ``motion``
    (moving every surface by ``move_mm`` along its normal keeps the bone mesh quality above
    0.2, moves the surface nodes by exactly that and leaves the interface nodes alone).
    """
    if not isinstance(model, GlobalModel):
        _fail(model, "protocol", "does not implement GlobalModel (name, version, build, loads, moved, metadata)")
    if not attrs.has(type(model)):
        _fail(model, "params", f"{type(model).__name__} is not an attrs class")
    bare = undeclared_ranges(type(model))
    if bare:
        _fail(model, "params", f"parameter(s) {', '.join(f'{n} = {getattr(model, n)!r}' for n in bare)} declare "
              "no range: give param(..., gt=/ge=/lt=/le=) or param(..., unbounded=True)")
    wrong = capability_problems(type(model))
    if wrong:
        _fail(model, "capabilities", "; ".join(wrong))
    implant = implant or BUILTIN_MATERIALS["titanium"]
    g = model.build(mesh_level, implant)
    solid = isinstance(g.mesh, Solid)
    if solid != ("3d" in capabilities(model)):
        _fail(model, "capabilities", f"build() gives a {type(g.mesh).__name__} ({3 if solid else 2}-D) but the "
              f"model {'does not declare' if solid else 'declares'} the capability '3d'")
    if solid:
        f = np.asarray(model.loads(g, **(loads or {})), float)
        if f.shape != (g.mesh.n_points, 3) or not np.all(np.isfinite(f)):
            _fail(model, "loads", f"loads() must return finite (N_nodes, 3) forces, got shape {f.shape}")
        return
    _check_global_mesh(model, g)
    _check_global_interface(model, g)
    _check_global_surfaces(model, g)
    _check_global_loads(model, g, loads or {})
    moves = {k: move_mm * s.normals for k, s in g.surfaces.items()}
    try:
        g2 = model.moved(g, moves)
    except Exception as exc:  # noqa: BLE001 - reported as a contract failure
        _fail(model, "motion", f"moved() failed for a {move_mm} mm move: {exc}")
    ok, worst = check_quality(g2.mesh, "bone", 0.2)
    if not ok:
        _fail(model, "motion", f"a {move_mm} mm surface move leaves a bone element of scaled Jacobian {worst:.3g}")
    all_nodes = np.concatenate([s.nodes for s in g.surfaces.values()])
    shared = set(all_nodes[np.unique(all_nodes, return_counts=True)[1][np.searchsorted(
        np.unique(all_nodes), all_nodes)] > 1].tolist())       # corners of two surfaces
    for k, s in g.surfaces.items():
        own = np.array([i not in shared for i in s.nodes.tolist()])
        d = g2.mesh.nodes[s.nodes] - g.mesh.nodes[s.nodes]
        if not np.allclose(d[own], moves[k][own], atol=1e-9):
            _fail(model, "motion", f"surface {k} did not move by the displacement given")
    bone = g.interface.pairs.bone
    moved_iface = set(bone.tolist()) - {int(i) for s in g.surfaces.values() for i in s.nodes}
    idx = np.array(sorted(moved_iface), dtype=np.int64)
    if idx.size and not np.allclose(g2.mesh.nodes[idx], g.mesh.nodes[idx]):
        _fail(model, "motion", "interface nodes moved with a free-surface move")


def check_remeshed(model, before, after, refined: bool = False) -> None:
    """Raise AssertionError naming the first part of the remesh contract that ``after``
    (``model.remeshed(before, ..., refine=refined)``, the outline unmoved or moved) breaks.

    ``remesh``: the interface pairs' nodes at the same places and their normals, tangents,
    areas, sides and s unchanged, bit for bit; the stem's elements on the same node places;
    the same surfaces (role, side, end nodes in place, the node count kept — with
    ``refined`` the same or more); the same supports (DOF
    components at the same places) and node sets at the same places; every node in an
    element. Then the ``mesh`` and ``surfaces`` checks of :func:`check_global_model` on
    ``after`` (the bone still counter-clockwise and closed, normals still outward).
    """
    a, b = before.interface, after.interface
    xa, xb = before.mesh.nodes, after.mesh.nodes
    if not (np.array_equal(xa[a.pairs.bone], xb[b.pairs.bone])
            and np.array_equal(xa[a.pairs.stem], xb[b.pairs.stem])):
        _fail(model, "remesh", "interface nodes moved or were reordered")
    for name in ("normal", "tangent", "area"):
        if not np.array_equal(getattr(a.pairs, name), getattr(b.pairs, name)):
            _fail(model, "remesh", f"the interface pairs' {name} changed")
    if not (np.array_equal(a.side, b.side) and np.array_equal(a.s, b.s)):
        _fail(model, "remesh", "the interface pairs' side or s changed")
    stem = lambda g: g.mesh.nodes[g.mesh.elements[g.mesh.region_mask("stem")]]  # noqa: E731
    if not np.array_equal(stem(before), stem(after)):
        _fail(model, "remesh", "the stem mesh changed")
    if list(after.surfaces) != list(before.surfaces):
        _fail(model, "remesh", f"surfaces {list(before.surfaces)} became {list(after.surfaces)}")
    for name, s in before.surfaces.items():
        t = after.surfaces[name]
        if (t.role, t.side) != (s.role, s.side) or len(t.nodes) < len(s.nodes) or (
                len(t.nodes) != len(s.nodes) and not refined):
            _fail(model, "remesh", f"surface {name!r} changed its role, side or node count "
                  f"({len(s.nodes)} → {len(t.nodes)})")
        if not np.array_equal(xb[t.nodes[[0, -1]]], xa[s.nodes[[0, -1]]]):
            _fail(model, "remesh", f"surface {name!r}: an end node moved")
    supports = lambda g: sorted(map(tuple, np.column_stack(  # noqa: E731
        [g.mesh.nodes[g.fixed_dofs // 2], g.fixed_dofs % 2])))
    if supports(before) != supports(after):
        _fail(model, "remesh", "the supports (fixed DOFs) are not at the same places")
    for k, ids in before.load_sets.items():
        if k not in after.load_sets or not np.array_equal(xa[ids], xb[after.load_sets[k]]):
            _fail(model, "remesh", f"node set {k!r} is not at the same places")
    if not np.array_equal(np.unique(after.mesh.elements), np.arange(after.mesh.n_nodes)):
        _fail(model, "remesh", "a node belongs to no element")
    _check_global_mesh(model, after)
    _check_global_surfaces(model, after)


def _boundary_edges(mesh, mask):
    """Boundary edges (corner, mid, corner) of the elements in ``mask`` (edges used once)."""
    el = mesh.elements[mask]
    local = ((0, 4, 1), (1, 5, 2), (2, 6, 3), (3, 7, 0))
    edges = np.concatenate([el[:, list(e)] for e in local])
    key = np.sort(edges[:, [0, 2]], axis=1)
    _, inv, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    return edges[counts[inv.ravel()] == 1]


def _check_global_mesh(model, g):
    bone = g.mesh.region_mask("bone")
    if not bone.any():
        _fail(model, "mesh", "no elements in region 'bone'")
    if "stem" not in g.mesh.region_names or not g.mesh.region_mask("stem").any():
        _fail(model, "mesh", "no elements in region 'stem'")
    for name in g.mesh.region_names:
        if name not in g.materials:
            _fail(model, "mesh", f"region {name!r} has no material")
    sj = scaled_jacobian(g.mesh, bone)
    if not np.all(sj > 0):
        _fail(model, "mesh", f"{int(np.sum(sj <= 0))} bone elements inverted or clockwise")
    xy = g.mesh.nodes[g.mesh.region_nodes("bone")]
    size = float(np.ptp(xy, axis=0).max())
    _, first = np.unique(np.round(xy / (1e-9 * size)), axis=0, return_index=True)
    if len(first) != len(xy):
        _fail(model, "mesh", f"{len(xy) - len(first)} bone nodes coincide with another bone node "
              "(unmerged nodes: the bone region is cut along them)")
    edges = _boundary_edges(g.mesh, bone)
    ends = np.concatenate([edges[:, 0], edges[:, 2]])
    _, counts = np.unique(ends, return_counts=True)
    if np.any(counts % 2):
        _fail(model, "mesh", "the bone region's boundary is not closed (a boundary node ends an odd "
              "number of edges: duplicate or unmerged nodes)")


def _check_global_interface(model, g):
    pairs, itf = g.interface.pairs, g.interface
    xy = g.mesh.nodes
    if len(itf) == 0:
        _fail(model, "interface", "no interface pairs")
    if np.abs(xy[pairs.bone] - xy[pairs.stem]).max() > 1e-9:
        _fail(model, "interface", "bone and stem nodes of a pair do not coincide")
    if not set(pairs.bone.tolist()) <= set(g.mesh.region_nodes("bone").tolist()):
        _fail(model, "interface", "a pair's bone node is not a bone node")
    if not set(pairs.stem.tolist()) <= set(g.mesh.region_nodes("stem").tolist()):
        _fail(model, "interface", "a pair's stem node is not a stem node")
    if np.intersect1d(pairs.bone, pairs.stem).size:
        _fail(model, "interface", "bone and stem share a node on the interface (not a contact pair)")
    if not np.allclose(np.linalg.norm(pairs.normal, axis=1), 1.0):
        _fail(model, "interface", "pair normals are not unit vectors")
    size = float(np.ptp(xy, axis=0).max())
    bone, stem = g.mesh.region_mask("bone"), g.mesh.region_mask("stem")
    eps = 1e-4 * size
    for k in np.unique(np.linspace(0, len(itf) - 1, min(len(itf), 9)).astype(int)):
        n = pairs.normal[k]
        # a little along the interface (either way: a side's end is a corner of the stem)
        if not any(_in_region(g.mesh, bone, p + eps * n) and _in_region(g.mesh, stem, p - eps * n)
                   for p in (xy[pairs.bone[k]] + 0.3 * sgn * eps * pairs.tangent[k] for sgn in (1, -1))):
            _fail(model, "interface", f"pair {k}: the normal does not point from the stem into the bone")
    if np.any(pairs.area <= 0):
        _fail(model, "interface", "a pair has no positive contact area")
    if np.any((itf.s < 0) | (itf.s > 1)) or not set(itf.side.tolist()) <= {"medial", "lateral"}:
        _fail(model, "interface", "s outside [0, 1] or a side other than medial | lateral")


def _check_global_surfaces(model, g):
    bone = g.mesh.region_mask("bone")
    boundary = set(_boundary_edges(g.mesh, bone).ravel().tolist())
    centre = g.mesh.nodes[g.mesh.region_nodes("bone")]
    for name, s in g.surfaces.items():
        if getattr(s, "role", None) not in SURFACE_ROLES:
            _fail(model, "surfaces", f"surface {name!r} has no role of {', '.join(SURFACE_ROLES)}")
        if len(s.nodes) < 3 or len(s.nodes) % 2 == 0:
            _fail(model, "surfaces", f"surface {name!r} needs 2n + 1 >= 3 nodes (corner, mid, ...)")
        if not set(s.nodes.tolist()) <= boundary:
            _fail(model, "surfaces", f"surface {name!r} has nodes off the bone boundary")
        if not np.allclose(np.linalg.norm(s.normals, axis=1), 1.0):
            _fail(model, "surfaces", f"surface {name!r}: normals are not unit vectors")
        # outward: a small step along the normal from a mid node leaves the bone
        mid = g.mesh.nodes[s.nodes[len(s.nodes) // 2]]
        step = 1e-3 * float(np.ptp(centre, axis=0).max())
        out = mid + step * s.normals[len(s.nodes) // 2]
        inn = mid - step * s.normals[len(s.nodes) // 2]
        if _in_region(g.mesh, bone, out) or not _in_region(g.mesh, bone, inn):
            _fail(model, "surfaces", f"surface {name!r}: normals do not point out of the bone "
                  "(order the nodes with the bone on the left)")


def _in_region(mesh, mask, point) -> bool:
    """Is ``point`` inside one of the (straight-sided approximation of the) elements of ``mask``."""
    el = mesh.elements[mask][:, [0, 4, 1, 5, 2, 6, 3, 7]]
    poly = mesh.nodes[el]                      # (E, 8, 2)
    a, b = poly, np.roll(poly, -1, axis=1)
    x, y = point
    cond = ((a[..., 1] > y) != (b[..., 1] > y))
    with np.errstate(divide="ignore", invalid="ignore"):
        xs = a[..., 0] + (y - a[..., 1]) * (b[..., 0] - a[..., 0]) / (b[..., 1] - a[..., 1])
    inside = np.sum(cond & (x < xs), axis=1) % 2 == 1
    return bool(inside.any())


def _check_global_loads(model, g, loads):
    f1 = np.asarray(model.loads(g, **loads), float)
    if f1.shape != (g.mesh.n_nodes, 2) or not np.all(np.isfinite(f1)):
        _fail(model, "loads", f"loads() must return finite (N_nodes, 2) forces, got shape {f1.shape}")
    params = inspect.signature(model.loads).parameters
    defaults = {n: p.default for n, p in params.items()
                if p.default is not inspect.Parameter.empty and isinstance(p.default, (int, float))}
    values = {**defaults, **loads}
    if not values:
        return
    f2 = np.asarray(model.loads(g, **{k: 2.0 * v for k, v in values.items()}), float)
    f0 = np.asarray(model.loads(g, **{k: 0.0 for k in values}), float)
    f_ref = np.asarray(model.loads(g, **values), float)
    scale = max(np.abs(f_ref).max(), 1e-12)
    if np.abs(f0).max() > 1e-12 * scale:
        _fail(model, "loads", "zero load values give non-zero nodal forces")
    if np.abs(f2 - 2.0 * f_ref).max() > 1e-9 * scale:
        _fail(model, "loads", "nodal forces are not linear in the load values")
    if not np.abs(f_ref).sum() > 0:
        _fail(model, "loads", "the default loads apply no force")
    # balanced: no load on a rigid-body mode the supports leave free (nothing would react it)
    x = g.mesh.nodes
    modes = {"translation in y (axial)": np.column_stack([np.zeros(len(x)), np.ones(len(x))])}
    if not g.axisymmetric:
        modes["translation in x"] = np.column_stack([np.ones(len(x)), np.zeros(len(x))])
        modes["rotation"] = np.column_stack([-x[:, 1], x[:, 0]])
    fixed = np.asarray(g.fixed_dofs, dtype=np.int64)
    for what, m in modes.items():
        if np.abs(m.ravel()[fixed]).max(initial=0.0) > 0:
            continue  # the supports restrain this mode
        work = float(np.sum(f_ref * m))
        if abs(work) > 1e-9 * scale * max(1.0, float(np.abs(m).max())):
            _fail(model, "loads", f"the loads act on a {what} the supports leave free: "
                  "no equilibrium is possible")
