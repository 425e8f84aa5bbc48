"""Progress display shared by every long command: rich on a terminal, plain lines otherwise.

A rich live display redraws in place, which is what a person at a terminal wants and what a
log file, a pipe or a CI job does not: there it renders nothing until the end. So when the
stream is not a terminal, :class:`LineProgress` prints one plain line every ``interval``
seconds (and on the first and last update) instead. Progress goes to stderr, so a command's
own output on stdout stays clean to pipe.

>>> import io
>>> buf = io.StringIO()
>>> p = LineProgress(stream=buf, interval=0.0)
>>> with p:
...     t = p.add_task("chunks", total=2)
...     p.advance(t)
>>> buf.getvalue().splitlines()[0].split(", ETA")[0]
'chunks: 1/2 (50%)'
"""

from __future__ import annotations

import os
import sys
import time
from typing import IO

__all__ = ["is_terminal", "LineProgress", "progress_bar", "format_duration"]

PLAIN_INTERVAL_S = 5.0
"""Seconds between two plain progress lines when the output is not a terminal."""


def is_terminal(stream: IO | None = None) -> bool:
    """True if ``stream`` (default stderr) is an interactive terminal (and TERM is not dumb)."""
    stream = sys.stderr if stream is None else stream
    try:
        return bool(stream.isatty()) and os.environ.get("TERM", "") != "dumb"
    except (AttributeError, ValueError):
        return False


def format_duration(seconds: float) -> str:
    """``75`` → ``'1m15s'``; ``3.2`` → ``'3.2s'``; NaN/inf → ``'?'``."""
    if not seconds == seconds or seconds in (float("inf"), float("-inf")):
        return "?"
    if seconds < 10:
        return f"{seconds:.1f}s"
    s = int(round(seconds))
    h, rem = divmod(s, 3600)
    m, s = divmod(rem, 60)
    return f"{h}h{m:02d}m" if h else (f"{m}m{s:02d}s" if m else f"{s}s")


class LineProgress:
    """The subset of ``rich.progress.Progress`` the project uses, as plain timed lines."""

    def __init__(self, stream: IO | None = None, interval: float = PLAIN_INTERVAL_S):
        self.stream = sys.stderr if stream is None else stream
        self.interval = interval
        self.tasks: dict[int, dict] = {}
        self._last = -float("inf")

    def __enter__(self) -> LineProgress:
        return self

    def __exit__(self, *exc) -> None:
        self.stop()

    def start(self) -> None:
        pass

    def stop(self) -> None:
        for tid, task in self.tasks.items():
            if not task["final"]:
                self._print(tid, time.monotonic())

    def add_task(self, description: str, total: float | None = None, completed: float = 0,
                 **fields) -> int:
        tid = len(self.tasks)
        self.tasks[tid] = {"description": description, "total": total, "completed": completed,
                           "t0": time.monotonic(), "start": completed, "final": False,
                           "fields": fields}
        return tid

    def advance(self, task_id: int, advance: float = 1) -> None:
        self.update(task_id, advance=advance)

    def update(self, task_id: int, *, advance: float | None = None, completed: float | None = None,
               description: str | None = None, total: float | None = None, **fields) -> None:
        task = self.tasks[task_id]
        if advance is not None:
            task["completed"] += advance
        if completed is not None:
            task["completed"] = completed
        if description is not None:
            task["description"] = description
        if total is not None:
            task["total"] = total
        task["fields"].update(fields)
        now = time.monotonic()
        if "t1" not in task and task["completed"] > task["start"]:
            task["t1"], task["n1"] = now, task["completed"]   # the first item: its pace is not the rest's
        done = task["total"] is not None and task["completed"] >= task["total"]
        if done or now - self._last >= self.interval:
            self._print(task_id, now)
            task["final"] = done

    def _print(self, task_id: int, now: float) -> None:
        task = self.tasks[task_id]
        n, total = task["completed"], task["total"]
        text = f"{task['description']}: {n:g}"
        if total:
            text += f"/{total:g} ({100 * n / total:.0f}%)"
            # the pace of the items after the first one (which carries first-use compilation
            # and start-up: a build's first chunk said "ETA 13m28s" for a 40 s build)
            rate_n = n - task.get("n1", n)
            elapsed = now - task.get("t1", now)
            if rate_n > 0 and n < total:
                text += f", ETA {format_duration(elapsed / rate_n * (total - n))}"
        print(text, file=self.stream, flush=True)
        self._last = now


def progress_bar(enabled: bool, stream: IO | None = None):
    """A progress display with count, elapsed and remaining time.

    ``enabled=False``: silent. On a terminal a rich bar (on stderr); otherwise a
    :class:`LineProgress` printing a line every :data:`PLAIN_INTERVAL_S` seconds.
    """
    from rich.console import Console
    from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn,
                               TimeElapsedColumn, TimeRemainingColumn)

    stream = sys.stderr if stream is None else stream
    if enabled and not is_terminal(stream):
        return LineProgress(stream)
    return Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                    TimeElapsedColumn(), TimeRemainingColumn(), disable=not enabled,
                    transient=False, console=Console(file=stream))
