"""Pseudo 3-D side-plate model, variants A (no abductor) and B (abductor, trochanter block).

Frontal section, x medial(−)→lateral(+), y distal→proximal. Stem x ∈ [−r, r] (in-plane width
h_i = 2r, thickness w_i), bone walls x ∈ ±[r, R] (thickness w_b), side plates x ∈ [−h_p/2, h_p/2]
(thickness w_p; h_p = 2R by default) over the bone length. Side-plate nodes that coincide with
bone nodes *are* bone nodes; elsewhere (over the canal and the stem) the plates have their own
nodes and never connect to the stem. Thicknesses come from eqs. 9–20 (dimensions.py).

Supports: u_y = 0 on every bottom node of bone and plates; u_x = 0 at the plates' bottom middle.
Loads (stem top, y = stem_top_y): ``moment_Nmm`` as −F at the medial and +F at the lateral top
corner, F = M / h_i (medial compression > 0); ``axial_N`` downward at the top middle node.
Variant B adds a greater-trochanter block — an idealisation, default x ∈ [R, R + 15],
y ∈ [L − 40, L], bone material and thickness w_b — loaded by ``abductor_axial_N`` pulling
proximally at the middle of its top and a couple ``abductor_moment_Nmm`` as ±F2 at its top
corners (F2 = M2 / width; positive = lateral corner pulled up). Trochanter options (issue 12;
the dissertation gives neither the block's shape nor how P2 is applied): ``trochanter_width``,
``trochanter_height``, ``trochanter_taper`` (the block narrows toward its lower edge),
``abductor_spread`` (P2 at the top's middle node or spread uniformly over the top) and
``abductor_medial_ratio`` (Table 4's medial component, left out by default).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, ClassVar

import attrs
import numpy as np

from hipstab.plugin import (BONE, Chain, GlobalGeometry, Material, MeshBuilder, edge_chain, graded,
                            interface_from_sides, make_surface, mesh_plan, move_surfaces, param, remesh_bone,
                            side_pairs)

from .dimensions import sideplate_dimensions

#: columns per wall / stem / plate-over-canal; rows below the stem tip / along the interface /
#: stem above the bone (dissertation §5.5: coarse 32/32/96, fine 64/128/192, default 128/64/256);
#: ``band``: rows of a band of the wall's thickness (R − r) under the bone top, where the
#: calcar and the lateral corner resorb beside the singular interface end (0: no band, the
#: interface rows run to the top; ``[global.mesh_counts] wall = 8, band = 8`` gives square
#: elements there — docs/convergence.md)
MESH_PLANS = {
    "coarse": dict(wall=1, stem=2, inner=4, below=6, iface=10, top=6, band=0),
    "default": dict(wall=1, stem=2, inner=2, below=32, iface=32, top=4, band=0),
    "fine": dict(wall=1, stem=4, inner=4, below=12, iface=20, top=12, band=0),
}
SPREADS = ("point", "top")
FOCUS_SURFACES = ("calcar", "lateral_corner")
"""The surfaces a remesh's ``surface_size_mm`` applies to (the bone top's, beside the
interface's ends)."""
VARIANTS = {"A": dict(R=15.0, r=10.0, h_b=5.0, h_p=30.0), "B": dict(R=20.0, r=10.0, h_b=10.0, h_p=40.0)}


def _fine(e):
    out = np.empty(2 * len(e) - 1)
    out[0::2], out[1::2] = e, (np.asarray(e)[:-1] + np.asarray(e)[1:]) / 2
    return out


@attrs.frozen
class SideplateModel:
    """Side-plate model; ``variant`` "A" (R 15, h_b 5, h_p 30) or "B" (R 20, h_b 10, h_p 40).

    >>> round(SideplateModel(variant="B").metadata()["w_p"], 3)
    9.204
    """

    name: ClassVar[str] = "global_sideplate"
    version: ClassVar[str] = "1"
    mesh_count_names: ClassVar[tuple[str, ...]] = tuple(MESH_PLANS["default"])
    capabilities: ClassVar[frozenset[str]] = frozenset({"remesh", "remesh_surface_size", "slide_ends"})

    variant: str = attrs.field(default="A", validator=attrs.validators.in_(("A", "B")),
                               metadata={"unit": "", "doc": "A: no abductor, B: abductor + trochanter"})
    bone_length: float = param(160.0, "mm", "bone length L (y from 0 to L)", gt=0)
    embedded_length: float = param(100.0, "mm", "stem length inside the bone (interface length)", gt=0)
    stem_protrusion: float = param(15.0, "mm", "stem top above the bone top", gt=0)
    trochanter_width: float = param(15.0, "mm", "variant B: lateral extent of the trochanter block", gt=0)
    trochanter_height: float = param(40.0, "mm", "variant B: trochanter block height below the bone top", gt=0)
    trochanter_taper: float = param(0.0, "1", "variant B: fraction of the block's lateral width lost "
                                    "linearly from its top to its lower edge (0: rectangle)", ge=0, lt=1)
    abductor_spread: str = attrs.field(default="point", validator=attrs.validators.in_(SPREADS), metadata={
        "unit": "", "doc": "variant B: abductor_axial_N at the middle node of the block's top (point) "
                           "or as a uniform traction over the top (top)"})
    abductor_medial_ratio: float = param(0.0, "1", "variant B: medial (-x) abductor force component as a "
                                         "fraction of abductor_axial_N, applied like it (Table 4: "
                                         "1342/2055 = 0.653)", ge=0)

    def __attrs_post_init__(self):
        if not self.embedded_length < self.bone_length:
            raise ValueError("embedded_length must be < bone_length")
        if self.variant == "B" and not self.trochanter_height < self.embedded_length:
            raise ValueError("trochanter_height must be < embedded_length")

    def dimensions(self) -> dict[str, float]:
        v = VARIANTS[self.variant]
        return sideplate_dimensions(v["R"], v["r"], v["h_b"], v["h_p"])

    def metadata(self) -> dict[str, Any]:
        return {"model": self.name, "version": self.version, **attrs.asdict(self), **self.dimensions()}

    def build(self, mesh_level: str, implant: Material,
              mesh_counts: Mapping[str, int] | None = None) -> GlobalGeometry:
        p = mesh_plan(MESH_PLANS, mesh_level, mesh_counts)
        d = self.dimensions()
        R, r, hp = d["R"], d["r"], d["h_p"]
        L, tip, top = self.bone_length, self.bone_length - self.embedded_length, self.bone_length + self.stem_protrusion
        breaks, counts = [0.0, tip, L], [p["below"], p["iface"]]
        if self.variant == "B":  # a row line at the trochanter's lower edge
            yt = L - self.trochanter_height
            n_t = max(1, round(p["iface"] * self.trochanter_height / self.embedded_length))
            breaks, counts = [0.0, tip, yt, L], [p["below"], p["iface"] - n_t, n_t]
        if p["band"]:  # the top band of the wall's thickness gets its own rows
            breaks, counts = breaks[:-1] + [L - (R - r), L], counts + [p["band"]]
        yb = graded(breaks, counts)
        ys = np.concatenate([yb[yb >= tip - 1e-9], graded([L, top], [p["top"]])[1:]])  # conforming
        xw_l = np.linspace(-R, -r, p["wall"] + 1)
        xw_r = np.linspace(r, R, p["wall"] + 1)
        b = MeshBuilder()
        b.add_block("bone", xw_l, yb, d["w_b"], group="bone")
        b.add_block("bone", xw_r, yb, d["w_b"], group="bone")
        if self.variant == "B":
            b.add_block("bone", np.linspace(R, R + self.trochanter_width, 3), yb[yb >= yt - 1e-9], d["w_b"], group="bone")
        b.add_block("stem", np.linspace(-r, r, p["stem"] + 1), ys, d["w_i"], group="stem")
        xp = np.concatenate([np.linspace(-hp / 2, -r, p["wall"] + 1), np.linspace(-r, r, p["inner"] + 1)[1:-1],
                             np.linspace(r, hp / 2, p["wall"] + 1)])
        b.add_block("plate", xp, yb, d["w_p"], group="bone", own_geometry=True)
        mesh = b.build()
        if self.variant == "B" and self.trochanter_taper:
            mesh = self._tapered(mesh, R, L)
        xy = mesh.nodes
        yb_n = _fine(yb)
        yi = yb_n[yb_n >= tip - 1e-9][::-1]
        sides = {}
        for side, x, nrm in (("medial", -r, (-1.0, 0.0)), ("lateral", r, (1.0, 0.0))):
            sides[side] = side_pairs([b.find("bone", x, y) for y in yi], [b.find("stem", x, y) for y in yi],
                                     xy, nrm, False, d["w_b"])
        itf = interface_from_sides(sides)
        below = yb_n[yb_n <= tip + 1e-9]
        xwl, xwr = _fine(xw_l), _fine(xw_r)
        lat = [b.find("bone", R, y) for y in yb_n]
        corner = [b.find("bone", x, L) for x in xwr[::-1]]
        if self.variant == "B":
            xt = _fine(np.linspace(R, R + self.trochanter_width, 3))
            yt_n = yb_n[yb_n >= yt - 1e-9]
            lat = ([b.find("bone", R, y) for y in yb_n if y <= yt + 1e-9] + [b.find("bone", x, yt) for x in xt[1:]]
                   + [b.find("bone", xt[-1], y) for y in yt_n[1:]])
            corner = [b.find("bone", x, L) for x in np.concatenate([xt[::-1], xwr[::-1][1:]])]
        surfaces = {
            "periosteal_medial": make_surface("periosteal_medial", [b.find("bone", -R, y) for y in yb_n[::-1]], xy,
                                              role="periosteal", side="medial"),
            "periosteal_lateral": make_surface("periosteal_lateral", lat, xy, role="periosteal", side="lateral"),
            "calcar": make_surface("calcar", [b.find("bone", x, L) for x in xwl[::-1]], xy,
                                   role="calcar", side="medial"),
            "lateral_corner": make_surface("lateral_corner", corner, xy, role="lateral_corner", side="lateral"),
            "endosteal_medial": make_surface("endosteal_medial", [b.find("bone", -r, y) for y in below], xy,
                                             role="endosteal", side="medial"),
            "endosteal_lateral": make_surface("endosteal_lateral", [b.find("bone", r, y) for y in below[::-1]], xy,
                                              role="endosteal", side="lateral"),
        }
        bottom = np.unique([b.find("bone", x, 0.0) for x in _fine(xp)])
        mid = b.find("bone", 0.0, 0.0)
        fixed = np.concatenate([2 * bottom + 1, [2 * mid]])
        xs_top = _fine(np.linspace(-r, r, p["stem"] + 1))
        sets = {"stem_top": np.array([b.find("stem", x, top) for x in xs_top]), "bottom": bottom}
        if self.variant == "B":
            sets["trochanter_top"] = np.array([b.find("bone", x, L) for x in xt])
        info = {"elements": {k: mesh.count(k) for k in ("bone", "stem", "plate")} | {"interface": 2 * (p["iface"] + p["band"])},
                "mesh_level": mesh_level, **self.metadata()}
        return GlobalGeometry(mesh=mesh, axisymmetric=False,
                              materials={"bone": BONE, "plate": BONE, "stem": implant}, interface=itf,
                              surfaces=surfaces, fixed_dofs=fixed, load_sets=sets, info=info)

    def _tapered(self, mesh, R: float, L: float):
        """The mesh with the trochanter block's nodes (x > R) pulled toward x = R, linearly
        from none at the bone top to ``trochanter_taper`` at the block's lower edge."""
        xy = mesh.nodes.copy()
        block = xy[:, 0] > R + 1e-9
        scale = 1.0 - self.trochanter_taper * (L - xy[block, 1]) / self.trochanter_height
        xy[block, 0] = R + (xy[block, 0] - R) * scale
        return attrs.evolve(mesh, nodes=xy, geom=xy[mesh.elements])

    def _top_weights(self, n: int) -> np.ndarray:
        """Nodal shares of a uniform traction over the block's top (quadratic edges, 1:4:1)."""
        if self.abductor_spread == "point":
            w = np.zeros(n)
            w[n // 2] = 1.0
            return w
        w = np.zeros(n)
        for k in range(0, n - 2, 2):
            w[k:k + 3] += (1.0, 4.0, 1.0)
        return w / w.sum()

    def loads(self, geometry: GlobalGeometry, moment_Nmm: float = 80000.0, axial_N: float = 0.0,
              abductor_axial_N: float = 0.0, abductor_moment_Nmm: float = 0.0) -> np.ndarray:
        """Nodal forces (N): stem-top couple and axial load; variant B abductor P2 and M2."""
        f = np.zeros((geometry.mesh.n_nodes, 2))
        top = geometry.load_sets["stem_top"]
        F = moment_Nmm / (2.0 * self.dimensions()["r"])
        f[top[0], 1] -= F
        f[top[-1], 1] += F
        f[top[len(top) // 2], 1] -= axial_N
        if abductor_axial_N or abductor_moment_Nmm:
            if self.variant != "B":
                raise ValueError("abductor loads need variant 'B'")
            tt = geometry.load_sets["trochanter_top"]
            F2 = abductor_moment_Nmm / self.trochanter_width
            w = self._top_weights(len(tt))
            f[tt, 1] += abductor_axial_N * w
            f[tt, 0] -= self.abductor_medial_ratio * abductor_axial_N * w
            f[tt[0], 1] -= F2
            f[tt[-1], 1] += F2
        return f

    def moved(self, geometry: GlobalGeometry,
              surface_node_displacements: Mapping[str, np.ndarray],
              node_displacements: Mapping[int, np.ndarray] | None = None) -> GlobalGeometry:
        """Surfaces moved (interior by mesh motion, the bottom held); ``node_displacements``
        moves interface bone nodes too (``[remodeling] interface_ends = "slide"``)."""
        return move_surfaces(geometry, surface_node_displacements,
                             held=geometry.load_sets["bottom"], node_displacements=node_displacements)

    def remeshed(self, geometry: GlobalGeometry, size_mm: float, refine: bool = False,
                 surface_size_mm: float | None = None) -> GlobalGeometry:
        """The geometry with the bone walls meshed anew by gmsh from their current outline
        (:func:`hipstab.globalmodel.bone_remesh.remesh_bone`): interior element size
        ``size_mm``, the surfaces resampled evenly (their node counts kept; with ``refine``
        refined to edges of at most ``size_mm``), the interface, the stem and the side plates
        kept. ``surface_size_mm`` (mm, below ``size_mm``): element size on the calcar and the
        lateral corner (the bone top's remodeling surfaces), graded to ``size_mm`` away from
        them, on the outline and inside. Raises ``RemeshError`` when it cannot be meshed."""
        sf, itf = geometry.surfaces, geometry.interface

        def chain(name):
            return Chain(sf[name].nodes, resample=True, surface=name)

        def interface(side, reverse):
            ids = itf.pairs.bone[itf.side == side]
            return Chain(ids[::-1] if reverse else ids, resample=False)

        def base(lo, hi):  # the bone's supported bottom edge between two chain ends
            return edge_chain(geometry, "bottom", lo, hi)

        medial = [chain("periosteal_medial"),
                  base(sf["periosteal_medial"].nodes[-1], sf["endosteal_medial"].nodes[0]),
                  chain("endosteal_medial"), interface("medial", True), chain("calcar")]
        lateral = [chain("periosteal_lateral"), chain("lateral_corner"), interface("lateral", False),
                   chain("endosteal_lateral"),
                   base(sf["endosteal_lateral"].nodes[-1], sf["periosteal_lateral"].nodes[0])]
        return remesh_bone(geometry, [medial, lateral], size_mm, refine=refine,
                           surface_size_mm=surface_size_mm, focus=FOCUS_SURFACES)
