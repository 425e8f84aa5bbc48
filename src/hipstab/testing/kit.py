"""Conformance kit for plugins: :func:`check_local_model`, :func:`check_global_model` and
:func:`check_remeshed` (the global checks live in :mod:`hipstab.globalmodel.conformance`).

Each check is a small function that raises :class:`AssertionError` whose message starts
with the model name and the check's name in brackets (``"screw: [front-nodes] ..."``), so
a plugin author sees which part of the contract is broken. The kit is what the built-in
plugins' tests and a third-party plugin's tests call; every check has a test in
``tests/unit/core/test_conformance.py`` showing a deliberately broken plugin it catches.

>>> from hipstab.registry import get_registry
>>> check_local_model(get_registry().local_model("bead")(), n_h=3, corners=False)
"""

from __future__ import annotations

import itertools
import math

import attrs
import numpy as np

from hipstab.config.params import undeclared_ranges
from hipstab.engines.bem import Free, NormalStress, solve
from hipstab.engines.bem.discretisation import discretise, shape
from hipstab.engines.bem.quadrature import gauss
from hipstab.globalmodel.conformance import check_global_model, check_remeshed
from hipstab.local.cell import MAIN, build_mesh, project_curve, surface_runs
from hipstab.local.front import resample
from hipstab.protocols import LOCAL_MEMBERS, CellSegment, LocalInterfaceModel, MeshPlan, local_member, plan_for

__all__ = ["check_local_model", "check_global_model", "check_remeshed", "declared_corners", "traction_resultant"]

ROLES = {"front", "wall", "side", "top", "symmetry", "implant"}
SIGMA_X, SIGMA_Y = -3.0, -7.0
"""Stresses (MPa) the outline checks load the cell with."""
FRONT_NODE_TOL = 1e-9
"""Largest distance of a front point from its BEM element, relative to the front's chord."""
BALANCE_TOL = 2e-2
"""Largest resultant boundary force of a solved cell, relative to the applied load."""


def _fail(model, check, what):
    raise AssertionError(f"{model.name}: [{check}] {what}")


# --- local models -----------------------------------------------------------------------


def check_local_model(model, n_h: int = 7, solve_once: bool = True, corners: bool = True) -> None:
    """Raise AssertionError naming the first part of the local-model contract ``model`` breaks.

    Every message names the member, what it returned (type and shape) and what was expected.
    Checks: ``protocol`` (required members; h_min, h_max numbers, initial_ingrowths two,
    mesh_plans a non-empty tuple of MeshPlan, wall_point (2,) when defined); ``params``
    (every numeric parameter declares a range or ``unbounded=True``); ``range`` 0 < h_min <
    h_max = initial ingrowths; ``plans`` contiguous over [h_min, h_max], fine = 2 × default,
    naming every non-front segment; per wall condition (roller, fixed) and ``n_h`` ingrowths:
    ``front-ends`` (initial_front (n, 2), slide_to_wall (2,), depth_at_wall a number; A on
    x = 0, B on the wall at depth h), ``outline`` (a tuple of CellSegment; a closed chain —
    else the first gap, named by its segments — and counter-clockwise — else its signed
    area; roles, Free front named "AB" first, σx/σy as normal stresses on side/top),
    ``front-nodes`` (the BEM nodes of the front are the front points given, one element per
    plan count, also for a curved front), ``inside`` (no self-intersecting outline, and
    ``clip_to_cell`` leaves the front where it is); ``s-max`` (shape (4,) for four pressures,
    a number for scalars, (n,) for n ingrowths; non-negative, non-decreasing in P and h,
    ValueError exactly for f ≥ ``max_coulomb_f``); with ``solve_once`` a solve at each
    ingrowth in ``balance`` (resultant force of the boundary tractions below
    :data:`BALANCE_TOL` of the load); with ``corners``, ``corners``: the range, plans, cell
    (3 ingrowths) and s-max checks again at every combination of the lowest and highest value
    of the parameters declared with **both** bounds (at most 6, in name order; an open bound
    is approached to 1e-6 of the span; one-sided ranges and unbounded parameters keep their
    defaults; a combination the model's validators refuse is skipped, and the check fails if
    none can be built; the solve is not repeated there).
    """
    _check_protocol(model)
    _check_params(model)
    _check_types(model)
    _check_range(model)
    _check_plans(model)
    hs = np.linspace(model.h_min, model.h_max, n_h)
    for wall in ("roller", "fixed"):
        for h in hs:
            _check_cell(model, float(h), wall)
    _check_s_max(model, hs)
    if solve_once:
        _check_balance(model, hs)
    if corners:
        _check_corners(model)


def _check_protocol(model):
    if not isinstance(model, LocalInterfaceModel):
        missing = [m for m in LOCAL_MEMBERS if not hasattr(model, m)]
        _fail(model, "protocol", f"does not implement LocalInterfaceModel (missing: {', '.join(missing)})")


def _check_params(model):
    if not attrs.has(type(model)):
        _fail(model, "params", f"{type(model).__name__} is not an attrs class (its parameters must be "
              "attrs fields declared with hipstab.plugin.param)")
    bare = undeclared_ranges(type(model))
    if bare:
        found = ", ".join(f"{n} = {getattr(model, n)!r}" for n in bare)
        _fail(model, "params", f"parameter(s) {found} declare no range: give param(..., gt=/ge=/lt=/le=) "
              "or param(..., unbounded=True)")


def _described(value) -> str:
    """What a member returned, for a message: type and shape."""
    if value is None:
        return "None"
    if isinstance(value, np.ndarray):
        return f"an array of shape {value.shape} ({value.dtype})"
    if isinstance(value, (bool, int, float, np.number)):
        return f"a {type(value).__name__} ({value!r})"
    try:
        return f"a {type(value).__name__} of shape {np.shape(value)}"
    except ValueError:
        return f"a {type(value).__name__}"


def _shaped(model, check, call, value, shape) -> np.ndarray:
    """``value`` as a float array of ``shape``, or a failure naming ``call``, what it returned
    and the expected shape; ``shape`` () means a number."""
    try:
        a = None if value is None else np.asarray(value, dtype=float)   # None would become nan
    except (TypeError, ValueError):
        a = None
    if a is None or a.shape != tuple(shape):
        want = "a number (shape ())" if shape == () else f"shape {tuple(shape)}"
        _fail(model, check, f"{call} returned {_described(value)}, expected {want}")
    return a


def _check_types(model):
    """The members' return types: h_min, h_max numbers, initial_ingrowths two numbers, mesh
    plans non-empty tuples of MeshPlan, wall_point (when defined) a (2,) point."""
    for member in ("h_min", "h_max"):
        _shaped(model, "protocol", member, getattr(model, member), ())
    _shaped(model, "protocol", "initial_ingrowths", model.initial_ingrowths, (2,))
    for plan in ("default", "fine"):
        plans = model.mesh_plans(plan)
        if not isinstance(plans, tuple) or not plans or not all(isinstance(p, MeshPlan) for p in plans):
            kinds = sorted({type(p).__name__ for p in plans}) if isinstance(plans, (tuple, list)) else []
            _fail(model, "protocol", f"mesh_plans({plan!r}) returned a {type(plans).__name__}"
                  f"{' of ' + ', '.join(kinds) if kinds else ''}, expected a non-empty tuple of MeshPlan")
    wall_point = local_member(model, "wall_point")
    if wall_point is not None:
        _shaped(model, "protocol", f"wall_point({model.h_max:.4g})", wall_point(model.h_max), (2,))


def _check_range(model):
    lo, hi = model.h_min, model.h_max
    if not 0 < lo < hi:
        _fail(model, "range", f"needs 0 < h_min < h_max, got {lo}, {hi}")
    if tuple(model.initial_ingrowths) != (lo, hi):
        _fail(model, "range", f"initial_ingrowths {model.initial_ingrowths} != (h_min, h_max)")


def _check_plans(model):
    lo, hi = model.h_min, model.h_max
    default, fine = model.mesh_plans("default"), model.mesh_plans("fine")
    for plans in (default, fine):
        if not np.isclose(plans[0].h_lo, lo) or not np.isclose(plans[-1].h_hi, hi):
            _fail(model, "plans", f"mesh plans cover [{plans[0].h_lo}, {plans[-1].h_hi}], not [{lo}, {hi}]")
        for p, q in zip(plans, plans[1:]):
            if not np.isclose(p.h_hi, q.h_lo):
                _fail(model, "plans", f"mesh plans not contiguous at {p.h_hi} / {q.h_lo}")
        for p in plans:
            if MAIN not in dict(p.counts):
                _fail(model, "plans", f"every mesh plan needs an element count for the front 'AB'; the "
                      f"plan for [{p.h_lo:.4g}, {p.h_hi:.4g}] counts {', '.join(dict(p.counts))}")
    if len(default) != len(fine) or any(q.counts != p.refined(2).counts for p, q in zip(default, fine)):
        _fail(model, "plans", f"the fine plan is not the default plan refined twice: default "
              f"{[dict(p.counts) for p in default]}, fine {[dict(q.counts) for q in fine]}")


def _outline(model, front, wall, sx, sy, extras):
    if extras:
        return model.outline(front, wall, sx, sy, surfaces=extras)
    return model.outline(front, wall, sx, sy)


def _initial(model, h):
    plan = plan_for(model.mesh_plans("default"), h)
    front = np.asarray(model.initial_front(h, 2 * plan.count(MAIN) + 1), float)
    extras = tuple(np.asarray(s, float) for s in local_member(model, "initial_surfaces")(h))
    return plan, front, extras


def _check_cell(model, h, wall):
    where = f"h={h:.4g} mm, wall={wall}"
    plan, front, extras = _initial(model, h)
    n_front = 2 * plan.count(MAIN) + 1
    _shaped(model, "front-ends", f"initial_front({h:.4g}, {n_front})", front, (n_front, 2))
    b = front[-1]
    on_wall = _shaped(model, "front-ends", "slide_to_wall(B)", model.slide_to_wall(b), (2,))
    depth = float(_shaped(model, "front-ends", "depth_at_wall(B)", model.depth_at_wall(b), ()))
    if not np.isclose(front[0, 0], 0.0, atol=1e-12):
        _fail(model, "front-ends", f"A = {front[0].round(6).tolist()} is not on x = 0 at {where}")
    if not np.allclose(on_wall, b):
        _fail(model, "front-ends", f"B = {b.round(6).tolist()} is not on the wall (slide_to_wall moves it "
              f"to {on_wall.round(6).tolist()}) at {where}")
    if not np.isclose(depth, h):
        _fail(model, "front-ends", f"depth_at_wall(B) = {depth:.6g} != h at {where}")
    cell = _outline(model, front, wall, SIGMA_X, SIGMA_Y, extras)
    _check_chain(model, cell, where)
    for c in cell:
        if c.role not in ROLES:
            _fail(model, "outline", f"segment {c.name} has unknown role {c.role!r}")
        if c.role == "front" and not isinstance(c.bc, Free):
            _fail(model, "outline", f"front segment {c.name} is not Free")
        if c.role != "front" and c.name not in dict(plan.counts):
            _fail(model, "outline", f"segment {c.name} has no element count in the mesh plan")
    try:
        runs = surface_runs(cell)
    except ValueError as exc:
        _fail(model, "outline", str(exc))
    loads = {c.role: c.bc for c in cell if c.role in ("side", "top")}
    if loads.get("side") != NormalStress(SIGMA_X) or loads.get("top") != NormalStress(SIGMA_Y):
        _fail(model, "outline", f"σx must load the side and σy the top as NormalStress({SIGMA_X}) and "
              f"NormalStress({SIGMA_Y}); found side {loads.get('side')!r}, top {loads.get('top')!r}")
    try:
        mesh = build_mesh(cell, plan)
    except ValueError as exc:
        _fail(model, "outline", f"the BEM mesh of the outline cannot be built at {where}: {exc}")
    _check_front_nodes(model, cell, mesh, runs, front, extras, plan, where)
    _check_inside(model, cell, front, where)
    # a curved front (a bump into the bone): a front drawn from chords or one line shows here
    bumped = _bumped(front)
    cell = _outline(model, bumped, wall, SIGMA_X, SIGMA_Y, extras)
    mesh = build_mesh(cell, plan)
    _check_front_nodes(model, cell, mesh, surface_runs(cell), bumped, extras, plan, where + " (curved front)")
    _check_inside(model, cell, bumped, where + " (curved front)")


def _check_chain(model, cell, where):
    """``outline``'s return: a sequence of CellSegments, each ending where the next starts (the
    last where the first starts), enclosing a positive (counter-clockwise) area."""
    if not isinstance(cell, (tuple, list)) or not cell or not all(isinstance(c, CellSegment) for c in cell):
        kinds = sorted({type(c).__name__ for c in cell}) if isinstance(cell, (tuple, list)) else []
        _fail(model, "outline", f"outline returned a {type(cell).__name__}"
              f"{' of ' + ', '.join(kinds) if kinds else ''}, expected a tuple of CellSegment at {where}")
    ends = [(np.asarray(c.curve.start, float), np.asarray(c.curve.end, float)) for c in cell]
    size = float(np.ptp(np.vstack([p for e in ends for p in e]), axis=0).max())
    for k, c in enumerate(cell):
        nxt = cell[(k + 1) % len(cell)]
        end, start = ends[k][1], ends[(k + 1) % len(cell)][0]
        gap = float(np.linalg.norm(end - start))
        if gap > 1e-9 * size:
            _fail(model, "outline", f"not a closed chain at {where}: segment {c.name} ends at "
                  f"{end.round(6).tolist()}, the next, {nxt.name}, starts at {start.round(6).tolist()} "
                  f"(gap {gap:.3g} mm)")
    area = sum(c.curve.area_term() for c in cell)
    if not area > 0:
        _fail(model, "outline", f"a closed chain, but clockwise (signed area {area:.4g} mm²) at {where}: "
              "list the segments counter-clockwise, the bone on their left, starting with the front A→B")


def _bumped(front, amplitude: float = 0.05):
    """``front`` with a smooth bump of ``amplitude`` × its chord into the bone (to its left)."""
    chord = front[-1] - front[0]
    left = np.array([-chord[1], chord[0]])
    s = np.linspace(0.0, 1.0, 8 * len(front))
    line = front[0] + s[:, None] * chord[None, :]
    return resample(line + amplitude * np.sin(np.pi * s)[:, None] * left[None, :], len(front))


def _check_front_nodes(model, cell, mesh, runs, front, extras, plan, where):
    """Every remodeling surface is one element per segment, its BEM element ends are the
    given points and its mid points lie on the element's curve (the arc through the triple)."""
    nodes = discretise(mesh).nodes
    slices = _segment_slices(mesh)
    for k, run in enumerate(runs):
        given = front if k == 0 else (extras[k - 1] if k - 1 < len(extras) else None)
        n_el = run.last - run.first + 1
        if run.name in dict(plan.counts) and n_el != plan.count(run.name):
            _fail(model, "front-nodes", f"surface {run.name} has {n_el} segments, the mesh plan "
                  f"{plan.count(run.name)} elements: draw one segment per element "
                  "(hipstab.local.model.front_segments) at " + where)
        if given is None:
            continue
        tol = FRONT_NODE_TOL * float(np.linalg.norm(given[-1] - given[0]))
        ends = np.vstack([nodes[slices[i]][0] for i in range(run.first, run.last + 1)]
                         + [nodes[slices[run.last]][-1:]])
        mids = given[1::2]
        off = [np.linalg.norm(project_curve(p, cell[i].curve) - p)
               for p, i in zip(mids, range(run.first, run.last + 1))] if len(mids) == n_el else [np.inf]
        if ends.shape != given[0::2].shape or not np.allclose(ends, given[0::2], rtol=0, atol=tol) \
                or max(off) > tol:
            _fail(model, "front-nodes", f"the BEM elements of surface {run.name} do not pass through "
                  "the points given to outline (one Free segment per element, "
                  "hipstab.local.front.element_curves) at " + where)


def _segment_slices(mesh):
    out, start = [], 0
    for seg in mesh.segments:
        out.append(slice(start, start + 2 * seg.n_elements + 1))
        start += 2 * seg.n_elements + 1
    return out


def _polyline(cell, per_segment=24):
    pts = [np.asarray(c.curve.point(np.linspace(0.0, 1.0, per_segment, endpoint=False)), float)
           for c in cell]
    return np.vstack(pts)


def _self_intersections(poly) -> int:
    """Number of crossings between non-adjacent edges of the closed polygon ``poly``."""
    p, q = poly, np.roll(poly, -1, axis=0)
    n = len(p)
    d = q - p

    def cross(a, b):
        return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]

    r = p[None, :, :] - p[:, None, :]
    den = cross(d[:, None, :], d[None, :, :])
    with np.errstate(divide="ignore", invalid="ignore"):
        t = cross(r, d[None, :, :]) / den
        u = cross(r, d[:, None, :]) / den
    i, j = np.triu_indices(n, 2)
    keep = (j - i) % n != n - 1
    i, j = i[keep], j[keep]
    # half-open edges [p, q): a vertex lying on another edge counts once
    hit = (np.abs(den[i, j]) > 1e-15) & (t[i, j] >= -1e-12) & (t[i, j] < 1 - 1e-12) & \
          (u[i, j] >= -1e-12) & (u[i, j] < 1 - 1e-12)
    return int(hit.sum())


def _check_inside(model, cell, front, where):
    crossings = _self_intersections(_polyline(cell))
    if crossings:
        _fail(model, "inside", f"the cell outline crosses itself ({crossings} crossings) at {where}")
    inner = front[1:-1]
    clipped = np.asarray(local_member(model, "clip_to_cell")(inner), float).reshape(-1, 2)
    if not np.allclose(clipped, inner, atol=1e-9):
        k = int(np.argmax(np.linalg.norm(clipped - inner, axis=1)))
        _fail(model, "inside", f"initial front node {inner[k].round(6).tolist()} lies outside the "
              f"cell (clip_to_cell moves it to {clipped[k].round(6).tolist()}) at {where}")


def _check_s_max(model, hs):
    f_max = float(local_member(model, "max_coulomb_f"))
    f = min(0.3, 0.5 * f_max)
    P = np.array([0.0, 1.0, 5.0, 20.0])
    for h in hs:
        try:
            value = model.s_max(h, P, f)
        except ValueError as exc:
            _fail(model, "s-max", f"raises for f = {f:.3g} < max_coulomb_f = {f_max:.4g}: {exc}")
        s = _shaped(model, "s-max", f"s_max(h={h:.4g}, pressure of shape (4,), f={f:.3g})", value, P.shape)
        if np.any(s < 0) or np.any(np.isnan(s)) or not np.all(s[1:] >= s[:-1] - 1e-12):
            _fail(model, "s-max", f"S_max at h={h:.4g} negative or decreasing in P: {s}")
    _shaped(model, "s-max", f"s_max(h={hs[0]:.4g}, pressure=5.0, f={f:.3g})", model.s_max(hs[0], 5.0, f), ())
    s_h = _shaped(model, "s-max", f"s_max(h of shape {hs.shape}, pressure=5.0, f={f:.3g})",
                  model.s_max(hs, 5.0, f), hs.shape)
    if not np.all(s_h[1:] >= s_h[:-1] - 1e-9):
        _fail(model, "s-max", f"S_max decreasing in h: {s_h}")
    if math.isfinite(f_max):
        for bad in (f_max * (1 + 1e-9), 1.5 * f_max + 0.1):   # f = tan θ itself: rounding decides
            try:
                model.s_max(hs[len(hs) // 2], 5.0, bad)
            except ValueError:
                continue
            _fail(model, "s-max", f"accepts f = {bad:.4g} ≥ max_coulomb_f = {f_max:.4g} (must raise ValueError)")


def traction_resultant(solution) -> tuple[np.ndarray, float]:
    """Resultant force (N/mm, 2) and moment about the origin (N) of a BEM solution's boundary
    tractions, integrated with 6 Gauss points per element."""
    d = solution.disc
    xg, wg = gauss(6)
    e = np.repeat(np.arange(len(d.elem_nodes)), len(xg))
    xi = np.tile(xg, len(d.elem_nodes))
    x, _, _ = d.geometry(e, xi)
    t = np.einsum("ka,kai->ki", shape(xi), solution.traction[d.elem_nodes[e]])
    w = np.tile(wg, len(d.elem_nodes)) * d.jac[e]
    return (w[:, None] * t).sum(0), float(np.sum(w * (x[:, 0] * t[:, 1] - x[:, 1] * t[:, 0])))


def _check_balance(model, hs):
    for h in hs:
        plan, front, extras = _initial(model, float(h))
        cell = _outline(model, front, "roller", -5.0, -10.0, extras)
        mesh = build_mesh(cell, plan)
        try:
            sol = solve(mesh, 18000.0, 0.28)
        except ValueError as exc:
            _fail(model, "balance", f"the cell at h={h:.4g} cannot be solved: {exc}")
        force, _ = traction_resultant(sol)
        load = sum(abs(c.bc.sigma) * _length(c.curve) for c in cell if isinstance(c.bc, NormalStress))
        if not load > 0 or np.abs(force).max() > BALANCE_TOL * load:
            _fail(model, "balance", f"resultant boundary force {force.round(5).tolist()} N/mm of the "
                  f"solved cell under {load:.4g} N/mm of load at h={h:.4g}: not in equilibrium (too "
                  "few elements in the mesh plan?)")


def _length(curve) -> float:
    p = np.asarray(curve.point(np.linspace(0.0, 1.0, 65)), float)
    return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())


def declared_corners(cls) -> dict[str, tuple[float, float]]:
    """(lowest, highest) allowed value of every parameter of ``cls`` declared with both bounds."""
    out = {}
    for f in attrs.fields(cls):
        b = f.metadata.get("bounds")
        if not f.init or not b:
            continue
        lo = b["ge"] if b.get("ge") is not None else b.get("gt")
        hi = b["le"] if b.get("le") is not None else b.get("lt")
        if lo is None or hi is None:
            continue
        span = hi - lo
        if b.get("ge") is None:
            lo = lo + 1e-6 * span
        if b.get("le") is None:
            hi = hi - 1e-6 * span
        out[f.name] = (float(lo), float(hi))
    return out


def _check_corners(model, max_parameters: int = 6):
    ranges = declared_corners(type(model))
    names = sorted(ranges)[:max_parameters]
    built = 0
    for values in itertools.product(*(ranges[n] for n in names)):
        kw = dict(zip(names, values))
        try:
            corner = attrs.evolve(model, **kw)
        except (TypeError, ValueError):
            continue  # a combination the model's own validators refuse
        built += 1
        try:
            _check_range(corner)
            _check_plans(corner)
            for wall in ("roller", "fixed"):
                for h in np.linspace(corner.h_min, corner.h_max, 3):
                    _check_cell(corner, float(h), wall)
            _check_s_max(corner, np.linspace(corner.h_min, corner.h_max, 3))
        except (AssertionError, ValueError) as exc:
            _fail(model, "corners", f"at {kw}: {exc}")
    if names and not built:
        _fail(model, "corners", f"no corner of the declared ranges of {', '.join(names)} can be built")
