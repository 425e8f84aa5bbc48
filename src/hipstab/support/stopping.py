"""Stopping on SIGINT and SIGTERM at a safe point, with one line that says how to go on.

The command line turns SIGTERM into :class:`StopRequested` (as Python does SIGINT into
:class:`KeyboardInterrupt`), so a signal outside a run's iteration loop — while databases
are built, while the run is set up — unwinds at once through the ``with`` blocks that
release locks; what is on disk then is whole (chunks, history rows and run records are all
written atomically). Inside :func:`deferred`, the loop's body, a signal only sets a flag: the
iteration under way finishes and is committed, then :meth:`Deferred.check` raises
:class:`StopRequested` naming it. A second signal while deferred raises at once.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator

SIGNALS = (signal.SIGINT, signal.SIGTERM)


class StopRequested(KeyboardInterrupt):
    """A run stopped by a signal; ``iteration``: the last committed one (None: before the
    loop), ``again``: the command that continues (filled in by whoever knows it)."""

    def __init__(self, signum: int, iteration: int | None = None, again: str | None = None):
        super().__init__(signum)
        self.signum, self.iteration, self.again = signum, iteration, again

    @property
    def signame(self) -> str:
        return signal.Signals(self.signum).name

    def line(self, again: str | None = None) -> str:
        """The one line the command line prints."""
        where = ("" if self.iteration is None else " before its first iteration"
                 if self.iteration == 0 else f" after iteration {self.iteration} (saved)")
        how = again or self.again or "run the same command again"
        return f"stopped by {self.signame}{where}; continue with: {how}"


def _raise(signum, frame):
    raise StopRequested(signum)


@contextlib.contextmanager
def raising() -> Iterator[None]:
    """Within (the main thread): SIGTERM raises :class:`StopRequested` (SIGINT does too,
    rather than a bare KeyboardInterrupt), so both unwind and are reported alike; the
    previous handlers are restored on leaving."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {s: signal.signal(s, _raise) for s in SIGNALS}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


class Deferred:
    """The flag of :func:`deferred`."""

    def __init__(self):
        self.signum: int | None = None

    def check(self, iteration: int | None) -> None:
        """Raise :class:`StopRequested` if a signal came (call at a safe point)."""
        if self.signum is not None:
            raise StopRequested(self.signum, iteration)


@contextlib.contextmanager
def deferred() -> Iterator[Deferred]:
    """Within: SIGINT and SIGTERM are noted, not acted on, until :meth:`Deferred.check`; a
    second one raises at once. Outside the main thread (a dask worker's task) it changes
    nothing and the flag never rises."""
    flag = Deferred()
    if threading.current_thread() is not threading.main_thread():
        yield flag
        return

    def note(signum, frame):
        if flag.signum is not None:
            raise StopRequested(signum)
        flag.signum = signum

    previous = {s: signal.signal(s, note) for s in SIGNALS}
    try:
        yield flag
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
