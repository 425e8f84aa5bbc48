"""The half cell of a trapezoidal thread: a groove with a flat root, flanks and flat crests.

Cell coordinates (mm): x along the implant axis from the groove's mid line, y into the
bone, crest tops on y = 0. The root is the flat (0, -H)–(w_r/2, -H), the flank rises at
the angle θ from the implant normal to the crest edge C = (w_r/2 + H·tanθ, 0), the crest
runs to the cell side at x = p/2 = w_r/2 + H·tanθ + w_c/2. The bone front lies at depth h
below the crests, from A on the mid line to B on the flank. Outline: A→B front, B→C flank
(the wall), C→C' crest (roller), C'→D side (σx), D→E top (σy), E→A symmetry (roller).
h_min = 0.04·H, h_max = 0.96·H, and the mesh ranges scale with H.

S_max. Over the groove mouth (the fraction φ = w_g / p of the interface, w_g = w_r + 2H·tanθ)
the ingrown bone is a wedge against the flank, eq. 7 with θ: (P + k·h)(cosθ + f·sinθ) /
(sinθ − f·cosθ); the crests carry Coulomb friction f·P. Per unit interface length
S_max = φ·(P + k·h)(cosθ + f·sinθ)/(sinθ − f·cosθ) + (1 − φ)·f·P, finite for f < tanθ.

>>> round(float(TrapezoidModel().s_max(0.2, 5.0, 0.3)), 2)
299.54
"""

from __future__ import annotations

import math
from typing import ClassVar

import attrs
import numpy as np

from hipstab.plugin import (CellSegment, Line, LocalModelBase, NormalStress, Roller, front_segments, param,
                            scaled_plans, wall_condition, wedge_s_max)

PLANS = (  # fractions of H → element counts per named segment
    (0.04, 0.50, (("AB", 4), ("BC", 3), ("CF", 2), ("FD", 6), ("DE", 3), ("EA", 6))),
    (0.50, 0.96, (("AB", 3), ("BC", 6), ("CF", 2), ("FD", 6), ("DE", 3), ("EA", 8))),
)


@attrs.frozen
class TrapezoidModel(LocalModelBase):
    """A trapezoidal thread: tooth height H, flank angle θ, root and crest widths."""

    name: ClassVar[str] = "trapezoid"
    version: ClassVar[str] = "1"
    sign_symmetric: ClassVar[bool] = True      # normal stresses on side and top, linear supports

    tooth_height_mm: float = param(0.4, "mm", "tooth height H", ge=0.1, le=1.0)
    flank_angle_deg: float = param(35.0, "deg", "flank angle θ from the implant normal", ge=20.0, le=60.0)
    root_width_mm: float = param(0.2, "mm", "width w_r of the flat groove root", ge=0.05, le=0.5)
    crest_width_mm: float = param(0.2, "mm", "width w_c of the flat crest", ge=0.05, le=0.5)
    block_height_mm: float = param(1.0, "mm", "bone block height above the crests", ge=0.2, le=3.0)
    k_MPa_per_mm: float = param(600.0, "MPa/mm", "interlock stiffness k of eq. 7", ge=0.0, le=5000.0)

    @property
    def theta(self) -> float:
        return math.radians(self.flank_angle_deg)

    @property
    def h_min(self) -> float:
        return PLANS[0][0] * self.tooth_height_mm

    @property
    def h_max(self) -> float:
        return PLANS[-1][1] * self.tooth_height_mm

    @property
    def wall_depth(self) -> float:
        return self.tooth_height_mm

    @property
    def max_coulomb_f(self) -> float:
        return math.tan(self.theta)

    @property
    def crest_edge_x(self) -> float:
        """x of the crest edge C (mm)."""
        return self.root_width_mm / 2 + self.tooth_height_mm * math.tan(self.theta)

    @property
    def half_pitch(self) -> float:
        return self.crest_edge_x + self.crest_width_mm / 2

    def mesh_plans(self, plan="default"):
        return scaled_plans(PLANS, self.tooth_height_mm, plan)

    def wall_point(self, h: float) -> np.ndarray:
        H = self.tooth_height_mm
        h = min(max(h, 0.0), H)
        return np.array([self.root_width_mm / 2 + (H - h) * math.tan(self.theta), -h])

    def slide_to_wall(self, point) -> np.ndarray:
        p0, p1 = self.wall_point(self.tooth_height_mm), self.wall_point(0.0)
        d = p1 - p0
        t = np.clip(np.dot(np.asarray(point, float) - p0, d) / np.dot(d, d), 0.0, 1.0)
        return p0 + t * d

    def clip_to_cell(self, points) -> np.ndarray:
        p = np.array(points, dtype=float, copy=True).reshape(-1, 2)
        p[:, 0] = np.maximum(p[:, 0], 0.0)
        p[:, 1] = np.maximum(p[:, 1], -self.tooth_height_mm)
        H, t = self.tooth_height_mm, math.tan(self.theta)
        beyond = (p[:, 1] < 0.0) & (p[:, 0] > self.root_width_mm / 2 + (H + p[:, 1]) * t)
        for k in np.nonzero(beyond)[0]:
            p[k] = self.slide_to_wall(p[k])
        return p

    def outline(self, front, wall, sigma_x, sigma_y, surfaces=()):
        a, b = front[0], front[-1]
        c, f = np.array([self.crest_edge_x, 0.0]), np.array([self.half_pitch, 0.0])
        d, e = np.array([self.half_pitch, self.block_height_mm]), np.array([0.0, self.block_height_mm])
        return front_segments(front) + (
            CellSegment("BC", "wall", Line(b, c), wall_condition(wall)),
            CellSegment("CF", "implant", Line(c, f), Roller()),
            CellSegment("FD", "side", Line(f, d), NormalStress(sigma_x)),
            CellSegment("DE", "top", Line(d, e), NormalStress(sigma_y)),
            CellSegment("EA", "symmetry", Line(e, a), Roller()))

    def s_max(self, h, pressure, f):
        phi = 2 * self.crest_edge_x / (2 * self.half_pitch)
        wedge = wedge_s_max(h, pressure, f, self.theta, self.k_MPa_per_mm)
        return phi * wedge + (1 - phi) * np.asarray(f, float) * np.asarray(pressure, float)
