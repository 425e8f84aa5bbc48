"""The loop's state between iterations, the record of one iteration, and its read-only form."""

from __future__ import annotations

import dataclasses
import types
from typing import Any

import attrs
import numpy as np

STATUSES = ("running", "equilibrium", "failure", "distortion", "max_iterations", "unmeshable")
"""Iteration and run statuses; a row's code in the history is the index (append only)."""


@attrs.frozen(eq=False)
class LoopState:
    """What the next iteration starts from (all arrays per interface site).

    ``h`` ingrowth (mm), ``f_eff`` friction for the next analysis, ``detached`` sites whose
    bone resorbed away from the stem, ``gap`` their open gap (mm), ``dt_scale`` ∈ (0, 1]
    the factor on the movement limits (reduced where the process oscillates), ``last_dh``
    the previous increments (to detect oscillation), ``remesh_quality`` see below.
    """

    iteration: int
    time: float
    h: np.ndarray
    f_eff: np.ndarray
    detached: np.ndarray
    gap: np.ndarray
    dt_scale: float
    last_dh: np.ndarray
    dt: float
    remesh_quality: float = 1.0
    """Remeshing runs: the worst scaled Jacobian the last remesh attempt gave (1 before
    any): a quality-triggered remesh is tried again only once the mesh is worse than that."""
    warm: Any = None
    """3-D runs: the last analysis' contact forces
    (:class:`~hipstab.globalmodel.analysis3d.WarmStart`), where the next analysis'
    Newtons start; None: from scratch (2-D, the first iteration)."""


@attrs.frozen(eq=False)
class IterationRecord:
    """Everything one iteration produced (history row, observer payload)."""

    iteration: int
    time: float
    dt: float
    status: str
    reason: str
    state: LoopState
    sites: dict[str, np.ndarray]
    surfaces: dict[str, dict[str, np.ndarray]]
    mesh_nodes: np.ndarray
    scalars: dict[str, float]
    result: Any = attrs.field(default=None, repr=False)
    geometry: Any = attrs.field(default=None, repr=False)

    def read_only(self) -> IterationRecord:
        """The record as observers get it: a write to any of its arrays or tables raises.

        Arrays become read-only views (the loop keeps its own), tables become read-only
        mappings, the state a read-only copy; the numpy arrays inside ``result`` and
        ``geometry`` are made read-only in place (the loop never writes them after the
        iteration, and the next geometry is a new object).
        """
        freeze_arrays(self.result)
        freeze_arrays(self.geometry)
        state = attrs.evolve(self.state, **{f.name: read_only(getattr(self.state, f.name))
                                            for f in attrs.fields(LoopState)
                                            if isinstance(getattr(self.state, f.name), np.ndarray)})
        return attrs.evolve(self, state=state, sites=read_only(self.sites),
                            surfaces=read_only(self.surfaces), mesh_nodes=read_only(self.mesh_nodes),
                            scalars=read_only(self.scalars))


def read_only(value: Any) -> Any:
    """Arrays → read-only views, dicts → read-only mappings of read-only values."""
    if isinstance(value, np.ndarray):
        view = value.view()
        view.flags.writeable = False
        return view
    if isinstance(value, dict):
        return types.MappingProxyType({k: read_only(v) for k, v in value.items()})
    return value


def freeze_arrays(obj: Any, _seen: set | None = None) -> None:
    """Make every numpy array reachable through attrs/dataclass fields, dicts, lists and
    tuples of ``obj`` read-only (in place)."""
    seen = set() if _seen is None else _seen
    if obj is None or id(obj) in seen or isinstance(obj, (str, bytes, int, float, bool)):
        return
    seen.add(id(obj))
    if isinstance(obj, np.ndarray):
        if obj.dtype != object:
            obj.flags.writeable = False
        return
    if attrs.has(type(obj)):
        children = [getattr(obj, f.name, None) for f in attrs.fields(type(obj))]
    elif dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        children = [getattr(obj, f.name, None) for f in dataclasses.fields(obj)]
    elif isinstance(obj, dict):
        children = list(obj.values())
    elif isinstance(obj, (list, tuple)):
        children = list(obj)
    else:
        return
    for child in children:
        freeze_arrays(child, seen)
