"""The screw-thread half cell (dissertation §3.4, §4.2a; docs/spec.md §3.3).

Cell coordinates (mm): x along the implant axis, y into the bone, tip line y = 0. The
thread valley is at (0, -H), the flank runs to the tip (H·tanθ, 0); the bone fills the
block 0 ≤ y ≤ block height and the V between flank and symmetry line x = 0 down to the
front at depth h. Outline A→B front (free), B→C flank (roller or fixed), C→D cell side
(σx), D→E top (σy), E→A symmetry (roller).

S_max (eq. 7). A bone tooth of depth h wedged in the V carries shear S by sliding out
along the flank: resolving the flank reaction (normal N, friction f·N) against the
interface pre-stress P plus the elastic wedging stress k·h of the ingrown tooth gives
S_max = (P + k·h)(cosθ + f·sinθ)/(sinθ − f·cosθ), finite only for f < tanθ.

>>> m = ScrewModel()
>>> [p.n_elements for p in m.mesh_plans()]
[20, 25, 26]
"""

from __future__ import annotations

import math
from typing import ClassVar

import attrs
import numpy as np

from hipstab.plugin import (CellSegment, Line, LocalModelBase, MeshPlan, NormalStress, Roller, front_segments, param,
                            scaled_plans, wall_condition, wedge_s_max)

TABLE_2 = (  # dissertation Table 2 (H = 0.5 mm: 0.02–0.15–0.35–0.48 mm) in fractions of H
    (0.04, 0.30, (("AB", 4), ("BC", 2), ("CD", 6), ("DE", 2), ("EA", 6))),
    (0.30, 0.70, (("AB", 3), ("BC", 6), ("CD", 6), ("DE", 2), ("EA", 8))),
    (0.70, 0.96, (("AB", 1), ("BC", 8), ("CD", 6), ("DE", 2), ("EA", 9))),
)
H_MIN_FRACTION, H_MAX_FRACTION = TABLE_2[0][0], TABLE_2[-1][1]
"""h_min = 0.04·H (resorbed), h_max = 0.96·H (full): 0.02 and 0.48 mm for H = 0.5 mm."""


@attrs.frozen
class ScrewModel(LocalModelBase):
    """One screw thread (tooth height H, half angle θ) with the bone block above it.

    h_min, h_max and the mesh ranges scale with H, so every parameter value in its range
    gives a valid cell.
    """

    name: ClassVar[str] = "screw"
    version: ClassVar[str] = "1"
    sign_symmetric: ClassVar[bool] = True

    tooth_height_mm: float = param(0.5, "mm", "tooth height H", ge=0.05, le=2.0)
    half_angle_deg: float = param(30.0, "deg", "tooth half angle θ (2θ = tooth angle)", ge=10.0, le=60.0)
    block_height_mm: float = param(1.0, "mm", "bone block height above the tip line", ge=0.1, le=5.0)
    k_MPa_per_mm: float = param(600.0, "MPa/mm", "interlock stiffness k of eq. 7", ge=0.0, le=5000.0)

    @property
    def h_min(self) -> float:
        """Resorbed below 0.04·H (mm)."""
        return H_MIN_FRACTION * self.tooth_height_mm

    @property
    def h_max(self) -> float:
        """Fully grown in above 0.96·H (mm)."""
        return H_MAX_FRACTION * self.tooth_height_mm

    @property
    def wall_depth(self) -> float:
        """The flank runs down to the valley at depth H (mm)."""
        return self.tooth_height_mm

    @property
    def max_coulomb_f(self) -> float:
        """tan θ: eq. 7 has no finite interlock for f ≥ tan θ."""
        return math.tan(self.theta)

    @property
    def theta(self) -> float:
        return math.radians(self.half_angle_deg)

    @property
    def half_pitch(self) -> float:
        """Half the thread pitch, H·tanθ (mm)."""
        return self.tooth_height_mm * math.tan(self.theta)

    def mesh_plans(self, plan: str = "default") -> tuple[MeshPlan, ...]:
        return scaled_plans(TABLE_2, self.tooth_height_mm, plan)

    def wall_point(self, h: float) -> np.ndarray:
        """The flank point at depth h below the tip line."""
        H = self.tooth_height_mm
        return np.array([(H - h) * math.tan(self.theta), -h])

    def slide_to_wall(self, point: np.ndarray) -> np.ndarray:
        H = self.tooth_height_mm
        p0, p1 = np.array([0.0, -H]), np.array([self.half_pitch, 0.0])
        d = p1 - p0
        t = np.clip(np.dot(np.asarray(point) - p0, d) / np.dot(d, d), 0.0, 1.0)
        return p0 + t * d

    def clip_to_cell(self, points) -> np.ndarray:
        """Points moved back into the bone V (x ≥ 0, above the flank), mm."""
        p = np.array(points, dtype=float, copy=True).reshape(-1, 2)
        p[:, 0] = np.maximum(p[:, 0], 0.0)
        H, t = self.tooth_height_mm, math.tan(self.theta)
        below = p[:, 1] < -H + p[:, 0] / t
        for k in np.nonzero(below)[0]:
            p[k] = self.slide_to_wall(p[k])
        return p

    def outline(self, front, wall, sigma_x, sigma_y, surfaces=()):
        """A→B front (one Free segment per element), B→C flank, C→D side (σx), D→E top (σy),
        E→A symmetry; counter-clockwise with the bone on the left."""
        front = np.asarray(front, dtype=float)
        a, b = front[0], front[-1]
        c = np.array([self.half_pitch, 0.0])
        d = np.array([self.half_pitch, self.block_height_mm])
        e = np.array([0.0, self.block_height_mm])
        return front_segments(front) + (
            CellSegment("BC", "wall", Line(b, c), wall_condition(wall)),
            CellSegment("CD", "side", Line(c, d), NormalStress(sigma_x)),
            CellSegment("DE", "top", Line(d, e), NormalStress(sigma_y)),
            CellSegment("EA", "symmetry", Line(e, a), Roller()))

    def s_max(self, h, pressure, f):
        return wedge_s_max(h, pressure, f, self.theta, self.k_MPa_per_mm)
