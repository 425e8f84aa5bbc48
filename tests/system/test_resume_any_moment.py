"""Resume from any moment (issue 35): a run killed -9 at a chosen moment — after its record,
inside the history's creation, before its first commit, inside a remesh, while writing its
outputs — finishes, by ``resume`` or by the same ``run`` again, with every history array
and the summary of the uninterrupted run. SIGTERM and SIGINT stop after the iteration under
way with one line naming it and the command that continues, and leave no lock file.

The kill is placed by patching one function in a child process (``os._exit(9)``: no
clean-up, no flush, as kill -9), not by sleeping; increments come from the analytic
stand-in of ``test_feedback_mechanics.py`` (remeshing: ``test_remesh_run.py``).
"""

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hipstab.feedback import resume, run
from hipstab.feedback.history import LOCK_FILE, OS_LOCK_FILE, History

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

from test_feedback_mechanics import BASE, grow_or_resorb, make_case  # noqa: E402
import test_remesh_run as remesh_cases  # noqa: E402

KILLED = """
import os, sys
sys.path.insert(0, {here!r})
from {module} import grow_or_resorb, make_case
import hipstab.feedback.history as history
import hipstab.feedback.run
driver = sys.modules["hipstab.feedback.run"]  # the package exports a function named run
history.ROWS_PER_CHUNK = 2
def die(*a, **k):
    os._exit(9)
def after(fn, n=1):
    calls = [0]
    def wrapped(*a, **k):
        out = fn(*a, **k)
        calls[0] += 1
        if calls[0] >= n:
            die()
        return out
    return wrapped
{patch}
driver.run(make_case({args}), {out!r}, increment=grow_or_resorb, quiet=True)
"""

MOMENTS = {  # the patch that kills the child at that moment
    "after run.json, before set-up": "driver.setup = die",
    "creating the history (.partial)": (
        "real = os.rename\n"
        "os.rename = lambda a, b: die() if str(a).endswith('.partial') else real(a, b)"),
    "history made, nothing committed": "history.History.create = after(history.History.create)",
    "after two commits, mid-iteration": "history.History.flush = after(history.History.flush)",
    "writing the outputs": (
        "import hipstab.feedback.outputs.plots as plots\nplots.draw_all = after(plots.draw_all)"),
}


def _arrays(out: Path) -> dict[str, np.ndarray]:
    h = History.open(out / "history.zarr")
    return {n: np.asarray(h.group[n][:]) for n in h.array_names()
            if not n.endswith(("t_global_s", "t_local_s"))}


def _same_run(a: Path, b: Path) -> None:
    xa, xb = _arrays(a), _arrays(b)
    assert xa.keys() == xb.keys()
    for name in xa:
        assert xa[name].tobytes() == xb[name].tobytes(), name
    sa, sb = (json.loads((p / "summary.json").read_text()) for p in (a, b))
    sa.pop("timings"), sb.pop("timings")
    assert sa == sb
    assert not (b / LOCK_FILE).exists() and not (b / OS_LOCK_FILE).exists()


def _kill(module: str, args: str, patch: str, out: Path) -> None:
    code = KILLED.format(here=HERE, module=module, args=args, patch=patch, out=str(out))
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=600)
    assert proc.returncode == 9, proc.stderr[-3000:]


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("ref") / "run"
    run(make_case(n=5), out, increment=grow_or_resorb, quiet=True, figures=False)
    return out


@pytest.mark.parametrize("moment", list(MOMENTS))
def test_a_run_killed_at_any_moment_resumes_to_the_uninterrupted_result(reference, tmp_path, moment):
    out = tmp_path / "run"
    _kill("test_feedback_mechanics", "n=5", MOMENTS[moment], out)
    assert (out / "run.json").is_file()
    if moment == "history made, nothing committed":  # the same command again, not resume
        run(make_case(n=5), out, increment=grow_or_resorb, quiet=True, figures=False)
    else:
        resume(out, increment=grow_or_resorb, quiet=True, figures=False)
    _same_run(reference, out)


def test_a_remeshed_run_killed_inside_a_remesh_resumes_to_the_uninterrupted_result(
        tmp_path, monkeypatch):
    import hipstab.feedback.iteration as it

    calls, real = [0], it.remeshed

    def counted(*a):
        calls[0] += 1
        return real(*a)

    ref = tmp_path / "ref"
    with monkeypatch.context() as m:
        m.setattr(it, "remeshed", counted)
        run(remesh_cases.make_case(n=4, every=2), ref, increment=remesh_cases.grow_or_resorb,
            quiet=True, figures=False)
    assert History.open(ref / "history.zarr").remeshed_rows().sum() >= 2 and calls[0] >= 2
    out = tmp_path / "run"
    # killed inside the run's last remesh (that of row 4: rows 1-2 committed, 3 pending)
    _kill("test_remesh_run", "n=4, every=2",
          "import hipstab.feedback.iteration as it\nreal = it.remeshed\ncalls = [0]\n"
          "def remeshed(*a):\n    calls[0] += 1\n"
          f"    return die() if calls[0] == {calls[0]} else real(*a)\n"
          "it.remeshed = remeshed", out)
    assert History.open(out / "history.zarr").n_committed >= 1
    resume(out, increment=remesh_cases.grow_or_resorb, quiet=True, figures=False)
    _same_run(ref, out)


SIGNALLED = """
import os, signal, sys
sys.path.insert(0, {here!r})
from test_feedback_mechanics import grow_or_resorb
import hipstab.feedback.lookups as lookups
import hipstab.feedback.run
driver = sys.modules["hipstab.feedback.run"]  # the package exports a function named run
from hipstab.cli.main import main
calls = [0]
def increment(*a):
    calls[0] += 1
    if calls[0] == {at}:
        os.kill(os.getpid(), signal.{sig})   # in the middle of an iteration
    return grow_or_resorb(*a)
lookups.make_increment = lambda *a, **k: increment
if {in_setup}:
    real = driver.setup
    def setup(*a, **k):
        os.kill(os.getpid(), signal.{sig})
        return real(*a, **k)
    driver.setup = setup
sys.exit(main(["run", {case!r}, "--out", {out!r}, "--quiet"]))
"""


@pytest.mark.parametrize("sig, at, in_setup", [("SIGTERM", 3, False), ("SIGINT", 2, False),
                                                ("SIGTERM", 0, True)])
def test_a_signal_stops_after_the_iteration_under_way_with_one_line(reference, tmp_path, sig,
                                                                     at, in_setup):
    case = tmp_path / "case.toml"
    case.write_text(BASE.format(axial=10000.0, delta=0.01, f=0.3, f0=1.0, s0m=0.00044,
                                s0p=0.00132, n=5, jac=0.2))
    out = tmp_path / "run"
    code = SIGNALLED.format(here=HERE, at=at, sig=sig, in_setup=in_setup, case=str(case),
                            out=str(out))
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=600)
    signum = getattr(signal, sig)
    assert proc.returncode == 128 + signum, proc.stderr[-3000:]
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, lines
    if in_setup:
        assert lines[0] == f"hipstab: stopped by {sig}; continue with: hipstab resume {out}"
        assert not (out / "history.zarr").exists()
    else:  # the iteration under way was finished and committed, and is the one named
        n = History.open(out / "history.zarr").n_committed
        assert 1 <= n < 5
        assert lines[0] == (f"hipstab: stopped by {sig} after iteration {n} (saved); continue "
                            f"with: hipstab resume {out}")
    assert not (out / LOCK_FILE).exists() and not (out / OS_LOCK_FILE).exists()
    assert not list(out.rglob("*.partial")) and not list(out.rglob("*.tmp*"))
    resume(out, increment=grow_or_resorb, quiet=True, figures=False)
    _same_run(reference, out)
