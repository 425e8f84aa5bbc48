"""Per-run observer registration: each run has its own pluggy manager, nothing process-wide.

A run's observers (its history writer, VTU writer, progress display and whatever the caller
passes to ``run(..., observers=[...])``) are registered on a :class:`RunObservers` made for
that run alone, so two runs in one process (threads of a dask worker, a notebook) never
see each other's iterations. Installed plugins that implement the observer hooks are
process-wide by nature and are called too, after the run's own observers. Every observer
gets the read-only record (:meth:`~hipstab.feedback.state.IterationRecord.read_only`):
a write to it raises, so no observer can change the run or what another observer sees.
"""

from __future__ import annotations

import copy
from collections.abc import Iterable
from typing import Any

import pluggy

from hipstab import hookspecs


class RunObservers:
    """The observer hooks of one run: its own observers, then the installed plugins'."""

    def __init__(self, observers: Iterable[Any] = (), plugins: pluggy.PluginManager | None = None):
        self.pm = pluggy.PluginManager(hookspecs.PROJECT)
        self.pm.add_hookspecs(hookspecs)
        for obs in observers:
            self.pm.register(obs)
        self.pm.check_pending()  # a misspelt hook name on an observer is an error
        self.plugins = plugins

    def add(self, observer: Any) -> None:
        """Register one more observer on this run."""
        self.pm.register(observer)
        self.pm.check_pending()

    def _call(self, name: str, **kwargs) -> None:
        getattr(self.pm.hook, name)(**kwargs)
        if self.plugins is not None:
            getattr(self.plugins.hook, name)(**kwargs)

    def run_start(self, case, out) -> None:
        self._call("hipstab_run_start", case=case, out=out)

    def iteration(self, record) -> None:
        """Call ``hipstab_iteration`` with the read-only form of ``record``."""
        self._call("hipstab_iteration", state=record.read_only())

    def close(self) -> None:
        """Let observers with a ``close()`` (a live progress display) release what they hold;
        called on every exit of a run, also by an error, and again harmlessly after run_end."""
        for obs in self.pm.get_plugins():
            close = getattr(obs, "close", None)
            if callable(close):
                close()

    def run_end(self, summary: dict) -> None:
        self._call("hipstab_run_end", summary=copy.deepcopy(summary))
