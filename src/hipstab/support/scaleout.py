"""Scale-out plumbing shared by database builds and sweeps (docs/spec.md §10): the dask client and
the progress bar.

Work runs on dask.distributed: a local cluster of ``workers`` single-threaded processes by
default, or a running scheduler given by address (``tcp://host:port``).

A local cluster is quiet: it listens on loopback only, its scheduler's HTTP server (health
routes; there is no dashboard, bokeh is not installed) takes a free port instead of 8787 —
so several clusters on one machine do not warn about the port — and its workers are given
:data:`WORKER_CLOSE_TIMEOUT_S` to exit on shutdown instead of distributed's 4 s, after which
a busy machine sees "Worker process still alive …, killing".
"""

from __future__ import annotations

import contextlib

from hipstab.support.progress import progress_bar

__all__ = ["dask_client", "local_cluster", "progress_bar", "WORKER_CLOSE_TIMEOUT_S"]

WORKER_CLOSE_TIMEOUT_S = 60.0
"""Seconds a local worker process may take to exit on a normal shutdown."""


@contextlib.contextmanager
def local_cluster(workers: int):
    """A quiet LocalCluster of ``workers`` single-threaded processes on loopback."""
    from distributed import LocalCluster

    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                           host="127.0.0.1", dashboard_address=None,
                           scheduler_kwargs={"dashboard_address": "127.0.0.1:0"})
    try:
        yield cluster
    finally:
        with contextlib.suppress(Exception):
            cluster.sync(_close_workers, list(cluster.workers.values()))
        cluster.close()


async def _close_workers(nannies) -> None:
    import asyncio

    await asyncio.gather(*(n.close(timeout=WORKER_CLOSE_TIMEOUT_S) for n in nannies),
                         return_exceptions=True)


@contextlib.contextmanager
def dask_client(scheduler: str | None, workers: int):
    """A dask Client: on the scheduler at ``scheduler``, else on a :func:`local_cluster` of
    ``workers`` processes (closed on exit)."""
    from distributed import Client

    if scheduler:
        with Client(scheduler) as client:
            yield client
        return
    with local_cluster(workers) as cluster, Client(cluster) as client:
        yield client
