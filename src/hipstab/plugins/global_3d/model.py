"""3-D global model: an idealised proximal femur with a cementless stem (issue 18).

Cortical tube of the side-plate model A's radii (R 15, r 10 mm) over z ∈ [0, L], a tapered
proximal region (canal and outer surface widen by ``taper`` over the top ``taper_length``), the
calcar cut (the bone top is the plane through x = −R at L − calcar_drop and x = +R at L), and a
stem filling the canal from its tip to the bone top and protruding above it, of circular or
rounded-rectangular section (:mod:`.geometry`). Quadratic tetrahedra from gmsh; bone and stem
meshed conformingly and split on their common surface, so every interface point is a
node-to-node contact pair (normal from the stem into the bone, t₁ along the stem axis in the
tangent plane, t₂ the hoop direction).

Axes: x medial (−) → lateral (+), y posterior (−) → anterior (+), z distal → proximal.
Supports: u_z = 0 on the bone's bottom face, plus three determinate pins against its in-plane
rigid modes (u_x at (0, ±R), u_y at (R, 0): hoop directions, so they carry no reaction under
a self-equilibrated load). The stem floats (six rigid modes, held by contact alone).
Loads on the stem top face, as in the pseudo 3-D models: ``moment_Nmm`` in the frontal (x–z)
plane as the linear traction t_z = M x / I_y (medial compression > 0) and ``axial_N`` downward
as a uniform traction; ``head_force_N`` (a force vector, e.g. Table 4's H) as a uniform
traction. Variant B adds a greater-trochanter block on the lateral wall at the bone top
(:func:`.geometry.trochanter_box`) and the abductor on its top face: ``abductor_axial_N``
(proximal > 0) and ``abductor_moment_Nmm`` (frontal couple) as in side-plate variant B, or
``abductor_force_N`` (e.g. Table 4's A) as a uniform traction. The head's lever arm is the
couple ``moment_Nmm`` (the pseudo 3-D models' M1), not a modelled neck.

Interface sites: ``side`` by quadrant of the angle about the stem axis (lateral |φ| < 45°,
anterior, medial, posterior), ``s`` the fraction along the interface from its proximal end on
that side (the calcar cut) to the stem tip.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from typing import Any, ClassVar

import attrs
import numpy as np

from hipstab.plugin import (BONE, ConePairs, GlobalGeometry, Interface, Material, Solid, Surface3D, boundary_facets,
                            element_boundary_facets, facet_area_weights, facet_points, gmsh_model, make_surface3d,
                            mesh_plan, param, point_normals, read_tet10, renormalised,
                            scaled_jacobian3d, traction_load3d)

from .geometry import femur_volumes, trochanter_box

#: elements around the canal and along the embedded stem (interface size = 2πr / around,
#: bulk size = embedded_length / along)
MESH_PLANS = {
    "coarse": dict(around=10, along=10),
    "default": dict(around=16, along=16),
    "fine": dict(around=28, along=28),
}
SECTIONS = ("circular", "rounded_rectangle")
HIGH_ORDER = {
    "none": ({}, ()),
    "elastic": ({"Mesh.HighOrderOptimize": 2, "Mesh.HighOrderThresholdMin": 0.3,
                 "Mesh.HighOrderNumLayers": 6, "Mesh.HighOrderPassMax": 50}, ("HighOrderElastic",)),
}
"""``high_order`` → (gmsh options, optimisers run after setOrder(2)). "elastic": gmsh's elastic
analogy on the elements of gmsh's quality below 0.3 and six layers around them; the elements
and their numbering are kept, and so are the interface and the bone's remodeling surfaces
point for point (on the coarse mesh it moves interior points and some of the stem's free
boundary, by up to 0.9 mm). The bone's worst tet10 scaled Jacobian goes from 0.014 to 0.121 on
the coarse mesh (straight-sided, the same tetrahedra reach 0.151), and stays 0.139 on the
default one (its straight-sided worst); docs/global3d.md has the numbers and the alternatives
tried."""
QUADRANTS = ("lateral", "anterior", "medial", "posterior")


class MeshWarning(UserWarning):
    """A built 3-D mesh with inverted quadratic tetrahedra (gmsh's curved edge points fold
    thin elements at the curved canal on coarse counts; the build warns, names the counts
    and records ``info["inverted_elements"]``; docs/global3d.md)."""


@attrs.frozen
class Global3DModel:
    """Idealised proximal femur and stem as 3-D solids.

    >>> Global3DModel().metadata()["interface_length_mm"]
    100.0
    """

    name: ClassVar[str] = "global_3d"
    version: ClassVar[str] = "1"
    mesh_count_names: ClassVar[tuple[str, ...]] = tuple(MESH_PLANS["default"])
    capabilities: ClassVar[frozenset[str]] = frozenset({"3d", "slide_ends"})

    section: str = attrs.field(default="circular", validator=attrs.validators.in_(SECTIONS),
                               metadata={"unit": "", "doc": "stem and canal section: circular | rounded_rectangle"})
    outer_radius: float = param(15.0, "mm", "periosteal radius R below the tapered region", gt=0)
    canal_radius: float = param(10.0, "mm", "canal radius r (medial-lateral half-width of a rounded rectangle)", gt=0)
    canal_depth: float = param(8.0, "mm", "rounded rectangle: anterior-posterior half-depth", gt=0)
    corner_radius: float = param(3.0, "mm", "rounded rectangle: corner radius", gt=0)
    bone_length: float = param(160.0, "mm", "bone length L (z from 0 to L)", gt=0)
    embedded_length: float = param(100.0, "mm", "stem length inside the bone, measured from the lateral top", gt=0)
    stem_protrusion: float = param(15.0, "mm", "stem top above the bone's lateral top", gt=0)
    taper: float = param(4.0, "mm", "widening of canal and outer surface over the tapered region", ge=0)
    taper_length: float = param(40.0, "mm", "length of the tapered proximal region", gt=0)
    calcar_drop: float = param(10.0, "mm", "calcar cut: medial top this much below the lateral top", ge=0)
    variant: str = attrs.field(default="A", validator=attrs.validators.in_(("A", "B")),
                               metadata={"unit": "", "doc": "A: no abductor, B: abductor + trochanter block"})
    trochanter_width: float = param(15.0, "mm", "variant B: lateral extent of the trochanter block beyond R", gt=0)
    trochanter_depth: float = param(20.0, "mm", "variant B: anterior-posterior width of the block", gt=0)
    trochanter_height: float = param(40.0, "mm", "variant B: block height below the lateral top", gt=0)
    high_order: str = attrs.field(
        default="none", validator=lambda inst, att, v: _one_of(att.name, v, tuple(HIGH_ORDER)),
        metadata={"unit": "", "doc": "quadratic elements: none (where gmsh's setOrder puts the edge "
                  "points, default) | elastic (gmsh's elastic high-order optimisation, better tet10 "
                  "quality on the curved canal; docs/global3d.md)"})

    def __attrs_post_init__(self):
        if not self.outer_radius > self.canal_radius:
            raise ValueError("outer_radius must exceed canal_radius")
        if not self.embedded_length < self.bone_length:
            raise ValueError("embedded_length must be < bone_length")
        if not self.taper_length < self.bone_length:
            raise ValueError("taper_length must be < bone_length")
        if not self.calcar_drop < self.embedded_length:
            raise ValueError("calcar_drop must be < embedded_length")
        if self.section == "rounded_rectangle" and not self.corner_radius < min(self.canal_radius, self.canal_depth):
            raise ValueError("corner_radius must be < canal_radius and canal_depth")
        if self.variant == "B" and not self.trochanter_height < self.embedded_length:
            raise ValueError("trochanter_height must be < embedded_length")
        if self.variant == "B" and not self.trochanter_depth < 2 * self.outer_radius:
            raise ValueError("trochanter_depth must be < 2 outer_radius")

    def dimensions(self) -> dict[str, Any]:
        L = self.bone_length
        return {"R": self.outer_radius, "r": self.canal_radius, "L": L, "tip": L - self.embedded_length,
                "top": L + self.stem_protrusion, "taper": self.taper, "taper_length": self.taper_length,
                "calcar_drop": self.calcar_drop, "section": self.section, "depth": self.canal_depth,
                "corner": self.corner_radius, "variant": self.variant,
                "trochanter_width": self.trochanter_width, "trochanter_depth": self.trochanter_depth,
                "trochanter_height": self.trochanter_height}

    def metadata(self) -> dict[str, Any]:
        return {"model": self.name, "version": self.version, **attrs.asdict(self),
                "interface_length_mm": self.embedded_length}

    def _z_end(self, x: np.ndarray) -> np.ndarray:
        """Bone top (calcar cut plane) at x: L − drop at x = −R, L at x = +R."""
        R = self.outer_radius
        return self.bone_length - self.calcar_drop * (R - np.asarray(x)) / (2 * R)

    def build(self, mesh_level: str, implant: Material,
              mesh_counts: Mapping[str, int] | None = None) -> GlobalGeometry:
        p = mesh_plan(MESH_PLANS, mesh_level, mesh_counts)
        d = self.dimensions()
        size_i = 2 * np.pi * self.canal_radius / p["around"]
        size = max(self.embedded_length / p["along"], size_i)
        with gmsh_model("global_3d"):
            options, optimize = HIGH_ORDER[self.high_order]
            solid, names, pp = read_tet10(femur_volumes(d, size, size_i, options=options, optimize=optimize),
                                          detach=["bone"])
        q = scaled_jacobian3d(solid)
        inverted = int((q <= 0).sum())
        if inverted:
            warnings.warn(f"global_3d: {inverted} of the {len(q)} quadratic tetrahedra are inverted "
                          f"(worst scaled Jacobian {q.min():.3f}) with around={p['around']}, "
                          f"along={p['along']}, high_order={self.high_order!r}: use more elements "
                          "or [global.params] high_order = \"elastic\"", MeshWarning, stacklevel=2)
        P = solid.points
        bone_p, stem_p = pp[:, 0], pp[:, 1]
        # the lateral (canal) surface only: facets whose normal is not along the axis
        sf = boundary_facets(solid, stem_p)
        bf = boundary_facets(solid, bone_p)
        sf = sf[np.abs(_facet_normals(solid, sf)[:, 2]) < 0.7]
        bf = bf[np.abs(_facet_normals(solid, bf)[:, 2]) < 0.7]
        on = np.zeros(solid.n_points, bool)
        on[np.unique(facet_points(solid, sf))] = True
        keep = on[stem_p]
        bone_p, stem_p = bone_p[keep], stem_p[keep]
        normal = point_normals(solid, sf, curved=True)[stem_p]  # stem outward = stem → bone
        _, lumped = facet_area_weights(solid, bf)
        pairs = ConePairs.from_normals(bone_p, stem_p, normal, lumped[bone_p], axis=(0.0, 0.0, 1.0))
        xyz = P[bone_p]
        phi = np.degrees(np.arctan2(xyz[:, 1], xyz[:, 0]))
        side = np.where(np.abs(phi) < 45, "lateral", np.where(np.abs(phi) > 135, "medial",
                                                             np.where(phi > 0, "anterior", "posterior")))
        z_end = self._z_end(xyz[:, 0])
        s = np.clip((z_end - xyz[:, 2]) / (z_end - d["tip"]), 0.0, 1.0)
        itf = Interface(pairs=pairs, side=side, s=s)
        bone_pts = solid.region_nodes("bone")
        bottom = bone_pts[np.abs(P[bone_pts, 2]) < 1e-6]
        R = self.outer_radius

        def near(x, y):
            return bottom[np.argmin(np.hypot(P[bottom, 0] - x, P[bottom, 1] - y))]

        Ry = R if self.section == "circular" else self.canal_depth + (R - self.canal_radius)
        fixed = np.concatenate([3 * bottom + 2, [3 * near(0.0, Ry), 3 * near(0.0, -Ry), 3 * near(R, 0.0) + 1]])
        stem_pts = solid.region_nodes("stem")
        top = stem_pts[np.abs(P[stem_pts, 2] - d["top"]) < 1e-6]
        sets = {"stem_top": top, "bottom": bottom}
        if self.variant == "B":  # the block's top face (bone points at z = L over its footprint)
            x0, y0, _, _, dy, _ = trochanter_box(d)
            q = P[bone_pts]
            sets["trochanter_top"] = bone_pts[(np.abs(q[:, 2] - self.bone_length) < 1e-6)
                                              & (q[:, 0] >= x0 - 1e-6) & (np.abs(q[:, 1]) <= y0 + dy + 1e-6)]
        info = {"elements": {"bone": int(solid.region_mask("bone").sum()),
                             "stem": int(solid.region_mask("stem").sum()), "interface": len(pairs)},
                "dofs": solid.n_dofs, "mesh_level": mesh_level, "element_size_mm": size,
                "interface_size_mm": size_i, "interface_facets": bf, "inverted_elements": inverted,
                "worst_scaled_jacobian": float(q.min(initial=1.0)), **self.metadata()}
        g = GlobalGeometry(mesh=solid, axisymmetric=False, materials={"bone": BONE, "stem": implant},
                           interface=itf, surfaces={}, fixed_dofs=np.unique(fixed),
                           load_sets=sets, info=info)
        return attrs.evolve(g, surfaces=self.remodeling_surfaces(g))

    def loads(self, geometry: GlobalGeometry, moment_Nmm: float = 80000.0, axial_N: float = 0.0,
              head_force_N=None, abductor_axial_N: float = 0.0, abductor_moment_Nmm: float = 0.0,
              abductor_force_N=None, **unused: float) -> np.ndarray:
        """(P, 3) nodal forces (N). On the stem top: the frontal couple ``moment_Nmm`` (medial
        compression > 0), the axial load ``axial_N`` (downward) and the force vector
        ``head_force_N`` (x, y, z; uniform traction). Variant B, on the trochanter's top: the
        abductor pull ``abductor_axial_N`` (proximal > 0), its frontal couple
        ``abductor_moment_Nmm`` and the force vector ``abductor_force_N``."""
        if unused:
            raise TypeError(f"global_3d does not take loads {sorted(unused)}")
        f = _face_loads(geometry.mesh, geometry.load_sets["stem_top"], moment_Nmm, -axial_N, head_force_N)
        if abductor_axial_N or abductor_moment_Nmm or abductor_force_N is not None:
            if self.variant != "B":
                raise ValueError("abductor loads need variant 'B' (the trochanter block)")
            f += _face_loads(geometry.mesh, geometry.load_sets["trochanter_top"], abductor_moment_Nmm,
                             abductor_axial_N, abductor_force_N)
        return f

    def remodeling_surfaces(self, geometry: GlobalGeometry) -> dict[str, Surface3D]:
        """The bone's free surfaces that remodel, as 3-D surfaces: what :meth:`build` puts in
        ``geometry.surfaces`` (computed from the mesh and ``info["interface_facets"]`` alone).

        Classified from the bone's boundary facets that are not on the interface, by their
        outward normal n and centroid: the bottom face z = 0 (the support) is none of them;
        ``calcar`` (role calcar, side both) the calcar cut, the top facets with n_z > 0.7;
        ``lateral_corner`` (role lateral_corner, side lateral) the part of the top left flat
        at z = L where the cut plane runs above the bone (lateral of x = R when the proximal
        region is tapered; in variant B with the trochanter block's top), only when the cut
        exists and that face does; ``endosteal`` (role endosteal) the canal wall below the
        stem tip, facets facing the axis (n · e_r < −0.5) with centroid below the tip;
        ``periosteal`` (role periosteal) all the rest (the outer tube and taper, in variant B
        the block's outer faces).
        """
        solid = geometry.mesh
        bf = element_boundary_facets(solid, solid.region_mask("bone"))
        bf = bf[~np.isin(bf, np.asarray(geometry.info["interface_facets"]))]
        n = _facet_normals(solid, bf, outward=True)
        c = solid.points[facet_points(solid, bf)].mean(axis=1)
        vz = solid.points[solid.mesh.facets[:, bf], 2]                      # (3, F)
        L, tol = self.bone_length, 1e-6 * self.bone_length
        bottom = vz.max(axis=0) < tol
        top = ~bottom & (n[:, 2] > 0.7)
        flat = top & (n[:, 2] > 0.999) & (np.abs(vz - L).max(axis=0) < tol)
        if self.calcar_drop == 0:
            flat[:] = False                                                 # one flat top: the calcar
        er = c[:, :2] / np.maximum(np.hypot(c[:, 0], c[:, 1]), 1e-12)[:, None]
        tip = self.bone_length - self.embedded_length
        canal = ~bottom & ~top & (np.einsum("ij,ij->i", n[:, :2], er) < -0.5) & (c[:, 2] < tip)
        parts = {"periosteal": (~bottom & ~top & ~canal, "periosteal", "both"),
                 "endosteal": (canal, "endosteal", "both"),
                 "calcar": (top & ~flat, "calcar", "both"),
                 "lateral_corner": (flat, "lateral_corner", "lateral")}
        return {name: make_surface3d(solid, name, bf[sel], role=role, side=side)
                for name, (sel, role, side) in parts.items() if sel.any()}

    def moved(self, geometry: GlobalGeometry,
              surface_node_displacements: Mapping[str, np.ndarray],
              node_displacements: Mapping[int, np.ndarray] | None = None) -> GlobalGeometry:
        """The geometry with its remodeling surfaces' points moved by (k, 3) mm arrays per
        surface name (rows in the order of the surface's ``points``) and, with
        ``node_displacements`` (point → (3,) mm), other bone points too (interface bone points
        that slide with an end, ``[remodeling] interface_ends = "slide"``).

        The 3-D :func:`~hipstab.globalmodel.geometry.move_surfaces`: a point shared by
        two moved surfaces moves as the later surface in the mapping gives it (the caller
        computes joints, e.g. :func:`~hipstab.globalmodel.surface3d.joint_moves`, and
        gives both surfaces the same row), ``node_displacements`` win over surface rows; the
        interface bone points, the ``bottom`` load set (the support) and the points of
        surfaces not in the mapping stay unless prescribed; every other bone point follows
        by the mesh's own ``moved`` (:func:`~hipstab.engines.fem.motion3d.move_points`; the stem is not moved). Connectivity
        and numbering are kept, so the facets of the surfaces, ``info["interface_facets"]``,
        the load sets and the fixed DOFs stay valid; the surfaces' normals are recomputed
        (:func:`~hipstab.globalmodel.surface3d.renormalised`); the interface pairs
        (normals, frames, areas) are kept as built, as in 2-D. The loads are the caller's:
        nodal forces computed once (on the stem top and the unmoved trochanter top they are
        unchanged). No move (empty, or all zero) returns an equal geometry."""
        prescribed: dict[int, np.ndarray] = {}
        for name, d in surface_node_displacements.items():
            surf = geometry.surfaces[name]
            d = np.asarray(d, float).reshape(len(surf.points), 3)
            prescribed.update(zip(surf.points.tolist(), d))
        for p, d in (node_displacements or {}).items():
            prescribed[int(p)] = np.asarray(d, float).reshape(3)
        if not any(np.any(d != 0) for d in prescribed.values()):
            return geometry
        keep = [geometry.interface.pairs.bone, geometry.load_sets["bottom"]]
        keep += [s.points for k, s in geometry.surfaces.items() if k not in surface_node_displacements]
        held = np.setdiff1d(np.concatenate(keep), np.fromiter(prescribed, np.int64, len(prescribed)))
        solid = geometry.mesh.moved(prescribed, geometry.mesh.region_mask("bone"), held=held)
        surfaces = {k: renormalised(solid, s) for k, s in geometry.surfaces.items()}
        return attrs.evolve(geometry, mesh=solid, surfaces=surfaces)


def _one_of(name: str, value, allowed: tuple) -> None:
    if value not in allowed:
        raise ValueError(f"{name} must be one of {', '.join(map(repr, allowed))}, got {value!r}")


def _face_loads(solid: Solid, points: np.ndarray, moment_Nmm: float, axial_N: float,
                force_N=None) -> np.ndarray:
    """(P, 3) nodal forces (N) on the plane face z = const through ``points``: the frontal
    couple as the linear traction t_z = M (x − x̄) / I (resultant zero, moment M about y, so
    x > x̄ is pulled up), ``axial_N`` along +z and the vector ``force_N`` as uniform tractions.
    A, x̄ and I come from the same facet integration, so the resultants are exact."""
    fac = boundary_facets(solid, points)
    x = solid.points[:, 0]

    def consistent(fn):
        return traction_load3d(solid, fac, lambda X, n: np.stack([0 * X[0], 0 * X[0], fn(X)])).reshape(-1, 3)[:, 2]

    one = consistent(lambda X: 1 + 0 * X[0])
    A = one.sum()
    xbar = (one * x).sum() / A
    lin = consistent(lambda X: X[0] - xbar)
    I = (lin * (x - xbar)).sum()
    f = (moment_Nmm / I * lin + axial_N / A * one)[:, None] * np.array([0.0, 0.0, 1.0])
    if force_N is not None:
        f += (one / A)[:, None] * np.asarray(force_N, float)[None, :]
    return f


def _facet_normals(solid: Solid, facets: np.ndarray, outward: bool = False) -> np.ndarray:
    """Unit normals (F, 3) of the facets' vertex triangles; with ``outward``, pointing away
    from the facets' (first) elements. The flat triangle is oriented against the element's
    fourth vertex, which a straight-sided positive tetrahedron puts strictly on its inner
    side; the curved facet's own points are no safe reference (on a coarse canal a curved
    facet can bulge past its element's vertex centroid)."""
    v = solid.mesh.facets[:, facets].T
    P = solid.points
    n = np.cross(P[v[:, 1]] - P[v[:, 0]], P[v[:, 2]] - P[v[:, 0]])
    if outward:
        centre = P[solid.tets[solid.mesh.f2t[0, facets], :4]].mean(axis=1)
        n[np.einsum("ij,ij->i", n, P[v[:, 0]] - centre) < 0] *= -1
    return n / np.linalg.norm(n, axis=1, keepdims=True)
