"""The cavity between two sintered beads (dissertation §4.2b; docs/spec.md §3.4).

Cell coordinates (mm): x along the implant surface with x = 0 the cavity's mid line, y
into the bone, bead tops on y = 0. The bead of radius r is centred at (d/2, -r); the
wall B→C is the bead's arc from the front up to its top C = (d/2, 0).

S_max. Eq. 7 holds for a straight flank of half-angle θ (measured from the normal to the
implant surface). On the bead the flank's angle changes with depth: at the front depth h
the arc point is (d/2 - a, -h) with a = sqrt(r² - (r - h)²) and its tangent is
(r - h, a), so the flank makes the angle θ_eff with the y axis, tan θ_eff = (r - h)/a,
and eq. 7 is used with θ = θ_eff(h). Near the top (h → 0) the flank lies flat (θ_eff → 90°, S_max → f(P + k h):
friction only); toward the equator (h → r) it stands upright (θ_eff → 0) and the wedge
locks once tan θ_eff ≤ f: the interlock is then limited only by the bone's shear
strength, S_max = ∞ here and τ_cap after core's cap.

>>> m = BeadModel()
>>> [p.n_elements for p in m.mesh_plans()]
[20, 21, 23]
"""

from __future__ import annotations

import math
from typing import ClassVar

import attrs
import numpy as np

from hipstab.plugin import (Arc, CellSegment, Line, LocalModelBase, MeshPlan, NormalStress, Roller, front_segments,
                            param, scaled_plans, wall_condition, wedge_s_max)

TABLE_3 = (  # dissertation Table 3 (r = 0.25 mm: 0.005–0.02–0.1–0.25 mm) in fractions of r
    (0.02, 0.08, (("AB", 4), ("BC", 2), ("CD", 6), ("DE", 2), ("EA", 6))),
    (0.08, 0.40, (("AB", 3), ("BC", 4), ("CD", 6), ("DE", 2), ("EA", 6))),
    (0.40, 1.00, (("AB", 2), ("BC", 6), ("CD", 6), ("DE", 2), ("EA", 7))),
)


@attrs.frozen
class BeadModel(LocalModelBase):
    """Half cavity between beads of radius r at centre distance d, bone block above.

    h_min = 0.02·r, h_max = r and the mesh ranges scale with r.
    """

    name: ClassVar[str] = "bead"
    version: ClassVar[str] = "1"
    sign_symmetric: ClassVar[bool] = True

    bead_radius_mm: float = param(0.25, "mm", "bead (or wire) radius r", ge=0.05, le=1.0)
    center_distance_mm: float = param(0.6, "mm", "centre distance d of neighbouring beads (> 2r)",
                                      ge=0.15, le=3.0)
    block_height_mm: float = param(0.5, "mm", "bone block height above the bead tops", ge=0.1, le=5.0)
    k_MPa_per_mm: float = param(600.0, "MPa/mm", "interlock stiffness k of eq. 7", ge=0.0, le=5000.0)

    @center_distance_mm.validator
    def _gap(self, attribute, value):
        if not value > 2 * self.bead_radius_mm:
            raise ValueError(f"center_distance_mm ({value}) must exceed the bead diameter")

    @property
    def h_min(self) -> float:
        """Resorbed below 0.02·r (mm)."""
        return TABLE_3[0][0] * self.bead_radius_mm

    @property
    def h_max(self) -> float:
        """Fully grown in at the bead equator, h = r (mm)."""
        return TABLE_3[-1][1] * self.bead_radius_mm

    def mesh_plans(self, plan: str = "default") -> tuple[MeshPlan, ...]:
        return scaled_plans(TABLE_3, self.bead_radius_mm, plan)

    def flank_angle(self, h):
        """θ_eff (radians) of the arc's tangent against the implant normal at depth h."""
        r = self.bead_radius_mm
        h = np.clip(np.asarray(h, dtype=float), 0.0, r)
        a = np.sqrt(np.maximum(r * r - (r - h) ** 2, 0.0))
        return np.arctan2(r - h, a)

    def wall_point(self, h: float) -> np.ndarray:
        r, d = self.bead_radius_mm, self.center_distance_mm
        h = min(max(h, 0.0), r)
        return np.array([d / 2 - math.sqrt(max(r * r - (r - h) ** 2, 0.0)), -h])

    def slide_to_wall(self, point: np.ndarray) -> np.ndarray:
        r, d = self.bead_radius_mm, self.center_distance_mm
        c = np.array([d / 2, -r])
        v = np.asarray(point, dtype=float) - c
        ang = np.clip(math.atan2(v[1], v[0]), math.pi / 2, math.pi)  # top .. equator
        return c + r * np.array([math.cos(ang), math.sin(ang)])

    def clip_to_cell(self, points) -> np.ndarray:
        """Points moved back into the bone (x ≥ 0, outside the bead), mm."""
        p = np.array(points, dtype=float, copy=True).reshape(-1, 2)
        p[:, 0] = np.maximum(p[:, 0], 0.0)
        r, d = self.bead_radius_mm, self.center_distance_mm
        c = np.array([d / 2, -r])
        v = p - c
        dist = np.linalg.norm(v, axis=1)
        inside = dist < r
        p[inside] = c + v[inside] * (r / dist[inside])[:, None]
        return p

    def outline(self, front, wall, sigma_x, sigma_y, surfaces=()):
        """A→B front (Free, one segment per element), B→C bead arc up to the top C = (d/2, 0),
        C→D cell side (σx), D→E top (σy), E→A symmetry; counter-clockwise."""
        front = np.asarray(front, dtype=float)
        r, d, top = self.bead_radius_mm, self.center_distance_mm, self.block_height_mm
        a, b = front[0], front[-1]
        centre = (d / 2, -r)
        phi_b = math.atan2(b[1] - centre[1], b[0] - centre[0])
        c, dd, e = np.array([d / 2, 0.0]), np.array([d / 2, top]), np.array([0.0, top])
        return front_segments(front) + (
            CellSegment("BC", "wall", Arc(centre, r, phi_b, math.pi / 2), wall_condition(wall)),
            CellSegment("CD", "side", Line(c, dd), NormalStress(sigma_x)),
            CellSegment("DE", "top", Line(dd, e), NormalStress(sigma_y)),
            CellSegment("EA", "symmetry", Line(e, a), Roller()))

    def s_max(self, h, pressure, f):
        theta = self.flank_angle(h)
        f = np.broadcast_to(np.asarray(f, dtype=float), np.shape(theta))
        locked = np.tan(theta) <= f
        safe = np.where(locked, math.pi / 2, theta)
        finite = wedge_s_max(h, pressure, f, safe, self.k_MPa_per_mm)
        return np.where(locked, np.inf, finite)
