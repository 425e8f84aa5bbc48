"""Driving a feedback run: set-up, the iteration loop, resume, observers (docs/spec.md §6, §8)."""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from hipstab.version import __version__
from hipstab.config.case import Case
from hipstab.feedback.case_analysis import build_geometry
from hipstab.feedback.rundir import HISTORY, load_run_case
from hipstab.support.errors import InputError
from hipstab.support import stopping
from hipstab.support.outdir import check_writable
from hipstab.hookspecs import hookimpl
from hipstab.registry import get_registry
from hipstab.config.resolve import ResolvedCase, remodeling_law, resolve

from hipstab.database.for_case import database_records
from . import dimension
from .history import History, RunLock, warm_start
from .runrecord import RECORD, case_json, read_record, record_case, remove_record, write_record
from hipstab.feedback.iteration import (Context, RemeshPlan, initial_state, iterate, loads_for, moved, remeshed, surface_points)
from .observers import RunObservers
from hipstab.feedback.live import FeedbackProgress
from .sites import build_sites
from .state import LoopState
from .timings import RunTimings
from hipstab.feedback.outputs.vtu import VtuObserver

MESH_CAPACITY_FACTOR = 4
"""A remeshing run's history rows hold meshes of up to this many times the initial node count."""


def setup(resolved: ResolvedCase, mode: str, *, build: bool = True, quiet: bool = False,
          increment: Callable | None = None, file: str = "<case>"):
    """(context, initial geometry) of a case; ``increment(g, h, sx, sy, M, dt, dt_max)`` overrides
    the lookups (tests). The options the mesh's dimension does not have are refused first
    (:meth:`~.dimension.LoopDimension.check_options`), naming ``file``."""
    case = resolved.case
    model = resolved.global_model
    geometry = build_geometry(resolved)
    dim = dimension.of(geometry)
    dim.check_options(case, resolved.stimulus, file)   # before any database is built or file written
    itf = geometry.interface
    sites = build_sites(resolved, itf.side, itf.s)
    if increment is None:
        from .lookups import make_increment

        increment = make_increment(case, sites.groups, mode, build=build, quiet=quiet)
    loads = model.loads(geometry, **resolved.loads)
    r = case.remodeling
    plan = None
    if case.run.remesh:  # resolve checked that the model can remesh
        size = geometry.info.get("remesh_size_mm", case.run.remesh_size_mm)  # build_geometry's
        surface = case.run.remesh_surface_size
        plan = RemeshPlan(below=case.run.remesh_below_scaled_jacobian, every=case.run.remesh_every,
                          size_mm=size, surface_size_mm=surface if surface is not None and surface < size else None,
                          max_nodes=MESH_CAPACITY_FACTOR * geometry.mesh.n_nodes)
    ctx = Context(model=model, sites=sites, loads=loads, law=remodeling_law(case), stimulus=resolved.stimulus,
                  increment=increment, tau_cap=case.interface.tau_cap,
                  interference_rule=case.interface.interference_rule,
                  detachment=case.interface.detachment,
                  max_slip=case.interface.max_slip_mm, max_step_interface=r.max_step_interface_mm,
                  max_step_free=r.max_step_free_mm, periosteal=r.periosteal,
                  max_time=case.run.max_time, quality_threshold=case.run.min_scaled_jacobian,
                  end_map=dim.end_zones(itf.side, itf.s, geometry.mesh.nodes[itf.pairs.bone],
                                        case.interface.end_zone_mm),
                  remesh=plan, offset_corners=r.offset_corners,
                  slide_ends=r.interface_ends == "slide", stimulus_length=r.stimulus_length_mm,
                  load_kwargs=dict(resolved.loads),
                  quality_reference=dim.initial_quality(geometry), dimension=dim)
    return ctx, geometry


class _HistoryObserver:
    def __init__(self, history: History):
        self.history = history

    @hookimpl
    def hipstab_iteration(self, state):
        self.history.write(state)


def _replay(ctx: Context, geometry, history: History, n: int):
    """Geometry after the accepted moves and remesh events of the first n committed rows
    (bit-identical: remeshing is deterministic)."""
    statuses = history.statuses(n)
    again = history.remeshed_rows(n)
    names = list(geometry.surfaces)
    detached = history.site("detached", n).astype(bool)  # per row, after its iteration
    for i in range(n):
        if statuses[i] != "running":
            break
        disp = {s: np.asarray(history.group[f"surfaces/{s}/displacement"][i]) for s in names}
        geometry = moved(ctx, geometry, disp, detached[i])
        if again[i]:
            if ctx.remesh is None:
                raise InputError(f"row {i} of the history was remeshed but the case has remeshing "
                                 f"off", file=str(history.path), field="run.remesh")
            geometry, why = remeshed(ctx, geometry)
            if geometry is None:
                raise InputError(f"replaying the remesh of row {i} failed: {why}",
                                 file=str(history.path))
    return geometry


def _state_from_row(history: History, n: int) -> LoopState:
    i = n - 1
    sc = {k: float(history.group[f"scalars/{k}"][i]) for k in ("time", "dt", "dt_scale")}
    row = {k: np.asarray(history.group[f"sites/{k}"][i]) for k in ("h", "f_eff", "detached", "gap", "dh")}
    q = (float(history.group["scalars/remesh_quality"][i])
         if "scalars/remesh_quality" in history.group else 1.0)
    warm = None
    if "warm" in history.group:  # 3-D: where the next analysis' Newtons start
        warm = warm_start({f"warm/{k}": np.asarray(a[i]) for k, a in history.group["warm"].arrays()})
    return LoopState(iteration=n, time=sc["time"], h=row["h"], f_eff=row["f_eff"],
                     detached=row["detached"].astype(bool), gap=row["gap"], dt_scale=sc["dt_scale"],
                     last_dh=row["dh"], dt=sc["dt"], remesh_quality=1.0 if np.isnan(q) else q,
                     warm=warm)


def _loop(ctx, state, geometry, geometry0, case, out: Path, history: History,
          observers: RunObservers, timings: RunTimings, figures: bool = True) -> dict[str, Any]:
    """Iterate from ``state`` and write the outputs; a SIGINT/SIGTERM stops the loop after
    the iteration under way (committed; :class:`~hipstab.support.stopping.StopRequested`
    names it) and waits while the outputs are written."""
    with stopping.deferred() as stop:
        return _iterate(ctx, state, geometry, geometry0, case, out, history, observers, timings,
                        stop, figures)


def _iterate(ctx, state, geometry, geometry0, case, out: Path, history: History,
             observers: RunObservers, timings: RunTimings, stop, figures: bool = True) -> dict[str, Any]:
    status, reason = "max_iterations", f"reached max_iterations = {case.run.max_iterations}"
    hint = _last_load_factor(history)
    try:
        prior = history.statuses()
        final = history.group.attrs.get("final_status")
        if final is not None:  # finished (stopped while writing its outputs): write them again
            status, reason = final, history.group.attrs.get("final_reason", final)
        elif prior and prior[-1] != "running":  # a finished run: nothing to iterate
            status = prior[-1]
            reason = history.attrs.get("reasons", {}).get(str(len(prior)), status)
        else:  # a SIGINT/SIGTERM stops the run at stop.check, between iterations
            while state.iteration < case.run.max_iterations:
                stop.check(None if history.in_memory else state.iteration)  # in memory: unsaved
                timings.start_iteration(_local_compile_seconds(ctx))
                rec, state, geometry = iterate(ctx, state, geometry)
                timings.book_iteration(rec, _local_compile_seconds(ctx))
                last = (rec.status != "running" or state.iteration >= case.run.max_iterations
                        or state.time >= ctx.max_time)
                with timings.part("capacity"):
                    rec.scalars.update(outcome_scalars(ctx, geometry0, rec, geometry,
                                                       case.run.capacity_every, last, hint=hint))
                if np.isfinite(rec.scalars["load_factor"]) and rec.scalars["load_factor"] > 0:
                    hint = rec.scalars["load_factor"]
                with timings.part("outputs"):  # history, VTU, progress
                    observers.iteration(rec)
                if rec.status != "running":
                    status, reason = rec.status, rec.reason
                    break
                if state.time >= ctx.max_time:
                    status, reason = "max_iterations", f"reached max_time = {ctx.max_time}"
                    break
    finally:
        history.flush()    # rows held for their chunk: written, also when the run ends by an error
        observers.close()  # a live display stops even when the run ends by an error
    history.group.attrs.update({"final_status": status, "final_reason": reason})
    history.persist()  # an in-memory history: written once, before summary.json marks the end
    from hipstab.feedback.outputs.summary import write_outputs

    summary = write_outputs(out, history, geometry0, status=status, reason=reason,
                            timings=timings.as_dict(), draw=figures)
    observers.run_end(summary)
    return summary


def _last_load_factor(history: History) -> float | None:
    """The last positive λ* of the committed rows (the bracket hint of the next one), None if
    there is none. Read from the store, so a resumed run starts its bisections where the
    uninterrupted one did."""
    if "scalars/load_factor" not in history.group or not history.n_committed:
        return None
    lf = history.scalar("load_factor")
    lf = lf[np.isfinite(lf) & (lf > 0)]
    return float(lf[-1]) if lf.size else None


def outcome_scalars(ctx: Context, geometry0, rec, geometry_after, every: int, last: bool,
                    hint: float | None = None) -> dict:
    """The metrics series of one committed iteration (``metrics.SERIES``) and its load factor.

    ``load_factor`` (λ*, see :mod:`hipstab.globalmodel.capacity`) is computed for the
    configuration analysed in this iteration when it is the first or the last one, or a
    multiple of ``every``; NaN otherwise (always with ``every = -1``). ``hint``: the run's
    previous λ*, where the bisection's bracket starts.
    """
    out = ctx.dimension.iteration_metrics(ctx, geometry0, geometry_after, rec)
    return {**out, "load_factor": _load_factor(ctx, rec, every, last, hint)}


def _load_factor(ctx: Context, rec, every: int, last: bool, hint: float | None) -> float:
    """λ* of iteration ``rec`` when due (see :func:`outcome_scalars`), NaN otherwise."""
    k = rec.iteration
    due = every >= 0 and (k == 1 or last or (every > 0 and k % every == 0))
    return capacity_of(ctx, rec, hint) if due else float("nan")


def capacity_of(ctx: Context, rec, hint: float | None = None) -> float:
    """λ* of the configuration analysed in iteration ``rec`` (0 if even its rest state fails);
    ``hint``: where the bracket starts (the run's previous λ*)."""
    from hipstab.globalmodel.capacity import load_capacity_factor

    res = rec.result
    if not res.equilibrium and res.reason.startswith("rest state"):
        return 0.0
    # warm: each trial starts from the largest load carried so far (the same one-step
    # problem from rest; on Table 7 case 1's shipped mesh 26 s instead of 80 s, λ* 29.00 vs
    # 29.25, within the 1 % bracket: fewer trials need the full-system fallback)
    return load_capacity_factor(rec.geometry, res.f_eff, res.interference, loads_for(ctx, rec.geometry),
                                max_slip=ctx.max_slip, known_one=bool(res.equilibrium), warm=True,
                                hint=hint)["factor"]


def run(case: Case, out: str | Path, *, local: str | None = None, build: bool = True,
        quiet: bool = False, file: str = "<case>", increment: Callable | None = None,
        observers: Sequence[Any] = (), figures: bool = True,
        history_in_memory: bool = False) -> dict:
    """Run the feedback loop of ``case`` into directory ``out``; returns the summary dict.

    ``local`` overrides ``case.run.local`` ("database" | "direct"). A directory that holds a
    run of the same case and mode (``run.json`` or ``history.zarr``: a run killed or stopped
    at any moment, or finished) is resumed (:func:`resume`), one of another case refused; a
    directory in use by a live run is refused (lock). ``observers``: objects with
    ``hipstab_iteration`` (and/or ``hipstab_run_start``, ``hipstab_run_end``) hook
    implementations for this run only; they get read-only records. ``figures=False``: no PNG
    plots and no vtu/ series (the history and summary.json are the same; ``hipstab report``
    draws the plots later). ``history_in_memory``: the history's rows are held in memory and
    ``history.zarr`` written once when the run ends (the same store, without the per-chunk
    writes; an ensemble member): a kill before then loses the run's iterations, and running
    it again starts it from its first iteration (``run.json``).
    """
    t0 = time.perf_counter()
    out = Path(out)
    resolved = resolve(case, file)
    RunObservers(observers, get_registry().pm)  # a bad observer: refused before writing
    mode = local or case.run.local
    if out.exists() and not out.is_dir():
        raise InputError("is a file, expected a run directory", file=str(out), field="--out")
    previous = _previous_run(out)
    if previous is not None:
        if previous != (case_json(case), mode):
            raise InputError(f"holds a run of another case or local mode: use 'hipstab resume "
                             f"{out}' to continue it, or another directory", file=str(out),
                             field="--out")
        return resume(out, quiet=quiet, increment=increment, observers=observers, figures=figures,
                      history_in_memory=history_in_memory)
    check_writable(out, "--out")
    return _start(resolved, out, mode, build=build, quiet=quiet, file=file, increment=increment,
                  observers=observers, t0=t0, figures=figures, in_memory=history_in_memory)


def _previous_run(out: Path) -> tuple[str, str] | None:
    """(case JSON, local mode) of the run ``out`` holds (history first, else run.json)."""
    if (out / HISTORY).exists():
        a = History.open(out / HISTORY).attrs
        return a.get("case_json"), a.get("local_mode")
    record = read_record(out)
    return None if record is None else (record["case_json"], record["local_mode"])


def _start(resolved: ResolvedCase, out: Path, mode: str, *, build: bool, quiet: bool, file: str,
           increment: Callable | None, observers: Sequence[Any], t0: float,
           figures: bool = True, in_memory: bool = False) -> dict:
    """A run from its first iteration: lock, ``run.json``, set-up (databases), history, loop.

    A refusal of the set-up (a missing database with ``build=False``, ...) removes what was
    written: the record, and the directory if this call made it."""
    case = resolved.case
    obs = RunObservers(observers, get_registry().pm)
    made = not out.exists()
    try:
        with RunLock(out):
            if (out / HISTORY).exists():  # made by a run that held the lock meanwhile
                raise InputError(f"{HISTORY} exists already: use 'hipstab resume {out}'",
                                 file=str(out))
            write_record(out, case, mode, file)
            timings = RunTimings(t0)
            try:
                with timings.part("setup"):
                    ctx, geometry = setup(resolved, mode, build=build, quiet=quiet, increment=increment,
                                          file=file)
            except InputError:
                remove_record(out)
                raise
            timings.move(getattr(ctx.increment, "database_seconds", 0.0), "setup", "database")
            attrs = {"case_json": case_json(case), "hipstab_version": __version__,
                     "local_mode": mode, "case_file": file,
                     "site_side": [str(x) for x in ctx.sites.side], "site_s": ctx.sites.s.tolist(),
                     "site_group": ctx.sites.group.tolist(), "h_min": ctx.sites.h_min.tolist(),
                     "h_init": ctx.sites.h_init.tolist(),
                     "geometry_info": _jsonable(dict(geometry.info)),
                     "slide_ends": ctx.slide_ends,
                     "databases": database_records(resolved, mode)}
            history = History.create(out / HISTORY, attrs=attrs, rows=case.run.max_iterations,
                                     n_sites=len(ctx.sites),
                                     surfaces={k: len(surface_points(s)) for k, s in geometry.surfaces.items()},
                                     n_nodes=geometry.mesh.n_nodes,
                                     mesh_capacity=None if ctx.remesh is None else ctx.remesh.max_nodes,
                                     dim=geometry.mesh.dim, in_memory=in_memory)
            if ctx.remesh is not None:
                history.group.attrs["region_names"] = list(geometry.mesh.region_names)
            state = initial_state(ctx, case.interface.initial_f_eff)
            for observer in _observers(history, out, case, figures, quiet, 0):
                obs.add(observer)
            obs.run_start(case, out)
            return _loop(ctx, state, geometry, geometry, case, out, history, obs, timings, figures)
    except InputError:
        if made and out.is_dir() and not any(out.iterdir()):
            out.rmdir()  # refused before anything was written: leave no directory behind
        raise


def _observers(history: History, out: Path, case: Case, figures: bool, quiet: bool, start: int):
    """The run's own observers: history writer, VTU writer (with ``figures``), progress."""
    vtu = (VtuObserver(out, case.run.vtu_every),) if figures else ()
    return (_HistoryObserver(history), *vtu,
            FeedbackProgress(case.run.max_iterations, start=start, quiet=quiet))


def resume(out: str | Path, *, quiet: bool = False, increment: Callable | None = None,
           observers: Sequence[Any] = (), figures: bool = True,
           history_in_memory: bool = False) -> dict:
    """Continue a killed or stopped run from its last committed iteration, or start it
    from ``run.json`` if it was stopped before its history was made; the result is that of
    an uninterrupted run. A finished run only has its outputs written again.

    ``observers``, ``figures`` and ``history_in_memory`` (for a run started from
    ``run.json``) as for :func:`run`."""
    t0 = time.perf_counter()
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError("is a file, expected a run directory", file=str(out))
    if not (out / HISTORY).exists():
        record = read_record(out) if out.is_dir() else None
        if record is None:
            raise InputError(f"no {HISTORY} or {RECORD} to resume", file=str(out))
        case = record_case(record, out)
        check_writable(out)
        return _start(resolve(case, record["case_file"]), out, record["local_mode"], build=True,
                      quiet=quiet, file=record["case_file"], increment=increment,
                      observers=observers, t0=t0, figures=figures, in_memory=history_in_memory)
    check_writable(out)
    obs = RunObservers(observers, get_registry().pm)
    with RunLock(out):
        case, history = load_run_case(out)
        case_file = history.attrs.get("case_file", str(out))
        resolved = resolve(case, case_file)
        timings = RunTimings(t0)
        with timings.part("setup"):
            ctx, geometry0 = setup(resolved, history.attrs["local_mode"], quiet=quiet,
                                   increment=increment, file=case_file)
        timings.move(getattr(ctx.increment, "database_seconds", 0.0), "setup", "database")
        n = history.n_committed
        if n == 0:
            state, geometry = initial_state(ctx, case.interface.initial_f_eff), geometry0
        else:
            state, geometry = _state_from_row(history, n), _replay(ctx, geometry0, history, n)
        for observer in _observers(history, out, case, figures, quiet, n):
            obs.add(observer)
        return _loop(ctx, state, geometry, geometry0, case, out, history, obs, timings, figures)


def _local_compile_seconds(ctx: Context) -> float:
    """Compile seconds inside the run's increment function so far (0 for a test's own)."""
    return getattr(ctx.increment, "compile_seconds", lambda: 0.0)()


def _jsonable(x):
    return json.loads(json.dumps(x, default=lambda o: o.tolist() if hasattr(o, "tolist") else str(o)))
