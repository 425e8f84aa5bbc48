"""Benchmarks of the ingrowth databases (docs/spec.md §4): build time, lookup cost, database error.

Usage (from the repository root)::

    python bench/database.py lookup                  # µs per site, vectorised over 64 sites
    python bench/database.py sample --plugin screw   # mean cost of one trajectory (random
                                                     # points of the 1 MPa grid; wall and CPU
                                                     # time, CPU ms per step) → full-build time
    python bench/database.py full [--plugin screw --plugin bead] [--reference DB]
                                                     # the real default 61×61×2 build, 2 workers:
                                                     # wall time vs the 3-minute target and the
                                                     # old build; --reference: compare the built
                                                     # store with DB (e.g. the cached one)
    python bench/database.py efficiency              # 1 → 2 workers on a real 7×7 sub-grid
    python bench/database.py error --db A.zarr [--db B.zarr] [--sites 24] [--on-grid]
                                                     # lookup vs direct simulation, mm

Each prints one JSON object per measurement.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from hipstab.database.build import build_database  # noqa: E402
from hipstab.database.grid import StressGrid  # noqa: E402
from hipstab.database.lookup import DatabaseLookup, DirectLookup  # noqa: E402
from hipstab.registry import get_registry  # noqa: E402

FULL_TRAJECTORIES = 61 * 61 * 2


def emit(**data):
    print(json.dumps(data), flush=True)


def bench_lookup(args):
    from hipstab.database.synthetic import SyntheticSettings, simulate

    model = get_registry().local_model("screw")()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "db.zarr"
        build_database(model, path, settings=SyntheticSettings(), step=1.0, workers=0,
                       simulate=simulate, progress=False)  # full 61 × 61 × 2 × 401 layout
        lookup = DatabaseLookup.open(path)
        rng = np.random.default_rng(0)
        for n in (64, 4096):
            h, sx, sy = rng.uniform(0.02, 0.48, n), rng.uniform(-30, 30, n), rng.uniform(-30, 30, n)
            m, dt = rng.uniform(0, 0.05, n), rng.uniform(0, 500, n)
            lookup.increment(h, sx, sy, m, dt)
            reps = max(20, 20000 // n)
            t0 = time.perf_counter()
            for _ in range(reps):
                lookup.increment(h, sx, sy, m, dt)
            per_site = (time.perf_counter() - t0) / reps / n
            emit(bench="lookup", sites=n, us_per_site=round(per_site * 1e6, 2),
                 grid="61x61x2x401")


def bench_sample(args):
    from hipstab.local import LocalSettings, simulate

    model = get_registry().local_model(args.plugin)()
    rng = np.random.default_rng(args.seed)
    grid = StressGrid(step=1.0).values
    times, cpu, steps, statuses = [], [], 0, {}
    simulate(model, 0.0, -10.0, float(model.h_min), args.wall, LocalSettings(max_steps=2))  # compile
    for _ in range(args.points):
        sx, sy = rng.choice(grid), rng.choice(grid)
        for h0 in model.initial_ingrowths:
            t0, c0 = time.perf_counter(), time.thread_time()
            res = simulate(model, float(sx), float(sy), float(h0), args.wall, LocalSettings(),
                           t_end=1e6)
            times.append(time.perf_counter() - t0)
            cpu.append(time.thread_time() - c0)
            steps += res.steps
            statuses[res.status] = statuses.get(res.status, 0) + 1
    mean = float(np.mean(times))
    emit(bench="trajectory_cost", plugin=args.plugin, trajectories=len(times),
         mean_s=round(mean, 3), median_s=round(float(np.median(times)), 3),
         max_s=round(float(np.max(times)), 3), statuses=statuses,
         # CPU time: the steadier number on a machine shared with other work
         mean_cpu_s=round(float(np.mean(cpu)), 3),
         cpu_ms_per_step=round(1e3 * float(np.sum(cpu)) / max(steps, 1), 3),
         load_average=os.getloadavg(),
         full_build_1_worker_min=round(FULL_TRAJECTORIES * mean / 60, 1),
         full_build_2_workers_min_ideal=round(FULL_TRAJECTORIES * mean / 120, 1))


TARGET_MIN = 3.0
"""Full-build target per local model on this 2-core machine (issue 12, item 5; issue 5: 10)."""

OLD_FULL_S = {"screw": 658.0, "bead": 795.0}
"""Full 61×61×2 builds on 2 workers before the speed-up (2026-12-15, code 15ba0ea), s."""


def bench_full(args):
    from hipstab.local import LocalSettings

    for name in args.plugin or ["screw", "bead"]:
        model = get_registry().local_model(name)()
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            res = build_database(model, Path(tmp) / "db.zarr", settings=LocalSettings(),
                                 step=1.0, workers=args.workers, progress=False)
            wall = time.perf_counter() - t0
            import zarr

            steps = int(np.asarray(zarr.open_group(str(Path(tmp) / "db.zarr"), mode="r")["steps"]).sum())
            emit(bench="full_build", plugin=name, grid="61x61x2", workers=args.workers,
                 wall_s=round(wall, 1), wall_min=round(wall / 60, 2),
                 ratio_to_target=round(wall / 60 / TARGET_MIN, 3),
                 ratio_to_old=round(wall / OLD_FULL_S[name], 3) if name in OLD_FULL_S else None,
                 workers_busy=round(res.task_seconds / (args.workers * wall), 3),
                 # on a machine shared with other work the tasks' CPU time is the steadier
                 # number: its share per worker is the wall time the build needs alone
                 task_cpu_s=round(res.task_cpu_seconds, 1),
                 cpu_per_worker_s=round(res.task_cpu_seconds / args.workers, 1),
                 stored_steps=steps, statuses=res.statuses, load_average=os.getloadavg())
            for ref in args.reference or []:
                if zarr.open_group(ref, mode="r").attrs["plugin"] == name:
                    from database_diff import diff

                    emit(bench="full_build_vs_reference", plugin=name, reference=ref,
                         **diff(ref, str(Path(tmp) / "db.zarr")))


def bench_efficiency(args):
    from hipstab.local import LocalSettings

    model = get_registry().local_model(args.plugin)()
    grid = StressGrid(step=5.0, sigma_min=-30.0, sigma_max=0.0)
    wall = {}
    for workers in (1, 2):
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            res = build_database(model, Path(tmp) / "db.zarr", settings=LocalSettings(),
                                 grid=grid, workers=workers, progress=False, chunk_y=1)
            wall[workers] = time.perf_counter() - t0
            emit(bench="build_subset", plugin=args.plugin, workers=workers,
                 trajectories=grid.n * grid.n * 2, wall_s=round(wall[workers], 2),
                 task_s=round(res.task_seconds, 2))
    emit(bench="parallel_efficiency", plugin=args.plugin,
         efficiency_1_to_2=round(wall[1] / (2 * wall[2]), 3))


def bench_error(args):
    from hipstab.local import LocalSettings

    rng = np.random.default_rng(args.seed)
    n = args.sites
    for db in args.db:
        lookup = DatabaseLookup.open(db)
        name = lookup.attrs["plugin"]
        model = get_registry().local_model(name)(**lookup.attrs["parameters"])
        lo, hi = float(lookup.h_init.min()), float(lookup.h_init.max())
        r = np.random.default_rng(args.seed)
        h = r.uniform(lo + 0.1 * (hi - lo), hi - 0.1 * (hi - lo), n)
        sx, sy = r.uniform(-25, 0, n), r.uniform(-30, -5, n)
        if args.on_grid:  # isolates the error that does not come from stress interpolation
            sx, sy = lookup.sigma_x[np.abs(lookup.sigma_x[:, None] - sx).argmin(0)], \
                lookup.sigma_y[np.abs(lookup.sigma_y[:, None] - sy).argmin(0)]
        dt = r.uniform(50, 500, n)
        t0 = time.perf_counter()
        got, info = lookup.increment(h, sx, sy, 0.0, dt)
        t_lookup = time.perf_counter() - t0
        t0 = time.perf_counter()
        want, dinfo = DirectLookup(model, lookup.attrs["wall"], LocalSettings()).increment(
            h, sx, sy, 0.0, dt)
        t_direct = time.perf_counter() - t0
        err = np.abs(got - want)
        emit(bench="database_error", db=str(db), step_MPa=lookup.attrs["grid"]["step_MPa"],
             sites=n, on_grid=args.on_grid, max_abs_mm=round(float(err.max()), 5),
             median_abs_mm=round(float(np.median(err)), 5),
             median_abs_increment_direct_mm=round(float(np.median(np.abs(want - h))), 5),
             lookup_s=round(t_lookup, 5), direct_s=round(t_direct, 1),
             rows=[[round(float(v), 4) for v in row]
                   for row in np.column_stack((sx, sy, h, dt, want, got))])
    del rng


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="what", required=True)
    sub.add_parser("lookup").set_defaults(func=bench_lookup)
    s = sub.add_parser("sample")
    s.add_argument("--plugin", default="screw")
    s.add_argument("--wall", default="roller")
    s.add_argument("--points", type=int, default=8)
    s.add_argument("--seed", type=int, default=1)
    s.set_defaults(func=bench_sample)
    s = sub.add_parser("full")
    s.add_argument("--plugin", action="append", help="default: screw and bead")
    s.add_argument("--workers", type=int, default=2)
    s.add_argument("--reference", action="append", help="store to compare the build with")
    s.set_defaults(func=bench_full)
    s = sub.add_parser("efficiency")
    s.add_argument("--plugin", default="screw")
    s.set_defaults(func=bench_efficiency)
    s = sub.add_parser("error")
    s.add_argument("--db", action="append", required=True)
    s.add_argument("--sites", type=int, default=24)
    s.add_argument("--seed", type=int, default=2)
    s.add_argument("--on-grid", action="store_true", help="stresses snapped to grid points")
    s.set_defaults(func=bench_error)
    args = p.parse_args(argv)
    args.func(args)


if __name__ == "__main__":
    main()
