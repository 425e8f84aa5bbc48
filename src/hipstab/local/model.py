"""What local plugins share: a base class with the protocol's common members and helpers.

:class:`LocalModelBase` gives a plugin the members screw, bead and slot would otherwise
each write again: the straight initial front from A = (0, −h) to the wall point, the depth
at the wall, the initial ingrowths, every optional member of
:data:`hipstab.protocols.OPTIONAL_LOCAL_MEMBERS` with its default, and the two
building blocks of an outline, :func:`front_segments` (the front in the one form the
contract allows) and :func:`wall_condition`. :func:`scaled_plans` turns a table of mesh
plans given in fractions of a geometry length into plans that follow the parameters.

A subclass (a frozen attrs class) defines ``name``, ``version``, ``h_min``, ``h_max``,
``mesh_plans``, ``wall_point`` (which the base class's ``initial_front`` draws to; a subclass
that has neither its own ``initial_front`` nor ``wall_point`` is refused when it is defined),
``slide_to_wall``, ``outline`` and ``s_max``.

>>> [round(p.h_hi, 3) for p in scaled_plans(((0.04, 0.5, (("AB", 2),)), (0.5, 0.96, (("AB", 1),))), 0.3)]
[0.15, 0.288]
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np

from hipstab.engines.bem import Fixed, Free, Roller
from hipstab.local.front import element_curves
from hipstab.protocols import CellSegment, MeshPlan, local_member, select_plans

WALL_CONDITIONS = {"roller": Roller, "fixed": Fixed, "free": Free}
"""Bone on the implant wall: frictionless contact, bonded, or traction-free."""


def front_segments(front, name: str = "AB") -> tuple[CellSegment, ...]:
    """The front (2n + 1 nodes) as n Free segments named ``name``, one per quadratic element."""
    return tuple(CellSegment(name, "front", cv, Free()) for cv in element_curves(front))


def wall_condition(wall: str):
    """The BEM condition of the bone on the implant wall for ``wall`` (roller | fixed | free)."""
    try:
        return WALL_CONDITIONS[wall]()
    except KeyError:
        raise ValueError(f"wall must be one of {', '.join(WALL_CONDITIONS)}, got {wall!r}") from None


def scaled_plans(table, length: float, plan: str = "default") -> tuple[MeshPlan, ...]:
    """Mesh plans from a table of ``(lo, hi, counts)`` with ``lo``, ``hi`` fractions of
    ``length`` (mm), for ``plan`` = "default" | "fine"."""
    return select_plans(tuple(MeshPlan(lo * length, hi * length, counts) for lo, hi, counts in table),
                        plan)


class LocalModelBase:
    """Shared members of a local interface model (mix into a frozen attrs class)."""

    sign_symmetric: ClassVar[bool] = False
    max_coulomb_f: ClassVar[float] = math.inf

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        if cls.initial_front is LocalModelBase.initial_front and local_member(cls, "wall_point") is None:
            raise TypeError(f"{cls.__name__}: LocalModelBase's initial_front draws the front from "
                            "A = (0, -h) to wall_point(h); define wall_point(h) -> (2,) (the wall point "
                            "at depth h, mm) or an own initial_front")

    @property
    def initial_ingrowths(self) -> tuple[float, float]:
        """(h_min, h_max), mm."""
        return (self.h_min, self.h_max)

    @property
    def wall_depth(self) -> float:
        """Depth of the implant wall below the tip line (mm); default h_max."""
        return self.h_max

    def initial_front(self, h: float, n: int) -> np.ndarray:
        """``n`` points on the straight line from A = (0, −h) to the wall point at depth h."""
        a = np.array([0.0, -h])
        t = np.linspace(0.0, 1.0, n)[:, None]
        return a + t * (self.wall_point(h) - a)

    def depth_at_wall(self, point) -> float:
        """Ingrowth of a wall point: its depth −y below the tip line (mm)."""
        return float(-np.asarray(point)[1])

    def clip_to_cell(self, points) -> np.ndarray:
        """Moved front nodes put back inside the bone; the base class leaves them."""
        return np.array(points, dtype=float, copy=True).reshape(-1, 2)

    def initial_surfaces(self, h: float) -> tuple[np.ndarray, ...]:
        """Extra remodeling surfaces at ingrowth h: none."""
        return ()
