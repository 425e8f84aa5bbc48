"""Live progress of a feedback run, as an observer of ``hipstab_iteration``.

Shows iteration k of N, the remodeling time and Δt (unit T, :mod:`hipstab.config.units`), the
iteration's status, how many interface sites still move, seconds per iteration and, from the
second iteration on, an upper bound of the time left (the run may stop earlier, at
equilibrium; the first iteration, which carries compilation and database builds, is left out
of it). On a terminal it is a rich bar redrawn in place, in :data:`BAR_COLUMNS` columns
(:meth:`FeedbackProgress.short`); otherwise one plain line every
:data:`~hipstab.support.progress.PLAIN_INTERVAL_S` seconds (and for the first and the last
iteration). It only reads the record it is given.

>>> import io, types, numpy as np
>>> buf = io.StringIO()
>>> obs = FeedbackProgress(total=10, stream=buf, interval=0.0)
>>> rec = types.SimpleNamespace(iteration=1, time=2.5, dt=2.5, status="running",
...                             state=types.SimpleNamespace(last_dh=np.array([0.01, 0.0])))
>>> obs.hipstab_iteration(state=rec)
>>> buf.getvalue().split("  ")[:4]
['iteration 1/10', 't = 2.5 T', 'Δt = 2.5 T', 'running']
"""

from __future__ import annotations

import sys
import time
from typing import IO

import numpy as np

from hipstab.hookspecs import hookimpl
from hipstab.support.progress import PLAIN_INTERVAL_S, format_duration, is_terminal
from hipstab.config.units import TIME

from hipstab.feedback.iteration import ACTIVE_MM

BAR_COLUMNS = 80
"""The terminal bar's line fits this many columns (up to 999 iterations and sites, t < 10⁵ T)."""
BAR_WIDTH = 6


class FeedbackProgress:
    """Progress observer of one run (or resume: ``start`` = iterations already done)."""

    def __init__(self, total: int, *, start: int = 0, quiet: bool = False,
                 stream: IO | None = None, interval: float = PLAIN_INTERVAL_S,
                 title: str = ""):
        self.total, self.start_iteration = int(total), int(start)
        self.quiet = quiet
        self.stream = sys.stderr if stream is None else stream
        self.interval = interval
        self.t0 = time.monotonic()
        self._first: tuple[int, float] | None = None   # (iteration, time) of the first record
        self._last_print = -float("inf")
        self._rich = None
        self._task = None
        if quiet:
            return
        if is_terminal(self.stream):
            from rich.console import Console
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn

            self._rich = Progress(TextColumn("[bold]iteration"), MofNCompleteColumn(),
                                  BarColumn(bar_width=BAR_WIDTH), TextColumn("{task.fields[info]}"),
                                  console=Console(file=self.stream), transient=False)
            self._task = self._rich.add_task("feedback", total=self.total,
                                             completed=self.start_iteration,
                                             info=title or "global analysis …")
            self._rich.start()

    def fields(self, rec) -> dict:
        """The displayed values of one iteration record. ``left_s`` is NaN (not shown) until
        a second iteration of this observer has been recorded: the first carries one-time work
        (compilation, database builds), so the bound is the mean of the iterations after it
        times those still to run."""
        dh = np.asarray(rec.state.last_dh)
        done = rec.iteration - self.start_iteration
        now = time.monotonic()
        per = (now - self.t0) / done if done > 0 else float("nan")
        first_k, first_t = self._first or (rec.iteration, now)
        later = rec.iteration - first_k
        per_later = (now - first_t) / later if later > 0 else float("nan")
        left = per_later * (self.total - rec.iteration) if rec.status == "running" else 0.0
        return {"iteration": rec.iteration, "time": rec.time, "dt": rec.dt, "status": rec.status,
                "moving": int(np.count_nonzero(np.abs(dh) > ACTIVE_MM)), "sites": int(dh.size),
                "s_per_iteration": per, "left_s": left}

    def line(self, f: dict, with_count: bool = True) -> str:
        head = [f"iteration {f['iteration']}/{self.total}"] if with_count else []
        parts = head + [f"t = {f['time']:.4g} {TIME}", f"Δt = {f['dt']:.3g} {TIME}", f["status"],
                        f"moving {f['moving']}/{f['sites']} sites",
                        f"{f['s_per_iteration']:.2g} s/iteration"]
        if f["status"] == "running" and f["iteration"] < self.total and f["left_s"] == f["left_s"]:
            parts.append(f"≤ {format_duration(f['left_s'])} left")
        return "  ".join(parts)

    def short(self, f: dict) -> str:
        """The terminal bar's text (after "iteration k/N" and the bar): time, Δt, the status
        once it is not running, moving sites, seconds per iteration, the bound of the time
        left (≤)."""
        t = f"{f['time']:.4g}" if abs(f["time"]) < 1e4 else f"{f['time']:.0f}"
        parts = [f"t {t} {TIME}", f"Δt {f['dt']:.3g} {TIME}"]
        if f["status"] != "running":
            parts.append(f["status"])
        parts += [f"{f['moving']}/{f['sites']} moving", f"{f['s_per_iteration']:.2g} s/it"]
        if f["status"] == "running" and f["iteration"] < self.total and f["left_s"] == f["left_s"]:
            parts.append(f"≤ {format_duration(f['left_s'])}")
        return ", ".join(parts)

    @hookimpl
    def hipstab_iteration(self, state):
        if self.quiet:
            return
        if self._first is None:
            self._first = (state.iteration, time.monotonic())
        f = self.fields(state)
        if self._rich is not None:
            self._rich.update(self._task, completed=state.iteration, info=self.short(f))
            return
        now = time.monotonic()
        first = state.iteration == self.start_iteration + 1
        last = state.status != "running" or state.iteration >= self.total
        if first or last or now - self._last_print >= self.interval:
            print(self.line(f), file=self.stream, flush=True)
            self._last_print = now

    @hookimpl
    def hipstab_run_end(self, summary):
        self.close()

    def close(self) -> None:
        """Stop the live display (idempotent; also called when a run ends by an error)."""
        if self._rich is not None:
            self._rich.stop()
            self._rich = None
