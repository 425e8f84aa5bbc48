"""analysis.png drawn by a second process that starts with ``hipstab analyze``.

A one-shot analysis of the default axisymmetric mesh costs ≈ 0.05 s; the process around it
costs 2 s, of which matplotlib's import (≈ 0.4 s) and the drawing (≈ 0.25 s) are the figure's.
Started at launch, the second process imports matplotlib and the result types while the
first resolves the case and analyses it (on the second core); it then receives the result
(pickled, ≈ 0.1–1 MB) and draws while the first writes interface.csv, analysis.json and
analysis.vtu. Where the process cannot start or fails, the figure is drawn in-process, so
the outputs are the same either way. ``python -m hipstab.core.globalmodel.figure_process`` is
the child's entry point (it reads one pickled ``(path, result, geometry, title)`` from stdin).
"""

from __future__ import annotations

import pickle
import subprocess
import sys


class FigureProcess:
    """A child process waiting to draw one analysis figure (see the module docstring)."""

    def __init__(self):
        try:
            self._proc = subprocess.Popen([sys.executable, "-m", __name__], stdin=subprocess.PIPE,
                                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        except OSError:
            self._proc = None
        self._sent = None

    def submit(self, path, result, geometry, title: str = "") -> None:
        """Hand the figure over; :meth:`finish` waits for it."""
        self._sent = (str(path), result, geometry, title)
        if self._proc is None:
            return
        try:
            pickle.dump(self._sent, self._proc.stdin, protocol=pickle.HIGHEST_PROTOCOL)
            self._proc.stdin.close()
        except (OSError, pickle.PicklingError):
            self.close()

    def finish(self) -> None:
        """Wait for the child; draw in-process if it could not draw."""
        if self._sent is None:
            return
        ok = False
        if self._proc is not None:
            try:
                ok = self._proc.wait(timeout=120) == 0
            except subprocess.TimeoutExpired:
                self.close()
        if not ok:
            from .report import plot_analysis

            path, result, geometry, title = self._sent
            plot_analysis(path, result, geometry, title=title)
        self._sent = None

    def close(self) -> None:
        """Stop a child that has nothing (more) to draw."""
        if self._proc is not None and self._proc.poll() is None:
            self._proc.kill()
            self._proc.wait()
        self._proc = None


def _main() -> int:
    import matplotlib.figure  # noqa: F401  (the slow import, before the data arrive)

    from hipstab.core.globalmodel.report import plot_analysis

    path, result, geometry, title = pickle.load(sys.stdin.buffer)
    plot_analysis(path, result, geometry, title=title)
    return 0


if __name__ == "__main__":
    sys.exit(_main())
