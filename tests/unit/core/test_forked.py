"""The forked call of ``hipstab analyze``'s figure (src/hipstab/support/forked.py): runs in a child process,
reports the child's failure with its traceback, ends the child on the parent's error, and runs
in the caller where there is no fork."""

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hipstab.support.forked import Forked, ForkedError


def _write_pid(path):
    Path(path).write_text(str(os.getpid()))


def _fail(message):
    raise ValueError(message)


def _nothing():
    pass


def test_the_call_runs_in_the_child_after_prepare(tmp_path):
    marker = tmp_path / "prepared"
    out = tmp_path / "pid"
    with Forked(lambda: marker.write_text("x")) as child:
        child.submit(_write_pid, out)
    assert marker.exists()
    assert int(out.read_text()) not in (os.getpid(), 0)


def test_a_failing_call_raises_with_the_child_traceback():
    with pytest.raises(ForkedError, match="drawing failed in its process") as info:
        with Forked(_nothing, "drawing") as child:
            child.submit(_fail, "no such font")
    assert "ValueError: no such font" in str(info.value)


def test_a_failing_prepare_is_reported_at_join():
    def prepare():
        raise ImportError("matplotlib is missing")

    with pytest.raises(ForkedError, match="matplotlib is missing"):
        with Forked(prepare) as child:
            time.sleep(0.2)   # the child has ended: the write meets a closed pipe
            child.submit(_nothing)


def test_an_ended_child_does_not_kill_a_parent_without_sigpipe_handling():
    """Python ignores SIGPIPE, but a process (a test runner, say) may restore its default."""
    code = """
import signal, time
signal.signal(signal.SIGPIPE, signal.SIG_DFL)
from hipstab.support.forked import Forked, ForkedError
def prepare():
    raise ImportError("gone")
try:
    with Forked(prepare) as child:
        time.sleep(0.3)
        child.submit(print, "x" * 1_000_000)
except ForkedError as exc:
    print("reported:", "ImportError: gone" in str(exc))
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0 and out.stdout.strip() == "reported: True", (out.returncode, out.stderr)


def test_nothing_submitted_ends_the_child(tmp_path):
    with Forked(_nothing) as child:
        pid = child.pid
    with pytest.raises(ChildProcessError):
        os.waitpid(pid, 0)   # already reaped


def test_the_parents_error_wins_and_the_child_is_killed():
    def slow():
        time.sleep(60)

    t0 = time.perf_counter()
    with pytest.raises(KeyError):
        with Forked(slow) as child:
            pid = child.pid
            raise KeyError("bad case")
    assert time.perf_counter() - t0 < 30
    with pytest.raises(ChildProcessError):
        os.waitpid(pid, 0)


def test_without_fork_the_call_runs_in_the_caller(tmp_path, monkeypatch):
    monkeypatch.delattr(os, "fork")
    out = tmp_path / "pid"
    with Forked(_nothing) as child:
        assert child.pid is None
        child.submit(_write_pid, out)
    assert int(out.read_text()) == os.getpid()
