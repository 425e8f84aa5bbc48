"""The local remodeling loop (docs/spec.md §3.2): solve the cell, sample S, move the fronts, repeat.

One step: build the BEM mesh of the cell for the current fronts (element counts from the
mesh plan of the current ingrowth range), solve under σx on the cell side and σy on the
top, sample the stimulus at every front node (:mod:`.sampling`), turn it into the surface
velocity U of eq. 5 (deposition scaled by eq. 6 for a micromotion), choose Δt from the
movement limit (:mod:`.stepping`) and move every node by U·Δt along its outward normal.
The front's ends stay on their supports: A on the symmetry line, B on the implant wall
(where the moved front's tangent line meets the wall, then ``model.slide_to_wall``), the
ends of extra surfaces on their neighbouring segments (kept on their own stretch of them by
the model's ``place_surface_end``). The moved nodes are smoothed lightly, kept inside the
cell (the model's ``clip_to_cell``) and re-seeded
at equal arc length along a spline through them.
"""

from __future__ import annotations


import numpy as np

from hipstab.engines.bem import solve
from hipstab.protocols import local_member, plan_for
from hipstab.registry import get_registry
from hipstab.science.remodeling import effective_rate, rate

from .cell import MAIN, build_mesh, intersect_curve, project_curve, surface_runs, surface_state
from .front import resample, smooth_increments
from .sampling import surface_stimulus
from .stepping import StepControl

SMOOTHING = 0.25
"""Weight of the 3-point smoothing applied to nodal moves each step."""


def _nodes_for(plan, name, default):
    counts = dict(plan.counts)
    return 2 * counts[name] + 1 if name in counts else default


def _outline(model, front, extras, wall, sx, sy):
    if extras:
        return model.outline(front, wall, sx, sy, surfaces=extras)
    return model.outline(front, wall, sx, sy)


def _velocity(stimulus, law, micromotion_mm):
    """U of eq. 5 (mm per unit time), deposition scaled by eq. 6 under micromotion (without
    it eq. 6 is the identity)."""
    u = rate(stimulus, law)
    return effective_rate(u, micromotion_mm, law.micromotion_critical_mm) if micromotion_mm else u


def _moved_end(moved, neighbour, at_start):
    """Where the moved surface's end tangent line meets its neighbouring segment's curve."""
    p, q = (moved[0], moved[1]) if at_start else (moved[-1], moved[-2])
    hit = intersect_curve(p, p - q, neighbour.curve)
    if hit is None or np.linalg.norm(hit - p) > 3.0 * np.linalg.norm(p - q):
        hit = project_curve(p, neighbour.curve)
    return hit


def _move_surface(model, cell, run, nodes, normals, u, dt, main=None):
    """Moved nodes of one surface; ``main`` is the moved main front (None: this is it)."""
    moved = nodes + smooth_increments(u[:, None] * dt * normals, SMOOTHING)
    end = _moved_end(moved, cell[run.after], False)
    if main is None:
        # A stays on the symmetry line x = 0, and by symmetry the front crosses it
        # perpendicularly: zero slope at A (one-sided quadratic through ≥ 3 nodes, dy/dx = 0)
        start = np.array([0.0, (4.0 * moved[1, 1] - moved[2, 1]) / 3.0])
        end = np.asarray(model.slide_to_wall(end), float)
    else:
        # an extra surface's ends must stay on their own stretch of the neighbouring
        # segments (the neighbour's full line/circle reaches past B, into the slot mouth...)
        place = local_member(model, "place_surface_end")
        start = _moved_end(moved, cell[run.before], True)
        start = np.asarray(place(run.name, cell[run.before].name, start, main), float)
        end = np.asarray(place(run.name, cell[run.after].name, end, main), float)
    moved[0], moved[-1] = start, end
    moved[1:-1] = local_member(model, "clip_to_cell")(moved[1:-1])
    return moved


def run(model, sigma_x, sigma_y, h0, wall, settings, micromotion_mm, t_end):
    """The loop behind :func:`hipstab.local.simulate`; returns the fields of a LocalResult."""
    law, mat = settings.law, settings.material
    stimulus_fn = get_registry().stimulus(settings.stimulus)
    plans = model.mesh_plans(settings.plan)
    plan = plan_for(plans, h0)
    front = np.asarray(model.initial_front(h0, _nodes_for(plan, MAIN, 3)), float)
    extras = tuple(np.asarray(s, float) for s in local_member(model, "initial_surfaces")(h0))
    ctrl = StepControl(settings.max_step_mm)
    t, steps, status = 0.0, 0, None
    ts, hbs, hms = [0.0], [model.depth_at_wall(front[-1])], [-front[0, 1]]
    fronts, surfaces = [front.copy()], [tuple(s.copy() for s in extras)]
    stimulus = np.full(len(front), np.nan)

    while True:
        try:
            cell = _outline(model, front, extras, wall, sigma_x, sigma_y)
            runs = surface_runs(cell)
            sol = solve(build_mesh(cell, plan), mat.E_MPa, mat.nu)
            states = [surface_state(sol, r) for r in runs]
            stims = [surface_stimulus(sol, x, n, settings.sampling_depth_mm, mat, law, stimulus_fn)
                     for x, n in states]
        except ValueError as exc:
            if status is None and not (steps and str(exc).startswith("Mesh:")):
                raise               # an initial cell that cannot be meshed is a bug
            if status is None:      # the last move folded the front: it ends there
                status = "unmeshable"
            break                   # keep the last stimulus
        stimulus = stims[0]
        if status is not None:      # stopped after the last move: stimulus now on the final front
            break
        us = [_velocity(s, law, micromotion_mm) for s in stims]
        u_max = max(float(np.max(np.abs(u))) for u in us)
        if t >= t_end:
            status = "time_limit"
        elif u_max <= settings.tolerance_mm_per_time or ctrl.pinned:
            status = "equilibrium"
        elif steps >= settings.max_steps:
            status = "step_limit"
        if status is not None:
            break
        dt = ctrl.dt(u_max, t, t_end)
        moved = [_move_surface(model, cell, runs[0], *states[0], us[0], dt)]
        moved += [_move_surface(model, cell, r, x, n, u, dt, moved[0])
                  for r, (x, n), u in zip(runs[1:], states[1:], us[1:])]
        h_b, h_m = model.depth_at_wall(moved[0][-1]), -float(moved[0][0, 1])
        ctrl.accept(dt, h_b - hbs[-1], h_m - hms[-1])
        t = t_end if t + dt >= t_end else t + dt
        steps += 1
        plan = plan_for(plans, min(max(h_b, plans[0].h_lo), plans[-1].h_hi))
        front = resample(moved[0], _nodes_for(plan, MAIN, len(front)))
        extras = tuple(resample(m, _nodes_for(plan, r.name, len(m))) for r, m in zip(runs[1:], moved[1:]))
        ts.append(t), hbs.append(h_b), hms.append(h_m)
        fronts.append(front.copy()), surfaces.append(tuple(s.copy() for s in extras))
        if h_b > model.h_max:
            status = "full"
        elif h_b < model.h_min:
            status = "resorbed"
        elif t >= t_end:
            status = "time_limit"
    return dict(t=np.array(ts), h_b=np.array(hbs), h_m=np.array(hms), status=status,
                steps=steps, fronts=tuple(fronts), stimulus=np.asarray(stimulus),
                surfaces=tuple(surfaces))
