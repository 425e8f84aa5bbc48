"""What a plugin model must provide: the :class:`LocalInterfaceModel` protocol and the
attrs value types it exchanges with core (the global protocol lives beside the FEM code
in :mod:`hipstab.globalmodel.protocol`).

Local cell coordinates (mm): x along the implant surface, y normal to it, pointing into
the bone; y = 0 is the implant's tip line (thread tips, bead tops, slot mouth). The
bone's ingrowth h is the depth of its front below the tip line at the wall (point B).
"""

from __future__ import annotations

import math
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

    Instances are frozen attrs objects whose fields are the model's parameters (declared
    with :func:`hipstab.config.params.param`: unit, doc, range). Lengths mm, stresses MPa.
    These members are required; the optional ones, with the default core uses when a model
    does not define them, are listed in :data:`OPTIONAL_LOCAL_MEMBERS` (read them through
    :func:`local_member`). :class:`hipstab.local.model.LocalModelBase` implements the
    shared parts and every optional member.

    The front. ``outline`` returns the front A→B first, as **one** ``CellSegment`` named
    ``"AB"``, role ``"front"``, condition ``Free()`` **per quadratic element** of the front
    nodes it was given: ``hipstab.local.front.element_curves(front)``
    (:func:`hipstab.local.model.front_segments`). The BEM then puts its nodes exactly
    on the points core moves; a front drawn as one ``Line(A, B)`` is solved on a straight
    three-node front whatever the points, and remodels wrongly. The number of front
    elements is the mesh plan's count for ``"AB"``; every other segment takes its element
    count from the plan by its name. Extra remodeling surfaces (``initial_surfaces``) are
    drawn the same way, each under its own name with a plan count.
    """

    name: ClassVar[str]
    version: ClassVar[str]

    @property
    def h_min(self) -> float:
        """Ingrowth below which the site counts as resorbed (mm), from the geometry."""

    @property
    def h_max(self) -> float:
        """Ingrowth above which the site counts as fully grown in (mm), from the geometry."""

    @property
    def initial_ingrowths(self) -> tuple[float, float]:
        """The two database start values (h_min side, h_max side), mm."""

    def mesh_plans(self, plan: str = "default") -> tuple[MeshPlan, ...]:
        """Element counts per ingrowth range covering [h_min, h_max]; ``plan`` is "default"
        or "fine" (every count doubled, :func:`select_plans`)."""

    def initial_front(self, h: float, n: int) -> np.ndarray:
        """(n, 2) front points from A (on x = 0) to B (on the wall) at ingrowth ``h``, inside
        the cell."""

    def slide_to_wall(self, point: np.ndarray) -> np.ndarray:
        """Project a moved point B back onto the implant wall; returns (2,)."""

    def depth_at_wall(self, point: np.ndarray) -> float:
        """Ingrowth h (mm below the tip line) of a point on the wall."""

    def outline(self, front: np.ndarray, wall: WallCondition, sigma_x: float,
                sigma_y: float, surfaces: tuple[np.ndarray, ...] = ()) -> tuple[CellSegment, ...]:
        """The closed, counter-clockwise cell outline starting with the front A→B (see the
        class docstring); σx (MPa) as ``NormalStress`` on the ``"side"`` segment, σy on the
        ``"top"``; ``surfaces`` the current extra remodeling surfaces (a model without any
        may leave the argument out)."""

    def s_max(self, h, pressure, f) -> np.ndarray:
        """Interlock shear capacity (MPa) at ingrowth h (mm), rest pressure P (MPa), Coulomb f;
        non-negative, non-decreasing in P and h.

        Raises ValueError for f ≥ :data:`max_coulomb_f <OPTIONAL_LOCAL_MEMBERS>`.
        """


LOCAL_MEMBERS = ("name", "version", "h_min", "h_max", "initial_ingrowths", "mesh_plans", "initial_front",
                 "slide_to_wall", "depth_at_wall", "outline", "s_max")
"""The required members of :class:`LocalInterfaceModel`, by name (what the registry and the kit
check a class for)."""


def _no_clip(points):
    return np.array(points, dtype=float, copy=True).reshape(-1, 2)


def _end_unchanged(surface, neighbour, point, main):
    return np.asarray(point, dtype=float)


OPTIONAL_LOCAL_MEMBERS: dict[str, tuple[str, Any]] = {
    "sign_symmetric": (
        "bool: the cell is linear in (σx, σy) (normal stresses on side and top, linear "
        "supports), so the trajectory at (−σx, −σy) equals the one at (σx, σy) bit for bit "
        "and a database build may copy it", False),
    "wall_point": (
        "wall_point(h) -> (2,): the implant wall point at depth h (mm); the shapes plot "
        "draws the wall with it (default: the positions B took)", None),
    "wall_depth": (
        "float, mm: depth of the implant wall below the tip line (the plotted wall runs "
        "from 0 to it); default h_max", None),
    "clip_to_cell": (
        "clip_to_cell(points) -> (k, 2): moved front nodes put back inside the bone; "
        "default: unchanged", _no_clip),
    "initial_surfaces": (
        "initial_surfaces(h) -> tuple of (2m + 1, 2) arrays: extra remodeling surfaces "
        "(e.g. a corner cavity), passed back to outline(surfaces=...); default none", ()),
    "place_surface_end": (
        "place_surface_end(surface, neighbour, point, main) -> (2,): an extra surface's moved "
        "end put back on its own stretch of the neighbouring segment ``neighbour`` (names as "
        "in ``outline``; ``main`` is the front); default: unchanged", _end_unchanged),
    "walls": (
        "tuple of the wall conditions the cell takes (of roller | fixed | free); default "
        "roller and fixed (a free wall leaves a screw or bead cell without support)",
        ("roller", "fixed")),
    "max_coulomb_f": (
        "float: s_max raises ValueError for a Coulomb f at or above this (a wedge of "
        "half-angle θ: tan θ); default inf (every f carried)", math.inf),
}
"""Optional members of a local model: name → (contract, default when the model lacks it).
``None`` as default means "computed by core" (see the contract)."""


def local_member(model: Any, name: str) -> Any:
    """The optional member ``name`` of ``model``, or its declared default.

    Every optional member core uses is declared in :data:`OPTIONAL_LOCAL_MEMBERS`; asking for
    another name is a programming error (KeyError).

    >>> class Bare: h_max = 0.3
    >>> local_member(Bare(), "sign_symmetric"), local_member(Bare(), "wall_depth")
    (False, 0.3)
    >>> local_member(Bare(), "initial_surfaces")(0.1)
    ()
    """
    doc, default = OPTIONAL_LOCAL_MEMBERS[name]
    value = getattr(model, name, None)
    if value is not None:
        return value
    if name == "wall_depth":
        return model.h_max
    if name == "initial_surfaces":
        return lambda h: ()
    return default


def describe(model: Any) -> dict[str, Any]:
    """JSON-able description of a model instance: name, version, parameters."""
    return {"name": model.name, "version": model.version, "parameters": attrs.asdict(model)}
