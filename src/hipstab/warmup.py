"""Compiling the numba kernels before first use, each group once, by whichever process is free.

A fresh clone has no compiled kernels: each process that needs one compiles it on first use
and writes it to numba's on-disk cache (``__pycache__`` beside the sources, or
``NUMBA_CACHE_DIR``). Two processes needing the same cold kernels (a database build's
workers, a parallel test session's workers) would both compile all of them. Here the kernels
come in :data:`GROUPS` of similar cost, each compiled by running a small real problem under
its own file lock in the cache directory: a process takes the groups no one holds first, then
waits for the others and loads them from the cache, so two processes compile the two groups
side by side instead of both, one after the other.

A group is skipped when its representative kernel's cache index exists already (a warm
cache: a stale entry then compiles on first use, as without this module). ``HIPSTAB_WARMUP=0``
turns it off (``bench/cold_start.py`` measures the difference).
"""

from __future__ import annotations

import importlib
import os
from pathlib import Path

import filelock

__all__ = ["GROUPS", "cold_groups", "compile_groups"]

# the engines are imported inside the group functions: importing this module (as the database
# build and the test session do) loads no compiled code


def _local_kernels(model=None, case=None) -> None:
    """BEM, front and cell kernels: a short simulation of the local model's cell (both signs
    of σ)."""
    from hipstab.local import simulate

    for sx, sy in ((-10.0, -20.0), (10.0, 5.0)):
        simulate(model, sx, sy, 0.5 * (model.h_min + model.h_max), t_end=40.0)


def _global_kernels(model=None, case=None) -> None:
    """FEM assembly and frontal condensation kernels: the case's two-state analysis,
    compiled."""
    from hipstab.feedback.case_analysis import analyze_case

    analyze_case(case, "<warm-up>", compiled=True)


GROUPS = {
    "local": (_local_kernels, ("hipstab.engines.bem.integration", "_regular_into"), "model"),
    "global": (_global_kernels, ("hipstab.engines.contact.frontal", "_condense"), "case"),
}
"""name → (what compiles it, (module, kernel) whose cache index marks the group compiled,
the argument it needs: a local model instance or a 2-D case)."""


def _index_path(module: str, kernel: str) -> Path:
    disp = getattr(importlib.import_module(module), kernel)
    return Path(disp._cache._cache_file._index_path)


def cold_groups(names=None) -> list[str]:
    """The groups among ``names`` (default: all) whose representative kernel has no cache
    index yet."""
    return [n for n in (GROUPS if names is None else names)
            if not _index_path(*GROUPS[n][1]).exists()]


def compile_groups(names=None, *, model=None, case=None) -> list[str]:
    """Compile the cold groups among ``names`` (default: all) whose argument is given (the
    local group a local ``model`` instance, the global group a 2-D ``case``), free ones first
    (see the module docstring); returns the groups this process compiled (the others it
    waited for, or found warm)."""
    if os.environ.get("HIPSTAB_WARMUP", "1") == "0":
        return []
    given = {"model": model, "case": case}
    todo = [n for n in cold_groups(names) if given[GROUPS[n][2]] is not None]
    done: list[str] = []
    waiting = []
    for name in todo:
        lock = _lock(name)
        try:
            lock.acquire(timeout=0)
        except filelock.Timeout:
            waiting.append(lock)
            continue
        try:
            if name in cold_groups((name,)):
                GROUPS[name][0](model=model, case=case)
                done.append(name)
        finally:
            lock.release()
    for lock in waiting:  # compiled by another process: wait, then load on first use
        with lock:
            pass
    return done


def _lock(name: str) -> filelock.FileLock:
    where = _index_path(*GROUPS[name][1]).parent
    where.mkdir(parents=True, exist_ok=True)
    return filelock.FileLock(str(where / f"hipstab-warmup-{name}.lock"))

