"""The wall-time breakdown of a run (``summary.json`` ``timings``, seconds): parts that add up.

Parts: ``setup`` (case, geometry, sites), ``database`` (finding or building the ingrowth
databases, their worker processes' first-use compilation included), ``compilation`` (this
process's numba compilation on first use, :mod:`hipstab.support.compiletime`, taken out of
the part it interrupted), ``global`` (two-state analyses), ``local`` (increments: lookups or
direct simulations), ``capacity`` (outcome metrics and load-capacity bisections),
``outputs`` (history rows, VTU, progress), ``plots`` (summary and PNGs), ``other`` (what is
left: loop bookkeeping, surface motion) and ``total``, the sum of the others.
"""

from __future__ import annotations

import contextlib
import time

from hipstab.support.compiletime import CompileClock

__all__ = ["RunTimings", "PARTS"]

PARTS = ("setup", "database", "compilation", "global", "local", "capacity", "outputs", "plots",
         "other")


class RunTimings:
    """Accumulates the parts of a run's wall time from ``t_start`` (``time.perf_counter``)."""

    def __init__(self, t_start: float):
        self.t_start = t_start
        self.clock = CompileClock.installed()
        self.parts = {k: 0.0 for k in PARTS if k != "other"}  # plots: by write_outputs

    @contextlib.contextmanager
    def part(self, name: str):
        """Time a block as ``name``; what it spent compiling goes to ``compilation``."""
        t0, c0 = time.perf_counter(), self.clock.seconds()
        try:
            yield
        finally:
            c = self.clock.seconds() - c0
            self.parts[name] += time.perf_counter() - t0 - c
            self.parts["compilation"] += c

    def move(self, seconds: float, source: str, target: str) -> None:
        """Book ``seconds`` of ``source`` as ``target`` (a sub-part measured inside it)."""
        self.parts[source] -= seconds
        self.parts[target] += seconds

    def start_iteration(self, local_compile_seconds: float) -> None:
        """Mark the start of an ``iterate`` call; ``local_compile_seconds``: the compile time
        spent so far inside the run's increment function (the local part)."""
        self._it = (self.clock.seconds(), local_compile_seconds)

    def book_iteration(self, rec, local_compile_seconds: float) -> None:
        """Book the global and local seconds of ``rec``, the iteration since
        :meth:`start_iteration`, net of the compilation inside each."""
        c0, l0 = self._it
        c = self.clock.seconds() - c0
        c_local = local_compile_seconds - l0
        self.parts["compilation"] += c
        self.parts["global"] += rec.scalars["t_global_s"] - (c - c_local)
        self.parts["local"] += rec.scalars["t_local_s"] - c_local

    def as_dict(self) -> dict[str, float]:
        """The parts so far, ``other`` the remainder, and ``total`` (now − t_start)."""
        total = time.perf_counter() - self.t_start
        out = dict(self.parts)
        out["other"] = total - sum(out.values())
        out["total"] = total
        out = {k: out[k] for k in (*PARTS, "total")}
        return out
