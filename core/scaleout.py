"""Scale-out plumbing shared by database builds and sweeps (SPEC §10): the dask client and
the progress bar.

Work runs on dask.distributed: a local cluster of ``workers`` single-threaded processes by
default, or a running scheduler given by address (``tcp://host:port``).
"""

from __future__ import annotations

import contextlib

__all__ = ["dask_client", "progress_bar"]


@contextlib.contextmanager
def dask_client(scheduler: str | None, workers: int):
    """A dask Client: on the scheduler at ``scheduler``, else on a local cluster of
    ``workers`` processes (one thread each; closed on exit)."""
    from distributed import Client, LocalCluster

    if scheduler:
        with Client(scheduler) as client:
            yield client
        return
    with LocalCluster(n_workers=workers, threads_per_worker=1, dashboard_address=None,
                      processes=True) as cluster, Client(cluster) as client:
        yield client


def progress_bar(enabled: bool):
    """A rich progress bar with count, elapsed and remaining time (disabled: silent)."""
    from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn,
                               TimeElapsedColumn, TimeRemainingColumn)

    return Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                    TimeElapsedColumn(), TimeRemainingColumn(), disable=not enabled,
                    transient=False)
