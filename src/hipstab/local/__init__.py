"""Local remodeling simulation (docs/spec.md §3.2): a bone front growing into or out of one cell.

The public contract used by the database code: :class:`LocalSettings`,
:class:`LocalResult` and :func:`simulate`. The pieces live in small modules:
:mod:`.front` (arcs through node triples, re-seeding), :mod:`.cell` (outline → BEM mesh),
:mod:`.sampling` (stimulus at depth d_s), :mod:`.stepping` (movement-limited Δt),
:mod:`.loop` (the loop), :mod:`.plot` (front shapes).

>>> from hipstab.registry import get_registry
>>> screw = get_registry().local_model("screw")()
>>> res = simulate(screw, 0.0, -20.0, 0.2, settings=LocalSettings(max_steps=3))
>>> res.status, res.steps, bool(res.h_b[-1] > 0.2)
('step_limit', 3, True)
"""

from __future__ import annotations

import math

import attrs
import numpy as np
from attrs import validators as v

from hipstab.config.materials import BONE, Material
from hipstab.config.local_defaults import SAMPLING_DEPTH_MM
from hipstab.science.remodeling import RemodelingLaw

__all__ = ["LocalSettings", "LocalResult", "simulate", "STATUSES", "WALLS", "wall_condition", "supported_walls"]

STATUSES = ("equilibrium", "full", "resorbed", "step_limit", "time_limit", "unmeshable")
WALLS = ("roller", "fixed", "free")
"""Bone on the implant wall: frictionless contact (normal displacement 0, zero shear),
bonded (zero displacement), or traction-free (the dissertation's "free surface", Fig. 8b)."""


def supported_walls(model) -> tuple[str, ...]:
    """Wall conditions a model's cell can take: its optional member ``walls``, by default
    roller and fixed (a traction-free wall leaves a screw or bead cell, held only by its
    wall and symmetry line, free to move as a rigid body)."""
    from hipstab.protocols import local_member

    return tuple(local_member(model, "walls"))


def wall_condition(wall: str):
    """The BEM boundary condition of a wall condition name (``WALLS``)."""
    from hipstab.local.model import wall_condition as condition

    return condition(wall)


def _positive(instance, attribute, value):
    if not value > 0:
        raise ValueError(f"{attribute.name} must be > 0, got {value!r}")


@attrs.frozen
class LocalSettings:
    """Numerical settings of a local simulation (the physics is in ``law`` and ``material``)."""

    law: RemodelingLaw = attrs.field(default=RemodelingLaw(), metadata={"doc": "rate law, eqs. 5-6"})
    material: Material = attrs.field(default=BONE, metadata={"doc": "bone (isotropic elastic)"})
    plan: str = attrs.field(default="default", validator=v.in_(("default", "fine")),
                            metadata={"doc": "mesh plan: the tables' meshes or twice as fine"})
    sampling_depth_mm: float = attrs.field(default=SAMPLING_DEPTH_MM, validator=_positive, metadata={
        "unit": "mm", "doc": "depth d_s inside the bone at which front nodes sample S"})
    max_step_mm: float = attrs.field(default=0.005, validator=_positive, metadata={
        "unit": "mm", "doc": "largest front-node move per step (shrinks on oscillation)"})
    max_steps: int = attrs.field(default=400, validator=v.ge(1), metadata={
        "unit": "1", "doc": "step limit"})
    tolerance_mm_per_time: float = attrs.field(default=1e-6, validator=_positive, metadata={
        "unit": "mm/time", "doc": "equilibrium when max |U| over the fronts falls below this"})
    stimulus: str = attrs.field(default="volumetric", validator=v.instance_of(str), metadata={
        "unit": "", "doc": "registered stimulus function S(Δε, Δσ) (the case's [remodeling] stimulus)"})


@attrs.frozen(eq=False)
class LocalResult:
    """Trajectory and final state of one local simulation.

    ``t``, ``h_b``, ``h_m`` have one entry per accepted step including t = 0; ``fronts``
    holds the front nodes (A→B) after every step; ``stimulus`` is S at the nodes of the
    final front; ``surfaces`` the extra remodeling surfaces (slot corner cavity) per step.
    """

    t: np.ndarray
    h_b: np.ndarray
    h_m: np.ndarray
    status: str
    steps: int
    fronts: tuple[np.ndarray, ...]
    stimulus: np.ndarray
    surfaces: tuple[tuple[np.ndarray, ...], ...] = ()

    @property
    def final_front(self) -> np.ndarray:
        return self.fronts[-1]


def simulate(model, sigma_x: float, sigma_y: float, h0: float, wall: str = "roller",
             settings: LocalSettings = LocalSettings(), *, micromotion_mm: float = 0.0,
             t_end: float = math.inf) -> LocalResult:
    """Remodel the cell of ``model`` from initial ingrowth ``h0`` (mm) under σx, σy (MPa).

    Parameters
    ----------
    model : LocalInterfaceModel
        A local plugin's model instance (``screw``, ``bead``, ``slot``...).
    sigma_x, sigma_y : float
        Stress amplitudes on the cell side (parallel to the implant) and top (normal to
        it), MPa, compression negative.
    h0 : float
        Initial ingrowth at B, within [model.h_min, model.h_max], mm.
    wall : {"roller", "fixed", "free"}
        Bone on the implant wall: frictionless contact, bonded, or traction-free.
    micromotion_mm : float
        Interface micromotion M; deposition is scaled by max(0, 1 − M/Mc) (eq. 6).
    t_end : float
        Stop exactly at this remodeling time (status ``time_limit``).

    Returns
    -------
    LocalResult
        Status ``equilibrium`` | ``full`` | ``resorbed`` | ``step_limit`` | ``time_limit`` |
        ``unmeshable`` (the moved front folded onto itself or across the cell — seen where a
        resorbing front wraps round a bead — so the cell of the last step cannot be meshed;
        the trajectory ends at that step, its stimulus is the one before it).

    Raises
    ------
    ValueError
        For an ``h0`` outside the model's range, an unknown wall condition or t_end < 0.
    """
    from hipstab.local.simulation import run

    wall_condition(wall)        # ValueError for an unknown name
    if wall not in supported_walls(model):
        raise ValueError(f"{model.name} takes wall {' | '.join(supported_walls(model))}, got {wall!r}: "
                         "a traction-free wall leaves its cell without support")
    if not (model.h_min <= h0 <= model.h_max):
        raise ValueError(f"h0 = {h0} mm outside [{model.h_min}, {model.h_max}] mm of {model.name}")
    if not t_end >= 0:
        raise ValueError(f"t_end must be >= 0, got {t_end}")
    return LocalResult(**run(model, float(sigma_x), float(sigma_y), float(h0), wall, settings,
                             float(micromotion_mm), float(t_end)))
