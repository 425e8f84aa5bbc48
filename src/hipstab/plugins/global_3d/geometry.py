"""gmsh geometry of the idealised proximal femur: cortical tube, tapered proximal region,
calcar cut, and a stem filling the canal from its tip to above the bone.

Axes: x medial (−) → lateral (+), y posterior (−) → anterior (+), z distal → proximal (the
2-D models' y). The canal section (circle or rounded rectangle) is constant up to
z = L − taper_length and grows linearly by ``taper`` (mm of radius / half-width) to z = L; the
outer surface grows by the same amount, so the cortical wall keeps its thickness. The calcar
cut removes the bone above the plane through (x = −R, z = L − calcar_drop) and (x = +R, z = L),
lowering the medial top. The stem occupies the canal from ``tip`` to L (it is the canal's
shape there, so bone and stem conform) and continues above the bone with its top section.
Variant B adds a greater-trochanter block fused to the lateral wall (:func:`trochanter_box`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np


CORNER_ELEMENTS = 12
"""Elements per full turn of a curve (gmsh's ``Mesh.MeshSizeFromCurvature``) for a rounded
rectangular section: 3 per quarter arc of its corners. With the interface size alone one
quadratic edge spanned a whole 3 mm corner arc and its mid point on the arc folded the element
(the coarse mesh: 53 of 4 565 tetrahedra inverted; with this, none, at 63 468 instead of
27 294 unknowns). Not set for circular sections, whose meshes stay as they were."""


def _section(occ, z: float, half_x: float, half_y: float, corner: float, circular: bool) -> int:
    """A closed wire in the plane z: a circle of radius half_x, or a rounded rectangle."""
    if circular:
        return occ.addWire([occ.addCircle(0, 0, z, half_x)])
    c = min(corner, 0.999 * min(half_x, half_y))
    tag = occ.addRectangle(-half_x, -half_y, z, 2 * half_x, 2 * half_y, roundedRadius=c)
    loops = occ.getCurveLoops(tag)[0]
    wire = int(np.asarray(loops)[0])
    occ.remove([(2, tag)])
    return wire


def trochanter_box(d: dict) -> tuple[float, float, float, float, float, float]:
    """The trochanter block (variant B) as (x0, y0, z0, dx, dy, dz), mm: from the middle of
    the untapered lateral wall (x0 = (R + r) / 2) out to ``trochanter_width`` beyond R,
    ``trochanter_depth`` wide in y about y = 0, from L − ``trochanter_height`` up to the
    lateral top L. Where the tapered canal reaches into it, the canal is cut out again."""
    x0 = 0.5 * (d["R"] + d["r"])
    return (x0, -0.5 * d["trochanter_depth"], d["L"] - d["trochanter_height"],
            d["R"] + d["trochanter_width"] - x0, d["trochanter_depth"], d["trochanter_height"])


def femur_volumes(d: dict, size: float, size_interface: float | None = None,
                  options: Mapping[str, float] | None = None, optimize: Sequence[str] = ()) -> dict:
    """Build and mesh the model in the current gmsh session; returns the volume tags by role.

    ``d`` holds the dimensions (mm): R, r, L, tip, top, taper, taper_length, calcar_drop,
    section ("circular" | "rounded_rectangle"), depth (canal half-depth in y), corner, and
    for variant B (``d["variant"] == "B"``) trochanter_width, _depth and _height.
    ``options``: further gmsh options set before meshing (e.g. ``{"Mesh.OptimizeNetgen": 1}``);
    ``optimize``: gmsh optimisers run on the quadratic mesh, in order (e.g.
    ``("HighOrderElastic", "HighOrder")``). None by default: the meshes every 3-D result was
    checked on.
    """
    import gmsh

    occ = gmsh.model.occ
    circ = d["section"] == "circular"
    R, r, L, tip, top = d["R"], d["r"], d["L"], d["tip"], d["top"]
    dr, zt = d["taper"], L - d["taper_length"]
    wall = R - r
    ry = r if circ else d["depth"]

    def canal(z):
        g = 0.0 if z <= zt else dr * (z - zt) / d["taper_length"]
        return r + g, ry + g

    def outer(z):
        hx, hy = canal(z)
        return hx + wall, hy + wall

    def loft(levels, fn):
        wires = []
        for z in levels:
            hx, hy = fn(z)
            wires.append(_section(occ, z, hx, hy, d["corner"] + (hx - r), circ))
        return occ.addThruSections(wires, makeSolid=True, makeRuled=True)

    levels_bone = [0.0, zt, L] if dr > 0 else [0.0, L]
    outer_v = loft(levels_bone, outer)
    canal_v = loft(levels_bone, canal)
    trochanter = d.get("variant") == "B"
    bone, _ = occ.cut(outer_v, canal_v, removeTool=not trochanter)  # B: the canal is cut again
    if d["calcar_drop"] > 0:
        ang = math.atan2(d["calcar_drop"], 2 * R)
        big = 4 * (R + dr + 10)
        box = occ.addBox(-big / 2, -big / 2, 0, big, big, big)
        occ.translate([(3, box)], 0, 0, L)
        occ.rotate([(3, box)], 0, 0, L, 0, 1, 0, -ang)   # tilt: medial (x < 0) side lower
        occ.translate([(3, box)], 0, 0, -d["calcar_drop"] / 2)
        bone, _ = occ.cut(bone, [(3, box)])
    if trochanter:
        bone, _ = occ.fuse(bone, [(3, occ.addBox(*trochanter_box(d)))])
        bone, _ = occ.cut(bone, canal_v)
    stem_levels = [tip] + ([zt] if dr > 0 and zt > tip else []) + [L]
    stem_in = loft(stem_levels, canal)
    hx, hy = canal(L)
    stem_top = occ.extrude([(2, occ.addPlaneSurface([_section(occ, L, hx, hy, d["corner"] + (hx - r), circ)]))],
                           0, 0, top - L)
    stem_top_v = [e for e in stem_top if e[0] == 3]
    stem, _ = occ.fuse(stem_in, stem_top_v)
    ents, _ = occ.fragment(bone, stem)
    occ.synchronize()
    vols = [t for dim, t in gmsh.model.getEntities(3)]
    # stem volumes: inside the canal's top section (bounding box) and above the tip
    stem_vols, bone_vols = [], []
    for v in vols:
        xmin, ymin, zmin, xmax, ymax, zmax = gmsh.model.getBoundingBox(3, v)
        inside = max(abs(xmin), abs(xmax)) <= hx * (1 + 1e-6) + 1e-6 and zmin >= tip - 1e-6
        (stem_vols if inside else bone_vols).append(v)
    gmsh.option.setNumber("Mesh.MeshSizeMax", size)
    gmsh.option.setNumber("Mesh.MeshSizeMin", 0.25 * size)
    if size_interface is not None:
        # finer elements on the interface: a distance field from the stem's lateral surfaces
        faces = []
        for v in stem_vols:
            faces += [t for dim, t in gmsh.model.getBoundary([(3, v)], oriented=False) if dim == 2]
        f = gmsh.model.mesh.field
        dist = f.add("Distance")
        f.setNumbers(dist, "SurfacesList", faces)
        th = f.add("Threshold")
        f.setNumber(th, "InField", dist)
        f.setNumber(th, "SizeMin", size_interface)
        f.setNumber(th, "SizeMax", size)
        f.setNumber(th, "DistMin", 0.5 * size_interface)
        f.setNumber(th, "DistMax", 2 * size)
        f.setAsBackgroundMesh(th)
        gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
    if not circ:   # the rounded corners: CORNER_ELEMENTS per full turn of each curved edge
        gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", CORNER_ELEMENTS)
    for key, value in (options or {}).items():
        gmsh.option.setNumber(key, value)
    gmsh.model.mesh.generate(3)
    gmsh.model.mesh.setOrder(2)
    for method in optimize:
        gmsh.model.mesh.optimize(method)
    return {"bone": bone_vols, "stem": stem_vols}
