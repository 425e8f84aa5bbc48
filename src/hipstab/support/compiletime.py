"""Seconds this process has spent compiling numba kernels (first use with a cold cache).

A kernel loaded from numba's on-disk cache is not compiled and costs nothing here; a cache
miss compiles it, which a fresh clone pays once per kernel and signature. The time breakdown
of a run (``summary.json`` ``timings``) names it apart from the work it interrupted.

>>> clock = CompileClock.installed()
>>> before = clock.seconds()
>>> clock.seconds() - before
0.0
"""

from __future__ import annotations

import threading
import time

from numba.core import event

__all__ = ["CompileClock"]


class CompileClock:
    """Running total (s) of outermost numba compilations in this process, every thread.

    Nested compilations (a kernel compiling the kernels it calls) count once, in the
    outermost one; numba compiles under one global lock, so they nest in one thread.
    """

    _instance: CompileClock | None = None
    _lock = threading.Lock()

    def __init__(self):
        self._total = 0.0
        self._local = threading.local()

    @classmethod
    def installed(cls) -> CompileClock:
        """The process's clock, registered with numba's event API on first call."""
        with cls._lock:
            if cls._instance is None:
                clock = cls()
                event.register("numba:compile", _Listener(clock))
                cls._instance = clock
            return cls._instance

    def seconds(self) -> float:
        """Compile seconds so far (the outermost compilation still running not included)."""
        return self._total

    def _start(self):
        depth = getattr(self._local, "depth", 0)
        if depth == 0:
            self._local.t0 = time.perf_counter()
        self._local.depth = depth + 1

    def _end(self):
        self._local.depth -= 1
        if self._local.depth == 0:
            self._total += time.perf_counter() - self._local.t0


class _Listener(event.Listener):
    def __init__(self, clock: CompileClock):
        self.clock = clock

    def on_start(self, event):
        self.clock._start()

    def on_end(self, event):
        self.clock._end()
