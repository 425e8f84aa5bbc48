"""A rectangular slot in the implant surface (dissertation §3.2–3.3, Table 1; docs/spec.md §3.5).

Cell coordinates (mm): x along the implant surface with x = 0 the slot's mid line, y into
the bone, the slot mouth on y = 0. The slot wall is x = width/2 for -depth ≤ y ≤ 0; the
implant surface outside the slot (roller) runs to the cell side x = pitch/2. Ingrowth X
is measured at the wall (X_b, point B) and at the mid line (X_m); X_m < 0 means the bone
surface retreated above the slot mouth.

S_max (bone-plug shear). The slot's walls are normal to the implant surface (θ = 0), so
eq. 7's wedge locks: bone in the slot is a plug that can only be sheared off at the mouth.
Per unit interface length the plug occupies the fraction w/p of the interface and shears
at the bone's plug shear strength τ_plug; it carries its full capacity once its bearing
depth on the wall reaches the slot width (bearing stress ≤ τ_plug over depth X_b against
shear τ_plug over width w). Elsewhere the interface carries Coulomb friction f·P:
S_max = f·P + (w/p)·τ_plug·min(1, X_b/w), capped at τ_cap by core.

>>> m = SlotModel()
>>> round(float(m.s_max(0.1, 10.0, 0.3)), 3)
15.5
"""

from __future__ import annotations

import math
from typing import ClassVar

import attrs
import numpy as np

from hipstab.plugin import (WALLS, Arc, CellSegment, Free, Line, LocalModelBase, MeshPlan, NormalStress, Roller,
                            element_curves, param, select_plans, wall_condition)

CORNERS = ("none", "sharp", "rounded")
END_MARGIN = 0.25
"""Closest approach of a cavity end to B, the corner or the cell side, × cavity radius."""


@attrs.frozen
class SlotModel(LocalModelBase):
    """Half cell of a rectangular slot with the bone block above the implant surface."""

    name: ClassVar[str] = "slot"
    version: ClassVar[str] = "1"
    walls: ClassVar[tuple[str, ...]] = WALLS   # the implant surface CD supports a free wall
    sign_symmetric: ClassVar[bool] = True

    width_mm: float = param(0.2, "mm", "slot width w", gt=0)
    depth_mm: float = param(0.2, "mm", "slot depth", gt=0)
    pitch_mm: float = param(0.4, "mm", "cell pitch p (slot to slot)", gt=0)
    block_height_mm: float = param(0.4, "mm", "bone block height above the implant surface", gt=0)
    plug_shear_MPa: float = param(50.0, "MPa", "shear strength of the bone plug", gt=0)
    corner: str = attrs.field(default="none", validator=attrs.validators.in_(CORNERS),
                              metadata={"unit": "", "doc": "slot-mouth corner variant: none | sharp | rounded"})
    corner_cavity_radius_mm: float = param(0.02, "mm", "radius of the 3/4-circle corner cavity", gt=0)
    corner_rounding_mm: float = param(0.005, "mm", "rounding radius of the rounded corner", gt=0)
    h_min: float = attrs.field(
        default=attrs.Factory(lambda self: max(0.005, self.cavity_floor), takes_self=True),
        metadata={"unit": "mm", "doc": "resorbed below this ingrowth (default 0.005; with a "
                  "corner cavity, its depth on the wall + END_MARGIN × its radius)",
                  "bounds": {"gt": 0, "ge": None, "lt": None, "le": None}})

    @h_min.validator
    def _h_min(self, attribute, value):
        if not value > 0:
            raise ValueError(f"h_min must be > 0, got {value}")
        if value < self.cavity_floor - 1e-12:
            raise ValueError(f"h_min ({value} mm) is above the corner cavity's lower end: with corner "
                             f"{self.corner!r} it must be >= {self.cavity_floor:.4g} mm (the cavity's "
                             "depth on the wall + END_MARGIN x its radius; the cell cannot represent a "
                             "front that reaches the cavity)")

    @pitch_mm.validator
    def _pitch(self, attribute, value):
        if not value > self.width_mm:
            raise ValueError(f"pitch_mm ({value}) must exceed width_mm ({self.width_mm})")

    @property
    def cavity_floor(self) -> float:
        """Depth (mm) below the mouth to which the corner cavity's wall end reaches, plus
        END_MARGIN × its radius; 0 without a corner variant. B (the front on the wall) must
        stay below it: above, the wall segment B→C would run down past the cavity and the
        outline cross itself, so a corner variant's ingrowth range starts here — a front that
        climbs to the cavity has lost its bearing on the wall and counts as resorbed."""
        if self.corner == "none":
            return 0.0
        R = self.corner_cavity_radius_mm
        rr = self.corner_rounding_mm if self.corner == "rounded" else 0.0
        return rr + math.sqrt(R * R - rr * rr) + END_MARGIN * R

    @property
    def h_max(self) -> float:
        """0.96 × depth (mm)."""
        return 0.96 * self.depth_mm

    @property
    def wall_depth(self) -> float:
        """The slot wall runs down to the slot floor (mm)."""
        return self.depth_mm

    def mesh_plans(self, plan: str = "default") -> tuple[MeshPlan, ...]:
        # 26 elements as the dissertation's slot mesh (§3.2); the corner cavity adds 4
        counts = (("AB", 4), ("BC", 4), ("CD", 4), ("DE", 4), ("EF", 4), ("FA", 6))
        if self.corner != "none":
            counts = counts + (("CV", 4),)
        plans = (MeshPlan(self.h_min, self.h_max, counts),)
        return select_plans(plans, plan)

    def wall_point(self, h: float) -> np.ndarray:
        return np.array([self.width_mm / 2, -min(max(h, 0.0), self.depth_mm)])

    def slide_to_wall(self, point: np.ndarray) -> np.ndarray:
        return self.wall_point(-float(np.asarray(point)[1]))

    def cavity_arc(self) -> Arc:
        """The initial corner cavity: wall point P1 → around the mouth corner → surface P2.

        Sharp corner: the three-quarter circle of radius ρc about the corner (w/2, 0).
        Rounded corner (implant corner rounded with radius ρr, centre (w/2 + ρr, −ρr)): the
        cavity is concentric with the rounding, radius ρc, so the bone keeps ρc − ρr of
        clearance from the rounded implant edge; its ends are where that circle meets the
        wall and the implant surface (a 241° arc for the defaults).
        """
        R, w = self.corner_cavity_radius_mm, self.width_mm
        rr = self.corner_rounding_mm if self.corner == "rounded" else 0.0
        cx, cy = w / 2 + rr, -rr
        q = math.sqrt(R * R - rr * rr)
        a1 = math.atan2(-rr - q - cy, w / 2 - cx)          # on the wall x = w/2, below
        a2 = math.atan2(0.0 - cy, cx + q - cx)             # on the surface y = 0, right
        return Arc((cx, cy), R, a1, a2 - 2 * math.pi)      # clockwise: bone on the left

    def initial_surfaces(self, h: float) -> tuple[np.ndarray, ...]:
        """Extra remodeling surfaces: the corner cavity (none without a corner variant)."""
        if self.corner == "none":
            return ()
        n = 2 * dict(self.mesh_plans()[0].counts)["CV"] + 1
        return (self.cavity_arc().point(np.linspace(0.0, 1.0, n)),)

    def clip_to_cell(self, points) -> np.ndarray:
        """Points moved back into the bone (out of the implant around the slot), mm."""
        p = np.array(points, dtype=float, copy=True).reshape(-1, 2)
        w2 = self.width_mm / 2
        p[:, 0] = np.clip(p[:, 0], 0.0, self.pitch_mm / 2)
        p[:, 1] = np.maximum(p[:, 1], -self.depth_mm)
        inside = (p[:, 1] < 0.0) & (p[:, 0] > w2)
        to_wall = inside & (p[:, 0] - w2 < -p[:, 1])
        p[to_wall, 0] = w2
        p[inside & ~to_wall, 1] = 0.0
        return p

    def place_surface_end(self, surface, neighbour, point, front) -> np.ndarray:
        """An end of the corner cavity kept on its own stretch of its neighbour (mm).

        The cavity's wall end stays on the wall x = w/2 between B (the end of the moved main
        ``front``) and the mouth corner (the start of the rounding), its surface end on y = 0
        between the corner and the cell side, each at least ``END_MARGIN × ρc`` from those
        limits. The neighbour's full line would take it past B and the slot bottom or into
        the slot mouth (issue 12); the cell cannot represent a cavity merging with the front.
        """
        p = np.asarray(point, dtype=float).copy()
        if surface != "CV":
            return p
        w2, rr = self.width_mm / 2, self.corner_rounding_mm if self.corner == "rounded" else 0.0
        m = END_MARGIN * self.corner_cavity_radius_mm
        if neighbour == "BC":
            y_b = float(np.asarray(front)[-1][1])
            lo, hi = y_b + m, -rr - m
            return np.array([w2, min(max(p[1], lo), hi) if lo < hi else 0.5 * (lo + hi)])
        if neighbour == "CD":
            lo, hi = w2 + rr + m, self.pitch_mm / 2 - m
            return np.array([min(max(p[0], lo), hi), 0.0])
        return p

    def outline(self, front, wall, sigma_x, sigma_y, surfaces=()):
        """A→B front, B→C slot wall (fixed/roller) [, C→C' corner cavity (Free, remodeling)],
        C→D implant surface (roller), D→E side (σx), E→F top (σy), F→A symmetry; CCW."""
        front = np.asarray(front, dtype=float)
        w2, p2, top = self.width_mm / 2, self.pitch_mm / 2, self.block_height_mm
        a, b = front[0], front[-1]
        wall_bc = wall_condition(wall)
        if self.corner == "none":
            c0 = c1 = np.array([w2, 0.0])
            cavity = ()
        else:
            cav = np.asarray(surfaces[0] if surfaces else self.initial_surfaces(0.0)[0], float)
            c0, c1 = cav[0], cav[-1]
            cavity = tuple(CellSegment("CV", "front", cv, Free()) for cv in element_curves(cav))
        d, e, f = np.array([p2, 0.0]), np.array([p2, top]), np.array([0.0, top])
        return (tuple(CellSegment("AB", "front", cv, Free()) for cv in element_curves(front))
                + (CellSegment("BC", "wall", Line(b, c0), wall_bc),) + cavity
                + (CellSegment("CD", "implant", Line(c1, d), Roller()),
                   CellSegment("DE", "side", Line(d, e), NormalStress(sigma_x)),
                   CellSegment("EF", "top", Line(e, f), NormalStress(sigma_y)),
                   CellSegment("FA", "symmetry", Line(f, a), Roller())))

    def s_max(self, h, pressure, f):
        h = np.asarray(h, dtype=float)
        engaged = np.clip(h / self.width_mm, 0.0, 1.0)
        plug = (self.width_mm / self.pitch_mm) * self.plug_shear_MPa * engaged
        return np.asarray(f, dtype=float) * np.asarray(pressure, dtype=float) + plug
