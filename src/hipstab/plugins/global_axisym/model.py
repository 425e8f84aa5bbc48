"""Axisymmetric global model (dissertation §5.1, Fig. 16; spec §5.3).

Bone tube r ∈ [r_i, r_o], z ∈ [0, L]; stem r ∈ [0, r_i] (the interference δ is applied as an
initial overclosure of every pair, so the meshes conform), z ∈ [z_tip, z_top]; the interface is
r = r_i, z ∈ [z_tip, L]. Supports: bone bottom u_z = 0, stem axis u_r = 0. Load: axial force on
the stem top as a uniform traction (downward positive). Interface pairs are labelled
``'lateral'`` (r > 0 is drawn on the right); a case segment with side "both" covers them.
The bone can be remeshed from its outline (``remeshed``, issue 17; docs/remeshing.md).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, ClassVar

import attrs
import numpy as np

from hipstab.engines.fem.assembly import traction_load
from hipstab.engines.fem.material import BONE, Material
from hipstab.engines.fem.mesh import MeshBuilder, graded
from hipstab.globalmodel.geometry import interface_from_sides, make_surface, move_surfaces, side_pairs
from hipstab.globalmodel.protocol import GlobalGeometry, mesh_plan
from hipstab.globalmodel.bone_remesh import Chain, edge_chain, remesh_bone

_pos = attrs.validators.gt(0.0)
_nonneg = attrs.validators.ge(0.0)

#: elements per level: bone radial, bone below stem, interface, stem radial, stem above bone
MESH_PLANS = {
    "coarse": dict(bone_r=2, below=3, iface=10, stem_r=1, top=3),
    "default": dict(bone_r=3, below=6, iface=20, stem_r=2, top=5),
    "fine": dict(bone_r=6, below=12, iface=40, stem_r=4, top=10),
}
FOCUS_SURFACES = ("bone_top",)
"""The surfaces a remesh's ``surface_size_mm`` applies to (the bone top, the calcar role,
beside the interface's proximal end)."""


def _field(default, doc, validator=_pos):
    """A length parameter (mm) with its range kept as ``param``'s are (``hipstab plugins``)."""
    bounds = {"gt": None, "ge": None, "lt": None, "le": None}
    bounds["ge" if validator is _nonneg else "gt"] = 0.0
    return attrs.field(default=default, converter=float, validator=validator,
                       metadata={"unit": "mm", "doc": doc, "bounds": bounds})


@attrs.frozen
class AxisymModel:
    """Axisymmetric bone tube with a cylindrical stem.

    >>> AxisymModel().bone_outer_radius
    15.0
    """

    name: ClassVar[str] = "global_axisym"
    version: ClassVar[str] = "1"
    mesh_count_names: ClassVar[tuple[str, ...]] = tuple(MESH_PLANS["default"])

    bone_inner_radius: float = _field(10.0, "endosteal radius r_i = stem radius")
    bone_outer_radius: float = _field(15.0, "periosteal radius r_o")
    bone_length: float = _field(80.0, "bone tube length L (z from 0 to L)")
    stem_tip_z: float = _field(15.0, "z of the stem tip (distal end of the interface)", _nonneg)
    stem_top_z: float = _field(95.0, "z of the stem top (load plane)")

    def __attrs_post_init__(self):
        if not self.bone_outer_radius > self.bone_inner_radius:
            raise ValueError("bone_outer_radius must exceed bone_inner_radius")
        if not 0.0 < self.stem_tip_z < self.bone_length < self.stem_top_z:
            raise ValueError("need 0 < stem_tip_z < bone_length < stem_top_z")

    def metadata(self) -> dict[str, Any]:
        return {"model": self.name, "version": self.version, **attrs.asdict(self),
                "interface_length_mm": self.bone_length - self.stem_tip_z}

    def build(self, mesh_level: str, implant: Material,
              mesh_counts: Mapping[str, int] | None = None) -> GlobalGeometry:
        p = mesh_plan(MESH_PLANS, mesh_level, mesh_counts)
        ri, ro, L = self.bone_inner_radius, self.bone_outer_radius, self.bone_length
        zt, ztop = self.stem_tip_z, self.stem_top_z
        zb = graded([0.0, zt, L], [p["below"], p["iface"]])
        zs = graded([zt, L, ztop], [p["iface"], p["top"]])
        b = MeshBuilder()
        b.add_block("bone", np.linspace(ri, ro, p["bone_r"] + 1), zb, group="bone")
        b.add_block("stem", np.linspace(0.0, ri, p["stem_r"] + 1), zs, group="stem")
        mesh = b.build()
        xy = mesh.nodes

        def fine(e):  # element edges → node coordinates incl. mid-nodes
            out = np.empty(2 * len(e) - 1)
            out[0::2], out[1::2] = e, (e[:-1] + e[1:]) / 2
            return out

        zb_n, zs_n = fine(zb), fine(zs)
        rb_n, rs_n = fine(np.linspace(ri, ro, p["bone_r"] + 1)), fine(np.linspace(0.0, ri, p["stem_r"] + 1))
        zi = zb_n[zb_n >= zt - 1e-9][::-1]  # proximal → distal
        bone_chain = [b.find("bone", ri, z) for z in zi]
        stem_chain = [b.find("stem", ri, z) for z in zi]
        itf = interface_from_sides({"lateral": side_pairs(bone_chain, stem_chain, xy, (1.0, 0.0),
                                                          True, 1.0)})
        surfaces = {
            "periosteal": make_surface("periosteal", [b.find("bone", ro, z) for z in zb_n], xy,
                                       role="periosteal"),
            "bone_top": make_surface("bone_top", [b.find("bone", r, L) for r in rb_n[::-1]], xy,
                                     role="calcar"),
            "endosteal": make_surface("endosteal", [b.find("bone", ri, z) for z in zb_n[zb_n <= zt + 1e-9][::-1]], xy,
                                      role="endosteal"),
        }
        bottom = np.array([b.find("bone", r, 0.0) for r in rb_n])
        axis = np.array([b.find("stem", 0.0, z) for z in zs_n])
        fixed = np.concatenate([2 * bottom + 1, 2 * axis])
        top = np.array([b.find("stem", r, ztop) for r in rs_n])
        info = {"elements": {"bone": mesh.count("bone"), "stem": mesh.count("stem"),
                             "interface": p["iface"]}, "mesh_level": mesh_level, **self.metadata()}
        return GlobalGeometry(mesh=mesh, axisymmetric=True,
                              materials={"bone": BONE, "stem": implant}, interface=itf,
                              surfaces=surfaces, fixed_dofs=fixed,
                              load_sets={"stem_top": top, "bottom": bottom}, info=info)

    def loads(self, geometry: GlobalGeometry, axial_N: float = 10000.0, **unused: float) -> np.ndarray:
        """Axial load (N, downward positive) as a uniform traction on the stem top."""
        if unused:
            raise TypeError(f"global_axisym does not take loads {sorted(unused)}")
        top = geometry.load_sets["stem_top"]
        edges = np.stack([top[0:-1:2], top[1::2], top[2::2]], axis=1)
        area = np.pi * self.bone_inner_radius**2
        return traction_load(geometry.mesh, edges, (0.0, -axial_N / area), axisym=True)

    def moved(self, geometry: GlobalGeometry,
              surface_node_displacements: Mapping[str, np.ndarray],
              node_displacements: Mapping[int, np.ndarray] | None = None) -> GlobalGeometry:
        """Surfaces moved (interior by mesh motion, the bottom held); ``node_displacements``
        moves interface bone nodes too (``[remodeling] interface_ends = "slide"``)."""
        return move_surfaces(geometry, surface_node_displacements,
                             held=geometry.load_sets["bottom"], node_displacements=node_displacements)

    def remeshed(self, geometry: GlobalGeometry, size_mm: float, refine: bool = False,
                 surface_size_mm: float | None = None) -> GlobalGeometry:
        """The geometry with the bone tube meshed anew by gmsh from its current outline
        (:func:`hipstab.globalmodel.bone_remesh.remesh_bone`): interior element size
        ``size_mm``, the surfaces resampled evenly (their node counts kept; with ``refine``
        refined to edges of at most ``size_mm``), the interface and the stem kept.
        ``surface_size_mm`` (mm, below ``size_mm``): element size on the bone top (the
        calcar, beside the interface's proximal end), graded to ``size_mm`` away from it, on
        the outline and inside. Raises ``RemeshError`` when it cannot be meshed."""
        sf = geometry.surfaces

        def chain(name):
            return Chain(sf[name].nodes, resample=True, surface=name)

        # one ring, bone on the left (counter-clockwise in r–z): up the periosteal surface,
        # inward along the bone top, down the interface (its bone nodes kept exactly), down
        # the endosteal surface, outward along the supported bottom edge
        ring = [chain("periosteal"), chain("bone_top"),
                Chain(geometry.interface.pairs.bone, resample=False), chain("endosteal"),
                edge_chain(geometry, "bottom", sf["endosteal"].nodes[-1], sf["periosteal"].nodes[0])]
        return remesh_bone(geometry, [ring], size_mm, refine=refine,
                           surface_size_mm=surface_size_mm, focus=FOCUS_SURFACES)
