"""Building an ingrowth database: one task per chunk, written by the worker, resumable.

The client creates (or checks) the store, reads the ``done`` mask and submits one task
per chunk that is not done. A task runs the local simulation for its grid points and
both start ingrowths, resamples each trajectory onto the database's time grid and writes
its chunk of every data array itself; ``done`` is written last. Only a few counters go
back to the client. A killed build leaves whole chunks (zarr writes chunk files
atomically) and chunks marked not done; running the same build again computes exactly
those, and, the computation being deterministic, the stored bytes equal those of an
uninterrupted build.

Sign symmetry: for a model declaring ``sign_symmetric`` (the bundled ones) the trajectory at (−σx, −σy) is the one at
(σx, σy), bit for bit (see :func:`mirror_symmetric`), so a task copies a point whose
mirror point is already done instead of simulating it, and the rows σx > 0 are submitted
once their mirror rows are complete: a full grid costs half the simulations, and the
stored bytes are those of computing every point.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import attrs
import numpy as np
import zarr

from hipstab.database.grid import StressGrid, TimeGrid, chunk_slices
from hipstab.database.identity import REUSE_KEYS, build_identity
from hipstab.database.store import (STATUS_CODES, check_identity, create_store, open_store, read_done, verify_done_data)
from hipstab.support.errors import InputError
from hipstab.support.outdir import check_writable
from hipstab.protocols import local_member
from hipstab.support.scaleout import dask_client, progress_bar
from hipstab.warmup import compile_groups

CHUNK_SIGMA_Y = 8
"""σy values per chunk (one σx row each): 61 × 8 = 488 tasks for the default grid."""


def default_simulate() -> Callable:
    """``hipstab.local.simulate``, imported when first needed."""
    from hipstab.local import simulate

    return simulate


def default_settings():
    """``hipstab.local.LocalSettings()``, imported when first needed."""
    from hipstab.local import LocalSettings

    return LocalSettings()


@attrs.frozen
class BuildSpec:
    """Everything a build task needs (picklable: sent once per task to the workers)."""

    path: str
    model: Any
    wall: str
    settings: Any
    simulate: Callable
    times: TimeGrid
    mirror: bool = False


@attrs.frozen
class ChunkReport:
    """What a finished task reports back: counts, never data."""

    row: int
    col0: int
    points: int
    seconds: float
    statuses: tuple[tuple[str, int], ...]
    steps: int
    cpu_seconds: float = 0.0  # CPU time of the task's thread (its wall time is ``seconds``)


_POOL_SPEC: BuildSpec | None = None


def _pool_init(spec: BuildSpec, warm: bool = False, warm_case=None) -> None:
    """A pool worker's start: the spec, then (``warm``) the cold kernel groups compiled, the
    workers sharing them out (:mod:`hipstab.warmup`): the local group for the spec's model,
    the global group for ``warm_case`` if given."""
    global _POOL_SPEC
    _POOL_SPEC = spec
    if warm:
        compile_groups(model=spec.model, case=warm_case)


def _pool_chunk(row: int, col0: int, col1: int) -> ChunkReport:
    return compute_chunk(_POOL_SPEC, row, col0, col1)


def compute_chunk(spec: BuildSpec, row: int, col0: int, col1: int) -> ChunkReport:
    """Simulate and write one chunk (σx row ``row``, σy columns ``col0:col1``)."""
    start, cpu_start = time.perf_counter(), time.thread_time()
    root = zarr.open_group(spec.path, mode="r+")
    sx = float(root["sigma_x"][row])
    sy = np.asarray(root["sigma_y"][col0:col1])
    h_init = np.asarray(root["h_init"][:])
    t_grid = np.asarray(root["t"][:])
    shape = (col1 - col0, h_init.size)
    h_b = np.empty(shape + (t_grid.size,))
    h_m = np.empty_like(h_b)
    t_end = np.empty(shape)
    status = np.empty(shape, dtype="i1")
    steps = np.empty(shape, dtype="i4")
    n_x, n_y = root["sigma_x"].shape[0], root["sigma_y"].shape[0]
    mirror_done = None
    if spec.mirror:  # the mirror point (−σx, −σy) of (row, j) is (n_x−1−row, n_y−1−j)
        mirror_done = np.asarray(root["done"][n_x - 1 - row, n_y - col1:n_y - col0])[::-1]
    for j, sigma_y in enumerate(sy):
        jj = col0 + j
        mj = n_y - 1 - jj
        if spec.mirror and n_x - 1 - row == row and col0 <= mj < jj:
            # mirror in this chunk and already computed here (centre row σx = 0)
            for arr in (h_b, h_m, t_end, status, steps):
                arr[j] = arr[mj - col0]
            continue
        if mirror_done is not None and mirror_done[j]:
            mi = n_x - 1 - row
            h_b[j] = root["h_b"][mi, mj]
            h_m[j] = root["h_m"][mi, mj]
            t_end[j] = root["t_end"][mi, mj]
            status[j] = root["status"][mi, mj]
            steps[j] = root["steps"][mi, mj]
            continue
        for k, h0 in enumerate(h_init):
            try:
                res = spec.simulate(spec.model, sx, float(sigma_y), float(h0), spec.wall,
                                    spec.settings, micromotion_mm=0.0, t_end=spec.times.t_max)
            except Exception as exc:
                raise RuntimeError(f"local simulation failed at sigma_x={sx}, "
                                   f"sigma_y={float(sigma_y)}, h0={float(h0)}: {exc}") from exc
            t = np.asarray(res.t, float)
            h_b[j, k] = np.interp(t_grid, t, np.asarray(res.h_b, float))
            h_m[j, k] = np.interp(t_grid, t, np.asarray(res.h_m, float))
            t_end[j, k] = t[-1]
            status[j, k] = STATUS_CODES[res.status]
            steps[j, k] = res.steps
    region = (slice(row, row + 1), slice(col0, col1))
    root["h_b"][region] = h_b[None]
    root["h_m"][region] = h_m[None]
    root["t_end"][region] = t_end[None]
    root["status"][region] = status[None]
    root["steps"][region] = steps[None]
    root["done"][region] = np.ones((1, col1 - col0), dtype="u1")  # last: marks the chunk whole
    names, counts = np.unique(status, return_counts=True)
    inverse = {v: k for k, v in STATUS_CODES.items()}
    return ChunkReport(row, col0, int(status.size), time.perf_counter() - start,
                       tuple((inverse[int(n)], int(c)) for n, c in zip(names, counts)),
                       int(steps.sum()), time.thread_time() - cpu_start)


def _sign_even(name: str) -> bool:
    """Is the registered stimulus ``name`` unchanged when strain and stress change sign?"""
    from hipstab.registry import get_registry

    fn = get_registry().stimulus(name)
    e = np.random.default_rng(0).normal(scale=1e-3, size=(16, 3))
    s = 18000.0 * e
    return bool(np.array_equal(np.asarray(fn(e, s, 1.0)), np.asarray(fn(-e, -s, 1.0))))


def mirror_symmetric(model, simulate, grid: StressGrid, settings=None) -> bool:
    """True when the trajectory at (−σx, −σy) may be copied from the one at (σx, σy).

    Only for the real local simulation (``hipstab.local.simulate``, micromotion 0 as in every
    build, a stimulus even in the sign of the strain: checked), a grid symmetric about 0 and a
    model that declares
    ``sign_symmetric`` (see :data:`hipstab.protocols.OPTIONAL_LOCAL_MEMBERS`).
    The copy is exact, so a build gives the same bytes with or without it and in any
    order; it halves the work of a full grid.
    """
    if simulate is not default_simulate():
        return False
    values = grid.values
    if not np.array_equal(values, -values[::-1]):
        return False
    if settings is not None and not _sign_even(getattr(settings, "stimulus", "volumetric")):
        return False
    return bool(local_member(model, "sign_symmetric"))


def _blocking_counts(pending, waiting, n: int) -> dict[int, int]:
    """Pending chunks per row that a waiting (mirror) row depends on."""
    left: dict[int, int] = {}
    for chunk in pending:
        if n - 1 - chunk[0] in waiting:
            left[chunk[0]] = left.get(chunk[0], 0) + 1
    return left


def _mirror_order(pending, n):
    """Split pending chunks into those to run now (rows σx ≤ 0, and mirror rows whose
    partner row is complete) and, per row, those that wait for their partner row."""
    pending_rows = {c[0] for c in pending}
    ready, waiting = [], {}
    for chunk in pending:
        row = chunk[0]
        partner = n - 1 - row
        if row > partner and partner in pending_rows:
            waiting.setdefault(row, []).append(chunk)
        else:
            ready.append(chunk)
    return ready, waiting


@attrs.frozen
class BuildResult:
    """Summary of one build call."""

    path: Path
    chunks_total: int
    chunks_computed: int
    chunks_repaired: int
    seconds: float
    task_seconds: float
    statuses: dict[str, int]
    problems: tuple[str, ...] = ()
    task_cpu_seconds: float = 0.0


def prepare_store(path: Path, ident: dict, grid: StressGrid, times: TimeGrid, h_init,
                  chunk_y: int, force: bool) -> tuple[list[tuple[int, int, int]], int, list[str]]:
    """Create the store or check the existing one; return the chunks still to compute.

    Returns ``(pending chunks, repaired count, problems)``: a chunk whose ``done`` flag or
    data does not decode is recomputed and named in ``problems`` (never silently reused).
    """
    problems: list[str] = []
    fresh = force or not path.exists()
    if not fresh:
        if not (path / "zarr.json").is_file() and not any(path.iterdir()):
            fresh = True  # an empty directory
        else:
            try:
                root = open_store(path, mode="r")
            except InputError as exc:
                if "never all created" not in exc.reason:
                    raise InputError(f"{exc.reason}; use --force to rebuild from scratch",
                                     file=str(path)) from None
                fresh = True  # killed while creating the layout: nothing computed yet
            else:
                try:
                    check_identity(root, ident, path, REUSE_KEYS)
                except InputError as exc:
                    hint = (" (the local physics code changed since this store was started: "
                            "chunks of both versions must not be mixed)"
                            if exc.field in ("code_fingerprint", "simulate") else "")
                    raise InputError(f"{exc.reason}{hint}; use --force to overwrite it",
                                     file=exc.file, field=exc.field) from None
    if fresh:
        create_store(path, ident, grid, times, h_init, chunk_y)
        return chunk_slices(grid.n, grid.n, chunk_y), 0, problems
    root = open_store(path, mode="r")
    done, problems = read_done(root, path)
    bad = verify_done_data(root, path, done)
    for i, j0 in bad:
        problems.append(f"chunk (row {i}, columns {j0}…) marked done but its data are "
                        "missing or corrupt")
        done[i, j0:j0 + chunk_y] = False
    pending = [(i, j0, j1) for i, j0, j1 in chunk_slices(grid.n, grid.n, chunk_y)
               if not done[i, j0:j1].all()]
    return pending, len(problems), problems


def build_database(model, path: Path | str, *, wall: str = "roller", settings=None,
                   step: float = 1.0, grid: StressGrid | None = None,
                   times: TimeGrid = TimeGrid(), workers: int = 2,
                   scheduler: str | None = None, client=None, simulate: Callable | None = None,
                   force: bool = False, progress: bool = True,
                   chunk_y: int = CHUNK_SIGMA_Y, warm_case=None) -> BuildResult:
    """Build (or finish building) the database of ``model`` at ``path``.

    Parameters
    ----------
    model
        A local plugin model instance.
    path
        Where the zarr store goes (a directory).
    settings
        ``hipstab.local.LocalSettings`` (default: its defaults).
    step
        Stress grid spacing, MPa (grid −30…30 MPa).
    grid
        A stress grid other than −30…30 MPa in ``step`` (quick looks, tests).
    workers
        Local worker processes (a process pool, one task at a time each); ``0`` runs the
        tasks in this process. dask is used with ``scheduler`` or ``client``: a dask worker
        was measured to cost a chunk 15–25 % more CPU, and the full bead build took 212 s on
        a local dask cluster against 139 s on the pool (same bytes).
    scheduler
        Address of a running dask scheduler (``tcp://host:port``), instead of a local cluster.
    client
        An existing ``distributed.Client`` to use (tests share one).
    simulate
        The trajectory function (default ``hipstab.local.simulate``).
    force
        Overwrite a store built for something else, or a damaged one.
    warm_case
        A feedback run's case: the pool's workers compile the cold kernel groups first, side
        by side (:mod:`hipstab.warmup`): the local group for ``model`` and the global group,
        the kernels the run's own process needs after the build, for this case (None: the
        local group only); none with an injected ``simulate``.

    Raises
    ------
    InputError
        The store exists with other attributes (without ``force``), or is damaged.
    """
    path = Path(path)
    settings = default_settings() if settings is None else settings
    injected = None if simulate is None or simulate is default_simulate() else simulate
    simulate = injected or default_simulate()
    if wall not in ("roller", "fixed", "free"):
        raise InputError(f"wall must be roller, fixed or free, got {wall!r}", field="wall")
    grid = StressGrid(step=step) if grid is None else grid
    ident = build_identity(model, wall, settings, grid, times, min(chunk_y, grid.n), injected)
    check_writable(path, "--out")
    started = time.perf_counter()
    pending, repaired, problems = prepare_store(path, ident, grid, times,
                                                tuple(model.initial_ingrowths),
                                                min(chunk_y, grid.n), force)
    spec = BuildSpec(str(path), model, wall, settings, simulate, times,
                     mirror_symmetric(model, simulate, grid, settings))
    total = len(chunk_slices(grid.n, grid.n, min(chunk_y, grid.n)))
    statuses: dict[str, int] = {}
    task_seconds = task_cpu_seconds = 0.0

    def record(rep: ChunkReport):
        nonlocal task_seconds, task_cpu_seconds
        task_seconds += rep.seconds
        task_cpu_seconds += rep.cpu_seconds
        for name, count in rep.statuses:
            statuses[name] = statuses.get(name, 0) + count

    # second-half rows wait for their mirror rows (see mirror_symmetric)
    ready, waiting = _mirror_order(pending, grid.n) if spec.mirror else (list(pending), {})
    with progress_bar(progress) as bar:
        task = bar.add_task(f"{model.name} database ({grid.n}×{grid.n}×2)",
                            total=total, completed=total - len(pending))
        left = _blocking_counts(pending, waiting, grid.n)

        def finished(rep: ChunkReport) -> list:
            """Account a finished chunk; the mirror chunks it releases."""
            record(rep)
            bar.advance(task)
            if rep.row in left:
                left[rep.row] -= 1
                if left[rep.row] == 0:
                    return waiting.pop(grid.n - 1 - rep.row)
            return []

        if not pending:
            pass
        elif workers == 0 and scheduler is None and client is None:
            for chunk in ready + [c for row in sorted(waiting) for c in waiting[row]]:
                record(compute_chunk(spec, *chunk))
                bar.advance(task)
        elif scheduler is None and client is None:
            _run_on_pool(spec, ready, finished, workers, (spec, not injected, warm_case))
        else:
            _run_on_dask(spec, ready, finished, client, scheduler, workers)
    return BuildResult(path, total, len(pending), repaired, time.perf_counter() - started,
                       task_seconds, statuses, tuple(problems), task_cpu_seconds)


def _run_on_pool(spec: BuildSpec, ready: list, finished: Callable, workers: int, initargs) -> None:
    """Compute the ``ready`` chunks, and those each finished one releases (``finished``), on
    local worker processes: a process pool, spawned, since the client's zarr event-loop
    thread must not be forked."""
    import concurrent.futures as cf
    import multiprocessing as mp

    with cf.ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn"),
                                initializer=_pool_init, initargs=initargs) as pool:
        running = {pool.submit(_pool_chunk, *chunk) for chunk in ready}
        try:
            while running:
                done, running = cf.wait(running, return_when=cf.FIRST_COMPLETED)
                for fut in done:
                    running |= {pool.submit(_pool_chunk, *chunk) for chunk in finished(fut.result())}
        finally:
            for fut in running:
                fut.cancel()


def _run_on_dask(spec: BuildSpec, ready: list, finished: Callable, client, scheduler, workers: int) -> None:
    """As :func:`_run_on_pool` on dask: ``client``, the scheduler at ``scheduler`` or a local
    cluster of ``workers``."""
    from distributed import as_completed

    ctx = contextlib.nullcontext(client) if client is not None else dask_client(scheduler, workers)
    with ctx as cl:
        spec_future = cl.scatter(spec, broadcast=True)

        def submit(chunk):
            return cl.submit(compute_chunk, spec_future, *chunk, pure=False,
                             key=f"hipstab-db-chunk-{chunk[0]}-{chunk[1]}-{time.time_ns()}")

        futures = [submit(chunk) for chunk in ready]
        queue = as_completed(futures)
        try:
            for fut in queue:
                for chunk in finished(fut.result()):
                    futures.append(submit(chunk))
                    queue.add(futures[-1])
        finally:
            cl.cancel(futures)


def time_grid_from_attrs(grid_attrs: dict) -> TimeGrid:
    """The :class:`TimeGrid` recorded in a store's ``grid`` attribute."""
    t = grid_attrs["time"]
    return TimeGrid(t_min=t["t_min"], t_max=t["t_max"], n_geometric=t["n_geometric"])


