"""Interface ingrowth increments per site group, from a database or by direct simulation.

Each group is one (local model, wall) pair; its lookup object answers
``increment(h, sigma_x, sigma_y, micromotion, dt) -> (h_new, info)`` vectorised over sites,
``info["clamped"]`` counting stresses clamped to the grid.
"""

from __future__ import annotations

import time
from typing import Callable

from hipstab.config.case import Case
from hipstab.config.resolve import local_settings
from hipstab.support.compiletime import CompileClock


def make_increment(case: Case, groups, mode: str, *, build: bool = True,
                   quiet: bool = False) -> Callable:
    """The ``increment(group, h, sx, sy, M, dt, dt_max) -> (h_new, n_clamped)`` function of a run.

    ``dt_max`` is the largest Δt the loop may still ask for in this iteration (direct mode
    simulates each site once, to it). The function's attributes ``database_seconds`` (finding
    or building the databases, s) and ``compile_seconds()`` (numba compilation inside its calls
    so far, s) feed the run's time breakdown (:mod:`hipstab.feedback.timings`).
    """
    from hipstab import database
    from hipstab.database.opened import open_lookup, reopened

    clock = CompileClock.installed()
    settings = local_settings(case)
    lookups = []
    t_db = time.perf_counter()
    for model, wall in groups:
        if mode == "direct":
            lookups.append(database.DirectLookup(model, wall, settings))
        else:
            step = case.run.database_step_MPa
            # one this process opened before and that has not changed since (ensemble members)
            lookup = reopened(database.database_path(model, wall, settings, step))
            if lookup is None:
                # a build's workers also compile the global kernels this process needs next
                path = database.ensure_database(model, wall, settings, step, build=build,
                                                progress=not quiet, warm_case=case)
                # the cache path is keyed by a digest of the identity attributes; open()
                # still refuses an incomplete or damaged store
                lookup = open_lookup(path)
            lookups.append(lookup)
    database_seconds = time.perf_counter() - t_db
    compiled = [0.0]

    def increment(g, h, sx, sy, m, dt, dt_max=None):
        lk = lookups[g]
        c0 = clock.seconds()
        if isinstance(lk, database.DirectLookup):
            h_new, info = lk.increment(h, sx, sy, m, dt, dt_max=dt_max)
        else:
            h_new, info = lk.increment(h, sx, sy, m, dt)
        compiled[0] += clock.seconds() - c0
        return h_new, int(info.clamped)

    increment.database_seconds = database_seconds
    increment.compile_seconds = lambda: compiled[0]
    return increment
