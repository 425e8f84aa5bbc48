"""What sweeps and ensembles share: one case run as a (dask) task, the databases built first,
the dispatch of many tasks with a progress bar, and atomic file writes.

A task runs, resumes or just reads one run directory, so re-running a killed sweep or
ensemble skips finished runs and resumes unfinished ones (``hipstab resume`` semantics,
bit-identical to an uninterrupted run). Tasks run in dask worker processes that stay up for
many tasks: the imports and compiled kernels are paid once per worker, not per case.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path
from typing import Any, Callable, Iterable

from hipstab.config.case import structure
from hipstab.support.scaleout import dask_client, progress_bar

__all__ = ["run_case", "run_timed", "finished", "build_databases", "dispatch", "atomic_write"]


def finished(run_dir: Path) -> dict | None:
    """The summary of a finished run in ``run_dir`` (None when missing or unfinished)."""
    from hipstab.feedback.history import History
    from hipstab.feedback.run import HISTORY

    summary = run_dir / "summary.json"
    if not (summary.is_file() and (run_dir / HISTORY).exists()):
        return None
    status = History.open(run_dir / HISTORY, mode="r").group.attrs.get("final_status")
    return json.loads(summary.read_text()) if status else None


def run_case(case_json: str, run_dir: str, local: str | None, file: str,
             figures: bool = True, whole: bool = False) -> dict:
    """Run (or resume, or just read) one case into ``run_dir``; its summary (a task).

    ``figures=False``: no PNG plots or vtu/ series (:func:`hipstab.feedback.run.run`).
    ``whole``: the run is the unit of resumption (an ensemble member): its history is held in
    memory and written once at its end (``history_in_memory``), and a killed one starts again.
    """
    from hipstab.feedback import resume, run
    from hipstab.feedback.run import HISTORY

    out = Path(run_dir)
    done = finished(out)
    if done is not None:
        return done
    if (out / HISTORY).exists():
        return resume(out, quiet=True, figures=figures)
    case = structure(json.loads(case_json), file)
    return run(case, out, local=local, build=False, quiet=True, file=file, figures=figures,
               history_in_memory=whole)


def run_timed(*args) -> tuple[dict, float]:
    """(:func:`run_case`'s summary, this task's wall time in s; 0 for a run read back
    finished)."""
    t0 = time.perf_counter()
    fresh = finished(Path(args[1])) is None
    summary = run_case(*args)
    return summary, (time.perf_counter() - t0) if fresh else 0.0


def build_databases(resolved_cases: Iterable[Any], local: str | None, quiet: bool,
                    build: bool) -> None:
    """Build (into the cache) every ingrowth database the database-mode cases need, each once;
    with ``build=False`` a missing one is an InputError naming its build command."""
    from hipstab.database import ensure_database
    from hipstab.database.for_case import case_databases

    seen = set()
    for resolved in resolved_cases:
        for db in case_databases(resolved, local):
            key = (repr(db["model"]), db["wall"], repr(db["settings"]), db["step_MPa"])
            if key not in seen:
                seen.add(key)
                ensure_database(db["model"], db["wall"], db["settings"], db["step_MPa"],
                                build=build, progress=not quiet)


def atomic_write(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file and a rename."""
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)


def dispatch(args: list[tuple], workers: int, scheduler: str | None, quiet: bool, *,
             label: str, describe: Callable[[tuple, dict], str],
             task: Callable = run_case) -> list[dict]:
    """``task(*a)`` for every ``a`` in ``args``; the results in ``args`` order.

    ``workers`` local dask workers (0: in this process, one after the other) unless
    ``scheduler`` names a running one. The progress display counts finished tasks and shows
    ``describe(a, result)`` of the last one.
    """
    def done(progress, bar, a, result):
        progress.update(bar, advance=1, description=f"{label} (last: {describe(a, result)})")

    with progress_bar(not quiet) as progress:
        bar = progress.add_task(label, total=len(args))
        if workers == 0 and scheduler is None:
            results = []
            for a in args:
                results.append(task(*a))
                done(progress, bar, a, results[-1])
            return results
        from distributed import as_completed

        with dask_client(scheduler, workers) as client:
            futures = [client.submit(task, *a, pure=False) for a in args]
            which = {f.key: a for f, a in zip(futures, args)}
            for f in as_completed(futures):
                done(progress, bar, which[f.key], f.result())
            return [f.result() for f in futures]
