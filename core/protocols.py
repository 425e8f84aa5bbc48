"""What a plugin model must provide: the :class:`LocalInterfaceModel` protocol and the
attrs value types it exchanges with core (the global protocol lives beside the FEM code
in :mod:`hipstab.core.globalmodel.protocol`).

Local cell coordinates (mm): x along the implant surface, y normal to it, pointing into
the bone; y = 0 is the implant's tip line (thread tips, bead tops, slot mouth). The
bone's ingrowth h is the depth of its front below the tip line at the wall (point B).
"""

from __future__ import annotations

from typing import Any, ClassVar, Literal, Protocol, runtime_checkable

import attrs
import numpy as np

SegmentRole = Literal["front", "wall", "side", "top", "symmetry", "implant"]
WallCondition = Literal["roller", "fixed", "free"]


def _counts_valid(instance, attribute, value):
    if not value or any(n < 1 for _, n in value):
        raise ValueError(f"{attribute.name}: every segment needs >= 1 element, got {value}")


@attrs.frozen
class MeshPlan:
    """BEM element counts per named cell segment for one range of ingrowth h_b (mm).

    The plan applies for ``h_lo <= h_b < h_hi`` (the last range of a plugin includes h_hi).
    """

    h_lo: float = attrs.field(metadata={"unit": "mm"})
    h_hi: float = attrs.field(metadata={"unit": "mm"})
    counts: tuple[tuple[str, int], ...] = attrs.field(converter=tuple, validator=_counts_valid)

    @property
    def n_elements(self) -> int:
        return sum(n for _, n in self.counts)

    def count(self, segment: str) -> int:
        return dict(self.counts)[segment]

    def refined(self, factor: int = 2) -> MeshPlan:
        """The same plan with every element count multiplied by ``factor``."""
        return attrs.evolve(self, counts=tuple((s, n * factor) for s, n in self.counts))


MESH_PLANS = ("default", "fine")


def select_plans(plans: tuple[MeshPlan, ...], plan: str) -> tuple[MeshPlan, ...]:
    """A plugin's tabulated plans for ``plan`` = "default", or all twice as fine for "fine"."""
    if plan == "fine":
        return tuple(p.refined(2) for p in plans)
    if plan != "default":
        raise ValueError(f"unknown mesh plan {plan!r} (known: {', '.join(MESH_PLANS)})")
    return plans


def plan_for(plans: tuple[MeshPlan, ...], h_b: float) -> MeshPlan:
    """The plan of ``plans`` (sorted, contiguous) whose range holds ``h_b`` (clamped)."""
    for plan in plans:
        if h_b < plan.h_hi:
            return plan
    return plans[-1]


@attrs.frozen
class CellSegment:
    """One segment of a local cell outline: its name, role, curve and BEM condition."""

    name: str
    role: SegmentRole
    curve: Any
    bc: Any


@runtime_checkable
class LocalInterfaceModel(Protocol):
    """A local interface model (one thread, bead cavity, slot...) as a plugin provides it.

    Instances are frozen attrs objects whose fields are the model's parameters (mm, MPa,
    radians). Units: lengths mm, stresses MPa.
    """

    name: ClassVar[str]
    version: ClassVar[str]

    @property
    def h_min(self) -> float:
        """Ingrowth below which the site counts as resorbed (mm)."""

    @property
    def h_max(self) -> float:
        """Ingrowth above which the site counts as fully grown in (mm)."""

    @property
    def initial_ingrowths(self) -> tuple[float, float]:
        """The two database start values (h_min side, h_max side), mm."""

    def mesh_plans(self, plan: str = "default") -> tuple[MeshPlan, ...]:
        """Element counts per ingrowth range; ``plan`` is "default" or "fine"."""

    def initial_front(self, h: float, n: int) -> np.ndarray:
        """(n, 2) front points from A (symmetry line) to B (wall) at ingrowth ``h``."""

    def slide_to_wall(self, point: np.ndarray) -> np.ndarray:
        """Project a moved point B back onto the implant wall; returns (2,)."""

    def depth_at_wall(self, point: np.ndarray) -> float:
        """Ingrowth h (mm below the tip line) of a point on the wall."""

    def outline(self, front: np.ndarray, wall: WallCondition, sigma_x: float,
                sigma_y: float) -> tuple[CellSegment, ...]:
        """The closed, counter-clockwise cell outline starting with the front A→B."""

    def s_max(self, h, pressure, f) -> np.ndarray:
        """Interlock shear capacity (MPa) at ingrowth h (mm), rest pressure P (MPa), Coulomb f.

        Raises ValueError for an f the geometry cannot carry (e.g. f ≥ tan θ).
        """


def describe(model: Any) -> dict[str, Any]:
    """JSON-able description of a model instance: name, version, parameters."""
    return {"name": model.name, "version": model.version, "parameters": attrs.asdict(model)}
