"""The half cell of a rectangular groove: a flat root at depth D, a vertical wall, flat crests.

Cell coordinates (mm): x along the implant from the groove's mid line, y into the bone, crest
tops on y = 0. The front runs at depth h from A = (0, −h) to B = (w/2, −h) on the wall
x = w/2; outline A→B front, B→C wall up to the crest edge C = (w/2, 0), C→F crest (roller) to
the cell side x = p/2, F→D side (σx), D→E top (σy), E→A symmetry (roller).

S_max: the bone plug in the groove (the fraction w/p of the interface) shears at τ_p, in
proportion to its depth h/D; the crests carry Coulomb friction: S_max = (w/p)·τ_p·h/D + f·P.

>>> round(float(GrooveModel().s_max(0.1, 5.0, 0.3)), 3)
11.5
"""

from __future__ import annotations

from typing import ClassVar

import attrs
import numpy as np

from hipstab.plugin import (CellSegment, Line, LocalModelBase, NormalStress, Roller, front_segments, param,
                            scaled_plans, wall_condition)

PLANS = (  # fractions of D → element counts per named segment
    (0.04, 0.50, (("AB", 4), ("BC", 2), ("CF", 3), ("FD", 6), ("DE", 3), ("EA", 6))),
    (0.50, 0.96, (("AB", 4), ("BC", 4), ("CF", 3), ("FD", 6), ("DE", 3), ("EA", 8))),
)


@attrs.frozen
class GrooveModel(LocalModelBase):
    """A rectangular groove: depth D, width w, pitch p."""

    name: ClassVar[str] = "groove"
    version: ClassVar[str] = "1"
    sign_symmetric: ClassVar[bool] = True      # normal stresses on side and top, linear supports

    depth_mm: float = param(0.2, "mm", "groove depth D", ge=0.05, le=1.0)
    width_mm: float = param(0.3, "mm", "groove width w", ge=0.1, le=1.0)
    pitch_mm: float = param(0.6, "mm", "groove to groove distance p (> w)", ge=0.15, le=2.0)
    block_height_mm: float = param(0.5, "mm", "bone block height above the crests", ge=0.2, le=3.0)
    plug_shear_MPa: float = param(40.0, "MPa", "shear strength τ_p of the bone plug", ge=1.0, le=200.0)

    @pitch_mm.validator
    def _wider_than_the_groove(self, attribute, value):
        if not value > self.width_mm:
            raise ValueError(f"pitch_mm must exceed width_mm ({self.width_mm}), got {value}")

    @property
    def h_min(self) -> float:
        return PLANS[0][0] * self.depth_mm

    @property
    def h_max(self) -> float:
        return PLANS[-1][1] * self.depth_mm

    @property
    def wall_depth(self) -> float:
        return self.depth_mm

    def mesh_plans(self, plan="default"):
        return scaled_plans(PLANS, self.depth_mm, plan)

    def wall_point(self, h: float) -> np.ndarray:
        return np.array([self.width_mm / 2, -min(max(h, 0.0), self.depth_mm)])

    def slide_to_wall(self, point) -> np.ndarray:
        return self.wall_point(-float(np.asarray(point, float)[1]))

    def clip_to_cell(self, points) -> np.ndarray:
        p = np.array(points, dtype=float, copy=True).reshape(-1, 2)
        inside = p[:, 1] < 0.0
        p[inside, 0] = np.clip(p[inside, 0], 0.0, self.width_mm / 2)
        p[:, 1] = np.maximum(p[:, 1], -self.depth_mm)
        return p

    def outline(self, front, wall, sigma_x, sigma_y, surfaces=()):
        b = front[-1]
        c, f = np.array([self.width_mm / 2, 0.0]), np.array([self.pitch_mm / 2, 0.0])
        d, e = np.array([self.pitch_mm / 2, self.block_height_mm]), np.array([0.0, self.block_height_mm])
        return front_segments(front) + (
            CellSegment("BC", "wall", Line(b, c), wall_condition(wall)),
            CellSegment("CF", "implant", Line(c, f), Roller()),
            CellSegment("FD", "side", Line(f, d), NormalStress(sigma_x)),
            CellSegment("DE", "top", Line(d, e), NormalStress(sigma_y)),
            CellSegment("EA", "symmetry", Line(e, front[0]), Roller()))

    def s_max(self, h, pressure, f):
        plug = self.width_mm / self.pitch_mm * self.plug_shear_MPa * np.asarray(h, float) / self.depth_mm
        return plug + np.asarray(f, float) * np.asarray(pressure, float)
