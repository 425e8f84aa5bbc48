"""Conformance checks that every local plugin passes (used by the plugins' own tests).

>>> from hipstab.plugins.screw.model import ScrewModel
>>> check_local_model(ScrewModel())
"""

from __future__ import annotations

import numpy as np

from hipstab.core.bem import Free, NormalStress, solve
from hipstab.core.local.cell import build_mesh, surface_runs
from hipstab.core.protocols import LocalInterfaceModel, plan_for

ROLES = {"front", "wall", "side", "top", "symmetry", "implant"}


def _fail(model, what):
    raise AssertionError(f"{model.name}: {what}")


def check_local_model(model, n_h: int = 7, solve_once: bool = True) -> None:
    """Raise AssertionError naming the first property of a local model that fails.

    Checks: the protocol's members; contiguous mesh plans from h_min to h_max ("default"
    and "fine", fine = 2 × default), whose names cover every non-front outline segment;
    for ``n_h`` ingrowths over the range and both wall conditions a closed, counter-
    clockwise outline (``hipstab.core.bem.Mesh`` validates it) starting with the free front A→B
    with A on x = 0 and B on the wall, σx on the side and σy on the top; S_max
    non-negative and non-decreasing in the pressure P and in h; and (``solve_once``) a BEM
    solve at mid range whose front is traction free.
    """
    if not isinstance(model, LocalInterfaceModel):
        _fail(model, "does not implement the LocalInterfaceModel protocol")
    lo, hi = model.h_min, model.h_max
    if not 0 < lo < hi:
        _fail(model, f"needs 0 < h_min < h_max, got {lo}, {hi}")
    if tuple(model.initial_ingrowths) != (lo, hi):
        _fail(model, f"initial_ingrowths {model.initial_ingrowths} != (h_min, h_max)")
    default, fine = model.mesh_plans("default"), model.mesh_plans("fine")
    for plans in (default, fine):
        if not np.isclose(plans[0].h_lo, lo) or not np.isclose(plans[-1].h_hi, hi):
            _fail(model, f"mesh plans cover [{plans[0].h_lo}, {plans[-1].h_hi}], not [{lo}, {hi}]")
        for p, q in zip(plans, plans[1:]):
            if not np.isclose(p.h_hi, q.h_lo):
                _fail(model, f"mesh plans not contiguous at {p.h_hi} / {q.h_lo}")
    for p, q in zip(default, fine):
        if q.counts != p.refined(2).counts:
            _fail(model, "the fine plan is not the default plan refined twice")
    hs = np.linspace(lo, hi, n_h)
    for wall in ("roller", "fixed"):
        for h in hs:
            plan = plan_for(default, h)
            front = np.asarray(model.initial_front(h, 2 * plan.count("AB") + 1))
            if not np.isclose(front[0, 0], 0.0) or not np.allclose(model.slide_to_wall(front[-1]), front[-1]):
                _fail(model, f"front at h={h:.4g}: A not on x = 0 or B not on the wall")
            if not np.isclose(model.depth_at_wall(front[-1]), h):
                _fail(model, f"depth_at_wall(B) != h at h={h:.4g}")
            extras = tuple(getattr(model, "initial_surfaces", lambda h: ())(h))
            cell = (model.outline(front, wall, -3.0, -7.0, surfaces=extras) if extras
                    else model.outline(front, wall, -3.0, -7.0))
            for c in cell:
                if c.role not in ROLES:
                    _fail(model, f"segment {c.name} has unknown role {c.role!r}")
                if c.role == "front" and not isinstance(c.bc, Free):
                    _fail(model, f"front segment {c.name} is not Free")
                if c.role != "front" and c.name not in dict(plan.counts):
                    _fail(model, f"segment {c.name} has no element count in the mesh plan")
            surface_runs(cell)
            if not np.allclose(cell[0].curve.start, front[0]) or not np.allclose(
                    [c for c in cell if c.role == "front" and c.name == "AB"][-1].curve.end, front[-1]):
                _fail(model, "the outline does not start with the front A→B")
            loads = {c.role: c.bc for c in cell if c.role in ("side", "top")}
            if loads.get("side") != NormalStress(-3.0) or loads.get("top") != NormalStress(-7.0):
                _fail(model, "σx must load the side and σy the top as NormalStress")
            try:
                mesh = build_mesh(cell, plan)
            except ValueError as exc:
                _fail(model, f"outline at h={h:.4g}, wall={wall}: {exc}")
            if not mesh.area > 0:
                _fail(model, f"outline at h={h:.4g} not counter-clockwise")
    P = np.array([0.0, 1.0, 5.0, 20.0])
    for h in hs:
        s = np.asarray(model.s_max(h, P, 0.3), float)
        if np.any(s < 0) or not np.all(s[1:] >= s[:-1] - 1e-12):
            _fail(model, f"S_max at h={h:.4g} negative or decreasing in P: {s}")
    s_h = np.asarray(model.s_max(hs, 5.0, 0.3), float)
    if not np.all(s_h[1:] >= s_h[:-1] - 1e-9):
        _fail(model, f"S_max decreasing in h: {s_h}")
    if solve_once:
        h = 0.5 * (lo + hi)
        plan = plan_for(default, h)
        front = np.asarray(model.initial_front(h, 2 * plan.count("AB") + 1))
        extras = tuple(getattr(model, "initial_surfaces", lambda h: ())(h))
        cell = (model.outline(front, "roller", -5.0, -10.0, surfaces=extras) if extras
                else model.outline(front, "roller", -5.0, -10.0))
        sol = solve(build_mesh(cell, plan), 18000.0, 0.28)
        t = np.vstack([sol.traction[sol.segment_slices[k]] for k, c in enumerate(cell) if c.role == "front"])
        if not np.allclose(t, 0.0, atol=1e-9):
            _fail(model, "front traction is not zero after a solve")
